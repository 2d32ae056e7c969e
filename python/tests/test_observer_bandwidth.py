"""observerBandwidth on KesoAsmc, FMI 3.0 and 2.0: one knob in rad/s that sets the KESO's
Q/R = omega^8 / b^2 (the geometric mean of the four observer pole magnitudes is omega), and
whichever of observerBandwidth and Q, R was set last wins."""
import pathlib

import numpy as np
import pytest

from keso_asmc.fmus import FmuArchive, Instance, Workdir

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMUS = ["KesoAsmc.fmu", "KesoAsmc-fmi2.fmu"]


def calculated(fmu, sets):
    path = ROOT / "dist" / fmu
    if not path.exists():
        pytest.skip(f"dist/{fmu} missing: cargo run --release -p xtask -- fmu")
    with Workdir() as workdir:
        f = Instance(FmuArchive.load(path, workdir, "controller"), "controller")
        try:
            for name, value in sets:
                f.set_parameters({name: value})
            f.start(0.0)
            names = ["a1", "a2", "b", "L1", "L2", "L3", "L4", "observerBandwidth", "Q", "R"]
            return dict(zip(names, f.get(names)))
        finally:
            f.free()


def pole_geometric_mean(g):
    a = np.array([[-g["L1"], 1, 0, 0], [-g["L2"], 0, 1, 0], [-g["L3"], g["a1"], g["a2"], g["b"]], [-g["L4"], 0, 0, 0]])
    p = np.linalg.eigvals(a)
    assert np.all(p.real < 0), p
    return float(np.prod(np.abs(p)) ** 0.25)


@pytest.mark.parametrize("fmu", FMUS)
@pytest.mark.parametrize("bandwidth", [15.0, 40.0, 120.0])
def test_the_bandwidth_is_the_geometric_mean_of_the_observer_poles(fmu, bandwidth):
    g = calculated(fmu, [("observerBandwidth", bandwidth)])
    assert pole_geometric_mean(g) == pytest.approx(bandwidth, rel=1e-6)
    # Q/R = omega^8 / b^2, and L4 = sqrt(Q/R) for the KESO.
    assert g["L4"] ** 2 == pytest.approx(bandwidth ** 8 / g["b"] ** 2, rel=1e-6)
    assert g["observerBandwidth"] == bandwidth


@pytest.mark.parametrize("fmu", FMUS)
def test_whichever_was_set_last_wins(fmu):
    by_q = calculated(fmu, [("observerBandwidth", 40.0), ("Q", 0.46)])  # Q set back to its start value
    default = calculated(fmu, [])
    assert by_q["observerBandwidth"] == 0.0
    assert [by_q[f"L{i}"] for i in range(1, 5)] == [default[f"L{i}"] for i in range(1, 5)]
    by_bandwidth = calculated(fmu, [("Q", 5.0), ("observerBandwidth", 40.0)])
    assert pole_geometric_mean(by_bandwidth) == pytest.approx(40.0, rel=1e-6)


def test_fmi3_and_fmi2_give_the_same_gains():
    a = calculated(FMUS[0], [("observerBandwidth", 40.0)])
    b = calculated(FMUS[1], [("observerBandwidth", 40.0)])
    assert [a[f"L{i}"] for i in range(1, 5)] == [b[f"L{i}"] for i in range(1, 5)]
