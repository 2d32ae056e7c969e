"""Section IV of Lao & Chen (2024) on our plant: the runs, the metrics and the paper's values.

Conventions taken from the paper:
- one motion cycle lasts 5 s (Section IV.A); IV.B and IV.C simulate four cycles and evaluate
  the last two, t in [10 s, 20 s) (IV.D.2: "prior comparisons concerning the last two cycles");
- IV.D.2 evaluates the first two cycles from simulation start, t in [0 s, 10 s);
- Table 2 lists mean and std of |x_hat - x| (x1 in mm, x2 in m/s, x3 in m/s^2);
- Table 3 lists MAAE = max |e| [mm], MAE = mean |e| [mm], IAE = integral of |e| dt [mm s].
"""
from __future__ import annotations

import numpy as np

from .. import metrics
from ..cosim import RunSpec

CYCLE = 5.0  # [s] period of the reference motion (Section IV.A)
LAST_TWO = (2 * CYCLE, 4 * CYCLE)  # IV.B, IV.C evaluation window
FIRST_TWO = (0.0, 2 * CYCLE)  # IV.D.2 evaluation window

# Which settings the runs use: IV.B (the observers) and IV.C (the switching gains) reproduce the
# paper's printed experiments, so they run KesoAsmc's `preset = Paper` (sgn, k_b = 200,
# lambda_ks = 100, lambda_ac = 30, k_max = 8000, Q/R as each run gives). IV.D (Table 3, Figs.
# 10-14) and the start-up runs show what a user gets: the FMU's defaults (the `Default` preset,
# the design study's D1), as does IV.C once more with the defaults (SWITCHING_DEFAULT_RUNS: the
# Fig. 8 order with the defaults, KESO's default tuning for d_hat).
PAPER = {"preset": "Paper"}

# KESO tuning of Section IV.B: Q = 0.17 (the docs' 0.172 reproduces K1 within 1 %);
# K1 with R = 1e-9 (noise-free design), K2 with R = 1e-7 (the measured noise variance).
K1 = {"observerKind": "KESO", "Q": 0.172, "R": 1e-9}
K2 = {"observerKind": "KESO", "Q": 0.172, "R": 1e-7}
LESO = {"observerKind": "LESO_chain", "w0": 100.0, "f_c": 0.0}  # L = [4w0, 6w0^2, 4w0^3, w0^4]
# Not in the paper: the model-based LESO (all four poles of (9) at -w0), for comparison.
LESO_MODEL = {"observerKind": "LESO_model", "w0": 100.0, "f_c": 0.0}


def lpf_leso(f_c):
    # The low-pass filter's lag keeps x1_hat behind y by design (the paper's point against
    # LPF + LESO), so the advisor's observer-error warning would fire on a healthy run: off here
    # (it only observes: the outputs are the same with it off).
    return {**LESO, "f_c": f_c, "advisorEnabled": False}


# --------------------------------------------------------------------------------------
# The runs
# --------------------------------------------------------------------------------------

OBSERVER_RUNS = [
    # (key, label, observer parameters, noise); the law uses the true state (known state).
    ("B.clean.K1", "KESO (K1)", K1, False),
    ("B.clean.LESO", "LESO", LESO, False),
    ("B.clean.LESOm", "LESO, model-based (not in the paper)", LESO_MODEL, False),
    ("B.noisy.K1", "KESO (K1)", K1, True),
    ("B.noisy.K2", "KESO (K2)", K2, True),
    ("B.noisy.LESO", "LESO", LESO, True),
    ("B.noisy.LPF10", "LPF (10 Hz) + LESO", lpf_leso(10.0), True),
    ("B.noisy.LPF25", "LPF (25 Hz) + LESO", lpf_leso(25.0), True),
    ("B.noisy.LESOm", "LESO, model-based (not in the paper)", LESO_MODEL, True),
]

