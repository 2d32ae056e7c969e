"""The design family on the FMU loop: every member of a designs file (the twelve EHA designs of
eha_plant::designs, python/keso_asmc/tuner/examples/designs.toml) run with two sets of controller
defaults, "old" and "new", and the defaults' criteria counted on the held-out members (the
training members beside them, labelled).

Per member and per set, six co-simulations of the project's three FMUs (the member's plant and
reference start values, its nominal KesoAsmc parameters, then the set), in the main job's
coupling order (engine `sequential`), on dask:

- known state (useKnownState, no noise), supplied reference derivatives, four cycles: max |e| over
  cycles 3-4 of the adaptive law, of the fixed gain k_s = 500 and of k_s = 200 (the Fig. 8 order
  is adaptive < 500 < 200);
- noisy, KESO in the loop, supplied derivatives, cycles 1-2 (0-10 s at the default 5 s cycle):
  MAE of KESO-ASMC and of KESO-SMC (k_s = 500), the share of samples with |u| at u_max, the time at
  k_max after the first cycle, TV(u);
- the same KESO-ASMC run with only x_ref connected (referenceSource = TrackingDifferentiator).

A member counts as unstable if a run of the set's adaptive law fails or |e| exceeds 0.5 m (as
crates/eha-plant/examples/design_study.rs counts it), pinned if k_s sits at k_max after the first
cycle, saturated if |u| >= u_max on more than 5 % of the noisy run's samples while the old set's
was not.
"""
from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field

import numpy as np

from .. import ROOT
from .evaluate import Task

DESIGNS = ROOT / "python" / "keso_asmc" / "tuner" / "examples" / "designs.toml"
ROLES = ("training", "held-out")
SIGNALS = {"position": "plant.x", "reference": "reference.x_ref", "command": "controller.u",
           "switching_gain": "controller.k_s"}
#: The criteria's thresholds (issue text of the defaults study, held-out set).
MAE_RATIO_TARGET = 0.75
ORDER_SHARE_TARGET = 0.8
TD_RATIO_TARGET = 1.3
SATURATED_LIMIT = 0.05
FAILED_ERROR = 0.5  # [m]: |e| beyond this is a lost loop


class FamilyError(ValueError):
    """A designs file that cannot be used: the message says which entry and why."""


@dataclass
class Member:
    name: str
    role: str  # training / held-out
    description: str
    plant: dict  # EhaPlant start values
    reference: dict  # TrapezoidReference start values
    controller: dict  # the nominal KesoAsmc start values (A_p, D_p, m_p, beta_e, C_t, V_c, K_a, u_max)
    model: dict  # a1, a2, b of eq. (4) from them
    resizing: list = field(default_factory=list)
    spring: dict = field(default_factory=dict)
    noise_switch: str = "noiseEnabled"  # the plant's Boolean that switches its measurement noise

    @property
    def period(self) -> float:
        return float(self.reference.get("period", 5.0))


def load_designs(path=DESIGNS) -> list:
    """The members of a designs file, in the file's order."""
    try:
        with open(path, "rb") as f:
            cfg = tomllib.load(f)
    except FileNotFoundError:
        raise FamilyError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise FamilyError(f"{path}: not valid TOML ({e})") from None
    out = []
    noise_switch = cfg.get("noise_switch", "noiseEnabled")
    for name, d in cfg.get("designs", {}).items():
        if d.get("role") not in ROLES:
            raise FamilyError(f"{path}: designs.{name}.role is one of {', '.join(ROLES)}, not {d.get('role')!r}")
        missing = [k for k in ("A_p", "D_p", "m_p", "beta_e", "C_t", "V_c", "K_a", "u_max")
                   if k not in d.get("controller", {})]
        if missing:
            raise FamilyError(f"{path}: designs.{name}.controller lacks {', '.join(missing)}")
        out.append(Member(name, d["role"], d.get("description", ""), dict(d.get("plant", {})),
                          dict(d.get("reference", {})), dict(d["controller"]), dict(d.get("model", {})),
                          list(d.get("resizing", [])), dict(d.get("spring", {})), noise_switch))
    if not out:
        raise FamilyError(f"{path}: no [designs.NAME] tables")
    return out


