"""The evaluations on dask.distributed: a LocalCluster on this machine by default, or an existing
scheduler (--scheduler tcp://HOST:PORT). The loop (its FMU and SSP bytes) is scattered to every
worker once. The LocalCluster's workers import the installed package keso_asmc; to the workers
of an external cluster the package's Python files are uploaded as a zip (dask's
client.upload_file), so they need neither a shared disk nor keso_asmc installed (they need the
Python packages of python/requirements.txt).

Failure handling, all without stopping the study:
- an evaluation raising (an FMU failing, a bad value): its result is that exception;
- a worker lost mid-task (crash, killed): the scheduler retries the task on another worker
  (dask's allowed-failures: 2 on the LocalCluster, the scheduler's setting otherwise); after
  that the result is a KilledWorker exception; a loop lost with its workers is scattered again
  and the tasks that needed it resubmitted;
- a hanging evaluation: after `timeout` seconds from its start on a worker slot (at most one
  task per worker thread is in flight, so that is its run time) its future is cancelled, the
  worker is restarted by its nanny and the result is an EvaluationTimeout.
"""
from __future__ import annotations

import logging
import os
import time
import zipfile
from collections import deque

from .evaluate import run_task


class EvaluationTimeout(RuntimeError):
    pass


def _package_zip() -> str:
    """The Python files of keso_asmc as a zip that dask's client.upload_file makes importable on
    the workers of an external cluster."""
    import tempfile

    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # keso_asmc/
    path = os.path.join(tempfile.mkdtemp(prefix="keso-asmc-pkg-"), "keso_asmc.zip")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for root, dirs, files in os.walk(here):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for f in files:
                if f.endswith(".py"):
                    full = os.path.join(root, f)
                    z.write(full, os.path.join("keso_asmc", os.path.relpath(full, here)))
    return path


class Runner:
    def __init__(self, scheduler: str | None = None, workers: int = 2, quiet: bool = True):
        import dask
        from distributed import Client, LocalCluster

        if quiet:
            for name in ("distributed", "distributed.nanny", "distributed.worker", "distributed.scheduler",
                         "distributed.core", "distributed.comm"):
                logging.getLogger(name).setLevel(logging.ERROR)
        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="10s")
            except OSError as e:
                raise RuntimeError(f"cannot reach the dask scheduler at {scheduler}: {e}") from None
            self.client.upload_file(_package_zip())
        else:
            with dask.config.set({"distributed.scheduler.allowed-failures": 2}):
                self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                            host="127.0.0.1", dashboard_address=None,
                                            silence_logs=logging.ERROR if quiet else logging.WARNING)
            self.client = Client(self.cluster)
        self.client.wait_for_workers(1, timeout=60)
        self._loop = None
        self._loop_future = None

    @property
    def address(self):
        return self.client.scheduler.address

    def slots(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def set_loop(self, loop):
        self._loop = loop
        self._loop_future = self.client.scatter(loop, broadcast=True, hash=False,
                                                workers=list(self.client.nthreads()))

    def run(self, tasks, timeout: float, retries: int = 0, on_result=None):
        """Runs the tasks, at most slots() at a time; calls on_result(task, result) as each
        finishes (result: the task's dict or an Exception); returns [(task, result)] in the
        tasks' order."""
        from distributed import wait
        from distributed.client import FuturesCancelledError

        queue = deque(enumerate(tasks))
        results = [None] * len(tasks)
        running = {}  # future -> (index, task, deadline, attempt)
        rescattered = 0
        while queue or running:
            while queue and len(running) < self.slots():
                i, t = queue.popleft()
                f = self.client.submit(run_task, self._loop_future, t, key=f"eval-{t.key}-{time.time_ns()}",
                                       pure=False, retries=retries)
                running[f] = (i, t, time.monotonic() + timeout)
            try:
                done, _ = wait(list(running), timeout=0.5, return_when="FIRST_COMPLETED")
            except (TimeoutError, FuturesCancelledError):
                done = {f for f in running if f.done()}
            now = time.monotonic()
            for f in list(running):
                i, t, deadline = running[f]
                if f in done:
                    del running[f]
                    if f.status == "finished":
                        res = f.result()
                    else:
                        res = f.exception() if f.status == "error" else RuntimeError(f"task {f.status}")
                        if (f.status == "cancelled" or self._lost_loop(res)) and rescattered < 5:
                            rescattered += 1  # every worker holding the loop was lost: send it again
                            self.set_loop(self._loop)
                            queue.appendleft((i, t))
                            continue
                        if not isinstance(res, Exception):
                            res = RuntimeError(str(res))
                elif now > deadline:
                    del running[f]
                    self._kill(f)
                    res = EvaluationTimeout(f"evaluation {t.key} did not finish within {timeout:g} s "
                                            "(cancelled, its worker restarted)")
                else:
                    continue
                results[i] = res
                if on_result is not None:
                    on_result(t, res)
        return list(zip(tasks, results))

    @staticmethod
    def _lost_loop(exc) -> bool:
        text = f"{type(exc).__name__}: {exc}"
        return "CancelledError" in text or "lost dependencies" in text or "FutureCancelled" in text

    def _kill(self, future):
        key = future.key
        workers = [w for w, keys in self.client.processing().items() if key in keys]
        future.cancel()
        if workers:
            try:
                self.client.restart_workers(workers, timeout=60)
            except Exception as e:  # no nanny: the worker keeps its stuck thread, we go on
                logging.getLogger("tuner").warning("could not restart %s: %s", workers, e)

    def close(self):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
