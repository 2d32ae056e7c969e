"""A fair PID for Table 3, tuned per plant scenario the way IV.D.2 says: "initially configured
using the Ziegler-Nichols closed-loop tuning method ..., and then its parameter is further tuned by
trial-and-error through batch simulations". Automated and deterministic:

1. ultimate gain K_u: P-only loop (k_i = k_d = 0), no measurement noise, the first 3 s of the
   reference (rise, top dwell from 2.5 s). In the top dwell the loop is left to the decel transient;
   the oscillation is "sustained" when v crosses its mean at least MIN_CROSSINGS times in the dwell
   (an oscillation, not a slow creep) and the rms of v about its mean over the dwell's second half
   is at least SUSTAINED times that of its first half (it does not die out). K_u is found by bisection (geometric, ITER steps)
   between a stable and an oscillating gain; T_u is twice the mean spacing of the zero crossings of
   v (about its mean) over the dwell at K_u.
2. Ziegler-Nichols closed-loop PID: k_p = 0.6 K_u, k_i = 1.2 K_u / T_u, k_d = 0.075 K_u T_u.
3. refinement: coordinate search on the IAE of Table 3's conditions (noisy measurement, the first
   two cycles from start): each gain in turn multiplied and divided by a factor (2, then sqrt 2, then
   2^(1/4)); a move is kept when it lowers the IAE by more than 0.1 %; a factor is halved (in log)
   after a sweep without improvement. No randomness, so the result is reproducible bit for bit.
4. the same refinement with the command noise bounded: the cost is IAE * max(1, n / n_paper)^2,
   n the std of the per-sample change of u (Fig. 14's measure) and n_paper that of the paper's gains
   on the same plant: a PID allowed no noisier a command than the paper's (an IAE-only refinement
   buys its IAE with a command that is mostly amplified measurement noise).

`python -m keso_asmc.paper pid-tune [--scenario NAME ...]` prints the paper's gains beside ours.
"""
from __future__ import annotations

import math

import numpy as np

from ..cosim import RunSpec, run_all
from .experiments import CYCLE, FIRST_TWO, PAPER_PID, control_noise, tracking_metrics

SUSTAINED = 0.9  # late/early rms ratio of v in the top dwell that counts as sustained oscillation
MIN_CROSSINGS = 6
MAX_EVALUATIONS = 150  # of each refinement
MIN_GAIN = 1e-3  # a move is kept when it lowers the cost by more than this fraction
DWELL = (2.5, 3.0)  # [s] the top dwell of the first cycle
ITER = 12  # bisection steps (the bracket shrinks by 2^-12 in log)
FACTORS = (2.0, 2.0 ** 0.5, 2.0 ** 0.25)


def _pid(kp, ki, kd):
    return {"controllerKind": "PID", "k_p": float(kp), "k_i": float(ki), "k_d": float(kd)}


def _crossings(res):
    t, v = res["t"], res["v"]
    m = (t >= DWELL[0]) & (t < DWELL[1])
    x = v[m] - v[m].mean()
    return t[m][1:][np.sign(x[1:]) != np.sign(x[:-1])]


def sustained(res):
    return len(_crossings(res)) >= MIN_CROSSINGS and _dwell_ratio(res) >= SUSTAINED


def _dwell_ratio(res):
    v = res["v"]
    t = res["t"]
    mid = 0.5 * (DWELL[0] + DWELL[1])
    early = v[(t >= DWELL[0]) & (t < mid)]
    late = v[(t >= mid) & (t < DWELL[1])]
    return float(np.sqrt(np.mean(late ** 2)) / max(np.sqrt(np.mean(early ** 2)), 1e-12))


def _period(res):
    crossings = _crossings(res)
    if len(crossings) < 3:
        return float("nan")
    return float(2.0 * np.mean(np.diff(crossings)))


def _run(specs, plant, jobs):
    specs = [RunSpec(s.key, s.label, s.stop_time, s.controller, s.known_state, s.noise, {**plant, **s.plant})
             for s in specs]
    return run_all(specs, jobs=jobs, progress=lambda line: None)


def ultimate_gain(plant=None, lo=10.0, hi=1e5, jobs=None, log=print):
    """(K_u, T_u, ratio at K_u): bisection on sustained oscillation of the P-only loop."""
    plant = dict(plant or {})

    def run(kp):
        return _run([RunSpec("P", f"P-only k_p = {kp:.1f}", DWELL[1], _pid(kp, 0, 0), False, False)], plant, 1)["P"]

    if sustained(run(lo)) or not sustained(run(hi)):
        raise RuntimeError(f"no bracket: k_p = {lo} must be stable and {hi} oscillating")
    for _ in range(ITER):
        mid = math.sqrt(lo * hi)
        if sustained(run(mid)):
            hi = mid
        else:
            lo = mid
    res = run(hi)
    r = _dwell_ratio(res)
    tu = _period(res)
    log(f"  ultimate gain K_u = {hi:.1f} V/m (dwell rms ratio {r:.3f}), T_u = {tu * 1e3:.1f} ms")
    return hi, tu, r