SWITCHING_RUNS = [
    ("C.SMC200", "SMC, k_s = 200", {"controllerKind": "SMC", "k_s_fixed": 200.0}),
    ("C.SMC500", "SMC, k_s = 500", {"controllerKind": "SMC", "k_s_fixed": 500.0}),
    ("C.ASMC", "ASMC (adaptive k_s)", {"controllerKind": "ASMC"}),
]

# IV.C again with the FMU's defaults (everything at its start value but the gain under test).
SWITCHING_DEFAULT_RUNS = [
    ("C.defaults.SMC200", "SMC, k_s = 200, defaults", {"controllerKind": "SMC", "k_s_fixed": 200.0}),
    ("C.defaults.SMC500", "SMC, k_s = 500, defaults", {"controllerKind": "SMC", "k_s_fixed": 500.0}),
    ("C.defaults.ASMC", "ASMC (adaptive k_s), defaults", {"controllerKind": "ASMC"}),
]

CLOSED_LOOP_RUNS = [
    # The KESO-ASMC run lasts four cycles: Table 3 uses the first two, Figs. 10-12 the last two
    # (IV.D.1 compares with the known-state run of IV.C, which uses the last two cycles).
    ("D.ASMC", "KESO-ASMC", {"controllerKind": "ASMC"}, 4 * CYCLE),
    ("D.SMC", "KESO-SMC (k_s = 500)", {"controllerKind": "SMC", "k_s_fixed": 500.0}, 2 * CYCLE),
    ("D.PID", "PID", {"controllerKind": "PID"}, 2 * CYCLE),
]


def observer_specs():
    # IV.B: "the sliding mode controller assumes knowledge of system states, using observers
    # solely for state observation rather than closed-loop control", and "Both LESO and KESO
    # receive the same displacement signal and control input". So one DRIVING controller runs
    # the known-state ASMC (useKnownState) and moves the plant; the law still needs a d_hat, and
    # it takes it from the KESO (K1) observer, as IV.C does (the known-state run of the
    # switching-gain comparison, whose plant motion this therefore is). Every observer under
    # test watches in its own observe-only instance (observeOnly = true), fed the same y and
    # u_applied = the driver's previous command (see cosim.simulate).
    law = {**PAPER, **K1, "controllerKind": "ASMC"}
    specs = []
    for noisy in (False, True):
        members = tuple((key, dict(obs)) for key, _label, obs, n in OBSERVER_RUNS if n == noisy)
        specs.append(RunSpec(f"B.{'noisy' if noisy else 'clean'}",
                             f"IV.B {len(members)} observers{', noisy' if noisy else ''}",
                             4 * CYCLE, law, True, noisy, observers=members))
    return specs


def switching_specs():
    # IV.C: known state, no measurement noise, KESO (K1) for the disturbance estimate, the
    # paper's settings; then the same with the FMU's defaults.
    paper = [RunSpec(key, f"IV.C {label}", 4 * CYCLE, {**PAPER, **K1, **c}, True, False)
             for key, label, c in SWITCHING_RUNS]
    return paper + [RunSpec(key, f"IV.C {label}", 4 * CYCLE, dict(c), True, False)
                    for key, label, c in SWITCHING_DEFAULT_RUNS]


# The defaults' price: KESO-ASMC with the values before the design study (the baseline), and
# with the defaults but the one-period scaled layer (the knob for a smoother command).
LEGACY_RUN = ("D.ASMC.legacy", "KESO-ASMC, preset = Legacy", {"preset": "Legacy", "controllerKind": "ASMC"}, 2 * CYCLE)
LAYER_RUN = ("D.ASMC.layer1", "KESO-ASMC, boundaryLayerPeriods = 1",
             {"controllerKind": "ASMC", "boundaryLayerPeriods": 1.0}, 2 * CYCLE)
PRICE_RUNS = [LEGACY_RUN, LAYER_RUN]


