"""Command line: python -m eha_experiments <experiment> [--out DIR] [--jobs N] [--check]
                  [--plant NAME=VALUE ...]
              python -m eha_experiments fingerprint [--write | --check]"""
from __future__ import annotations

import argparse
import sys
import time

from . import readme
from .cosim import MissingFmu, run_all
from .experiments import specs_for, summarize
from .fmus import ROOT


def rel(path) -> str:
    """`path` relative to the repository root, for messages."""
    return str(path.relative_to(ROOT))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m eha_experiments", description=__doc__)
    parser.add_argument("experiment", choices=["observers", "switching", "closed-loop", "all", "readme",
                                               "fingerprint"],
                        help="IV.B observers, IV.C switching gain, IV.D closed loop, all three, "
                             "the measured tables of docs/src/experiments.md (runs all three), or the "
                             "bit-exact fingerprints of every output (golden/fingerprints.json)")
    parser.add_argument("--out", default=str(ROOT / "out"), help="report directory (default: out/)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    parser.add_argument("--check", action="store_true",
                        help="readme: fail if the tables in docs/src/experiments.md are stale; "
                        "fingerprint: fail if an output differs from golden/fingerprints.json (the default)")
    parser.add_argument("--write", action="store_true", help="fingerprint: (re)write golden/fingerprints.json")
    parser.add_argument("--no-report", action="store_true", help="print the tables only")
    parser.add_argument("--plant", action="append", default=[], metavar="NAME=VALUE",
                        help="an EhaPlant parameter for every run, e.g. --plant integrator=RK4 "
                        "--plant maxStep=5e-6 (the runs' own plant parameters win; not with "
                        "readme or fingerprint)")
    args = parser.parse_args(argv)
    overrides = {}
    for item in args.plant:
        name, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--plant {item}: NAME=VALUE")
        try:
            overrides[name] = float(value)
        except ValueError:
            overrides[name] = value  # an enumeration item or a boolean name
    if overrides and args.experiment in ("readme", "fingerprint"):
        parser.error("--plant changes the runs: not with readme or fingerprint")
    if args.experiment == "fingerprint":
        if args.write and args.check:
            parser.error("fingerprint: --write or --check, not both")
        from . import fingerprint

        return fingerprint.main(write=args.write, jobs=args.jobs)

    t0 = time.perf_counter()
    which = "all" if args.experiment == "readme" else args.experiment
    specs = specs_for(which)
    if overrides:
        import dataclasses

        specs = [dataclasses.replace(s, plant={**overrides, **s.plant}) for s in specs]
    print(f"{which}: {len(specs)} co-simulation runs", flush=True)
    try:
        results = run_all(specs, jobs=args.jobs, progress=lambda line: print(line, flush=True))
    except MissingFmu as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = summarize(results)
    from . import tables

    print()
    print(tables.all_tables(summary))

    if args.experiment == "readme":
        if args.check:
            if readme.current() != readme.section(summary):
                print(f"{rel(readme.PAGE)}: the generated tables are stale; run "
                      "`python -m eha_experiments readme`", file=sys.stderr)
                return 1
            print(f"{rel(readme.PAGE)}: generated tables are up to date")
        else:
            changed = readme.update(summary)
            print(f"{rel(readme.PAGE)}: generated tables {'rewritten' if changed else 'already up to date'}")
    elif not args.no_report:
        import pathlib

        from . import plots, report

        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        figures = {}
        if "observers" in summary:
            figures.update(plots.observer_figures(results, out))
        if "switching" in summary:
            figures.update(plots.switching_figures(results, out))
        if "closed-loop" in summary:
            figures.update(plots.closed_loop_figures(results, out))
        path = report.write(summary, figures, out)
        print(f"report: {path.resolve()} ({len(figures)} figures)")
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
