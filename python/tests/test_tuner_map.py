"""The tuning map of docs/src/guide/tuning.md (`python -m keso_asmc.tuner map`): the block is what its
JSON renders to, the JSON is what the current FMUs give (no timing in it, so any machine
reproduces it), and the command measures a grid on a cluster."""
import json

import pytest

from keso_asmc.tuner import maps, study
from keso_asmc.tuner.evaluate import run_task


def test_the_guide_block_is_what_its_json_renders_to():
    assert maps.check() == 0
    with open(maps.DOCS_PAGE) as f:
        page = f.read()
    with open(maps.DOCS_JSON) as f:
        d = json.load(f)
    # Every grid point is in the guide's MAE table, failed or not.
    assert len(d["points"]) == len(d["qr"]) * len(d["lambda"]) >= 25
    rows = [line for line in page.splitlines() if line.startswith("| 160 |")]
    assert len(rows) == 3, "one row per table for the largest lambda"


def test_a_changed_json_fails_the_check(tmp_path, monkeypatch):
    with open(maps.DOCS_JSON) as f:
        d = json.load(f)
    d["points"][0]["MAE"] += 1.0
    p = tmp_path / "map.json"
    p.write_text(json.dumps(d))
    monkeypatch.setattr(maps, "DOCS_JSON", str(p))
    assert maps.check() == 1


@pytest.mark.parametrize("qr, lam", [(1.72e8, 40.0), (1.72e10, 160.0)])
def test_the_documented_map_is_what_the_current_fmus_give(dist, qr, lam):
    # The default point and a corner where constraints break: re-simulated in this process.
    with open(maps.DOCS_JSON) as f:
        d = json.load(f)
    (point,) = [p for p in d["points"] if p["qr"] == qr and p["lambda"] == lam]
    cfg = study.load_study(None, {"stop_time": d["stop_time"], "engine": d["engine"]})
    assert float(cfg.value_of(cfg.controller, "R")) == d["R"]
    m = run_task(cfg.loop, maps.point_task(cfg, qr, lam, d["R"]))["metrics"]
    for key in ("MAE", "MAAE", "activity", "saturated", "pinned"):
        assert m[key] == pytest.approx(point[key], rel=1e-9, abs=1e-12), (
            f"{key} at Q/R = {qr:g}, lambda = {lam:g}: the guide says {point[key]}, the FMUs give {m[key]}: "
            "run `python -m keso_asmc.tuner map --docs`")


def test_the_map_command_measures_a_grid_on_the_cluster(dist, runner, tmp_path):
    cfg = study.load_study(None, {"stop_time": 1.0})
    runner.set_loop(cfg.loop)
    d = maps.measure(cfg, runner, [1.72e6, 1.72e8], [20.0, 40.0], progress=False)
    assert [(p["qr"], p["lambda"]) for p in d["points"]] == [(1.72e6, 20.0), (1.72e8, 20.0), (1.72e6, 40.0),
                                                             (1.72e8, 40.0)]
    assert all("error" not in p and p["MAE"] > 0 for p in d["points"])
    paths = maps.write(d, str(tmp_path), docs=False)
    text = (tmp_path / "map.md").read_text()
    assert "| 40 |" in text and "1.72e+06" in text and (tmp_path / "map.png").stat().st_size > 1000
    assert len(paths) == 3


def test_a_larger_activity_weight_picks_a_quieter_point_of_the_map():
    with open(maps.DOCS_JSON) as f:
        d = json.load(f)
    picked = maps.weighed_points(d)
    ok = [p for p in d["points"] if "error" not in p and not p["violations"]]
    # w = 0: the smallest IAE; then the activity never rises and the IAE never falls with w.
    assert picked[0][1]["IAE"] == min(p["IAE"] for p in ok)
    for (_w, a), (_v, b) in zip(picked, picked[1:]):
        assert b["activity"] <= a["activity"] and b["IAE"] >= a["IAE"]
    # Much quieter at the largest weight (the map of the defaults, whose sgn switching sets most
    # of the activity: 249 against 1195 V/s; with the Legacy preset's layer it was 13x).
    assert picked[-1][1]["activity"] < picked[0][1]["activity"] / 4
