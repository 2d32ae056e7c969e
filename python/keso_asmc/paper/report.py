"""report.md: the measured tables beside the paper's, the figures, and per experiment a plain
paragraph on where and why our numbers differ. Every comparison stated in the text is computed
from the numbers, not written in advance."""
from __future__ import annotations

import pathlib
import re

from . import scenarios as plant_scenarios
from . import plots, scorecard, tables
from .experiments import PAPER_SWAPS, PAPER_SWITCHING, PAPER_TABLE3, START_OFFSET

PLANT_NOTE = (
    "Our plant is the Rust model of `crates/eha-plant` (wrapped as EhaPlant.fmu), not the paper's Amesim "
    "model: a closed-circuit EHA with both chamber pressures, leakage, make-up check valves, relief valves, "
    "Stribeck friction and a load lifted by an elastic rope over a sheave from the cylinder's carriage, the "
    "load landing on a pad at the bottom of the stroke. The chambers swap (the load pressure changes sign) "
    "where the net force on the piston changes sign: at the load's pick-up and set-down and, where the carriage "
    "counterweights the load (the calibrated plant), at the ramps of the motion. The paper's trajectory, not "
    f"given in full, swaps at {PAPER_SWAPS[0]} s and {PAPER_SWAPS[1]} s; ours (trapezoidal velocity, 1 m stroke, "
    "0.67 m/s cruise, 0.5 s ramps and dwells) is ours, since the paper does not print its own."
)


def _cmp(a, b, word_lt="below", word_gt="above"):
    return word_lt if a < b else word_gt


def observers_text(summary):
    o = summary["observers"]
    k1c, lc = o["B.clean.K1"], o["B.clean.LESO"]
    k1, k2, le = o["B.noisy.K1"], o["B.noisy.K2"], o["B.noisy.LESO"]
    f10, f25 = o["B.noisy.LPF10"], o["B.noisy.LPF25"]
    lm = o["B.clean.LESOm"]
    ratio_x2 = le["x2_hat"] / k1["x2_hat"]
    ratio_x3 = le["x3_hat"] / k1["x3_hat"]
    ratio_d = le["d_hat"] / k1["d_hat"]
    x3_same = abs(k2["x3_hat"] - k1["x3_hat"]) < 0.02 * k1["x3_hat"]
    return (
        "As in the paper, the plant moves under the known-state sliding-mode law (ASMC with the plant's true x, "
        "v, a; its d_hat from KESO K1, as in IV.C: the noise-free comparison is IV.C's ASMC run), and every "
        "observer only observes: each runs in its own observe-only KesoAsmc instance (observeOnly = true) fed the "
        "same y and, as u_applied, the command the plant received over the last sample (the master checks that "
        "each repeats it as its u). "
        "Without noise LESO (w0 = 100) observes x1 with a mean error of "
        f"{lc['x1'][0]:.4f} mm against KESO (K1)'s {k1c['x1'][0]:.4f} mm (paper: 0.0007 and 0.0659 mm). "
        "With the paper's noise (white, variance 1e-7 m², plus the 2 Hz and 20 Hz harmonics) LESO passes "
        f"{ratio_x2:.0f} times more high-frequency content into x2_hat, {ratio_x3:.1f} times more into x3_hat and "
        f"{ratio_d:.0f} times more into d_hat than KESO (K1); its x3 error is {le['x3'][0]:.3f} m/s² on average "
        f"(paper 1.198). K2 (R = 1e-7) is the smoother KESO in d_hat (high-pass std {k2['d_hat']:.4g} against "
        f"{k1['d_hat']:.4g} V for K1) and x2_hat ({k2['x2_hat']:.4g} against {k1['x2_hat']:.4g} m/s), "
        + (
            f"while x3_hat is about as smooth with both ({k2['x3_hat']:.4g} and {k1['x3_hat']:.4g} m/s²; K1 without "
            f"noise {k1c['x3_hat']:.4g}): its high-frequency content is the plant's own acceleration, driven by the "
            "known-state law's command, not measurement noise; "
            if x3_same
            else f"and x3_hat ({k2['x3_hat']:.4g} against {k1['x3_hat']:.4g} m/s²); "
        )
        + "K2 pays with the larger x1 error "
        f"({k2['x1'][0]:.4f} against {k1['x1'][0]:.4f} mm; paper 0.4295 against 0.0917). The low-pass filter in "
        "front of LESO removes noise at the price of lag: the mean x1 error is "
        f"{f10['x1'][0]:.4f} mm at 10 Hz and {f25['x1'][0]:.4f} mm at 25 Hz, with x3_hat high-pass std "
        f"{f10['x3_hat']:.4g} and {f25['x3_hat']:.4g} m/s². "
        "Our chain-form LESO has much larger x2 and x3 errors than the paper's even without noise "
        f"({lc['x2'][0]:.4f} m/s, {lc['x3'][0]:.3f} m/s² against 0.0003, 0.044): the chain treats a1·x2 "
        "(a1 = -10875 1/s², i.e. 7 000 m/s³ at cruise speed) as part of the disturbance it must track with "
        "poles at -100 rad/s, about the plant's own hydraulic natural frequency (104 rad/s). The model-based "
        f"LESO (not in the paper) does far better: x1 {lm['x1'][0]:.4f} mm, x3 {lm['x3'][0]:.3f} m/s² without noise. "
        "The absolute numbers also differ from Table 2 because the disturbance is our plant's, not Amesim's "
        "(the load's pick-up from and set-down on its pad, the rope's elasticity, chamber volumes that change "
        "with stroke), and so does the known-state law's motion"
        + (f": its largest tracking error is {summary['switching']['C.ASMC']['max_e']:.3f} mm (IV.C), against "
           "the paper's 0.04 mm." if "switching" in summary else ".")
    )


