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


def _swaps(ax, res, span):
    for ts in pressure_swaps(res):
        if span[0] <= ts < span[1]:
            ax.axvline(ts, color="0.6", lw=0.8, ls=":")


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
    ax.plot(t, r["k_s"][m], lw=0.8)
    _swaps(ax, r, LAST_TWO)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("k_s [m/s³]")
    ax.set_title("Fig. 12: adaptive switching gain with KESO in the loop (noisy)")
    ax.grid(alpha=0.3)
    names["fig12"] = _save(fig, out, "fig12_adaptive_gain_in_loop.png")
    for fig_name, signal, ylabel, title, scale in (
        ("fig13", "e", "e = x − x_ref [mm]", "Fig. 13: tracking errors from simulation start", 1e3),
        ("fig14", "u", "u [V]", "Fig. 14: control actions from simulation start", 1.0),
    ):
        fig, axes = plt.subplots(2, 1, figsize=(8, 6))
        for key, label in (("D.PID", "PID"), ("D.SMC", "KESO-SMC"), ("D.ASMC", "KESO-ASMC")):
            rr = results[key]
            mm = window(rr, FIRST_TWO)
            axes[0].plot(rr["t"][mm], rr[signal][mm] * scale, lw=0.6, label=label)
            zoom = window(rr, (1.0, 2.0))
            axes[1].plot(rr["t"][zoom], rr[signal][zoom] * scale, lw=0.6, label=label)
        axes[0].set_title(title)
        axes[1].set_title("detail, 1 s to 2 s", fontsize=9)
        for ax in axes:
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
        axes[1].set_xlabel("t [s]")
        axes[0].legend(fontsize=8)
        names[fig_name] = _save(fig, out, f"{fig_name}_{'tracking_errors' if signal == 'e' else 'control_actions'}.png")
    return names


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
