"""The FMI 2.0 and FMI 3.0 FMUs of one model side by side, and the runs that fmu-tests/test_fmi2.py
and the golden fingerprints compare bitwise."""
import math
import os
import pathlib

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from ..fmus import ROOT, MissingFmu

DIST = pathlib.Path(os.environ.get("KESO_ASMC_DIST", ROOT / "dist"))  # where the .fmu files are
TS = 1e-3


class Both:
    """The FMI 2.0 and FMI 3.0 FMU of one model, extracted once."""

    def __init__(self, name, tmp):
        self.name = name
        self.path2 = DIST / f"{name}-fmi2.fmu"
        self.path3 = DIST / f"{name}.fmu"
        for p in (self.path2, self.path3):
            if not p.exists():
                raise MissingFmu(f"{p} missing: build it with `cargo run -p xtask -- fmu`")
        self.dir2 = extract(str(self.path2), unzipdir=str(tmp / f"{name}-2"))
        self.dir3 = extract(str(self.path3), unzipdir=str(tmp / f"{name}-3"))
        self.md2 = read_model_description(str(self.path2))
        self.md3 = read_model_description(str(self.path3))
        self.vr = {v.name: v.valueReference for v in self.md2.modelVariables}


def start(f, t0=0.0):
    if isinstance(f, FMU2Slave):
        f.setupExperiment(startTime=t0)
        f.enterInitializationMode()
    else:
        f.enterInitializationMode(startTime=t0)
    f.exitInitializationMode()


def get_real(f, vrs):
    return f.getReal(vrs) if isinstance(f, FMU2Slave) else f.getFloat64(vrs)


def set_real(f, vrs, values):
    return f.setReal(vrs, values) if isinstance(f, FMU2Slave) else f.setFloat64(vrs, values)


def closed_loop(slave, both, version, n=5000, h=TS, controller=None):
    """The coupling order of the docs (as in test_plant_fmus.py), defaults everywhere (or the
    controller instance given); n steps of h; returns every sample of x_ref, y, u, x1_hat,
    d_hat, k_s, x, p_L."""
    ref, plant = (slave(m, version, m.lower()) for m in ("TrapezoidReference", "EhaPlant"))
    ctrl = controller or slave("KesoAsmc", version, "kesoasmc")
    rv, cv, pv = (both(m).vr for m in ("TrapezoidReference", "KesoAsmc", "EhaPlant"))
    for f in (ref, ctrl, plant):
        start(f)
    rows = []
    for k in range(n):
        t = k * h
        (x_ref,) = get_real(ref, [rv["x_ref"]])
        y, x, pl = get_real(plant, [pv["y"], pv["x"], pv["p_L"]])
        set_real(ctrl, [cv["x_ref"], cv["y"]], [x_ref, y])
        ctrl.doStep(t, h)
        u, x1, d, ks = get_real(ctrl, [cv["u"], cv["x1_hat"], cv["d_hat"], cv["k_s"]])
        set_real(plant, [pv["u"]], [u])
        plant.doStep(t, h)
        ref.doStep(t, h)
        rows.append((x_ref, y, u, x1, d, ks, x, pl))
    return np.array(rows)


def drive(f, vr, k0, n):
    out = []
    for k in range(k0, k0 + n):
        t = k * TS
        set_real(f, [vr["x_ref"], vr["y"]], [0.01 * math.sin(7 * t), 0.009 * math.sin(7 * t - 0.2)])
        f.doStep(t, TS)
        out.append(tuple(get_real(f, [vr[n] for n in ("u", "x1_hat", "x2_hat", "x3_hat", "d_hat", "k_s")])))
    return out
