"""A small study (8 trials of 1 s) on a LocalCluster of 2 workers: it converges to feasible
trials, writes a valid .ssv and a JSON, is reproducible from its seed, resumes where it
stopped, and goes on past a failing, a hanging and a crashing evaluation."""
import json
import time

import optuna
import pytest
from optuna.trial import TrialState

from keso_asmc.tuner import outputs, study, tune


def _params(st):
    return [(t.number, t.state, tuple(sorted(t.params.items())), t.value) for t in st.get_trials()]


def test_a_small_study_on_a_local_cluster_and_its_outputs(small_study, runner, tmp_path):
    cfg = study.load_study(small_study())
    assert cfg.engine == "ecos" and cfg.trials == 8 and runner.slots() == 2
    runner.set_loop(cfg.loop)
    t0 = time.perf_counter()
    st = tune.tune(cfg, runner, f"sqlite:///{tmp_path / 'a.db'}", "a", progress=False)
    elapsed = time.perf_counter() - t0
    done = st.get_trials(states=(TrialState.COMPLETE,))
    assert len(done) == 8
    assert all(10.0 <= t.params["lambda"] <= 150.0 and 1e-11 <= t.params["R"] <= 1e-7 for t in done)
    assert all(t.user_attrs["metrics"]["MAE"] > 0 for t in done)
    best = tune.best_trial(st)
    assert best.user_attrs["feasible"], [t.user_attrs["violations"] for t in done]
    m = best.user_attrs["metrics"]
    assert best.value == pytest.approx(m["IAE"] + cfg.cost.activity_weight * m["activity"])
    paths = outputs.write_all(st, cfg, str(tmp_path / "out"))
    outputs.validate_ssv(paths["ssv"])
    with open(paths["json"]) as f:
        assert json.load(f)["controller"] == pytest.approx(best.params)
    for fig in ("convergence.png", "params_vs_cost.png", "tuning_map.png"):
        assert (tmp_path / "out" / fig).stat().st_size > 5000
    assert f"trial {best.number}, cost" in open(paths["report"]).read()
    assert elapsed < 60


def test_the_study_is_reproducible_and_resumes_where_it_stopped(small_study, runner, tmp_path):
    """4 trials, stopped, resumed to 8 from the same storage: the first 4 are kept as they were
    (not recomputed) and all 8 equal an uninterrupted study of the same seed."""
    cfg = study.load_study(small_study())
    runner.set_loop(cfg.loop)
    whole = tune.tune(cfg, runner, f"sqlite:///{tmp_path / 'whole.db'}", "s", progress=False)
    storage = f"sqlite:///{tmp_path / 'resumed.db'}"
    first = tune.tune(cfg, runner, storage, "s", progress=False, trials=4)
    assert len(first.trials) == 4
    before = {t.number: t.datetime_complete for t in first.trials}
    resumed = tune.tune(cfg, runner, storage, "s", progress=False)
    assert len(resumed.trials) == 8
    assert {t.number: t.datetime_complete for t in resumed.trials[:4]} == before
    assert _params(resumed) == _params(whole)
    cfg.stop_time = 2.0  # resuming with another set-up would mix two studies: refused
    with pytest.raises(study.StudyError, match=r"was run with another set-up \(stop_time differ\)"):
        tune.tune(cfg, runner, storage, "s", progress=False, trials=10)
    cfg.stop_time = 1.0
    other = study.load_study(small_study(extra="", name="other.toml"))
    other.seed = 8
    diff = tune.tune(other, runner, None, "o", progress=False, trials=2)
    assert [t.params for t in diff.trials] != [t.params for t in whole.trials[:2]]


