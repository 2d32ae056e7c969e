"""The scorecard: each qualitative finding of Sections IV.B-IV.D of Lao & Chen (2024) as one row,
decided from the measured summary (experiments.summarize) of one plant scenario.

The report prints it at its top (one column per scenario); test_paper_findings.py turns every
row of every scenario into a test, strict-xfail where EXPECTED records that the finding does not
hold on that scenario. EXPECTED is the only hand-written part: when a row changes its verdict the
test turns red (a failure, or an unexpected pass of a strict xfail), and EXPECTED is updated
with the commit that changed the behaviour."""
from __future__ import annotations

from dataclasses import dataclass

from .experiments import KS_CAP, LARGE_OFFSET, START_OFFSET, PAPER_D1, PAPER_KS_PEAK, PAPER_SWITCHING, PAPER_TABLE2, PAPER_TABLE3


@dataclass(frozen=True)
class Row:
    id: str  # stable identifier, e.g. "T3.order.MAE"
    where: str  # the paper's table, figure or section
    claim: str  # the finding, in words
    paper: str  # the paper's numbers behind it
    ours: str  # our numbers
    holds: bool | None  # None: the runs it needs are not in the summary


def _fmt(values, digits=3):
    return ", ".join(f"{v:.{digits}f}" for v in values)


def _order(values):
    return all(a < b for a, b in zip(values, values[1:]))


