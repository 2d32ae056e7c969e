"""PNG figures in the style of the paper's Figs. 4-14 (matplotlib, Agg backend)."""
from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .experiments import FIRST_TWO, LAST_TWO, pressure_swaps, true_sliding_variable, window  # noqa: E402


def _save(fig, out, name):
    path = pathlib.Path(out) / name
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


SWAP_LABEL = "chamber swap (p_L changes sign)"
# The EhaPlant and KesoAsmc defaults the loop figure marks (fmus/EhaPlant/EhaPlant.toml
# reliefPressure, fmus/KesoAsmc/KesoAsmc.toml u_max); the plant scenarios leave both.
RELIEF_PRESSURE = 25e6  # [Pa]
U_MAX = 15.0  # [V]

# The caption of each figure in the report, keyed as all_figures names them.
CAPTIONS = {
    "fig4": "Fig. 4: observation errors of KESO (K1) and LESO without measurement noise, cycles 3-4; "
            "dotted lines: chamber swaps.",
    "fig5": "Fig. 5: the measurement noise y − x of the displacement signal (white noise and two harmonics).",
    "fig6": "Fig. 6: LESO with measurement noise: the observed velocity, acceleration and disturbance "
            "against the plant's true values.",
    "fig7": "Fig. 7: LPF + LESO (10 and 25 Hz) and KESO (K1, K2) with measurement noise: observation errors.",
    "fig8": "Fig. 8: tracking error with fixed switching gains 200 and 500 and the adaptive gain (known state, "
            "no noise).",
    "fig9": "Fig. 9: the adaptive switching gain k_s against the fixed 500 (known state, no noise); it rises at "
            "the chamber swaps, where the uncertainty the law measures is largest.",
    "fig10": "Fig. 10: KESO-ASMC's tracking error and its displacement observation error (noisy, cycles 3-4): "
             "the tracking error is mostly the observation error (e1 ≈ −x̃1).",
    "fig11": "Fig. 11: the sliding variable s from the true state and ŝ from the estimates. The spikes of about "
             "±1.3 m/s² at every corner of the reference are not a fault: s = λ²e + 2λė + ë contains the "
             "acceleration error, and the trapezoid's acceleration steps by a_max = 1.33 m/s² at each corner "
             "of its velocity profile. The supplied jerk (dddx_ref) is zero between the corners and omits the "
             "impulses at them, so no feedforward anticipates the step and s jumps by the acceleration step "
             "within one sample, then decays as the loop follows.",
    "fig12": "Fig. 12: the adaptive switching gain with KESO in the loop (noisy), rising at the chamber swaps.",
    "fig13": "Fig. 13: tracking errors from simulation start. (a) PID on its own axis; (b) KESO-SMC and "
             "KESO-ASMC on theirs; (c) their difference e_ASMC − e_SMC, the part of the error the adaptive "
             "gain changes (on the scale of (b) the two curves lie on top of each other).",
    "fig14": "Fig. 14: control actions from simulation start, with the command limit ±u_max: (a) PID; "
             "(b) KESO-SMC and KESO-ASMC; (c) u_ASMC − u_SMC.",
    "loop": "The KESO-ASMC closed loop from simulation start: (a) the position x against the reference x_ref, "
            "(b) the load pressure p_L against the relief valve's level, (c) the command u against ±u_max; "
            "dotted lines: chamber swaps.",
    "start": "IV.D.2 from a start offset: the tracking errors and the adaptive gain k_s up to its cap.",
}


def _swaps(ax, res, span):
    """Dotted lines at the chamber swaps in `span`, the first one labelled for the legend."""
    first = True
    for ts in pressure_swaps(res):
        if span[0] <= ts < span[1]:
            ax.axvline(ts, color="0.6", lw=0.8, ls=":", label=SWAP_LABEL if first else None)
            first = False