#: The design study's recommended design D1 (docs/src/developer/design-study.md) by the
#: KesoAsmc variables that select it: sgn, k_s0 from the extended state, lambda = sqrt(-a1),
#: Q = 0.46 (R 1e-9), lambda_ac = 1000, w_ref = 1000; k_b, lambda_ks, k_max as printed.
D1 = {"boundaryLayer": 0.0, "uncertaintyEstimate": "DisturbanceLag", "lambda": 0.0, "surfacePerMode": 1.0,
      "Q": 0.46, "lambda_ac": 1000.0, "w_ref": 1000.0}
#: D1 for a controller FMU without uncertaintyEstimate / surfacePerMode: the sliding-rate
#: estimate at w_s = 100, lambda = sqrt(-a1) computed here per member.
D1_WITHOUT_ESTIMATE = {"boundaryLayer": 0.0, "lambda": "sqrt(-a1)", "Q": 0.46, "lambda_ac": 1000.0,
                       "w_ref": 1000.0}


def default_sets(controller_variables) -> dict:
    """{"old": (label, start values), "new": (label, start values)}: with a `preset` parameter on
    the controller FMU, preset = Legacy against preset = Default; without it, the FMU's start
    values against D1 set variable by variable (as far as the FMU's variables reach). A value
    "sqrt(-a1)" is replaced per member."""
    if "preset" in controller_variables:
        estimate = controller_variables.get("uncertaintyEstimate")
        if estimate is not None and str(estimate.start) in ("1", "SlidingRate"):
            # this build's Default preset still holds today's values: D1 on top of it
            return {"old": ("preset = Legacy", {"preset": "Legacy"}),
                    "new": ("preset = Default with the design study's D1 set variable by variable (this FMU's "
                            "Default is still today's values)", {"preset": "Default", **D1})}
        return {"old": ("preset = Legacy", {"preset": "Legacy"}),
                "new": ("preset = Default", {"preset": "Default"})}
    if "uncertaintyEstimate" in controller_variables and "surfacePerMode" in controller_variables:
        return {"old": ("the FMU's start values", {}),
                "new": ("the design study's D1 set variable by variable", dict(D1))}
    return {"old": ("the FMU's start values", {}),
            "new": ("D1 without the extended-state estimate (this FMU cannot select it)", dict(D1_WITHOUT_ESTIMATE))}


def _resolved(values: dict, member: Member) -> dict:
    out = {}
    for k, v in values.items():
        if v == "sqrt(-a1)":
            v = math.sqrt(-member.model["a1"])
        out[k] = v
    return out


#: The six runs: key -> (known state, noise, cycles, controller settings).
RUNS = {
    "known_asmc": (True, False, 4, {"controllerKind": "ASMC"}),
    "known_500": (True, False, 4, {"controllerKind": "SMC", "k_s_fixed": 500.0}),
    "known_200": (True, False, 4, {"controllerKind": "SMC", "k_s_fixed": 200.0}),
    "noisy_asmc": (False, True, 2, {"controllerKind": "ASMC"}),
    "noisy_smc": (False, True, 2, {"controllerKind": "SMC", "k_s_fixed": 500.0}),
    "noisy_td": (False, True, 2, {"controllerKind": "ASMC", "referenceSource": "TrackingDifferentiator"}),
}


def runs_for(loop) -> dict:
    """RUNS, without the known-state runs when nothing feeds the controller's true-state inputs
    (a plant without true velocity and acceleration outputs: Fig. 8 is then not measured)."""
    fed = {b for _a, b in loop.connections}
    known = all(f"controller.{x}" in fed for x in ("x1_true", "x2_true", "x3_true"))
    return {k: v for k, v in RUNS.items() if known or not v[0]}


def tasks(members, sets: dict, engine: str = "sequential", k_max: float = 8000.0, cycles: float = 1.0,
          signals=None, runs=None, start=None) -> list:
    """One Task per member, set and run (key "member/set/run"); `cycles` scales every run's
    length (1: the criteria's lengths; the quick variant shortens them). `start`: the loop's
    own start values {component: {name: value}} under the member's."""
    out = []
    start = start or {}
    for m in members:
        period = m.period
        for set_name, (_label, values) in sets.items():
            for run, (known, noise, n_cycles, law) in (runs or RUNS).items():
                length = n_cycles * period * cycles
                controller = {"referenceSource": "Supplied", **start.get("controller", {}), **m.controller,
                              **_resolved(values, m), **law}
                if known:
                    controller["useKnownState"] = True
                window = (length / 2, length) if known else (0.0, length)
                out.append(Task(
                    key=f"{m.name}/{set_name}/{run}", engine=engine,
                    starts={"controller": controller,
                            "plant": {**start.get("plant", {}), **m.plant, m.noise_switch: noise},
                            "reference": {**start.get("reference", {}), **m.reference}},
                    stop_time=length, signals=signals or SIGNALS,
                    limits={"u_max": float(m.controller["u_max"]), "k_max": k_max,
                            "position_limits": (-math.inf, math.inf)},
                    windows={"w": window}, pinned_from=period * min(1.0, cycles)))
    return out


