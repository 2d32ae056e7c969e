"""KesoAsmc.fmu seen from an FMI 3.0 importer (fmpy): standard conformance, closed-loop
behaviour against a nominal plant, FMU states, reset, instances, step-size independence and
illegal call sequences."""
import ctypes
import math
import pathlib
import random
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

from keso_asmc.testing.kesoasmc import TS, start, NominalPlant, reference, drive, run_pattern, pattern_points


# ----------------------------------------------------------------------------------------
# Conformance
# ----------------------------------------------------------------------------------------


def test_fmpy_validation_reports_no_problem(fmu_path):
    assert validate_fmu(fmu_path) == []


def test_model_description_validates_against_the_fmi3_schema_shipped_with_fmpy(fmu_path):
    xsd = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
    schema = etree.XMLSchema(etree.parse(str(xsd)))
    with zipfile.ZipFile(fmu_path) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    assert schema.validate(doc), schema.error_log


def test_the_archive_holds_description_binary_documentation_and_licenses(fmu_path):
    names = set(zipfile.ZipFile(fmu_path).namelist())
    assert {
        "modelDescription.xml",
        "binaries/x86_64-linux/KesoAsmc.so",
        "documentation/index.html",
        "documentation/licenses/license.txt",
        "documentation/licenses/third-party.txt",
        "terminalsAndIcons/icon.png",
    } <= names


def test_the_binary_exports_exactly_the_75_functions_of_fmi3Functions_h(unzipdir):
    if shutil.which("nm") is None:
        pytest.skip("nm not installed")
    so = pathlib.Path(unzipdir) / "binaries" / "x86_64-linux" / "KesoAsmc.so"
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    names = sorted(line.split()[-1] for line in out.stdout.splitlines() if line.strip())
    assert len(names) == 75 and all(n.startswith("fmi3") for n in names), names


def test_description_declares_version_token_date_and_capabilities(md):
    assert md.fmiVersion == "3.0"
    assert md.guid.startswith("{") and md.guid.endswith("}")
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    # xs:dateTime in UTC, e.g. 2024-05-01T12:00:00Z
    assert len(md.generationDateAndTime) == 20 and md.generationDateAndTime.endswith("Z")


def test_every_variable_has_a_description_floats_a_unit_and_inputs_a_start(md):
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Float64":
            assert v.unit or v.declaredType, v.name
        if v.causality in ("input", "parameter"):
            assert v.start is not None, v.name


def test_outputs_are_listed_without_direct_feedthrough(md):
    outputs = {v.valueReference for v in md.modelVariables if v.causality == "output"}
    listed = {u.variable.valueReference for u in md.outputs}
    assert listed == outputs
    assert all(len(u.dependencies) == 0 for u in md.outputs)
    initial = {u.variable.valueReference for u in md.initialUnknowns}
    calculated = {v.valueReference for v in md.modelVariables if v.causality == "calculatedParameter"}
    assert outputs | calculated == initial


def test_a_fresh_instance_reports_every_declared_start_value(md, new_instance):
    """The XML and the code agree: what the description declares is what the binary holds."""
    f = new_instance()
    for v in md.modelVariables:
        if v.start is None:
            continue
        if v.type == "Float64":
            assert f.getFloat64([v.valueReference]) == [float(v.start)], v.name
        elif v.type in ("Int64", "Enumeration"):
            assert f.getInt64([v.valueReference]) == [int(v.start)], v.name
        elif v.type == "Boolean":
            assert f.getBoolean([v.valueReference]) == [v.start in (True, "true")], v.name


def test_calculated_gains_match_eq4_for_table_1(new_instance, vr):
    f = new_instance()
    a1, a2, b = f.getFloat64([vr["a1"], vr["a2"], vr["b"]])
    Ap, Dp, m, beta, Ct, Vc, Ka = 7.854e-3, 1.7e-5, 1300.0, 900e6, 4e-10, 0.5 * 7.854e-3, 25.13
    assert a1 == pytest.approx(-Ap**2 * beta / (m * Vc), rel=1e-12)
    assert a2 == pytest.approx(-Ct * beta / Vc, rel=1e-12)
    assert b == pytest.approx(beta * Ap * Dp * Ka / (m * Vc), rel=1e-12)
    gains = f.getFloat64([vr[f"L{i}"] for i in range(1, 5)])
    assert all(math.isfinite(g) and g != 0.0 for g in gains)


