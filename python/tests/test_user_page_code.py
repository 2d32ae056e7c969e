"""Every code block of a user page runs: the README and the docs book outside developer/.

A page's fenced block is, by its language:
- `python`: run as a script from the repository root (mdBook's `{{#include FILE:ANCHOR}}`
  expanded); it must exit 0 and print no warning, as a user who copies it would see it, and
  print what the prose before it quotes (`prints `...``);
- `rust`: compiled and run by `cargo test --doc -p page-examples` (crates/page-examples includes
  the page); this test checks that every page with a Rust block is included there;
- `sh`: each line run from the repository root (`python` is this venv's), the stand-in names
  `your_plant.fmu` / `your_plant-fmi2.fmu` replaced by dist/EhaPlant.fmu / EhaPlant-fmi2.fmu;
- `toml`: a variation file, loaded by the tuner against the example study and drawn from;
- `text`: formulas and command synopses in monospace, nothing to run.

A block preceded by `<!-- skip: REASON -->` is not run (it builds, takes minutes, or needs a
tool that is not here); the reason must be stated. A block inside a generated block
(`<!-- BEGIN ... -->`) is the record of a measured run, checked by its generator's --check.
"""
import dataclasses
import os
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs" / "src"
DIST = ROOT / "dist"
PAGES = [ROOT / "README.md"] + sorted(p for p in DOCS.rglob("*.md") if "developer" not in p.relative_to(DOCS).parts)
LANGUAGES = {"python", "rust", "sh", "toml", "text", "lua"}
FENCE = re.compile(r"^( *)```(\w*)\s*$")
SKIP = re.compile(r"<!--\s*skip:(.*?)-->\s*\Z", re.S)
STAND_INS = {"your_plant-fmi2.fmu": "dist/EhaPlant-fmi2.fmu", "your_plant.fmu": "dist/EhaPlant.fmu"}
WARNING = re.compile(r"warning", re.I)


@dataclasses.dataclass
class CodeBlock:
    page: pathlib.Path
    line: int  # of the opening fence, 1-based
    language: str
    code: str
    skip: str | None  # the stated reason, if marked
    generated: bool  # inside a generated block
    prints: str | None  # what the prose before the block says it prints ("prints `...`")

    @property
    def id(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}:{self.language}"


def code_blocks(page: pathlib.Path) -> list[CodeBlock]:
    lines = page.read_text().split("\n")
    out, i, generated, since = [], 0, False, []
    while i < len(lines):
        line = lines[i]
        if line.startswith("<!-- BEGIN "):
            generated = True
        elif line.startswith("<!-- END "):
            generated = False
        m = FENCE.match(line)
        if not m:
            since.append(line)
            i += 1
            continue
        indent, language, start = len(m.group(1)), m.group(2), i
        body = []
        i += 1
        while not lines[i].startswith(" " * indent + "```"):
            body.append(lines[i][indent:])
            i += 1
        prose = "\n".join(since).rstrip()
        before = SKIP.search(prose)
        prints = re.findall(r"prints\s+`([^`]+)`", prose)
        out.append(CodeBlock(page, start + 1, language, "\n".join(body) + "\n",
                             before.group(1).strip() if before else None, generated,
                             re.sub(r"\s+", " ", prints[-1]) if prints else None))
        since = []
        i += 1
    return out


BLOCKS = [b for p in PAGES for b in code_blocks(p)]
needs_dist = pytest.mark.skipif(not (DIST / "KesoAsmcLoop.ssp").exists(),
                                reason="dist/ lacks the FMUs: cargo run --release -p xtask -- fmu")


def expand_includes(code: str, page: pathlib.Path) -> str:
    def include(m):
        path, _, anchor = m.group(1).partition(":")
        text = (page.parent / path).read_text()
        if not anchor:
            return text
        inside = re.search(rf"ANCHOR: {re.escape(anchor)}\n(.*?)\n[^\n]*ANCHOR_END: {re.escape(anchor)}", text, re.S)
        assert inside, f"{page}: {path} has no anchor {anchor}"
        return inside.group(1)
    return re.sub(r"\{\{#include ([^}]+)\}\}", include, code)


def run(args, **kw):
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONWARNINGS="default")
    return subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600, **kw)


def test_every_user_page_block_has_a_known_language_and_skips_say_why():
    assert len(BLOCKS) >= 15, [b.id for b in BLOCKS]
    for b in BLOCKS:
        assert b.language in LANGUAGES, f"{b.id}: a block without a language the test knows"
        if b.skip is not None:
            assert len(b.skip) > 20, f"{b.id}: the skip marker states no reason"


def test_the_rust_blocks_are_doc_tests_of_page_examples():
    harness = (ROOT / "crates" / "page-examples" / "src" / "lib.rs").read_text()
    included = {(ROOT / "crates" / "page-examples" / "src" / p).resolve()
                for p in re.findall(r'include_str!\("([^"]+)"\)', harness)}
    for b in BLOCKS:
        if b.language == "rust":
            assert b.page.resolve() in included, f"{b.id}: add the page to crates/page-examples/src/lib.rs"


RUNNABLE = [b for b in BLOCKS if b.language in ("python", "sh", "toml") and b.skip is None and not b.generated]


@needs_dist
@pytest.mark.parametrize("block", RUNNABLE, ids=[b.id for b in RUNNABLE])
def test_the_block_runs(block, tmp_path):
    if block.language == "python":
        code = expand_includes(block.code, block.page)
        r = run([sys.executable, "-c", code])
        assert r.returncode == 0, f"{block.id}:\n{r.stdout}\n{r.stderr}"
        if block.prints:
            assert block.prints in r.stdout, f"{block.id}: the page says it prints {block.prints!r}, it printed {r.stdout!r}"
        noisy = [line for line in (r.stdout + r.stderr).splitlines() if WARNING.search(line)]
        assert not noisy, f"{block.id} prints warnings: {noisy}"
    elif block.language == "sh":
        commands = [c for c in block.code.replace("\\\n", " ").splitlines() if c.split("#")[0].strip()]
        for command in commands:
            words = shlex.split(command, comments=True)
            words = [STAND_INS.get(w, w) for w in words]
            words = [str(tmp_path / pathlib.Path(w).name) if w.startswith("out/my_") else w for w in words]
            if words[0] in ("python", "python3"):
                words[0] = sys.executable
            r = run(words)
            assert r.returncode == 0, f"{block.id}: {command}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    else:
        from keso_asmc.tuner.study import load_study, load_variations

        path = tmp_path / "variations.toml"
        path.write_text(block.code)
        study = load_study(str(ROOT / "python" / "keso_asmc" / "tuner" / "examples" / "keso_loop.toml"),
                           {"ssp": str(DIST / "KesoAsmcLoop.ssp")})
        drawn = load_variations(str(path), study).draw(study, 3)
        assert len(drawn) == 3 and all(plant for _, plant in drawn), drawn
