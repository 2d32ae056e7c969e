"""The quickstart example (examples/quickstart.py) closes the loop and tracks, in its three
forms: the shipped SSP in fmpy's simulate_ssp, a plant FMU in the example's fmpy master
(FMI 3.0 and FMI 2.0 plant), and a plant swapped into the SSP.

The bound, 6 mm on max |x - x_ref| over a 5 s cycle (the default run is two of them, 10 s), was set on the long-rope plant (the
default until issue 13), where the four forms gave 4.98 to 5.03 mm: 20 % over the worst. On the
calibrated default plant they give about 1.9 mm (the table of docs/src/guide/fmpy.md, generated
by docs/tools/quickstart_numbers.py and checked by python/tests/test_docs_numbers.py), so 6 mm is
loose; the open loop the README used to show (u at 15 V or y held at 0) misses by the whole 1 m
stroke. The last second (fall and rest) must stay within 3 mm and the command inside
u_max = 15 V without sitting on it. README's quoted error is compared exactly (below).
"""
import pathlib
import re

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIST = ROOT / "dist"
NEEDED = ["KesoAsmc.fmu", "TrapezoidReference.fmu", "EhaPlant.fmu", "EhaPlant-fmi2.fmu",
          "KesoAsmcLoop.ssp"]
BOUND = 6e-3  # m, from the measurement in the docstring
LAST_SECOND_BOUND = 3e-3  # m

missing = [n for n in NEEDED if not (DIST / n).exists()]
pytestmark = pytest.mark.skipif(bool(missing), reason=f"dist/ lacks {missing}: cargo run -p xtask -- fmu")


def assert_tracks(r):
    t, err = r["t"], np.abs(r["x"] - r["x_ref"])
    assert t[-1] == pytest.approx(10.0, abs=2e-3) and len(t) >= 10000  # the default 10 s: two cycles
    assert np.all(np.isfinite(err))
    assert err.max() < BOUND, f"max |x - x_ref| = {err.max() * 1e3:.3f} mm"
    assert err[t >= t[-1] - 1.0].max() < LAST_SECOND_BOUND
    # It moved the full stroke (not a trivially satisfied bound) with a command inside u_max.
    assert r["x"].max() > 0.99
    assert 10.0 < np.abs(r["u"]).max() < 15.0


def test_the_shipped_ssp_tracks_in_fmpy_simulate_ssp(quickstart, tmp_path):
    r = quickstart.run_ssp()
    assert_tracks(r)
    png = tmp_path / "q.png"
    quickstart.summarize(r, png)
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("plant", ["EhaPlant.fmu", "EhaPlant-fmi2.fmu"])
def test_a_plant_fmu_in_the_fmpy_master_tracks(quickstart, plant):
    assert_tracks(quickstart.run_master(DIST / plant))


def test_the_fmi2_and_fmi3_plants_give_the_same_samples_in_the_master(quickstart):
    a = quickstart.run_master(DIST / "EhaPlant.fmu")
    b = quickstart.run_master(DIST / "EhaPlant-fmi2.fmu")
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["u"], b["u"])


def test_a_plant_swapped_into_the_ssp_tracks(quickstart, tmp_path):
    ssp = quickstart.swap_plant(DIST / "EhaPlant-fmi2.fmu", tmp_path / "mine.ssp")
    assert_tracks(quickstart.run_ssp(ssp))


def test_controller_parameters_reach_the_fmu_in_the_master(quickstart):
    # A model 20 % off in A_p (a user's unset datasheet value) still tracks, but differently.
    base = quickstart.run_master(DIST / "EhaPlant.fmu")
    off = quickstart.run_master(DIST / "EhaPlant.fmu", controller_parameters={"A_p": 0.8 * 0.007854})
    assert not np.array_equal(base["u"], off["u"])


def test_the_readme_quotes_the_max_error_the_default_quickstart_prints(quickstart):
    # README.md's quickstart: "python examples/quickstart.py   # prints max |x - x_ref| (N mm)",
    # the default form (the shipped SSP in fmpy), which prints the error to the micrometre.
    readme = (ROOT / "README.md").read_text()
    quoted = re.search(r"examples/quickstart\.py +# prints max \|x - x_ref\| \(([0-9.]+) mm\)", readme)
    assert quoted, "README.md: the quickstart line with its max |x - x_ref| is gone"
    r = quickstart.run_ssp()
    assert quoted.group(1) == f"{1e3 * np.abs(r['x'] - r['x_ref']).max():.2f}"
