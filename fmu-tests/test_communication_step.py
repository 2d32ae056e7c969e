"""Communication step h against the controller's sample time Ts (issue 11), on the closed loop
of the three FMI 3.0 FMUs in fmpy (keso_asmc/paper/commstep.py; `python -m
keso_asmc.paper.commstep` prints the table of docs/src/guide/communication-step.md).

The design: h >= Ts runs one sample per communication step, discretized for the actual
interval; h < Ts keeps sampling on the Ts grid; Ts = 0 follows h. Every run with h != Ts
logs a warning; h = Ts logs none."""
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from keso_asmc.paper import commstep


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    return commstep._Loop(str(tmp_path_factory.mktemp("commstep")))


@pytest.fixture(scope="module")
def runs(loop):
    """{(h, Ts): Result} of commstep.CASES."""
    return {(h, ts): commstep.run(loop, h, ts) for h, ts in commstep.CASES}


def test_h_equal_to_ts_tracks_as_before_and_logs_no_warning(runs):
    r = runs[(1e-3, 1e-3)]
    # At h = Ts = 1 ms on the calibrated default plant with the controller's defaults (the
    # design study's D1): MAE 0.137 mm, max |e| 0.67 mm (the Legacy preset: 0.411 and 1.83 mm;
    # issue 11 measured 0.59 mm and 5.0 mm on the long-rope plant, the default then).
    assert r.mae == pytest.approx(0.137e-3, abs=0.01e-3)
    assert r.max_e == pytest.approx(0.67e-3, abs=0.05e-3)
    assert r.warnings == []


@pytest.mark.parametrize("ratio,bound", [(2, 1.5), (5, 3.0)])
def test_a_step_of_several_ts_tracks_within_the_issues_bound(runs, ratio, bound):
    base, r = runs[(1e-3, 1e-3)], runs[(ratio * 1e-3, 1e-3)]
    assert r.mae <= bound * base.mae, (r.mae, base.mae)
    assert not r.end_stop


# MAE bound relative to h = Ts for the steps near Ts.
@pytest.mark.parametrize("case,bound", [((10e-3, 1e-3), None), ((1e-3, 0.7e-3), 2.0), ((0.5e-3, 1e-3), 2.0)])
def test_ten_ts_and_a_ts_that_is_no_divisor_stay_stable_without_end_stop_contact(runs, case, bound):
    r = runs[case]
    assert not r.end_stop
    assert r.max_e < 10e-3, r.max_e  # the 1 m stroke tracked within 10 mm (before: 1100 mm)
    if bound is None:
        # 10 Ts with the defaults (sgn held for 10 ms): MAE 1.64 mm, 12 x h = Ts (the Legacy
        # preset's 0.5 m/s2 layer: 0.91 mm, 2.2 x); the guide says so and names the remedy below.
        assert r.mae < 2e-3, r.mae
    else:
        assert r.mae < bound * runs[(1e-3, 1e-3)].mae


def test_at_ten_ts_a_layer_following_the_interval_tracks_within_4_x_of_h_equal_to_ts(loop, runs):
    # boundaryLayerPeriods = 1: width k_s x interval, so the switching action scales with h
    # (measured MAE 0.476 mm at 10 ms against 0.136 mm at 1 ms).
    layer = {"boundaryLayerPeriods": 1.0}
    fine, coarse = (commstep.run(loop, h, 1e-3, controller=layer) for h in (1e-3, 10e-3))
    assert not coarse.end_stop
    assert coarse.mae < 4 * fine.mae, (coarse.mae, fine.mae)
    assert coarse.mae < 0.5 * runs[(10e-3, 1e-3)].mae


def test_every_run_with_h_other_than_ts_logs_a_warning_that_says_how_to_match(runs):
    for (h, ts), r in runs.items():
        if ts == 0 or h == ts:
            continue
        assert r.warnings, (h, ts)
        assert "differs from Ts" in r.warnings[0] or "shorter than Ts" in r.warnings[0]
        assert "Ts = 0" in r.warnings[0]


def test_ts_0_follows_the_step_bitwise_like_ts_at_a_step_of_several_ts(runs):
    for h in (2e-3, 10e-3):
        a, b = runs[(h, 0.0)], runs[(h, 1e-3)]
        assert np.array_equal(a.u, b.u) and np.array_equal(a.x, b.x)
    assert runs[(2e-3, 0.0)].warnings == []  # nothing to report
    # At 10 ms the default w_ref = 1000 rad/s (x h = 10 > 2) is lowered, with a warning (then
    # the advisor's observer-error warning: see the 10 Ts test above).
    w = runs[(10e-3, 0.0)].warnings[0]
    assert "`w_ref` = 1000" in w and "lowered to 200" in w


def test_a_ts_shorter_than_h_that_is_no_divisor_samples_at_h(runs):
    """Ts = 0.7 ms at h = 1 ms: one sample per step, discretized for 1 ms: bitwise the
    h = Ts = 1 ms run (only the warning differs)."""
    a, b = runs[(1e-3, 0.7e-3)], runs[(1e-3, 1e-3)]
    assert np.array_equal(a.u, b.u) and np.array_equal(a.x, b.x)
    assert "not a whole multiple" in a.warnings[0]


def test_ts_equal_to_h_does_not_warn(loop):
    r = commstep.run(loop, 2e-3, 2e-3)
    assert r.warnings == []
    assert np.array_equal(r.u, commstep.run(loop, 2e-3, 1e-3).u)


def test_a_differentiator_bandwidth_unworkable_at_ts_is_refused_naming_it(loop):
    """Ts = 10 ms with the default w_ref = 1000 rad/s: w_ref Ts = 10 > 2."""
    lines = []
    f, vr = loop.instance("controller", lambda env, status, cat, msg: lines.append(msg.decode()))
    try:
        f.setFloat64([vr["Ts"]], [10e-3])
        f.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException):
            f.exitInitializationMode()
    finally:
        f.freeInstance()
    assert any("w_ref" in m for m in lines), lines


def test_the_guide_tables_are_what_these_runs_give(runs, loop):
    # docs/src/guide/communication-step.md shows the tables of `python -m
    # keso_asmc.paper.commstep --docs`; the runs are deterministic, so they must match exactly.
    steps = commstep.table([runs[(h, ts)] for h, ts in commstep.CASES])
    bandwidths = commstep.bandwidth_table(commstep.bandwidth_runs(loop))
    problems = commstep.docgen.apply(commstep.doc_blocks(steps, bandwidths), write=False)
    assert problems == [], "stale: run `python -m keso_asmc.paper.commstep --docs`\n" + "\n".join(problems)


def test_the_guide_quotes_the_warning_of_the_5_ts_run_verbatim(runs):
    # docs/src/guide/communication-step.md, "The message": the block quote is the message the
    # h = 5 Ts run logs (its numbers included: 0.005 s, 5 > 2, 400 rad/s), word for word.
    page = commstep.PAGE.read_text()
    quote = page.split("## The message", 1)[1].split("\n\n")[2]
    quoted = " ".join(line.removeprefix(">").strip() for line in quote.splitlines())
    (logged,) = runs[(5e-3, 1e-3)].warnings
    assert quoted == " ".join(logged.split()), quoted