def rows(summary) -> list[Row]:
    """Every row whose runs are in `summary` (a row whose runs are missing has holds = None)."""
    out = []

    def add(id, where, claim, paper, fn, needs):
        if needs not in summary:
            out.append(Row(id, where, claim, paper, "not run", None))
            return
        ours, holds = fn(summary[needs])
        out.append(Row(id, where, claim, paper, ours, bool(holds)))

    t2 = PAPER_TABLE2
    # ---- IV.B, Table 2 and Figs. 4-7 ----
    add("T2.clean.x1", "Table 2", "without noise LESO observes x1 better than KESO (K1)",
        f"mean |x̃1| LESO {t2['B.clean.LESO']['x1'][0]} < K1 {t2['B.clean.K1']['x1'][0]} mm",
        lambda o: (f"LESO {o['B.clean.LESO']['x1'][0]:.4f}, K1 {o['B.clean.K1']['x1'][0]:.4f} mm",
                   o["B.clean.LESO"]["x1"][0] < o["B.clean.K1"]["x1"][0]), "observers")
    add("T2.noisy.best", "Table 2", "with noise KESO (K1) has the smallest mean x1 and x2 errors of K1, K2, LESO",
        "x1: K1 0.0917 < LESO 0.1459 < K2 0.4295 mm; x2: K1 0.0020 < K2 0.0055 < LESO 0.0187 m/s",
        lambda o: (
            "x1: " + _fmt([o[k]["x1"][0] for k in ("B.noisy.K1", "B.noisy.LESO", "B.noisy.K2")], 4)
            + " mm; x2: " + _fmt([o[k]["x2"][0] for k in ("B.noisy.K1", "B.noisy.K2", "B.noisy.LESO")], 4) + " m/s",
            all(o["B.noisy.K1"][s][0] < min(o["B.noisy.K2"][s][0], o["B.noisy.LESO"][s][0]) for s in ("x1", "x2"))),
        "observers")
    add("T2.noisy.leso", "Table 2", "with noise LESO's mean x2 and x3 errors exceed KESO (K1)'s",
        "x2 0.0187 > 0.0020 m/s, x3 1.198 > 0.0527 m/s²",
        lambda o: (f"x2 {o['B.noisy.LESO']['x2'][0]:.4f} vs {o['B.noisy.K1']['x2'][0]:.4f} m/s, "
                   f"x3 {o['B.noisy.LESO']['x3'][0]:.3f} vs {o['B.noisy.K1']['x3'][0]:.3f} m/s²",
                   all(o["B.noisy.LESO"][s][0] > o["B.noisy.K1"][s][0] for s in ("x2", "x3"))), "observers")
    add("T2.noisy.K2", "Table 2, Fig. 7", "with noise K2 has the larger x1 error than K1 (about 3x at the maximum)",
        "mean |x̃1| K2 0.4295 > K1 0.0917 mm",
        lambda o: (f"K2 {o['B.noisy.K2']['x1'][0]:.4f}, K1 {o['B.noisy.K1']['x1'][0]:.4f} mm",
                   o["B.noisy.K2"]["x1"][0] > o["B.noisy.K1"]["x1"][0]), "observers")
    add("F7.K2.smooth", "Fig. 7(d)", "K2's disturbance estimate is smoother than K1's",
        "smoother d̂ (figure, no number)",
        lambda o: (f"d̂ high-pass std K2 {o['B.noisy.K2']['d_hat']:.4g}, K1 {o['B.noisy.K1']['d_hat']:.4g} V",
                   o["B.noisy.K2"]["d_hat"] < o["B.noisy.K1"]["d_hat"]), "observers")
    add("F6.leso.noise", "Figs. 6, 7", "LESO passes far more (>= 5x) measurement noise into x̂2, x̂3, d̂ than KESO (K1)",
        "x3 error 1.198 vs 0.0527 m/s² (23x)",
        lambda o: ("ratios of high-pass std x̂2, x̂3, d̂: "
                   + _fmt([o["B.noisy.LESO"][s] / o["B.noisy.K1"][s] for s in ("x2_hat", "x3_hat", "d_hat")], 1),
                   all(o["B.noisy.LESO"][s] > 5 * o["B.noisy.K1"][s] for s in ("x2_hat", "x3_hat", "d_hat"))),
        "observers")
    add("F7.cutoff", "Fig. 7", "the 10 Hz pre-filter removes more noise than 25 Hz but lags more (larger x1 error)",
        "figure, no number",
        lambda o: (f"x̂3 high-pass std {o['B.noisy.LPF10']['x3_hat']:.3f} vs {o['B.noisy.LPF25']['x3_hat']:.3f} m/s², "
                   f"x1 {o['B.noisy.LPF10']['x1'][0]:.3f} vs {o['B.noisy.LPF25']['x1'][0]:.3f} mm",
                   o["B.noisy.LPF10"]["x3_hat"] < o["B.noisy.LPF25"]["x3_hat"]
                   and o["B.noisy.LPF10"]["x1"][0] > o["B.noisy.LPF25"]["x1"][0]), "observers")
    # ---- IV.C, Figs. 8, 9 ----
    p = PAPER_SWITCHING
    add("F8.order", "Fig. 8", "max |e|: adaptive k_s < k_s = 500 < k_s = 200 (known state)",
        f"{p['C.ASMC']} < {p['C.SMC500']} < {p['C.SMC200']} mm",
        lambda s: (_fmt([s[k]["max_e"] for k in ("C.ASMC", "C.SMC500", "C.SMC200")]) + " mm",
                   _order([s[k]["max_e"] for k in ("C.ASMC", "C.SMC500", "C.SMC200")])), "switching")
    add("F8.order.defaults", "Fig. 8", "... and with the FMU's defaults (known state)",
        f"{p['C.ASMC']} < {p['C.SMC500']} < {p['C.SMC200']} mm",
        lambda s: (_fmt([s[f"C.defaults.{k}"]["max_e"] for k in ("ASMC", "SMC500", "SMC200")]) + " mm",
                   _order([s[f"C.defaults.{k}"]["max_e"] for k in ("ASMC", "SMC500", "SMC200")])),
        "switching-defaults")
    add("F9.peak", "Fig. 9", "the adaptive k_s rises above 500 at a chamber swap",
        f"peak {PAPER_KS_PEAK:.0f} at the swap t = 1.1 s",
        lambda s: ((f"{len(s['C.ASMC']['swaps'])} swaps in cycles 3-4, k_s there: "
                    + (_fmt(s["C.ASMC"]["ks_at_swaps"], 0) if s["C.ASMC"]["swaps"] else "–")
                    + f"; peak {s['C.ASMC']['max_ks']:.0f}"),
                   bool(s["C.ASMC"]["ks_at_swaps"]) and max(s["C.ASMC"]["ks_at_swaps"]) > 500), "switching")
    # ---- IV.D.1, Figs. 10-12 ----
    add("F10.mirror", "Fig. 10", "with KESO in the loop e1 mirrors x̃1 (correlation < -0.5)",
        "approximate symmetry about the axis",
        lambda c: (f"correlation {c['D1']['corr_e_x1err']:.2f}", c["D1"]["corr_e_x1err"] < -0.5), "closed-loop")
    add("D1.e_gt_x1", "IV.D.1", "max |e1| slightly exceeds the amplitude of x̃1 (within a factor 2)",
        f"{PAPER_D1['max_e']} > {PAPER_D1['x1_amp']} mm",
        lambda c: (f"{c['D1']['max_e']:.3f} vs {c['D1']['x1_amp']:.3f} mm",
                   c["D1"]["x1_amp"] < c["D1"]["max_e"] <= 2 * c["D1"]["x1_amp"]), "closed-loop")

    # The same settings on both sides: IV.D runs the defaults, so the known-state side is IV.C
    # with the defaults.
    def ks_reduced(both):
        sw, cl = both
        return (f"{cl['D1']['max_ks']:.0f} with KESO vs {sw['C.defaults.ASMC']['max_ks']:.0f} known state",
                cl["D1"]["max_ks"] < sw["C.defaults.ASMC"]["max_ks"])

    if "switching-defaults" in summary and "closed-loop" in summary:
        summary = {**summary, "_sw_cl": (summary["switching-defaults"], summary["closed-loop"])}
    add("F12.ks_lower", "Fig. 12", "the adaptive gain peaks lower with KESO in the loop than with the known state",
        f"{PAPER_D1['max_ks']:.0f} < {PAPER_KS_PEAK:.0f}", ks_reduced, "_sw_cl")
    # ---- IV.D.2, Table 3, Figs. 13, 14 ----
    t3 = PAPER_TABLE3
    for metric in ("MAAE", "MAE", "IAE"):
        add(f"T3.order.{metric}", "Table 3", f"{metric}: KESO-ASMC < KESO-SMC < PID (first two cycles)",
            " < ".join(f"{t3[k][metric]:.2f}" for k in ("D.ASMC", "D.SMC", "D.PID")),
            lambda c, m=metric: (", ".join(f"{c[k][m]:.3f}" for k in ("D.ASMC", "D.SMC", "D.PID")),
                                 _order([c[k][m] for k in ("D.ASMC", "D.SMC", "D.PID")])), "closed-loop")
    add("T3.pid3x", "Table 3", "PID's MAE is at least 3x KESO-ASMC's",
        f"{t3['D.PID']['MAE'] / t3['D.ASMC']['MAE']:.1f}x",
        lambda c: (f"{c['D.PID']['MAE'] / c['D.ASMC']['MAE']:.1f}x", c["D.PID"]["MAE"] >= 3 * c["D.ASMC"]["MAE"]),
        "closed-loop")
    add("F14.u_noise", "Fig. 14", "PID's command is noisier than KESO-ASMC's (std of Δu > 2x)",
        "figure, no number",
        lambda c: (f"{c['D.PID']['u_noise']:.4f} vs {c['D.ASMC']['u_noise']:.4f} V",
                   c["D.PID"]["u_noise"] > 2 * c["D.ASMC"]["u_noise"]), "closed-loop")
    add("D2.cap", "IV.D.2", f"at start-up the adaptive k_s goes to its cap {KS_CAP:.0f} (from a {START_OFFSET * 1e3:.0f} mm start offset)",
        f"reaches the maximum permitted {KS_CAP:.0f}",
        lambda st: (f"max k_s {st['S.ASMC']['max_ks']:.0f} at t = {st['S.ASMC']['t_max_ks']:.3f} s "
                    f"(e(0) = {st['S.ASMC']['e0']:.0f} mm, {st['S.ASMC']['t_cap'] * 1e3:.0f} ms at the cap)",
                    st["S.ASMC"]["max_ks"] >= 0.999 * KS_CAP), "startup")
    add("D2.cap.large", "IV.D.2", f"... and from a {LARGE_OFFSET * 1e3:.0f} mm start offset",
        f"reaches the maximum permitted {KS_CAP:.0f}",
        lambda st: (f"max k_s {st['S.ASMC.large']['max_ks']:.0f} at t = {st['S.ASMC.large']['t_max_ks']:.3f} s "
                    f"({st['S.ASMC.large']['t_cap'] * 1e3:.0f} ms at the cap)",
                    st["S.ASMC.large"]["max_ks"] >= 0.999 * KS_CAP), "startup")
    # (MAAE is not compared from the offset: it is the offset itself, e(0), for all three.)
    for metric in ("MAE", "IAE"):
        add(f"S.order.{metric}", "Table 3 (start offset)",
            f"{metric} from the start offset: KESO-ASMC < KESO-SMC < PID",
            " < ".join(f"{t3[k][metric]:.2f}" for k in ("D.ASMC", "D.SMC", "D.PID")),
            lambda st, m=metric: (", ".join(f"{st[k][m]:.3f}" for k in ("S.ASMC", "S.SMC", "S.PID")),
                                  _order([st[k][m] for k in ("S.ASMC", "S.SMC", "S.PID")])), "startup")
    return out


