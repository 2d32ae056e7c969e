"""The findings of Lao & Chen (2024), Section IV, checked on our plant by co-simulating the
FMUs (KesoAsmc.fmu, EhaPlant.fmu, TrapezoidReference.fmu) with keso_asmc.paper.

Every run of Section IV is simulated once per session (two worker processes) and shared by the
tests. Where our plant does not show what the paper reports, the test says so and is marked
xfail(strict=True) with the measured numbers, so that it turns red the day the finding starts
to hold (then drop the mark). Absolute bounds are measured values with a stated margin; see the
docstring of each.
"""
import os
import pathlib
import re
import subprocess

import pytest

from keso_asmc import docgen
from keso_asmc.paper import experiments, experimentspage, scenarios, scorecard, tables
from keso_asmc.fmus import ROOT
from keso_asmc.cosim import MissingFmu, run_all
from keso_asmc.paper.experiments import CYCLE, LAST_TWO, pressure_swaps, specs_for, summarize


@pytest.fixture(scope="session")
def results():
    try:
        return run_all(specs_for("all"), jobs=2, progress=lambda line: None)
    except MissingFmu as exc:
        pytest.fail(str(exc))


@pytest.fixture(scope="session")
def summary(results):
    return summarize(results)


@pytest.fixture(scope="session")
def summaries(summary):
    """{scenario: summary} of every plant scenario; the default one is `summary` (its plant
    parameters are the FMU's defaults), the others are run here."""
    out = {}
    for name in scenarios.SCENARIOS:
        if name == scenarios.DEFAULT:
            out[name] = summary
            continue
        try:
            res = run_all(scenarios.apply(specs_for("all"), name), jobs=2, progress=lambda line: None)
        except MissingFmu as exc:
            pytest.fail(str(exc))
        out[name] = summarize(res)
    return out


@pytest.fixture(scope="session")
def obs(summary):
    return summary["observers"]


@pytest.fixture(scope="session")
def sw(summary):
    return summary["switching"]


@pytest.fixture(scope="session")
def cl(summary):
    return summary["closed-loop"]


# ----------------------------------------------------------------------------------------
# Preconditions: the runs are what the experiments claim they are
# ----------------------------------------------------------------------------------------


def test_the_chambers_swap_four_times_per_cycle_in_the_known_state_runs(results):
    """IV.C's disturbance on the calibrated plant: p_L changes sign four times in each of the four
    5 s cycles (start of the rise, start of the fall, twice at the set-down on the buffer; the
    long-rope plant swaps twice, at the pick-up and the landing)."""
    swaps = pressure_swaps(results["C.ASMC"])
    per_cycle = [sum(1 for t in swaps if c * CYCLE <= t < (c + 1) * CYCLE) for c in range(4)]
    assert per_cycle == [4, 4, 4, 4], swaps


def test_noise_is_on_exactly_in_the_noisy_runs(results):
    """y = x in the noise-free runs; with noise std(y - x) is about sqrt(1e-7) = 0.32 mm."""
    import numpy as np

    assert np.array_equal(results["B.clean.K1"]["y"], results["B.clean.K1"]["x"])
    noise = results["B.noisy.K1"]["y"] - results["B.noisy.K1"]["x"]
    assert 0.9 * 1e-7**0.5 < np.std(noise) < 1.2 * 1e-7**0.5


# ----------------------------------------------------------------------------------------
# IV.B observers (Table 2, Figs. 4-7)
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("estimate", ["x2_hat", "x3_hat", "d_hat"])
def test_leso_passes_far_more_measurement_noise_than_keso_k1(obs, estimate):
    """Fig. 6 vs Fig. 7: high-gain LESO (w0 = 100) amplifies the measurement noise that KESO
    (K1) filters. 'Far more': at least 5 times the high-pass std (20 ms moving average removed).
    Measured with the known-state ASMC driving the plant: 18x (x2_hat), 5.3x (x3_hat), 109x
    (d_hat). x3_hat's margin is the thin one: KESO's x3_hat carries the true acceleration's own
    high-frequency content (the driving law's command, present without noise too), see
    test_keso_k2_is_smoother_than_k1_but_has_the_larger_position_error."""
    leso, keso = obs["B.noisy.LESO"][estimate], obs["B.noisy.K1"][estimate]
    assert leso > 5 * keso, (leso, keso)


