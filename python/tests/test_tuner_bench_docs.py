"""The benchmark table of docs/src/guide/tuning-tool.md is what python/keso_asmc/tuner/benchdocs.py renders from the
recorded measurements docs/src/guide/tuner-bench.json: no number edited by hand, none left
stale by a change of the renderer. Measuring is `python -m keso_asmc.tuner bench ... --record --label`."""
from keso_asmc.tuner import benchdocs


def test_the_tuner_bench_table_is_generated_from_the_recorded_measurements():
    assert benchdocs.check() == 0


def test_a_number_changed_by_hand_in_the_table_fails_the_check(tmp_path, monkeypatch):
    text, recorded = benchdocs.PAGE.read_text(), benchdocs.JSON.read_text()
    row = next(line for line in text.splitlines() if line.startswith("|") and "fmpy, 1 process" in line)
    page = tmp_path / "tuning-tool.md"
    page.write_text(text.replace(row, row.replace("| 5 |", "| 6 |", 1)))
    (tmp_path / "tuner-bench.json").write_text(recorded)
    monkeypatch.setattr(benchdocs, "PAGE", page)
    monkeypatch.setattr(benchdocs, "JSON", tmp_path / "tuner-bench.json")
    assert benchdocs.check() == 1
    benchdocs.render_docs()
    assert benchdocs.check() == 0 and page.read_text() == text


def test_the_family_study_table_is_generated_from_the_recorded_verdict():
    assert benchdocs.check_family() == 0


def test_a_number_changed_by_hand_in_the_family_table_fails_the_check(tmp_path, monkeypatch):
    text, recorded = benchdocs.PAGE.read_text(), benchdocs.FAMILY_JSON.read_text()
    row = next(line for line in text.splitlines() if line.startswith("| robust tuning ("))
    page = tmp_path / "tuning-tool.md"
    page.write_text(text.replace(row, row.replace("| 0.", "| 1.", 1)))
    (tmp_path / "tuner-family.json").write_text(recorded)
    monkeypatch.setattr(benchdocs, "PAGE", page)
    monkeypatch.setattr(benchdocs, "FAMILY_JSON", tmp_path / "tuner-family.json")
    assert benchdocs.check_family() == 1
    benchdocs.render_family_docs()
    assert benchdocs.check_family() == 0 and page.read_text() == text
