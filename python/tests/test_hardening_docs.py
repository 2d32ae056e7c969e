"""The hardening page (docs/src/developer/hardening.md) states the sizes of the runs of
scripts/hardening.sh: each is read from the script here, so the page cannot describe a run the
script no longer makes. (The counts of the misuse matrix and of the refused parameters are
asserted by the Rust tests that count them, crates/fmu-test-support/tests/.)"""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = (ROOT / "scripts" / "hardening.sh").read_text()
PAGE = " ".join((ROOT / "docs" / "src" / "developer" / "hardening.md").read_text().split())


def script_default(variable: str) -> int:
    m = re.search(r"\$\{" + variable + r":-(\d+)\}", SCRIPT)
    assert m, f"scripts/hardening.sh has no default for {variable}"
    return int(m.group(1))


def test_the_valgrind_runs_the_page_describes_are_the_scripts():
    m = re.search(r'for args in "closed-loop (\d+)" "cycles (\d+)"', SCRIPT)
    assert m, "scripts/hardening.sh: the valgrind loop changed"
    seconds, cycles = m.groups()
    assert f"valgrind memcheck: {seconds} s closed loop" in PAGE
    assert f"{cycles} instantiate/initialize/step/state/free cycles" in PAGE
    assert "--error-exitcode=1" in SCRIPT and "--errors-for-leak-kinds=definite,indirect" in SCRIPT
    assert "--errors-for-leak-kinds=definite,indirect" in PAGE


def test_the_thread_run_the_page_describes_is_the_scripts():
    m = re.search(r'"\$h" threads (\d+) (\d+)', SCRIPT)
    assert m, "scripts/hardening.sh: the threads run changed"
    threads, seconds = m.groups()
    assert f"threads: {threads} closed loops (different strokes) on {threads} threads" in PAGE
    assert f"`fmu_harness threads {threads} {seconds}`" in PAGE


def test_the_soak_the_page_describes_is_the_scripts_default():
    assert f"soak: {script_default('SOAK_SECONDS')} s simulated at 1 kHz" in PAGE
    m = re.search(r"RSS_GROWTH_LIMIT_KIB=(\d+)", SCRIPT)
    assert m and int(m.group(1)) == 1024, "the page says 1 MiB"
    assert "the last second within 1 MiB" in PAGE


def test_the_fuzz_smoke_the_page_describes_is_the_scripts_default():
    assert f"then {script_default('FUZZ_SECONDS')} s of new inputs" in PAGE
    assert f"executions in {script_default('FUZZ_SECONDS')} s varies" in PAGE
