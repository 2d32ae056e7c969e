"""The Monte-Carlo command: N runs over the plant variations with a table, plots, failure rate,
worst-case traces and factor importances, resumable; the family command at a small size."""
import json
import os
import subprocess
import sys

import pytest

from keso_asmc.tuner import montecarlo, study

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VARIATIONS = """
seed = 4
samples = 8
[plant]
noiseEnabled = true
[vary.mass]
parameter = "loadMass"
dist = "uniform"
low = 600.0
high = 1600.0
[vary.leakage]
parameter = "C_t"
dist = "loguniform"
low = 1e-10
high = 1.6e-9
[vary.noise_level]
parameter = "noiseVariance"
dist = "loguniform"
low = 1e-9
high = 1e-6
"""


def test_montecarlo_tables_plots_importances_and_resume(small_study, runner, tmp_path):
    cfg = study.load_study(small_study())
    (tmp_path / "v.toml").write_text(VARIATIONS)
    var = study.load_variations(str(tmp_path / "v.toml"), cfg)
    runner.set_loop(cfg.loop)
    out = tmp_path / "mc"
    s = montecarlo.run(cfg, var, runner, {"lambda": 45.0}, 8, str(out), progress=False)
    lines = (out / "results.jsonl").read_text().splitlines()
    assert len(lines) == 8 and s["runs"] == 8 and s["errors"] == 0
    recs = [json.loads(x) for x in lines]
    assert sorted(r["index"] for r in recs) == list(range(8))
    assert all(r["plant"]["noiseEnabled"] is True for r in recs)
    mae = [r["metrics"]["MAE"] for r in recs]
    assert len(set(mae)) == 8 and s["metrics"]["MAE"]["max"] == max(mae)
    assert s["failure_rate"] == sum(1 for r in recs if r["violations"]) / 8
    assert set(s["importances"]) >= {"mass", "leakage", "noise_level"}
    for v in (s["importances"][k] for k in ("mass", "leakage", "noise_level")):
        assert -1 <= v["spearman"] <= 1 and v["ped_anova"] is not None
    worst = max(recs, key=lambda r: r["cost"])
    assert s["worst_index"] == worst["index"]
    for fig in ("histograms.png", "worst_case.png"):
        assert (out / fig).stat().st_size > 5000
    text = (out / "report.md").read_text()
    assert "failures (error or a violated constraint)" in text and "| mass |" in text
    # a rerun finds every run done: nothing recomputed, nothing lost
    again = montecarlo.run(cfg, var, runner, {"lambda": 45.0}, 8, str(out), progress=False)
    assert len((out / "results.jsonl").read_text().splitlines()) == 8
    assert again["metrics"] == s["metrics"]
    # other parameters into the same directory would mix two set-ups: refused
    with pytest.raises(study.StudyError, match="holds runs of another set-up \\(params differ\\)"):
        montecarlo.run(cfg, var, runner, {"lambda": 60.0}, 8, str(out), progress=False)


def test_the_family_command_at_a_small_size(small_study, tmp_path, dist):
    """Robust tuning over 2 plants, compared with the loop's parameters on 3 held-out plants:
    the verdict is reported (the FMU's defaults are never changed by it)."""
    (tmp_path / "v.toml").write_text(VARIATIONS)
    out = tmp_path / "fam"
    r = subprocess.run([sys.executable, "-m", "keso_asmc.tuner", "family", small_study(), "--variations", str(tmp_path / "v.toml"),
                        "--trials", "4", "--samples", "2", "-n", "3", "--out", str(out), "--no-progress"],
                       cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-3000:]
    v = json.loads((out / "family.json").read_text())
    assert v["meets_threshold"] == (v["reduction"] >= 0.25)
    assert v["reduction"] == pytest.approx(1 - v["tuned_mean_MAE_mm"] / v["current_mean_MAE_mm"])
    assert "not changed" in v["note"]
    for d in ("mc_current", "mc_tuned"):
        assert len((out / d / "results.jsonl").read_text().splitlines()) == 3