def _value(res, run: str):
    """(value, failed, metrics) of one run's result: max |e| late for a known-state run, MAE for
    a noisy one [mm]."""
    if isinstance(res, Exception) or res is None:
        return math.inf, True, {"error": str(res)}
    m = res["metrics"]
    failed = (not m["finite"]) or m["MAAE"] > FAILED_ERROR * 1e3
    w = m["windows"]["w"]
    v = w["MAAE"] if run.startswith("known") else w["MAE"]
    return (math.inf if failed else v), failed, m


def collect(members, sets: dict, results) -> dict:
    """{member: {set: row}} from the runner's [(task, result)]."""
    by_key = {t.key: r for t, r in results}
    out = {}
    for m in members:
        out[m.name] = {}
        for s in sets:
            row, failed = {}, False
            for run in RUNS:
                if f"{m.name}/{s}/{run}" not in by_key:
                    row[run] = math.nan  # not run (no true state for Fig. 8)
                    continue
                v, f, met = _value(by_key[f"{m.name}/{s}/{run}"], run)
                row[run] = v
                if run in ("known_asmc", "noisy_asmc", "noisy_td"):
                    failed |= f
                if run == "noisy_asmc" and not f:
                    row["saturated"] = met["saturated"]
                    row["tv_u"] = met["windows"]["w"]["TV"]
                    row["noisy_pinned"] = met["pinned"]
                if run == "known_asmc" and not f:
                    row["known_pinned"] = met["pinned"]
                if f and "error" in met:
                    row.setdefault("errors", {})[run] = met["error"][:300]
            row["failed"] = failed
            measured = all(f"{m.name}/{s}/{k}" in by_key for k in ("known_asmc", "known_500", "known_200"))
            row["fig8"] = (row["known_asmc"] < row["known_500"] < row["known_200"]) if measured else None
            row["table3"] = row["noisy_asmc"] <= row["noisy_smc"]
            row["td_ratio"] = row["noisy_td"] / row["noisy_asmc"] if math.isfinite(row["noisy_asmc"]) else math.inf
            row["pinned"] = row.get("known_pinned", 0.0) > 0 or row.get("noisy_pinned", 0.0) > 0
            out[m.name][s] = row
    return out


def _gmean(xs):
    xs = [x for x in xs]
    if not xs or not all(math.isfinite(x) and x > 0 for x in xs):
        return math.inf
    return float(math.exp(np.mean(np.log(xs))))


def summarize(members, rows: dict, role: str) -> dict:
    """The criteria over the members of `role`, new against old."""
    names = [m.name for m in members if m.role == role]
    if not names:
        return {"n": 0}
    new = [rows[n]["new"] for n in names]
    old = [rows[n]["old"] for n in names]
    n = len(names)
    ratio = _gmean([a["noisy_asmc"] / b["noisy_asmc"] for a, b in zip(new, old)])
    tv = _gmean([a.get("tv_u", math.inf) / b.get("tv_u", math.inf) for a, b in zip(new, old)])
    td = [a["td_ratio"] for a in new]
    s = {
        "n": n, "members": names,
        "mae_ratio": ratio, "tv_ratio": tv,
        "unstable": [x for x, a in zip(names, new) if a["failed"]],
        "pinned": [x for x, a in zip(names, new) if a["pinned"]],
        "saturated": [x for x, a, b in zip(names, new, old)
                      if a.get("saturated", 1.0) > SATURATED_LIMIT and b.get("saturated", 1.0) <= SATURATED_LIMIT],
        "fig8": sum(bool(a["fig8"]) for a in new), "fig8_old": sum(bool(b["fig8"]) for b in old),
        "fig8_measured": all(a["fig8"] is not None for a in new),
        "table3": sum(a["table3"] for a in new), "table3_old": sum(b["table3"] for b in old),
        "td_ok": sum(x <= TD_RATIO_TARGET for x in td), "td_worst": max(td),
        "td_ok_old": sum(b["td_ratio"] <= TD_RATIO_TARGET for b in old),
    }
    s["verdicts"] = verdicts(s)
    return s


