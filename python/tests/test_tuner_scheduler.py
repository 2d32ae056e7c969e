"""The --scheduler path: a dask scheduler and two workers started here on 127.0.0.1 as separate
processes that cannot import keso_asmc (as on another machine: they run without the site
hooks, so without the venv's editable install, and get the venv's packages through PYTHONPATH;
the tuner uploads the package, the FMU bytes travel through the scheduler), the CLI run against
them; every process is stopped at the end."""
import json
import os
import signal
import site
import subprocess
import sys
import time

import pytest

from keso_asmc.tuner import outputs

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)


@pytest.fixture
def cluster(tmp_path, dist):
    work = tmp_path / "workers"  # the workers' cwd: no keso_asmc there, no dist/
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "KESO_ASMC_DIST")}
    # The workers: `python -S` skips the .pth files (keso_asmc's editable install among them);
    # the venv's site-packages on PYTHONPATH gives them dask, fmpy, numpy, ...
    worker_env = {**env, "PYTHONPATH": os.pathsep.join(site.getsitepackages())}
    sched_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--scheduler-file", str(sched_file)], cwd=work, env=env,
            stdout=subprocess.DEVNULL, stderr=open(tmp_path / "scheduler.log", "w"), start_new_session=True))
        for _ in range(300):
            if sched_file.exists() and sched_file.stat().st_size > 0:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-S", "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--nworkers", "1",
                 "--host", "127.0.0.1", "--no-dashboard", "--local-directory", str(work / f"w{i}")], cwd=work, env=worker_env,
                stdout=subprocess.DEVNULL, stderr=open(tmp_path / f"worker{i}.log", "w"), start_new_session=True))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
            # the workers cannot import the package by themselves
            assert not any(c.run(lambda: __import__("importlib").util.find_spec("keso_asmc") is not None).values())
        yield address, procs
    finally:
        _stop(procs)
        assert all(p.poll() is not None for p in procs)


def test_the_cli_runs_the_study_on_an_existing_scheduler(cluster, small_study, tmp_path):
    address, procs = cluster
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "keso_asmc.tuner", "tune", small_study(), "--scheduler", address,
                        "--out", str(out), "--no-progress"], cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout)
    assert res["best"]["feasible"]
    import optuna
    st = optuna.load_study(study_name="keso-asmc", storage=res["storage"])
    assert len([t for t in st.trials if t.state.name == "COMPLETE"]) == 8
    outputs.validate_ssv(res["outputs"]["ssv"])
    # evaluations ran on both external workers (the seconds are the workers' timing)
    assert all(t.user_attrs["seconds"] > 0 for t in st.trials)
    from distributed import Client
    with Client(address, timeout="30s") as c:
        ran = c.run(lambda dask_worker: dask_worker.state.executed_count)
    assert len(ran) == 2 and sum(ran.values()) >= 8, ran
    assert all(p.poll() is None for p in procs)  # nothing crashed
    # `report` rebuilds the outputs from the stored study alone
    r = subprocess.run([sys.executable, "-m", "keso_asmc.tuner", "report", small_study(), "--storage", res["storage"],
                        "--out", str(tmp_path / "again")], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    outputs.validate_ssv(str(tmp_path / "again" / "best.ssv"))
    assert (tmp_path / "again" / "best.json").read_text() == (out / "best.json").read_text()


def test_an_unreachable_scheduler_is_a_clear_error(small_study, tmp_path):
    r = subprocess.run([sys.executable, "-m", "keso_asmc.tuner", "tune", small_study(), "--scheduler", "tcp://127.0.0.1:9",
                        "--out", str(tmp_path / "o"), "--no-progress"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode != 0
    assert "cannot reach the dask scheduler at tcp://127.0.0.1:9" in r.stderr