def closed_loop_specs():
    # IV.D: the controller's defaults (KESO in the loop), noisy measurement, from start; and
    # KESO-ASMC with the Legacy preset and with the scaled layer for the defaults' price.
    return [RunSpec(key, f"IV.D {label}", stop, dict(c), False, True)
            for key, label, c, stop in CLOSED_LOOP_RUNS + PRICE_RUNS]


# IV.D.2's start-up: "notable disparities in system state values between the initial simulation
# phase and normal runtime ... like introducing an initial disturbance", where the paper's ASMC
# "adjust[s] its switching [gain] to the maximum permitted value (set to 8000)". Our plant starts
# at rest on the reference, so the same three controllers are run again from a start offset: the
# plant starts START_OFFSET above the reference's start (the observer seeds x1_hat = y).
START_OFFSET = 0.08  # [m]
STARTUP_RUNS = [
    ("S.ASMC", "KESO-ASMC", {"controllerKind": "ASMC"}),
    ("S.SMC", "KESO-SMC (k_s = 500)", {"controllerKind": "SMC", "k_s_fixed": 500.0}),
    ("S.PID", "PID", {"controllerKind": "PID"}),
]
KS_CAP = 8000.0  # the controller's default max_gain (the paper's maximum permitted value)
# 80 mm does not take our k_s to the cap (see the scorecard); a larger offset, to show the cap.
LARGE_OFFSET = 0.4  # [m]
LARGE_RUN = ("S.ASMC.large", "KESO-ASMC", {"controllerKind": "ASMC"})


def startup_specs():
    specs = [RunSpec(key, f"IV.D.2 start +{START_OFFSET * 1e3:.0f} mm {label}", 2 * CYCLE, dict(c), False, True,
                     plant={"initialPosition": START_OFFSET}) for key, label, c in STARTUP_RUNS]
    key, label, c = LARGE_RUN
    specs.append(RunSpec(key, f"IV.D.2 start +{LARGE_OFFSET * 1e3:.0f} mm {label}", 2 * CYCLE, dict(c), False, True,
                         plant={"initialPosition": LARGE_OFFSET}))
    return specs


EXPERIMENTS = {
    "observers": observer_specs,
    "switching": switching_specs,
    "closed-loop": closed_loop_specs,
    "startup": startup_specs,
}
# The runs of golden/fingerprints.json (fingerprint.py): the three of Section IV as first recorded.
GOLDEN = ("observers", "switching", "closed-loop")


def specs_for(name):
    if name == "all":
        return [s for f in EXPERIMENTS.values() for s in f()]
    if name == "golden":
        return [s for n in GOLDEN for s in EXPERIMENTS[n]()]
    return EXPERIMENTS[name]()


# --------------------------------------------------------------------------------------
# Metrics
# --------------------------------------------------------------------------------------


def window(res, span):
    t = res["t"]
    return (t >= span[0] - 1e-9) & (t < span[1] - 1e-9)


def highpass_std(signal, h, width=0.02):
    """Std of the signal minus its centred moving average over `width` seconds: the noise
    content above ~1/width = 50 Hz, well above the 5 s motion and the 0.5 s ramps."""
    n = max(3, int(round(width / h)) | 1)
    kernel = np.ones(n) / n
    smooth = np.convolve(signal, kernel, mode="same")
    core = slice(n, len(signal) - n)  # drop the edges of the convolution
    return float(np.std(signal[core] - smooth[core]))


def observation_errors(res, span=LAST_TWO):
    """Table 2's row: mean and std of |x1_hat - x| [mm], |x2_hat - v| [m/s], |x3_hat - a| [m/s^2]."""
    m = window(res, span)
    row = {}
    for name, est, true, scale in (("x1", "x1_hat", "x", 1e3), ("x2", "x2_hat", "v", 1.0), ("x3", "x3_hat", "a", 1.0)):
        err = np.abs(res[est][m] - res[true][m]) * scale
        row[name] = (float(err.mean()), float(err.std()))
    row["x1_max"] = float(np.abs(res["x1_hat"][m] - res["x"][m]).max() * 1e3)
    return row


