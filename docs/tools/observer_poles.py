"""The KESO's observer poles for a few Q/R (docs/src/guide/tuning.md).

    python docs/tools/observer_poles.py [--docs | --check] [dist/KesoAsmc.fmu] [NAME=VALUE ...]

NAME=VALUE pairs set KesoAsmc parameters first (your plant's A_p, D_p, m_p, beta_e, C_t,
V_c, K_a), so the poles are those of your model (`--docs` and `--check` only with the
defaults: the page shows Table 1).

For each (Q, R) it instantiates KesoAsmc.fmu with fmpy, reads the calculated parameters
a1, a2, b and the gains L1..L4 (the K of eq. (10) the FMU computed), and prints the
eigenvalues of the observer's error dynamics A_bar - K C_bar (the extended system (9)),
the magnitude |p_slow| and damping of the slower pair (the observer's bandwidth: the other
pair stays near the plant's own hydraulic mode), and the equivalent bandwidth
w_eq = (prod |p_i|)^(1/4) (the w0 of a LESO with all four poles at -w0 would give the same
product). The output depends on nothing but the FMU and the numbers below: no timing, no
randomness (CPU-independent). `--docs` writes the table and the numbers quoted in the prose
into the page, `--check` fails when the page differs (python/keso_asmc/docgen/blocks.py;
python/tests/test_docs_numbers.py runs it).
"""
import math
import sys

import numpy as np

from keso_asmc import docgen
from keso_asmc.docgen import Block, Phrase
from keso_asmc.fmus import FmuArchive, Instance, Workdir
from keso_asmc.plantcheck import observer_poles as poles

COMMAND = "python docs/tools/observer_poles.py"
ARGS = [a for a in sys.argv[1:] if "=" not in a and not a.startswith("--")]
FMU = ARGS[0] if ARGS else "dist/KesoAsmc.fmu"
SETS = {k: float(v) for k, v in (a.split("=", 1) for a in sys.argv[1:] if "=" in a)}

# (label, Q, R): the paper's K1 and K2 (Section IV.B: Q = 0.17, R = 1e-9 and 1e-7), the
# FMU's default (Q = 0.172, R = 1e-9), Theorem 1 (same ratio, absolute values x10), and a
# sweep of Q/R in decades at R = 1e-9 (label "").
CASES = [
    ("paper K1 (Q = 0.17, R = 1e-9)", 0.17, 1e-9),
    ("paper K2 (Q = 0.17, R = 1e-7)", 0.17, 1e-7),
    ("default (Q = 0.172, R = 1e-9)", 0.172, 1e-9),
    ("default × 10 (Q = 1.72, R = 1e-8)", 1.72, 1e-8),
] + [("", 1.72 * 10.0 ** (k - 9), 1e-9) for k in (4, 5, 6, 7, 8, 9, 10)]
# observerBandwidth [rad/s] set on KesoAsmc (R kept at its default): the measured mapping.
BANDWIDTHS = [10.0, 20.0, 30.0, 50.0, 75.0, 100.0, 150.0]
# The paper's printed gains (Section IV.B), which the page compares with the FMU's.
PAPER_K1 = [38.356, 735.60, 325.10, 13115]
PAPER_K2 = [11.977, 71.726, -3.0109, 1311.5]


def gains(archive, q, r, bandwidth=None):
    f = Instance(archive, "poles")
    try:
        f.set_parameters({**SETS, "Q": q, "R": r, **({"observerBandwidth": bandwidth} if bandwidth else {})})
        f.start(0.0)
        names = ["a1", "a2", "b", "L1", "L2", "L3", "L4"]
        return dict(zip(names, f.get(names)))
    finally:
        f.free()


def num(x: float, digits: int = 5) -> str:
    """A number as the page writes it: −2.9775, 1.1052e5."""
    s = f"{x:.{digits}g}"
    if "e" in s:
        mant, exp = s.split("e")
        s = f"{mant}e{int(exp)}"
    return s.replace("-", "−")


def fmt_pole(z: complex) -> str:
    re_ = f"{z.real:.1f}".replace("-", "−")
    return re_ if abs(z.imag) < 1e-9 else f"{re_} ± {abs(z.imag):.1f}j"


