"""What the tuner's report.md tells a user about a study: the baseline at the loop's current
values, why each infeasible trial is infeasible, a best value at its range's edge, units in the
tables, the FMUs' warnings per trial (the fmpy engine, which reads the FMUs' log), and the
Monte-Carlo report's caveat on a small sample."""
import json

import optuna

from keso_asmc.tuner import montecarlo, outputs, study, tune


def test_the_report_shows_the_baseline_the_edges_the_units_and_the_fmus_warnings(dist, small_study, runner, tmp_path):
    # The FMI 3.0 loop in fmpy (which reads the FMUs' log); advisorStroke = 0.5 m: the advisor
    # warns once the 1 m stroke passes 0.5 m (within 3 s). Then a best trial at the top of
    # lambda's range is added to the study.
    path = small_study(extra="[start]\ncontroller = { advisorStroke = 0.5 }\n")
    cfg = study.load_study(path, {"fmus": {"plant": str(dist / "EhaPlant.fmu")}, "engine": "fmpy", "stop_time": 3.0,
                                  "trials": 1, "batch": 1})
    runner.set_loop(cfg.loop)
    st = tune.tune(cfg, runner, None, "report", progress=False)
    (trial,) = st.get_trials(deepcopy=False)
    assert trial.user_attrs["fmu_warnings"] >= 1
    assert "advisor: `y`" in trial.user_attrs["first_fmu_warning"]
    st.add_trial(optuna.trial.create_trial(params={**trial.params, "lambda": 150.0}, distributions=trial.distributions,
                                           value=trial.value / 2, user_attrs=dict(trial.user_attrs)))
    text = open(outputs.report(st, cfg, str(tmp_path))).read()
    base = st.user_attrs["baseline"]
    assert base["cost"] > 0 and "MAE" in base["metrics"]
    assert "## Baseline: the loop's current values" in text and f"{base['cost']:.5g}" in text
    (row,) = [line for line in text.splitlines() if line.startswith("| `lambda")]
    assert "at the high edge of its range" in row
    (row,) = [line for line in text.splitlines() if line.startswith("| `R")]
    assert "edge" not in row
    assert "| MAE [mm] |" in text and "cost [mm s]" in text and "`lambda [1/s]`" in text
    assert "advisor: `y`" in text


def test_the_range_edge_flag():
    cfg = study.load_study(None, {"tune": {"lambda": "10:150:log", "R": "0:1"}})
    assert [outputs.at_edge(cfg, "lambda", x) for x in (10.0, 10.5, 40.0, 145.0)] == ["low", "low", "", "high"]
    assert [outputs.at_edge(cfg, "R", x) for x in (0.01, 0.5, 0.99)] == ["low", "", "high"]


def test_an_engine_without_the_fmus_log_says_the_warnings_are_not_counted(small_study, runner, tmp_path):
    cfg = study.load_study(small_study(), {"trials": 1, "batch": 1})
    runner.set_loop(cfg.loop)
    st = tune.tune(cfg, runner, None, "no-log", progress=False)
    text = open(outputs.report(st, cfg, str(tmp_path))).read()
    assert cfg.engine != "fmpy" and "warnings are not counted" in text


def test_an_infeasible_trial_says_why_in_the_trials_table(small_study, runner, tmp_path):
    # u_max = 1 V: the command saturates most of the time, every trial is infeasible.
    cfg = study.load_study(small_study(extra="[start]\ncontroller = { u_max = 1.0 }\n"), {"trials": 1, "batch": 1})
    runner.set_loop(cfg.loop)
    st = tune.tune(cfg, runner, None, "infeasible", progress=False)
    text = open(outputs.report(st, cfg, str(tmp_path))).read()
    (row,) = [line for line in text.splitlines() if line.startswith("| 0 |")]
    assert "| no |" in row and "u saturated" in row


def test_a_monte_carlo_report_of_few_runs_warns_that_its_correlations_are_chance(small_study, runner, tmp_path):
    cfg = study.load_study(small_study(), {})
    var_file = tmp_path / "v.toml"
    var_file.write_text('seed = 2\nsamples = 4\n[vary.mass]\ndist = "uniform"\nlow = 0.8\nhigh = 1.2\n'
                        'scale = ["loadMass"]\n')
    var = study.load_variations(str(var_file), cfg)
    runner.set_loop(cfg.loop)
    summary = montecarlo.run(cfg, var, runner, {}, 4, str(tmp_path / "mc"), progress=False)
    text = (tmp_path / "mc" / "report.md").read_text()
    assert summary["runs"] == 4 and "Caution: 4 runs" in text
    assert "| MAE [mm] |" in text
    json.dumps(summary, default=str)
