"""Calibration of the plant to what Section IV of the paper reports (issue 13, point 1).

`python -m keso_asmc.paper calibrate [--evaluations N] [--seed S]` searches a few bounded physical
parameters of the EhaPlant (the rope, the landing pad, the carriage/load mass split, the dead
volumes, the friction) with CMA-ES (the `cmaes` package) for the plant on which the paper's
reported numbers come out closest, in log ratio:

- IV.C, known state, no noise: max |e| over the last two cycles with k_s = 200 / 500 / adaptive
  (paper 0.89 / 0.12 / 0.04 mm), the adaptive gain's peak (paper 749), and that the largest
  error falls at a chamber swap (a pressure transition, as in Fig. 8);
- IV.B, no noise: the KESO (K1) x1 error mean (Table 2: 0.0659 mm);
- IV.D.2, Table 3: the MAE of KESO-ASMC / KESO-SMC / PID (0.83 / 1.13 / 4.66 mm).

One evaluation is the plain-Rust closed loop `crates/eha-plant/examples/calibration_eval.rs`
(the same loops as the fmpy co-simulation, ~0.2 s for all seven runs, against ~1 min through the
FMUs). The result (best parameters, residuals, the whole search history) is written to
`python/keso_asmc/paper/calibration/result.json` with a plot `history.png`; the report shows the fit.
Reproducible: a fixed seed, a fixed number of evaluations, a deterministic plant.
"""
from __future__ import annotations

import json
import math
import pathlib
import subprocess

import numpy as np

from ..fmus import ROOT

OUT = pathlib.Path(__file__).resolve().parent / "calibration"
BINARY = ROOT / "target" / "release" / "examples" / "calibration_eval"
TOTAL_MASS = 1300.0  # [kg] Table 1's m_p, split between the carriage and the load
A_P = 7.854e-3  # [m^2] Table 1

# (name, low, high, log scale, physical reason for the bounds)
PARAMETERS = [
    ("carriageMass", 150.0, 1000.0, False,
     "piston, rods and carriage; a heavier carriage counterweights the load over the sheave"),
    ("ropeStiffness", 5e5, 3e7, True, "EA/L of 16-24 mm steel wire rope from 20 m down to 0.5 m"),
    ("ropeDamping", 5e2, 5e4, True, "structural damping of the rope and sling, 1 % to 50 % of critical"),
    ("ropePickupPosition", -0.05, 0.3, False,
     "slack taken up at the bottom: below 0 the rope never goes slack over the 1 m motion"),
    ("floorStiffness", 1e5, 2e7, True, "landing pad, from a buffer spring to a hard rubber pad"),
    ("floorDamping", 3e3, 1e5, True, "pad damping, a few % to above critical with the load"),
    ("deadVolume", 0.2 * A_P, 0.8 * A_P, False, "cylinder ends, ports and hoses: 1.6 to 6.3 L per side"),
    ("coulombFriction", 300.0, 2000.0, False, "seal and guide friction, 0.2 % to 1.5 % of the 130 kN stall force"),
    ("viscousFriction", 300.0, 1e4, True, "viscous seal and guide friction"),
]

# (key of the evaluation's output, metric, paper's value, weight)
TARGETS = [
    ("C.SMC200", "max_e", 0.89, 1.0),
    ("C.SMC500", "max_e", 0.12, 1.0),
    ("C.ASMC", "max_e", 0.04, 1.0),
    ("C.ASMC", "max_ks", 749.0, 2.0),
    ("B.clean.K1", "x1_mean", 0.0659, 1.0),
    ("D.ASMC", "MAE", 0.83, 0.5),
    ("D.SMC", "MAE", 1.13, 0.5),
    ("D.PID", "MAE", 4.66, 0.5),
]
ORDER_WEIGHT = 2.0  # Fig. 8's order adaptive <= 500 <= 200 and Table 3's MAE order (log10 of each violated ratio)
LOCATION_WEIGHT = 0.5  # the largest IV.C errors at a chamber swap (Fig. 8)
LOCATION_SCALE = 0.3  # [s] distance from the nearest swap that counts as one unit of residual
CYCLE = 5.0


def build():
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "eha-plant", "--example", "calibration_eval"],
                   cwd=ROOT, check=True)


def plant_values(x):
    """Plant parameters (FMU names) of a point x in the unit cube."""
    values = {}
    for xi, (name, lo, hi, log, _why) in zip(x, PARAMETERS):
        xi = min(1.0, max(0.0, float(xi)))
        values[name] = math.exp(math.log(lo) + xi * (math.log(hi) - math.log(lo))) if log else lo + xi * (hi - lo)
    return complete(values)