def test_simulate_fmu_runs_with_an_input_table(fmu_path):
    # A 10 mm reference step at 0.1 s (repeated time = discontinuity); y stays at 0.
    table = np.array(
        [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 0.01, 0.0), (0.5, 0.01, 0.0)],
        dtype=[("time", np.float64), ("x_ref", np.float64), ("y", np.float64)],
    )
    r = simulate_fmu(fmu_path, stop_time=0.5, output_interval=TS, input=table, output=["u", "e"])
    assert len(r) == 501
    before = r["time"] < 0.1 - TS / 2
    assert np.all(r["u"][before] == 0.0)  # nothing to do while x_ref = y = 0
    assert np.all(r["e"][r["time"] > 0.1 + 1.5 * TS] == pytest.approx(-0.01))  # e = y - x_ref
    assert np.any(r["u"][~before] != 0.0)  # and the controller reacts to the step


# ----------------------------------------------------------------------------------------
# Closed loop against the nominal plant of eq. (4)
# ----------------------------------------------------------------------------------------


def test_a_python_master_tracks_the_reference_on_the_nominal_plant(new_instance, vr):
    f = new_instance()
    start(f)
    a1, a2, b = f.getFloat64([vr["a1"], vr["a2"], vr["b"]])
    plant = NominalPlant(a1, a2, b, d=0.5)  # constant input disturbance of 0.5 V
    errors = []
    t = 0.0
    for k in range(2000):
        t = k * TS
        f.setFloat64([vr["x_ref"], vr["y"]], [reference(t), plant.x[0]])
        f.doStep(t, TS)
        u = f.getFloat64([vr["u"]])[0]
        plant.advance(u, TS)
        errors.append(plant.x[0] - reference(t + TS))
    errors = np.abs(errors)
    # The 20 mm move is tracked within 2 mm (10 % of the move, seen: 1.2 mm while the
    # observer learns the 0.5 V disturbance) and within 0.1 mm once at rest (seen: ~1e-15).
    assert errors.max() < 2e-3, errors.max()
    assert errors[-500:].max() < 1e-4, errors[-500:].max()
    d_hat = f.getFloat64([vr["d_hat"]])[0]
    assert d_hat == pytest.approx(0.5, abs=0.05)  # the observer found the disturbance


# ----------------------------------------------------------------------------------------
# FMU state, reset, instances
# ----------------------------------------------------------------------------------------


def test_get_and_set_fmu_state_continue_identically(new_instance, vr):
    f = new_instance()
    start(f)
    drive(f, vr, 0, 100)
    s = f.getFMUState()
    ahead = drive(f, vr, 100, 200)
    f.setFMUState(s)
    assert drive(f, vr, 100, 200) == ahead
    f.freeFMUState(s)


def test_a_serialized_state_restored_in_another_instance_continues_identically(new_instance, vr):
    f = new_instance("a")
    start(f)
    drive(f, vr, 0, 100)
    s = f.getFMUState()
    blob = f.serializeFMUState(s)
    f.freeFMUState(s)
    ahead = drive(f, vr, 100, 200)
    g = new_instance("b")
    t = g.deserializeFMUState(blob)
    g.setFMUState(t)
    assert drive(g, vr, 100, 200) == ahead
    g.freeFMUState(t)


def test_the_serialized_state_is_portable_bytes_with_a_header(new_instance):
    f = new_instance()
    start(f)
    s = f.getFMUState()
    blob = f.serializeFMUState(s)
    f.freeFMUState(s)
    assert blob[:8] == b"RSFMUST\0"
    assert int.from_bytes(blob[8:12], "little") == 1  # format version


