"""The tuning map of the tuning guide: a grid of Q/R x lambda over a closed loop, each point one
co-simulation (the tuner's evaluation, on its dask cluster), with the tracking error and the
command activity at each point.

`python -m keso_asmc.tuner map` measures the grid on the example loop (or a study's loop), writes
map.json, map.md and map.png to --out; with --docs it also writes the JSON and the figure
beside the tuning guide and rewrites the guide's generated block (`--check`: the block is what
the committed JSON renders to, nothing is simulated). The numbers do not depend on the machine
(no timing, seeded noise), so a test re-simulates a point and compares it with the JSON: a
map from an older build fails it.

Q/R is set through Q with R kept at the loop's value: by Theorem 1 only the ratio matters.
"""
from __future__ import annotations

import datetime
import json
import math
import os

from .. import ROOT as _ROOT
from ..docgen import Block, replace
from ..docgen.machine import cpu_model
from .evaluate import Task, violations
from .tune import limits_for

ROOT = str(_ROOT)
DOCS_PAGE = os.path.join(ROOT, "docs", "src", "guide", "tuning.md")
DOCS_JSON = os.path.join(ROOT, "docs", "src", "guide", "tuning-map.json")
DOCS_PNG = os.path.join(ROOT, "docs", "src", "guide", "tuning-map.png")
COMMAND = "python -m keso_asmc.tuner map"

# Q/R by decades around the default 1.72e8 (the paper's K1; K2 is 1.72e6), lambda by octaves
# around the default 40 1/s.
DEFAULT_QR = [1.72e5, 1.72e6, 1.72e7, 1.72e8, 1.72e9, 1.72e10]
DEFAULT_LAMBDA = [10.0, 20.0, 40.0, 80.0, 160.0]
# On EhaPlant the map is measured with the plant's measurement noise on (Section IV.D): without
# noise a larger Q/R is always better and there is no trade to show. Only a default: another
# plant's noise switch is set with --plant-start (it overrides this one too).
EHA_PLANT_START = {"noiseEnabled": True}


def plant_start(cfg) -> dict:
    """The plant's start values at every map point: EhaPlant's noise switch when the plant has
    it, then the study's and --plant-start's values."""
    m = cfg.loop.models[cfg.plant]
    out = {k: v for k, v in EHA_PLANT_START.items() if k in m.variables}
    out.update(cfg.start.get(cfg.plant, {}))
    return out


def point_task(cfg, qr: float, lam: float, r: float) -> Task:
    params = {"Q": qr * r, "lambda": lam}
    return Task(key=f"map-q{qr:g}-l{lam:g}", engine=cfg.engine, starts=cfg.start_for(params, plant_start(cfg)),
                stop_time=cfg.stop_time, signals=cfg.signals, limits=limits_for(cfg, params),
                reference=cfg.reference)


def measure(cfg, runner, qrs=None, lambdas=None, progress=True) -> dict:
    qrs = list(qrs or DEFAULT_QR)
    lambdas = list(lambdas or DEFAULT_LAMBDA)
    r = float(cfg.value_of(cfg.controller, "R"))
    tasks, where = [], {}
    for lam in lambdas:
        for qr in qrs:
            t = point_task(cfg, qr, lam, r)
            tasks.append(t)
            where[t.key] = (qr, lam)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="map", unit="run", dynamic_ncols=True)
    points = []
    for task, res in runner.run(tasks, timeout=cfg.timeout,
                                on_result=(lambda t, x: bar.update(1)) if bar else None):
        qr, lam = where[task.key]
        if isinstance(res, Exception):
            points.append({"qr": qr, "lambda": lam, "error": f"{type(res).__name__}: {res}"})
            continue
        m = res["metrics"]
        points.append({"qr": qr, "lambda": lam, **{k: m[k] for k in ("MAE", "MAAE", "IAE", "activity", "max_u",
                                                                     "saturated", "pinned", "endstop")},
                       "violations": violations(m, cfg.cost)})
    if bar is not None:
        bar.close()
    return {"measured": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "cpu": cpu_model(), "loop": os.path.relpath(cfg.loop.source, ROOT) if getattr(cfg.loop, "source", None)
            else "the example loop", "engine": cfg.engine, "stop_time": cfg.stop_time, "R": r,
            "plant_start": plant_start(cfg), "qr": qrs, "lambda": lambdas, "points": points}


def _cell(p: dict | None, key: str, fmt: str) -> str:
    if p is None or "error" in p:
        return "failed"
    v = p[key]
    mark = " †" if p["violations"] else ""
    return (fmt.format(v) if math.isfinite(v) else "–") + mark


def _best(d: dict):
    ok = [p for p in d["points"] if "error" not in p and not p["violations"]]
    return min(ok, key=lambda p: p["MAE"]) if ok else None


def _plant_text(d: dict) -> str:
    start = d.get("plant_start") or {}
    if start == EHA_PLANT_START:
        return "plant measurement noise on"
    return "plant start values " + (", ".join(f"{k} = {v}" for k, v in start.items()) or "as the plant's")