def complete(values):
    """The dependent parameters: load = 1300 kg - carriage, break-away friction 1.2 x Coulomb."""
    v = dict(values)
    if "carriageMass" in v:
        v["loadMass"] = TOTAL_MASS - v["carriageMass"]
    if "coulombFriction" in v:
        v["staticFriction"] = 1.2 * v["coulombFriction"]
    return v


def unit_point(values):
    out = []
    for name, lo, hi, log, _why in PARAMETERS:
        v = values[name]
        out.append((math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo)) if log else (v - lo) / (hi - lo))
    return np.clip(np.array(out), 0.0, 1.0)


def evaluate(values, controller=None, runs="C,B,D"):
    """The evaluation binary's JSON for these plant (and controller) parameters."""
    args = [str(BINARY), f"runs={runs}"] + [f"{k}={v!r}" for k, v in {**values, **(controller or {})}.items()]
    out = subprocess.run(args, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def _cycle_distance(a, b):
    d = abs(a - b) % CYCLE
    return min(d, CYCLE - d)


def residuals(result):
    """Named residuals (log10 of ours / paper's, times the weight; location in units of 0.3 s)."""
    res = {}
    for key, metric, paper, weight in TARGETS:
        ours = max(result[key][metric], 1e-6)
        res[f"{key}.{metric}"] = weight * math.log10(ours / paper)
    e = {k: result[k]["max_e"] for k in ("C.SMC200", "C.SMC500", "C.ASMC")}
    res["order.ASMC<=SMC500"] = ORDER_WEIGHT * max(0.0, math.log10(max(e["C.ASMC"], 1e-6) / max(e["C.SMC500"], 1e-6)))
    res["order.SMC500<=SMC200"] = ORDER_WEIGHT * max(0.0, math.log10(max(e["C.SMC500"], 1e-6) / max(e["C.SMC200"], 1e-6)))
    d = {k: result[k]["MAE"] for k in ("D.ASMC", "D.SMC", "D.PID")}
    res["order.D.ASMC<D.SMC"] = ORDER_WEIGHT * max(0.0, math.log10(d["D.ASMC"] / d["D.SMC"]))
    res["order.D.SMC<D.PID"] = ORDER_WEIGHT * max(0.0, math.log10(d["D.SMC"] / d["D.PID"]))
    swaps = result["C.ASMC"].get("swaps", [])
    for key in ("C.SMC200", "C.SMC500", "C.ASMC"):
        t = result[key]["t_max_e"]
        d = min((_cycle_distance(t, s) for s in swaps), default=CYCLE / 2)
        res[f"{key}.at_swap"] = LOCATION_WEIGHT * min(d / LOCATION_SCALE, 2.0) if d > 0.1 else 0.0
    return res


def cost(res):
    return float(sum(r * r for r in res.values()))


def run(evaluations=900, seed=1, restarts=3, log=print):
    """CMA-ES from the cube's centre, `restarts` times with seeds seed, seed + 1, ... (an equal
    share of the evaluations each); the best of all evaluations wins."""
    from cmaes import CMA

    build()
    start = unit_point(complete({"carriageMass": 200.0, "ropeStiffness": 1e6, "ropeDamping": 2000.0,
                                 "ropePickupPosition": 0.02, "floorStiffness": 5e6, "floorDamping": 3e4,
                                 "deadVolume": 0.4 * A_P, "coulombFriction": 1000.0, "viscousFriction": 2000.0}))
    n = len(PARAMETERS)
    history = []

    def one(x):
        values = plant_values(x)
        try:
            result = evaluate(values)
            res = residuals(result)
            c = cost(res)
        except (subprocess.CalledProcessError, KeyError, ValueError) as exc:
            result, res, c = {"error": str(exc)[:200]}, {}, 1e3
        history.append({"values": values, "cost": c, "residuals": res, "result": result})
        return c

    one(start)  # today's long-rope plant, for reference
    share = max(12, (evaluations - 1) // restarts)
    for r in range(restarts):
        opt = CMA(mean=np.full(n, 0.5), sigma=0.3, bounds=np.array([[0.0, 1.0]] * n), seed=seed + r,
                  population_size=12)
        used = 0
        while used < share:
            sols = []
            for _ in range(opt.population_size):
                x = opt.ask()
                sols.append((x, one(x)))
            used += len(sols)
            opt.tell(sols)
            best = min(history, key=lambda h: h["cost"])
            log(f"  restart {r + 1}/{restarts} (seed {seed + r}): {len(history):4d} evaluations, best cost {best['cost']:.4f}")
    best = min(history, key=lambda h: h["cost"])
    return {"seed": seed, "restarts": restarts, "evaluations": len(history),
            "optimizer": f"CMA-ES (cmaes), unit cube, sigma0 0.3, population 12, start at the cube's centre, "
            f"{restarts} runs with seeds {seed}..{seed + restarts - 1}",
            "parameters": [{"name": p[0], "low": p[1], "high": p[2], "log": p[3], "reason": p[4]} for p in PARAMETERS],
            "targets": [{"key": k, "metric": m, "paper": v, "weight": w} for k, m, v, w in TARGETS],
            "start": history[0], "best": best, "history": [{"cost": h["cost"], "values": h["values"]} for h in history]}


def fit_table(calibration):
    """Markdown: the fit of the best parameters against the paper's numbers (and the start)."""
    cols = [("long-rope (start)", calibration["start"]), ("best of the search", calibration["best"])]
    if "default" in calibration:
        cols.append(("default (rounded)", calibration["default"]))
    rows = ["| quantity | paper | " + " | ".join(c for c, _ in cols) + " |", "|---|---|" + "---|" * len(cols)]
    for t in calibration["targets"]:
        k, m = t["key"], t["metric"]
        rows.append(f"| {k} {m} | {t['paper']:g} | " + " | ".join(f"{c['result'][k][m]:.4g}" for _, c in cols) + " |")
    for k in ("C.SMC200", "C.SMC500", "C.ASMC"):
        rows.append(f"| {k} time of max \\|e\\| in the cycle [s] | 1.1 or 4.1 | "
                    + " | ".join(f"{c['result'][k]['t_max_e']:.3f}" for _, c in cols) + " |")
    sw = lambda r: ", ".join(f"{s:.2f}" for s in sorted(set(r["C.ASMC"].get("swaps", [])))) or "none"
    rows.append("| chamber swaps in the cycle [s] | 1.1, 4.1 | " + " | ".join(sw(c["result"]) for _, c in cols) + " |")
    rows.append("| cost (weighted sum of squared residuals) | 0 | "
                + " | ".join(f"{c['cost']:.3f}" for _, c in cols) + " |")
    return "\n".join(rows)


def parameter_table(calibration):
    rows = ["| parameter | range | calibrated | reason for the range |", "|---|---|---|---|"]
    v = calibration["best"]["values"]
    for p in calibration["parameters"]:
        rows.append(f"| {p['name']} | {p['low']:.4g} .. {p['high']:.4g}{' (log)' if p['log'] else ''} | "
                    f"{v[p['name']]:.4g} | {p['reason']} |")
    return "\n".join(rows)


def plot(calibration, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    costs = np.array([h["cost"] for h in calibration["history"]])
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    a.semilogy(costs, ".", ms=3, label="evaluation")
    a.semilogy(np.minimum.accumulate(costs), "-", label="best so far")
    a.set_xlabel("evaluation")
    a.set_ylabel("cost")
    a.legend()
    a.set_title("CMA-ES search")
    names = [f"{t['key']}\n{t['metric']}" for t in calibration["targets"]]
    best, start = calibration["best"]["result"], calibration["start"]["result"]
    ratio = lambda r: [r[t["key"]][t["metric"]] / t["paper"] for t in calibration["targets"]]
    xs = np.arange(len(names))
    b.bar(xs - 0.2, ratio(start), 0.4, label="long-rope (start)")
    b.bar(xs + 0.2, ratio(best), 0.4, label="calibrated")
    b.axhline(1.0, color="k", lw=0.8)
    b.set_yscale("log")
    b.set_xticks(xs, names, fontsize=7)
    b.set_ylabel("ours / paper")
    b.legend()
    b.set_title("fit")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def load():
    path = OUT / "result.json"
    return json.loads(path.read_text()) if path.exists() else None


def main(evaluations=900, seed=1):
    calibration = run(evaluations, seed)
    # The default plant (PlantParameters::default: the best parameters rounded), evaluated as built.
    result = evaluate({})
    res = residuals(result)
    calibration["default"] = {"values": "PlantParameters::default()", "cost": cost(res), "residuals": res,
                              "result": result}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "result.json").write_text(json.dumps(calibration, indent=1) + "\n")
    plot(calibration, OUT / "history.png")
    print(parameter_table(calibration))
    print()
    print(fit_table(calibration))
    print(f"written: {OUT / 'result.json'}, {OUT / 'history.png'}")
    return 0
