"""One temporary directory per run for every copy of the user's FMUs (a plant model is often
confidential): the tuner's per-worker FMU cache, the unzipped FMUs, the engines' CSV files and
dask's scratch space all go below `<temp>/keso-asmc-run-XXXXXX/`, which is removed when the run
ends: normally, on an exception, on Ctrl-C (KeyboardInterrupt) and on SIGTERM. The workers'
files are inside it, so a lost worker leaves nothing behind either. `keep=True` (the
`--keep-temp` option) keeps it and says where.

The directory is made the process's temp directory (tempfile.tempdir and $TMPDIR) while the run
lasts, so the worker processes started in it inherit it.
"""
from __future__ import annotations

import atexit
import os
import shutil
import signal
import sys
import tempfile

PREFIX = "keso-asmc-run-"


class RunDir:
    def __init__(self, keep: bool = False):
        self.keep = keep
        self.path = None

    def __enter__(self) -> "RunDir":
        self.path = tempfile.mkdtemp(prefix=PREFIX)
        self._saved = (tempfile.tempdir, os.environ.get("TMPDIR"))
        tempfile.tempdir = self.path
        os.environ["TMPDIR"] = self.path
        atexit.register(self.cleanup)
        self._old_term = None
        try:
            self._old_term = signal.signal(signal.SIGTERM, self._on_term)
        except ValueError:  # not the main thread: atexit and __exit__ still clean up
            pass
        return self

    def _on_term(self, signum, frame):
        raise SystemExit(128 + signum)

    def cleanup(self):
        if self.path is None:
            return
        tempfile.tempdir, tmpdir = self._saved
        if tmpdir is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = tmpdir
        if self.keep:
            print(f"kept the run's temporary files in {self.path} (--keep-temp)", file=sys.stderr)
        else:
            shutil.rmtree(self.path, ignore_errors=True)
        self.path = None

    def __exit__(self, *exc):
        self.cleanup()
        atexit.unregister(self.cleanup)
        if self._old_term is not None:
            signal.signal(signal.SIGTERM, self._old_term)
        return False
