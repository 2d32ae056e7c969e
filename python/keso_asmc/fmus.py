"""The one FMU loader: co-simulation FMUs of FMI 3.0 or 2.0, opened with fmpy and addressed by
variable name.

Value references are looked up in each FMU's modelDescription.xml, never written as numbers.
Values are set and read with the function of the variable's DECLARED type: FMI 3.0 Float32,
Float64, Int8..Int64, UInt8..UInt64, Boolean, Enumeration (fmi3SetInt64), String; FMI 2.0 Real,
Integer, Boolean, Enumeration (fmi2SetInteger), String. A value may be given as text, as on a
command line ("1e-3", "true", "7"); an enumeration by item name ("KESO_discrete") or by value.
The experiments' FMUs are found by role (`FmuArchive.open`), any other FMU by path
(`FmuArchive.load`).
"""
from __future__ import annotations

import ctypes
import os
import pathlib
import shutil
import tempfile
from dataclasses import dataclass

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from . import ROOT

#: (file name in dist/, environment variable that overrides the path)
FMU_FILES = {
    "controller": ("KesoAsmc.fmu", "KESO_ASMC_FMU"),
    "plant": ("EhaPlant.fmu", "EHA_PLANT_FMU"),
    "reference": ("TrapezoidReference.fmu", "TRAPEZOID_REFERENCE_FMU"),
}


class MissingFmu(RuntimeError):
    """An FMU the experiment needs is not there, or lacks a variable it needs."""


def fmu_path(role: str) -> pathlib.Path:
    name, env = FMU_FILES[role]
    path = pathlib.Path(os.environ.get(env, ROOT / "dist" / name))
    if not path.exists():
        raise MissingFmu(
            f"{path} is missing (the {role} FMU): build the FMUs with "
            f"`cargo run --release -p xtask -- fmu` (or point ${env} at it)"
        )
    return path


@dataclass
class FmuArchive:
    """One FMU extracted once; instances are made from it."""

    path: pathlib.Path
    unzipdir: str
    md: object

    @classmethod
    def open(cls, role: str, workdir: str) -> "FmuArchive":
        """One of the experiments' three FMUs ("controller", "plant", "reference"; FMU_FILES)."""
        return cls.load(fmu_path(role), workdir, role)

    @classmethod
    def load(cls, path, workdir: str, label: str = "fmu") -> "FmuArchive":
        """Any co-simulation FMU, FMI 3.0 or 2.0."""
        path = pathlib.Path(path)
        if not path.exists():
            raise MissingFmu(f"{path} is missing")
        md = read_model_description(str(path))
        if md.coSimulation is None:
            raise MissingFmu(f"{path.name} is not a co-simulation FMU")
        unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix=f"{label}-", dir=workdir))
        return cls(path, unzipdir, md)

    @property
    def fmi_version(self) -> int:
        return 3 if self.md.fmiVersion.startswith("3") else 2

    @property
    def variables(self):
        return {v.name: v for v in self.md.modelVariables}

    def require(self, names, why: str):
        missing = [n for n in names if n not in self.variables]
        if missing:
            raise MissingFmu(
                f"{self.path.name} has no variable(s) {', '.join(missing)} needed for {why}; "
                f"rebuild it with `cargo run --release -p xtask -- fmu`"
            )


# Declared type -> (kind, fmpy setter/getter suffix), per FMI version.
FMI3_TYPES = {"Float32": ("float", "Float32"), "Float64": ("float", "Float64"), "Boolean": ("bool", "Boolean"),
              "String": ("str", "String"), "Enumeration": ("enum", "Int64"),
              **{t: ("int", t) for t in ("Int8", "Int16", "Int32", "Int64", "UInt8", "UInt16", "UInt32", "UInt64")}}
FMI2_TYPES = {"Real": ("float", "Real"), "Integer": ("int", "Integer"), "Boolean": ("bool", "Boolean"),
              "String": ("str", "String"), "Enumeration": ("enum", "Integer")}
# The floating-point type of the batched readers and writers.
FLOAT = {3: "Float64", 2: "Real"}


def _integer(var, value) -> int:
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, str):
        try:
            return int(value.strip(), 0)
        except ValueError:
            value = float(value)
    if isinstance(value, float):
        if not value.is_integer():
            raise ValueError(f"`{var.name}` ({var.type}) takes an integer, not {value!r}")
        return int(value)
    return int(value)


def _boolean(var, value) -> bool:
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("true", "1"):
            return True
        if text in ("false", "0"):
            return False
        raise ValueError(f"`{var.name}` (Boolean) takes true/false or 1/0, not {value!r}")
    return bool(value)


def _enumeration(var, value) -> int:
    items = {item.name: int(item.value) for item in var.declaredType.items}
    if isinstance(value, str) and value.strip() in items:
        return items[value.strip()]
    try:
        number = _integer(var, value)
    except ValueError:
        raise ValueError(f"`{var.name}`: {value!r} is not one of {sorted(items)}") from None
    if number not in items.values():
        raise ValueError(f"`{var.name}`: {value!r} is not one of {sorted(items)} (values {sorted(items.values())})")
    return number


def coerce(var, value):
    """`value` as the Python value of the variable's declared type (text parsed as on a command line)."""
    kind = (FMI3_TYPES.get(var.type) or FMI2_TYPES.get(var.type) or (None,))[0]
    if kind == "float":
        return float(value)
    if kind == "int":
        return _integer(var, value)
    if kind == "bool":
        return _boolean(var, value)
    if kind == "enum":
        return _enumeration(var, value)
    if kind == "str":
        return str(value)
    raise TypeError(f"`{var.name}` has type {var.type}, not settable here")


