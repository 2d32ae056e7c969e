"""The plant-scenario mechanism and the scorecard function, without co-simulation (synthetic
summaries); the scorecard on the real runs is tested in test_paper_findings.py."""
import copy
import re

import pytest

from keso_asmc.paper import __main__ as cli
from keso_asmc.paper import report, scenarios, scorecard
from keso_asmc.cosim import RunSpec
from keso_asmc.paper.experiments import KS_CAP, specs_for
from keso_asmc.fmus import ROOT

# ---------------------------------------------------------------------------------------
# Scenarios
# ---------------------------------------------------------------------------------------


def test_the_default_scenario_is_the_fmus_defaults():
    assert scenarios.DEFAULT == "calibrated" and scenarios.parameters("calibrated") == {}


def test_the_long_rope_scenario_spells_out_the_plant_before_the_calibration():
    """PlantParameters::long_rope(): every value that differs from the calibrated default."""
    p = scenarios.parameters("long-rope")
    assert p == scenarios.LONG_ROPE and p["carriageMass"] == 200.0 and p["loadMass"] == 1100.0
    assert p["ropeStiffness"] == 1e6 and p["ropePickupPosition"] == 0.02 and p["floorStiffness"] == 5e6


def test_every_scenario_parameter_is_an_ehaplant_variable():
    toml = (ROOT / "fmus" / "EhaPlant" / "EhaPlant.toml").read_text()
    names = set(re.findall(r'^name = "([^"]+)"', toml, re.M))
    for name, params in scenarios.SCENARIOS.items():
        assert set(params) <= names, (name, set(params) - names)


def test_the_no_rope_scenario_keeps_the_mass_and_the_static_load_of_the_hanging_load():
    """1300 kg in one body; the net weight along +x is the long-rope plant's with the load hanging:
    carriage 200 kg along +x, load 1100 kg against it."""
    p = scenarios.parameters("no-rope")
    assert p["loadMass"] == 0.0 and p["carriageMass"] == 1300.0
    assert p["carriageMass"] * p["carriageGravityFactor"] == pytest.approx(200.0 - 1100.0)
    assert -1.0 <= p["carriageGravityFactor"] <= 1.0


def test_apply_lays_the_scenario_under_the_overrides_and_the_runs_own_parameters():
    spec = RunSpec("k", "label", 1.0, plant={"initialPosition": 0.08, "loadMass": 5.0})
    (got,) = scenarios.apply([spec], "no-rope", {"loadMass": 7.0, "carriageMass": 999.0, "maxStep": 1e-6})
    assert got.plant["initialPosition"] == 0.08  # the run's own
    assert got.plant["loadMass"] == 5.0  # the run's own beats the override and the scenario
    assert got.plant["carriageMass"] == 999.0  # the override beats the scenario
    assert got.plant["carriageGravityFactor"] == scenarios.SCENARIOS["no-rope"]["carriageGravityFactor"]
    assert got.plant["maxStep"] == 1e-6
    assert spec.plant == {"initialPosition": 0.08, "loadMass": 5.0}  # not mutated
    assert scenarios.apply([spec], "calibrated")[0] == spec


def test_an_unknown_scenario_is_refused_with_the_known_names():
    with pytest.raises(KeyError, match="no-rope"):
        scenarios.parameters("short-rope")
    with pytest.raises(SystemExit):
        cli.main(["all", "--scenario", "short-rope"])


def test_scenarios_and_plant_overrides_are_refused_with_fingerprint():
    for option in (["--scenario", "no-rope"], ["--plant", "loadMass=0"]):
        with pytest.raises(SystemExit):
            cli.main(["fingerprint", *option])


def test_doc_rendering_is_not_a_subcommand_of_the_main_job():
    # python -m keso_asmc.docgen experiments / page-numbers renders the experiments page
    for experiment in ("readme", "page-numbers"):
        with pytest.raises(SystemExit):
            cli.main([experiment])