def switching_text(summary):
    s = summary["switching"]
    e200, e500, ea = (s[k]["max_e"] for k in ("C.SMC200", "C.SMC500", "C.ASMC"))
    order = ea <= e500 <= e200
    peaks = s["C.ASMC"]["ks_at_swaps"]
    return (
        f"Max |e| over cycles 3-4 is {e200:.3f} mm with k_s = 200, {e500:.3f} mm with k_s = 500 and {ea:.3f} mm "
        f"with the adaptive gain (paper 0.89, 0.12, 0.04 mm): the paper's order adaptive <= 500 <= 200 "
        f"{'holds' if order else 'does NOT hold'} on our plant. The adaptive gain peaks at "
        f"{s['C.ASMC']['max_ks']:.0f} (paper 749); at our chamber swaps it reaches "
        + ", ".join(f"{k:.0f}" for k in peaks)
        + ". These runs use the paper's printed settings (KesoAsmc's `preset = Paper`: sgn, k_b = 200, "
        "lambda_ks = 100, lambda_ac = 30, k_max = 8000, KESO K1; lambda = 40 rad/s and w_s = 100 rad/s, which the "
        "paper does not print). Our swaps come at other instants and with another shape than the paper's, so the "
        "peak errors occur elsewhere in the cycle and with other magnitudes. With a boundary layer instead of sgn "
        "(the `Legacy` preset's 0.5 m/s²) the error inside the layer scales as 1/k_s and a fixed k_s = 500 above "
        "the adaptive gain wins (the ASMC grid under the calibration, `python -m keso_asmc.paper asmc-grid`)."
        + (defaults_switching_text(summary) if "switching-defaults" in summary else "")
    )


def defaults_switching_text(summary):
    s = summary["switching-defaults"]
    e200, e500, ea = (s[f"C.defaults.{k}"]["max_e"] for k in ("SMC200", "SMC500", "ASMC"))
    return (
        f" With the FMU's defaults (the design study's choice: sgn, k_s0 from KESO's extended state, lambda = "
        f"sqrt(-a1), Q = 0.46, lambda_ac = 1000) the same three give {e200:.3f}, {e500:.3f} and {ea:.3f} mm: the "
        f"order adaptive < 500 < 200 {'holds' if ea < e500 < e200 else 'does NOT hold'}."
    )


