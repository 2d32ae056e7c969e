"""Numbers on the docs pages that a script in docs/tools computes: generated blocks and
generated phrases, rewritten by the script's `--docs` and compared by its `--check`.

A *block* is the text between `<!-- BEGIN name (generated: COMMAND --docs; check: COMMAND
--check) -->` and `<!-- END name -->` (a table, a paragraph), as in the other generated
blocks of the book (docs/src/developer/docs.md). A *phrase* is a sentence of hand-written
prose with its numbers left open: a template such as "max |x − x_ref| {} mm matched", found
on the page with any whitespace (a line break included) where the template has a space and
a value where it has `{}` (a number, a percentage, a pole pair: `VALUE`). `--check` fails when a block or a phrase on the page
differs from what the script computes now, or when a phrase is no longer on the page (the
prose was edited: the template in the script must follow); `--docs` rewrites them in place.
python/tests/test_docs_numbers.py runs every script's `--check`.
"""
import dataclasses
import math
import pathlib
import re
import sys

from .. import ROOT

DOCS = ROOT / "docs" / "src"


@dataclasses.dataclass
class Block:
    page: str  # relative to docs/src, or README.md relative to the repository
    name: str
    text: str


@dataclasses.dataclass
class Phrase:
    page: str
    template: str  # literal text with {} where a computed value goes
    values: tuple  # the computed values: strings formatted as the page shows them, or floats
    # (compared with the page's number by value, for parameter values written as 5.1e5 or 6600)


def path(page: str) -> pathlib.Path:
    return ROOT / page if page == "README.md" else DOCS / page


def markers(name: str, command: str) -> tuple:
    return (f"<!-- BEGIN {name} (generated: {command} --docs; check: {command} --check) -->",
            f"<!-- END {name} -->")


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


def apply(items, command: str, write: bool) -> list:
    """The differences between the pages and `items` (one line each); with write, fixes them."""
    problems = []
    pages = {}
    for it in items:
        pages.setdefault(it.page, path(it.page).read_text())
    for it in items:
        text = pages[it.page]
        if isinstance(it, Block):
            begin, end = markers(it.name, command)
            if begin not in text or end not in text:
                problems.append(f"{it.page}: the markers of block `{it.name}` are missing ({begin})")
                continue
            head, rest = text.split(begin, 1)
            old, tail = rest.split(end, 1)
            if old.strip("\n") != it.text:
                problems.append(f"{it.page}: block `{it.name}` differs from what the code computes "
                                f"now:\n--- page\n{old.strip()}\n--- computed\n{it.text}")
                pages[it.page] = head + begin + "\n" + it.text + "\n" + end + tail
        else:
            rx = _regex(it.template)
            found = list(rx.finditer(text))
            if not found:
                problems.append(f"{it.page}: phrase not found (edit the template in the script "
                                f"if the prose changed): {_render_phrase(it)!r}")
                continue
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
            pages[it.page] = "".join(new)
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
        problems = apply(items, command, write="--docs" in argv)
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