def ziegler_nichols(ku, tu):
    return {"k_p": 0.6 * ku, "k_i": 1.2 * ku / tu, "k_d": 0.075 * ku * tu}


def table3_iae(gain_sets, plant, jobs):
    """{index: tracking metrics over the first two cycles} of the PID with each gain set (noisy)."""
    specs = [RunSpec(f"G{i}", f"PID {g}", 2 * CYCLE, _pid(g["k_p"], g["k_i"], g["k_d"]), False, True)
             for i, g in enumerate(gain_sets)]
    res = _run(specs, plant, jobs)
    return [{**tracking_metrics(res[f"G{i}"], FIRST_TWO), "u_noise": control_noise(res[f"G{i}"], FIRST_TWO)}
            for i in range(len(gain_sets))]


def cost(m, u_noise_limit=None):
    if u_noise_limit is None:
        return m["IAE"]
    return m["IAE"] * max(1.0, m["u_noise"] / u_noise_limit) ** 2


def refine(start, plant=None, jobs=None, log=print, u_noise_limit=None):
    """Coordinate search on IAE (or `cost` with the noise bound) from `start` ({k_p, k_i, k_d});
    returns (gains, metrics, evaluations)."""
    plant = dict(plant or {})
    best = dict(start)
    best_m = table3_iae([best], plant, jobs)[0]
    evals = 1
    log(f"  start {_fmt(best)}: IAE {best_m['IAE']:.2f} mm s, cost {cost(best_m, u_noise_limit):.2f}")
    for f in FACTORS:
        improved = True
        while improved and evals < MAX_EVALUATIONS:
            improved = False
            for name in ("k_p", "k_i", "k_d"):
                cands = [{**best, name: best[name] * f}, {**best, name: best[name] / f}]
                ms = table3_iae(cands, plant, jobs)
                evals += 2
                costs = [cost(m, u_noise_limit) for m in ms]
                i = int(np.argmin(costs))
                if costs[i] < (1.0 - MIN_GAIN) * cost(best_m, u_noise_limit):
                    best, best_m, improved = cands[i], ms[i], True
                    log(f"  factor {f:.3f}: {_fmt(best)}: IAE {best_m['IAE']:.2f} mm s, "
                        f"std of Δu {best_m['u_noise']:.4f} V")
    return best, best_m, evals


def _fmt(g):
    return f"k_p = {g['k_p']:.4g}, k_i = {g['k_i']:.4g}, k_d = {g['k_d']:.4g}"


def tune(plant=None, jobs=None, log=print):
    """The whole procedure for one plant: {"Ku", "Tu", "zn", "zn_metrics", "refined", "refined_metrics",
    "paper_metrics", "evaluations"}."""
    ku, tu, _ = ultimate_gain(plant, jobs=jobs, log=log)
    zn = ziegler_nichols(ku, tu)
    zn_m, paper_m = table3_iae([zn, PAPER_PID], dict(plant or {}), jobs)
    refined, refined_m, evals = refine(zn, plant, jobs=jobs, log=log)
    log(f"  with the command noise bounded by the paper's gains' ({paper_m['u_noise']:.4f} V):")
    bounded, bounded_m, evals_b = refine(zn, plant, jobs=jobs, log=log, u_noise_limit=paper_m["u_noise"])
    return {"Ku": ku, "Tu": tu, "zn": zn, "zn_metrics": zn_m, "refined": refined, "refined_metrics": refined_m,
            "paper_metrics": paper_m, "evaluations": evals, "bounded": bounded, "bounded_metrics": bounded_m,
            "evaluations_bounded": evals_b}


def table(by_scenario):
    lines = ["| plant scenario | gains | k_p [V/m] | k_i [V/(m s)] | k_d [V s/m] | MAAE [mm] | MAE [mm] | IAE [mm s] | "
             "std of Δu per sample [V] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, r in by_scenario.items():
        for label, g, m in (("paper (IV.D.2), on our plant", PAPER_PID, r["paper_metrics"]),
                            (f"Ziegler-Nichols (K_u = {r['Ku']:.1f} V/m, T_u = {r['Tu'] * 1e3:.1f} ms)", r["zn"],
                             r["zn_metrics"]),
                            (f"refined on IAE ({r['evaluations']} runs)", r["refined"], r["refined_metrics"]),
                            (f"refined, std of Δu bounded by the paper's gains' ({r['evaluations_bounded']} runs)",
                             r["bounded"], r["bounded_metrics"])):
            lines.append(f"| {name} | {label} | {g['k_p']:.4g} | {g['k_i']:.4g} | {g['k_d']:.4g} | "
                         f"{m['MAAE']:.2f} | {m['MAE']:.3f} | {m['IAE']:.2f} | {m['u_noise']:.4f} |")
    return "\n".join(lines)
