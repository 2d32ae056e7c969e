"""Every code block of a user page runs: the README and the docs book outside developer/.

A page's fenced block is, by its language:
- `python`: run as a script from the repository root (mdBook's `{{#include FILE:ANCHOR}}`
  expanded); it must exit 0 and print no warning, as a user who copies it would see it, and
  print what the prose before it quotes (`prints `...``);
- `rust`: compiled and run by `cargo test --doc -p page-examples` (crates/page-examples includes
  the page); this test checks that every page with a Rust block is included there;
- `sh`: each line run from the repository root (`python` is this venv's), the stand-in names
  `your_plant.fmu` / `your_plant-fmi2.fmu` replaced by dist/EhaPlant.fmu / EhaPlant-fmi2.fmu,
  and `my_plant.fmu`, the pages' plant with its own names (`rod_position`, `pump_command`, ...),
  by the foreign test plant that has exactly those names (python/tests/foreign); the files the
  pages pass from one command to the next (`identified.ssv`) live in one directory for the
  session, a block that reads one before the page that writes it ran gets it written first, and
  `--trials N` is capped at 4 (the command, not the study, is under test) and a tuner command
  without `--out` writes into the block's own temporary directory;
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
LANGUAGES = {"python", "rust", "sh", "toml", "text", "lua", "c"}
FENCE = re.compile(r"^( *)```(\w*)\s*$")
SKIP = re.compile(r"<!--\s*skip:(.*?)-->\s*\Z", re.S)
STAND_INS = {"your_plant-fmi2.fmu": "dist/EhaPlant-fmi2.fmu", "your_plant.fmu": "dist/EhaPlant.fmu"}
#: Files one command of a page writes and a later one reads (kept in the session's directory).
PASSED_ON = ("identified.ssv",)
MAX_TRIALS = 4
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


RUNNABLE = [b for b in BLOCKS if b.language in ("python", "sh", "toml", "c") and b.skip is None and not b.generated]


@pytest.fixture(scope="session")
def shared_files(tmp_path_factory):
    return tmp_path_factory.mktemp("user-page-files")


def shell_words(command: str, tmp_path, shared, foreign) -> list[str]:
    """One command line of a page as it runs here (see the module documentation)."""
    words = shlex.split(command, comments=True)
    out = []
    for w in words:
        for name, stand_in in STAND_INS.items():
            w = w.replace(name, stand_in)
        if "my_plant.fmu" in w:
            w = w.replace("my_plant.fmu", foreign())
        for name in PASSED_ON:
            if w == name or w.endswith("=" + name):
                w = w[: len(w) - len(name)] + str(shared / name)
        if w.startswith("out/my_"):
            w = str(tmp_path / pathlib.Path(w).name)
        out.append(w)
    for i, w in enumerate(out[:-1]):
        if w == "--trials" and out[i + 1].isdigit():
            out[i + 1] = str(min(int(out[i + 1]), MAX_TRIALS))
    studies = ("tune", "family", "montecarlo", "map")  # the commands whose --out is a study folder
    if out[1:3] == ["-m", "keso_asmc.tuner"] and out[3:4] and out[3] in studies and "--out" not in out:
        # The tuner's default out/tuner* would resume an earlier run's study: each block its own.
        out += ["--out", str(tmp_path / "tuner")]
    if out and out[0] in ("python", "python3"):
        out[0] = sys.executable
    return out


def writer_of(name: str) -> CodeBlock | None:
    """The sh block that writes `name` (`--out name`)."""
    return next((b for b in RUNNABLE if b.language == "sh" and f"--out {name}" in b.code), None)


def run_shell_block(block, tmp_path, shared, foreign):
    commands = [c for c in block.code.replace("\\\n", " ").splitlines() if c.split("#")[0].strip()]
    for command in commands:
        words = shell_words(command, tmp_path, shared, foreign)
        for name in PASSED_ON:
            needed = str(shared / name)
            if needed in words and words[words.index(needed) - 1] != "--out" and not (shared / name).exists():
                writer = writer_of(name)
                assert writer is not None, f"{block.id}: no block of the pages writes {name}"
                run_shell_block(writer, tmp_path, shared, foreign)
        r = run(words)
        assert r.returncode == 0, f"{block.id}: {command}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"


def run_c_block(block, tmp_path):
    """A C block of the C library's page is a fragment of a program: its #include lines at file
    scope, the rest as the body of main (with y and x_ref of one sample), compiled against the
    library's header and static library and run."""
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "keso-control-c"], cwd=ROOT, check=True)
    lines = block.code.splitlines()
    includes = [line for line in lines if line.startswith("#include")]
    body = [line for line in lines if not line.startswith("#include")]
    source = tmp_path / "block.c"
    source.write_text("\n".join(includes) + "\n#include <stdio.h>\nint main(void) {\n    double y = 0.0, x_ref = 1e-3;\n"
                      + "\n".join("    " + line for line in body)
                      + '\n    printf("u = %g\\n", u);\n    return status != KESO_STATUS_OK;\n}\n')
    exe = tmp_path / "block"
    library = ROOT / "target" / "release" / "libkeso_control_c.a"
    r = run(["gcc", "-std=c11", "-Wall", "-o", str(exe), str(source), f"-I{ROOT / 'crates' / 'keso-control-c' / 'include'}",
             str(library), "-lm", "-ldl", "-lpthread"])
    assert r.returncode == 0, f"{block.id}: does not compile\n{r.stderr[-3000:]}"
    r = run([str(exe)])
    assert r.returncode == 0 and "u = " in r.stdout, f"{block.id}: {r.stdout}\n{r.stderr}"


@needs_dist
@pytest.mark.parametrize("block", RUNNABLE, ids=[b.id for b in RUNNABLE])
def test_the_block_runs(block, tmp_path, shared_files, request):
    if block.language == "python":
        code = expand_includes(block.code, block.page)
        r = run([sys.executable, "-c", code])
        assert r.returncode == 0, f"{block.id}:\n{r.stdout}\n{r.stderr}"
        if block.prints:
            assert block.prints in r.stdout, f"{block.id}: the page says it prints {block.prints!r}, it printed {r.stdout!r}"
        noisy = [line for line in (r.stdout + r.stderr).splitlines() if WARNING.search(line)]
        assert not noisy, f"{block.id} prints warnings: {noisy}"
    elif block.language == "sh":
        run_shell_block(block, tmp_path, shared_files, lambda: request.getfixturevalue("foreign_plant_fmu"))
    elif block.language == "c":
        run_c_block(block, tmp_path)
    else:
        from keso_asmc.tuner.study import load_study, load_variations

        path = tmp_path / "variations.toml"
        path.write_text(block.code)
        study = load_study(str(ROOT / "python" / "keso_asmc" / "tuner" / "examples" / "keso_loop.toml"),
                           {"ssp": str(DIST / "KesoAsmcLoop.ssp")})
        drawn = load_variations(str(path), study).draw(study, 3)
        assert len(drawn) == 3 and all(plant for _, plant in drawn), drawn
