"""One evaluation (runs on a dask worker): a co-simulation and its metrics, a small dict back.

Metrics (e = position - reference, with the plant's TRUE position: plant.x or what --signal
position= names; Table 3's MAAE/MAE/IAE and the activity from keso_asmc.metrics, as the main job
computes them):
  IAE [mm s], MAE [mm], MAAE = max |e| [mm], max_u [V], activity = mean |du/dt| [V/s],
  saturated = fraction of samples with |u| >= u_max, pinned = fraction with k_s >= k_max,
  endstop = the position left the end-stop limits.
A task may also ask for `windows` {name: (t0, t1)}: MAE, MAAE [mm] and the total variation of u
TV(u) = sum |u_k - u_(k-1)| [V] over t0 <= t_k < t1 (the design family's cycles), and count
`pinned` only from `pinned_from` [s] on (a start-up cap is not pinned).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from .. import metrics as table3
from . import engines


@dataclass
class Task:
    key: str  # e.g. "t12/v3"
    engine: str
    starts: dict
    stop_time: float
    signals: dict  # role -> dotted
    limits: dict  # u_max, k_max, position_limits
    reference: dict | None = None
    traces: bool = False  # also return the recorded signals (decimated)
    hooks: dict = field(default_factory=dict)  # tests only: {"hang": s, "crash_once": marker path}
    windows: dict = field(default_factory=dict)  # name -> (t0, t1) [s]: metrics over that window too
    pinned_from: float = 0.0  # [s] k_s at k_max counts from here on


def window_metrics(e, u, h: float, t0: float, t1: float) -> dict:
    """MAE and MAAE [mm] of e [m] and TV(u) [V] over the samples t0 <= k h < t1."""
    k = np.arange(len(e)) * h
    sel = (k >= t0 - 1e-9) & (k < t1 - 1e-9)
    ew, uw = np.abs(e[sel]), u[sel]
    if ew.size == 0:
        return {"MAE": float("nan"), "MAAE": float("nan"), "TV": float("nan")}
    return {"MAE": float(np.mean(ew) * 1e3), "MAAE": float(np.max(ew) * 1e3),
            "TV": float(np.sum(np.abs(np.diff(np.concatenate(([0.0], uw)) if t0 <= 0 else uw))))}


def metrics(rec: dict, sig: dict, limits: dict, h: float, windows=None, pinned_from: float = 0.0) -> dict:
    x = rec[sig["position"]]
    r = rec[sig["reference"]]
    u = rec[sig["command"]]
    e = x - r
    tracking = table3.tracking(e, h)
    out = {
        "IAE": tracking["IAE"],
        "MAE": tracking["MAE"],
        "MAAE": tracking["MAAE"],
        "max_u": float(np.max(np.abs(u))),
        "activity": table3.command_activity(u, h),
        "saturated": float(np.mean(np.abs(u) >= limits["u_max"] * (1 - 1e-6))) if limits.get("u_max") else 0.0,
        "pinned": 0.0,
        "endstop": bool(np.any(x < limits["position_limits"][0]) or np.any(x > limits["position_limits"][1])),
        "finite": bool(np.all(np.isfinite(e)) and np.all(np.isfinite(u))),
    }
    if sig.get("switching_gain") and limits.get("k_max"):
        ks = rec[sig["switching_gain"]]
        late = np.arange(len(ks)) * h >= pinned_from - 1e-9
        out["pinned"] = float(np.mean(ks[late] >= limits["k_max"] * (1 - 1e-6))) if late.any() else 0.0
    if windows:
        out["windows"] = {name: window_metrics(e, u, h, t0, t1) for name, (t0, t1) in windows.items()}
    return out


def run_task(loop, task: Task) -> dict:
    """The dask task: {"key", "metrics", "seconds", "traces"?}. Exceptions propagate (the
    client records the trial as failed with the message)."""
    hooks = task.hooks or {}
    if hooks.get("crash_once") and not os.path.exists(hooks["crash_once"]):
        open(hooks["crash_once"], "w").close()
        os._exit(3)  # a worker lost mid-task: the scheduler retries the task elsewhere
    if hooks.get("hang"):
        time.sleep(float(hooks["hang"]))  # a hanging FMU: the client's per-run timeout fires
    if hooks.get("fail"):
        raise RuntimeError("an FMU failed (test hook)")
    t0 = time.perf_counter()
    names = [d for d in dict.fromkeys(task.signals.values()) if d]
    rec = engines.run(loop, task.engine, task.starts, task.stop_time, names, task.reference)
    warnings = rec.pop(engines.WARNINGS, None)
    m = metrics(rec, task.signals, task.limits, loop.step_size, task.windows, task.pinned_from)
    out = {"key": task.key, "metrics": m, "seconds": time.perf_counter() - t0,
           # None: the engine gives no access to the FMUs' log (ecos, libcosim)
           "warnings": None if warnings is None else {"count": len(warnings), "first": warnings[0] if warnings else ""}}
    if task.traces:
        step = max(1, len(rec[names[0]]) // 4000)
        out["traces"] = {"t": (np.arange(len(rec[names[0]])) * loop.step_size)[::step].tolist(),
                         **{n: rec[n][::step].tolist() for n in names}}
    return out


def violations(m: dict, cost) -> list:
    """The constraints the run broke, as short texts."""
    v = []
    if not m["finite"]:
        v.append("non-finite signals")
    if m["endstop"]:
        v.append("end-stop contact")
    if m["saturated"] > cost.max_saturated_fraction:
        v.append(f"u saturated {100 * m['saturated']:.1f} % of samples")
    if m["pinned"] > cost.max_pinned_fraction:
        v.append(f"k_s at k_max {100 * m['pinned']:.1f} % of samples")
    return v


def run_cost(m: dict, cost) -> float:
    c = m["IAE"] + cost.activity_weight * m["activity"]
    if not np.isfinite(c):
        c = 1e12
    return float(c + cost.penalty * len(violations(m, cost)))


def aggregate(costs: list, cost) -> float:
    a = np.asarray(costs, dtype=float)
    if cost.robust == "worst" or len(a) == 1:
        return float(a.max())
    return float(a.mean() + cost.kappa * a.std())
