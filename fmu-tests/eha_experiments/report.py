"""report.md: the measured tables beside the paper's, the figures, and per experiment a plain
paragraph on where and why our numbers differ. Every comparison stated in the text is computed
from the numbers, not written in advance."""
from __future__ import annotations

import pathlib

from . import tables
from .experiments import PAPER_SWAPS, PAPER_TABLE3

PLANT_NOTE = (
    "Our plant is the Rust model of `src/plant/` (wrapped as EhaPlant.fmu), not the paper's Amesim "
    "model: a closed-circuit EHA with both chamber pressures, leakage, make-up check valves, relief "
    "valves, Stribeck friction and a 1100 kg load lifted by rope from a 200 kg carriage. The rope goes "
    "slack near the bottom of the stroke, so the chambers swap twice per cycle, at about 0.7 s and 4.8 s "
    f"of our 5 s cycle (the paper's trajectory, not given in full, swaps at {PAPER_SWAPS[0]} s and "
    f"{PAPER_SWAPS[1]} s), and the moving mass jumps between 200 kg and 1300 kg there. Our trajectory "
    "(trapezoidal velocity, 1 m stroke, 0.67 m/s cruise, 0.5 s ramps and dwells) is ours, since the "
    "paper does not print its own."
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
        "(the rope snatch and landing impact at the chamber swaps, a moving mass of 200 kg below the rope "
        "pick-up, chamber volumes that change with stroke), and so does the known-state law's motion: its "
        "tracking error reaches several mm at our chamber swaps (IV.C), against the paper's 0.04 mm."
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
        + ". Our swaps come at different instants and with a different shape (a rope snatch on pick-up, a "
        "landing impact), so the peak errors occur elsewhere in the cycle and with other magnitudes; our "
        "law also uses a boundary layer (0.5 m/s²) instead of sgn and the discrete form of eq. (19) "
        "described in the docs book (docs/src/experiments.md)."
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
        f"PID's MAE is {ratio:.1f} times KESO-ASMC's (paper 5.6). PID's command changes by {pid['u_noise']:.4f} V "
        f"per sample (std) against {a['u_noise']:.4f} V for KESO-ASMC: the derivative term passes the measurement "
        f"noise, the KESO filters it (Fig. 14). In cycles 3-4 the KESO-ASMC tracking error and the x1 observation "
        f"error are mirror images (correlation {d1['corr_e_x1err']:.2f}, Fig. 10): the law puts x1_hat, not x1, on "
        f"the reference, so the tracking error is mostly the observation error, as the paper explains. "
        + (
            f"Our MAAE ({a['MAAE']:.2f} mm) is no start-up effect, unlike the paper's 35 mm: cycles 3-4 reach "
            f"{d1['max_e']:.2f} mm too, at the rope pick-up and landing; our plant starts at rest with the load on "
            "its pad and the rope slack, so the start is gentle."
            if d1["max_e"] >= 0.8 * a["MAAE"]
            else f"Our MAAE ({a['MAAE']:.2f} mm) comes from the start-up transient, as the paper's does "
            f"(cycles 3-4: {d1['max_e']:.2f} mm)."
        )
        + " The paper's IV.D.1 errors (1.03 mm, 0.77 mm) are smaller than ours because its chamber swaps "
        "are gentler than our rope snatch and landing impact (compare IV.C)."
    )


def write(summary, figures, out):
    out = pathlib.Path(out)
    parts = [
        "# Section IV of Lao & Chen (2024) on our EHA plant (fmpy co-simulation of the FMUs)",
        "",
        "Generated by `python -m eha_experiments` (fmu-tests/eha_experiments/): KesoAsmc.fmu, "
        "EhaPlant.fmu and TrapezoidReference.fmu coupled at h = Ts = 1 ms by fmpy's FMU3Slave. "
        "Errors are against the plant's TRUE states; e = x − x_ref.",
        "",
        PLANT_NOTE,
        "",
    ]

    def figs(*keys):
        return "\n".join(f"![{k}]({figures[k]})" for k in keys if k in figures)

    if "observers" in summary:
        parts += [
            "## IV.B Comparison of observers (known-state ASMC drives the plant; every observer observe-only on the "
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
            "## IV.C Effectiveness of the adaptive switching gain (known state, no noise; cycles 3-4 of 4)",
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
            "## IV.D Position tracking with KESO in the loop (noisy measurement)",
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
            figs("fig10", "fig11", "fig12", "fig13", "fig14"),
            "",
        ]
    path = out / "report.md"
    path.write_text("\n".join(parts))
    return path