def verdicts(s: dict) -> dict:
    """criterion -> (met, text): the text says by how much a missed one is missed."""
    n = s["n"]
    clean = not (s["unstable"] or s["pinned"] or s["saturated"])
    out = {}
    r = s["mae_ratio"]
    out["mae_ratio"] = (r <= MAE_RATIO_TARGET and clean,
                        f"{r:.3f}" + ("" if r <= MAE_RATIO_TARGET else f", {r / MAE_RATIO_TARGET - 1:.0%} above the target"))
    out["clean"] = (clean, " / ".join(", ".join(x) or "none" for x in (s["unstable"], s["pinned"], s["saturated"])))
    for key, label in (("fig8", "fig8"), ("table3", "table3")):
        k = s[key]
        if key == "fig8" and not s.get("fig8_measured", True):
            out[label] = (False, "not measured: nothing feeds the controller's true-state inputs")
            continue
        need = math.ceil(ORDER_SHARE_TARGET * n - 1e-9)
        out[label] = (k >= need, f"{k}/{n} = {k / n:.0%}" + ("" if k >= need else
                                                             f", {need - k} member{'s' if need - k > 1 else ''} short"))
    out["td"] = (s["td_ok"] == n, f"{s['td_ok']}/{n}, worst {s['td_worst']:.2f}")
    return out


def run(members, sets, runner, engine="sequential", k_max=8000.0, cycles=1.0, timeout=600.0, progress=None,
        signals=None, loop=None, start=None) -> dict:
    """Runs every task on the runner (a tuner.cluster.Runner with the loop set); returns the
    rows and the two summaries."""
    runs = runs_for(loop) if loop is not None else RUNS
    ts = tasks(members, sets, engine, k_max, cycles, signals, runs, start)
    done = []

    def on_result(task, res):
        done.append(task.key)
        if progress:
            progress(f"  {len(done)}/{len(ts)} {task.key}" + (f": {res}" if isinstance(res, Exception) else ""))

    results = runner.run(ts, timeout=timeout, on_result=on_result)
    rows = collect(members, sets, results)
    return {"sets": {k: {"label": v[0], "values": v[1]} for k, v in sets.items()},
            "members": [{"name": m.name, "role": m.role, "description": m.description,
                         "model": m.model, "spring": m.spring} for m in members],
            "rows": rows, "cycles": cycles, "runs_per_member": list(runs),
            "summary": {role: summarize(members, rows, role) for role in ROLES}}


# ------------------------------------------------------------------------------------------
# The generated table
# ------------------------------------------------------------------------------------------

def _mm(x):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"  # not run
    return "failed" if not math.isfinite(x) else f"{x:.3f}"


def _yes(flag):
    return "–" if flag is None else "yes" if flag else "no"


