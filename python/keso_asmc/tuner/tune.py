"""The search: optuna (TPE or CMA-ES sampler) with ask-and-tell over the dask evaluations.

Reproducible and resumable: trials are asked in batches of `batch` (default: the cluster's
worker threads at the start); the sampler of batch b is made afresh with the seed (seed, b),
and it sees every trial told so far, so a study stopped between two batches and resumed from
its storage (SQLite) asks exactly what the uninterrupted study would have asked. Every result
is told as it arrives (committed to the storage at once): a study stopped mid-batch loses only
the evaluations still running, which are then failed trials on resume.
"""
from __future__ import annotations

import json
import logging
import math

import optuna
from optuna.trial import TrialState

from .evaluate import Task, aggregate, run_cost, violations

log = logging.getLogger("tuner")


def make_sampler(kind: str, seed: int, batch_no: int, n_startup: int):
    s = (int(seed) * 1_000_003 + int(batch_no) * 7919) % (2**31 - 1)
    if kind == "tpe":
        return optuna.samplers.TPESampler(seed=s, n_startup_trials=n_startup, multivariate=True)
    if kind == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=s, n_startup_trials=n_startup,
                                            warn_independent_sampling=False)
    return optuna.samplers.RandomSampler(seed=s)


def distributions(study_cfg):
    return {r.name: optuna.distributions.FloatDistribution(r.low, r.high, log=r.log) for r in study_cfg.tune}


def limits_for(study_cfg, params):
    def num(name):
        v = study_cfg.value_of(study_cfg.controller, name, params)
        try:
            return float(v)
        except (TypeError, ValueError):
            return None

    return {"u_max": num("u_max"), "k_max": num("k_max"), "position_limits": tuple(study_cfg.cost.position_limits)}


def tasks_for(study_cfg, trial_number, params, variations):
    hooks = study_cfg.test_hooks
    out = []
    for j, (_values, plant) in enumerate(variations):
        th = {}
        if trial_number in hooks.get("hang_trials", []):
            th["hang"] = hooks.get("hang_seconds", 3600)
        if trial_number in hooks.get("fail_trials", []):
            th["fail"] = True
        if trial_number in hooks.get("crash_once_trials", []) and j == 0:
            th["crash_once"] = f"{hooks['marker_dir']}/crash-{trial_number}"
        out.append(Task(key=f"t{trial_number}-v{j}", engine=study_cfg.engine,
                        starts=study_cfg.start_for(params, plant), stop_time=study_cfg.stop_time,
                        signals=study_cfg.signals, limits=limits_for(study_cfg, params),
                        reference=study_cfg.reference, hooks=th))
    return out


def open_study(storage: str | None, name: str, direction="minimize"):
    return optuna.create_study(storage=storage, study_name=name, direction=direction, load_if_exists=True)


