"""Monte-Carlo analysis of one tuning over the plant variations: N runs (on the same dask
cluster), each result appended to results.jsonl as it arrives (a rerun with the same output
directory skips the runs already there), then a table, histograms of MAE, max |e| and max |u|,
the failure rate, the worst case's time traces, and which plant factors matter most (optuna's
PED-ANOVA importances over the runs, and Spearman rank correlations).
"""
from __future__ import annotations

import json
import os

import numpy as np

from .evaluate import Task, run_cost, violations
from .tune import limits_for


#: Below this many runs the report warns that its statistics are chance-dominated.
SMALL_SAMPLE = 20


def load_params(path: str | None, controller: str) -> dict:
    if not path:
        return {}
    with open(path) as f:
        data = json.load(f)
    return {k: float(v) for k, v in data.get(controller, data).items() if not k.startswith("_")}


def run(study_cfg, variations, runner, params: dict, n: int, out_dir: str, progress=True) -> dict:
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "results.jsonl")
    meta = {"params": params, "stop_time": study_cfg.stop_time, "engine": study_cfg.engine,
            "loop": study_cfg.loop.digest(), "start": study_cfg.start, "variations_seed": variations.seed,
            "factors": [[f.name, f.dist, f.args, f.targets] for f in variations.factors], "fixed": variations.fixed,
            "members": variations.members}
    meta = json.loads(json.dumps(meta))
    meta_path = os.path.join(out_dir, "meta.json")
    if os.path.exists(path) and os.path.exists(meta_path):
        with open(meta_path) as f:
            old = json.load(f)
        if old != meta:
            from .study import StudyError

            diff = sorted(k for k in meta if old.get(k) != meta[k])
            raise StudyError(f"{out_dir} holds runs of another set-up ({', '.join(diff)} differ): "
                             "use another --out or delete it")
    with open(meta_path, "w") as f:
        json.dump(meta, f, indent=2)
    done = {}
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                if line.strip():
                    r = json.loads(line)
                    done[r["index"]] = r
    draws = variations.draw(study_cfg, n)
    limits = limits_for(study_cfg, params)
    todo = [i for i in range(n) if i not in done]
    tasks = [Task(key=f"mc-v{i}", engine=study_cfg.engine, starts=study_cfg.start_for(params, draws[i][1]),
                  stop_time=study_cfg.stop_time, signals=study_cfg.signals, limits=limits,
                  reference=study_cfg.reference) for i in todo]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, initial=n - len(todo), desc="runs", unit="run", dynamic_ncols=True)

    def on_result(task, res):
        i = int(task.key.split("-v")[1])
        rec = {"index": i, "factors": draws[i][0], "plant": draws[i][1]}
        if isinstance(res, Exception):
            rec["error"] = f"{type(res).__name__}: {res}"
        else:
            m = res["metrics"]
            rec.update(metrics=m, cost=run_cost(m, study_cfg.cost), violations=violations(m, study_cfg.cost),
                       seconds=res["seconds"])
        done[i] = rec
        with open(path, "a") as f:
            f.write(json.dumps(rec) + "\n")
        if bar is not None:
            bar.update(1)

    try:
        runner.run(tasks, timeout=study_cfg.timeout, on_result=on_result)
    finally:
        if bar is not None:
            bar.close()
    results = [done[i] for i in range(n)]
    summary = summarize(results)
    worst = None
    ok = [r for r in results if "metrics" in r]
    if ok:
        worst = max(ok, key=lambda r: r["cost"])
        (task, res), = runner.run([Task(key=f"worst-v{worst['index']}", engine=study_cfg.engine,
                                        starts=study_cfg.start_for(params, worst["plant"]),
                                        stop_time=study_cfg.stop_time, signals=study_cfg.signals, limits=limits,
                                        reference=study_cfg.reference, traces=True)], timeout=study_cfg.timeout)
        if not isinstance(res, Exception):
            worst["traces"] = res["traces"]
    importances = factor_importances(results, [f.name for f in variations.factors], variations)
    summary["importances"] = importances
    summary["worst_index"] = None if worst is None else worst["index"]
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    write_report(results, summary, worst, study_cfg, params, out_dir)
    return summary


