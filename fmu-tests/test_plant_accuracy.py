"""The plant's default integrator (integrator = DormandPrince45, tolerance 1e-7) against the
fixed-step RK4 reference (integrator = RK4, maxStep = 10 us) over every run of the main job
(`python -m eha_experiments all`): x within 1 um, p_A and p_B within 0.01 MPa at every
communication point.

Some runs of the main job are not converged to that bound in the reference itself: the
known-state sliding-mode loops of IV.B and IV.C (the law fed the plant's true x, v and a)
amplify any difference from the rope pick-up on, so that RK4 at 5 us already differs from RK4 at
10 us by up to 0.3 mm and 0.15 MPa (measured). No integrator other than the 10 us RK4 itself can
stay within 1 um of it there; for those runs the test asks what the RK4 family achieves: a
deviation within twice the larger of the 5 us and the 2.5 us RK4's from the 10 us one (on the
calibrated plant the KESO-ASMC start from an 80 mm offset differs by 7.7 um at 5 us and 10.6 um
at 2.5 us: RK4 itself is not converging there, and the default integrator differs by 19.8 um,
11 um from the 2.5 us RK4). The paper's closed loops (IV.D) are converged, and must be among the
runs held to the bound.
"""
import dataclasses

import numpy as np
import pytest

from eha_experiments.cosim import run_all
from eha_experiments.experiments import specs_for

BOUND = {"x": 1e-6, "p_A": 1e4, "p_B": 1e4}  # [m], [Pa], [Pa]
RK4 = {"integrator": "RK4"}
RK4_HALF = {"integrator": "RK4", "maxStep": 5e-6}
RK4_QUARTER = {"integrator": "RK4", "maxStep": 2.5e-6}


def run(plant, keys=None):
    specs = [dataclasses.replace(s, plant={**plant, **s.plant}) for s in specs_for("all")]
    if keys is not None:
        specs = [s for s in specs if s.key in keys or any(k in keys for k, _ in s.observers)]
    return run_all(specs, progress=lambda line: None)


@pytest.fixture(scope="module")
def runs():
    return run({}), run(RK4), run(RK4_HALF)


def deviation(a, b):
    return {k: float(np.max(np.abs(a[k] - b[k]))) for k in BOUND}


def within(dev, bound):
    return all(dev[k] <= bound[k] for k in BOUND)


def test_the_default_integrator_stays_within_1_um_and_0_01_mpa_of_the_10_us_rk4(runs):
    default, rk4, half = runs
    assert default.keys() == rk4.keys() == half.keys()
    converged = []
    lines = []
    loose = [key for key in sorted(default) if not within(deviation(half[key], rk4[key]), BOUND)]
    quarter = run(RK4_QUARTER, set(loose)) if loose else {}
    for key in sorted(default):
        dev = deviation(default[key], rk4[key])
        spread = deviation(half[key], rk4[key])
        held = within(spread, BOUND)
        lines.append(f"{key:<16} default - RK4: x {dev['x']:.2e} m, p_A {dev['p_A']:.2e} Pa, p_B {dev['p_B']:.2e} Pa;"
                     f" RK4 5 us - RK4: x {spread['x']:.2e} m, p_A {spread['p_A']:.2e} Pa, p_B {spread['p_B']:.2e} Pa"
                     f" ({'converged' if held else 'NOT converged'})")
        if held:
            converged.append(key)
            assert within(dev, BOUND), lines[-1]
        else:
            q = deviation(quarter[key], rk4[key])
            spread = {k: max(spread[k], q[k]) for k in BOUND}
            lines[-1] += f"; RK4 2.5 us - RK4: x {q['x']:.2e} m"
            assert within(dev, {k: 2 * spread[k] for k in BOUND}), lines[-1]
    print("\n" + "\n".join(lines))
    # The paper's closed loops are held to the bound, not excused.
    assert {"D.ASMC", "D.SMC", "D.PID"} <= set(converged), converged