def test_failing_hanging_and_crashing_evaluations_do_not_stop_the_study(small_study, runner, tmp_path):
    """Trial 1 raises (an FMU error), trial 2 hangs past the 8 s timeout (cancelled, its worker
    restarted), trial 3's worker process dies once (the scheduler retries the task): 1 and 2
    are failed trials with their reason, the other 6 complete; a rerun then adds nothing and
    loses nothing."""
    extra = f"""
[_test]
fail_trials = [1]
hang_trials = [2]
hang_seconds = 600
crash_once_trials = [3]
marker_dir = "{tmp_path}"
"""
    cfg = study.load_study(small_study(extra=extra))
    cfg.timeout = 8.0
    runner.set_loop(cfg.loop)
    storage = f"sqlite:///{tmp_path / 'f.db'}"
    st = tune.tune(cfg, runner, storage, "f", progress=False)
    states = {t.number: t.state for t in st.trials}
    assert len(states) == 8
    assert states[1] == states[2] == TrialState.FAIL
    assert [n for n, s in states.items() if s == TrialState.COMPLETE] == [0, 3, 4, 5, 6, 7]
    assert "an FMU failed" in st.trials[1].user_attrs["error"]
    assert "did not finish within 8 s" in st.trials[2].user_attrs["error"]
    assert (tmp_path / "crash-3").exists()  # trial 3's first attempt did kill its worker
    again = tune.tune(cfg, runner, storage, "f", progress=False)
    assert _params(again) == _params(st)
    assert runner.slots() == 2  # the restarted workers are back


def test_robust_mode_scores_each_candidate_over_the_plant_variations(small_study, runner, tmp_path):
    cfg = study.load_study(small_study())
    v = tmp_path / "var.toml"
    v.write_text('seed = 2\nsamples = 3\n[plant]\nnoiseEnabled = true\n'
                 '[vary.mass]\nparameter = "loadMass"\ndist = "uniform"\nlow = 700.0\nhigh = 1500.0\n'
                 '[vary.noise_seed]\nparameter = "noiseSeed"\ndist = "integers"\nlow = 1\nhigh = 100000\n')
    var = study.load_variations(str(v), cfg)
    draws = var.draw(cfg)
    runner.set_loop(cfg.loop)
    for robust in ("mean_std", "worst"):
        cfg.cost.robust = robust
        st = tune.tune(cfg, runner, None, robust, draws, progress=False, trials=2)
        for t in st.get_trials(states=(TrialState.COMPLETE,)):
            per = t.user_attrs["variations"]
            assert [p["factors"]["mass"] for p in per] == [d[0]["mass"] for d in draws]
            costs = [p["cost"] for p in per]
            assert len(set(costs)) == 3  # the plants differ
            import numpy as np
            want = max(costs) if robust == "worst" else np.mean(costs) + cfg.cost.kappa * np.std(costs)
            assert t.value == pytest.approx(want)


def test_the_cma_es_sampler_searches_too(small_study, runner):
    cfg = study.load_study(small_study())
    cfg.sampler = "cmaes"
    runner.set_loop(cfg.loop)
    st = tune.tune(cfg, runner, None, "cma", progress=False, trials=6)
    done = st.get_trials(states=(TrialState.COMPLETE,))
    assert len(done) == 6 and len({t.params["lambda"] for t in done}) == 6
    # past its startup trials the CMA-ES sampler (not the independent fallback) proposes
    assert any(k.startswith("cma:") for t in done for k in t.system_attrs), [t.system_attrs for t in done]


def test_the_example_study_names_the_repositorys_ssp_relative_to_its_own_file():
    """tuning-tool.md runs `tuner tune python/keso_asmc/tuner/examples/keso_loop.toml` as it is:
    its `ssp` path, relative to the file, must name this repository's dist/KesoAsmcLoop.ssp (the
    file moved into the package once and kept a path into python/keso_asmc/dist)."""
    import pathlib
    import tomllib

    example = pathlib.Path(study.__file__).parent / "examples" / "keso_loop.toml"
    ssp = tomllib.loads(example.read_text())["loop"]["ssp"]
    root = pathlib.Path(__file__).resolve().parents[2]
    assert (example.parent / ssp).resolve() == root / "dist" / "KesoAsmcLoop.ssp"
