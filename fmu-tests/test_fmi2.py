"""The FMI 2.0 FMUs (dist/<Name>-fmi2.fmu) seen from fmpy: conformance, the same interface as
the FMI 3.0 FMUs, and the same samples as them, bitwise, in the closed loop of the three FMUs
and in simulate_fmu; FMU states (also across the two FMI versions), the FMI 2.0 state machine,
the logger and the resource location."""
import ctypes
import math
import pathlib
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CoSimulation,
    fmi2LastSuccessfulTime,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from lxml import etree

import fmpy

from keso_asmc.testing.fmi2 import DIST, TS, Both, start, get_real, set_real, closed_loop, drive

ROOT = pathlib.Path(__file__).resolve().parent.parent
MODELS = ["KesoAsmc", "EhaPlant", "TrapezoidReference"]


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = Both(name, tmp_path_factory.mktemp(name))
        return cache[name]

    return get


@pytest.fixture
def slave(both):
    """slave(name, version=2, ...) -> an instantiated FMU2Slave / FMU3Slave, freed afterwards."""
    made = []

    def make(name, version=2, instance="i", callbacks=None, loggingOn=False):
        b = both(name)
        if version == 2:
            f = FMU2Slave(guid=b.md2.guid, unzipDirectory=b.dir2, modelIdentifier=name, instanceName=instance)
            f.instantiate(callbacks=callbacks, loggingOn=loggingOn)
        else:
            f = FMU3Slave(guid=b.md3.guid, unzipDirectory=b.dir3, modelIdentifier=name, instanceName=instance)
            f.instantiate()
        made.append(f)
        return f

    yield make
    for f in made:
        f.freeInstance()


class Logged:
    """fmi2CallbackFunctions whose logger records (environment, instance, status, category, message)."""

    def __init__(self, environment=1234):
        self.lines = []

        def log(env, instance, status, category, message):
            self.lines.append((env, instance.decode(), status, category.decode(), message.decode()))

        self._cb = fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._cb
        self.callbacks.componentEnvironment = ctypes.c_void_p(environment)

    def messages(self):
        return [m for (_, _, _, _, m) in self.lines]


# ----------------------------------------------------------------------------------------
# Conformance
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", MODELS)
def test_fmpy_validation_reports_no_problem(both, name):
    assert validate_fmu(str(both(name).path2)) == []


@pytest.mark.parametrize("name", MODELS)
def test_model_description_validates_against_the_fmi2_schema_shipped_with_fmpy(both, name):
    xsd = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    schema = etree.XMLSchema(etree.parse(str(xsd)))
    with zipfile.ZipFile(both(name).path2) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    assert schema.validate(doc), schema.error_log


@pytest.mark.parametrize("name", MODELS)
def test_the_archive_has_binaries_linux64_and_the_binary_exports_the_44_fmi2_functions(both, name):
    b = both(name)
    names = set(zipfile.ZipFile(b.path2).namelist())
    assert {"modelDescription.xml", f"binaries/linux64/{name}.so", "documentation/index.html",
            "documentation/licenses/license.txt", "documentation/licenses/third-party.txt", "model.png"} <= names
    assert zipfile.ZipFile(b.path2).read("model.png")[:8] == b"\x89PNG\r\n\x1a\n"
    assert zipfile.ZipFile(b.path3).read("terminalsAndIcons/icon.png") == zipfile.ZipFile(b.path2).read("model.png")
    if shutil.which("nm") is None:
        pytest.skip("nm not installed")
    so = pathlib.Path(b.dir2) / "binaries" / "linux64" / f"{name}.so"
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    syms = sorted(line.split()[-1] for line in out.stdout.splitlines() if line.strip())
    fmi2 = [s for s in syms if s.startswith("fmi2")]
    assert len(fmi2) == 44, fmi2
    # Exactly the standard's functions (issue 16, point 7: no fmi-sys `callback_log`).
    assert sorted(set(syms) - set(fmi2)) == []


