"""python -m keso_asmc.tuner {tune,montecarlo,report,family,bench,map,identify} ...: see
docs/src/guide/tuning-tool.md. The plant checks: python -m keso_asmc.plantcheck."""
from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time

from .. import ROOT, options
from ..rundir import RunDir


def _common(p):
    p.add_argument("study", nargs="?", help="study TOML (default: the example loop dist/KesoAsmcLoop.ssp)")
    p.add_argument("--ssp", help="the closed loop as an SSP file (replaces the study's loop)")
    options.add_plant_options(p, fmu_help="the loop as FMU files (repeat; plant=PATH alone: with dist/'s "
                                          "controller and reference and the project's coupling)")
    p.add_argument("--reference-csv", help="a reference table (time,x_ref[,dx_ref,...]) instead of a reference FMU")
    p.add_argument("--stop-time", type=float, help="simulated seconds per run (default 10)")
    p.add_argument("--engine", choices=["auto", "ecos", "libcosim", "fmpy", "sequential"])
    p.add_argument("--scheduler", help="address of an existing dask scheduler (default: a LocalCluster here)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    p.add_argument("--timeout", type=float, help="seconds per evaluation before it is cancelled (default 120)")
    p.add_argument("--variations", help="plant-variation TOML (robust mode / Monte-Carlo)")
    p.add_argument("--no-progress", action="store_true")


def _overrides(a):
    try:
        plant = options.plant_options(a)
    except options.OptionError as e:
        raise SystemExit(f"error: {e}") from None
    tune = {}
    for item in getattr(a, "param", []) or []:
        name, sep, rng = item.partition("=")
        if not sep:
            raise SystemExit(f"--param takes NAME=LOW:HIGH[:log], not {item!r}")
        tune[name] = rng
    return {"ssp": a.ssp, "fmus": plant["fmus"] or None, "signals": plant["signals"],
            "connections": plant["connections"], "plant_start": plant["plant_start"],
            "parameters": plant["parameters"], "reference_csv": a.reference_csv, "stop_time": a.stop_time,
            "engine": a.engine, "timeout": a.timeout, "tune": tune or None,
            "trials": getattr(a, "trials", None), "seed": getattr(a, "seed", None),
            "sampler": getattr(a, "sampler", None), "batch": getattr(a, "batch", None)}


def _storage(a):
    if a.storage:
        return a.storage
    os.makedirs(a.out, exist_ok=True)
    return f"sqlite:///{os.path.abspath(os.path.join(a.out, 'study.db'))}"


def cmd_tune(a):
    from . import outputs, study, tune
    from .cluster import Runner

    cfg = study.load_study(a.study, _overrides(a))
    variations = None
    if a.variations:
        var = study.load_variations(a.variations, cfg)
        variations = var.draw(cfg, a.samples or var.samples)
    storage = _storage(a)
    with Runner(a.scheduler, a.workers) as runner:
        cfg_loop = cfg.loop
        runner.set_loop(cfg_loop)
        st = tune.tune(cfg, runner, storage, a.study_name, variations, progress=not a.no_progress)
    paths = outputs.write_all(st, cfg, a.out)
    best = tune.best_trial(st)
    print(json.dumps({"study": a.study_name, "storage": storage, "best": None if best is None else
                      {"trial": best.number, "cost": best.value, "params": best.params,
                       "feasible": bool(best.user_attrs.get("feasible"))}, "outputs": paths}, indent=2))


def cmd_report(a):
    import optuna

    from . import outputs, study

    cfg = study.load_study(a.study, _overrides(a))
    st = optuna.load_study(study_name=a.study_name, storage=_storage(a))
    print(json.dumps(outputs.write_all(st, cfg, a.out), indent=2))


def cmd_montecarlo(a):
    from . import montecarlo, study
    from .cluster import Runner

    cfg = study.load_study(a.study, _overrides(a))
    if not a.variations:
        raise SystemExit("montecarlo needs --variations FILE.toml")
    var = study.load_variations(a.variations, cfg)
    params = montecarlo.load_params(a.params, cfg.controller)
    with Runner(a.scheduler, a.workers) as runner:
        runner.set_loop(cfg.loop)
        summary = montecarlo.run(cfg, var, runner, params, a.n or var.samples, a.out, progress=not a.no_progress)
    print(json.dumps({k: v for k, v in summary.items() if k != "importances"}, indent=2))
    print(f"report: {os.path.join(a.out, 'report.md')}")


def cmd_designs(a):
    """The design family (--designs FILE): every member with the old and the new defaults on the
    FMU loop, the defaults' criteria on the held-out members, a JSON and the experiments page's
    table."""
    from . import family, study
    from .cluster import Runner
    from ..docgen.machine import cpu_model

    if a.check:
        return family.check_docs(a.identify)
    if a.render:
        family.render_docs(a.identify)
        return 0
    t0 = time.perf_counter()
    try:
        members = family.load_designs(a.designs)
    except family.FamilyError as e:
        raise SystemExit(f"error: {e}") from None
    if a.members:
        wanted = [x.strip() for x in a.members.split(",") if x.strip()]
        unknown = [x for x in wanted if x not in {m.name for m in members}]
        if unknown:
            raise SystemExit(f"error: --members: no design {unknown[0]!r} in {a.designs}"
                             f"{options.did_you_mean(unknown[0], [m.name for m in members])}")
        members = [m for m in members if m.name in wanted]
    elif a.quick:  # one training and one held-out member, the spring designs (the plant's spring in use)
        members = [m for m in members if m.name in ("spring", "heavy-spring")] or members[:2]
    o = _overrides(a)
    dist = os.environ.get("KESO_ASMC_DIST", os.path.join(str(ROOT), "dist"))
    fmus = {"controller": os.path.join(dist, "KesoAsmc.fmu"), "plant": os.path.join(dist, "EhaPlant.fmu"),
            "reference": os.path.join(dist, "TrapezoidReference.fmu")}
    fmus.update(o["fmus"] or {})
    o.update(fmus=fmus, ssp=None, engine="sequential")
    cfg = study.load_study(None, o)
    sets = family.default_sets(cfg.loop.models[cfg.controller].variables)
    for which, given in (("old", a.old), ("new", a.new)):
        if given:
            extra = dict(_name_value(x, f"--{which}") for x in given)
            label, values = sets[which]
            sets[which] = (label + " with " + ", ".join(f"{k} = {v}" for k, v in extra.items()), {**values, **extra})
    for _label, values in sets.values():
        for name in values:
            cfg.loop.variable(f"{cfg.controller}.{name}", "--old/--new")
    cycles = a.cycles or (0.5 if a.quick else 1.0)
    k_max = float(cfg.value_of(cfg.controller, "k_max") or 8000.0)
    progress = None if a.no_progress else (lambda m: print(m, file=sys.stderr))
    with Runner(a.scheduler, a.workers) as runner:
        runner.set_loop(cfg.loop)
        if a.identify:
            d = family.identification(members, fmus["plant"], sets["new"], runner, cfg.engine, k_max, cycles,
                                      timeout=cfg.timeout * 5, progress=progress, signals=cfg.signals,
                                      loop=cfg.loop, start=cfg.start)
            runs = len(members) * 2
        else:
            d = family.run(members, sets, runner, cfg.engine, k_max, cycles, timeout=cfg.timeout * 5,
                           progress=progress, signals=cfg.signals, loop=cfg.loop, start=cfg.start)
            runs = len(members) * len(sets) * len(d["runs_per_member"])
    args = [x for x in sys.argv[2:] if x not in ("--record", "--no-progress")]
    if "--out" in args:
        i = args.index("--out")
        del args[i:i + 2]
    d.update({"command": " ".join(["python -m keso_asmc.tuner family"] + args), "engine": cfg.engine,
              "measured": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M}", "cpu": cpu_model(),
              "cores": os.cpu_count(), "load": os.getloadavg()[0], "minutes": (time.perf_counter() - t0) / 60,
              "runs": runs})
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "identify-family.json" if a.identify else "design-family.json")
    with open(path, "w") as f:
        f.write(family.dump(d))
    print(family.render_identification(d) if a.identify else family.render(d))
    print(f"\nwrote {path}", file=sys.stderr)
    if a.record:
        page, js, _make = family._page(a.identify)
        js.write_text(family.dump(d))
        family.render_docs(a.identify)
        print(f"recorded in {js} and docs/src/{page}", file=sys.stderr)
    return 0


