"""The PID tuning procedure (keso_asmc/paper/pidtune.py) on synthetic signals: the oscillation
test, the period, the Ziegler-Nichols rules and the coordinate search (on a stand-in cost)."""
import numpy as np
import pytest

from keso_asmc.paper import pidtune


def dwell_signal(amplitude_late, amplitude_early=1.0, period=0.025, creep=0.0):
    t = np.arange(0, 3.0, 1e-3)
    mid = 0.5 * sum(pidtune.DWELL)
    amp = np.where(t < mid, amplitude_early, amplitude_late)
    return {"t": t, "v": amp * np.sin(2 * np.pi * t / period) + creep * np.exp(-t)}


def test_a_sustained_oscillation_is_recognised_and_a_decaying_one_is_not():
    assert pidtune.sustained(dwell_signal(1.0))
    assert not pidtune.sustained(dwell_signal(0.5))


def test_a_slow_creep_without_oscillation_is_not_sustained():
    t = np.arange(0, 3.0, 1e-3)
    assert not pidtune.sustained({"t": t, "v": np.exp(-0.5 * t)})


def test_the_period_is_measured_from_the_zero_crossings():
    assert pidtune._period(dwell_signal(1.0, period=0.024)) == pytest.approx(0.024, rel=0.05)


def test_ziegler_nichols_closed_loop_rules():
    g = pidtune.ziegler_nichols(1000.0, 0.02)
    assert g == pytest.approx({"k_p": 600.0, "k_i": 60000.0, "k_d": 1.5})


def test_the_refinement_walks_downhill_and_is_deterministic(monkeypatch):
    target = {"k_p": 100.0, "k_i": 5000.0, "k_d": 1.0}

    def fake(gain_sets, plant, jobs):  # noqa: ARG001
        return [{"MAAE": 0.0, "MAE": 0.0, "u_noise": 0.0,
                 "IAE": sum(np.log(g[k] / target[k]) ** 2 for k in target)} for g in gain_sets]

    monkeypatch.setattr(pidtune, "table3_iae", fake)
    start = {"k_p": 800.0, "k_i": 5000.0 / 16, "k_d": 1.0}
    a = pidtune.refine(start, log=lambda line: None)
    b = pidtune.refine(start, log=lambda line: None)
    assert a == b
    assert a[0] == pytest.approx(target) and a[1]["IAE"] < 1e-20


def test_the_noise_bound_penalises_only_above_the_bound():
    m = {"IAE": 2.0, "u_noise": 0.1}
    assert pidtune.cost(m) == 2.0 and pidtune.cost(m, 0.2) == 2.0
    assert pidtune.cost(m, 0.05) == pytest.approx(8.0)