def test_the_golden_runs_are_the_three_of_section_iv_without_the_start_offset_runs():
    golden = {s.key for s in specs_for("golden")}
    everything = {s.key for s in specs_for("all")}
    assert golden < everything and {s.key for s in specs_for("startup")} == everything - golden
    assert all("initialPosition" not in s.plant for s in specs_for("golden"))


# ---------------------------------------------------------------------------------------
# Scorecard
# ---------------------------------------------------------------------------------------


def _obs(x1, x2=0.01, x3=0.5, hp=(0.001, 0.2, 0.005)):
    return {"x1": (x1, 0.0), "x2": (x2, 0.0), "x3": (x3, 0.0), "x2_hat": hp[0], "x3_hat": hp[1], "d_hat": hp[2]}


def synthetic():
    """A summary on which every finding of the paper holds (the paper's own orderings)."""
    return {
        "observers": {
            "B.clean.K1": _obs(0.07), "B.clean.LESO": _obs(0.001),
            "B.noisy.K1": _obs(0.09, 0.002, 0.05), "B.noisy.K2": _obs(0.43, 0.005, 0.05, (0.0009, 0.19, 0.001)),
            "B.noisy.LESO": _obs(0.15, 0.02, 1.2, (0.02, 1.5, 0.6)),
            "B.noisy.LPF10": _obs(9.0, hp=(0.002, 0.3, 0.07)), "B.noisy.LPF25": _obs(3.6, hp=(0.005, 0.45, 0.17)),
        },
        "switching": {
            "C.SMC200": {"max_e": 0.89, "max_ks": 200, "swaps": [11.1, 14.1], "ks_at_swaps": [200, 200]},
            "C.SMC500": {"max_e": 0.12, "max_ks": 500, "swaps": [11.1, 14.1], "ks_at_swaps": [500, 500]},
            "C.ASMC": {"max_e": 0.04, "max_ks": 749, "swaps": [11.1, 14.1], "ks_at_swaps": [749, 600]},
        },
        # IV.C with the FMU's defaults: the paper's numbers again.
        "switching-defaults": {
            "C.defaults.SMC200": {"max_e": 0.89, "max_ks": 200, "swaps": [11.1, 14.1], "ks_at_swaps": [200, 200]},
            "C.defaults.SMC500": {"max_e": 0.12, "max_ks": 500, "swaps": [11.1, 14.1], "ks_at_swaps": [500, 500]},
            "C.defaults.ASMC": {"max_e": 0.04, "max_ks": 749, "swaps": [11.1, 14.1], "ks_at_swaps": [749, 600]},
        },
        "closed-loop": {
            "D.ASMC": {"MAAE": 35.0, "MAE": 0.83, "IAE": 8.27, "u_noise": 0.03},
            "D.SMC": {"MAAE": 40.5, "MAE": 1.13, "IAE": 11.29, "u_noise": 0.06},
            "D.PID": {"MAAE": 50.4, "MAE": 4.66, "IAE": 46.64, "u_noise": 0.2},
            "D1": {"max_e": 1.03, "x1_amp": 0.77, "max_ks": 404, "corr_e_x1err": -0.95},
        },
        "startup": {
            "S.ASMC": {"MAAE": 80, "MAE": 1.0, "IAE": 10.0, "max_ks": KS_CAP, "t_max_ks": 0.01, "e0": 80, "t_cap": 0.05},
            "S.SMC": {"MAAE": 80, "MAE": 1.2, "IAE": 12.0, "max_ks": 500, "t_max_ks": 0.0, "e0": 80, "t_cap": 0.0},
            "S.PID": {"MAAE": 80, "MAE": 7.0, "IAE": 70.0, "max_ks": 0, "t_max_ks": 0.0, "e0": 80, "t_cap": 0.0},
            "S.ASMC.large": {"MAAE": 400, "MAE": 9.0, "IAE": 90.0, "max_ks": KS_CAP, "t_max_ks": 0.01, "e0": 400,
                             "t_cap": 0.2},
        },
    }


