"""The generated blocks of the docs pages that the scripts here write (bench.py, mutants.py,
walltimes.py): the text between a BEGIN and an END marker, replaced by what a renderer gives."""
from __future__ import annotations


def with_block(page: str, start: str, end: str, body: str, where) -> str:
    """`page` with the text between the markers `start` and `end` replaced by a newline and
    `body` (which ends with the newline before `end`); exits naming `where` if a marker is
    missing."""
    if start not in page or end not in page:
        raise SystemExit(f"{where}: the markers of a generated block are missing ({start} ... {end})")
    a = page.index(start) + len(start)
    b = page.index(end)
    return page[:a] + "\n" + body + page[b:]