def test_leso_velocity_and_acceleration_errors_grow_with_noise_more_than_keso_k1s(obs):
    """Table 2: with noise LESO's mean x2 and x3 errors exceed KESO (K1)'s."""
    for state in ("x2", "x3"):
        assert obs["B.noisy.LESO"][state][0] > obs["B.noisy.K1"][state][0], state


def test_without_noise_leso_observes_position_more_accurately_than_keso(obs):
    """Table 2, first two rows: LESO's high gain gives the smaller x1 error without noise."""
    assert obs["B.clean.LESO"]["x1"][0] < obs["B.clean.K1"]["x1"][0]


def test_keso_k2_is_smoother_than_k1_but_has_the_larger_position_error(obs):
    """IV.B.2 on Fig. 7: the small gain K2 (R = 1e-7) filters white noise better (smaller
    high-pass std of d_hat, Fig. 7(d), and of x2_hat) but has the larger x1 observation error.
    Measured (noisy, known-state ASMC driving): d_hat 0.00066 against 0.0058 V, x2_hat 0.00102
    against 0.00110 m/s, x1 mean 0.72 against 0.28 mm. x3_hat is not asserted: its high-pass std
    is the same for both to three digits (0.256 m/s²) and hardly above K1's without noise
    (0.254): it follows the plant's true acceleration, whose high-pass std is 0.69 m/s² with and
    without noise since the known-state law's command itself has that content (high-pass std
    0.36 V), and both KESOs pass it through the model's b·u alike; the paper's Table 2 x3 errors of K1 and K2 are equal too (0.0527, 0.0520)."""
    k1, k2 = obs["B.noisy.K1"], obs["B.noisy.K2"]
    assert k2["d_hat"] < k1["d_hat"] and k2["x2_hat"] < k1["x2_hat"], (k2, k1)
    assert k2["x1"][0] > k1["x1"][0]


def test_all_observers_of_a_comparison_saw_the_same_input_u(results):
    """The paper feeds one y and one u to every observer: each observe-only instance got
    u_applied = the driver's u of the previous sample (0 at the first, where the plant's u
    starts), and its own u output repeats that value bitwise (the master also raises otherwise)."""
    import numpy as np

    for comparison in ("B.clean.", "B.noisy."):
        keys = [k for k in results if k.startswith(comparison)]
        assert len(keys) >= 3
        first = results[keys[0]]
        assert first["u_applied"][0] == 0.0
        assert np.array_equal(first["u_applied"][1:], first["u"][:-1])
        for k in keys:
            assert np.array_equal(results[k]["u_repeated"], first["u_applied"]), k
            assert np.array_equal(results[k]["u"], first["u"]) and np.array_equal(results[k]["y"], first["y"]), k


def test_the_observer_comparison_plant_moves_under_the_known_state_asmc(results):
    """IV.B: "the sliding mode controller assumes knowledge of system states, using observers
    solely for state observation". The noise-free comparison's plant motion is bitwise that of
    IV.C's known-state ASMC run (same law, K1 for d_hat), and the watching K1 instance holds
    bitwise the driver's own K1 estimates, so feeding u_applied one sample late is right."""
    import numpy as np

    clean = results["B.clean.K1"]
    assert np.array_equal(clean["x"], results["C.ASMC"]["x"]) and np.array_equal(clean["u"], results["C.ASMC"]["u"])
    for run in ("B.clean.K1", "B.noisy.K1"):
        r = results[run]
        for name in ("x1_hat", "x2_hat", "x3_hat", "d_hat"):
            assert np.array_equal(r[name], r[f"driver_{name}"]), (run, name)


def test_a_lower_prefilter_cutoff_filters_more_noise_but_lags_more(obs):
    """Fig. 7: LPF 10 Hz + LESO is less noisy than 25 Hz but has the larger x1 error (lag)."""
    f10, f25 = obs["B.noisy.LPF10"], obs["B.noisy.LPF25"]
    assert f10["x3_hat"] < f25["x3_hat"]
    assert f10["x1"][0] > f25["x1"][0]


