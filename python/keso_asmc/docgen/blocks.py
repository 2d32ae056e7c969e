"""The generated text of the repository's pages, one type and one writer for all of it.

A *block* is the text between the line `<!-- BEGIN name (generated: COMMAND; check: COMMAND) -->`
and the line `<!-- END name -->` (a table, a paragraph): `Block.text` is what lies between the
newline after BEGIN and the newline before END, and `replace` is the one function that writes
it. The experiments, the tuner, the benchmarks, the mutation report, the wall times and the
scripts of docs/tools write their blocks with it (xtask's tables.rs writes the FMU pages'
variable tables in the same marker format).

A *phrase* is a sentence of hand-written prose with its numbers left open: a template such as
"max |x − x_ref| {} mm matched", found on the page with any whitespace (a line break included)
where the template has a space and a value where it has `{}` (a number, a percentage, a pole
pair: `VALUE`).

`apply` compares (`--check`) or rewrites (`--docs`) blocks and phrases of the pages: it reports a
block that differs from what its renderer gives now, missing markers, and a phrase that is no
longer on the page (the prose was edited: the template in the script must follow).
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import re
import sys

from .. import ROOT

DOCS = ROOT / "docs" / "src"


class MissingMarkers(SystemExit):
    """A page lacks the BEGIN or END marker of a block (the exit message names both)."""


@dataclasses.dataclass(frozen=True)
class Block:
    """One generated block of a page."""

    page: str | pathlib.Path  # relative to docs/src, README.md, or a path (see `path`)
    name: str
    text: str  # the lines between the markers, without the newline after BEGIN and before END
    generated: str  # the command that writes it, as the BEGIN marker names it
    check: str | None = None  # the command that checks it, if the marker names one

    @classmethod
    def of_script(cls, page, name: str, text: str, command: str) -> "Block":
        """A block of a script with `--docs` (writes) and `--check` (compares)."""
        return cls(page, name, text, f"{command} --docs", f"{command} --check")

    @property
    def begin(self) -> str:
        check = f"; check: {self.check}" if self.check else ""
        return f"<!-- BEGIN {self.name} (generated: {self.generated}{check}) -->"

    @property
    def end(self) -> str:
        return f"<!-- END {self.name} -->"


@dataclasses.dataclass(frozen=True)
class Phrase:
    page: str | pathlib.Path
    template: str  # literal text with {} where a computed value goes
    values: tuple  # the computed values: strings formatted as the page shows them, or floats
    # (compared with the page's number by value, for parameter values written as 5.1e5 or 6600)


def path(page) -> pathlib.Path:
    """A page: a pathlib.Path as it is, "README.md" at the repository root, else under docs/src."""
    if isinstance(page, pathlib.Path):
        return page
    return ROOT / page if page == "README.md" else DOCS / page


def current(text: str, block: Block) -> str | None:
    """The text between the block's markers on the page `text`, None without both markers."""
    if block.begin not in text:
        return None
    rest = text.split(block.begin, 1)[1]
    if block.end not in rest:
        return None
    return rest.split(block.end, 1)[0].removeprefix("\n").removesuffix("\n")


def replace(text: str, block: Block, where=None) -> str:
    """The page `text` with the lines between the block's markers replaced by `block.text`;
    exits naming `where` (default: the block's page) if a marker is missing."""
    if current(text, block) is None:
        raise MissingMarkers(f"{where or block.page}: the markers of a generated block are missing "
                             f"({block.begin} ... {block.end})")
    head, rest = text.split(block.begin, 1)
    return head + block.begin + "\n" + block.text + "\n" + block.end + rest.split(block.end, 1)[1]


def render(text: str, blocks, where=None) -> str:
    """The page `text` with every block of `blocks` written (see `replace`)."""
    for block in blocks:
        text = replace(text, block, where)
    return text


# What a {} matches: one token without spaces (a number, 1.1e+03, −2.9775), optionally followed
# by " %" or by " ± token" (a complex pole pair).
VALUE = r"([^\s|]+?(?: %| ± [^\s|]+?)?)"


def _regex(template: str) -> re.Pattern:
    parts = [re.escape(p).replace(r"\ ", r"\s+") for p in template.replace("\n", " ").split("{}")]
    return re.compile(VALUE.join(parts))


def _show(v) -> str:
    return v if isinstance(v, str) else f"{v:g}"


def _same(page: str, v) -> bool:
    if isinstance(v, str):
        return page == v
    try:
        return math.isclose(float(page.replace("−", "-")), v, rel_tol=1e-9, abs_tol=1e-300)
    except ValueError:
        return False


def _render_phrase(ph: Phrase) -> str:
    return ph.template.format(*(_show(v) for v in ph.values))


def _phrase(text: str, it: Phrase, problems: list) -> str:
    found = list(_regex(it.template).finditer(text))
    if not found:
        problems.append(f"{it.page}: phrase not found (edit the template in the script "
                        f"if the prose changed): {_render_phrase(it)!r}")
        return text
    new = []
    pos = 0
    for m in found:
        out, cur = [], m.start()
        for g, v in enumerate(it.values, start=1):
            out.append(text[cur:m.start(g)])
            out.append(m.group(g) if _same(m.group(g), v) else _show(v))
            cur = m.end(g)
        out.append(text[cur:m.end()])
        piece = "".join(out)
        if piece != m.group(0):
            problems.append(f"{it.page}: {m.group(0)!r} should read {piece!r}")
        new.append(text[pos:m.start()] + piece)
        pos = m.end()
    new.append(text[pos:])
    return "".join(new)


def apply(items, write: bool) -> list:
    """The differences between the pages and `items` (blocks and phrases; one line each); with
    write, fixes them."""
    problems = []
    pages = {}
    for it in items:
        pages.setdefault(it.page, path(it.page).read_text())
    for it in items:
        text = pages[it.page]
        if isinstance(it, Block):
            old = current(text, it)
            if old is None:
                problems.append(f"{it.page}: the markers of block `{it.name}` are missing ({it.begin})")
                continue
            new = replace(text, it)
            if new != text:
                problems.append(f"{it.page}: block `{it.name}` differs from what the code computes "
                                f"now:\n--- page\n{old.strip()}\n--- computed\n{it.text}")
                pages[it.page] = new
        else:
            pages[it.page] = _phrase(text, it, problems)
    if write:
        for page, text in pages.items():
            if path(page).read_text() != text:
                path(page).write_text(text)
                print(f"wrote {page}")
    return problems


def main(items, command: str, argv=None) -> int:
    """`--check`: exit 1 when a page differs; `--docs`: rewrite the pages; else print."""
    argv = sys.argv[1:] if argv is None else argv
    if "--check" in argv or "--docs" in argv:
        problems = apply(items, write="--docs" in argv)
        if "--check" in argv:
            for p in problems:
                print(p)
            if problems:
                print(f"{len(problems)} difference(s); `{command} --docs` rewrites them")
                return 1
            print(f"the pages show what `{command}` computes ({len(items)} blocks and phrases)")
        return 0
    for it in items:
        print(f"[{it.page}] " + (f"block {it.name}:\n{it.text}\n" if isinstance(it, Block)
                                 else _render_phrase(it)))
    return 0
