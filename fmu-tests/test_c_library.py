"""The C library of crates/keso-control-c closes the loop like the KesoAsmc FMU.

fmu-tests/smoke/fmu_loop.c, built with -DKESO_C_LIBRARY and linked with the static library,
runs the closed loop reference -> controller -> plant with the controller held in the
caller's storage (keso_controller_init, the firmware way) and the reference and plant FMUs
as usual; the same harness without the flag runs it with the KesoAsmc FMU. Both start from
the defaults, so the commands must agree bit for bit on every sample (one control core
behind both), and the loop must track (the bounds of test_platforms.py's closed-loop test).
"""
import pathlib
import subprocess

import numpy as np
import pytest

from keso_asmc.testing.platforms import HARNESS, STEPS, loop_arguments

ROOT = pathlib.Path(__file__).resolve().parent.parent
INCLUDE = ROOT / "crates" / "keso-control-c" / "include"


@pytest.fixture(scope="module")
def library():
    """The static library, built in release (its own crate: a quick build)."""
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "keso-control-c"], cwd=ROOT, check=True)
    lib = ROOT / "target" / "release" / "libkeso_control_c.a"
    assert lib.exists()
    return lib


@pytest.fixture(scope="module")
def harnesses(tmp_path_factory, library):
    out = tmp_path_factory.mktemp("c-library")
    plain, linked = out / "fmu_loop", out / "fmu_loop-c-library"
    common = ["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror"]
    subprocess.run(common + ["-o", str(plain), str(HARNESS), "-ldl"], check=True)
    subprocess.run(common + ["-DKESO_C_LIBRARY", f"-I{INCLUDE}", "-o", str(linked), str(HARNESS),
                             str(library), "-ldl", "-lm", "-lpthread"], check=True)
    return plain, linked


def run(exe, tmp_path, controller):
    args = loop_arguments(tmp_path, {"KesoAsmc": "c-library"} if controller == "c-library" else None)
    r = subprocess.run([str(exe)] + args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = [line.split() for line in r.stdout.splitlines()]
    assert len(rows) == STEPS
    bits = np.array([[int(h, 16) for h in row[1:]] for row in rows], dtype=np.uint64)
    return bits.view(np.float64), r.stderr


def test_the_c_library_closes_the_loop_with_the_fmus_command_bit_for_bit(harnesses, tmp_path):
    plain, linked = harnesses
    fmu, _ = run(plain, tmp_path / "fmu", "fmu")
    c, stderr = run(linked, tmp_path / "c", "c-library")
    x_ref, u, x = c[:, 0], c[:, 2], c[:, 3]
    err = x - x_ref
    # It tracks (not two runs agreeing on garbage) ...
    assert np.ptp(x_ref) > 0.99
    assert np.max(np.abs(err)) < 7.5e-3
    assert np.max(np.abs(u)) <= 15.0
    # ... prints its max |e| ...
    assert f"max |e| = {np.max(np.abs(err)):.6e} m" in stderr
    # ... and every sample equals the FMU run's, bit for bit.
    differing = np.flatnonzero(c[:, 2].view(np.uint64) != fmu[:, 2].view(np.uint64))
    assert differing.size == 0, (
        f"{differing.size} of {STEPS} commands differ, first at k = {differing[0]}: "
        f"{c[differing[0], 2]!r} vs {fmu[differing[0], 2]!r}")
    assert np.array_equal(c.view(np.uint64), fmu.view(np.uint64))