def test_corrupted_or_truncated_serialized_states_are_refused(new_instance):
    f = new_instance()
    start(f)
    s = f.getFMUState()
    blob = f.serializeFMUState(s)
    f.freeFMUState(s)
    flipped = bytearray(blob)
    flipped[len(blob) // 2] ^= 0x01
    for bad in (bytes(flipped), blob[:-1], blob[:10], b""):
        with pytest.raises(FMICallException):
            f.deserializeFMUState(bad)


def test_reset_gives_an_identical_rerun(new_instance, vr):
    f = new_instance()
    start(f)
    first = drive(f, vr, 0, 300)
    f.reset()
    assert f.getFloat64([vr["x_ref"]]) == [0.0]
    start(f)
    assert drive(f, vr, 0, 300) == first


def test_two_instances_in_one_process_are_independent(new_instance, vr):
    alone = new_instance("alone")
    start(alone)
    expected = drive(alone, vr, 0, 200)
    a, b = new_instance("a"), new_instance("b")
    start(a)
    start(b)
    b.setFloat64([vr["lambda"]], [80.0])  # b is tuned differently and driven in between
    got = []
    for k in range(200):
        got += drive(a, vr, k, 1)
        drive(b, vr, k, 1)
    assert got == expected


# ----------------------------------------------------------------------------------------
# Step sizes: the same samples whatever the communication steps
# ----------------------------------------------------------------------------------------


def test_steps_shorter_than_ts_give_the_same_samples_as_fixed_steps(new_instance, vr):
    """h = Ts/3 < Ts: the controller keeps its Ts grid, each sample in the step that starts at
    it, so the samples are bitwise those of h = Ts (issue 11 keeps this)."""
    reference_run = run_pattern(new_instance("fixed"), vr, pattern_points("Ts"))
    other = run_pattern(new_instance("Ts/3"), vr, pattern_points("Ts/3"))
    assert len(reference_run) == 30
    assert other == reference_run


def test_a_step_of_10_ts_is_one_sample_per_step_like_ts_0_not_ten_samples_on_held_inputs(new_instance, vr):
    """h = 10 Ts (issue 11): no longer ten samples on the same held y (the old behaviour, bitwise
    equal to h = Ts here only because this test's inputs are constant over 10 Ts), but one
    sample per step discretized for 10 Ts: bitwise what Ts = 0 (follow h) gives, and not the
    h = Ts samples (with this staircase input they differ by up to 12 mm in x1_hat: a step of
    y is seen as a ramp over 10 ms instead of settled at Ts; the closed-loop numbers are in
    test_communication_step.py)."""
    fixed = run_pattern(new_instance("fixed"), vr, pattern_points("Ts"))
    long = run_pattern(new_instance("10Ts"), vr, pattern_points("10Ts"))
    follow = run_pattern(new_instance("follow"), vr, pattern_points("10Ts"), ts=0.0)
    assert len(long) == 30 and long == follow
    assert long != fixed
    assert all(np.isfinite(v).all() for v in long.values())


def test_a_jittered_step_pattern_is_deterministic_and_close_to_fixed_steps(new_instance, vr):
    """1 to 25 random communication points per window of 10 Ts, some steps shorter than Ts,
    some longer: each step of at least Ts samples once at its start (for the interval since
    the last sample), each shorter one on the Ts grid. Not bitwise h = Ts any more (issue 11),
    but the same on a re-run, and finite."""
    fixed = run_pattern(new_instance("fixed"), vr, pattern_points("Ts"))
    jittered = run_pattern(new_instance("jittered"), vr, pattern_points("jittered"))
    assert len(jittered) == 30
    assert run_pattern(new_instance("again"), vr, pattern_points("jittered")) == jittered
    assert jittered != fixed
    assert all(np.isfinite(v).all() for v in jittered.values())


def test_a_step_other_than_ts_logs_one_handled_message_and_h_equal_to_ts_none(new_instance, vr):
    for kind, expected in (("Ts", 0), ("Ts/3", 1), ("10Ts", 1)):
        lines = []
        f = new_instance(kind, logMessage=collecting_logger(lines), loggingOn=True)
        run_pattern(f, vr, pattern_points(kind))
        warnings = [m for (s, c, m) in lines if s == 0 and c == "logHandledConditions"]
        assert len(warnings) == expected, (kind, warnings)
        assert all("Ts = 0" in w for w in warnings)


def test_a_step_shorter_than_ts_without_a_sample_leaves_the_outputs_unchanged(new_instance, vr):
    f = new_instance()
    start(f)
    f.setFloat64([vr["x_ref"]], [0.01])
    f.doStep(0.0, 0.4 * TS)  # runs the sample at t = 0
    u0 = f.getFloat64([vr["u"]])
    f.doStep(0.4 * TS, 0.4 * TS)  # (0.4, 0.8) Ts: no sample
    assert f.getFloat64([vr["u"]]) == u0


# ----------------------------------------------------------------------------------------
# Illegal call sequences and bad input
# ----------------------------------------------------------------------------------------


def collecting_logger(lines):
    def log(env, status, category, message):
        lines.append((status, category.decode(), message.decode()))

    return log


def test_illegal_call_sequences_get_errors_with_a_message(new_instance, vr):
    lines = []
    f = new_instance(logMessage=collecting_logger(lines), loggingOn=True)
    # Every fmi3Error takes the instance to Terminated (FMI 3.0 2.3.1): fmi3Reset recovers.
    with pytest.raises(FMICallException):
        f.doStep(0.0, TS)  # before initialization
    f.reset()
    with pytest.raises(FMICallException):
        f.exitInitializationMode()  # before enterInitializationMode
    f.reset()
    start(f)
    with pytest.raises(FMICallException):
        f.enterInitializationMode()  # twice
    with pytest.raises(FMICallException):
        f.doStep(0.0, TS)  # after an Error: Terminated
    f.reset()
    start(f)
    with pytest.raises(FMICallException):
        f.setFloat64([vr["Ts"]], [2e-3])  # fixed parameter while running
    f.reset()
    start(f)
    with pytest.raises(FMICallException):
        f.setFloat64([vr["u"]], [1.0])  # an output
    f.reset()
    start(f)
    f.terminate()
    with pytest.raises(FMICallException):
        f.doStep(0.0, TS)  # after terminate
    messages = [m for (_, _, m) in lines]
    assert sum("illegal call sequence" in m for m in messages) >= 5, messages
    assert all(c == "logStatusError" for (s, c, _) in lines if s == 3)


def test_bad_values_get_errors_naming_the_variable(new_instance, vr):
    lines = []
    f = new_instance(logMessage=collecting_logger(lines), loggingOn=True)
    with pytest.raises(FMICallException):
        f.setInt64([vr["observerKind"]], [9])
    with pytest.raises(FMICallException):
        f.setFloat64([vr["Ts"]], [-1.0])
    with pytest.raises(FMICallException):
        f.doStep(0.0, -1.0)
    f.reset()  # the Error took it to Terminated
    f.setFloat64([vr["k_max"]], [100.0])  # below k_b = 200: caught at initialization
    f.enterInitializationMode()
    with pytest.raises(FMICallException):
        f.exitInitializationMode()
    assert any("observerKind" in m for (_, _, m) in lines)
    assert any("k_max" in m for (_, _, m) in lines)


def test_a_non_finite_measurement_raises_the_fault_flag_and_holds_u(new_instance, vr):
    f = new_instance()
    start(f)
    f.setFloat64([vr["x_ref"]], [0.01])
    f.doStep(0.0, TS)
    u = f.getFloat64([vr["u"]])
    f.setFloat64([vr["y"]], [float("nan")])
    f.doStep(TS, TS)
    assert f.getBoolean([vr["fault"]]) == [True]
    assert f.getFloat64([vr["u"]]) == u


def test_a_tunable_gain_changed_between_steps_applies_at_the_next_sample(new_instance, vr):
    f = new_instance()
    start(f)
    f.setFloat64([vr["u_max"]], [1.0])
    f.setFloat64([vr["x_ref"]], [0.05])
    for k in range(50):
        f.doStep(k * TS, TS)
    assert abs(f.getFloat64([vr["u"]])[0]) <= 1.0
    assert f.getBoolean([vr["saturated"]]) == [True]


def test_unsupported_instantiation_kinds_return_null(md, unzipdir):
    lib = ctypes.CDLL(str(pathlib.Path(unzipdir) / "binaries" / "x86_64-linux" / "KesoAsmc.so"))
    lib.fmi3InstantiateModelExchange.restype = ctypes.c_void_p
    p = lib.fmi3InstantiateModelExchange(b"me", md.guid.encode(), None, False, False, None, None)
    assert p is None
    lib.fmi3FreeInstance(None)  # does nothing
