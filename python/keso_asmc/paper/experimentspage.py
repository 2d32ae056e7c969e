"""The measured tables of the docs book's experiments page (docs/src/experiments.md, the block
`paper experiments`), from a run of every experiment.

`python -m keso_asmc.docgen experiments --docs` rewrites them there; `--check` (and
python/tests/test_paper_findings.py) fail when they differ from what the code measures now."""
from __future__ import annotations

from ..docgen import Block
from . import scorecard, tables
from .scenarios import DEFAULT

PAGE = "experiments.md"
COMMAND = "python -m keso_asmc.docgen experiments"


def block(summary) -> Block:
    from .report import targets_table

    card = scorecard.table({DEFAULT: summary})
    text = (f"### Scorecard of the paper's findings (plant scenario {DEFAULT})\n{card}\n\n"
            f"### The calibration's targets (plant scenario {DEFAULT})\n{targets_table(summary)}\n\n"
            f"{tables.all_tables(summary)}")
    return Block.of_script(PAGE, "paper experiments", text.removesuffix("\n"), COMMAND)