def noise_content(res, span=LAST_TWO):
    """High-pass std of x2_hat, x3_hat, d_hat and of their errors (see highpass_std)."""
    m = window(res, span)
    h = res["Ts"]
    out = {name: highpass_std(res[name][m], h) for name in ("x2_hat", "x3_hat", "d_hat")}
    out["x2_err_std"] = float(np.std(res["x2_hat"][m] - res["v"][m]))
    out["x3_err_std"] = float(np.std(res["x3_hat"][m] - res["a"][m]))
    return out


def tracking_metrics(res, span):
    """MAAE [mm], MAE [mm], IAE [mm s] of the true error e = x - x_ref over span (keso_asmc.metrics)."""
    return metrics.tracking(res["e"][window(res, span)], res["Ts"])


def control_noise(res, span):
    """Std of the sample-to-sample change of u [V] over span (keso_asmc.metrics)."""
    return metrics.command_noise(res["u"][window(res, span)])


def total_variation(res, span):
    """TV(u) = sum of |u_k - u_(k-1)| [V] over span: how far the command travels (chattering)."""
    return float(np.abs(np.diff(res["u"][window(res, span)])).sum())


def pressure_swaps(res, band=1e5):
    """Times at which the load pressure p_L = p_A - p_B changes sign (the chambers swap), with
    a hysteresis of +-band Pa (0.1 MPa, against -0.25 / +1.12 MPa before / after a swap)."""
    p_l = res["p_L"] if "p_L" in res else res["p_A"] - res["p_B"]
    times, state = [], 0
    for k, p in enumerate(p_l):
        s = 1 if p > band else (-1 if p < -band else state)
        if state != 0 and s != state:
            times.append(float(res["t"][k]))
        state = s
    return times


def around(res, t_swap, before=0.05, after=0.3):
    t = res["t"]
    return (t >= t_swap - before) & (t < t_swap + after)


def switching_metrics(res, span=LAST_TWO):
    m = window(res, span)
    swaps = [ts for ts in pressure_swaps(res) if span[0] <= ts < span[1]]
    ks_at_swaps = [float(res["k_s"][around(res, ts)].max()) for ts in swaps]
    return {
        "max_e": float(np.abs(res["e"][m]).max() * 1e3),
        "max_ks": float(res["k_s"][m].max()),
        "swaps": swaps,
        "ks_at_swaps": ks_at_swaps,
    }


def true_sliding_variable(res):
    lam = res["lambda"]
    e1 = res["x"] - res["x_ref"]
    e2 = res["v"] - res["dx_ref"]
    e3 = res["a"] - res["ddx_ref"]
    return lam * lam * e1 + 2 * lam * e2 + e3


# --------------------------------------------------------------------------------------
# The paper's numbers
# --------------------------------------------------------------------------------------