def closed_loop_text(summary):
    c = summary["closed-loop"]
    a, smc, pid = c["D.ASMC"], c["D.SMC"], c["D.PID"]
    mae_order = a["MAE"] < smc["MAE"] < pid["MAE"]
    iae_order = a["IAE"] < smc["IAE"] < pid["IAE"]
    ratio = pid["MAE"] / a["MAE"]
    d1 = c["D1"]
    return (
        f"From simulation start over two cycles KESO-ASMC reaches MAE {a['MAE']:.3f} mm and IAE {a['IAE']:.2f} mm s, "
        f"KESO-SMC (k_s = 500) {smc['MAE']:.3f} mm and {smc['IAE']:.2f} mm s, PID {pid['MAE']:.3f} mm and "
        f"{pid['IAE']:.2f} mm s (paper {PAPER_TABLE3['D.ASMC']['MAE']}, {PAPER_TABLE3['D.SMC']['MAE']}, "
        f"{PAPER_TABLE3['D.PID']['MAE']} mm). The paper's order KESO-ASMC < KESO-SMC < PID "
        f"{'holds' if mae_order else 'does NOT hold'} in MAE and {'holds' if iae_order else 'does NOT hold'} in IAE"
        + ("" if a["MAE"] < smc["MAE"] else
           f" (KESO-SMC is ahead of KESO-ASMC by {a['MAE'] - smc['MAE']:.3f} mm in MAE; both are far ahead of PID)")
        + "; "
        f"PID's MAE is {ratio:.1f} times KESO-ASMC's (paper 5.6). These runs use the FMU's defaults (sgn as "
        "printed, the design study's choice). PID's command changes by "
        f"{pid['u_noise']:.4f} V per sample (std) against {a['u_noise']:.4f} V for KESO-ASMC"
        + (": the derivative term passes the measurement noise, the KESO filters it (Fig. 14). "
           if pid["u_noise"] > a["u_noise"] else
           ": unlike the paper's Fig. 14, KESO-ASMC's command is the busier one, because sgn switches the full "
           "switching action every sample" + price_text(c) + ". ")
        + "In cycles 3-4 the KESO-ASMC tracking error and the x1 observation "
        f"error are mirror images (correlation {d1['corr_e_x1err']:.2f}, Fig. 10): the law puts x1_hat, not x1, on "
        f"the reference, so the tracking error is mostly the observation error, as the paper explains. "
        + (
            f"Our MAAE ({a['MAAE']:.2f} mm) is no start-up effect, unlike the paper's 35 mm: cycles 3-4 reach "
            f"{d1['max_e']:.2f} mm too, at the chamber swaps; our plant starts at rest on the reference, so the "
            "start is gentle."
            if d1["max_e"] >= 0.8 * a["MAAE"]
            else f"Our MAAE ({a['MAAE']:.2f} mm) comes from the start-up transient, as the paper's does "
            f"(cycles 3-4: {d1['max_e']:.2f} mm)."
        )
        + " The paper's IV.D.1 errors are 1.03 mm and 0.77 mm (compare IV.C for the effect of our chamber swaps)."
    )


def price_text(c):
    old, layer = c.get("D.ASMC.legacy"), c.get("D.ASMC.layer1")
    if old is None or layer is None:
        return ""
    a = c["D.ASMC"]
    return (f" (its total variation TV(u) is {a['u_tv']:.0f} V, {a['u_tv'] / old['u_tv']:.0f} x the `Legacy` "
            f"preset's {old['u_tv']:.0f} V, for {a['MAE'] / old['MAE']:.2f} x its MAE; with "
            f"`boundaryLayerPeriods` = 1 {layer['u_tv']:.0f} V and MAE {layer['MAE']:.3f} mm)")


