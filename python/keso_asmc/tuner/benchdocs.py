"""The benchmark table of docs/src/guide/tuning-tool.md, rendered from the recorded measurements
docs/src/guide/tuner-bench.json (as docs/src/developer/benchmarks.md from its JSON).

    python -m keso_asmc.tuner bench [loop options] --record --label TEXT   # measure, record under TEXT, render
    python -m keso_asmc.tuner bench --render                               # write the block from the JSON
    python -m keso_asmc.tuner bench --check                                # fail if the block differs

Timings depend on the machine and its load, so the page shows what the JSON holds (the CPU,
the date and the load average with it), and the check is that nothing in the block was edited
by hand or left stale by a change of the renderer (python/tests/test_tuner_bench_docs.py).
"""
from __future__ import annotations

import json

from .. import ROOT
from ..docgen import Block, replace

JSON = ROOT / "docs" / "src" / "guide" / "tuner-bench.json"
PAGE = ROOT / "docs" / "src" / "guide" / "tuning-tool.md"
GENERATED = "python -m keso_asmc.tuner bench --record / --render"
CHECK = "python -m keso_asmc.tuner bench --check"


def load() -> dict:
    return json.loads(JSON.read_text()) if JSON.exists() else {"loops": []}


def record(label: str, command: str, meta: dict, rows: list) -> None:
    """Store one loop's rows [(engine, evaluations, seconds, per minute)], replacing an entry
    of the same label."""
    d = load()
    entry = {"label": label, "command": command, **meta,
             "rows": [{"engine": e, "evaluations": n, "seconds": s, "per_minute": m} for e, n, s, m in rows]}
    d["loops"] = [x for x in d["loops"] if x["label"] != label] + [entry]
    JSON.write_text(json.dumps(d, indent=1) + "\n")


def render(d: dict) -> str:
    loops = d["loops"]
    cpus = sorted({x["cpu"] for x in loops})
    dates = sorted(x["measured"] for x in loops)
    loads = [x["load"] for x in loops]
    head = (f"Measured {dates[0]}{' to ' + dates[-1][11:] if dates[-1] != dates[0] else ''} UTC on "
            f"{', '.join(cpus)} ({loops[0]['cores']} cores, load average {min(loads):.1f}-{max(loads):.1f} "
            f"at the end of each run), one `python -m keso_asmc.tuner bench` per loop (its options in the first "
            f"column), on the FMUs with the adaptive plant integrator (one run each; a single run's numbers "
            f"move with the machine's load). The last column is the evaluations per minute against fmpy's:")
    lines = [head, "", "| 10 s closed loop | engine | evaluations | wall time [s] | evaluations per minute "
             "| against fmpy |", "|---|---|---|---|---|---|"]
    ratios, slower = [], []
    for x in loops:
        fmpy = next(r["per_minute"] for r in x["rows"] if r["engine"].startswith("fmpy"))
        for i, r in enumerate(x["rows"]):
            ratio = r["per_minute"] / fmpy
            lines.append(f"| {x['label'] if i == 0 else ''} | {r['engine']} | {r['evaluations']} "
                         f"| {r['seconds']:.1f} | {r['per_minute']:.0f} | ×{ratio:.1f} |")
            if r["engine"].endswith(", 1 process") and not r["engine"].startswith("fmpy"):
                ratios.append(ratio)
                if ratio < 1:
                    slower.append(f"{r['engine']} on {x['label']}")
    lines += ["", f"The native engine in one process against fmpy: ×{min(ratios):.1f} to ×{max(ratios):.1f}."]
    if slower:
        lines[-1] += f" Slower than fmpy in this run: {'; '.join(slower)} (not investigated)."
    return "\n".join(lines)


def rendered_page(text: str, d: dict) -> str:
    return replace(text, Block(PAGE, "tuner bench", render(d), GENERATED, CHECK))


def render_docs() -> None:
    PAGE.write_text(rendered_page(PAGE.read_text(), load()))
    print(f"wrote {PAGE.name}")


def check() -> int:
    text = PAGE.read_text()
    if rendered_page(text, load()) != text:
        print(f"{PAGE.name}: the tuner bench block is not what {JSON.name} "
              "renders to: run `python -m keso_asmc.tuner bench --render`")
        return 1
    print("the tuner bench block is what the recorded measurements render to")
    return 0


# The family study of the same page: `python -m keso_asmc.tuner family ... --record` stores the command's
# verdict (family.json) with the command line, the machine and the wall time, and renders it.
FAMILY_JSON = ROOT / "docs" / "src" / "guide" / "tuner-family.json"
FAMILY_GENERATED = "python -m keso_asmc.tuner family ... --record / --render"
FAMILY_CHECK = "python -m keso_asmc.tuner family --check"


def record_family(entry: dict) -> None:
    FAMILY_JSON.write_text(json.dumps(entry, indent=1) + "\n")


def _defaults(names) -> dict:
    import tomllib

    d = tomllib.loads((ROOT / "fmus" / "KesoAsmc" / "KesoAsmc.toml").read_text())
    start = {v["name"]: v.get("start") for v in d["variables"]}
    return {n: float(start[n]) for n in names}


def render_family(d: dict) -> str:
    v = d["verdict"]
    names = list(v["tuned_params"])
    # The values the study started from, as recorded with it (the FMU's start values then), else today's.
    cur = d.get("current_params") or _defaults(names)
    show = lambda p: ", ".join(f"{n} {p[n]:.3g}" for n in names)
    return "\n".join([
        "```sh", d["command"], "```", "",
        f"({d['measured']} UTC, {d['minutes']:.0f} min on {d['cpu']}, {d['cores']} cores, load average "
        f"{d['load']:.1f} at the end)", "",
        f"| {d['held_out']} held-out plants of the family, noise on | mean MAE [mm] | failure rate |",
        "|---|---|---|",
        f"| the loop's current values ({show(cur)}) | {v['current_mean_MAE_mm']:.3f} "
        f"| {100 * v['current_failure_rate']:.1f} % |",
        f"| robust tuning ({show(v['tuned_params'])}) | {v['tuned_mean_MAE_mm']:.3f} "
        f"| {100 * v['tuned_failure_rate']:.1f} % |",
        "",
        f"The reduction is {100 * v['reduction']:.1f} %, {'above' if v['meets_threshold'] else 'below'} the "
        f"`--threshold` of {100 * v['threshold']:.0f} %.",
    ])


def _family_page(text: str, d: dict) -> str:
    return replace(text, Block(PAGE, "tuner family", render_family(d), FAMILY_GENERATED, FAMILY_CHECK))


def render_family_docs() -> None:
    PAGE.write_text(_family_page(PAGE.read_text(), json.loads(FAMILY_JSON.read_text())))
    print(f"wrote {PAGE.name}")


def check_family() -> int:
    text = PAGE.read_text()
    if _family_page(text, json.loads(FAMILY_JSON.read_text())) != text:
        print(f"{PAGE.name}: the tuner family block is not what {FAMILY_JSON.name} "
              "renders to: run `python -m keso_asmc.tuner family --render`")
        return 1
    print("the tuner family block is what the recorded study renders to")
    return 0