def summarize(results) -> dict:
    ok = [r for r in results if "metrics" in r]
    failed = [r for r in results if "error" in r or r.get("violations")]
    out = {"runs": len(results), "errors": sum(1 for r in results if "error" in r),
           "failures": len(failed), "failure_rate": len(failed) / max(len(results), 1), "metrics": {}}
    for k in ("MAE", "MAAE", "IAE", "max_u", "activity", "saturated", "pinned"):
        a = np.array([r["metrics"][k] for r in ok], dtype=float)
        if len(a):
            out["metrics"][k] = {"mean": float(a.mean()), "std": float(a.std()), "p95": float(np.percentile(a, 95)),
                                 "min": float(a.min()), "max": float(a.max())}
    return out


def _spearman(x, y):
    rx = np.argsort(np.argsort(x)).astype(float)
    ry = np.argsort(np.argsort(y)).astype(float)
    if rx.std() == 0 or ry.std() == 0:
        return 0.0
    return float(np.corrcoef(rx, ry)[0, 1])


def factor_importances(results, names, variations) -> dict:
    """{factor: {"ped_anova": importance of MAE, "spearman": rank correlation with MAE}}."""
    ok = [r for r in results if "metrics" in r]
    if len(ok) < 4 or not names:
        return {}
    mae = np.array([r["metrics"]["MAE"] for r in ok])
    out = {n: {"spearman": _spearman(np.array([r["factors"][n] for r in ok], dtype=float), mae)} for n in names}
    try:
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        st = optuna.create_study(direction="minimize")
        dists = {}
        for f in variations.factors:
            lo, hi = f.bounds()
            lo = min(lo, min(r["factors"][f.name] for r in ok))
            hi = max(hi, max(r["factors"][f.name] for r in ok))
            dists[f.name] = optuna.distributions.FloatDistribution(float(lo), float(hi) if hi > lo else float(lo) + 1)
        for r, v in zip(ok, mae):
            st.add_trial(optuna.trial.create_trial(params={n: float(r["factors"][n]) for n in names},
                                                   distributions=dists, value=float(v)))
        imp = optuna.importance.get_param_importances(
            st, evaluator=optuna.importance.PedAnovaImportanceEvaluator())
        for n in names:
            out[n]["ped_anova"] = float(imp.get(n, 0.0))
    except Exception as e:  # too few distinct runs for PED-ANOVA: the correlations stand alone
        for n in names:
            out[n]["ped_anova"] = None
        out["_note"] = f"PED-ANOVA not computed: {e}"
    return out