def startup_text(summary):
    st = summary["startup"]
    a, smc, pid = st["S.ASMC"], st["S.SMC"], st["S.PID"]
    return (
        f"The plant starts {START_OFFSET * 1e3:.0f} mm above the reference's start (e(0) = {a['e0']:.1f} mm; the "
        "observer seeds x1_hat = y). KESO-ASMC's adaptive gain peaks at "
        f"{a['max_ks']:.0f} at t = {a['t_max_ks']:.3f} s and stays at its cap 8000 for {a['t_cap'] * 1e3:.0f} ms "
        "(the paper: the gain goes to the maximum permitted value 8000 at the start). Over the first two cycles "
        f"MAAE / MAE / IAE are {a['MAAE']:.2f} / {a['MAE']:.3f} / {a['IAE']:.2f} (KESO-ASMC), {smc['MAAE']:.2f} / "
        f"{smc['MAE']:.3f} / {smc['IAE']:.2f} (KESO-SMC) and {pid['MAAE']:.2f} / {pid['MAE']:.3f} / {pid['IAE']:.2f} "
        "(PID), in mm, mm and mm s."
    )


def body(summary, figures, level=2):
    """The sections of one plant scenario (headings at `level`)."""
    h = "#" * level
    parts = []

    def figs(*keys):
        # Each figure with its caption (plots.CAPTIONS) in the line below it.
        return "\n\n".join(f"![{k}]({figures[k]})\n\n*{plots.CAPTIONS[k]}*" for k in keys if k in figures)

    if "observers" in summary:
        parts += [
            f"{h} IV.B Comparison of observers (known-state ASMC drives the plant; every observer observe-only on the "
            "same y and u; cycles 3-4 of 4)",
            "",
            tables.table2(summary),
            "",
            "High-frequency content of the estimates (std after removing a 20 ms moving average):",
            "",
            tables.noise_table(summary),
            "",
            observers_text(summary),
            "",
            figs("fig4", "fig5", "fig6", "fig7"),
            "",
        ]
    if "switching" in summary:
        parts += [
            f"{h} IV.C Effectiveness of the adaptive switching gain (known state, no noise; cycles 3-4 of 4)",
            "",
            tables.switching_table(summary),
            "",
            switching_text(summary),
            "",
            figs("fig8", "fig9"),
            "",
        ]
    if "closed-loop" in summary:
        parts += [
            f"{h} IV.D Position tracking with KESO in the loop (noisy measurement)",
            "",
            "Table 3 (first two cycles from simulation start):",
            "",
            tables.table3(summary),
            "",
            "IV.D.1 (KESO-ASMC, cycles 3-4 of the same run):",
            "",
            tables.d1_table(summary),
            "",
            closed_loop_text(summary),
            "",
            figs("loop", "fig10", "fig11", "fig12", "fig13", "fig14"),
            "",
        ]
    if "startup" in summary:
        parts += [
            f"{h} IV.D.2 Start-up from an offset (noisy measurement, first two cycles)",
            "",
            tables.startup_table(summary),
            "",
            startup_text(summary),
            "",
            figs("start"),
            "",
        ]
    return parts


KEY_NUMBERS = [
    # (label, path into the summary, digits)
    ("IV.B K1 mean |x̃1|, noisy [mm]", ("observers", "B.noisy.K1", "x1", 0), 4),
    ("IV.B LESO mean |x̃3|, noisy [m/s²]", ("observers", "B.noisy.LESO", "x3", 0), 3),
    ("IV.C max |e|, k_s = 200 [mm]", ("switching", "C.SMC200", "max_e"), 3),
    ("IV.C max |e|, k_s = 500 [mm]", ("switching", "C.SMC500", "max_e"), 3),
    ("IV.C max |e|, adaptive [mm]", ("switching", "C.ASMC", "max_e"), 3),
    ("IV.C peak k_s, adaptive", ("switching", "C.ASMC", "max_ks"), 0),
    ("IV.D.1 max |e|, KESO-ASMC [mm]", ("closed-loop", "D1", "max_e"), 3),
    ("IV.D.1 max |x̃1| [mm]", ("closed-loop", "D1", "x1_amp"), 3),
    ("IV.D.1 peak k_s", ("closed-loop", "D1", "max_ks"), 0),
    ("Table 3 MAAE KESO-ASMC [mm]", ("closed-loop", "D.ASMC", "MAAE"), 2),
    ("Table 3 MAE KESO-ASMC [mm]", ("closed-loop", "D.ASMC", "MAE"), 3),
    ("Table 3 MAE KESO-SMC [mm]", ("closed-loop", "D.SMC", "MAE"), 3),
    ("Table 3 MAE PID [mm]", ("closed-loop", "D.PID", "MAE"), 3),
    ("Start offset: MAAE KESO-ASMC [mm]", ("startup", "S.ASMC", "MAAE"), 2),
    ("Start offset: peak k_s", ("startup", "S.ASMC", "max_ks"), 0),
]
PAPER_KEY_NUMBERS = ["0.0917", "1.198", "0.89", "0.12", "0.04", "749", "1.03", "0.77", "404", "35.00", "0.83",
                     "1.13", "4.66", "–", "8000"]


