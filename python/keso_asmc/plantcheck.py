"""The three plant checks of the guide (docs/src/guide/connect-your-plant.md) on your plant FMU:

    python -m keso_asmc.plantcheck --fmu plant=my_plant.fmu --connect controller.u=plant.pump_cmd \\
        --signal position=plant.rod_pos --center 0.6 [--plant-start NAME=VALUE ...]
        [--parameters identified.ssv] [A_p=... D_p=... m_p=... beta_e=... C_t=... V_c=... K_a=...]

The plant's names are the options of the quickstart and the tuner (keso_asmc.options). The
NAME=VALUE pairs are the controller's model parameters as you would set them on KesoAsmc.fmu
(over those of --parameters, Table 1 where neither gives one); --plant-start sets a start value
of your plant.

1. Speed per volt: at the centre (reached in a P loop), open loop at +-volts/3 and +-volts,
   the steady speeds from the position's slope, their slope against u (friction's share
   removed) against D_p K_a / A_p (= -b / a1 of eq. (4)).
2. Hydraulic mode: the identification's experiment (keso_asmc.identify) fits eq. (4) to the
   plant; its oil-column mode sqrt(-a1) and damping -a2 / (2 sqrt(-a1)) against those of the
   parameters, and b.
3. Observer poles: KesoAsmc.fmu with the parameters computes its gain (eq. (10)); the poles of
   the observer's error dynamics, all in the left half plane.

Exit status 1 when a check fails (speed or mode more than --tolerance off, a pole in the right
half plane), 0 otherwise.
"""
from __future__ import annotations

import argparse
import math
import os
import pathlib
import sys

import numpy as np

from . import identify, options

PARAMETERS = ("A_p", "D_p", "m_p", "beta_e", "C_t", "V_c", "K_a")


def controller_fmu() -> str:
    dist = os.environ.get("KESO_ASMC_DIST", pathlib.Path(__file__).resolve().parents[2] / "dist")
    return str(pathlib.Path(dist) / "KesoAsmc.fmu")


def speed_per_volt(fmu, command, position, center, volts, start_values, h=1e-3, phase=0.8,
                   gain=100.0):
    """(measured speed per volt [m/s/V], the position where it was measured): the plant is
    brought to `center` in a P loop (away from the end stops and any load pick-up at the
    bottom), then runs open loop at +volts/3, +volts, -volts/3, -volts for `phase` seconds each;
    each speed is the slope of a line through the position over the phase's second half. The
    speed per volt is the slope of v = s u + c sign(v) + d: c takes the leakage that friction
    drives (C_t f / A_p^2, its sign follows the motion), d the constant drift (leakage of the
    load's pressure)."""
    probe = identify.run_plant_loop(fmu, command, position, np.zeros(2), np.zeros(2), 0.0, h,
                                    start_values)
    n_move, n_hold, n = int(round(1.5 / h)), int(round(0.5 / h)), int(round(phase / h))
    levels = np.array([volts / 3, volts, -volts / 3, -volts])
    s = np.arange(n_move) / n_move
    x_ref = np.concatenate([probe["y0"] + (center - probe["y0"]) * (0.5 - 0.5 * np.cos(np.pi * s)),
                            np.full(n_hold + len(levels) * n, center)])
    gains = np.concatenate([np.full(n_move + n_hold, gain), np.zeros(len(levels) * n)])
    u = np.concatenate([np.zeros(n_move + n_hold), np.repeat(levels, n)])
    rec = identify.run_plant_loop(fmu, command, position, x_ref, u, gains, h, start_values)
    t = np.arange(len(u)) * h
    speeds = []
    for k in range(len(levels)):
        start = n_move + n_hold + k * n
        sl = slice(start + n // 2, start + n)
        speeds.append(np.polyfit(t[sl], rec["y"][sl], 1)[0])
    # Friction follows the motion, not the command (a drift can outrun a small command).
    reg = np.column_stack([levels, np.sign(speeds), np.ones(len(levels))])
    slope = np.linalg.lstsq(reg, np.array(speeds), rcond=None)[0][0]
    return float(slope), float(rec["y"][n_move + n_hold])


def observer_poles(g: dict):
    """The poles of the observer's error dynamics A_bar - K C_bar of the extended system (9),
    from the FMU's calculated a1, a2, b and gains L1..L4, sorted by magnitude."""
    a_bar = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, g["a1"], g["a2"], g["b"]], [0, 0, 0, 0]], dtype=float)
    k = np.array([g["L1"], g["L2"], g["L3"], g["L4"]]).reshape(4, 1)
    p = np.linalg.eigvals(a_bar - k @ np.array([[1.0, 0, 0, 0]]))
    return p[np.argsort(np.abs(p))]