def _name_value(item, option):
    name, sep, value = item.partition("=")
    if not sep:
        raise SystemExit(f"{option} takes NAME=VALUE, not {item!r}")
    try:
        return name, float(value)
    except ValueError:
        return name, value  # an Enumeration item or a Boolean by name


def cmd_family(a):
    """The design family (--designs FILE: old against new defaults on every member), or robust
    tuning over plant variations (--variations FILE): the tuned parameters' mean MAE on held-out
    variations against the loop's current ones, only REPORTED, the FMU's defaults unchanged."""
    from . import benchdocs, montecarlo, outputs, study, tune
    from .cluster import Runner
    from ..docgen.machine import cpu_model

    if a.designs:
        return cmd_designs(a)
    if a.check:
        return benchdocs.check_family()
    if a.render:
        benchdocs.render_family_docs()
        return 0
    t0 = time.perf_counter()
    cfg = study.load_study(a.study, _overrides(a))
    if not a.variations:
        raise SystemExit("family needs --designs FILE.toml (the design family, e.g. "
                         "python/keso_asmc/tuner/examples/designs.toml) or --variations FILE.toml (plant variations "
                         "to tune over)")
    var = study.load_variations(a.variations, cfg)
    train = var.draw(cfg, a.samples or var.samples)
    storage = _storage(a)
    with Runner(a.scheduler, a.workers) as runner:
        runner.set_loop(cfg.loop)
        st = tune.tune(cfg, runner, storage, a.study_name, train, progress=not a.no_progress)
        best = tune.best_trial(st)
        outputs.write_all(st, cfg, a.out)
        # held-out family members: the draws after the training ones
        held = study.Variations(var.factors, seed=var.seed + 1, samples=a.n or var.samples, fixed=var.fixed,
                                members=var.members)
        base = montecarlo.run(cfg, held, runner, {}, held.samples, os.path.join(a.out, "mc_current"),
                              progress=not a.no_progress)
        tuned = montecarlo.run(cfg, held, runner, best.params if best else {}, held.samples,
                               os.path.join(a.out, "mc_tuned"), progress=not a.no_progress)
    b, t = base["metrics"]["MAE"]["mean"], tuned["metrics"]["MAE"]["mean"]
    gain = 1 - t / b
    verdict = {"current_mean_MAE_mm": b, "tuned_mean_MAE_mm": t, "reduction": gain,
               "threshold": a.threshold, "meets_threshold": gain >= a.threshold,
               "current_failure_rate": base["failure_rate"], "tuned_failure_rate": tuned["failure_rate"],
               "tuned_params": best.params if best else None,
               "note": "reported only: the FMU defaults are not changed by this command"}
    with open(os.path.join(a.out, "family.json"), "w") as f:
        json.dump(verdict, f, indent=2)
    print(json.dumps(verdict, indent=2))
    if a.record:
        args = [x for x in sys.argv[2:] if x not in ("--record", "--no-progress")]
        out = args.index("--out") if "--out" in args else None
        if out is not None:
            del args[out:out + 2]
        benchdocs.record_family({
            "command": " ".join(["python -m keso_asmc.tuner family"] + args), "verdict": verdict, "held_out": held.samples,
            "measured": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M}", "cpu": cpu_model(),
            "cores": os.cpu_count(), "load": os.getloadavg()[0], "minutes": (time.perf_counter() - t0) / 60})
        benchdocs.render_family_docs()


