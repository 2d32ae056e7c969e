"""Specification of the plant checks (keso_asmc.plantcheck): on the foreign plant with its own
parameters all three pass; with the wrong rule for V_c (the series compliance of the two
chambers where its low side is held) the hydraulic-mode check fails and the command exits 1."""
import math

from keso_asmc import plantcheck


AREA, DEAD, CENTER = 5.1e-3, 0.8e-3, 0.6  # PressCylinder.py: bore_area, dead_volume, mid-stroke
OWN = [f"A_p={AREA}", f"D_p={80e-6 / (2 * math.pi)}", "m_p=900", "beta_e=1.2e9", "C_t=3e-12",
       f"K_a={200 * 2 * math.pi / 60}"]
HIGH_CHAMBER = DEAD + AREA * CENTER


def check(fmu, v_c, capsys):
    status = plantcheck.main(["--fmu", f"plant={fmu}", "--connect", "controller.u=plant.pump_command",
                              "--signal", "position=plant.rod_position", "--center", str(CENTER), *OWN,
                              f"V_c={v_c}"])
    lines = capsys.readouterr().out.splitlines()
    return status, {line[:2]: line for line in lines if line[:2] in ("1.", "2.", "3.")}


def test_the_foreign_plant_passes_all_three_checks_with_its_own_parameters(foreign_plant_fmu, capsys):
    status, lines = check(foreign_plant_fmu, HIGH_CHAMBER, capsys)
    assert status == 0, lines
    assert sorted(lines) == ["1.", "2.", "3."]
    assert all("MISMATCH" not in line and line.count("ok") >= 1 for line in lines.values())


def test_the_series_compliance_on_a_held_low_side_fails_the_hydraulic_mode_check(foreign_plant_fmu, capsys):
    status, lines = check(foreign_plant_fmu, HIGH_CHAMBER / 2, capsys)
    assert status == 1
    assert "MISMATCH" in lines["2."]
    # Speed per volt does not depend on V_c, and the observer stays stable.
    assert "MISMATCH" not in lines["1."] and "MISMATCH" not in lines["3."]


def test_a_parameter_that_is_not_the_controllers_is_refused(capsys):
    import pytest

    with pytest.raises(SystemExit):
        plantcheck.main(["--fmu", "plant=x.fmu", "--center", "0.5", "V_A=1"])
    assert "'V_A' is not one of A_p, D_p" in capsys.readouterr().err
