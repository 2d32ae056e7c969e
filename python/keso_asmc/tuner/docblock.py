"""The generated blocks of the docs pages that the tuner writes (the benchmark, the family study,
the tuning map): the text between a BEGIN and an END marker, replaced by a renderer's text."""
from __future__ import annotations


def with_block(page: str, begin: str, end: str, body: str, where) -> str:
    """`page` with the text between the markers `begin` and `end` replaced by `body` on lines of
    its own; exits naming `where` if a marker is missing."""
    if begin not in page or end not in page:
        raise SystemExit(f"{where}: the markers of a generated block are missing ({begin} ... {end})")
    head, rest = page.split(begin, 1)
    return head + begin + "\n" + body + "\n" + end + rest.split(end, 1)[1]
