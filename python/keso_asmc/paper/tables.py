"""Markdown tables of the measured numbers beside the paper's (used by the report, the
docs page docs/src/experiments.md and the console)."""
from __future__ import annotations

from .experiments import (
    CLOSED_LOOP_RUNS,
    OBSERVER_RUNS,
    PAPER_D1,
    PAPER_KS_PEAK,
    PAPER_SWITCHING,
    PAPER_TABLE2,
    PAPER_TABLE3,
    LARGE_OFFSET,
    LARGE_RUN,
    LAYER_RUN,
    LEGACY_RUN,
    START_OFFSET,
    STARTUP_RUNS,
    SWITCHING_DEFAULT_RUNS,
    SWITCHING_RUNS,
)


def _f(x, digits=4):
    return "" if x is None else f"{x:.{digits}f}"


def table2(summary):
    """Table 2's layout: mean / std of |x_hat - x| per state; ours, then the paper's."""
    obs = summary["observers"]
    lines = [
        "| measurement | observer | x1 mean [mm] | x1 std | x2 mean [m/s] | x2 std | x3 mean [m/s²] | x3 std | paper x1 mean / std | paper x2 mean / std | paper x3 mean / std |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, label, _obs, noisy in OBSERVER_RUNS:
        r = obs[key]
        p = PAPER_TABLE2.get(key)
        paper = [f"{p[s][0]:.4f} / {p[s][1]:.4f}" if p else "–" for s in ("x1", "x2", "x3")]
        lines.append(
            f"| {'with noise' if noisy else 'without noise'} | {label} | "
            + " | ".join(f"{r[s][0]:.4f} | {r[s][1]:.4f}" for s in ("x1", "x2", "x3"))
            + " | " + " | ".join(paper) + " |"
        )
    return "\n".join(lines)


def noise_table(summary):
    obs = summary["observers"]
    lines = [
        "| observer (noisy measurement) | x2_hat high-pass std [m/s] | x3_hat high-pass std [m/s²] | d_hat high-pass std [V] | std of x2_hat - v [m/s] | std of x3_hat - a [m/s²] |",
        "|---|---|---|---|---|---|",
    ]
    for key, label, _obs, noisy in OBSERVER_RUNS:
        if not noisy:
            continue
        r = obs[key]
        lines.append(
            f"| {label} | {r['x2_hat']:.4g} | {r['x3_hat']:.4g} | {r['d_hat']:.4g} | {r['x2_err_std']:.4g} | {r['x3_err_std']:.4g} |"
        )
    return "\n".join(lines)


def switching_table(summary, group="switching", runs=SWITCHING_RUNS):
    """IV.C's runs of `group` ("switching": the paper's settings; "switching-defaults": the FMU's
    defaults) beside the paper's numbers."""
    sw = summary[group]
    lines = [
        "| switching gain | max \\|e\\| [mm] | paper max \\|e\\| [mm] | max k_s [m/s³] | max k_s within 0.3 s after each chamber swap |",
        "|---|---|---|---|---|",
    ]
    for key, label, _c in runs:
        r = sw[key]
        at = ", ".join(f"{k:.0f} (t = {t:.2f} s)" for k, t in zip(r["ks_at_swaps"], r["swaps"]))
        paper = PAPER_SWITCHING["C." + key.rsplit(".", 1)[-1]]
        lines.append(f"| {label} | {r['max_e']:.3f} | {paper:.2f} | {r['max_ks']:.0f} | {at} |")
    if group == "switching":
        lines.append(f"\nThe paper's adaptive gain peaks at {PAPER_KS_PEAK:.0f} (Fig. 9).")
    return "\n".join(lines)


def price_table(summary):
    """KESO-ASMC with the defaults against the Legacy preset and the scaled layer, same run:
    MAE, MAAE and TV(u), with the ratios to Legacy."""
    cl = summary["closed-loop"]
    new, layer, old = cl["D.ASMC"], cl.get(LAYER_RUN[0]), cl.get(LEGACY_RUN[0])
    if old is None or layer is None:
        return ""
    lines = [
        "| KESO-ASMC, noisy, first two cycles | defaults | defaults, boundaryLayerPeriods = 1 | preset = Legacy |",
        "|---|---|---|---|",
    ]
    for name, key, fmt in (("MAE [mm]", "MAE", ".3f"), ("MAAE [mm]", "MAAE", ".2f"), ("TV(u) = Σ\\|Δu\\| [V]", "u_tv", ".0f")):
        cells = [f"{r[key]:{fmt}} ({r[key] / old[key]:.2f} x)" for r in (new, layer)]
        lines.append(f"| {name} | {cells[0]} | {cells[1]} | {old[key]:{fmt}} |")
    return "\n".join(lines)


def table3(summary):
    cl = summary["closed-loop"]
    lines = [
        "| controller | MAAE [mm] | MAE [mm] | IAE [mm s] | paper MAAE | paper MAE | paper IAE | std of Δu per sample [V] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    order = {"D.PID": 0, "D.ASMC": 1, "D.SMC": 2}  # the paper's row order
    for key, label, _c, _stop in sorted(CLOSED_LOOP_RUNS, key=lambda r: order[r[0]]):
        r, p = cl[key], PAPER_TABLE3[key]
        lines.append(
            f"| {label} | {r['MAAE']:.2f} | {r['MAE']:.3f} | {r['IAE']:.2f} | {p['MAAE']:.2f} | {p['MAE']:.2f} | {p['IAE']:.2f} | {r['u_noise']:.4f} |"
        )
    return "\n".join(lines)


def d1_table(summary):
    d = summary["closed-loop"]["D1"]
    return "\n".join(
        [
            "| KESO-ASMC, noisy, cycles 3-4 | ours | paper |",
            "|---|---|---|",
            f"| max \\|e\\| [mm] | {d['max_e']:.3f} | {PAPER_D1['max_e']:.2f} |",
            f"| max \\|x1_hat - x1\\| [mm] | {d['x1_amp']:.3f} | {PAPER_D1['x1_amp']:.2f} |",
            f"| max k_s [m/s³] | {d['max_ks']:.0f} | {PAPER_D1['max_ks']:.0f} |",
            f"| correlation of e with x1_hat - x1 | {d['corr_e_x1err']:.2f} | ≈ -1 (Fig. 10: mirror images) |",
        ]
    )


def startup_table(summary):
    st = summary["startup"]
    lines = [
        f"| controller, start {START_OFFSET * 1e3:.0f} mm above the reference | MAAE [mm] | MAE [mm] | IAE [mm s] | "
        "paper MAAE | paper MAE | paper IAE | max k_s [m/s³] (at t [s]) | time at the cap 8000 [ms] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    paper = {"S.ASMC": "D.ASMC", "S.SMC": "D.SMC", "S.PID": "D.PID"}
    for key, label, c in STARTUP_RUNS:
        r, p = st[key], PAPER_TABLE3[paper[key]]
        ks = f"{r['max_ks']:.0f} ({r['t_max_ks']:.3f})" if c["controllerKind"] == "ASMC" else "–"
        cap = f"{r['t_cap'] * 1e3:.0f}" if c["controllerKind"] == "ASMC" else "–"
        lines.append(f"| {label} | {r['MAAE']:.2f} | {r['MAE']:.3f} | {r['IAE']:.2f} | {p['MAAE']:.2f} | "
                     f"{p['MAE']:.2f} | {p['IAE']:.2f} | {ks} | {cap} |")
    big = st[LARGE_RUN[0]]
    lines.append(f"\nKESO-ASMC from a {LARGE_OFFSET * 1e3:.0f} mm start offset: max k_s {big['max_ks']:.0f} at t = "
                 f"{big['t_max_ks']:.3f} s, {big['t_cap'] * 1e3:.0f} ms at the cap; MAE {big['MAE']:.3f} mm, "
                 f"IAE {big['IAE']:.2f} mm s over the first two cycles.")
    return "\n".join(lines)


def all_tables(summary):
    parts = []
    if "observers" in summary:
        parts += ["### IV.B observers (Table 2)", table2(summary), "", noise_table(summary)]
    if "switching" in summary:
        parts += ["", "### IV.C switching gain (Figs. 8, 9)", switching_table(summary)]
    if "switching-defaults" in summary:
        parts += ["", "### IV.C with the FMU's defaults (known state)",
                  switching_table(summary, "switching-defaults", SWITCHING_DEFAULT_RUNS)]
    if "closed-loop" in summary:
        parts += ["", "### IV.D closed loop (Table 3: first two cycles from start)", table3(summary), "", d1_table(summary)]
        if price_table(summary):
            parts += ["", "The defaults' price (the same run):", "", price_table(summary)]
    if "startup" in summary:
        parts += ["", "### IV.D.2 from a start offset (first two cycles)", startup_table(summary)]
    return "\n".join(parts).strip() + "\n"
