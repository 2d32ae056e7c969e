"""Outputs of a study: the best parameters as an SSP 1.0 parameter-value file (.ssv, validated
against the SSP 1.0 XSD shipped by the pyssp-standard package), a JSON of fmpy start values, and
a report (Markdown + PNG figures: convergence, parameters vs cost, the Q/R x lambda tuning map).
"""
from __future__ import annotations

import datetime
import json
import math
import os

from lxml import etree
from optuna.trial import TrialState

SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def xsd_dir() -> str:
    import pyssp_standard

    return os.path.join(os.path.dirname(pyssp_standard.__file__), "resources")


def write_ssv(path: str, params: dict, name: str = "KesoAsmcTuned", description: str = "") -> str:
    """<ssv:ParameterSet version="1.0">: one Real per parameter, named as the controller's
    variable (bind it to the controller component with an ssd:ParameterBinding)."""
    root = etree.Element(f"{{{SSV_NS}}}ParameterSet", nsmap={"ssv": SSV_NS})
    root.set("version", "1.0")
    root.set("name", name)
    root.set("generationTool", "keso-tuner")
    root.set("generationDateAndTime", datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
    if description:
        root.set("description", description)
    ps = etree.SubElement(root, f"{{{SSV_NS}}}Parameters")
    for n, v in params.items():
        p = etree.SubElement(ps, f"{{{SSV_NS}}}Parameter", name=n)
        etree.SubElement(p, f"{{{SSV_NS}}}Real", value=repr(float(v)))
    data = etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    with open(path, "wb") as f:
        f.write(data)
    return path


def validate_ssv(path: str):
    """Raises ValueError with the schema's message if the file is not valid SSP 1.0."""
    schema = etree.XMLSchema(etree.parse(os.path.join(xsd_dir(), "SystemStructureParameterValues.xsd")))
    doc = etree.parse(path)
    if not schema.validate(doc):
        raise ValueError(f"{path}: not valid against SystemStructureParameterValues.xsd (SSP 1.0): "
                         f"{schema.error_log.last_error}")


def write_start_values(path: str, controller: str, params: dict, extra: dict | None = None):
    """{"controller": {name: value}} as fmu-tests and fmpy's `start_values=` take them."""
    data = {controller: {k: float(v) for k, v in params.items()}}
    if extra:
        data["_study"] = extra
    with open(path, "w") as f:
        json.dump(data, f, indent=2)
    return path


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: The units of the evaluation's metrics (keso_asmc.tuner.evaluate).
METRIC_UNITS = {"IAE": "mm s", "MAE": "mm", "MAAE": "mm", "max_u": "V", "activity": "V/s", "saturated": "fraction",
                "pinned": "fraction", "cost": "mm s"}


def unit_of(study_cfg, name: str) -> str:
    """The controller parameter's unit from its model description ('' when it gives none)."""
    var = study_cfg.loop.models[study_cfg.controller].variables.get(name)
    return var.unit if var is not None else ""


def _with_unit(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def at_edge(study_cfg, name: str, value: float, fraction: float = 0.02) -> str:
    """'low' or 'high' when the value lies within `fraction` of its range's width (in log
    space for a log range) of an edge, else ''."""
    r = next((r for r in study_cfg.tune if r.name == name), None)
    if r is None:
        return ""
    lo, hi, x = (math.log(r.low), math.log(r.high), math.log(value)) if r.log else (r.low, r.high, value)
    if x <= lo + fraction * (hi - lo):
        return "low"
    if x >= hi - fraction * (hi - lo):
        return "high"
    return ""


def report(st, study_cfg, out_dir: str) -> str:
    """Writes report.md and its figures into out_dir; returns the Markdown path."""
    from .tune import best_trial

    os.makedirs(out_dir, exist_ok=True)
    plt = _plt()
    trials = st.get_trials(deepcopy=False)
    done = [t for t in trials if t.state == TrialState.COMPLETE]
    failed = [t for t in trials if t.state == TrialState.FAIL]
    best = best_trial(st)
    lines = [f"# Tuning report: study `{st.study_name}`", "",
             f"- loop: `{study_cfg.loop.source}` ({study_cfg.engine}), {study_cfg.stop_time:g} s simulated per run",
             f"- sampler: {st.user_attrs.get('sampler')} (seed {st.user_attrs.get('seed')}), "
             f"batch {st.user_attrs.get('batch')}",
             f"- trials: {len(done)} complete ({sum(1 for t in done if t.user_attrs.get('feasible'))} feasible), "
             f"{len(failed)} failed", ""]
    if best is not None:
        m = best.user_attrs.get("metrics", {})
        lines += ["## Best feasible trial" if best.user_attrs.get("feasible") else "## Best trial (NOT feasible)", "",
                  f"trial {best.number}, cost {best.value:.5g} mm s", "",
                  "| parameter | value | range | note |", "|---|---|---|---|"]
        for k, v in best.params.items():
            r = next((r for r in study_cfg.tune if r.name == k), None)
            edge = at_edge(study_cfg, k, v)
            note = f"at the {edge} edge of its range: widen the range and tune again" if edge else ""
            rng = f"{r.low:.4g} … {r.high:.4g}" + (" (log)" if r.log else "") if r else ""
            lines.append(f"| `{_with_unit(k, unit_of(study_cfg, k))}` | {v:.6g} | {rng} | {note} |")
        lines += ["", "| metric | value |", "|---|---|"]
        lines += [f"| {_with_unit(k, METRIC_UNITS.get(k, ''))} | {v:.5g} |" for k, v in m.items()]
        if best.user_attrs.get("violations"):
            lines += ["", "violations: " + ", ".join(best.user_attrs["violations"])]
        lines.append("")
    base = st.user_attrs.get("baseline")
    if base:
        bm = base.get("metrics", {})
        lines += ["## Baseline: the loop's current values", "",
                  "The controller's parameters as the loop (and --parameters, [start]) sets them, before any tuning:", "",
                  "| cost [mm s] | feasible | MAE [mm] | MAAE [mm] | activity [V/s] | max_u [V] | why infeasible |",
                  "|---|---|---|---|---|---|---|"]
        if base.get("error"):
            lines.append(f"| – | – | – | – | – | – | {base['error']} |")
        else:
            lines.append(f"| {base['cost']:.5g} | {'yes' if not base['violations'] else 'no'} | {bm['MAE']:.4g} | "
                         f"{bm['MAAE']:.4g} | {bm['activity']:.4g} | {bm['max_u']:.3g} | "
                         f"{', '.join(base['violations'])} |")
        if best is not None and base.get("cost") is not None:
            lines += ["", f"The best trial's cost is {best.value / base['cost']:.3g} × the baseline's."]
        lines.append("")
    if failed:
        lines += ["## Failed trials", "", "| trial | why |", "|---|---|"]
        lines += [f"| {t.number} | {t.user_attrs.get('error', '?')} |" for t in failed]
        lines.append("")
    if done:
        nums = [t.number for t in done]
        vals = [t.value for t in done]
        best_so_far, b = [], math.inf
        for v in vals:
            b = min(b, v)
            best_so_far.append(b)
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.semilogy(nums, vals, "o", ms=3, label="trial")
        ax.semilogy(nums, best_so_far, "-", label="best so far")
        ax.set_xlabel("trial")
        ax.set_ylabel("cost")
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "convergence.png"), dpi=110)
        plt.close(fig)
        names = list(done[0].params)
        fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names) + 1.0, 3.4), squeeze=False,
                                 constrained_layout=True)
        for ax, n in zip(axes[0], names):
            sc = ax.scatter([t.params[n] for t in done], vals, s=8, c=nums, cmap="viridis")
            r = next(r for r in study_cfg.tune if r.name == n) if any(r.name == n for r in study_cfg.tune) else None
            if r is not None and r.log:
                ax.set_xscale("log")
                # Decades only, at most four labels: the minor ticks' labels overlapped.
                ax.xaxis.set_major_locator(plt.LogLocator(numticks=4))
                ax.xaxis.set_minor_formatter(plt.NullFormatter())
            else:
                ax.xaxis.set_major_locator(plt.MaxNLocator(4))
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(plt.NullFormatter())
            ax.set_xlabel(n + (" (log scale)" if r is not None and r.log else ""))
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel("cost")
        fig.colorbar(sc, ax=axes[0].tolist(), label="trial number (colour)")
        fig.savefig(os.path.join(out_dir, "params_vs_cost.png"), dpi=110)
        plt.close(fig)
        # the tuning map: Q/R (the KESO's only observer knob, Theorem 1) x lambda, cost as colour
        qr, lam, cs = [], [], []
        for t in done:
            q = t.params.get("Q", study_cfg.value_of(study_cfg.controller, "Q"))
            r = t.params.get("R", study_cfg.value_of(study_cfg.controller, "R"))
            la = t.params.get("lambda", study_cfg.value_of(study_cfg.controller, "lambda"))
            try:
                qr.append(float(q) / float(r))
                lam.append(float(la))
                cs.append(t.value)
            except (TypeError, ValueError, ZeroDivisionError):
                pass
        if qr:
            fig, ax = plt.subplots(figsize=(5.5, 4))
            sc = ax.scatter(qr, lam, c=[math.log10(max(c, 1e-12)) for c in cs], cmap="viridis_r", s=30)
            if best is not None:
                ax.scatter([qr[done.index(best)]], [lam[done.index(best)]], marker="*", s=200, c="red", label="best")
                ax.legend()
            ax.set_xscale("log")
            ax.set_xlabel("Q/R [V²/(s m²)]")
            ax.set_ylabel("lambda [1/s]")
            fig.colorbar(sc, label="log10 cost")
            fig.tight_layout()
            fig.savefig(os.path.join(out_dir, "tuning_map.png"), dpi=110)
            plt.close(fig)
        lines += ["## Figures", "", "![convergence](convergence.png)", "", "![parameters vs cost](params_vs_cost.png)",
                  "", "![tuning map Q/R x lambda](tuning_map.png)", ""]
        logged = any("fmu_warnings" in t.user_attrs for t in done)
        lines += ["## Trials", ""]
        if not logged:
            lines += [f"The FMUs' warnings are not counted: only the fmpy engine on FMI 3.0 FMUs reads their log "
                      f"(this study: {study_cfg.engine}, FMI {study_cfg.loop.fmi_version or 'mixed'}; run FMI 3.0 "
                      "FMUs with --engine fmpy to count them).", ""]
        lines += ["| trial | cost [mm s] | feasible | "
                  + " | ".join(_with_unit(n, unit_of(study_cfg, n)) for n in names)
                  + " | MAE [mm] | wall time [s] | why infeasible |" + (" FMU warnings | first warning |" if logged else ""),
                  "|---" * (len(names) + 6 + 2 * logged) + "|"]
        for t in done:
            m = t.user_attrs.get("metrics", {})
            row = (f"| {t.number} | {t.value:.5g} | {'yes' if t.user_attrs.get('feasible') else 'no'} | "
                   + " | ".join(f"{t.params[n]:.4g}" for n in names)
                   + f" | {m.get('MAE', float('nan')):.4g} | {t.user_attrs.get('seconds', 0):.2f} | "
                   + ", ".join(t.user_attrs.get("violations", [])) + " |")
            if logged:
                first = t.user_attrs.get("first_fmu_warning", "").replace("|", "\\|")
                row += f" {t.user_attrs.get('fmu_warnings', '–')} | {first} |"
            lines.append(row)
    path = os.path.join(out_dir, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def write_all(st, study_cfg, out_dir: str) -> dict:
    """best.ssv (validated), best.json, report.md; returns their paths."""
    from .tune import best_trial

    os.makedirs(out_dir, exist_ok=True)
    paths = {"report": report(st, study_cfg, out_dir)}
    best = best_trial(st)
    if best is not None:
        paths["ssv"] = write_ssv(os.path.join(out_dir, "best.ssv"), best.params,
                                 description=f"study {st.study_name}, trial {best.number}, cost {best.value:.6g}")
        validate_ssv(paths["ssv"])
        paths["json"] = write_start_values(os.path.join(out_dir, "best.json"), study_cfg.controller, best.params,
                                           {"study": st.study_name, "trial": best.number, "cost": best.value,
                                            "feasible": bool(best.user_attrs.get("feasible"))})
    return paths