# Table 2 (x1 in mm, x2 in m/s, x3 in m/s^2; mean, std of the absolute observation error).
PAPER_TABLE2 = {
    "B.clean.K1": {"x1": (0.0659, 0.0448), "x2": (0.0022, 0.0020), "x3": (0.0524, 0.1208)},
    "B.clean.LESO": {"x1": (0.0007, 0.0014), "x2": (0.0003, 0.0006), "x3": (0.0440, 0.0978)},
    "B.noisy.K1": {"x1": (0.0917, 0.0607), "x2": (0.0020, 0.0019), "x3": (0.0527, 0.1195)},
    "B.noisy.K2": {"x1": (0.4295, 0.2325), "x2": (0.0055, 0.0031), "x3": (0.0520, 0.1196)},
    "B.noisy.LESO": {"x1": (0.1459, 0.1075), "x2": (0.0187, 0.0142), "x3": (1.1980, 0.9396)},
}
# Text of IV.B: max |x1 error| 0.36 mm (KESO, no noise), 0.5 mm (LESO, noisy), 0.4 mm (K1, noisy).
PAPER_X1_MAX = {"B.clean.K1": 0.36, "B.noisy.LESO": 0.5, "B.noisy.K1": 0.4}
# IV.C text: max |e| (0.89, 0.12, 0.04 mm) and the adaptive gain's peak 749 at t = 1.1 s;
# chambers swap at 1.1 s and 4.1 s of the paper's cycle.
PAPER_SWITCHING = {"C.SMC200": 0.89, "C.SMC500": 0.12, "C.ASMC": 0.04}
PAPER_KS_PEAK = 749.0
PAPER_SWAPS = (1.1, 4.1)
# IV.D.1 text: max |e| 1.03 mm, |x1 error| amplitude 0.77 mm, max k_s 404 (KESO in the loop).
PAPER_D1 = {"max_e": 1.03, "x1_amp": 0.77, "max_ks": 404.0}
# IV.D.2: the paper's PID gains after Ziegler-Nichols and refinement (the controller's defaults).
PAPER_PID = {"k_p": 62.0, "k_i": 3900.0, "k_d": 0.61}
# Table 3 (first two cycles from start; MAAE, MAE in mm, IAE in mm s).
PAPER_TABLE3 = {
    "D.ASMC": {"MAAE": 35.00, "MAE": 0.83, "IAE": 8.27},
    "D.SMC": {"MAAE": 40.50, "MAE": 1.13, "IAE": 11.29},
    "D.PID": {"MAAE": 50.40, "MAE": 4.66, "IAE": 46.64},
}


# --------------------------------------------------------------------------------------
# Summaries (the numbers of the tables)
# --------------------------------------------------------------------------------------


def summarize(results):
    """All the numbers the report, the docs and the tests use, from whatever ran."""
    out = {}
    if all(k in results for k, *_ in OBSERVER_RUNS):
        out["observers"] = {k: {**observation_errors(results[k]), **noise_content(results[k])} for k, *_ in OBSERVER_RUNS}
    if all(k in results for k, *_ in SWITCHING_RUNS):
        out["switching"] = {k: switching_metrics(results[k]) for k, *_ in SWITCHING_RUNS}
    if all(k in results for k, *_ in SWITCHING_DEFAULT_RUNS):
        out["switching-defaults"] = {k: switching_metrics(results[k]) for k, *_ in SWITCHING_DEFAULT_RUNS}
    if all(k in results for k, *_ in CLOSED_LOOP_RUNS):
        d = {}
        for k, *_ in CLOSED_LOOP_RUNS + [r for r in PRICE_RUNS if r[0] in results]:
            d[k] = {**tracking_metrics(results[k], FIRST_TWO), "u_noise": control_noise(results[k], FIRST_TWO),
                    "u_tv": total_variation(results[k], FIRST_TWO)}
        asmc = results["D.ASMC"]
        m = window(asmc, LAST_TWO)
        d["D1"] = {
            "max_e": float(np.abs(asmc["e"][m]).max() * 1e3),
            "x1_amp": float(np.abs(asmc["x1_hat"][m] - asmc["x"][m]).max() * 1e3),
            "max_ks": float(asmc["k_s"][m].max()),
            "corr_e_x1err": float(np.corrcoef(asmc["e"][m], asmc["x1_hat"][m] - asmc["x"][m])[0, 1]),
        }
        out["closed-loop"] = d
    if all(k in results for k, *_ in STARTUP_RUNS + [LARGE_RUN]):
        st = {}
        for k, *_ in STARTUP_RUNS + [LARGE_RUN]:
            r = results[k]
            m = window(r, FIRST_TWO)
            i = int(np.argmax(r["k_s"][m]))
            st[k] = {**tracking_metrics(r, FIRST_TWO), "u_noise": control_noise(r, FIRST_TWO),
                     "max_ks": float(r["k_s"][m][i]), "t_max_ks": float(r["t"][m][i]),
                     "e0": float(abs(r["e"][0]) * 1e3),
                     "t_cap": float(np.sum(r["k_s"][m] >= 0.999 * KS_CAP) * r["Ts"])}
        out["startup"] = st
    return out
