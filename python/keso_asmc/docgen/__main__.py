"""Command line: the docs' numbers that the main job measures, rendered into the pages.

    python -m keso_asmc.docgen experiments  [--docs | --check] [--jobs N]  # the measured tables of docs/src/experiments.md (runs `all`)
    python -m keso_asmc.docgen page-numbers [--docs | --check]             # its numbers outside the tables

`--docs` rewrites the blocks and phrases of the pages, `--check` fails when a page differs from
what the code computes now, neither prints them. The other generated text has its command
beside its data: docs/tools/*.py, scripts/bench.py, scripts/mutants.py, scripts/walltimes.py,
`python -m keso_asmc.paper asmc-grid`, `python -m keso_asmc.tuner bench / family / map`; all of
them write through keso_asmc.docgen.blocks.
"""
from __future__ import annotations

import argparse
import sys

from . import blocks


def experiments(argv, jobs=None) -> int:
    from ..cosim import MissingFmu, run_all
    from ..paper import experimentspage, scenarios, tables
    from ..paper.experiments import specs_for, summarize

    specs = scenarios.apply(specs_for("all"), scenarios.DEFAULT, {})
    print(f"all, plant scenario {scenarios.DEFAULT}: {len(specs)} co-simulation runs", flush=True)
    try:
        results = run_all(specs, jobs=jobs, progress=lambda line: print(line, flush=True))
    except MissingFmu as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = summarize(results)
    print()
    print(tables.all_tables(summary))
    return blocks.main([experimentspage.block(summary)], experimentspage.COMMAND, argv)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m keso_asmc.docgen", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=["experiments", "page-numbers"])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--docs", action="store_true", help="rewrite the pages")
    mode.add_argument("--check", action="store_true", help="fail if a page differs")
    parser.add_argument("--jobs", type=int, default=None, help="experiments: worker processes (default: up to 2)")
    args = parser.parse_args(argv)
    flags = [f for f, on in (("--docs", args.docs), ("--check", args.check)) if on]
    if args.what == "experiments":
        return experiments(flags, jobs=args.jobs)
    from ..paper import pagenumbers

    return pagenumbers.main(flags)


if __name__ == "__main__":
    sys.exit(main())