def write_report(results, summary, worst, study_cfg, params, out_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in results if "metrics" in r]
    if ok:
        fig, axes = plt.subplots(1, 3, figsize=(11, 3))
        for ax, (k, label) in zip(axes, [("MAE", "MAE [mm]"), ("MAAE", "max |e| [mm]"), ("max_u", "max |u| [V]")]):
            ax.hist([r["metrics"][k] for r in ok], bins=max(5, min(30, len(ok) // 2)))
            ax.set_xlabel(label)
        axes[0].set_ylabel("runs")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "histograms.png"), dpi=110)
        plt.close(fig)
    if worst is not None and "traces" in worst:
        tr = worst["traces"]
        sig = study_cfg.signals
        t = np.array(tr["t"])
        gain = sig.get("switching_gain") if sig.get("switching_gain") in tr else None
        fig, axes = plt.subplots(4 if gain else 3, 1, figsize=(8, 8.5 if gain else 6.5), sharex=True,
                                 constrained_layout=True)
        axes[0].plot(t, tr[sig["reference"]], "k--", lw=0.9, label=f"reference ({sig['reference']})")
        axes[0].plot(t, tr[sig["position"]], lw=0.8, label=f"position ({sig['position']})")
        axes[0].legend(fontsize=8)
        axes[0].set_ylabel("position [m]")
        axes[1].plot(t, (np.array(tr[sig["position"]]) - np.array(tr[sig["reference"]])) * 1e3, lw=0.8,
                     label="e = position − reference")
        axes[1].set_ylabel("e [mm]")
        axes[1].legend(fontsize=8)
        axes[2].plot(t, tr[sig["command"]], lw=0.6, label=f"command ({sig['command']})")
        axes[2].set_ylabel("u [V]")
        axes[2].legend(fontsize=8)
        if gain:
            # Its own panel with its own unit: on a twin axis of u its label was cut off.
            axes[3].plot(t, tr[gain], "C1", lw=0.8, label=f"switching gain ({gain})")
            axes[3].set_ylabel("k_s [m/s³]")
            axes[3].legend(fontsize=8)
        for ax in axes:
            ax.grid(alpha=0.3)
        axes[-1].set_xlabel("t [s]")
        fig.suptitle(f"worst case: run {worst['index']}")
        fig.savefig(os.path.join(out_dir, "worst_case.png"), dpi=110)
        plt.close(fig)
    lines = ["# Monte-Carlo analysis", "",
             f"- loop: `{study_cfg.loop.source}` ({study_cfg.engine}), {study_cfg.stop_time:g} s per run",
             "- controller parameters: " + (", ".join(f"`{k}` = {v:.6g}" for k, v in params.items()) or "the loop's own")
             + "".join(f"; start value `{k}` = {v}" for k, v in study_cfg.start.get(study_cfg.controller, {}).items()
                       if k not in params),
             f"- runs: {summary['runs']}, errors: {summary['errors']}, failures (error or a violated constraint): "
             f"{summary['failures']} = {100 * summary['failure_rate']:.1f} %", "",
             "| metric | mean | std | p95 | min | max |", "|---|---|---|---|---|---|"]
    from .outputs import METRIC_UNITS

    for k, s in summary["metrics"].items():
        unit = METRIC_UNITS.get(k, "")
        lines.append(f"| {k}{f' [{unit}]' if unit else ''} | {s['mean']:.4g} | {s['std']:.3g} | {s['p95']:.4g} | {s['min']:.4g} | {s['max']:.4g} |")
    if summary["runs"] < SMALL_SAMPLE:
        lines += ["", f"Caution: {summary['runs']} runs. Below {SMALL_SAMPLE} runs the spread, the p95 and the "
                      "failure rate are rough, and a rank correlation or an importance is mostly chance (with 4 "
                      "runs a factor that does nothing shows ρ = ±1 once in twelve); run more (-n) before you read "
                      "the factors' order from the table below."]
    imp = {k: v for k, v in summary.get("importances", {}).items() if not k.startswith("_")}
    if imp:
        lines += ["", "## Which plant factors matter (for MAE)", "", "| factor | PED-ANOVA importance | Spearman ρ |",
                  "|---|---|---|"]
        for k, v in sorted(imp.items(), key=lambda kv: -(kv[1].get("ped_anova") or abs(kv[1]["spearman"]))):
            pa = v.get("ped_anova")
            lines.append(f"| {k} | {'–' if pa is None else f'{pa:.3f}'} | {v['spearman']:+.3f} |")
        if "_note" in summary["importances"]:
            lines += ["", summary["importances"]["_note"]]

    lines += ["", "![histograms](histograms.png)", "", "![worst case](worst_case.png)", "",
              "## Runs", "", "| run | cost [mm s] | MAE [mm] | max abs e [mm] | max abs u [V] | violations / error |",
              "|---|---|---|---|---|---|"]
    for r in results:
        if "metrics" in r:
            m = r["metrics"]
            lines.append(f"| {r['index']} | {r['cost']:.4g} | {m['MAE']:.4g} | {m['MAAE']:.4g} | {m['max_u']:.3g} | "
                         f"{', '.join(r['violations'])} |")
        else:
            lines.append(f"| {r['index']} | – | – | – | – | {r['error']} |")
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