class Instance:
    """An instantiated co-simulation FMU (FMI 3.0 or 2.0) with name-based, typed access and fast
    batched float readers, writers and a stepper for the co-simulation loop."""

    def __init__(self, archive: FmuArchive, name: str, log=None):
        """log: an FMI 3.0 logMessage callback (instanceEnvironment, status, category, message);
        logging is on with it, off without."""
        self.archive = archive
        md = archive.md
        self.vars = archive.variables
        self.version = archive.fmi_version
        cls = FMU3Slave if self.version == 3 else FMU2Slave
        self.slave = cls(
            guid=md.guid,
            unzipDirectory=archive.unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        if log is None:
            self.slave.instantiate(loggingOn=False)
        elif self.version == 3:
            self.slave.instantiate(loggingOn=True, logMessage=log)
        else:
            raise TypeError(f"{archive.path.name}: a log callback is supported for FMI 3.0 FMUs only")
        self._types = FMI3_TYPES if self.version == 3 else FMI2_TYPES

    def var(self, name: str):
        try:
            return self.vars[name]
        except KeyError:
            raise MissingFmu(f"{self.archive.path.name} has no variable `{name}`") from None

    def vr(self, name: str) -> int:
        return self.var(name).valueReference

    def _suffix(self, var) -> str:
        try:
            return self._types[var.type][1]
        except KeyError:
            raise TypeError(f"`{var.name}` has type {var.type}, not settable here") from None

    def set(self, name: str, value):
        """Sets one variable with the setter of its declared type."""
        var = self.var(name)
        getattr(self.slave, f"set{self._suffix(var)}")([var.valueReference], [coerce(var, value)])

    def set_parameters(self, values: dict):
        """Sets parameters (or input start values) by name with the setter of their type."""
        for name, value in values.items():
            self.set(name, value)

    def value(self, name: str):
        """One variable's value, read with the getter of its declared type."""
        var = self.var(name)
        return getattr(self.slave, f"get{self._suffix(var)}")([var.valueReference])[0]

    def get(self, names):
        """Float values by name (one call)."""
        return getattr(self.slave, f"get{FLOAT[self.version]}")([self.vr(n) for n in names])

    def get_bool(self, names):
        return self.slave.getBoolean([self.vr(n) for n in names])

    def enter_initialization(self, t0: float = 0.0):
        if self.version == 3:
            self.slave.enterInitializationMode(startTime=t0)
        else:
            self.slave.setupExperiment(startTime=t0)
            self.slave.enterInitializationMode()

    def start(self, t0: float = 0.0):
        """Initialization at t0 (the parameters and start values set before), then step mode."""
        self.enter_initialization(t0)
        self.slave.exitInitializationMode()

    def _float_vrs(self, names):
        return (ctypes.c_uint32 * len(names))(*[self.vr(x) for x in names])

    def _all_float(self, names) -> bool:
        return all(self.var(x).type == FLOAT[self.version] for x in names)

    def float_reader(self, names):
        """A function returning the values of `names` as floats: a ctypes array filled by one
        call (no allocation) when they are all Float64 (FMI 2.0: Real), else read one by one
        with the getter of each declared type."""
        n = len(names)
        if not self._all_float(names):
            return lambda: [float(self.value(x)) for x in names]
        vrs = self._float_vrs(names)
        buf = (ctypes.c_double * n)()
        comp = self.slave.component
        if self.version == 3:
            call = self.slave.fmi3GetFloat64

            def read():
                call(comp, vrs, n, buf, n)
                return buf
        else:
            call = self.slave.fmi2GetReal

            def read():
                call(comp, vrs, n, buf)
                return buf

        return read

    def float_writer(self, names):
        """A function taking a sequence of len(names) floats and setting them: one call when they
        are all Float64 (FMI 2.0: Real), else one setter of each declared type per variable."""
        n = len(names)
        if not self._all_float(names):
            def write_each(values):
                for x, v in zip(names, values):
                    self.set(x, v)

            return write_each
        vrs = self._float_vrs(names)
        buf = (ctypes.c_double * n)()
        comp = self.slave.component
        if self.version == 3:
            call = self.slave.fmi3SetFloat64

            def write(values):
                buf[:] = values
                call(comp, vrs, n, buf, n)
        else:
            call = self.slave.fmi2SetReal

            def write(values):
                buf[:] = values
                call(comp, vrs, n, buf)

        return write

    def stepper(self):
        """A function doStep(t, h) with preallocated out-arguments."""
        s = self.slave
        comp = s.component
        if self.version == 2:
            call = s.fmi2DoStep

            def step(t, h):
                call(comp, ctypes.c_double(t), ctypes.c_double(h), 1)

            return step
        ev, term, early, last = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
        refs = (ctypes.byref(ev), ctypes.byref(term), ctypes.byref(early), ctypes.byref(last))
        call = s.fmi3DoStep

        def step(t, h):
            call(comp, ctypes.c_double(t), ctypes.c_double(h), ctypes.c_bool(True), *refs)
            if term.value:
                raise RuntimeError(f"{self.archive.path.name} asked to terminate at t = {t}")

        return step

    def free(self):
        try:
            self.slave.terminate()
        finally:
            self.slave.freeInstance()


class Workdir:
    """A temporary directory for the extracted FMUs, removed on exit."""

    def __enter__(self):
        self.path = tempfile.mkdtemp(prefix="eha-experiments-")
        return self.path

    def __exit__(self, *exc):
        shutil.rmtree(self.path, ignore_errors=True)
