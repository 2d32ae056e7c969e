"""The plant's default integrator (integrator = DormandPrince45, tolerance 1e-9) against the
fixed-step RK4 reference (integrator = RK4, maxStep = 10 us) over every run of the main job
(`python -m keso_asmc.paper all`): x within 1 um, p_A and p_B within 0.01 MPa at every
communication point.

Two questions, two tests. The integrator's own accuracy: the plant FMU alone, replaying the
command sequence u(t_k) that reached the plant in each RK4 run, must stay within the bound in
EVERY run (nothing excused). The closed loops: the paper's loops (IV.D; KESO-ASMC with the
defaults' sgn excepted, see the test) are converged (RK4 at 5 us agrees with RK4 at 10 us within
the bound) and must stay within it too; the known-state
sliding-mode loops of IV.B and IV.C (the law fed the plant's true x, v and a) amplify any
difference from the rope pick-up on, so that RK4 at 5 us already differs from RK4 at 10 us by
tenths of a millimetre there (measured): no integrator other than the 10 us RK4 itself could stay within
1 um of it in those loops, and the replay shows that the difference is the loop's, not the
integration's. For them the closed-loop test only checks that they really are not converged
(the excuse is measured, not assumed) and that the default's deviation is of the order of the
reference's own (within 4x what halving RK4's step changes): the integration accuracy is the
replay test's. `pytest -s` prints every run's deviations.
"""
import dataclasses

import numpy as np
import pytest

from keso_asmc.cosim import Archives, run_all
from keso_asmc.paper.experiments import specs_for
from keso_asmc.fmus import Instance, Workdir

BOUND = {"x": 1e-6, "p_A": 1e4, "p_B": 1e4}  # [m], [Pa], [Pa]
RK4 = {"integrator": "RK4"}
RK4_HALF = {"integrator": "RK4", "maxStep": 5e-6}


def with_plant(plant):
    return [dataclasses.replace(s, plant={**plant, **s.plant}) for s in specs_for("all")]


def run(plant):
    return run_all(with_plant(plant), progress=lambda line: None)


def replay(archives, spec, u, h):
    """The plant FMU alone driven by the command sequence `u` (u[k] over [t_k, t_k+1)):
    x, p_A, p_B at every t_k."""
    plant = Instance(archives.plant, "plant")
    try:
        plant.set_parameters({"noiseEnabled": spec.noise, **spec.plant})
        plant.start(0.0)
        read, write_u, step = plant.float_reader(list(BOUND)), plant.float_writer(["u"]), plant.stepper()
        rec = np.empty((len(u), len(BOUND)))
        for k, uk in enumerate(u):
            rec[k] = read()
            write_u((uk,))
            step(k * h, h)
        return {name: rec[:, i] for i, name in enumerate(BOUND)}
    finally:
        plant.free()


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
            assert within(dev, {k: 4 * spread[k] for k in BOUND}), lines[-1]
    print("\n" + "\n".join(lines))
    # The paper's closed loops are held to the bound, not excused; but KESO-ASMC with the
    # defaults (sgn, switching every sample on the noisy measurement) amplifies bit-level
    # differences like the known-state loops (measured: RK4 at 5 us differs from RK4 at 10 us
    # by 16 um there, while the default is within 0.03 um of the 10 us RK4), so only its
    # Legacy-preset run (0.5 m/s2 layer) is required to converge; the replay test holds the
    # integration itself to the bound in every run.
    assert {"D.ASMC.legacy", "D.SMC", "D.PID"} <= set(converged), converged


def test_replaying_each_runs_commands_the_default_integrator_stays_within_1_um_and_0_01_mpa_of_rk4(runs):
    # Every run, the non-converged closed loops included: with the loop opened (the same
    # u(t_k) for both integrators) what remains is the integration error alone.
    _default, rk4, _half = runs
    default_specs = {s.key: s for s in with_plant({})}
    rk4_specs = {s.key: s for s in with_plant(RK4)}
    lines = []
    with Workdir() as workdir:
        archives = Archives(workdir)
        for spec in rk4_specs.values():
            # An observer comparison's members share the run's plant and u: take the first.
            key = spec.observers[0][0] if spec.observers else spec.key
            u, h = rk4[key]["u"], float(rk4[key]["Ts"])
            reference = replay(archives, spec, u, h)
            assert np.array_equal(reference["x"], rk4[key]["x"]), f"{key}: the RK4 replay does not repeat its run"
            dev = deviation(replay(archives, default_specs[spec.key], u, h), reference)
            lines.append(f"{spec.key:<16} replayed: x {dev['x']:.2e} m, p_A {dev['p_A']:.2e} Pa, p_B {dev['p_B']:.2e} Pa")
            assert within(dev, BOUND), lines[-1]
    print("\n" + "\n".join(lines))
    assert len(lines) == len(rk4_specs) >= 7, lines