def render(d: dict) -> str:
    """The experiments page's block: the measurement line, the criteria table (held-out, with
    training beside it) and one row per member."""
    held, train = d["summary"]["held-out"], d["summary"]["training"]
    sets = d["sets"]
    lines = [f"Measured {d['measured']} UTC on {d['cpu']} ({d['cores']} cores, load average {d['load']:.1f} at the "
             f"end), `{d['command']}`: {d['minutes']:.1f} minutes for {d['runs']} co-simulations "
             f"(the member's FMU start values from the designs file, engine {d['engine']}). "
             f"Old: {sets['old']['label']}; new: {sets['new']['label']}.", "",
             "| criterion | target | held-out (new) | held-out (old) | verdict | training (new, tuned on) |",
             "|---|---|---|---|---|---|"]

    def cells(s):
        """The criteria's values of one summary, "–" without members."""
        if not s.get("n"):
            return {k: "–" for k in ("mae", "clean", "fig8", "fig8_old", "table3", "table3_old", "td", "td_old", "tv")}
        n = s["n"]
        return {"mae": f"{s['mae_ratio']:.3f}", "clean": s["verdicts"]["clean"][1],
                "fig8": f"{s['fig8']}/{n}", "fig8_old": f"{s['fig8_old']}/{n}",
                "table3": f"{s['table3']}/{n}", "table3_old": f"{s['table3_old']}/{n}",
                "td": f"{s['td_ok']}/{n} (worst {s['td_worst']:.2f})", "td_old": f"{s['td_ok_old']}/{n}",
                "tv": f"{s['tv_ratio']:.1f}"}

    def verdict(key):
        if not held.get("n"):
            return "–"
        met, text = held["verdicts"][key]
        return ("met" if met else "not met") + ("" if met else f" ({text})")

    h, t = cells(held), cells(train)
    lines += [
        f"| geometric-mean MAE new/old (noisy, cycles 1-2) | <= {MAE_RATIO_TARGET} | {h['mae']} | 1 "
        f"| {verdict('mae_ratio')} | {t['mae']} |",
        f"| unstable / pinned at k_max / newly saturated > 5 % | none | {h['clean']} | | {verdict('clean')} "
        f"| {t['clean']} |",
        f"| Fig. 8 order (known state: adaptive < 500 < 200) | >= 80 % | {h['fig8']} | {h['fig8_old']} "
        f"| {verdict('fig8')} | {t['fig8']} |",
        f"| KESO-ASMC <= KESO-SMC (k_s = 500), MAE | >= 80 % | {h['table3']} | {h['table3_old']} "
        f"| {verdict('table3')} | {t['table3']} |",
        f"| TD reference MAE within 1.3x of supplied | every member | {h['td']} | {h['td_old']} | {verdict('td')} "
        f"| {t['td']} |",
        f"| TV(u) new/old (geometric mean, noisy cycles 1-2) | (the price) | {h['tv']} | 1 | | {t['tv']} |",
    ]
    if "calibrated" in d["rows"]:
        a, b = d["rows"]["calibrated"]["new"], d["rows"]["calibrated"]["old"]

        def orders(r):
            return (f"{_mm(r['known_asmc'])} / {_mm(r['known_500'])} / {_mm(r['known_200'])} mm "
                    f"({_yes(r['fig8'])}), {_mm(r['noisy_asmc'])} / {_mm(r['noisy_smc'])} mm "
                    f"({'yes' if r['table3'] else 'no'})")

        met = a["fig8"] and a["table3"]
        lines.append(f"| calibrated plant (training): Fig. 8 and Table 3 orders | both | {orders(a)} | {orders(b)} "
                     f"| {'met' if met else 'not met'} | |")
    lines += ["", "| design | role | known max\\|e\\| ASMC / 500 / 200 [mm] (new) | Fig. 8 | noisy MAE ASMC / SMC [mm] "
              "(new) | Table 3 | old ASMC MAE [mm] | new/old | TD/supplied | sat. | TV(u) new / old [V] |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in d["members"]:
        a, b = d["rows"][m["name"]]["new"], d["rows"][m["name"]]["old"]
        ratio = a["noisy_asmc"] / b["noisy_asmc"] if math.isfinite(a["noisy_asmc"] / b["noisy_asmc"]) else math.inf
        lines.append(
            f"| {m['name']} | {m['role']} | {_mm(a['known_asmc'])} / {_mm(a['known_500'])} / {_mm(a['known_200'])} "
            f"| {_yes(a['fig8'])} | {_mm(a['noisy_asmc'])} / {_mm(a['noisy_smc'])} "
            f"| {'yes' if a['table3'] else 'no'} | {_mm(b['noisy_asmc'])} | {ratio:.2f} | {a['td_ratio']:.2f} "
            f"| {100 * a.get('saturated', 1.0):.1f} % | {a.get('tv_u', math.inf):.0f} / {b.get('tv_u', math.inf):.0f} |")
    return "\n".join(lines)


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (np.floating,)):
        return _json_safe(float(x))
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def _json_load(x):
    if x == "inf":
        return math.inf
    if x == "-inf":
        return -math.inf
    if isinstance(x, dict):
        return {k: _json_load(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_json_load(v) for v in x]
    return x


def dump(d: dict) -> str:
    import json

    return json.dumps(_json_safe(d), indent=1) + "\n"


def load(text: str) -> dict:
    import json

    return _json_load(json.loads(text))


# The experiments page's block and the JSON it is rendered from (the report reads the JSON).
JSON = ROOT / "docs" / "src" / "design-family.json"
PAGE = "experiments.md"
GENERATED = "python -m keso_asmc.tuner family --designs FILE --record / --render"
CHECK = "python -m keso_asmc.tuner family --designs FILE --check"


def block(d: dict):
    from ..docgen import Block

    return Block(PAGE, "design family", render(d), GENERATED, CHECK)


def _page(identify: bool):
    """(page, JSON, block of the JSON) of the family table or of the identification table."""
    if identify:
        return IDENTIFY_PAGE, IDENTIFY_JSON, identification_block
    return PAGE, JSON, block


def render_docs(identify: bool = False) -> None:
    from ..docgen import blocks, replace

    page, js, make = _page(identify)
    path = blocks.path(page)
    path.write_text(replace(path.read_text(), make(load(js.read_text()))))


def check_docs(identify: bool = False) -> int:
    from ..docgen import blocks, replace

    page, js, make = _page(identify)
    path = blocks.path(page)
    text = path.read_text()
    b = make(load(js.read_text()))
    if replace(text, b) != text:
        print(f"{page}: the {b.name} block is not what {js.name} renders to: run `{b.generated}`")
        return 1
    print(f"the {b.name} block is what the recorded run renders to")
    return 0


# ------------------------------------------------------------------------------------------
# Identification acceptance: tuner identify on each member's plant, then the closed loop with the
# identified parameters against the loop with the member's true nominal ones
# ------------------------------------------------------------------------------------------

IDENTIFY_RATIO_TARGET = 1.2
#: What a user knows from the datasheets (identify's `known`): the rest comes from the fit.
KNOWN = ("A_p", "D_p", "m_p", "beta_e")


def identify_member(plant_fmu: str, member: Member, command: str = "u", position: str = "y",
                    start: dict | None = None) -> dict:
    """keso_asmc.identify on the member's plant FMU (its start values, noise off), centred on
    its mid-stroke, with A_p, D_p, m_p, beta_e known: the fit and the KesoAsmc parameters."""
    from .. import identify as ident

    center = float(member.plant.get("midStrokePosition", 0.5))
    experiment = ident.Experiment(center=center)
    try:
        fit = ident.identify(plant_fmu, command, position, experiment, start_values={**(start or {}), **member.plant})
        params = ident.physical_parameters(fit.a1, fit.a2, fit.b, {k: member.controller[k] for k in KNOWN})
    except (ValueError, RuntimeError, np.linalg.LinAlgError) as e:
        return {"error": str(e)}
    return {"a1": fit.a1, "a2": fit.a2, "b": fit.b, "vaf": fit.vaf, "validation_vaf": fit.validation_vaf,
            "motor_lag": fit.motor_lag, "params": {k: float(v) for k, v in params.items()}}


def identification_tasks(members, fits: dict, new: tuple, engine="sequential", k_max=8000.0, cycles=1.0,
                         signals=None, start=None):
    """The noisy KESO-ASMC run (cycles 1-2) of each member with the new defaults, once with its
    true nominal parameters ("nominal") and once with the identified ones ("identified")."""
    out = []
    for m in members:
        variants = {"nominal": m}
        f = fits.get(m.name, {})
        if "params" in f:
            variants["identified"] = dataclasses_replace(
                m, controller={**m.controller, **{k: v for k, v in f["params"].items()}},
                model={"a1": f["a1"], "a2": f["a2"], "b": f["b"]})
        for variant, mm in variants.items():
            (task,) = [t for t in tasks([mm], {variant: new}, engine, k_max, cycles, signals, start=start)
                       if t.key.endswith("/noisy_asmc")]
            out.append(task)
    return out


def dataclasses_replace(m: Member, **changes) -> Member:
    import dataclasses

    return dataclasses.replace(m, **changes)


def identification(members, plant_fmu: str, new: tuple, runner, engine="sequential", k_max=8000.0, cycles=1.0,
                   timeout=600.0, progress=None, signals=None, loop=None, start=None) -> dict:
    """identify on every member's plant, then the two noisy loops per member on the runner."""
    command, position = "u", "y"
    if loop is not None:  # the plant's names as the loop wires them
        command = next((b.partition(".")[2] for a, b in loop.connections if a == "controller.u"), command)
        position = next((a.partition(".")[2] for a, b in loop.connections if b == "controller.y"), position)
    fits = {}
    for m in members:
        fits[m.name] = identify_member(plant_fmu, m, command, position, (start or {}).get("plant"))
        if progress:
            progress(f"  identified {m.name}: " + (fits[m.name].get("error") or
                                                   f"a1 {fits[m.name]['a1']:.0f} a2 {fits[m.name]['a2']:.1f} "
                                                   f"b {fits[m.name]['b']:.1f}"))
    ts = identification_tasks(members, fits, new, engine, k_max, cycles, signals, start)
    results = {t.key: r for t, r in runner.run(ts, timeout=timeout)}
    rows = {}
    for m in members:
        v_nom, f_nom, _ = _value(results.get(f"{m.name}/nominal/noisy_asmc"), "noisy_asmc")
        v_id, f_id, _ = _value(results.get(f"{m.name}/identified/noisy_asmc"), "noisy_asmc")
        ratio = v_id / v_nom if math.isfinite(v_id) and math.isfinite(v_nom) else math.inf
        rows[m.name] = {"fit": fits[m.name], "model": m.model, "mae_nominal": v_nom, "mae_identified": v_id,
                        "ratio": ratio, "passed": ratio <= IDENTIFY_RATIO_TARGET}
    return {"rows": rows, "members": [{"name": m.name, "role": m.role} for m in members], "cycles": cycles,
            "new": {"label": new[0], "values": new[1]}}


def render_identification(d: dict) -> str:
    rows = d["rows"]
    passed = sum(r["passed"] for r in rows.values())
    failed = [n for n, r in rows.items() if "error" in r["fit"]]
    fitted = {n: r for n, r in rows.items() if "error" not in r["fit"]}
    worst = max(fitted, key=lambda n: fitted[n]["ratio"]) if fitted else None
    span = "" if d["cycles"] == 1 else f", run lengths x{d['cycles']:g}"
    lines = [f"Measured {d['measured']} UTC on {d['cpu']} ({d['cores']} cores), `{d['command']}`: "
             f"{d['minutes']:.1f} minutes. Each design's plant FMU identified with A_p, D_p, m_p and beta_e known, "
             f"then KESO-ASMC ({d['new']['label']}) in the noisy loop (cycles 1-2{span}) with the identified parameters "
             f"against the same loop with the design's true nominal parameters: within "
             f"{IDENTIFY_RATIO_TARGET}x on {passed} of {len(rows)} designs"
             + (f"; {len(failed)} not identified ({', '.join(failed)}: the fit is not an EHA of eq. (4))" if failed else "")
             + (f"; the worst identified one {worst} at {fitted[worst]['ratio']:.2f}x." if worst else "."), "",
             "| design | a1 identified / nominal [1/s²] | a2 [1/s] | b [m/(s³V)] | VAF [%] | MAE identified / nominal "
             "[mm] | ratio | within 1.2x |", "|---|---|---|---|---|---|---|---|"]
    for m in d["members"]:
        r = rows[m["name"]]
        f, n = r["fit"], r["model"]
        if "error" in f:
            lines.append(f"| {m['name']} | identification failed: {f['error'][:120]} | | | | | | no |")
            continue
        lines.append(f"| {m['name']} | {f['a1']:.0f} / {n['a1']:.0f} | {f['a2']:.1f} / {n['a2']:.1f} "
                     f"| {f['b']:.1f} / {n['b']:.1f} | {f['vaf']:.2f} | {_mm(r['mae_identified'])} / "
                     f"{_mm(r['mae_nominal'])} | {r['ratio']:.2f} | {'yes' if r['passed'] else 'no'} |")
    return "\n".join(lines)


IDENTIFY_JSON = ROOT / "docs" / "src" / "guide" / "identify-family.json"
IDENTIFY_PAGE = "guide/tuning-tool.md"
IDENTIFY_GENERATED = "python -m keso_asmc.tuner family --designs FILE --identify --record / --render"
IDENTIFY_CHECK = "python -m keso_asmc.tuner family --designs FILE --identify --check"


def identification_block(d: dict):
    from ..docgen import Block

    return Block(IDENTIFY_PAGE, "identification on the design family", render_identification(d),
                 IDENTIFY_GENERATED, IDENTIFY_CHECK)
