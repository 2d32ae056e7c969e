"""The KESO's observer poles for a few Q/R (docs/src/guide/tuning.md).

    python docs/tools/observer_poles.py [dist/KesoAsmc.fmu] [NAME=VALUE ...]

NAME=VALUE pairs set KesoAsmc parameters first (your plant's A_p, D_p, m_p, beta_e, C_t,
V_c, K_a), so the poles are those of your model.

For each (Q, R) it instantiates KesoAsmc.fmu with fmpy, reads the calculated parameters
a1, a2, b and the gains L1..L4 (the K of eq. (10) the FMU computed), and prints the
eigenvalues of the observer's error dynamics A_bar - K C_bar (the extended system (9)),
the magnitude |p_slow| and damping of the slower pair (the observer's bandwidth: the other
pair stays near the plant's own hydraulic mode), and the equivalent bandwidth
w_eq = (prod |p_i|)^(1/4) (the w0 of a LESO with all four poles at -w0 would give the same
product). The output depends on nothing but
the FMU and the numbers below: no timing, no randomness (CPU-independent).
"""
import shutil
import sys

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

ARGS = [a for a in sys.argv[1:] if "=" not in a]
FMU = ARGS[0] if ARGS else "dist/KesoAsmc.fmu"
SETS = {k: float(v) for k, v in (a.split("=", 1) for a in sys.argv[1:] if "=" in a)}

# (label, Q, R): the paper's K1 and K2 (Section IV.B: Q = 0.17, R = 1e-9 and 1e-7), the
# FMU's default (Q = 0.172, R = 1e-9), Theorem 1 (same ratio, absolute values x10), and a
# sweep of Q/R in decades at R = 1e-9.
CASES = [
    ("paper K1", 0.17, 1e-9),
    ("paper K2", 0.17, 1e-7),
    ("default", 0.172, 1e-9),
    ("default x10 (Theorem 1)", 1.72, 1e-8),
] + [(f"Q/R = 1.72e{k}", 1.72 * 10.0 ** (k - 9), 1e-9) for k in (4, 5, 6, 7, 8, 9, 10)]


def gains(md, unzipdir, q, r):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="poles")
    f.instantiate()
    f.setFloat64([vr[n] for n in SETS] + [vr["Q"], vr["R"]], list(SETS.values()) + [q, r])
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    names = ["a1", "a2", "b", "L1", "L2", "L3", "L4"]
    values = dict(zip(names, f.getFloat64([vr[n] for n in names])))
    f.terminate()
    f.freeInstance()
    return values


def poles(g):
    a_bar = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, g["a1"], g["a2"], g["b"]], [0, 0, 0, 0]],
                     dtype=float)
    k = np.array([g["L1"], g["L2"], g["L3"], g["L4"]]).reshape(4, 1)
    c_bar = np.array([[1.0, 0, 0, 0]])
    p = np.linalg.eigvals(a_bar - k @ c_bar)
    return p[np.argsort(np.abs(p))]


def main():
    md = read_model_description(FMU)
    unzipdir = extract(FMU)
    try:
        first = gains(md, unzipdir, *CASES[0][1:])
        print(f"a1 = {first['a1']:.6g} 1/s2, a2 = {first['a2']:.6g} 1/s, b = {first['b']:.6g} m/(s3 V)")
        print()
        print("| case | Q/R | L1 | L2 | L3 | L4 | poles [rad/s] | slow pair: abs, damping | w_eq [rad/s] |")
        print("|---|---|---|---|---|---|---|---|---|")
        sweep = []
        for label, q, r in CASES:
            g = gains(md, unzipdir, q, r)
            p = poles(g)
            assert np.all(p.real < 0), p
            w_eq = float(np.prod(np.abs(p)) ** 0.25)
            slow = abs(p[0])
            zeta = -p[0].real / slow
            if label.startswith("Q/R"):
                sweep.append((q / r, w_eq, slow))
            shown = ", ".join(
                f"{z.real:.1f}" if abs(z.imag) < 1e-9 else f"{z.real:.1f}{z.imag:+.1f}j"
                for z in p if z.imag >= -1e-9)
            print(f"| {label} | {q / r:.3g} | {g['L1']:.5g} | {g['L2']:.5g} | {g['L3']:.5g} "
                  f"| {g['L4']:.5g} | {shown} (and conjugates) | {slow:.1f}, {zeta:.2f} | {w_eq:.1f} |")
        x = np.log10([s[0] for s in sweep])
        print()
        for i, name in ((1, "w_eq"), (2, "|p_slow|")):
            slope = np.polyfit(x, np.log10([s[i] for s in sweep]), 1)[0]
            print(f"log10({name}) against log10(Q/R) over the sweep: slope {slope:.4f} "
                  f"(x10 in Q/R multiplies {name} by {10 ** slope:.3f})")
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


if __name__ == "__main__":
    main()
