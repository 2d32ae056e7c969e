"""The three FMUs of the experiments, opened with fmpy's FMU3Slave and addressed by name.

Value references are looked up in each FMU's modelDescription.xml, never written as numbers;
parameters are set with the setter of their declared type (Float64, Int64/Enumeration,
Boolean). Enumeration parameters may be given by item name ("KESO_discrete") or by value.
"""
from __future__ import annotations

import ctypes
import os
import pathlib
import shutil
import tempfile
from dataclasses import dataclass

from fmpy import extract, read_model_description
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
        path = fmu_path(role)
        md = read_model_description(str(path))
        unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix=f"{role}-", dir=workdir))
        return cls(path, unzipdir, md)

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


class Instance:
    """An instantiated co-simulation FMU with name-based access and fast batched getters."""

    def __init__(self, archive: FmuArchive, name: str):
        self.archive = archive
        md = archive.md
        self.vars = archive.variables
        self.slave = FMU3Slave(
            guid=md.guid,
            unzipDirectory=archive.unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(loggingOn=False)

    def vr(self, name: str) -> int:
        try:
            return self.vars[name].valueReference
        except KeyError:
            raise MissingFmu(f"{self.archive.path.name} has no variable `{name}`") from None

    def _enum_value(self, var, value):
        if isinstance(value, str):
            items = {item.name: int(item.value) for item in var.declaredType.items}
            if value not in items:
                raise ValueError(f"`{var.name}`: {value!r} is not one of {sorted(items)}")
            return items[value]
        return int(value)

    def set_parameters(self, values: dict):
        """Sets parameters (or input start values) by name with the setter of their type."""
        for name, value in values.items():
            var = self.vars.get(name)
            if var is None:
                raise MissingFmu(f"{self.archive.path.name} has no variable `{name}`")
            if var.type == "Float64":
                self.slave.setFloat64([var.valueReference], [float(value)])
            elif var.type == "Enumeration":
                self.slave.setInt64([var.valueReference], [self._enum_value(var, value)])
            elif var.type in ("Int64", "Int32", "UInt64", "UInt32"):
                getattr(self.slave, f"set{var.type}")([var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self.slave.setBoolean([var.valueReference], [bool(value)])
            else:
                raise TypeError(f"`{name}` has type {var.type}, not settable here")

    def get(self, names):
        """Float64 values by name (one call)."""
        return self.slave.getFloat64([self.vr(n) for n in names])

    def get_bool(self, names):
        return self.slave.getBoolean([self.vr(n) for n in names])

    def start(self, t0: float = 0.0):
        self.slave.enterInitializationMode(startTime=t0)
        self.slave.exitInitializationMode()

    def float_reader(self, names):
        """A function returning the Float64 values of `names` as a ctypes array (no allocation)."""
        n = len(names)
        vrs = (ctypes.c_uint32 * n)(*[self.vr(x) for x in names])
        buf = (ctypes.c_double * n)()
        call, comp = self.slave.fmi3GetFloat64, self.slave.component

        def read():
            call(comp, vrs, n, buf, n)
            return buf

        return read

    def float_writer(self, names):
        """A function taking a sequence of len(names) floats and setting them (one call)."""
        n = len(names)
        vrs = (ctypes.c_uint32 * n)(*[self.vr(x) for x in names])
        buf = (ctypes.c_double * n)()
        call, comp = self.slave.fmi3SetFloat64, self.slave.component

        def write(values):
            buf[:] = values
            call(comp, vrs, n, buf, n)

        return write

    def stepper(self):
        """A function doStep(t, h) with preallocated out-arguments."""
        s = self.slave
        ev, term, early, last = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
        refs = (ctypes.byref(ev), ctypes.byref(term), ctypes.byref(early), ctypes.byref(last))
        call, comp = s.fmi3DoStep, s.component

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