# The verdict each row has on each scenario (measured; see the module docstring). A row missing
# here fails the tests, so a new row has to be given its verdict.
# Measured by `python -m keso_asmc.paper scenarios`; the numbers behind each verdict are in the
# report and in the generated scorecard of docs/src/experiments.md (copies here went stale with
# every rebuild of the plant).
EXPECTED = {
    "calibrated": {
        "T2.clean.x1": True,
        "T2.noisy.best": True,
        "T2.noisy.leso": True,
        "T2.noisy.K2": True,
        "F7.K2.smooth": True,
        "F6.leso.noise": True,
        "F7.cutoff": True,
        "F8.order": True,
        "F8.order.defaults": True,
        "F9.peak": False,
        "F10.mirror": True,
        "D1.e_gt_x1": True,
        "F12.ks_lower": False,
        "T3.order.MAAE": True,
        "T3.order.MAE": True,
        "T3.order.IAE": True,
        "T3.pid3x": True,
        "F14.u_noise": False,
        "D2.cap": True,
        "D2.cap.large": True,
        "S.order.MAE": True,
        "S.order.IAE": True,
    },
    "long-rope": {
        "T2.clean.x1": True,
        "T2.noisy.best": False,
        "T2.noisy.leso": True,
        "T2.noisy.K2": True,
        "F7.K2.smooth": True,
        "F6.leso.noise": False,
        "F7.cutoff": True,
        "F8.order": True,
        "F8.order.defaults": True,
        "F9.peak": True,
        "F10.mirror": True,
        "D1.e_gt_x1": True,
        "F12.ks_lower": False,
        "T3.order.MAAE": True,
        "T3.order.MAE": False,
        "T3.order.IAE": False,
        "T3.pid3x": True,
        "F14.u_noise": False,
        "D2.cap": True,
        "D2.cap.large": True,
        "S.order.MAE": False,
        "S.order.IAE": False,
    },
    "no-rope": {
        "T2.clean.x1": False,
        "T2.noisy.best": True,
        "T2.noisy.leso": True,
        "T2.noisy.K2": True,
        "F7.K2.smooth": True,
        "F6.leso.noise": True,
        "F7.cutoff": True,
        "F8.order": False,
        "F8.order.defaults": False,
        "F9.peak": False,
        "F10.mirror": True,
        "D1.e_gt_x1": True,
        "F12.ks_lower": False,
        "T3.order.MAAE": True,
        "T3.order.MAE": True,
        "T3.order.IAE": True,
        "T3.pid3x": True,
        "F14.u_noise": False,
        "D2.cap": True,
        "D2.cap.large": True,
        "S.order.MAE": True,
        "S.order.IAE": True,
    },
}


def _cell(text):
    return text.replace("|", "\\|")


def table(by_scenario: dict) -> str:
    """Markdown: one row per finding, per scenario 'holds' / 'does NOT hold' with our numbers."""
    names = list(by_scenario)
    cards = {n: {r.id: r for r in rows(s)} for n, s in by_scenario.items()}
    first = cards[names[0]]
    head = "| finding | where | paper | " + " | ".join(names) + " |"
    lines = [head, "|---|---|---|" + "---|" * len(names)]
    for rid, r in first.items():
        cells = []
        for n in names:
            x = cards[n][rid]
            verdict = "not run" if x.holds is None else ("**holds**" if x.holds else "**does NOT hold**")
            cells.append(f"{verdict}: {x.ours}" if x.holds is not None else verdict)
        lines.append("| " + " | ".join(_cell(c) for c in [r.claim, r.where, r.paper, *cells]) + " |")
    return "\n".join(lines)