def cmd_bench(a):
    """Evaluations per minute of the 10 s closed loop: fmpy (a Python master) against the native
    engine, one process, then the native engine on a LocalCluster of --workers workers."""
    from . import benchdocs, study
    from .cluster import Runner
    from .evaluate import run_task
    from ..docgen.machine import cpu_model
    from .tune import tasks_for

    if a.check:
        return benchdocs.check()
    if a.render:
        benchdocs.render_docs()
        return 0
    o = _overrides(a)
    o["stop_time"] = a.stop_time or 10.0
    cfg = study.load_study(a.study, o)
    rows = []
    for engine in (["fmpy", cfg.engine] if cfg.engine != "fmpy" else ["fmpy"]):
        cfg.engine = engine
        (task,) = tasks_for(cfg, 0, {}, [({}, {})])
        run_task(cfg.loop, task)  # warm-up (extraction, loading)
        t0 = time.perf_counter()
        for _ in range(a.evals):
            run_task(cfg.loop, task)
        dt = time.perf_counter() - t0
        rows.append((f"{engine}, 1 process", a.evals, dt, 60 * a.evals / dt))
    native = rows[-1][0].split(",")[0]
    cfg.engine = native
    with Runner(a.scheduler, a.workers) as runner:
        runner.set_loop(cfg.loop)
        tasks = tasks_for(cfg, 0, {}, [({}, {})] * runner.slots())
        runner.run(tasks, timeout=600)  # warm-up on every worker
        n = a.evals * runner.slots()
        tasks = tasks_for(cfg, 0, {}, [({}, {})] * n)
        t0 = time.perf_counter()
        res = runner.run(tasks, timeout=600)
        dt = time.perf_counter() - t0
        bad = [r for _, r in res if isinstance(r, Exception)]
        if bad:
            raise SystemExit(f"benchmark runs failed: {bad[0]}")
        rows.append((f"{native} on dask, {runner.slots()} workers", n, dt, 60 * n / dt))
    text = [f"Measured {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC on {cpu_model()} "
            f"({os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end), "
            f"`python -m keso_asmc.tuner bench --evals {a.evals}`: the "
            f"{o['stop_time']:g} s closed loop ({cfg.loop.source}).", "",
            "| engine | evaluations | wall time [s] | evaluations per minute |", "|---|---|---|---|"]
    text += [f"| {r[0]} | {r[1]} | {r[2]:.1f} | {r[3]:.0f} |" for r in rows]
    print("\n".join(text))
    if a.record:
        if not a.label:
            raise SystemExit("bench --record needs --label (the loop's row label on the page)")
        meta = {"measured": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M}", "cpu": cpu_model(),
                "cores": os.cpu_count(), "load": os.getloadavg()[0]}
        benchdocs.record(a.label, " ".join(["python -m keso_asmc.tuner bench"] + sys.argv[2:]), meta, rows)
        benchdocs.render_docs()