@pytest.mark.parametrize("name", MODELS)
def test_the_same_variables_units_and_defaults_as_the_fmi3_fmu(both, name):
    b = both(name)
    assert b.md2.fmiVersion == "2.0" and b.md3.fmiVersion == "3.0"
    assert b.md2.guid != b.md3.guid
    to2 = {"Float64": "Real", "Int64": "Integer", "Enumeration": "Enumeration", "Boolean": "Boolean"}
    v2 = {v.name: v for v in b.md2.modelVariables}
    v3 = {v.name: v for v in b.md3.modelVariables if v.causality != "independent"}
    # FMI 2.0 makes the independent variable optional; ours is left out (libcosim refuses a
    # Real without start, and the independent variable may have none).
    assert [v.name for v in b.md3.modelVariables if v.causality == "independent"] == ["time"]
    # After them, each Enumeration parameter's Integer override (a parameter of its own: its
    # own value reference, start 0 = follow the Enumeration) for importers that skip FMI 2.0
    # Enumerations (libcosim, ecos).
    enums = [n for n, v in v3.items() if v.type == "Enumeration" and v.causality == "parameter"]
    assert list(v2) == list(v3) + [f"{n}Integer" for n in enums]
    for n in enums:
        a, c = v3[n], v2[f"{n}Integer"]
        items = [int(i.value) for i in a.declaredType.items]
        assert (c.type, c.valueReference, c.causality, c.variability, c.start) == (
            "Integer", a.valueReference + 1000, a.causality, a.variability, "0"), n
        assert (int(c.min), int(c.max)) == (0, max(items)), n
        assert f"0 = use the Enumeration `{n}`" in c.description, n
    vrs = [v.valueReference for v in b.md2.modelVariables if v.type in ("Integer", "Enumeration")]
    assert len(vrs) == len(set(vrs)), "an Integer/Enumeration value reference is shared (an alias set)"
    v2 = {n: v for n, v in v2.items() if n in v3}
    for n, a in v3.items():
        c = v2[n]
        assert (c.valueReference, c.causality, c.variability, c.description) == (
            a.valueReference, a.causality, a.variability, a.description), n
        assert c.type == to2[a.type], n
        assert c.unit == a.unit or (a.type != "Float64" and c.unit is None), n
        if a.type == "Int64":  # the low 32 bits, signed (xml2.int64_as_fmi2)
            low = int(a.start) & 0xFFFFFFFF
            assert int(c.start) == (low - (1 << 32) if low >= 1 << 31 else low), n
        else:
            assert str(c.start) == str(a.start), n
    assert b.md2.coSimulation.canGetAndSetFMUstate and b.md2.coSimulation.canSerializeFMUstate


# ----------------------------------------------------------------------------------------
# Same results as the FMI 3.0 FMUs
# ----------------------------------------------------------------------------------------


def test_the_closed_loop_of_the_fmi2_fmus_gives_bitwise_the_samples_of_the_fmi3_fmus(slave, both):
    """Both front ends drive the same instance logic and model code: not a tolerance, the
    same bits (5 s, one full cycle of the reference, 5000 samples of 8 signals)."""
    r2 = closed_loop(slave, both, 2)
    r3 = closed_loop(slave, both, 3)
    assert np.array_equal(r2, r3)
    # and it is a real closed loop: the plant follows the 1 m reference
    assert np.max(np.abs(r2[:, 6] - r2[:, 0])) < 7.5e-3
    assert np.ptp(r2[:, 0]) > 0.9


def test_simulate_fmu_gives_bitwise_the_samples_of_the_fmi3_fmu(both):
    table = np.array([(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 0.01, 0.0), (0.5, 0.01, 0.004)],
                     dtype=[("time", float), ("x_ref", float), ("y", float)])
    kw = dict(stop_time=0.5, output_interval=1e-3, input=table,
              start_values={"controllerKind": 2, "lambda": 50.0, "R": 1e-8},
              output=["u", "x1_hat", "x2_hat", "d_hat", "k_s", "saturated"])
    r2 = simulate_fmu(str(both("KesoAsmc").path2), **kw)
    r3 = simulate_fmu(str(both("KesoAsmc").path3), **kw)
    assert len(r2) == 501
    for n in kw["output"]:
        assert np.array_equal(r2[n], r3[n]), n
    assert np.any(r2["u"] != 0.0)


