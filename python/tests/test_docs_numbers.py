"""The numbers the guides quote from docs/tools/*.py (the observer-pole table, the mismatch
signatures, the nominal model's frequencies, speeds and volts, the quickstart's four runs) are what those scripts compute
now from dist/: each script's `--check` recomputes them and compares the generated blocks and
phrases of the pages exactly (python/keso_asmc/docgen/blocks.py). `--docs` rewrites them."""
import pathlib
import subprocess
import sys

import pytest

from keso_asmc import docgen

ROOT = pathlib.Path(__file__).resolve().parents[2]

NEEDED = ["KesoAsmc.fmu", "EhaPlant.fmu", "EhaPlant-fmi2.fmu", "TrapezoidReference.fmu", "KesoAsmcLoop.ssp"]
missing = [n for n in NEEDED if not (ROOT / "dist" / n).exists()]
pytestmark = pytest.mark.skipif(bool(missing), reason=f"dist/ lacks {missing}: cargo run -p xtask -- fmu")


def check(script):
    r = subprocess.run([sys.executable, str(ROOT / "docs" / "tools" / script), "--check"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_observer_pole_table_and_its_quoted_gains_are_what_the_fmu_computes():
    check("observer_poles.py")


def test_the_plant_numbers_in_the_guides_are_what_the_fmus_defaults_imply():
    check("plant_numbers.py")


def test_the_mismatch_signatures_are_what_the_quickstart_master_measures():
    check("mismatch_signatures.py")


def test_the_defaults_the_docs_quote_are_the_fmus_start_values():
    check("defaults.py")


def test_the_quickstart_table_of_the_fmpy_guide_is_what_its_four_runs_measure():
    check("quickstart_numbers.py")


def check_experiment(name, module="keso_asmc.paper"):
    r = subprocess.run([sys.executable, "-m", module, name, "--check"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_asmc_grids_of_the_experiments_page_are_what_the_plain_rust_loop_measures():
    check_experiment("asmc-grid")


def test_the_experiments_pages_fit_table_and_plant_numbers_are_what_the_code_computes():
    check_experiment("page-numbers", module="keso_asmc.docgen")


def test_a_phrase_check_fails_on_a_changed_number_and_docs_restores_it(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("The mode is at\n√(−a1) = 104.27 rad/s for Table 1.\n")
    item = [docgen.Phrase(page, "The mode is at √(−a1) = {} rad/s for", ("104.28",))]
    assert docgen.apply(item, write=False) == [
        f"{page}: 'The mode is at\\n√(−a1) = 104.27 rad/s for' should read "
        "'The mode is at\\n√(−a1) = 104.28 rad/s for'"]
    docgen.apply(item, write=True)
    assert page.read_text() == "The mode is at\n√(−a1) = 104.28 rad/s for Table 1.\n"
    assert docgen.apply(item, write=False) == []
    page.write_text("The mode is somewhere else.\n")
    assert "phrase not found" in docgen.apply(item, write=False)[0]


def test_a_block_check_fails_on_a_changed_table_and_docs_restores_it(tmp_path):
    page = tmp_path / "page.md"
    block = docgen.Block.of_script(page, "t", "| 2 |", "cmd")
    assert block.begin == "<!-- BEGIN t (generated: cmd --docs; check: cmd --check) -->"
    page.write_text(f"a\n{block.begin}\n| 1 |\n{block.end}\nb\n")
    assert "differs" in docgen.apply([block], write=True)[0]
    assert page.read_text() == f"a\n{block.begin}\n| 2 |\n{block.end}\nb\n"
    assert docgen.apply([block], write=False) == []
    page.write_text(f"a\n{block.begin}\n| 2 |\nb\n")
    assert "markers of block `t` are missing" in docgen.apply([block], write=False)[0]


def test_the_writer_keeps_a_blocks_blank_lines_and_touches_nothing_outside_the_markers():
    block = docgen.Block("p.md", "b", "\n| x |\n", "make b")
    page = f"head\n\n{block.begin}\nold\n{block.end}\n\ntail {block.end}\n"
    assert docgen.replace(page, block) == f"head\n\n{block.begin}\n\n| x |\n\n{block.end}\n\ntail {block.end}\n"
    assert docgen.current(docgen.replace(page, block), block) == block.text
    with pytest.raises(docgen.MissingMarkers, match="p.md: the markers of a generated block are missing"):
        docgen.replace("no markers", block)


def test_xtasks_variable_tables_use_the_same_marker_format():
    # xtask/src/tables.rs writes each FMU README's variable table between markers of this format.
    text = (ROOT / "fmus" / "KesoAsmc" / "README.md").read_text()
    block = docgen.Block("fmus/KesoAsmc/README.md", "KesoAsmc variables", "", "cargo run -p xtask -- generate")
    assert docgen.current(text, block).startswith("| ")


def test_the_contract_limits_the_docs_quote_are_the_constants_of_the_code():
    # Bounded work per step (1e7 samples, 1e6 substeps, ...), the sampling and time tolerances and
    # the number of step warnings, from the table xtask exports (`xtask constants --json`).
    check("constants.py")
