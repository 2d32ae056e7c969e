"""The one FMU loader (keso_asmc.fmus) sets and reads every variable with the function of its
DECLARED type, in FMI 3.0 and FMI 2.0, and parses values given as text (a command line's)."""
from types import SimpleNamespace

import pytest

from keso_asmc import fmus


class Recorder:
    """Stands in for fmpy's FMU3Slave / FMU2Slave: records each set<Type>(vrs, values) call."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        if name.startswith(("set", "get")):
            return lambda vrs, values=None: self.calls.append((name, vrs, values)) or [0]
        raise AttributeError(name)


def variable(name, type_, vr, items=()):
    declared = SimpleNamespace(items=[SimpleNamespace(name=n, value=str(v)) for n, v in items])
    return SimpleNamespace(name=name, type=type_, valueReference=vr, declaredType=declared)


def instance(version, *variables):
    inst = fmus.Instance.__new__(fmus.Instance)
    inst.archive = SimpleNamespace(path=SimpleNamespace(name="Plant.fmu"))
    inst.vars = {v.name: v for v in variables}
    inst.version = version
    inst._types = fmus.FMI3_TYPES if version == 3 else fmus.FMI2_TYPES
    inst.slave = Recorder()
    return inst


@pytest.mark.parametrize("type_", ["Int8", "Int16", "Int32", "Int64", "UInt8", "UInt16", "UInt32", "UInt64"])
def test_an_fmi3_integer_is_set_with_its_own_width(type_):
    f = instance(3, variable("n", type_, 7))
    f.set("n", "12")
    assert f.slave.calls == [(f"set{type_}", [7], [12])]


def test_fmi3_floats_booleans_strings_and_enumerations_by_item_name_or_value():
    f = instance(3, variable("g", "Float32", 1), variable("k", "Float64", 2), variable("on", "Boolean", 3),
                 variable("tag", "String", 4), variable("kind", "Enumeration", 5, [("PID", 1), ("KESO_ASMC", 2)]))
    f.set_parameters({"g": "0.5", "k": 3, "on": "false", "tag": 42, "kind": "KESO_ASMC"})
    f.set("kind", 1)
    assert f.slave.calls == [("setFloat32", [1], [0.5]), ("setFloat64", [2], [3.0]), ("setBoolean", [3], [False]),
                             ("setString", [4], ["42"]), ("setInt64", [5], [2]), ("setInt64", [5], [1])]


def test_fmi2_types_use_the_fmi2_setters():
    f = instance(2, variable("n", "Integer", 1), variable("x", "Real", 2), variable("on", "Boolean", 3),
                 variable("kind", "Enumeration", 4, [("a", 1), ("b", 2)]))
    f.set_parameters({"n": "3", "x": "1e-3", "on": "1", "kind": "b"})
    assert f.slave.calls == [("setInteger", [1], [3]), ("setReal", [2], [1e-3]), ("setBoolean", [3], [True]),
                             ("setInteger", [4], [2])]


def test_bad_values_are_refused_naming_the_variable():
    f = instance(3, variable("n", "Int32", 1), variable("on", "Boolean", 2),
                 variable("kind", "Enumeration", 3, [("PID", 1)]))
    with pytest.raises(ValueError, match="`n` \\(Int32\\) takes an integer"):
        f.set("n", 2.5)
    with pytest.raises(ValueError, match="`on` \\(Boolean\\)"):
        f.set("on", "yes")
    with pytest.raises(ValueError, match="`kind`: 'LESO' is not one of \\['PID'\\]"):
        f.set("kind", "LESO")
    with pytest.raises(ValueError, match="`kind`: 4 is not one of"):
        f.set("kind", 4)
    with pytest.raises(fmus.MissingFmu, match="Plant.fmu has no variable `m`"):
        f.set("m", 1)
    assert f.slave.calls == []


def test_typed_reads_use_the_getter_of_the_declared_type():
    f = instance(3, variable("n", "UInt16", 9))
    f.value("n")
    assert f.slave.calls == [("getUInt16", [9], None)]


def test_the_tuners_fmpy_engine_sets_with_the_declared_type_too():
    from keso_asmc.tuner import engines
    from keso_asmc.tuner.loop import Variable

    f = Recorder()
    engines._set(f, 3, Variable("n", 4, "Integer", "parameter", "fixed", "1", "Int32"), 5)
    engines._set(f, 2, Variable("n", 4, "Integer", "parameter", "fixed", "1", "Integer"), 5)
    assert f.calls == [("setInt32", [4], [5]), ("setInteger", [4], [5])]
