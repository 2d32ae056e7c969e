"""Specification of the model identification (keso_asmc.identify): it recovers a known
third-order model exactly, EhaPlant's nominal model (4) within 10 % of Table 1, the foreign
plant's from its own parameters, and writes a valid SSP parameter set."""
import math
import os
import pathlib
import shutil

import numpy as np
import pytest

from keso_asmc import identify as idf


DIST = pathlib.Path(os.environ.get("KESO_ASMC_DIST",
                                   pathlib.Path(__file__).resolve().parents[2] / "dist"))
TABLE1_MODEL = idf.nominal(idf.TABLE1)  # a1, a2, b of Table 1: -10874.8, -91.673, 591.52


def start_values(fmu, names):
    """The start values the model description declares (floats, ints, booleans)."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    values = {v.name: v.start for v in md.modelVariables if v.name in names}
    return {k: float(v) if v not in ("true", "false") else v == "true" for k, v in values.items()}


def calculated_parameters(fmu, names, starts):
    """Reads calculated parameters after initialization (EhaPlant's a1, a2, b)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu))
    inst = FMU3Slave(guid=md.guid, unzipDirectory=unzip,
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName="read")
    try:
        inst.instantiate()
        inst.enterInitializationMode(startTime=0.0)
        inst.setFloat64([vr[k] for k in starts], list(starts.values()))
        inst.exitInitializationMode()
        return dict(zip(names, inst.getFloat64([vr[n] for n in names])))
    finally:
        inst.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)


def close(got, want, tol):
    return abs(got / want - 1) <= tol


def test_a_known_third_order_model_with_a_motor_lag_is_recovered_exactly():
    true = (-10874.8, -91.673, 591.52)
    force, lag = -3.0, 3e-3

    def plant(fmu, command, position, x_ref, exc, gain, h, start_values=None):
        y = idf.simulate_loop((*true, force, 0.0, 0.0), x_ref, exc, gain, h, 0.0, lag, 0.0)
        return {"y": y, "u": gain * (np.asarray(x_ref) - y) + exc, "y0": 0.0}

    fit = idf.identify("synthetic", "u", "y", idf.Experiment(center=0.5), runner=plant)
    for got, want in zip((fit.a1, fit.a2, fit.b, fit.F, fit.motor_lag), (*true, force, lag)):
        assert close(got, want, 1e-5), (got, want)
    assert fit.vaf > 99.9999 and fit.validation_vaf > 99.9999


def test_a_spring_to_the_frame_is_fitted_as_a_position_term_and_left_out_of_the_model():
    # The design family's spring (2e5 N/m on 800 kg with the calibrated leakage): the third
    # derivative gets a2 k/m x, which eq. (4) has no room for; a1, a2, b still come out as they are.
    true, a0 = (-16305.0, -84.6, 1728.3), -84.6 * 2e5 / 800
    force, lag = 20.0, 3e-3

    def plant(fmu, command, position, x_ref, exc, gain, h, start_values=None):
        y = idf.simulate_loop((*true, force, 0.0, 0.0), x_ref, exc, gain, h, 0.0, lag, 0.0, a0=a0)
        return {"y": y, "u": gain * (np.asarray(x_ref) - y) + exc, "y0": 0.0}

    fit = idf.identify("synthetic", "u", "y", idf.Experiment(center=0.5), runner=plant)
    for got, want in zip((fit.a1, fit.a2, fit.b, fit.a0, fit.motor_lag), (*true, a0, lag)):
        assert close(got, want, 1e-4), (got, want)


def test_the_multisine_has_its_rms_and_lines_only_in_the_band():
    h, n = 1e-3, 2000
    s = idf.multisine(n, h, (1.0, 30.0), 0.5)
    assert math.isclose(np.sqrt(np.mean(s ** 2)), 0.5, rel_tol=1e-12)
    spectrum = np.abs(np.fft.rfft(s))
    freqs = np.fft.rfftfreq(n, h)
    lines = freqs[spectrum > 1e-6 * spectrum.max()]
    assert lines.min() == 1.0 and lines.max() == 30.0 and len(lines) == 30


def test_the_exact_discretization_matches_a_fine_euler_integration():
    A, Bu, Bf = idf.continuous_model(-10874.8, -91.673, 591.52, 3e-3)
    Ad, Bd, Fd = idf.discretize(A, Bu, Bf, 1e-3)
    x, n = np.array([0.0, 0.1, 0.0, 1.0]), 100000
    for _ in range(n):
        x = x + 1e-3 / n * (A @ x + Bu * 2.0 + Bf * 5.0)
    exact = Ad @ np.array([0.0, 0.1, 0.0, 1.0]) + Bd * 2.0 + Fd * 5.0
    assert np.allclose(exact, x, rtol=1e-4, atol=1e-12)


def test_ehaplant_with_its_load_lumped_gives_table1_within_10_percent():
    """No rope mode: the 800 kg load is lumped into the carriage (loadMass = 0, carriageMass =
    1300 kg, the same m_p), so the plant is the rigid EHA of eq. (1)-(3). Its own a1, a2, b
    (the calculated parameters, at mid-stroke, V_c = V_A V_B / (V_A + V_B) = 0.542 A_p) are 7-8 %
    below Table 1's (0.5 A_p); the viscous friction adds b_v / m_p to -a2 and C_t b_v / A_p^2
    of a1. The fit must find those within 2 %, and so Table 1 within 10 %."""
    fmu = DIST / "EhaPlant.fmu"
    lumped = {"carriageMass": 1300.0, "loadMass": 0.0}
    own = calculated_parameters(fmu, ("a1", "a2", "b", "m_p", "A_p", "C_t"), lumped)
    viscous = start_values(fmu, ("viscousFriction",))["viscousFriction"]
    true = (own["a1"] * (1 + own["C_t"] * viscous / own["A_p"] ** 2),
            own["a2"] - viscous / own["m_p"], own["b"])
    fit = idf.identify(str(fmu), "u", "y", idf.Experiment(center=0.5), start_values=lumped)
    print(idf.report(fit, idf.physical_parameters(fit.a1, fit.a2, fit.b), true))
    got = (fit.a1, fit.a2, fit.b)
    for g, t, table in zip(got, true, TABLE1_MODEL):
        assert close(g, t, 0.02), (g, t)
        assert close(g, table, 0.10), (g, table)
    speed_time_constant = start_values(fmu, ("speedTimeConstant",))["speedTimeConstant"]
    assert close(fit.motor_lag, speed_time_constant, 0.05)
    assert fit.vaf > 99.0 and fit.validation_vaf > 99.0