def observer(params: dict, fmu: str | None = None):
    """(a1, a2, b, gains L1..L4, poles) of KesoAsmc.fmu with `params` set."""
    from .fmus import FmuArchive, Instance, Workdir

    with Workdir() as workdir:
        inst = Instance(FmuArchive.load(fmu or controller_fmu(), workdir, "KesoAsmc"), "check")
        try:
            inst.set_parameters(params)
            inst.start(0.0)
            names = ["a1", "a2", "b", "L1", "L2", "L3", "L4"]
            g = dict(zip(names, inst.get(names)))
        finally:
            inst.free()
    return g, observer_poles(g)


def mode(a1: float, a2: float):
    """(frequency [rad/s], damping ratio) of the oil column, the roots of s^2 - a2 s - a1."""
    w = math.sqrt(-a1)
    return w, -a2 / (2 * w)


def run(fmu, command, position, center, params, start_values=None, volts=3.0, tolerance=0.1,
        motor_lag=None, out=print) -> bool:
    p = dict(identify.TABLE1)
    p.update(params)
    a1, a2, b = identify.nominal(p)
    ok = True

    def verdict(passed):
        nonlocal ok
        ok &= passed
        return "ok" if passed else "MISMATCH"

    out(f"controller's model (4): a1 = {a1:.5g} 1/s^2, a2 = {a2:.5g} 1/s, b = {b:.5g} m/(s^3 V) "
        f"from " + ", ".join(f"{k} = {p[k]:.6g}" for k in PARAMETERS))
    # 1.
    measured, start = speed_per_volt(fmu, command, position, center, volts, start_values)
    expected = p["D_p"] * p["K_a"] / p["A_p"]
    out(f"1. speed per volt: {measured:.5g} m/s/V measured (+-{volts:g} V open loop from "
        f"{start:.4g} m), D_p K_a / A_p = {expected:.5g}: {100 * (measured / expected - 1):+.1f} % "
        f"{verdict(abs(measured / expected - 1) <= tolerance)}")
    # 2.
    fit = identify.identify(fmu, command, position, identify.Experiment(center=center),
                            start_values=start_values, motor_lag=motor_lag)
    w_fit, z_fit = mode(fit.a1, fit.a2)
    w_par, z_par = mode(a1, a2)
    out(f"2. hydraulic mode: {w_fit:.4g} rad/s ({w_fit / (2 * math.pi):.3g} Hz), damping "
        f"{z_fit:.3f} fitted (VAF {fit.vaf:.1f} %, motor lag {1e3 * fit.motor_lag:.2f} ms); "
        f"the parameters: {w_par:.4g} rad/s, damping {z_par:.3f}: frequency "
        f"{100 * (w_fit / w_par - 1):+.1f} % {verdict(abs(w_fit / w_par - 1) <= tolerance)}; "
        f"b {fit.b:.5g} fitted vs {b:.5g}: {100 * (fit.b / b - 1):+.1f} % "
        f"{verdict(abs(fit.b / b - 1) <= tolerance)}")
    suggested = identify.physical_parameters(fit.a1, fit.a2, fit.b,
                                             {k: p[k] for k in ("A_p", "D_p", "m_p", "beta_e")})
    out("   parameters consistent with the fit (A_p, D_p, m_p, beta_e kept): "
        + ", ".join(f"{k} = {suggested[k]:.4g}" for k in ("V_c", "C_t", "K_a")))
    # 3.
    gains, poles = observer({k: p[k] for k in PARAMETERS})
    shown = ", ".join(f"{z.real:.1f}" + (f" +- {abs(z.imag):.1f}j" if abs(z.imag) > 1e-9 else "")
                      for z in poles if z.imag >= -1e-9)
    out(f"3. observer poles [rad/s]: {shown} "
        f"{verdict(bool(np.all(poles.real < 0)))} (slow pair |p| = {abs(poles[0]):.1f} rad/s)")
    return ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="keso_asmc.plantcheck", description=__doc__.split("\n")[0])
    identify.add_plant_arguments(ap)
    ap.add_argument("--volts", type=float, default=3.0, help="the largest command of check 1 [V]")
    ap.add_argument("--tolerance", type=float, default=0.1)
    ap.add_argument("parameters_", nargs="*", metavar="NAME=VALUE",
                    help="the controller's model parameters (" + ", ".join(PARAMETERS) + "), over --parameters FILE.ssv")
    args = ap.parse_args(argv)

    try:
        params = options.name_values(args.parameters_, PARAMETERS)
    except ValueError as e:
        ap.error(f"{e} (the controller's model parameters)")
    try:
        fmu, command, position, start_values, o = identify.plant_arguments(args)
    except options.OptionError as e:
        ap.error(str(e))
    params = {**{k: v for k, v in o["parameters"].items() if k in PARAMETERS}, **params}
    ok = run(fmu, command, position, args.center, params, start_values, args.volts, args.tolerance,
             args.motor_lag)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