def tune(study_cfg, runner, storage: str | None, name: str, variations=None, progress=True, trials=None):
    """Runs the study until it has `trials` finished trials (complete or failed); returns the
    optuna study."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    st = open_study(storage, name)
    setup = json.loads(json.dumps({
        "tune": [[r.name, r.low, r.high, r.log] for r in study_cfg.tune], "stop_time": study_cfg.stop_time,
        "engine": study_cfg.engine, "loop": study_cfg.loop.digest(), "start": study_cfg.start,
        "cost": vars(study_cfg.cost), "sampler": study_cfg.sampler, "seed": study_cfg.seed,
        "variations": [p for _v, p in (variations or [({}, {})])]}))
    old = st.user_attrs.get("setup")
    if old is not None and old != setup:
        from .study import StudyError

        diff = sorted(k for k in setup if old.get(k) != setup[k])
        raise StudyError(f"study {name!r} in {storage} was run with another set-up ({', '.join(diff)} differ): "
                         "resume it with the same study file, or give another --study-name")
    st.set_user_attr("setup", setup)
    st.set_user_attr("tuned", [r.name for r in study_cfg.tune])
    st.set_user_attr("seed", study_cfg.seed)
    st.set_user_attr("sampler", study_cfg.sampler)
    st.set_user_attr("engine", study_cfg.engine)
    st.set_user_attr("stop_time", study_cfg.stop_time)
    # trials left RUNNING by a stopped run: failed (their evaluations are gone)
    for t in st.get_trials(deepcopy=False, states=(TrialState.RUNNING, TrialState.WAITING)):
        st._storage.set_trial_user_attr(t._trial_id, "error", "interrupted (the tuner stopped while it ran)")
        st.tell(t.number, state=TrialState.FAIL)
    target = trials or study_cfg.trials
    batch = int(st.user_attrs.get("batch") or study_cfg.batch or runner.slots())
    st.set_user_attr("batch", batch)
    dists = distributions(study_cfg)
    variations = variations or [({}, {})]
    n_startup = int(st.user_attrs.get("n_startup") or max(4, min(10, target // 3)))
    st.set_user_attr("n_startup", n_startup)

    def finished():
        return len(st.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.FAIL)))

    if "baseline" not in st.user_attrs:
        st.set_user_attr("baseline", baseline(study_cfg, runner, variations))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=target, initial=finished(), desc="trials", unit="trial", dynamic_ncols=True)
    try:
        while finished() < target:
            batch_no = len(st.trials) // batch
            st.sampler = make_sampler(study_cfg.sampler, study_cfg.seed, batch_no, n_startup)
            n = min(batch, target - finished())
            asked = [st.ask(dists) for _ in range(n)]
            pending = {t.number: {"trial": t, "runs": {}, "error": None} for t in asked}
            tasks = []
            for t in asked:
                tasks += tasks_for(study_cfg, t.number, t.params, variations)
            n_var = len(variations)

            def on_result(task, res, pending=pending, n_var=n_var):
                number = int(task.key.split("-")[0][1:])
                p = pending[number]
                j = int(task.key.split("-v")[1])
                if isinstance(res, Exception):
                    p["error"] = p["error"] or f"{type(res).__name__}: {res}"
                    p["runs"][j] = None
                else:
                    p["runs"][j] = res
                if len(p["runs"]) == n_var:
                    _tell(st, p, study_cfg, variations)
                    if bar is not None:
                        bar.update(1)
                        best = _best_value(st)
                        if best is not None:
                            bar.set_postfix(best=f"{best:.4g}")

            runner.run(tasks, timeout=study_cfg.timeout, on_result=on_result)
    finally:
        if bar is not None:
            bar.close()
    return st


def baseline(study_cfg, runner, variations) -> dict:
    """The loop at its current values (no tuned parameter set), over the same variations as
    the trials: {"cost", "violations", "metrics"} or {"error"}, for the report's baseline row."""
    tasks = tasks_for(study_cfg, -1, {}, variations)
    for t in tasks:
        t.key = "baseline-" + t.key
    results = runner.run(tasks, timeout=study_cfg.timeout)
    bad = [r for _t, r in results if isinstance(r, Exception)]
    if bad:
        return {"error": f"{type(bad[0]).__name__}: {bad[0]}"}
    ms = [r["metrics"] for _t, r in results]
    costs = [run_cost(m, study_cfg.cost) for m in ms]
    viol = sorted({v for m in ms for v in violations(m, study_cfg.cost)})
    mean = {k: float(sum(m[k] for m in ms) / len(ms)) for k in ("IAE", "MAE", "MAAE", "max_u", "activity",
                                                                "saturated", "pinned")}
    value = aggregate(costs, study_cfg.cost)
    return {"cost": value if math.isfinite(value) else 1e12, "violations": viol, "metrics": mean}


def _best_value(st):
    try:
        return st.best_value
    except ValueError:
        return None


def _tell(st, p, study_cfg, variations):
    trial = p["trial"]
    runs = [p["runs"][j] for j in sorted(p["runs"])]
    if p["error"] is not None or any(r is None for r in runs):
        trial.set_user_attr("error", p["error"] or "an evaluation failed")
        st.tell(trial, state=TrialState.FAIL)
        return
    costs, viol, per = [], [], []
    for (values, _plant), r in zip(variations, runs):
        m = r["metrics"]
        c = run_cost(m, study_cfg.cost)
        costs.append(c)
        v = violations(m, study_cfg.cost)
        viol += v
        per.append({"cost": c, "violations": v, "factors": values, **m})
    value = aggregate(costs, study_cfg.cost)
    mean = {k: float(sum(x[k] for x in per) / len(per)) for k in ("IAE", "MAE", "MAAE", "max_u", "activity",
                                                                  "saturated", "pinned")}
    trial.set_user_attr("metrics", mean)
    trial.set_user_attr("feasible", not viol)
    trial.set_user_attr("violations", sorted(set(viol)))
    trial.set_user_attr("seconds", float(sum(r["seconds"] for r in runs)))
    logged = [r.get("warnings") for r in runs]
    if all(w is not None for w in logged):
        trial.set_user_attr("fmu_warnings", sum(w["count"] for w in logged))
        trial.set_user_attr("first_fmu_warning", next((w["first"] for w in logged if w["first"]), ""))
    if len(per) > 1:
        trial.set_user_attr("variations", json.loads(json.dumps(per)))
    st.tell(trial, value if math.isfinite(value) else 1e12)


def best_trial(st):
    """The best feasible complete trial (else the best complete one)."""
    done = [t for t in st.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
    if not done:
        return None
    feasible = [t for t in done if t.user_attrs.get("feasible")]
    return min(feasible or done, key=lambda t: t.value)
