"""Command line: python -m keso_asmc.paper <experiment> [--out DIR] [--jobs N]
                  [--plant NAME=VALUE ...] [--scenario NAME ...]
              python -m keso_asmc.paper fingerprint [--write | --check]

The docs' tables and numbers that these runs measure are rendered by
`python -m keso_asmc.docgen experiments | page-numbers`."""
from __future__ import annotations

import argparse
import sys
import time

from ..cosim import MissingFmu, run_all
from . import scenarios as plant_scenarios
from .experiments import specs_for, summarize
from ..fmus import ROOT


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m keso_asmc.paper", description=__doc__)
    parser.add_argument("experiment", choices=["observers", "switching", "closed-loop", "startup", "all",
                                               "scenarios", "pid-tune", "fingerprint",
                                               "calibrate", "asmc-grid"],
                        help="IV.B observers, IV.C switching gain, IV.D closed loop, IV.D.2 from a start "
                             "offset, all four, all four on every plant scenario (side by side), the PID "
                             "tuned per scenario (Ziegler-Nichols ultimate gain + refinement on IAE), "
                             "the bit-exact fingerprints of every output (golden/fingerprints.json), the plant "
                             "calibration to the paper's numbers (python/keso_asmc/paper/calibration/), or ASMC against "
                             "fixed k_s = 500 over a grid of lambda and w_s (known state, plain-Rust loop)")
    parser.add_argument("--out", default=str(ROOT / "out"), help="report directory (default: out/)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    parser.add_argument("--check", action="store_true",
                        help="fingerprint: fail if an output differs from golden/fingerprints.json (the default); "
                        "asmc-grid: fail if the grids of docs/src/experiments.md are stale")
    parser.add_argument("--docs", action="store_true",
                        help="asmc-grid: write the grids into docs/src/experiments.md")
    parser.add_argument("--write", action="store_true", help="fingerprint: (re)write golden/fingerprints.json")
    parser.add_argument("--evaluations", type=int, default=900, help="calibrate: number of plant evaluations")
    parser.add_argument("--seed", type=int, default=1, help="calibrate: seed of the CMA-ES search")
    parser.add_argument("--no-report", action="store_true", help="print the tables only")
    parser.add_argument("--plant", action="append", default=[], metavar="NAME=VALUE",
                        help="an EhaPlant parameter for every run, e.g. --plant integrator=RK4 "
                        "--plant maxStep=5e-6 (the runs' own plant parameters win; not with "
                        "fingerprint)")
    parser.add_argument("--scenario", action="append", default=None, metavar="NAME",
                        choices=list(plant_scenarios.SCENARIOS) + ["all"],
                        help="plant scenario(s) to run, each applied to every run (default: "
                        f"{plant_scenarios.DEFAULT}; `all`: every one; the experiment `scenarios` "
                        f"is `all --scenario all`): {', '.join(plant_scenarios.SCENARIOS)}")
    args = parser.parse_args(argv)
    if args.experiment == "scenarios" or (args.scenario and "all" in args.scenario):
        names = list(plant_scenarios.SCENARIOS)
    else:
        names = list(dict.fromkeys(args.scenario or [plant_scenarios.DEFAULT]))
    if names != [plant_scenarios.DEFAULT] and args.experiment == "fingerprint":
        parser.error("--scenario changes the runs: not with fingerprint")
    overrides = {}
    for item in args.plant:
        name, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--plant {item}: NAME=VALUE")
        try:
            overrides[name] = float(value)
        except ValueError:
            overrides[name] = value  # an enumeration item or a boolean name
    if overrides and args.experiment == "fingerprint":
        parser.error("--plant changes the runs: not with fingerprint")
    if args.experiment == "calibrate":
        from . import calibrate

        return calibrate.main(evaluations=args.evaluations, seed=args.seed)
    if args.experiment == "asmc-grid":
        from . import asmcgrid

        return asmcgrid.main(scenario=names[0], overrides=overrides, docs=args.docs, check=args.check)
    if args.experiment == "fingerprint":
        if args.write and args.check:
            parser.error("fingerprint: --write or --check, not both")
        from . import fingerprint

        return fingerprint.main(write=args.write, jobs=args.jobs)

    t0 = time.perf_counter()
    if args.experiment == "pid-tune":
        import pathlib

        from . import pidtune

        tuned = {}
        for name in names:
            print(f"pid-tune, plant scenario {name}:", flush=True)
            plant = {**plant_scenarios.parameters(name), **overrides}
            try:
                tuned[name] = pidtune.tune(plant, jobs=args.jobs, log=lambda line: print(line, flush=True))
            except MissingFmu as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
        text = pidtune.table(tuned)
        print()
        print(text)
        if not args.no_report:
            out = pathlib.Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            path = out / "pid_tune.md"
            path.write_text("# The PID of IV.D.2 tuned per plant scenario (keso_asmc/paper/pidtune.py)\n\n"
                            + (pidtune.__doc__ or "") + "\n" + text + "\n")
            print(f"report: {path.resolve()}")
        print(f"done in {time.perf_counter() - t0:.1f} s")
        return 0
    which = "all" if args.experiment == "scenarios" else args.experiment
    from . import tables

    runs, summaries = {}, {}
    for name in names:
        specs = plant_scenarios.apply(specs_for(which), name, overrides)
        print(f"{which}, plant scenario {name}: {len(specs)} co-simulation runs", flush=True)
        try:
            runs[name] = run_all(specs, jobs=args.jobs, progress=lambda line: print(line, flush=True))
        except MissingFmu as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        summaries[name] = summarize(runs[name])
        print()
        print(tables.all_tables(summaries[name]))

    if not args.no_report:
        import pathlib

        from . import plots, report

        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        figures = {}
        for name in names:
            # One scenario: the figures beside the report; several: one folder per scenario.
            sub = out if len(names) == 1 else out / name
            sub.mkdir(parents=True, exist_ok=True)
            prefix = "" if len(names) == 1 else f"{name}/"
            figures[name] = {k: prefix + v for k, v in plots.all_figures(runs[name], summaries[name], sub).items()}
        path = report.write_scenarios(summaries, figures, out)
        print(f"report: {path.resolve()} ({sum(map(len, figures.values()))} figures)")
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