def test_every_finding_holds_on_the_papers_own_numbers():
    rows = scorecard.rows(synthetic())
    assert [r.id for r in rows if not r.holds] == []
    assert len({r.id for r in rows}) == len(rows)


def test_the_row_ids_are_the_expected_tables():
    ids = [r.id for r in scorecard.rows(synthetic())]
    for name, verdicts in scorecard.EXPECTED.items():
        assert list(verdicts) == ids, name


@pytest.mark.parametrize("row_id, change", [
    ("T3.order.MAE", lambda s: s["closed-loop"]["D.SMC"].update(MAE=0.80)),
    ("T3.order.IAE", lambda s: s["closed-loop"]["D.PID"].update(IAE=10.0)),
    ("T3.order.MAAE", lambda s: s["closed-loop"]["D.ASMC"].update(MAAE=45.0)),
    ("F8.order", lambda s: s["switching"]["C.ASMC"].update(max_e=0.2)),
    ("F8.order.defaults", lambda s: s["switching-defaults"]["C.defaults.ASMC"].update(max_e=0.2)),
    ("F9.peak", lambda s: s["switching"]["C.ASMC"].update(ks_at_swaps=[480, 490])),
    ("F9.peak", lambda s: s["switching"]["C.ASMC"].update(swaps=[], ks_at_swaps=[])),
    ("F10.mirror", lambda s: s["closed-loop"]["D1"].update(corr_e_x1err=-0.2)),
    ("F14.u_noise", lambda s: s["closed-loop"]["D.PID"].update(u_noise=0.05)),
    ("F7.cutoff", lambda s: s["observers"]["B.noisy.LPF10"].update(x1=(1.0, 0.0))),
    ("T2.noisy.best", lambda s: s["observers"]["B.noisy.LESO"].update(x1=(0.05, 0.0))),
    ("T2.clean.x1", lambda s: s["observers"]["B.clean.LESO"].update(x1=(0.1, 0.0))),
    ("D2.cap", lambda s: s["startup"]["S.ASMC"].update(max_ks=2500.0)),
    ("D2.cap.large", lambda s: s["startup"]["S.ASMC.large"].update(max_ks=7900.0)),
    ("S.order.IAE", lambda s: s["startup"]["S.SMC"].update(IAE=9.0)),
    ("F12.ks_lower", lambda s: s["closed-loop"]["D1"].update(max_ks=800)),
])
def test_a_broken_finding_turns_its_row_and_only_its_row(row_id, change):
    s = copy.deepcopy(synthetic())
    change(s)
    failing = [r.id for r in scorecard.rows(s) if not r.holds]
    assert failing == [row_id]


def test_rows_of_experiments_that_did_not_run_are_not_run():
    s = synthetic()
    del s["startup"]
    rows = {r.id: r for r in scorecard.rows(s)}
    assert rows["D2.cap"].holds is None and rows["D2.cap"].ours == "not run"
    assert rows["F8.order"].holds is True


def test_the_table_has_a_column_per_scenario_and_the_verdicts():
    good, bad = synthetic(), copy.deepcopy(synthetic())
    bad["closed-loop"]["D.SMC"]["MAE"] = 0.5
    text = scorecard.table({"a": good, "b": bad})
    assert text.splitlines()[0].endswith("| a | b |")
    line = next(l for l in text.splitlines() if l.startswith("| MAE: KESO-ASMC"))
    assert "**holds**" in line.split(" | ")[-2] and "**does NOT hold**" in line.split(" | ")[-1]
    assert len(text.splitlines()) == 2 + len(scorecard.rows(good))


def test_the_report_puts_the_scorecard_first(tmp_path):
    s = {k: v for k, v in synthetic().items() if k in ("closed-loop", "startup")}  # the report's text needs all keys
    path = report.write_scenarios({"long-rope": s}, {"long-rope": {}}, tmp_path)
    text = path.read_text()
    assert text.index("## Scorecard") < text.index("## IV.D") < text.index("## IV.D.2")
    assert scorecard.table({"long-rope": s}) in text and "not run" in text