def _four(results, runs, span, title, out, name, states=True, observed=False):
    """(a) x1 error [mm], (b) x2 error (or x2_hat), (c) x3 error (or x3_hat), (d) d_hat."""
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for key, label in runs:
        r = results[key]
        m = window(r, span)
        t = r["t"][m]
        axes[0].plot(t, (r["x1_hat"][m] - r["x"][m]) * 1e3, lw=0.7, label=label)
        if observed:
            axes[1].plot(t, r["x2_hat"][m], lw=0.7, label=label)
            axes[2].plot(t, r["x3_hat"][m], lw=0.7, label=label)
        else:
            axes[1].plot(t, r["x2_hat"][m] - r["v"][m], lw=0.7, label=label)
            axes[2].plot(t, r["x3_hat"][m] - r["a"][m], lw=0.7, label=label)
        axes[3].plot(t, r["d_hat"][m], lw=0.7, label=label)
    if observed:
        r = results[runs[0][0]]
        m = window(r, span)
        axes[1].plot(r["t"][m], r["v"][m], "k", lw=0.8, label="true")
        axes[2].plot(r["t"][m], r["a"][m], "k", lw=0.8, label="true")
    ylabels = ["(a) x̂1 − x1 [mm]", "(b) x̂2 [m/s]" if observed else "(b) x̂2 − x2 [m/s]",
               "(c) x̂3 [m/s²]" if observed else "(c) x̂3 − x3 [m/s²]", "(d) d̂ [V]"]
    for ax, yl in zip(axes, ylabels):
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
        _swaps(ax, results[runs[0][0]], span)
    axes[0].legend(loc="upper right", fontsize=8, ncol=len(runs) + 1)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    return _save(fig, out, name)