def test_the_foreign_plant_is_recovered_from_its_own_parameters(foreign_plant_fmu, tmp_path):
    """PressCylinder holds its low side at the charge pressure, so eq. (1)'s V_c is the high
    chamber's volume, V_A = dead_volume + bore_area x at the centre of the excitation. Its a2
    has three parts: leakage C_t beta / V_A, viscous friction b_v / m and the charge circuit's
    finite hold, A^2 / (m g_charge) with g_charge = 5e-9 m3/(s Pa) (PressCylinder.py); that hold
    also leaves a zero at beta g_charge / V_A = 1.6e3 1/s that no third-order model has, which
    the fit partly trades against the motor lag: a2 within 20 %, a1 and b within 5 %."""
    p = start_values(foreign_plant_fmu, ("bore_area", "dead_volume", "load_mass",
                                         "fluid_bulk_modulus", "leakage_conductance",
                                         "viscous_friction", "pump_displacement",
                                         "motor_speed_gain"))
    center = 0.6
    area, mass, beta = p["bore_area"], p["load_mass"], p["fluid_bulk_modulus"]
    v_high = p["dead_volume"] + area * center
    displacement = p["pump_displacement"] * 1e-6 / (2 * math.pi)  # cm3/rev -> m3/rad
    speed_gain = p["motor_speed_gain"] * 2 * math.pi / 60  # rpm/V -> rad/(s V)
    c_t, b_v, g_charge = p["leakage_conductance"], p["viscous_friction"], 5e-9
    true = (-area ** 2 * beta / (mass * v_high) * (1 + c_t * b_v / area ** 2),
            -(c_t * beta / v_high + b_v / mass + area ** 2 / (mass * g_charge)),
            beta * area * displacement * speed_gain / (mass * v_high))
    fit = idf.identify(foreign_plant_fmu, "pump_command", "position_sensor",
                       idf.Experiment(center=center))
    known = {"A_p": area, "D_p": displacement, "m_p": mass, "beta_e": beta}
    params = idf.physical_parameters(fit.a1, fit.a2, fit.b, known)
    print(idf.report(fit, params, true))
    assert close(fit.a1, true[0], 0.05) and close(fit.b, true[2], 0.05)
    assert close(fit.a2, true[1], 0.20)
    # The guide's rule: V_c is the high chamber's volume here, and K_a the drive's scaling.
    assert close(params["V_c"], v_high, 0.05) and close(params["K_a"], speed_gain, 0.05)
    # The lightly damped oil column (damping ratio 0.05) made the experiment lower the
    # multisine to keep the motion from reversing.
    assert fit.amplitude < idf.Experiment(center=center).amplitude
    assert fit.vaf > 95.0 and fit.validation_vaf > 99.0


def test_the_physical_parameters_give_back_the_fit_and_go_into_a_valid_parameter_set(tmp_path):
    a1, a2, b = -9000.0, -40.0, 480.0
    params = idf.physical_parameters(a1, a2, b, {"A_p": 5.1e-3, "m_p": 900.0})
    assert np.allclose(idf.nominal(params), (a1, a2, b), rtol=1e-12)
    assert params["A_p"] == 5.1e-3 and params["m_p"] == 900.0
    assert params["D_p"] == idf.TABLE1["D_p"] and params["beta_e"] == idf.TABLE1["beta_e"]
    path = idf.write_parameter_set(str(tmp_path / "identified.ssv"), params, "test")
    text = pathlib.Path(path).read_text()
    for name in ("A_p", "D_p", "m_p", "beta_e", "C_t", "V_c", "K_a"):
        assert f'name="{name}"' in text


def test_a_fit_that_is_not_an_eha_is_refused():
    with pytest.raises(ValueError, match="sign of the command"):
        idf.physical_parameters(-9000.0, -40.0, -480.0)
    # A fitted a2 >= 0 (no damping at all) gives C_t = 0, the controller's lower limit.
    assert idf.physical_parameters(-9000.0, 1.0, 480.0)["C_t"] == 0.0


def test_the_command_writes_the_parameter_set_of_its_fit(tmp_path, capsys):
    out = tmp_path / "identified.ssv"
    fmu = DIST / "EhaPlant.fmu"
    assert idf.main(["--fmu", f"plant={fmu}", "--center", "0.5", "--plant-start", "carriageMass=1300",
                     "--plant-start", "loadMass=0", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "variance accounted for" in text and f"wrote {out}" in text
    from lxml import etree

    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    values = {p.get("name"): float(p.find("ssv:Real", ns).get("value"))
              for p in etree.parse(str(out)).iterfind(".//ssv:Parameter", ns)}
    assert sorted(values) == sorted(idf.TABLE1)
    # The file's parameters give the fitted model back (the test above: EhaPlant's own within 2 %).
    own = calculated_parameters(fmu, ("b",), {"carriageMass": 1300.0, "loadMass": 0.0})
    assert close(idf.nominal(values)[2], own["b"], 0.02)
