"""What KesoAsmc's outputs look like when the controller and the plant disagree
(docs/src/guide/diagnostics.md, docs/src/guide/connect-your-plant.md).

    python docs/tools/mismatch_signatures.py

Runs the quickstart's fmpy master (examples/quickstart.py: dist/KesoAsmc.fmu,
dist/TrapezoidReference.fmu, dist/EhaPlant.fmu, sequential coupling, Ts = 1 ms, one 5 s
cycle) once matched and once per mismatch, and prints per run: max |x - x_ref|, max |u|, the
share of samples with |u| at u_max, max k_s, the share of samples with k_s at k_max, and
max |d_hat|, the share of samples with |s_hat| within the boundary layer; for the wrong-sign run, d_hat/u at a few instants. Deterministic (the plant's noise is off by default): the output does not depend
on the CPU.
"""
import importlib.util
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("quickstart", ROOT / "examples" / "quickstart.py")
q = importlib.util.module_from_spec(spec)
spec.loader.exec_module(q)

U_MAX, K_MAX, LAYER = 15.0, 8000.0, 0.5  # KesoAsmc.toml defaults (u_max, k_max, boundaryLayer)
A_P, K_A, M_P = 0.007854, 25.13, 1300.0

CASES = [
    ("matched (defaults)", {}, {}),
    ("sign: plant extends on negative u (u_gain = -1)", {"u_gain": -1.0}, {}),
    ("units: plant's y in mm fed as m (y_gain = 1000)", {"y_gain": 1000.0}, {}),
    ("model: controller A_p 20 % low", {}, {"A_p": 0.8 * A_P}),
    ("model: controller K_a x2", {}, {"K_a": 2 * K_A}),
    ("model: controller m_p = 500 kg (carriage only)", {}, {"m_p": 500.0}),
    ("model: controller m_p x2", {}, {"m_p": 2 * M_P}),
]


def main():
    print("| case | max abs(x - x_ref) [mm] | max abs(u) [V] | u at u_max | max k_s [m/s3] "
          "| k_s at k_max | max abs(d_hat) [V] | abs(s_hat) within the boundary layer |")
    print("|---|---|---|---|---|---|---|---|")
    for label, kw, ctl in CASES:
        r = q.run_master(q.DIST / "EhaPlant.fmu", controller_parameters=ctl, **kw)
        err = np.abs(r["x"] - r["x_ref"])
        u, ks, d = r["u"][:-1], r["k_s"][:-1], r["d_hat"][:-1]
        print(f"| {label} | {1e3 * err.max():.3g} | {np.abs(u).max():.2f} "
              f"| {100 * np.mean(np.abs(u) >= 0.999 * U_MAX):.0f} % | {ks.max():.0f} "
              f"| {100 * np.mean(ks >= 0.999 * K_MAX):.0f} % | {np.abs(d).max():.3g} "
              f"| {100 * np.mean(np.abs(r['s_hat'][:-1]) <= LAYER):.0f} % |")
        if kw.get("u_gain", 1.0) < 0:
            sign_run = r
    u, d = sign_run["u"], sign_run["d_hat"]
    print()
    print("wrong sign, d_hat/u at t = " + ", ".join(
        f"{t} s: {d[int(t * 1000)] / u[int(t * 1000)]:.2f}" for t in (0.5, 1.0, 3.0, 4.0)))


if __name__ == "__main__":
    main()
