"""The measured tables of the docs book's experiments page (docs/src/experiments.md), generated
from a run of every experiment.

`python -m keso_asmc.paper readme` rewrites them there (the command kept its name from when the
tables were in README.md, and so did the markers); `--check` (and the tests) fail when they
differ from what the code measures now."""
from __future__ import annotations

import pathlib

from . import scorecard, tables
from .scenarios import DEFAULT
from ..fmus import ROOT

PAGE = ROOT / "docs" / "src" / "experiments.md"
BEGIN = "<!-- BEGIN paper experiments (generated: python -m keso_asmc.paper readme) -->"
END = "<!-- END paper experiments -->"


def section(summary) -> str:
    from .report import targets_table

    card = scorecard.table({DEFAULT: summary})
    return (f"{BEGIN}\n### Scorecard of the paper's findings (plant scenario {DEFAULT})\n{card}\n\n"
            f"### Issue 13's targets (plant scenario {DEFAULT})\n{targets_table(summary)}\n\n"
            f"{tables.all_tables(summary)}{END}")


def current(path: pathlib.Path = PAGE) -> str | None:
    text = path.read_text()
    if BEGIN not in text or END not in text:
        return None
    start = text.index(BEGIN)
    return text[start : text.index(END, start) + len(END)]


def update(summary, path: pathlib.Path = PAGE) -> bool:
    """Rewrites the section in place; returns whether it changed."""
    text = path.read_text()
    old = current(path)
    new = section(summary)
    if old is None:
        raise SystemExit(f"{path}: markers `{BEGIN}` ... `{END}` not found")
    if old == new:
        return False
    path.write_text(text.replace(old, new))
    return True