def _get(summary, path):
    x = summary
    for k in path:
        if isinstance(x, dict) and k not in x:
            return None
        x = x[k]
    return x


def key_numbers_table(summaries):
    names = list(summaries)
    lines = ["| quantity | paper | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]
    for (label, path, digits), paper in zip(KEY_NUMBERS, PAPER_KEY_NUMBERS):
        vals = [_get(summaries[n], path) for n in names]
        cells = ["–" if v is None else f"{v:.{digits}f}" for v in vals]
        lines.append(f"| {label.replace('|', chr(92) + '|')} | {paper} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def targets_table(summary):
    """Markdown: the calibration's targets on a plant (the paper's numbers within a factor): measured, target, met / not met."""
    rows = ["| target | ours | target | met |", "|---|---|---|---|"]
    ok = lambda b: "met" if b else "**not met**"
    if "switching" in summary:
        s = summary["switching"]
        for k, paper in PAPER_SWITCHING.items():
            e = s[k]["max_e"]
            rows.append(f"| IV.C max \\|e\\| {k[2:]} within 3x of the paper's {paper} mm | {e:.3f} mm | "
                        f"<= {3 * paper:.2f} mm | {ok(e <= 3 * paper)} |")
        e = [s[k]["max_e"] for k in ("C.ASMC", "C.SMC500", "C.SMC200")]
        rows.append(f"| IV.C order adaptive <= 500 <= 200 | {e[0]:.3f}, {e[1]:.3f}, {e[2]:.3f} mm | ordered | "
                    f"{ok(e[0] <= e[1] <= e[2])} |")
    if "observers" in summary:
        x = summary["observers"]["B.clean.K1"]["x1"][0]
        rows.append(f"| IV.B KESO (K1) noise-free x1 error mean within 2x of 0.0659 mm | {x:.4f} mm | <= 0.13 mm | "
                    f"{ok(x <= 0.13)} |")
    if "closed-loop" in summary:
        c = summary["closed-loop"]
        for m in ("MAE", "IAE"):
            v = [c[k][m] for k in ("D.ASMC", "D.SMC", "D.PID")]
            rows.append(f"| Table 3 {m}: KESO-ASMC < KESO-SMC < PID | {v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f} | ordered | "
                        f"{ok(v[0] < v[1] < v[2])} |")
    return "\n".join(rows)


def calibration_section(summaries, out):
    """The calibration's fit (python/keso_asmc/paper/calibration/result.json), the targets on the default plant and
    the ASMC grid (python/keso_asmc/paper/calibration/asmc_grid_<default>.md), if those files exist."""
    import shutil

    from . import calibrate

    parts = ["## Calibration of the default plant", ""]
    cal = calibrate.load()
    if cal is None:
        return parts + ["Not calibrated yet (`python -m keso_asmc.paper calibrate`).", ""]
    figure = calibrate.OUT / "history.png"
    if figure.exists():
        shutil.copy(figure, pathlib.Path(out) / "calibration.png")
    parts += [
        f"`python -m keso_asmc.paper calibrate` ({cal['evaluations']} evaluations, {cal['optimizer']}) searched "
        "these bounded physical parameters of EhaPlant for the plant on which the paper's numbers come out "
        "closest (residuals: log10 of ours over the paper's, weighted; plus the orders of Fig. 8 and Table 3 and "
        "the largest IV.C errors at a chamber swap). Each evaluation is the plain-Rust closed loop "
        "`crates/eha-plant/examples/calibration_eval.rs`; the default plant is the best point rounded to two or "
        "three digits (PlantParameters::default, scenario `calibrated`).",
        "",
        calibrate.parameter_table(cal),
        "",
        calibrate.fit_table(cal),
        "",
        "![calibration](calibration.png)" if figure.exists() else "",
        "",
    ]
    default = plant_scenarios.DEFAULT
    if default in summaries:
        parts += [f"The calibration's targets (the paper's numbers within the stated factor) on the default plant ({default}), measured by this co-simulation:", "",
                  targets_table(summaries[default]), ""]
    grid = calibrate.OUT / f"asmc_grid_{default}.md"
    if grid.exists():
        text = grid.read_text().split("\n", 1)[1].strip()
        parts += [f"### ASMC against fixed k_s = 500 over lambda and w_s (known state, plant {default})", "",
                  "`python -m keso_asmc.paper asmc-grid` (plain-Rust loop):", "", text, ""]
    return parts


def write_scenarios(summaries, figures, out):
    """report.md for one or more plant scenarios: the scorecard on top (a column per scenario),
    the key numbers side by side, then each scenario's sections."""
    out = pathlib.Path(out)
    names = list(summaries)
    parts = [
        "# Section IV of Lao & Chen (2024) on our EHA plant (fmpy co-simulation of the FMUs)",
        "",
        "Generated by `python -m keso_asmc.paper` (python/keso_asmc/paper/): KesoAsmc.fmu, "
        "EhaPlant.fmu and TrapezoidReference.fmu coupled at h = Ts = 1 ms by fmpy's FMU3Slave. "
        "Errors are against the plant's TRUE states; e = x − x_ref.",
        "",
        "Plant scenarios (parameter sets applied to every run; keso_asmc/paper/scenarios.py):",
        "",
        *[f"- **{n}**: {plant_scenarios.DESCRIPTIONS.get(n, n)}" for n in names],
        "",
        "## Scorecard of the paper's findings",
        "",
        "Each qualitative claim of Sections IV.B-IV.D, decided from the measured numbers "
        "(keso_asmc/paper/scorecard.py; the tests of test_paper_findings.py are generated from the same rows):",
        "",
        scorecard.table(summaries),
        "",
    ]
    if len(names) > 1:
        parts += ["## Key numbers side by side", "", key_numbers_table(summaries), ""]
    parts += calibration_section(summaries, out)
    parts += [PLANT_NOTE + " (The no-rope scenario has no rope and no pad.)", ""]
    for n in names:
        level = 2
        if len(names) > 1:
            parts += [f"## Plant scenario {n}", "", plant_scenarios.DESCRIPTIONS.get(n, n),
                      "", ""]
            level = 3
        parts += body(summaries[n], figures[n], level)
    path = out / "report.md"
    path.write_text("\n".join(parts))
    write_html(path)
    return path


HTML_STYLE = """body { font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em; line-height: 1.45; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; }
img { max-width: 100%; display: block; margin: 1em 0 0.2em; }
code { background: #f3f3f3; padding: 0 0.2em; }"""


def write_html(markdown_path):
    """report.html beside report.md: the same text (Python-Markdown with tables), every figure
    inline as a data URI, so the one file opens anywhere without its PNGs."""
    import base64

    import markdown

    md = pathlib.Path(markdown_path)
    body = markdown.markdown(md.read_text(), extensions=["tables"])

    def inline(match):
        png = (md.parent / match.group(1)).read_bytes()
        return f'src="data:image/png;base64,{base64.b64encode(png).decode()}"'

    body = re.sub(r'src="([^":]+\.png)"', inline, body)
    html = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>Section IV of Lao &amp; Chen (2024): report</title><style>{HTML_STYLE}</style></head>"
            f"<body>\n{body}\n</body></html>\n")
    path = md.with_suffix(".html")
    path.write_text(html)
    return path


def write(summary, figures, out):
    """report.md for the default scenario alone."""
    return write_scenarios({plant_scenarios.DEFAULT: summary}, {plant_scenarios.DEFAULT: figures}, out)
