"""The benchmark tables of docs/src/developer/benchmarks.md are what scripts/bench.py renders from
docs/src/developer/benchmarks.json (the measured numbers with the CPU model and the date): no
table edited by hand, none left stale by a change of the renderer. Measuring is `scripts/bench.sh`."""
import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_benchmark_tables_are_generated_from_the_recorded_measurements():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "bench.py"), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_the_recorded_measurements_name_the_cpu_and_the_date_and_the_minimal_c_binary():
    d = json.loads((ROOT / "docs" / "src" / "developer" / "benchmarks.json").read_text())
    assert d["cpu"] and d["date"]
    assert d["calls"]["minimal"]["doStep"] > 0
    page = (ROOT / "docs" / "src" / "developer" / "benchmarks.md").read_text()
    assert page.count(d["cpu"]) >= 4 and page.count(d["date"]) >= 4  # in every table's header


def test_the_readme_states_the_measured_wall_times_of_its_two_commands():
    # scripts/walltimes.py --measure times both commands on fresh clones and records them; the
    # README's block is what that record renders to.
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "walltimes.py"), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads((ROOT / "docs" / "src" / "developer" / "wall-times.json").read_text())
    assert d["commands"]["run"]["seconds"] > 0 and d["commands"]["test"]["seconds"] > 0
    assert d["commands"]["test"]["command"] == "NATIVE_ONLY=0 ./scripts/test.sh"
    ci = (ROOT / ".ci" / "run").read_text()
    assert "NATIVE_ONLY=0" in ci and "./scripts/test.sh" in ci  # what CI runs is what was timed