# ----------------------------------------------------------------------------------------
# IV.C switching gain (Figs. 8, 9)
# ----------------------------------------------------------------------------------------


@pytest.mark.xfail(not scorecard.EXPECTED[scenarios.DEFAULT]["F9.peak"], strict=True,
                   reason="scorecard F9.peak: on the calibrated plant the uncertainty at the swaps stays "
                   "below 300 m/s^3, so k_s0 = |delta| + k_b stays below 500")
def test_the_adaptive_gain_rises_above_500_at_every_chamber_swap(sw):
    """Fig. 9: k_s goes past the fixed 500 within 0.3 s after each pressure transition."""
    asmc = sw["C.ASMC"]
    assert len(asmc["swaps"]) == 8  # four per cycle, cycles 3-4
    assert all(k > 500 for k in asmc["ks_at_swaps"]), asmc["ks_at_swaps"]


def test_the_adaptive_gain_falls_back_between_the_transitions(results):
    """Fig. 9: k_s is not stuck at its peak: in the top dwell, 1 s away from any swap, it is
    below half-way between the base gain k_b = 200 and its peak (measured with the paper's
    settings: at most 242 against a peak of 442; with sgn the estimate of (19) keeps k_s a little
    above k_b where the Legacy preset's layer let it fall to below half its peak), with the
    paper's settings and with the defaults."""
    import numpy as np

    k_b = 200.0
    for key in ("C.ASMC", "C.defaults.ASMC"):
        r = results[key]
        t = r["t"]
        quiet = (t >= 2 * CYCLE + 2.6) & (t < 2 * CYCLE + 2.9)  # top dwell of cycle 3 (2.5-3.0 s)
        peak = r["k_s"][(t >= LAST_TWO[0]) & (t < LAST_TWO[1])].max()
        assert np.max(r["k_s"][quiet]) - k_b < 0.5 * (peak - k_b), key


@pytest.mark.xfail(not scorecard.EXPECTED[scenarios.DEFAULT]["F8.order"], strict=True,
                   reason="scorecard F8.order: with the boundary layer a fixed k_s = 500 above the adaptive "
                   "gain tracks tighter (python -m keso_asmc.paper asmc-grid)")
def test_max_tracking_error_adaptive_le_fixed_500_le_fixed_200(sw):
    """Fig. 8: max |e| with the adaptive gain <= with k_s = 500 <= with k_s = 200."""
    e200, e500, ea = (sw[k]["max_e"] for k in ("C.SMC200", "C.SMC500", "C.ASMC"))
    assert ea <= e500 <= e200, (ea, e500, e200)


# ----------------------------------------------------------------------------------------
# IV.D closed loop with KESO (Table 3, Figs. 10-14)
# ----------------------------------------------------------------------------------------


def test_pid_mae_is_at_least_three_times_keso_asmcs(cl):
    """Table 3: 4.66 / 0.83 = 5.6 in the paper; the issue asks for at least 3."""
    assert cl["D.PID"]["MAE"] >= 3 * cl["D.ASMC"]["MAE"], (cl["D.PID"]["MAE"], cl["D.ASMC"]["MAE"])