def observer_figures(results, out):
    names = {}
    names["fig4"] = _four(results, [("B.clean.K1", "KESO (K1)"), ("B.clean.LESO", "LESO")], LAST_TWO,
                          "Fig. 4: observation errors, no measurement noise (cycles 3-4)", out, "fig04_observers_clean.png")
    r = results["B.noisy.K1"]
    m = window(r, (LAST_TWO[0], LAST_TWO[0] + 2.0))
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(r["t"][m], (r["y"][m] - r["x"][m]) * 1e3, lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("y − x [mm]")
    ax.set_title("Fig. 5: measurement noise in the displacement signal")
    ax.grid(alpha=0.3)
    names["fig5"] = _save(fig, out, "fig05_measurement_noise.png")
    names["fig6"] = _four(results, [("B.noisy.LESO", "LESO")], LAST_TWO,
                          "Fig. 6: LESO with measurement noise (observed values)", out, "fig06_leso_noisy.png", observed=True)
    names["fig7"] = _four(results, [("B.noisy.LPF10", "LPF 10 Hz + LESO"), ("B.noisy.LPF25", "LPF 25 Hz + LESO"),
                                    ("B.noisy.K1", "KESO (K1)"), ("B.noisy.K2", "KESO (K2)")], LAST_TWO,
                          "Fig. 7: LPF + LESO and KESO with measurement noise", out, "fig07_lpf_leso_keso.png")
    return names


def switching_figures(results, out):
    names = {}
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for key, label in (("C.SMC200", "k_s = 200"), ("C.SMC500", "k_s = 500"), ("C.ASMC", "adaptive k_s")):
        r = results[key]
        m = window(r, LAST_TWO)
        ax.plot(r["t"][m], r["e"][m] * 1e3, lw=0.8, label=label)
    _swaps(ax, results["C.ASMC"], LAST_TWO)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("e = x − x_ref [mm]")
    ax.set_title("Fig. 8: tracking error under switching gains (known state, no noise)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    names["fig8"] = _save(fig, out, "fig08_switching_errors.png")
    fig, ax = plt.subplots(figsize=(8, 3))
    r = results["C.ASMC"]
    m = window(r, LAST_TWO)
    ax.plot(r["t"][m], r["k_s"][m], lw=0.8, label="k_s")
    ax.axhline(500, color="C1", ls="--", lw=0.8, label="500")
    _swaps(ax, r, LAST_TWO)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("k_s [m/s³]")
    ax.set_title("Fig. 9: switching-gain adaptation (known state, no noise)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    names["fig9"] = _save(fig, out, "fig09_adaptive_gain.png")
    return names


def closed_loop_figures(results, out):
    names = {}
    r = results["D.ASMC"]
    m = window(r, LAST_TWO)
    t = r["t"][m]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, r["e"][m] * 1e3, lw=0.7, label="e1 = x1 − x_ref")
    ax.plot(t, (r["x1_hat"][m] - r["x"][m]) * 1e3, lw=0.7, label="x̃1 = x̂1 − x1")
    _swaps(ax, r, LAST_TWO)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[mm]")
    ax.set_title("Fig. 10: tracking error and observation error of KESO-ASMC (noisy, cycles 3-4)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    names["fig10"] = _save(fig, out, "fig10_asmc_error_and_observation.png")
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, true_sliding_variable(r)[m], lw=0.6, label="s (true state)")
    ax.plot(t, r["s_hat"][m], lw=0.8, label="ŝ (estimated)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("s [m/s²]")
    ax.set_title("Fig. 11: estimated and true sliding variable")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    names["fig11"] = _save(fig, out, "fig11_sliding_variable.png")
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(t, r["k_s"][m], lw=0.8, label="k_s (KESO-ASMC)")
    _swaps(ax, r, LAST_TWO)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("k_s [m/s³]")
    ax.set_title("Fig. 12: adaptive switching gain with KESO in the loop (noisy)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    names["fig12"] = _save(fig, out, "fig12_adaptive_gain_in_loop.png")
    for fig_name, signal, ylabel, title, scale in (
        ("fig13", "e", "e [mm]", "Fig. 13: tracking errors e = x − x_ref from simulation start", 1e3),
        ("fig14", "u", "u [V]", "Fig. 14: control actions from simulation start", 1.0),
    ):
        names[fig_name] = _comparison(results, fig_name, signal, ylabel, title, scale, out)
    names["loop"] = _loop(results["D.ASMC"], out)
    return names


def comparison_curves(results, signal, scale):
    """The curves of Figs. 13-14 over the first two cycles: {label: (t, values)} and the
    difference KESO-ASMC − KESO-SMC (the runs share the time grid)."""
    curves = {}
    for key, label in (("D.PID", "PID"), ("D.SMC", "KESO-SMC"), ("D.ASMC", "KESO-ASMC")):
        r = results[key]
        m = window(r, FIRST_TWO)
        curves[label] = (r["t"][m], r[signal][m] * scale)
    t, asmc = curves["KESO-ASMC"]
    n = min(len(asmc), len(curves["KESO-SMC"][1]))
    difference = (t[:n], asmc[:n] - curves["KESO-SMC"][1][:n])
    return curves, difference


def _comparison(results, fig_name, signal, ylabel, title, scale, out):
    fig = comparison_figure(results, signal, ylabel, title, scale)
    return _save(fig, out, f"{fig_name}_{'tracking_errors' if signal == 'e' else 'control_actions'}.png")


def comparison_figure(results, signal, ylabel, title, scale):
    """Figs. 13-14: (a) PID alone, (b) KESO-SMC and KESO-ASMC on their own axis, (c) their
    difference (the test of the figure reads its axes)."""
    curves, (td, diff) = comparison_curves(results, signal, scale)
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axes[0].plot(*curves["PID"], lw=0.6, color="C0", label="PID")
    axes[1].plot(*curves["KESO-SMC"], lw=0.6, color="C1", label="KESO-SMC (k_s = 500)")
    axes[1].plot(*curves["KESO-ASMC"], lw=0.6, color="C2", label="KESO-ASMC", alpha=0.85)
    axes[2].plot(td, diff, lw=0.6, color="C3", label="KESO-ASMC − KESO-SMC")
    if signal == "u":
        for ax in axes[:2]:
            for sign in (1, -1):
                ax.axhline(sign * U_MAX, color="k", ls="--", lw=0.7, label="±u_max" if sign > 0 else None)
    for ax, panel in zip(axes, ("(a) ", "(b) ", "(c) ")):
        ax.set_ylabel(panel + (ylabel if panel != "(c) " else "Δ" + ylabel))
        ax.grid(alpha=0.3)
        _swaps(ax, results["D.ASMC"], FIRST_TWO)
        ax.legend(fontsize=7, loc="upper right", ncol=3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def _loop(r, out):
    """KESO-ASMC from start: x and x_ref, p_L with the relief level, u with ±u_max."""
    m = window(r, FIRST_TWO)
    t = r["t"][m]
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axes[0].plot(t, r["x_ref"][m], lw=0.9, color="k", ls="--", label="x_ref")
    axes[0].plot(t, r["x"][m], lw=0.7, color="C2", label="x")
    axes[0].set_ylabel("(a) position [m]")
    axes[1].plot(t, r["p_L"][m] * 1e-5, lw=0.7, color="C0", label="p_L = p_A − p_B")
    for sign in (1, -1):
        axes[1].axhline(sign * RELIEF_PRESSURE * 1e-5, color="C3", ls="--", lw=0.8,
                        label="relief valve level" if sign > 0 else None)
    axes[1].set_ylabel("(b) p_L [bar]")
    axes[2].plot(t, r["u"][m], lw=0.6, color="C1", label="u")
    for sign in (1, -1):
        axes[2].axhline(sign * U_MAX, color="k", ls="--", lw=0.7, label="±u_max" if sign > 0 else None)
    axes[2].set_ylabel("(c) u [V]")
    for ax in axes:
        ax.grid(alpha=0.3)
        _swaps(ax, r, FIRST_TWO)
        ax.legend(fontsize=7, loc="upper right", ncol=3)
    axes[0].set_title("KESO-ASMC closed loop: position, load pressure and command (noisy, from start)")
    axes[-1].set_xlabel("t [s]")
    return _save(fig, out, "loop_position_pressure_command.png")


def startup_figures(results, out):
    """IV.D.2 from the start offset: the tracking errors and the adaptive gain k_s."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for key, label in (("S.PID", "PID"), ("S.SMC", "KESO-SMC"), ("S.ASMC", "KESO-ASMC")):
        r = results[key]
        m = window(r, (0.0, 1.5))
        axes[0].plot(r["t"][m], r["e"][m] * 1e3, lw=0.7, label=label)
    r = results["S.ASMC"]
    m = window(r, (0.0, 1.5))
    axes[1].plot(r["t"][m], r["k_s"][m], lw=0.8, label=f"KESO-ASMC k_s ({r['e'][0] * 1e3:.0f} mm offset)")
    if "S.ASMC.large" in results:
        big = results["S.ASMC.large"]
        mb = window(big, (0.0, 1.5))
        axes[1].plot(big["t"][mb], big["k_s"][mb], lw=0.8, label=f"KESO-ASMC k_s ({big['e'][0] * 1e3:.0f} mm offset)")
    axes[1].axhline(8000, color="C3", ls="--", lw=0.8, label="cap 8000")
    axes[0].set_ylabel("e = x − x_ref [mm]")
    axes[1].set_ylabel("k_s [m/s³]")
    axes[1].set_xlabel("t [s]")
    axes[0].set_title(f"IV.D.2 from a start offset of {r['e'][0] * 1e3:.0f} mm (noisy): first 1.5 s")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return {"start": _save(fig, out, "start_offset.png")}


def all_figures(results, summary, out):
    """Every figure of the experiments that ran: {key: file name}."""
    names = {}
    if "observers" in summary:
        names.update(observer_figures(results, out))
    if "switching" in summary:
        names.update(switching_figures(results, out))
    if "closed-loop" in summary:
        names.update(closed_loop_figures(results, out))
    if "startup" in summary:
        names.update(startup_figures(results, out))
    return names