def measure() -> dict:
    with Workdir() as workdir:
        archive = FmuArchive.load(FMU, workdir, "KesoAsmc")
        rows = []
        for label, q, r in CASES:
            g = gains(archive, q, r)
            p = poles(g)
            assert np.all(p.real < 0), p
            rows.append({"label": label, "q": q, "r": r, "g": g, "p": p,
                         "w_eq": float(np.prod(np.abs(p)) ** 0.25), "slow": abs(p[0]),
                         "zeta": -p[0].real / abs(p[0])})
        knob = []
        for w in BANDWIDTHS:
            g = gains(archive, 0.172, 1e-9, w)
            p = poles(g)
            assert np.all(p.real < 0), p
            assert abs(np.prod(np.abs(p)) ** 0.25 / w - 1.0) < 1e-6, (w, p)  # the definition holds
            knob.append({"w": w, "g": g, "p": p, "q_over_r": g["L4"] ** 2,
                         "w_eq": float(np.prod(np.abs(p)) ** 0.25), "slow": abs(p[0]),
                         "zeta": -p[0].real / abs(p[0])})
    sweep = [r for r in rows if not r["label"]]
    x = np.log10([r["q"] / r["r"] for r in sweep])
    slopes = {name: np.polyfit(x, np.log10([r[name] for r in sweep]), 1)[0] for name in ("w_eq", "slow")}
    return {"rows": rows, "sweep": sweep, "slopes": slopes, "knob": knob}


def bandwidth_table(d) -> str:
    """observerBandwidth set on the FMU: the Q/R it gives (L4^2, since L4 = sqrt(Q/R)), the
    measured geometric mean of the four pole magnitudes and the slow pair."""
    lines = ["| observerBandwidth [rad/s] | Q/R = ω⁸/b² | Q at R = 1e-9 | measured (∏\\|pᵢ\\|)^¼ [rad/s] "
             "| slow pair: abs, damping | poles [rad/s] (and conjugates) |",
             "|---|---|---|---|---|---|"]
    for r in d["knob"]:
        shown = ", ".join(fmt_pole(z) for z in r["p"] if z.imag >= -1e-9)
        lines.append(f"| {r['w']:g} | {num(r['q_over_r'], 3)} | {num(r['q_over_r'] * 1e-9, 3)} | {r['w_eq']:.2f} "
                     f"| {r['slow']:.1f}, {r['zeta']:.2f} | {shown} |")
    return "\n".join(lines)


def table(d) -> str:
    lines = ["| case | Q/R | L1 | L2 | L3 | L4 | poles [rad/s] (and conjugates) | slow pair: abs, damping | w_eq |",
             "|---|---|---|---|---|---|---|---|---|"]
    shown_qr = set()
    for r in d["rows"]:
        if not r["label"] and r["q"] / r["r"] in shown_qr:
            continue  # the sweep's 1.72e8 is the default row
        shown_qr.add(r["q"] / r["r"])
        g = r["g"]
        shown = ", ".join(fmt_pole(z) for z in r["p"] if z.imag >= -1e-9)
        lines.append(f"| {r['label'] + ' ' if r['label'] else ''}| {num(r['q'] / r['r'], 3)} | {num(g['L1'])} | {num(g['L2'])} "
                     f"| {num(g['L3'])} | {num(g['L4'])} | {shown} | {r['slow']:.1f}, {r['zeta']:.2f} "
                     f"| {r['w_eq']:.1f} |")
    return "\n".join(lines)


def rel(a, b) -> float:
    return abs(a - b) / abs(b)