def test_the_plain_rust_paper_closed_loop_gives_the_cosimulations_table_3_within_2_um(cl):
    """docs/src/experiments.md: `cargo run --release --example paper_closed_loop` (the plain-Rust
    IV.D.2 with the control core's defaults, i.e. the Legacy preset, crates/eha-plant/examples/
    paper_closed_loop.rs, no FMUs) "gives the same KESO-ASMC and PID rows within 0.002 mm (MAAE
    and MAE; IAE within 0.02 mm s)" as the main job's runs with preset = Legacy (KESO-ASMC) and
    the defaults (PID: no preset parameter reaches it): the tolerances are read from the page,
    the example's table (printed to the micrometre) is compared with the co-simulation's."""
    page = (ROOT / "docs" / "src" / "experiments.md").read_text()
    stated = re.search(r"gives the same KESO-ASMC and PID rows\s+within ([0-9.]+) mm \(MAAE and MAE; IAE\s+within ([0-9.]+) mm s\)", page)
    assert stated, "docs/src/experiments.md no longer states the paper_closed_loop agreement"
    tol, tol_iae = float(stated.group(1)), float(stated.group(2))
    out = subprocess.run(["cargo", "run", "--release", "-q", "-p", "eha-plant", "--example", "paper_closed_loop"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    rows = {line.split("|")[1].strip(): [float(x) for x in line.split("|")[2:5]]
            for line in out.splitlines() if line.startswith("| KESO") or line.startswith("| PID")}
    for key, name in (("D.ASMC.legacy", "KESO-ASMC"), ("D.PID", "PID")):
        maae, mae, iae = rows[name]
        c = cl[key]
        assert abs(maae - c["MAAE"]) <= tol and abs(mae - c["MAE"]) <= tol \
            and abs(iae - c["IAE"]) <= tol_iae, (name, (maae, mae, iae), (c["MAAE"], c["MAE"], c["IAE"]))


@pytest.mark.xfail(not scorecard.EXPECTED[scenarios.DEFAULT]["F14.u_noise"], strict=True,
                   reason="scorecard F14.u_noise: the defaults' sgn switches the full switching action every "
                   "sample, so KESO-ASMC's command is the busier one (the parameter page: the defaults' price)")
def test_pid_command_is_noisier_than_keso_asmcs(cl):
    """Fig. 14: PID's derivative term passes the measurement noise into u; KESO filters it.
    Measured as the std of the per-sample change of u over the first two cycles."""
    assert cl["D.PID"]["u_noise"] > 2 * cl["D.ASMC"]["u_noise"], (cl["D.PID"]["u_noise"], cl["D.ASMC"]["u_noise"])


def test_with_keso_in_the_loop_the_tracking_error_mirrors_the_observation_error(cl):
    """Fig. 10: the law puts x1_hat on the reference, so e = x1 - x_ref ~ -(x1_hat - x1)."""
    assert cl["D1"]["corr_e_x1err"] < -0.5, cl["D1"]["corr_e_x1err"]


def test_the_law_holds_the_estimated_not_the_true_sliding_variable_near_zero(results):
    """Fig. 11: s_hat stays close to zero while the true s fluctuates (a boundary layer set by
    the observation error, Remark 2): std(s_hat) below a quarter of std(s) over cycles 3-4."""
    import numpy as np

    from keso_asmc.paper.experiments import true_sliding_variable, window

    r = results["D.ASMC"]
    m = window(r, LAST_TWO)
    assert np.std(r["s_hat"][m]) < 0.25 * np.std(true_sliding_variable(r)[m])


def test_keso_asmc_meets_the_issues_targets_over_the_first_two_cycles(cl):
    """Issue 4's target for KESO-ASMC, noisy measurement, from start over two cycles:
    MAE <= 0.5 mm and IAE <= 5 mm s (the paper: 0.83 mm, 8.27 mm s)."""
    assert cl["D.ASMC"]["MAE"] <= 0.5 and cl["D.ASMC"]["IAE"] <= 5.0, cl["D.ASMC"]


# ----------------------------------------------------------------------------------------
# The scorecard (keso_asmc/paper/scorecard.py): one test per finding and plant scenario, strict
# xfail where scorecard.EXPECTED records that the finding does not hold there (the report's
# scorecard prints the same rows, so the two cannot drift apart)
# ----------------------------------------------------------------------------------------


def _scorecard_cases():
    for name, verdicts in scorecard.EXPECTED.items():
        for rid, holds in verdicts.items():
            marks = () if holds else (pytest.mark.xfail(
                strict=True, reason=f"does not hold on the {name} plant (scorecard.EXPECTED; measured: see the "
                "report's scorecard). Strict: when it starts to hold, set EXPECTED to True."),)
            yield pytest.param(name, rid, id=f"{name}-{rid}", marks=marks)


@pytest.mark.parametrize("scenario, row_id", list(_scorecard_cases()))
def test_scorecard_finding(summaries, scenario, row_id):
    row = {r.id: r for r in scorecard.rows(summaries[scenario])}[row_id]
    assert row.holds is True, f"{row.claim}: ours {row.ours}; paper {row.paper}"


def test_the_scorecard_has_a_verdict_for_every_row_of_every_scenario(summaries):
    """EXPECTED lists exactly the rows the scorecard computes, for exactly the scenarios, and every
    row was decided (none is `not run`)."""
    assert set(scorecard.EXPECTED) == set(scenarios.SCENARIOS)
    for name, summ in summaries.items():
        got = scorecard.rows(summ)
        assert [r.id for r in got] == list(scorecard.EXPECTED[name]), name
        assert all(r.holds is not None for r in got), [r.id for r in got if r.holds is None]


def test_the_no_rope_scenario_has_no_rope_and_no_chamber_swap(summaries, summary):
    """The scenarios reach the plant: without the rope the load pressure keeps its sign (no swap in
    IV.C's cycles 3-4), with it the chambers swap there: four times on the long-rope plant, eight
    on the calibrated default."""
    assert summaries["no-rope"]["switching"]["C.ASMC"]["swaps"] == []
    assert len(summaries["long-rope"]["switching"]["C.ASMC"]["swaps"]) == 4
    assert len(summary["switching"]["C.ASMC"]["swaps"]) == 8


def test_the_start_offset_runs_start_off_the_reference(results):
    """IV.D.2 start-up runs: e(0) is the offset (80 mm), the default runs start on the reference."""
    import numpy as np

    for key, *_ in experiments.STARTUP_RUNS:
        assert abs(results[key]["e"][0] - experiments.START_OFFSET) < 1e-3, key
    assert abs(results["D.ASMC"]["e"][0]) < 1e-3
    assert np.abs(results["S.ASMC"]["e"][-1000:]).max() < 0.01  # and it converges


# ----------------------------------------------------------------------------------------
# The docs' measured tables (docs/src/experiments.md) are what the code measures
# ----------------------------------------------------------------------------------------


def test_the_measured_tables_of_the_experiments_page_are_up_to_date(summary):
    """Regenerate with `python -m keso_asmc.docgen experiments --docs`."""
    assert docgen.apply([experimentspage.block(summary)], write=False) == [], \
        "docs/src/experiments.md: the measured tables are stale"


PAPER_TEXT = pathlib.Path(os.environ.get(
    "KESO_ASMC_PAPER", ROOT.parent / "shared" / "paper" / "lao-chen-2024-keso-asmc.txt"))


def _numbers(line):
    return [float(x) for x in re.findall(r"(?<![\w.])\d+\.\d+(?![\w.])", line)]


def test_the_papers_numbers_in_the_tables_are_the_papers_text():
    """The paper's values that every table and test compares with (experiments.PAPER_*) are
    read here from the paper's text itself: Table 2's five rows, Table 3's three, and the
    numbers the text of IV.B-IV.D gives (max errors, the gain peaks 749 and 404)."""
    if not PAPER_TEXT.is_file():
        pytest.skip(f"the paper's text is not at {PAPER_TEXT} (set KESO_ASMC_PAPER)")
    text = PAPER_TEXT.read_text(encoding="utf-8")
    t2 = text[text.index("TABLE 2."):text.index("D. POSITION TRACKING")]
    rows = [n for n in map(_numbers, t2.splitlines()) if len(n) == 6]
    keys = ["B.clean.K1", "B.clean.LESO", "B.noisy.K1", "B.noisy.K2", "B.noisy.LESO"]
    assert len(rows) == len(keys), rows
    for key, row in zip(keys, rows):
        p = experiments.PAPER_TABLE2[key]
        assert [p["x1"][0], p["x1"][1], p["x2"][0], p["x2"][1], p["x3"][0], p["x3"][1]] == row, key
    t3 = text[text.index("TABLE 3."):]
    for key, label in (("D.PID", "PID"), ("D.ASMC", "KESO-ASMC"), ("D.SMC", "KESO-SMC")):
        line = next(l for l in t3.splitlines() if l.strip().split("\t")[0].strip() == label)
        p = experiments.PAPER_TABLE3[key]
        assert _numbers(line) == [p["MAAE"], p["MAE"], p["IAE"]], (key, line)
    prose = " ".join(text.split())
    for phrase in (
        f"peak tracking error of {experiments.PAPER_SWITCHING['C.SMC200']} mm",
        f"maximum tracking error decrease to {experiments.PAPER_SWITCHING['C.SMC500']} mm",
        f"maximum tracking error to {experiments.PAPER_SWITCHING['C.ASMC']} mm",
        f"peak value of {experiments.PAPER_KS_PEAK:.0f}",
        f"maximum absolute value of e_1 is {experiments.PAPER_D1['max_e']} mm",
        f"the {experiments.PAPER_D1['x1_amp']} mm amplitude",
        f"reduced significantly to {experiments.PAPER_D1['max_ks']:.0f}",
        f"displacement observation error of {experiments.PAPER_X1_MAX['B.clean.K1']} mm",
        f"under the influence of noise is {experiments.PAPER_X1_MAX['B.noisy.LESO']} mm",
        f"observation error is {experiments.PAPER_X1_MAX['B.noisy.K1']} mm at K_1",
    ):
        assert phrase in prose, phrase


def test_the_tables_put_the_papers_numbers_beside_ours(summary):
    """Each paper value of experiments.PAPER_* (checked against the paper's text above) is
    printed in the tables beside ours."""
    text = tables.all_tables(summary)
    values = [experiments.PAPER_TABLE2["B.noisy.K1"]["x1"][0], experiments.PAPER_TABLE2["B.noisy.LESO"]["x3"][0],
              experiments.PAPER_TABLE3["D.PID"]["IAE"], experiments.PAPER_TABLE3["D.ASMC"]["IAE"]]
    for value in values:
        assert f"{value:.2f}" in text or f"{value:.4f}" in text, value
    assert f"{experiments.PAPER_SWITCHING['C.SMC200']:.2f}" in text
    assert f"{experiments.PAPER_KS_PEAK:.0f}" in text


# ----------------------------------------------------------------------------------------
# Absolute bounds on our plant (regression guards)
# ----------------------------------------------------------------------------------------
# Measured with the controller defaults on the calibrated default plant (issue 13) by
# `python -m keso_asmc.paper all`
# (the IV.B bound re-measured with the observe-only comparison driven by the known-state ASMC)
# (deterministic: fixed noise seed, bitwise-repeatable FMUs); each bound is the measured value
# plus about 20-30 % so that a legitimate retune passes and a real degradation does not.


def test_keso_asmc_start_transient_stays_below_2_mm(cl):
    """IV.D, first two cycles: MAAE measured 1.62 mm on the calibrated plant (the paper's 35 mm
    comes from its own start-up; ours starts at rest on the reference; long-rope plant: 4.46 mm)."""
    assert cl["D.ASMC"]["MAAE"] <= 2.0, cl["D.ASMC"]


def test_keso_asmc_steady_cycles_error_stays_below_2_1_mm(cl):
    """IV.D.1, cycles 3-4: max |e| measured 1.67 mm on the calibrated plant (long-rope: 4.45 mm)."""
    assert cl["D1"]["max_e"] <= 2.1, cl["D1"]


def test_known_state_asmc_error_at_the_chamber_swaps_stays_below_0_38_mm_and_0_1_mm_with_the_defaults(summary):
    """IV.C, cycles 3-4, calibrated plant (paper 0.04 mm): max |e| measured 0.304 mm with the
    paper's printed settings (preset = Paper; 0.216 mm with the Legacy preset's 0.5 m/s2 layer,
    the long-rope plant 5.73 mm), 0.081 mm with the FMU's defaults."""
    paper, defaults = summary["switching"]["C.ASMC"], summary["switching-defaults"]["C.defaults.ASMC"]
    assert paper["max_e"] <= 0.38, paper
    assert defaults["max_e"] <= 0.1, defaults


def test_keso_k1_position_observation_error_stays_below_0_09_and_0_155_mm(obs):
    """IV.B, mean |x1_hat - x1| measured 0.0735 mm without and 0.123 mm with noise on the
    calibrated plant, with the known-state ASMC driving the plant (long-rope plant: 0.250 and
    0.283 mm)."""
    assert obs["B.clean.K1"]["x1"][0] <= 0.09 and obs["B.noisy.K1"]["x1"][0] <= 0.155
