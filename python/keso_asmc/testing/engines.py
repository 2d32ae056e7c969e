"""The Jacobi fmpy master that the libcosim and ecos runs of fmu-tests/test_engines.py (and the
golden fingerprints) are compared with bitwise."""
import os
import pathlib

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from ..cosim import CONNECTIONS
from ..fmus import ROOT, MissingFmu

DIST = pathlib.Path(os.environ.get("KESO_ASMC_DIST", ROOT / "dist"))
N = 5000  # one 5 s cycle of the reference at Ts = 1 ms
TS_NS = 1_000_000
# SSD component name -> model; the coupling of the docs (keso_asmc.cosim.CONNECTIONS).
COMPONENTS = {"reference": "TrapezoidReference", "controller": "KesoAsmc", "plant": "EhaPlant"}
# The recorded signals, after each step.
SIGNALS = ["reference.x_ref", "plant.y", "controller.u", "controller.x1_hat", "controller.d_hat",
           "controller.k_s", "plant.x", "plant.p_L"]


def fmu_file(model, version):
    p = DIST / (f"{model}-fmi2.fmu" if version == 2 else f"{model}.fmu")
    if not p.exists():
        raise MissingFmu(f"{p} missing: build it with `cargo run -p xtask -- fmu`")
    return p


def ns_time(k):
    """libcosim's double time of step k: integer nanoseconds / 1e9 (std::chrono)."""
    return (k * TS_NS) / 1e9


def jacobi(tmp_path, version, t_of=ns_time, h_of=None, start_values=None, sequential=False, n=N):
    """fmpy master stepping like libcosim/ecos: initialization exchanges the connections (once
    per FMU, as libcosim iterates), then each step does every FMU's step from t_k, then passes
    every connection's value. h_k defaults to t_{k+1} - t_k (libcosim's step in seconds).
    start_values: {component: {variable: value}}, an int set as an Integer (FMI 3.0: Int64), a
    float as a Real (Float64).
    sequential=True: the docs' order instead (controller, plant, reference, each getting its
    inputs just before its step). Returns the SIGNALS after each step, shape (n, len(SIGNALS))."""
    h_of = h_of or (lambda k: t_of(k + 1) - t_of(k))
    vr = {c: {v.name: v.valueReference for v in read_model_description(str(fmu_file(m, version))).modelVariables}
          for c, m in COMPONENTS.items()}
    fmus = {}
    for c, m in COMPONENTS.items():
        path = fmu_file(m, version)
        md = read_model_description(str(path))
        d = extract(str(path), unzipdir=str(tmp_path / f"{c}{version}"))
        if version == 2:
            f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=m, instanceName=c)
            f.instantiate()
            f.setupExperiment(startTime=0.0)
            for name, value in (start_values or {}).get(c, {}).items():
                # an int is an Integer or Enumeration value, a float a Real
                (f.setInteger if isinstance(value, int) else f.setReal)([vr[c][name]], [value])
            f.enterInitializationMode()
        else:
            f = FMU3Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=m, instanceName=c)
            f.instantiate()
            for name, value in (start_values or {}).get(c, {}).items():
                (f.setInt64 if isinstance(value, int) else f.setFloat64)([vr[c][name]], [value])
            f.enterInitializationMode(startTime=0.0)
        fmus[c] = f
    get = (lambda c, n: fmus[c].getReal([vr[c][n]])[0]) if version == 2 else (lambda c, n: fmus[c].getFloat64([vr[c][n]])[0])
    put = (lambda c, n, x: fmus[c].setReal([vr[c][n]], [x])) if version == 2 else (lambda c, n, x: fmus[c].setFloat64([vr[c][n]], [x]))

    def exchange():
        values = [get(*src.split(".")) for src, _ in CONNECTIONS]
        for (_, dst), x in zip(CONNECTIONS, values):
            put(*dst.split("."), x)

    for _ in fmus:
        exchange()
    for f in fmus.values():
        f.exitInitializationMode()
    def feed(c):
        for src, dst in CONNECTIONS:
            if dst.startswith(c + "."):
                put(*dst.split("."), get(*src.split(".")))

    rows = []
    for k in range(n):
        if sequential:
            for c in ("controller", "plant", "reference"):
                feed(c)
                fmus[c].doStep(t_of(k), h_of(k))
        else:
            for f in fmus.values():
                f.doStep(t_of(k), h_of(k))
            exchange()
        rows.append([get(*s.split(".")) for s in SIGNALS])
    for f in fmus.values():
        f.terminate()
        f.freeInstance()
    return np.array(rows)


def float_time(k, _acc=[0.0]):
    """ecos's time of step k: t_{k+1} = t_k + h in doubles, h = 1e-3 (5.000000000000004 at the
    end of the cycle)."""
    while len(_acc) <= k:
        _acc.append(_acc[-1] + 1e-3)
    return _acc[k]