def items(d) -> list:
    rows = {r["label"] or num(r["q"] / r["r"], 3): r for r in d["rows"]}
    k1, default, k2, sweep = rows["paper K1 (Q = 0.17, R = 1e-9)"], rows["default (Q = 0.172, R = 1e-9)"], \
        rows["1.72e6"], d["sweep"]
    L = lambda r: [r["g"][f"L{i}"] for i in range(1, 5)]
    dev1 = [rel(a, b) for a, b in zip(L(default), PAPER_K1)]
    dev2 = [rel(a, b) for a, b in zip(L(k2), PAPER_K2)]
    lower = [rel(a, b) for a, b in zip(L(k1), L(default))]
    assert all(a < b for a, b in zip(L(k1), L(default))), "the printed Q = 0.17 gives lower gains"
    worst = int(np.argmax(dev1))
    others = max(x for i, x in enumerate(dev1) if i != worst)
    for r in d["rows"]:  # L4 = sqrt(Q/R) in every row
        assert rel(r["g"]["L4"], math.sqrt(r["q"] / r["r"])) < 1e-3, r
    g = default["g"]
    mode = np.roots([1.0, -g["a2"], -g["a1"]])
    mode = mode[np.argmax(mode.imag)]
    fast = lambda r: r["p"][2] if r["p"][2].imag > 0 else r["p"][3]
    last = d["rows"][-1]
    held = [r for r in sweep if abs(fast(r) - mode) < 2.0]
    pc = lambda x: f"{100 * x:.1f}".rstrip("0").rstrip(".") + " %"
    sl = d["slopes"]
    tu = "guide/tuning.md"
    return [
        Block.of_script(tu, "observer poles", table(d), COMMAND),
        Block.of_script(tu, "observer bandwidth", bandwidth_table(d), COMMAND),
        Phrase(tu, "is the FMU's default row (Q = 0.172) within {} (L{}; the others within {}), its K2",
               (pc(dev1[worst]), str(worst + 1), pc(others))),
        Phrase(tu, "the Q/R = 1.72e6 row within {} (Section IV.B;", (pc(max(dev2)),)),
        Phrase(tu, "(L1 by {}, L2 by {}, L3 by {}, L4 by {}: the first two rows)", tuple(pc(x) for x in lower)),
        Phrase(tu, "in every row (√1.72e8 = {}).", (f"{math.sqrt(1.72e8):.0f}",)),
        Phrase(tu, "oil-column mode ({}, the roots of s² − a2 s − a1)", (fmt_pole(mode),)),
        Phrase(tu, "nearly where it is (up to Q/R = {}; at {} it moves to {})",
               (num(held[-1]["q"] / held[-1]["r"], 3), num(last["q"] / last["r"], 3), fmt_pole(fast(last)))),
        Phrase(tu, "at a damping of about {}: its magnitude grows as (Q/R)^{} over the sweep (×{} per decade "
               "of Q/R), the equivalent bandwidth w_eq as (Q/R)^{} (×{} per decade)",
               (f"{np.median([r['zeta'] for r in sweep]):.2f}", f"{sl['slow']:.4f}", f"{10 ** sl['slow']:.2f}",
                f"{sl['w_eq']:.4f}", f"{10 ** sl['w_eq']:.2f}")),
        Phrase(tu, "**The slow pair is the observer's bandwidth**: {} rad/s ({} Hz) by default.",
               (f"{default['slow']:.1f}", f"{default['slow'] / (2 * math.pi):.1f}")),
        Phrase(tu, "The slow pair's time constant at the default, 1/{} s = {} ms,",
               (f"{-default['p'][0].real:.1f}", f"{-1e3 / default['p'][0].real:.0f}")),
    ]


def main(argv=None) -> int:
    argv = [a for a in (sys.argv[1:] if argv is None else argv) if a.startswith("--")]
    if argv and SETS:
        raise SystemExit("--docs and --check compare the page's Table 1 numbers: no NAME=VALUE")
    d = measure()
    if not argv:
        g = d["rows"][0]["g"]
        print(f"a1 = {g['a1']:.6g} 1/s2, a2 = {g['a2']:.6g} 1/s, b = {g['b']:.6g} m/(s3 V)")
        print()
        print(table(d))
        print()
        print(bandwidth_table(d))
        print()
        for key, name in (("w_eq", "w_eq"), ("slow", "|p_slow|")):
            slope = d["slopes"][key]
            print(f"log10({name}) against log10(Q/R) over the sweep: slope {slope:.4f} "
                  f"(x10 in Q/R multiplies {name} by {10 ** slope:.3f})")
        return 0
    return docgen.main(items(d), COMMAND, argv)


if __name__ == "__main__":
    sys.exit(main())
