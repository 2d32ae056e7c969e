"""The README's section of measured tables, generated from a run of every experiment.

`python -m eha_experiments readme` rewrites it; `--check` (and the tests) fail when it differs
from what the code measures now."""
from __future__ import annotations

import pathlib

from . import tables
from .fmus import ROOT

README = ROOT / "README.md"
BEGIN = "<!-- BEGIN paper experiments (generated: python -m eha_experiments readme) -->"
END = "<!-- END paper experiments -->"


def section(summary) -> str:
    return f"{BEGIN}\n{tables.all_tables(summary)}{END}"


def current(path: pathlib.Path = README) -> str | None:
    text = path.read_text()
    if BEGIN not in text or END not in text:
        return None
    start = text.index(BEGIN)
    return text[start : text.index(END, start) + len(END)]


def update(summary, path: pathlib.Path = README) -> bool:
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
