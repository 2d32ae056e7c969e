"""The tables of docs/src/developer/mutation.md are what scripts/mutants.py renders from
docs/src/developer/mutants.json (the compact summary of the last cargo-mutants run): none edited
by hand, every missed mutant with its reason. Running the mutants is `scripts/mutants.sh`."""
import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "src" / "developer" / "mutants.json"


def test_the_mutation_tables_are_generated_from_the_recorded_run():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "mutants.py"), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_the_control_core_meets_the_90_percent_target_after_the_new_tests():
    p = json.loads(DATA.read_text())["parts"]["control"]
    counts = {k: sum(f[k] for f in p["files"].values()) for k in ("caught", "missed", "timeout", "unviable")}
    viable = counts["caught"] + counts["missed"] + counts["timeout"]
    assert viable > 0 and counts["caught"] + counts["missed"] + counts["timeout"] + counts["unviable"] > 300
    after = p.get("retest", {}).get("outcomes", {})
    still = [n for n in p["missed"] + p["timeout"] if after.get(n, "missed") != "caught"]
    assert (viable - len(still)) / viable >= 0.9, f"{len(still)} of {viable} viable mutants not caught"


def test_the_summary_records_the_run_time_of_each_part():
    for part, p in json.loads(DATA.read_text())["parts"].items():
        assert p["seconds"] and p["seconds"] > 0, part
        assert p["cargo_mutants"], part
