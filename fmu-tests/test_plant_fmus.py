"""EhaPlant.fmu and TrapezoidReference.fmu seen from an FMI 3.0 importer (fmpy): standard
conformance, simulate_fmu, FMU-state round trips, a refused parameter in the log, the
reference's analytic samples, and the closed loop of the three FMUs in the coupling order of
the docs ("Coupling the three FMUs")."""
import math
import pathlib
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from lxml import etree

import fmpy

from keso_asmc.paper.experiments import pressure_swaps
from keso_asmc.testing.plant import TS, PLANT_OUTPUTS, start, drive

NEW_FMUS = ["EhaPlant", "TrapezoidReference"]
V_MAX = 1.0 / (2.0 - 0.5)  # stroke / (moveTime - accelTime) = 0.667 m/s
A_MAX = V_MAX / 0.5  # v_max / accelTime = 1.333 m/s^2


def collecting_logger(lines):
    def log(env, status, category, message):
        lines.append((status, category.decode(), message.decode()))

    return log


# ----------------------------------------------------------------------------------------
# Conformance
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NEW_FMUS)
def test_fmpy_validation_reports_no_problem(packaged, name):
    assert validate_fmu(packaged(name).path) == []


@pytest.mark.parametrize("name", NEW_FMUS)
def test_model_description_validates_against_the_fmi3_schema_shipped_with_fmpy(packaged, name):
    xsd = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
    schema = etree.XMLSchema(etree.parse(str(xsd)))
    with zipfile.ZipFile(packaged(name).path) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    assert schema.validate(doc), schema.error_log


@pytest.mark.parametrize("name", NEW_FMUS)
def test_the_archive_holds_description_binary_documentation_and_licenses(packaged, name):
    names = set(zipfile.ZipFile(packaged(name).path).namelist())
    assert {
        "modelDescription.xml",
        f"binaries/x86_64-linux/{name}.so",
        "documentation/index.html",
        "documentation/licenses/license.txt",
        "documentation/licenses/third-party.txt",
        "terminalsAndIcons/icon.png",
    } <= names


@pytest.mark.parametrize("name", NEW_FMUS)
def test_the_binary_exports_exactly_the_75_functions_of_fmi3Functions_h(packaged, name):
    if shutil.which("nm") is None:
        pytest.skip("nm not installed")
    so = pathlib.Path(packaged(name).unzipdir) / "binaries" / "x86_64-linux" / f"{name}.so"
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    names = sorted(line.split()[-1] for line in out.stdout.splitlines() if line.strip())
    assert len(names) == 75 and all(n.startswith("fmi3") for n in names), names


@pytest.mark.parametrize("name", NEW_FMUS)
def test_every_variable_has_a_description_floats_a_unit_and_no_output_feeds_through(packaged, name):
    md = packaged(name).md
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Float64":
            assert v.unit, v.name
        if v.causality in ("input", "parameter"):
            assert v.start is not None, v.name
    outputs = {v.valueReference for v in md.modelVariables if v.causality == "output"}
    assert {u.variable.valueReference for u in md.outputs} == outputs
    assert all(d.causality != "input" for u in md.outputs for d in u.dependencies)


@pytest.mark.parametrize("name", NEW_FMUS)
def test_a_fresh_instance_reports_every_declared_start_value(packaged, new_slave, name):
    f = new_slave(name)
    for v in packaged(name).md.modelVariables:
        if v.start is None:
            continue
        if v.type == "Float64":
            assert f.getFloat64([v.valueReference]) == [float(v.start)], v.name
        elif v.type == "Int64":
            assert f.getInt64([v.valueReference]) == [int(v.start)], v.name
        elif v.type == "Boolean":
            assert f.getBoolean([v.valueReference]) == [v.start in (True, "true")], v.name


def test_the_plant_declares_the_fixed_interface_names(packaged):
    """The experiment package codes against these names: renaming one is an interface break."""
    vr = packaged("EhaPlant").vr
    assert {"u", "F_ext"} | set(PLANT_OUTPUTS) <= set(vr)
    assert {"A_p", "D_p", "beta_e", "C_t", "K_a", "noiseEnabled", "noiseSeed", "noiseVariance"} <= set(vr)
    # Table 1 symbols carry the controller FMU's value references.
    ctrl = packaged("KesoAsmc").vr
    for n in ("A_p", "D_p", "beta_e", "C_t", "K_a"):
        assert vr[n] == ctrl[n], n


