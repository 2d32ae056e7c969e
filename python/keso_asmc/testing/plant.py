"""EhaPlant.fmu driven on its own: the runs that fmu-tests/test_plant_fmus.py and the golden
fingerprints share."""
import math

TS = 1e-3
PLANT_OUTPUTS = ["y", "x", "v", "a", "p_L", "p_A", "p_B", "omega", "F_rope", "F_L", "f_f", "noise"]


def start(fmu, t0=0.0):
    fmu.enterInitializationMode(startTime=t0)
    fmu.exitInitializationMode()


def drive(f, vr, k0, n):
    out = []
    for k in range(k0, k0 + n):
        t = k * TS
        f.setFloat64([vr["u"], vr["F_ext"]], [8.0 * math.sin(6.0 * t), 300.0 if 120 <= k < 160 else 0.0])
        f.doStep(t, TS)
        out.append(tuple(f.getFloat64([vr[n] for n in PLANT_OUTPUTS])))
    return out
