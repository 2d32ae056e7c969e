"""The numbers the guides quote from docs/tools/*.py (the observer-pole table, the mismatch
signatures, the nominal model's frequencies, speeds and volts, the quickstart's four runs) are what those scripts compute
now from dist/: each script's `--check` recomputes them and compares the generated blocks and
phrases of the pages exactly (python/keso_asmc/docgen/docnumbers.py). `--docs` rewrites them."""
import pathlib
import subprocess
import sys

import pytest

from keso_asmc.docgen import docnumbers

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


def check_experiment(name):
    r = subprocess.run([sys.executable, "-m", "keso_asmc.paper", name, "--check"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_asmc_grids_of_the_experiments_page_are_what_the_plain_rust_loop_measures():
    check_experiment("asmc-grid")


def test_the_experiments_pages_fit_table_and_plant_numbers_are_what_the_code_computes():
    check_experiment("page-numbers")


def test_a_phrase_check_fails_on_a_changed_number_and_docs_restores_it(tmp_path, monkeypatch):
    page = tmp_path / "page.md"
    page.write_text("The mode is at\n√(−a1) = 104.27 rad/s for Table 1.\n")
    monkeypatch.setattr(docnumbers, "path", lambda _p: page)
    item = [docnumbers.Phrase("x.md", "The mode is at √(−a1) = {} rad/s for", ("104.28",))]
    assert docnumbers.apply(item, "cmd", write=False) == [
        "x.md: 'The mode is at\\n√(−a1) = 104.27 rad/s for' should read "
        "'The mode is at\\n√(−a1) = 104.28 rad/s for'"]
    docnumbers.apply(item, "cmd", write=True)
    assert page.read_text() == "The mode is at\n√(−a1) = 104.28 rad/s for Table 1.\n"
    assert docnumbers.apply(item, "cmd", write=False) == []
    page.write_text("The mode is somewhere else.\n")
    assert "phrase not found" in docnumbers.apply(item, "cmd", write=False)[0]


def test_a_block_check_fails_on_a_changed_table_and_docs_restores_it(tmp_path, monkeypatch):
    page = tmp_path / "page.md"
    begin, end = docnumbers.markers("t", "cmd")
    page.write_text(f"a\n{begin}\n| 1 |\n{end}\nb\n")
    monkeypatch.setattr(docnumbers, "path", lambda _p: page)
    item = [docnumbers.Block("x.md", "t", "| 2 |")]
    assert "differs" in docnumbers.apply(item, "cmd", write=True)[0]
    assert page.read_text() == f"a\n{begin}\n| 2 |\n{end}\nb\n"
    assert docnumbers.apply(item, "cmd", write=False) == []


def test_the_contract_limits_the_docs_quote_are_the_constants_of_the_code():
    # Bounded work per step (1e7 samples, 1e6 substeps, ...), the sampling and time tolerances and
    # the number of step warnings, read from their `const` definitions.
    check("constants.py")