# ----------------------------------------------------------------------------------------
# EhaPlant.fmu
# ----------------------------------------------------------------------------------------


def test_simulate_fmu_runs_the_plant_with_an_input_table(packaged):
    # 10 V for 0.3 s lifts the carriage (and, once the rope is taut, the load); then 0 V.
    table = np.array(
        [(0.0, 10.0), (0.3, 10.0), (0.3, 0.0), (0.5, 0.0)],
        dtype=[("time", np.float64), ("u", np.float64)],
    )
    r = simulate_fmu(packaged("EhaPlant").path, stop_time=0.5, output_interval=TS, input=table,
                     output=["x", "v", "y", "omega", "p_L"])
    assert len(r) == 501
    assert r["x"][300] > 0.05  # about 0.27 m/s over most of 0.3 s
    assert np.all(r["y"] == r["x"])  # noise is off by default
    # The speed loop follows K_a u = 251 rad/s with its 3 ms lag.
    assert r["omega"][200] == pytest.approx(25.13 * 10.0, rel=1e-3)


def test_plant_serialized_state_restored_here_and_in_another_instance_continues_identically(packaged, new_slave):
    vr = packaged("EhaPlant").vr
    f = new_slave("EhaPlant", "a")
    f.setBoolean([vr["noiseEnabled"]], [True])  # the generator words are part of the state
    start(f)
    drive(f, vr, 0, 100)
    s = f.getFMUState()
    blob = f.serializeFMUState(s)
    ahead = drive(f, vr, 100, 150)
    f.setFMUState(s)
    assert drive(f, vr, 100, 150) == ahead
    f.freeFMUState(s)
    g = new_slave("EhaPlant", "b")
    t = g.deserializeFMUState(blob)
    g.setFMUState(t)
    assert drive(g, vr, 100, 150) == ahead
    g.freeFMUState(t)
    assert any(row[-1] != 0.0 for row in ahead)  # the noise was on


def test_reset_gives_an_identical_rerun_of_the_plant(packaged, new_slave):
    vr = packaged("EhaPlant").vr
    f = new_slave("EhaPlant")
    start(f)
    first = drive(f, vr, 0, 200)
    f.reset()
    start(f)
    assert drive(f, vr, 0, 200) == first


def test_noise_has_the_papers_per_sample_variance_at_one_sample_per_step(packaged, new_slave):
    vr = packaged("EhaPlant").vr
    f = new_slave("EhaPlant")
    # White part only: harmonics off, the carriage at rest (u = 0).
    f.setBoolean([vr["noiseEnabled"]], [True])
    f.setFloat64([vr["noiseAmplitude1"], vr["noiseAmplitude2"]], [0.0, 0.0])
    start(f)
    n = []
    for k in range(4000):
        f.doStep(k * TS, TS)
        n.append(f.getFloat64([vr["noise"]])[0])
    n = np.array(n)
    # 4000 samples: the sample variance has a relative standard error of sqrt(2/4000) = 2.2 %.
    assert np.var(n) == pytest.approx(1e-7, rel=0.1)
    assert abs(np.mean(n)) < 5 * math.sqrt(1e-7 / len(n))
    assert abs(np.corrcoef(n[:-1], n[1:])[0, 1]) < 0.08  # white: 5 standard errors


def test_a_bad_plant_parameter_is_refused_at_exit_initialization_with_its_name_in_the_log(packaged, new_slave):
    vr = packaged("EhaPlant").vr
    lines = []
    f = new_slave("EhaPlant", logMessage=collecting_logger(lines), loggingOn=True)
    # 0 is inside carriageMass's declared range (min = 0: a negative mass is refused at the
    # set already), so the plant's own check refuses it, at exit initialization.
    f.setFloat64([vr["carriageMass"]], [0.0])
    f.enterInitializationMode(startTime=0.0)
    with pytest.raises(FMICallException):
        f.exitInitializationMode()
    assert any("`carriageMass`" in m and "> 0" in m for _, _, m in lines), lines


def test_a_non_finite_plant_input_is_refused_with_its_name_in_the_log(packaged, new_slave):
    vr = packaged("EhaPlant").vr
    lines = []
    f = new_slave("EhaPlant", logMessage=collecting_logger(lines), loggingOn=True)
    start(f)
    f.setFloat64([vr["u"]], [float("nan")])
    with pytest.raises(FMICallException):
        f.doStep(0.0, TS)
    assert any("`u`" in m for _, _, m in lines), lines