def test_simulate_fmu_runs_the_fmi2_plant_with_an_input_table(both):
    table = np.array([(0.0, 0.0), (0.2, 2.0), (0.5, 2.0)], dtype=[("time", float), ("u", float)])
    r = simulate_fmu(str(both("EhaPlant").path2), stop_time=0.5, output_interval=1e-3, input=table,
                     output=["x", "v", "p_L"])
    assert len(r) == 501 and np.all(np.isfinite(r["x"]))
    assert r["x"][-1] != r["x"][0]  # the pump moved the piston


# ----------------------------------------------------------------------------------------
# FMU states, also across the FMI versions
# ----------------------------------------------------------------------------------------


def test_at_a_step_of_5_ts_the_fmi2_front_end_samples_once_per_step_logs_once_and_equals_fmi3(slave, both):
    """Issue 11 through FMI 2.0: the same glue, so h = 5 Ts gives bitwise the FMI 3.0 samples,
    tracks (no end-stop contact), and fmi2DoStep logs the message once; h = Ts logs none."""
    logs = {}
    rows = {}
    for h in (TS, 5 * TS):
        logged = Logged()
        ctrl = slave("KesoAsmc", 2, f"h{h}", callbacks=logged.callbacks, loggingOn=True)
        rows[h] = closed_loop(slave, both, 2, n=round(5.0 / h), h=h, controller=ctrl)
        # The step message of a handled condition: fmi2OK, category logHandledConditions.
        logs[h] = [m for (_, _, status, cat, m) in logged.lines if cat == "logHandledConditions" and status == 0]
    assert logs[TS] == []
    assert len(logs[5 * TS]) == 1 and "h = 5 Ts" in logs[5 * TS][0], logs[5 * TS]
    assert np.array_equal(rows[5 * TS], closed_loop(slave, both, 3, n=1000, h=5 * TS))
    r = rows[5 * TS]
    assert np.max(np.abs(r[:, 6] - r[:, 0])) < 7.5e-3
    assert np.mean(np.abs(r[:, 6] - r[:, 0])) <= 3 * np.mean(np.abs(rows[TS][:, 6] - rows[TS][:, 0]))


def test_a_state_taken_while_stepping_at_2_ts_continues_identically_after_a_round_trip(slave, both):
    """The sampling record (last sample, last h, warnings given, the interval in use) is part
    of the FMU state: a restored or deserialized state continues bitwise at h = 2 Ts."""
    vr = both("KesoAsmc").vr

    def drive2(f, k0, n):
        out = []
        for k in range(k0, k0 + n):
            t = k * 2 * TS
            set_real(f, [vr["x_ref"], vr["y"]], [0.01 * math.sin(7 * t), 0.009 * math.sin(7 * t - 0.2)])
            f.doStep(t, 2 * TS)
            out.append(tuple(get_real(f, [vr[n] for n in ("u", "x1_hat", "x2_hat", "x3_hat", "d_hat", "k_s")])))
        return out

    f = slave("KesoAsmc", 2, "a")
    start(f)
    drive2(f, 0, 50)
    s = f.getFMUstate()
    blob = f.serializeFMUstate(s)
    ahead = drive2(f, 50, 100)
    f.setFMUstate(s)
    assert drive2(f, 50, 100) == ahead
    f.freeFMUstate(s)
    g = slave("KesoAsmc", 2, "b")
    t = g.deSerializeFMUstate(blob)
    g.setFMUstate(t)
    assert drive2(g, 50, 100) == ahead
    g.freeFMUstate(t)


def test_get_set_and_serialized_fmu_states_continue_identically(slave, both):
    vr = both("KesoAsmc").vr
    f = slave("KesoAsmc", 2, "a")
    start(f)
    drive(f, vr, 0, 100)
    s = f.getFMUstate()
    blob = f.serializeFMUstate(s)
    ahead = drive(f, vr, 100, 200)
    f.setFMUstate(s)
    assert drive(f, vr, 100, 200) == ahead
    f.freeFMUstate(s)
    g = slave("KesoAsmc", 2, "b")
    t = g.deSerializeFMUstate(blob)
    g.setFMUstate(t)
    assert drive(g, vr, 100, 200) == ahead
    g.freeFMUstate(t)
    assert bytes(blob[:8]) == b"RSFMUST\0"


