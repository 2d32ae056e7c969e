"""Numbers the guides derive from the nominal model (4) and KesoAsmc's defaults
(docs/src/guide/connect-your-plant.md, tuning.md, diagnostics.md).

    python docs/tools/plant_numbers.py [dist/KesoAsmc.fmu] [dist/EhaPlant.fmu]

Reads KesoAsmc.fmu's calculated a1, a2, b and its parameter start values, EhaPlant.fmu's
maxPumpSpeed, and prints what they imply. Pure arithmetic on the FMUs' values: the output
does not depend on the CPU.
"""
import math
import sys

from fmpy import read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy import extract

CTL = sys.argv[1] if len(sys.argv) > 1 else "dist/KesoAsmc.fmu"
PLANT = sys.argv[2] if len(sys.argv) > 2 else "dist/EhaPlant.fmu"


def start_values(path):
    md = read_model_description(path)
    return md, {v.name: v.start for v in md.modelVariables}


def calculated(path, md, names):
    d = extract(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU3Slave(guid=md.guid, unzipDirectory=d,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="n")
    f.instantiate()
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    out = dict(zip(names, f.getFloat64([vr[n] for n in names])))
    f.terminate()
    f.freeInstance()
    return out


def main():
    md, s = start_values(CTL)
    c = calculated(CTL, md, ["a1", "a2", "b"])
    p_md, p = start_values(PLANT)
    a1, a2, b = c["a1"], c["a2"], c["b"]
    f = lambda name: float(s[name])
    A_p, D_p, m_p, beta, C_t, V_c, K_a = (f(n) for n in ("A_p", "D_p", "m_p", "beta_e", "C_t", "V_c", "K_a"))
    print(f"a1 = {a1:.6g} 1/s2 (formula -A_p^2 beta_e/(m_p V_c) = {-A_p**2 * beta / (m_p * V_c):.6g})")
    print(f"a2 = {a2:.6g} 1/s (formula -C_t beta_e/V_c = {-C_t * beta / V_c:.6g})")
    print(f"b  = {b:.6g} m/(s3 V) (formula beta_e A_p D_p K_a/(m_p V_c) = {beta * A_p * D_p * K_a / (m_p * V_c):.6g})")
    w_h = math.sqrt(-a1)
    print(f"hydraulic natural frequency sqrt(-a1) = {w_h:.2f} rad/s = {w_h / (2 * math.pi):.2f} Hz, "
          f"damping -a2/(2 sqrt(-a1)) = {-a2 / (2 * w_h):.3f}")
    v_per_volt = -b / a1
    print(f"steady piston speed per volt -b/a1 = D_p K_a/A_p = {v_per_volt:.5f} m/s per V "
          f"(pump speed K_a = {K_a} rad/s per V, flow D_p K_a = {D_p * K_a:.4g} m3/s per V)")
    print(f"the reference's cruise speed 0.667 m/s (TrapezoidReference v_max) needs "
          f"{(1.0 / 1.5) / v_per_volt:.2f} V at steady state, before friction and leakage")
    u_max = f("u_max")
    print(f"u_max = {u_max} V: pump speed {K_a * u_max:.1f} rad/s, steady speed {v_per_volt * u_max:.3f} m/s")
    w_pmax = float(p["maxPumpSpeed"])
    print(f"EhaPlant maxPumpSpeed = {w_pmax:.2f} rad/s is reached at u = {w_pmax / K_a:.2f} V")
    for name in ("k_b", "k_min", "k_s_fixed", "k_max"):
        print(f"{name} = {f(name):.0f} m/s3 is {f(name) / b:.3f} V of switching action (k/b)")
    lam, width = f("lambda"), f("boundaryLayer")
    print(f"lambda = {lam} 1/s: S_c = [{lam**2:.0f}, {2 * lam:.0f}, 1]; the error dynamics on s = 0 "
          f"are (p + lambda)^2, time constant 1/lambda = {1e3 / lam:.1f} ms")
    print(f"boundaryLayer = {width} m/s2 on s equals a steady position error width/lambda^2 = "
          f"{1e3 * width / lam**2:.4f} mm")


if __name__ == "__main__":
    main()