# ----------------------------------------------------------------------------------------
# TrapezoidReference.fmu
# ----------------------------------------------------------------------------------------

# (t, x_ref, dx_ref, ddx_ref) of the default cycle: 0.5 s dwell, 2 s rise (0.5 s ramps),
# 0.5 s top dwell, 2 s fall; every value from the closed-form trapezoid.
ANALYTIC = [
    (0.25, 0.0, 0.0, 0.0),  # bottom dwell
    (0.75, 0.5 * A_MAX * 0.25**2, A_MAX * 0.25, A_MAX),  # acceleration ramp
    (1.5, 0.5 * A_MAX * 0.5**2 + V_MAX * 0.5, V_MAX, 0.0),  # cruise: peak speed 0.667 m/s
    (2.25, 1.0 - 0.5 * A_MAX * 0.25**2, A_MAX * 0.25, -A_MAX),  # deceleration ramp
    (2.75, 1.0, 0.0, 0.0),  # top dwell
    (4.0, 1.0 - (0.5 * A_MAX * 0.5**2 + V_MAX * 0.5), -V_MAX, 0.0),  # fall, cruise
    (6.5, 0.5 * A_MAX * 0.5**2 + V_MAX * 0.5, V_MAX, 0.0),  # the next cycle's rise
]


def test_the_reference_samples_equal_the_analytic_trapezoid(packaged, new_slave):
    vr = packaged("TrapezoidReference").vr
    f = new_slave("TrapezoidReference")
    start(f)
    t = 0.0
    names = ["x_ref", "dx_ref", "ddx_ref", "dddx_ref"]
    for t_k, x, v, a in ANALYTIC:
        f.doStep(t, t_k - t)
        t = t_k
        got = f.getFloat64([vr[n] for n in names])
        assert got == pytest.approx([x, v, a, 0.0], abs=1e-12), t_k
    assert f.getFloat64([vr["v_max"], vr["a_max"]]) == pytest.approx([V_MAX, A_MAX], rel=1e-12)
    assert round(V_MAX, 3) == 0.667


def test_the_reference_is_available_at_the_start_time_after_initialization(packaged, new_slave):
    vr = packaged("TrapezoidReference").vr
    f = new_slave("TrapezoidReference")
    start(f, t0=1.5)
    assert f.getFloat64([vr["x_ref"], vr["dx_ref"]]) == pytest.approx([0.5, V_MAX], abs=1e-12)


def test_simulate_fmu_runs_the_reference_over_a_cycle(packaged):
    r = simulate_fmu(packaged("TrapezoidReference").path, stop_time=5.0, output_interval=TS)
    assert r["dx_ref"].max() == pytest.approx(V_MAX, rel=1e-12)
    assert r["dx_ref"].min() == pytest.approx(-V_MAX, rel=1e-12)
    assert r["x_ref"].max() == pytest.approx(1.0, abs=1e-12)
    # Velocity is the integral of acceleration (trapezoid rule on the 1 ms grid).
    v_int = np.concatenate([[0.0], np.cumsum(0.5 * (r["ddx_ref"][1:] + r["ddx_ref"][:-1]) * TS)])
    assert np.max(np.abs(v_int - r["dx_ref"])) < 2 * A_MAX * TS


def test_inconsistent_reference_parameters_are_refused_naming_them(packaged, new_slave):
    vr = packaged("TrapezoidReference").vr
    lines = []
    f = new_slave("TrapezoidReference", logMessage=collecting_logger(lines), loggingOn=True)
    f.setFloat64([vr["moveTime"]], [3.0])  # 0.5 + 2 * 3 + 0.5 > period 5
    f.enterInitializationMode(startTime=0.0)
    with pytest.raises(FMICallException):
        f.exitInitializationMode()
    assert any("`period`" in m for _, _, m in lines), lines


# ----------------------------------------------------------------------------------------
# The closed loop: TrapezoidReference -> KesoAsmc -> EhaPlant, one 5 s cycle
# ----------------------------------------------------------------------------------------