def test_a_state_serialized_by_the_fmi3_fmu_continues_in_the_fmi2_fmu_and_back(slave, both):
    """The same portable format: a state is the model's, not the FMI version's."""
    vr = both("KesoAsmc").vr
    f3 = slave("KesoAsmc", 3, "three")
    start(f3)
    drive(f3, vr, 0, 150)
    s3 = f3.getFMUState()
    blob3 = bytes(f3.serializeFMUState(s3))
    f3.freeFMUState(s3)
    ahead = drive(f3, vr, 150, 100)
    f2 = slave("KesoAsmc", 2, "two")
    s2 = f2.deSerializeFMUstate(blob3)
    f2.setFMUstate(s2)
    assert drive(f2, vr, 150, 100) == ahead
    # and back: the FMI 2.0 FMU's bytes restore the FMI 3.0 FMU
    blob2 = bytes(f2.serializeFMUstate(s2))
    f2.freeFMUstate(s2)
    assert blob2 == blob3
    t3 = f3.deserializeFMUState(blob2)
    f3.setFMUState(t3)
    assert drive(f3, vr, 150, 100) == ahead
    f3.freeFMUState(t3)


def test_corrupted_serialized_states_are_refused(slave):
    f = slave("KesoAsmc")
    start(f)
    s = f.getFMUstate()
    blob = bytearray(f.serializeFMUstate(s))
    f.freeFMUstate(s)
    blob[len(blob) // 2] ^= 1
    with pytest.raises(FMICallException):
        f.deSerializeFMUstate(bytes(blob))


def test_reset_gives_an_identical_rerun(slave, both):
    vr = both("KesoAsmc").vr
    f = slave("KesoAsmc")
    start(f)
    first = drive(f, vr, 0, 200)
    f.reset()
    start(f)
    assert drive(f, vr, 0, 200) == first


# ----------------------------------------------------------------------------------------
# State machine, logger, types, resource location
# ----------------------------------------------------------------------------------------


def test_illegal_call_sequences_get_errors_in_fmi2_terms_and_the_logger_gets_its_environment(slave, both):
    vr = both("KesoAsmc").vr
    log = Logged(environment=4711)
    f = slave("KesoAsmc", callbacks=log.callbacks, instance="ctl")
    # Every fmi2Error takes the slave to the error state (FMI 2.0 4.2.4): fmi2Reset recovers.
    with pytest.raises(FMICallException):
        f.doStep(0.0, TS)
    f.reset()
    with pytest.raises(FMICallException):
        f.exitInitializationMode()
    f.reset()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    with pytest.raises(FMICallException):
        f.setupExperiment(startTime=0.0)  # only in instantiated
    f.reset()
    start(f)
    with pytest.raises(FMICallException):
        f.setReal([vr["Ts"]], [2e-3])  # fixed parameter after initialization
    with pytest.raises(FMICallException):
        f.doStep(0.0, TS)  # in the error state
    f.reset()
    start(f)
    with pytest.raises(FMICallException):
        f.doStep(0.5, TS)  # not the FMU's time
    text = "\n".join(log.messages())
    assert "illegal call sequence: fmi2DoStep is not allowed in instantiated" in text
    assert "illegal call sequence: fmi2DoStep is not allowed in error" in text
    assert "fmi2ExitInitializationMode is not allowed in instantiated" in text
    assert "fmi2SetupExperiment is not allowed in initializationMode" in text
    assert "`Ts` is a fixed parameter and can only be set before fmi2ExitInitializationMode" in text
    assert "fmi3" not in text and "Float64" not in text
    assert all(env == 4711 and inst == "ctl" and cat for (env, inst, _, cat, _) in log.lines)
    assert {cat for (_, _, _, cat, _) in log.lines} == {"logStatusError"}


def _controller_run(slave, both, settings, n=300):
    """The closed loop's u for n steps, with the controller given `settings` (name, value)
    in order by fmi2SetInteger / fmi2SetReal / fmi2SetBoolean before initialization; and
    the controller's fmi2GetInteger of controllerKind and controllerKindInteger after it."""
    b = both("KesoAsmc")
    types = {v.name: v.type for v in b.md2.modelVariables}
    ctrl = slave("KesoAsmc", 2, f"kesoasmc{len(settings)}")
    for name, value in settings:
        setter = {"Real": ctrl.setReal, "Integer": ctrl.setInteger, "Enumeration": ctrl.setInteger,
                  "Boolean": ctrl.setBoolean}[types[name]]
        setter([b.vr[name]], [value])
    rows = closed_loop(slave, both, 2, n=n, controller=ctrl)
    kinds = ctrl.getInteger([b.vr["controllerKind"], b.vr["controllerKindInteger"]])
    return rows[:, 2], kinds


def test_the_integer_override_and_the_enumeration_are_independent_parameters(slave, both):
    """controllerKindInteger (0 = follow controllerKind, else the item used instead) and
    controllerKind: each setter changes only its own parameter, each getter returns its own,
    and the law in effect (seen in u of the closed loop, bitwise) is the override's where it
    is not 0. ControllerKind items: 1 = ASMC, 2 = SMC, 3 = PID (KesoAsmc.toml)."""
    asmc, kinds = _controller_run(slave, both, [])
    assert kinds == [1, 0]
    smc, kinds = _controller_run(slave, both, [("controllerKind", 2)])
    assert kinds == [2, 0]
    assert not np.array_equal(asmc, smc)  # the run tells the laws apart
    u, kinds = _controller_run(slave, both, [("controllerKindInteger", 2)])
    assert kinds == [1, 2] and np.array_equal(u, smc)
    u, kinds = _controller_run(slave, both, [("controllerKind", 2), ("controllerKindInteger", 1)])
    assert kinds == [2, 1] and np.array_equal(u, asmc)
    u, kinds = _controller_run(slave, both, [("controllerKindInteger", 1), ("controllerKind", 2)])
    assert kinds == [2, 1] and np.array_equal(u, asmc)
    # 0 follows the Enumeration again
    u, kinds = _controller_run(slave, both, [("controllerKindInteger", 3), ("controllerKindInteger", 0),
                                             ("controllerKind", 2)])
    assert kinds == [2, 0] and np.array_equal(u, smc)


def test_writing_every_start_value_in_document_order_keeps_the_users_enumeration(slave, both):
    """An importer that writes each parameter's value in modelDescription.xml order, the
    user's controllerKind = SMC and every other parameter's start value (so the override's
    start 0 after it), runs SMC: the override does not undo the Enumeration (with an alias of
    start 1, the last write would have been ASMC)."""
    b = both("KesoAsmc")
    smc, _ = _controller_run(slave, both, [("controllerKind", 2)])
    cast = {"Real": float, "Integer": int, "Enumeration": int, "Boolean": lambda s: s == "true"}
    settings = [(v.name, 2 if v.name == "controllerKind" else cast[v.type](v.start))
                for v in b.md2.modelVariables
                if v.causality == "parameter" and v.start is not None]
    names = [n for n, _ in settings]
    assert names.index("controllerKindInteger") > names.index("controllerKind")
    u, kinds = _controller_run(slave, both, settings)
    assert kinds == [2, 0] and np.array_equal(u, smc)


@pytest.mark.parametrize("bad", [4, -1, 1000])
def test_an_integer_override_outside_0_and_the_items_is_refused_with_an_error(slave, both, bad):
    vr = both("KesoAsmc").vr
    log = Logged()
    f = slave("KesoAsmc", callbacks=log.callbacks, loggingOn=True)
    f.setInteger([vr["controllerKindInteger"]], [2])
    with pytest.raises(FMICallException) as e:
        f.setInteger([vr["controllerKindInteger"]], [bad])
    assert "(error)" in str(e.value)  # fmi2Error
    text = "\n".join(log.messages())
    assert (f"`controllerKindInteger` = {bad} is refused: it takes 0 = use the Enumeration "
            "`controllerKind`, or 1 = ASMC, 2 = SMC, 3 = PID") in text
    f.reset()  # the error state: only reset or free
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    assert f.getInteger([vr["controllerKind"], vr["controllerKindInteger"]]) == [1, 0]


def test_a_restored_fmu_state_gives_the_kind_in_effect_back_as_the_enumeration(slave, both):
    """An FMU state holds the value in effect only (the model's): restored after the two
    parameters were set otherwise (here after fmi2Reset), the Enumeration takes the state's
    kind and the override is 0 (follow) again; unchanged ones keep their own values."""
    vr = both("KesoAsmc").vr
    f = slave("KesoAsmc")
    f.setInteger([vr["controllerKindInteger"]], [2])
    start(f)
    state = f.getFMUstate()
    assert f.getInteger([vr["controllerKind"], vr["controllerKindInteger"]]) == [1, 2]
    f.setFMUstate(state)
    assert f.getInteger([vr["controllerKind"], vr["controllerKindInteger"]]) == [1, 2]
    f.reset()
    f.setInteger([vr["controllerKind"]], [3])
    start(f)
    f.setFMUstate(state)
    assert f.getInteger([vr["controllerKind"], vr["controllerKindInteger"]]) == [2, 0]
    f.freeFMUstate(state)


def test_wrong_types_and_bad_values_are_refused_naming_the_variable(slave, both):
    vr = both("KesoAsmc").vr
    log = Logged()
    f = slave("KesoAsmc", callbacks=log.callbacks)
    # A value the variable cannot take: fmi2Discard, the slave goes on.
    with pytest.raises(FMICallException):
        f.setInteger([vr["controllerKind"]], [7])
    with pytest.raises(FMICallException):
        f.setReal([vr["Ts"]], [-1.0])
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    with pytest.raises(FMICallException):
        f.getInteger([vr["u"]])  # an fmi2Error: the error state
    f.reset()
    text = "\n".join(log.messages())
    assert "variable `u` (value reference 10) is of type Real" in text
    assert "7 is not an item of enumeration ControllerKind" in text
    assert "`Ts` = -1 is below its minimum 0" in text
    f.setInteger([vr["controllerKind"]], [3])
    f.setBoolean([vr["useKnownState"]], [True])
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()  # FMI 2.0 has no getter in instantiated
    assert f.getInteger([vr["controllerKind"]]) == [3]
    assert f.getBoolean([vr["useKnownState"]]) == [True]


def test_the_64_bit_noise_seed_is_an_fmi2_integer_of_its_low_32_bits(slave, both):
    """FMI 2.0 Integer is 32-bit: noiseSeed is its low 32 bits (reinterpreted as signed), a
    set replaces them and keeps the high 32 bits of the FMI 3.0 start (crates/fmi-export/src/
    xml2.rs, int64_as_fmi2). The FMI 2.0 start is therefore exactly the FMI 3.0 default, and
    a set n is the FMI 3.0 seed (start & ~0xffffffff) | (n & 0xffffffff): the same noise."""
    b = both("EhaPlant")
    seed3 = next(v for v in b.md3.modelVariables if v.name == "noiseSeed")
    seed2 = next(v for v in b.md2.modelVariables if v.name == "noiseSeed")
    low = int(seed3.start) & 0xFFFFFFFF
    assert seed2.type == "Integer"
    assert int(seed2.start) == (low - (1 << 32) if low >= 1 << 31 else low)
    vr = b.vr["noiseSeed"]

    def noise(version, seed):
        p = slave("EhaPlant", version, f"p{version}{seed}")
        if version == 2:
            p.setInteger([vr], [seed])
        else:
            p.setInt64([vr], [seed])
        p.setBoolean([b.vr["noiseEnabled"]], [True])
        start(p)
        out = []
        for k in range(20):
            p.doStep(k * 1e-3, 1e-3)
            out.append(get_real(p, [b.vr["noise"]])[0])
        if version == 2:
            assert p.getInteger([vr]) == [seed]
        return out

    high = int(seed3.start) & ~0xFFFFFFFF
    assert noise(2, int(seed2.start)) == noise(3, int(seed3.start))
    assert noise(2, -7) == noise(3, high | ((-7) & 0xFFFFFFFF))
    assert noise(2, 12345) == noise(3, high | 12345) != noise(2, 12346)
    p = slave("EhaPlant")
    with pytest.raises(FMICallException):
        p.setString([vr], ["12"])


def test_last_successful_time_is_reported_and_nothing_is_ever_pending(slave, both):
    f = slave("KesoAsmc")
    start(f, t0=0.25)
    f.doStep(0.25, TS)
    f.doStep(0.25 + TS, 2 * TS)
    assert f.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(0.25 + 3 * TS, abs=1e-15)


def raw_instantiate(lib, guid, location, log):
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                    ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    c = lib.fmi2Instantiate(b"raw", fmi2CoSimulation, guid.encode(), location, ctypes.addressof(log.callbacks), 0, 0)
    if c:
        lib.fmi2FreeInstance(c)
    return bool(c)


def test_the_resource_location_is_a_file_uri_or_anything_else_with_a_warning(both, tmp_path):
    b = both("KesoAsmc")
    lib = ctypes.CDLL(str(pathlib.Path(b.dir2) / "binaries" / "linux64" / "KesoAsmc.so"))
    res = tmp_path / "my resources" / "ü"
    res.mkdir(parents=True)
    uri = res.as_uri()  # file:///.../my%20resources/%C3%BC
    assert "%20" in uri
    log = Logged()
    for ok in (uri.encode(), uri.replace("file:///", "file:/").encode(), None, b""):
        assert raw_instantiate(lib, b.md2.guid, ok, log), ok
    n = len(log.lines)
    # FMI 2.0 2.1.5 allows http/https/ftp; importers pass plain paths and file://C:/...:
    # the FMUs read no resources, so a warning and an instance (issue 16, point 2).
    for other in (b"http://example.org/resources", b"file://elsewhere/res", b"file:///a%zz",
                  b"/plain/path", b"file://C:/fmu/resources"):
        assert raw_instantiate(lib, b.md2.guid, other, log), other
    assert {s for (_, _, s, _, _) in log.lines[n:]} == {1}  # fmi2Warning
    assert not raw_instantiate(lib, "{not-the-guid}", uri.encode(), log)
    text = "\n".join(log.messages())
    assert "scheme `http`" in text and "remote host `elsewhere`" in text and "percent-encoding" in text
    assert "fmuGUID `{not-the-guid}` does not match" in text


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", MODELS)
def test_the_fmusim_final_fmu_state_file_sequence_with_the_state_itself_freed_does_not_crash(slave, name, version):
    """fmusim of the Reference FMUs (before #682) with --final-fmu-state-file ends a run with
    GetFMUState, SerializedFMUStateSize, SerializeFMUState and then FreeFMUState(S, FMUState):
    the state itself instead of a pointer to it (issue 16, point 8). The same calls on the
    packed binary: the state is recognised, freed, OK; the instance goes on."""
    f = slave(name, version=version)
    start(f)
    f.doStep(0.0, TS)
    f.terminate()
    state = f.getFMUState()
    assert len(f.serializeFMUState(state)) > 0
    free = f.dll.fmi2FreeFMUstate if version == 2 else f.dll.fmi3FreeFMUState
    free.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    free.restype = ctypes.c_int
    assert free(f.component, state) == 0  # fmi2OK / fmi3OK (a handled condition), no crash
    again = f.getFMUState()
    f.freeFMUState(again)


# ----------------------------------------------------------------------------------------
# Display units (issue 15.5)
# ----------------------------------------------------------------------------------------

DISPLAY = {
    "KesoAsmc": {"y": "mm", "x_ref": "mm", "x1_hat": "mm", "x2_hat": "mm/s", "e": "mm", "beta_e": "MPa"},
    "EhaPlant": {"y": "mm", "x": "mm", "v": "mm/s", "p_L": "bar", "p_A": "bar", "p_B": "bar",
                 "omega": "rpm", "F_rope": "kN", "F_L": "kN", "f_f": "kN"},
    "TrapezoidReference": {"x_ref": "mm", "dx_ref": "mm/s"},
}


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("version", [2, 3])
def test_display_units_are_declared_in_the_unit_and_used_by_the_variables(both, name, version):
    b = both(name)
    root = etree.fromstring(zipfile.ZipFile(b.path2 if version == 2 else b.path3).read("modelDescription.xml"))
    units = {u.get("name"): u for u in root.iterfind("UnitDefinitions/Unit")}
    used = {}
    for v in root.iter("ScalarVariable" if version == 2 else "Float64"):
        e = v.find("Real") if version == 2 else v
        if e is not None and e.get("displayUnit"):
            unit = units[e.get("unit")]
            assert e.get("displayUnit") in [d.get("name") for d in unit.iterfind("DisplayUnit")], v.get("name")
            used[v.get("name")] = e.get("displayUnit")
    assert DISPLAY[name].items() <= used.items(), used
    if "m" in units:
        (mm,) = [d for d in units["m"].iterfind("DisplayUnit") if d.get("name") == "mm"]
        assert float(mm.get("factor")) == 1000.0
    if version == 2 and "1" in units:
        assert units["1"].find("BaseUnit") is not None  # dimensionless, said explicitly


def test_the_docs_state_the_noise_seed_starts_the_model_descriptions_declare():
    # docs/src/fmi2.md: "The FMI 2.0 start of `noiseSeed`, 539230209 = 0x20240001, is therefore
    # exactly the FMI 3.0 default 5423832925544382465 = 0x4b45534f20240001".
    start = lambda path: next(v.start for v in read_model_description(str(path)).modelVariables
                              if v.name == "noiseSeed")
    s2, s3 = int(start(DIST / "EhaPlant-fmi2.fmu")), int(start(DIST / "EhaPlant.fmu"))
    assert s2 == s3 & 0xFFFFFFFF and s3 >> 32 == 0x4B45534F
    page = " ".join((ROOT / "docs" / "src" / "fmi2.md").read_text().split())
    assert f"The FMI 2.0 start of `noiseSeed`, {s2} = {s2:#x}, is therefore exactly the FMI 3.0 default {s3} = {s3:#x}" in page
    # and docs/src/fmus/EhaPlant.md, on the FMI 2.0 Integer
    plant = " ".join((ROOT / "docs" / "src" / "fmus" / "EhaPlant.md").read_text().split())
    assert f"bits stay those of the default, {s3 >> 32:#x}): start {s2} is the same default seed" in plant


@pytest.mark.parametrize("version", [2, 3])
def test_preset_is_applied_in_either_order_and_a_value_away_from_its_start_overrides_it(slave, both, version):
    """The preset rule seen through fmpy, FMI 2.0 (an Enumeration is an fmi2Integer) and 3.0:
    the order of the sets does not matter, a parameter set to its start takes the preset's
    value, one set elsewhere keeps its value (lambdaInUse and the observer gain L1 show it)."""
    vr = both("KesoAsmc").vr
    paper = 2  # Preset: Default 1, Paper 2, Legacy 3 (the model description)
    start_lambda, start_q = (float(v.start) for name in ("lambda", "Q")
                             for v in both("KesoAsmc").md2.modelVariables if v.name == name)

    def run(order, values):
        f = slave("KesoAsmc", version, f"p{len(order)}{order[0]}")
        for name in order:
            if name == "preset":
                (f.setInteger if version == 2 else f.setInt64)([vr["preset"]], [paper])
            else:
                set_real(f, [vr[name]], [values[name]])
        start(f)
        return get_real(f, [vr["lambdaInUse"], vr["L1"]])

    at_start = {"lambda": start_lambda, "Q": start_q}
    a = run(["preset", "lambda", "Q"], at_start)
    b = run(["Q", "lambda", "preset"], at_start)
    assert a == b and a[0] == 40.0  # the Paper preset's lambda, whatever the order
    overridden = {"lambda": 55.0, "Q": start_q}
    c = run(["preset", "lambda"], overridden)
    d = run(["lambda", "preset"], overridden)
    assert c == d and c[0] == 55.0 and c[1] == a[1]