def render(d: dict) -> str:
    at = {(p["qr"], p["lambda"]): p for p in d["points"]}
    head = "| λ [1/s] \\ Q/R | " + " | ".join(f"{q:.3g}" for q in d["qr"]) + " |"
    rule = "|---" * (len(d["qr"]) + 1) + "|"

    def table(key, fmt):
        rows = [head, rule]
        for lam in d["lambda"]:
            rows.append(f"| {lam:g} | " + " | ".join(_cell(at.get((q, lam)), key, fmt) for q in d["qr"]) + " |")
        return rows

    best = _best(d)
    out = [f"Measured {d['measured']} on {d['cpu']} by `python -m keso_asmc.tuner map --docs` ({d['engine']}, "
           f"{d['stop_time']:g} s of the trapezoid reference per point, {_plant_text(d)}, "
           f"Q = (Q/R) × R with R = {d['R']:g}; the numbers do not depend on the machine). "
           "† marks a point that breaks a constraint of the tuner's cost (end stop, u saturated "
           "more than 5 % of the samples, k_s pinned at k_max).", "",
           "Mean absolute tracking error MAE = mean |x − x_ref| [mm]:", "", *table("MAE", "{:.3f}"), "",
           "Command activity, mean |du/dt| [V/s] (the measurement noise the loop passes to the "
           "pump):", "", *table("activity", "{:.1f}"), "",
           "Maximum error max |x − x_ref| [mm]:", "", *table("MAAE", "{:.2f}"), ""]
    if best:
        out.append(f"Smallest MAE without a broken constraint: {best['MAE']:.3f} mm at Q/R = {best['qr']:.3g}, "
                   f"λ = {best['lambda']:g} 1/s (command activity {best['activity']:.1f} V/s).")
        out.append("")
    weighed = weighed_points(d)
    if weighed:
        out += ["The point the tuner's cost IAE + w × activity picks on this grid, for a few activity weights w "
                "(`[cost] activity_weight`, the default is 0.1):", "",
                "| w [mm s per V/s] | Q/R | λ [1/s] | IAE [mm s] | MAE [mm] | activity [V/s] |", "|---|---|---|---|---|---|"]
        out += [f"| {w:g} | {p['qr']:.3g} | {p['lambda']:g} | {p['IAE']:.3f} | {p['MAE']:.3f} | {p['activity']:.1f} |"
                for w, p in weighed]
        out.append("")
    out.append("![The tuning map: MAE and command activity over Q/R and λ](tuning-map.png)")
    return "\n".join(out)


#: The activity weights the map's render shows the choice of.
WEIGHTS = (0.0, 0.003, 0.01, 0.1, 1.0)


def weighed_points(d: dict) -> list:
    """[(w, the feasible point of smallest IAE + w activity)] for each of WEIGHTS."""
    ok = [p for p in d["points"] if "error" not in p and not p["violations"] and "IAE" in p]
    return [(w, min(ok, key=lambda p: p["IAE"] + w * p["activity"])) for w in WEIGHTS] if ok else []


def figure(d: dict, path: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    at = {(p["qr"], p["lambda"]): p for p in d["points"]}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, label in ((axes[0], "MAE", "MAE [mm] (log colour)"),
                           (axes[1], "activity", "mean |du/dt| [V/s] (log colour)")):
        grid = np.array([[at[(q, lam)][key] if "error" not in at[(q, lam)] else np.nan for q in d["qr"]]
                         for lam in d["lambda"]])
        im = ax.imshow(np.log10(grid), origin="lower", cmap="viridis_r", aspect="auto")
        ax.set_xticks(range(len(d["qr"])), [f"{q:.2g}" for q in d["qr"]], rotation=30)
        ax.set_yticks(range(len(d["lambda"])), [f"{lam:g}" for lam in d["lambda"]])
        ax.set_xlabel("Q/R")
        ax.set_ylabel("λ [1/s]")
        ax.set_title(label)
        for i, lam in enumerate(d["lambda"]):
            for j, q in enumerate(d["qr"]):
                p = at[(q, lam)]
                if "error" not in p:
                    ax.text(j, i, f"{p[key]:.3g}" + ("†" if p["violations"] else ""), ha="center", va="center",
                            fontsize=7, color="white")
        fig.colorbar(im, ax=ax, label="log10")
    fig.suptitle(f"KESO-ASMC tuning map ({d['stop_time']:g} s, {_plant_text(d)}), measured {d['measured']}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def rendered_page(page_text: str, d: dict) -> str:
    return replace(page_text, Block.of_script(DOCS_PAGE, "tuning map", render(d), COMMAND))


def write(d: dict, out_dir: str, docs: bool) -> list:
    os.makedirs(out_dir, exist_ok=True)
    paths = [os.path.join(out_dir, "map.json"), os.path.join(out_dir, "map.md"), os.path.join(out_dir, "map.png")]
    with open(paths[0], "w") as f:
        json.dump(d, f, indent=1)
    with open(paths[1], "w") as f:
        f.write(render(d) + "\n")
    figure(d, paths[2])
    if docs:
        with open(DOCS_JSON, "w") as f:
            json.dump(d, f, indent=1)
            f.write("\n")
        figure(d, DOCS_PNG)
        with open(DOCS_PAGE) as f:
            page = f.read()
        with open(DOCS_PAGE, "w") as f:
            f.write(rendered_page(page, d))
        paths += [DOCS_JSON, DOCS_PNG, DOCS_PAGE]
    return paths


def check() -> int:
    """0 if the guide's block is what the committed JSON renders to."""
    with open(DOCS_JSON) as f:
        d = json.load(f)
    with open(DOCS_PAGE) as f:
        page = f.read()
    if rendered_page(page, d) != page:
        print(f"{DOCS_PAGE}: the tuning map block is not what {DOCS_JSON} renders to: "
              "run `python -m keso_asmc.tuner map --docs` (or --render)")
        return 1
    return 0


def render_docs() -> None:
    with open(DOCS_JSON) as f:
        d = json.load(f)
    with open(DOCS_PAGE) as f:
        page = f.read()
    with open(DOCS_PAGE, "w") as f:
        f.write(rendered_page(page, d))
