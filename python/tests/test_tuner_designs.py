"""Specification of `python -m keso_asmc.tuner family --designs FILE`: the design family file
(generated from eha_plant::designs; crates/eha-plant/tests/design_export.rs checks it against the
generator) is read with its split and its nominal parameters, the quick variant runs both spring
designs with the old and the new defaults on the FMU loop and reports the criteria, the
identification acceptance runs on a member, and the generated tables are what their JSON renders
to."""
import json
import math

import pytest

from keso_asmc import identify
from keso_asmc.tuner import family
from keso_asmc.tuner.__main__ import main


def test_the_designs_file_holds_the_studys_twelve_designs_with_a_third_held_out():
    members = family.load_designs()
    assert len(members) == 12
    held = [m.name for m in members if m.role == "held-out"]
    assert held == ["no-rope", "slow-motor-mid", "light-horizontal", "heavy-spring"]
    for m in members:
        # the file's a1, a2, b are those of its nominal parameters (eq. 4), as identify computes them
        for got, want in zip(identify.nominal(m.controller), (m.model["a1"], m.model["a2"], m.model["b"])):
            assert got == pytest.approx(want, rel=1e-9), m.name
        assert m.controller["u_max"] > 0
    springs = {m.name: m.plant for m in members if m.spring["stiffness"] > 0}
    assert set(springs) == {"spring", "heavy-spring"}
    for name, plant in springs.items():
        assert plant["springStiffness"] > 0, name  # the spring is a plant start value


def test_a_designs_file_with_a_bad_role_is_refused_naming_the_design(tmp_path):
    bad = tmp_path / "designs.toml"
    bad.write_text('[designs.x]\nrole = "test"\n[designs.x.controller]\nA_p = 1.0\n')
    with pytest.raises(family.FamilyError, match=r"designs\.x\.role"):
        family.load_designs(bad)


@pytest.fixture(scope="module")
def quick(dist, tmp_path_factory):
    out = tmp_path_factory.mktemp("designs")
    assert main(["family", "--designs", str(family.DESIGNS), "--quick", "--out", str(out), "--no-progress"]) == 0
    return family.load((out / "design-family.json").read_text())


def test_the_quick_run_compares_old_and_new_defaults_on_both_spring_designs(quick):
    assert [m["name"] for m in quick["members"]] == ["spring", "heavy-spring"]
    assert quick["runs"] == 2 * 2 * 6
    for name, sets in quick["rows"].items():
        for s in ("old", "new"):
            row = sets[s]
            assert not row["failed"], (name, s, row.get("errors"))
            for run in family.RUNS:
                assert math.isfinite(row[run]) and row[run] > 0, (name, s, run)
            assert row["fig8"] == (row["known_asmc"] < row["known_500"] < row["known_200"])
            assert row["table3"] == (row["noisy_asmc"] <= row["noisy_smc"])
    # the spring is in the plant: against it (2e5 N/m over 0.5 m) the fixed gain 500 with the old
    # defaults loses the position by millimetres (the design study: 55 mm over cycles 3-4), the
    # new defaults' adaptive gain holds it within a millimetre (0.13 mm there)
    assert quick["rows"]["spring"]["old"]["known_500"] > 5.0
    assert quick["rows"]["spring"]["new"]["known_asmc"] < 1.0
    held, train = quick["summary"]["held-out"], quick["summary"]["training"]
    assert (held["n"], train["n"]) == (1, 1)
    assert held["mae_ratio"] == pytest.approx(quick["rows"]["heavy-spring"]["new"]["noisy_asmc"]
                                              / quick["rows"]["heavy-spring"]["old"]["noisy_asmc"])
    table = family.render(quick)
    assert "| heavy-spring | held-out |" in table and "| spring | training |" in table


def test_the_identification_acceptance_runs_on_a_member(dist, tmp_path):
    assert main(["family", "--designs", str(family.DESIGNS), "--identify", "--members", "no-rope",
                 "--cycles", "0.5", "--out", str(tmp_path), "--no-progress"]) == 0
    d = family.load((tmp_path / "identify-family.json").read_text())
    row = d["rows"]["no-rope"]
    assert "error" not in row["fit"], row["fit"]
    # the rigid no-rope design is the nominal model plus friction: the fit is close to it
    assert row["fit"]["a1"] == pytest.approx(row["model"]["a1"], rel=0.2)
    assert row["fit"]["b"] == pytest.approx(row["model"]["b"], rel=0.2)
    assert math.isfinite(row["ratio"]) and row["passed"] == (row["ratio"] <= family.IDENTIFY_RATIO_TARGET)
    assert "| no-rope |" in family.render_identification(d)


@pytest.mark.parametrize("identify_block", [False, True])
def test_the_recorded_tables_are_what_their_json_renders_to(identify_block):
    _page, js, _make = family._page(identify_block)
    json.loads(js.read_text())  # the JSON the report reads
    assert family.check_docs(identify_block) == 0


def test_the_old_and_new_sets_follow_what_the_controller_fmu_can_select():
    from keso_asmc.tuner.loop import Variable

    def v(name, start=None):
        return Variable(name, 0, "Enumeration", "parameter", "fixed", start)

    # no preset and no design options: D1 as far as the variables reach, lambda computed per member
    sets = family.default_sets({"lambda": v("lambda")})
    assert sets["old"][1] == {} and sets["new"][1]["lambda"] == "sqrt(-a1)"
    # the design options: D1 variable by variable, the lambda rule in the FMU
    sets = family.default_sets({"uncertaintyEstimate": v("uncertaintyEstimate", "1"), "surfacePerMode": v("s")})
    assert sets["new"][1] == family.D1
    # a preset whose Default still holds today's values (the estimate starts at SlidingRate): D1 on top
    sets = family.default_sets({"preset": v("preset"), "uncertaintyEstimate": v("uncertaintyEstimate", "1")})
    assert sets["old"][1] == {"preset": "Legacy"} and sets["new"][1] == {"preset": "Default", **family.D1}
    # a preset whose Default is the new design: the presets alone
    sets = family.default_sets({"preset": v("preset"), "uncertaintyEstimate": v("uncertaintyEstimate", "2")})
    assert sets["new"][1] == {"preset": "Default"}