def test_the_three_fmus_in_a_closed_loop_track_one_cycle(packaged, new_slave):
    """The coupling order of the docs at each t_k: read reference and plant at t_k, set the
    controller's inputs, step it (t_k, Ts), read u, set the plant's u, step the plant and the
    reference (t_k, Ts). Defaults everywhere (KESO-ASMC, Table 1; plant without noise).

    Measured on the long-rope plant (the default when this test was written): max |x - x_ref| =
    5.0 mm (at the rope pick-up and landing, where the moving mass jumps between 200 and 1300
    kg), RMS 0.97 mm, 2.4 mm in the last 0.5 s, |u| <= 14.4 V (limit 15 V); the bounds below
    leave 50 % margin on those, more on the calibrated default (max 0.67 mm with the defaults); an open loop or a
    one-sample mix-up in the coupling would miss them by orders of magnitude (the reference
    moves 1 m at 0.667 m/s)."""
    rv, cv, pv = (packaged(n).vr for n in ("TrapezoidReference", "KesoAsmc", "EhaPlant"))
    ref, ctrl, plant = (new_slave(n) for n in ("TrapezoidReference", "KesoAsmc", "EhaPlant"))
    for f in (ref, ctrl, plant):
        start(f)
    n = 5000
    err, u_all, p_l = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        t = k * TS
        (x_ref,) = ref.getFloat64([rv["x_ref"]])
        y, x, pl = plant.getFloat64([pv["y"], pv["x"], pv["p_L"]])
        ctrl.setFloat64([cv["x_ref"], cv["y"]], [x_ref, y])
        ctrl.doStep(t, TS)
        (u,) = ctrl.getFloat64([cv["u"]])
        plant.setFloat64([pv["u"]], [u])
        plant.doStep(t, TS)
        ref.doStep(t, TS)
        err[k], u_all[k], p_l[k] = x - x_ref, u, pl
    assert np.max(np.abs(err)) < 7.5e-3
    assert np.sqrt(np.mean(err**2)) < 1.5e-3
    assert np.max(np.abs(err[-500:])) < 3.6e-3  # back at the bottom, settling
    assert np.max(np.abs(u_all)) <= 15.0
    # The load pressure changes sign where the net force on the piston does: on the calibrated
    # plant (the 500 kg carriage counterweights the 800 kg load) the chambers swap 4 times in
    # this cycle (the main job's IV.C finds 8 in cycles 3-4; 2 on the long-rope plant: the
    # rope's pick-up and the landing). A swap counts once p_L passes +-0.1 MPa (the main job's
    # keso_asmc.paper.experiments.pressure_swaps): with the default sgn switching p_L chatters
    # around each crossing (24 raw sign changes; 8 with the Legacy preset's layer).
    t = np.arange(n) * TS
    assert pressure_swaps({"p_L": p_l, "t": t}) == pytest.approx([0.577, 3.077, 3.584, 4.741], abs=0.05)


def advised_closed_loop(packaged, new_slave, seconds, sign=1.0):
    """The closed loop above over `seconds`, the plant driven by sign * u; returns the
    controller's log lines (status, category, message)."""
    rv, cv, pv = (packaged(n).vr for n in ("TrapezoidReference", "KesoAsmc", "EhaPlant"))
    lines = []
    ref, plant = new_slave("TrapezoidReference"), new_slave("EhaPlant")
    ctrl = new_slave("KesoAsmc", logMessage=collecting_logger(lines), loggingOn=True)
    for f in (ref, ctrl, plant):
        start(f)
    for k in range(round(seconds / TS)):
        t = k * TS
        (x_ref,) = ref.getFloat64([rv["x_ref"]])
        (y,) = plant.getFloat64([pv["y"]])
        ctrl.setFloat64([cv["x_ref"], cv["y"]], [x_ref, y])
        ctrl.doStep(t, TS)
        (u,) = ctrl.getFloat64([cv["u"]])
        plant.setFloat64([pv["u"]], [sign * u])
        plant.doStep(t, TS)
        ref.doStep(t, TS)
    return lines


def test_the_default_closed_loop_over_10_s_logs_no_warning(packaged, new_slave):
    """The diagnostics advisor (docs/src/guide/diagnostics.md) stays silent on a healthy run:
    the three FMUs with their defaults at h = Ts, two cycles of the reference."""
    lines = advised_closed_loop(packaged, new_slave, 10.0)
    assert [m for m in lines if m[1] != "logEvents"] == []


def test_a_plant_driven_with_the_opposite_sign_is_reported_by_the_advisor(packaged, new_slave):
    lines = advised_closed_loop(packaged, new_slave, 3.0, sign=-1.0)
    warnings = [m for _, c, m in lines if c == "logStatusWarning"]
    assert any("advisor: `u` has been saturated" in m for m in warnings), lines
    assert any("advisor: `d_hat`" in m for m in warnings), lines
    # Once per episode, not at every sample.
    assert len(warnings) <= 5, warnings
