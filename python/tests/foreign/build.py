"""Builds the foreign test plant (PressCylinder.py beside this file) into an FMI 3.0 FMU with
pythonfmu3, once per source: the FMU is cached under the system temp directory in a folder named
by the hash of the model's source and of the pythonfmu3 version, so an edit of the model
rebuilds it and an unchanged one is reused across test sessions.

    python python/tests/foreign/build.py      # prints the path of PressCylinder.fmu

`foreign_plant_fmu` in conftest.py is the pytest fixture (session scope).
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile

SOURCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "PressCylinder.py")
MODEL = "PressCylinder"


def cache_dir() -> str:
    """<temp>/keso-asmc-foreign-plant/<hash of the source and the builder's version>."""
    import pythonfmu3

    digest = hashlib.sha256()
    with open(SOURCE, "rb") as f:
        digest.update(f.read())
    digest.update(pythonfmu3.__version__.encode())
    return os.path.join(tempfile.gettempdir(), "keso-asmc-foreign-plant", digest.hexdigest()[:16])


def build_foreign_plant() -> str:
    """Path of PressCylinder.fmu, built into cache_dir() unless already there."""
    out = cache_dir()
    fmu = os.path.join(out, f"{MODEL}.fmu")
    if os.path.isfile(fmu):
        return fmu
    os.makedirs(out, exist_ok=True)
    # Build into a private folder first and move the file in place, so that a concurrent test
    # session never sees a half-written FMU.
    staging = tempfile.mkdtemp(prefix="build-", dir=out)
    proc = subprocess.run(
        [sys.executable, "-m", "pythonfmu3", "build", "-f", SOURCE, "-d", staging],
        capture_output=True, text=True,
    )
    built = os.path.join(staging, f"{MODEL}.fmu")
    if proc.returncode != 0 or not os.path.isfile(built):
        raise RuntimeError(f"pythonfmu3 build of {SOURCE} failed (exit {proc.returncode}):\n"
                           f"{proc.stdout}\n{proc.stderr}")
    os.replace(built, fmu)
    os.rmdir(staging)
    return fmu


if __name__ == "__main__":
    print(build_foreign_plant())