def cmd_map(a):
    """The tuning map: a grid of Q/R x lambda, MAE and command activity at each point."""
    from . import maps, study
    from .cluster import Runner

    if a.check:
        return maps.check()
    if a.render:
        maps.render_docs()
        return 0
    o = _overrides(a)
    cfg = study.load_study(a.study, o)
    qrs = [float(x) for x in a.qr.split(",")] if a.qr else None
    lambdas = [float(x) for x in a.lambdas.split(",")] if a.lambdas else None
    with Runner(a.scheduler, a.workers) as runner:
        runner.set_loop(cfg.loop)
        d = maps.measure(cfg, runner, qrs, lambdas, progress=not a.no_progress)
    for path in maps.write(d, a.out, a.docs):
        print(f"wrote {path}")
    failed = [p for p in d["points"] if "error" in p]
    if failed:
        print(f"{len(failed)} points failed, e.g. {failed[0]['error']}", file=sys.stderr)
        return 1
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m keso_asmc.tuner", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name, fn in (("tune", cmd_tune), ("family", cmd_family)):
        p = sub.add_parser(name, help=fn.__doc__.splitlines()[0] if fn.__doc__ else "search the tuning")
        _common(p)
        p.add_argument("--param", action="append", default=[], metavar="NAME=LOW:HIGH[:log]",
                       help="a controller parameter to tune (repeat; replaces nothing, adds to the study's)")
        p.add_argument("--trials", type=int)
        p.add_argument("--seed", type=int)
        p.add_argument("--sampler", choices=["tpe", "cmaes", "random"])
        p.add_argument("--batch", type=int, help="trials asked at a time (default: the worker threads)")
        p.add_argument("--samples", type=int, help="plant variations per candidate (robust mode)")
        p.add_argument("--storage", help="optuna storage URL (default: sqlite in --out)")
        p.add_argument("--study-name", default="keso-asmc")
        p.add_argument("--out", default="out/tuner")
        if name == "family":
            p.add_argument("-n", type=int, help="held-out family members for the comparison")
            p.add_argument("--record", action="store_true",
                           help="store the verdict in docs/src/guide/tuner-family.json and render the guide's table "
                                "(--designs: docs/src/design-family.json and the experiments page's table; with "
                                "--identify docs/src/guide/identify-family.json and the tuning-tool page's)")
            p.add_argument("--render", action="store_true", help="write the guide's table from the JSON")
            p.add_argument("--check", action="store_true", help="fail if the guide's table is not what the JSON renders to")
            p.add_argument("--threshold", type=float, default=0.25)
            p.add_argument("--designs", metavar="FILE",
                           help="a designs file (python/keso_asmc/tuner/examples/designs.toml): run every member "
                                "with the old and the new defaults and report the criteria on the held-out ones")
            p.add_argument("--members", help="--designs: only these members (comma-separated names)")
            p.add_argument("--identify", action="store_true",
                           help="--designs: identify each member's plant (tuner identify) and compare the loop "
                                "with the identified parameters against the loop with the true nominal ones")
            p.add_argument("--quick", action="store_true",
                           help="--designs: the two spring members and half-length runs (a smoke test)")
            p.add_argument("--cycles", type=float, help="--designs: run lengths as a multiple of the criteria's")
            p.add_argument("--old", action="append", metavar="NAME=VALUE",
                           help="--designs: a controller start value added to the old defaults (repeatable)")
            p.add_argument("--new", action="append", metavar="NAME=VALUE",
                           help="--designs: a controller start value added to the new defaults (repeatable)")
        p.set_defaults(fn=fn)
    p = sub.add_parser("montecarlo", help="N runs of one tuning over the plant variations")
    _common(p)
    p.add_argument("--params", help="JSON of controller start values (tune's best.json); default: the loop's")
    p.add_argument("-n", type=int, help="runs (default: the variation file's samples)")
    p.add_argument("--out", default="out/tuner-mc")
    p.set_defaults(fn=cmd_montecarlo)
    p = sub.add_parser("report", help="the report, .ssv and JSON of a stored study")
    _common(p)
    p.add_argument("--storage")
    p.add_argument("--study-name", default="keso-asmc")
    p.add_argument("--out", default="out/tuner")
    p.set_defaults(fn=cmd_report)
    p = sub.add_parser("bench", help="evaluations per minute: fmpy against the native engine")
    _common(p)
    p.add_argument("--evals", type=int, default=5, help="evaluations per engine (and per worker on dask)")
    p.add_argument("--record", action="store_true",
                   help="store the rows in docs/src/guide/tuner-bench.json under --label and render the guide's table")
    p.add_argument("--label", help="--record: the loop's label in the table")
    p.add_argument("--render", action="store_true", help="write the guide's table from the JSON (no measuring)")
    p.add_argument("--check", action="store_true", help="fail if the guide's table is not what the JSON renders to")
    p.set_defaults(fn=cmd_bench)
    p = sub.add_parser("map", help="the tuning map: Q/R x lambda against error and command activity")
    _common(p)
    p.add_argument("--qr", help="comma-separated Q/R values (default: 1.72e5 ... 1.72e10 by decades)")
    p.add_argument("--lambdas", help="comma-separated lambda values [1/s] (default: 10, 20, 40, 80, 160)")
    p.add_argument("--out", default="out/tuner-map")
    p.add_argument("--docs", action="store_true", help="also write the tuning guide's map (JSON, figure, block)")
    p.add_argument("--check", action="store_true", help="only check the guide's block against its JSON")
    p.add_argument("--render", action="store_true", help="only rewrite the guide's block from its JSON")
    p.set_defaults(fn=cmd_map)
    from .. import identify

    p = sub.add_parser("identify", help="fit the nominal model (4) to the plant and write the parameter set "
                                        "(python -m keso_asmc.identify)")
    identify.add_arguments(p)
    p.set_defaults(fn=identify.run_arguments)
    a = ap.parse_args(argv)
    from .loop import LoopError
    from .study import StudyError

    try:
        with RunDir(keep=getattr(a, "keep_temp", False)):
            rc = a.fn(a)
    except (StudyError, LoopError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return rc or 0


if __name__ == "__main__":
    sys.exit(main())
