"""Numbers the guides derive from the nominal model (4) and KesoAsmc's defaults
(docs/src/guide/connect-your-plant.md, tuning.md, docs/src/library/keso-control.md).

    python docs/tools/plant_numbers.py [--docs | --check] [dist/KesoAsmc.fmu] [dist/EhaPlant.fmu]

Reads KesoAsmc.fmu's calculated a1, a2, b and its parameter start values, EhaPlant.fmu's
maxPumpSpeed, and prints what they imply. Pure arithmetic on the FMUs' values: the output
does not depend on the CPU. `--docs` writes the numbers quoted in the prose into the pages,
`--check` fails when the pages differ (python/keso_asmc/docgen/blocks.py;
python/tests/test_docs_numbers.py runs it).
"""
import math
import sys

from fmpy import read_model_description

from keso_asmc import docgen
from keso_asmc.docgen import Phrase
from keso_asmc.fmus import FmuArchive, Instance, Workdir

COMMAND = "python docs/tools/plant_numbers.py"
ARGS = [a for a in sys.argv[1:] if not a.startswith("--")]
CTL = ARGS[0] if len(ARGS) > 0 else "dist/KesoAsmc.fmu"
PLANT = ARGS[1] if len(ARGS) > 1 else "dist/EhaPlant.fmu"
REFERENCE = "dist/TrapezoidReference.fmu"
# The Legacy preset's boundary layer [m/s2] and lambda [1/s] (fmus/KesoAsmc/src/preset.rs LEGACY).
LEGACY_LAYER, LEGACY_LAMBDA = 0.5, 40.0
CRUISE = 1.0 / 1.5  # TrapezoidReference: 1 m in 1.5 s of cruise (v_max = 0.667 m/s)


def start_values(path):
    md = read_model_description(path)
    return md, {v.name: v.start for v in md.modelVariables}


def calculated(path, md, names):
    """The calculated parameters `names` of the FMU at `path` with its defaults."""
    with Workdir() as workdir:
        f = Instance(FmuArchive.load(path, workdir), "n")
        try:
            f.start(0.0)
            return dict(zip(names, f.get(names)))
        finally:
            f.free()


def minus(s: str) -> str:
    return s.replace("-", "−")


def sci(x: float, digits: int) -> str:
    """4.272e-4 as the pages write it (no zero-padded exponent)."""
    mant, exp = f"{x:.{digits}e}".split("e")
    return f"{mant}e{int(exp)}"


def numbers() -> dict:
    md, s = start_values(CTL)
    c = calculated(CTL, md, ["a1", "a2", "b", "lambdaInUse"])
    p_md, p = start_values(PLANT)
    f = lambda name: float(s[name])
    n = dict(c)
    n.update({k: f(k) for k in ("A_p", "D_p", "m_p", "beta_e", "C_t", "V_c", "K_a", "u_max", "k_b",
                                "k_min", "k_s_fixed", "k_max", "boundaryLayer", "Ts",
                                "advisorFraction")})
    n["lambda"] = n.pop("lambdaInUse")  # the default lambda = 0 takes it from the model: sqrt(-a1)
    n["maxPumpSpeed"] = float(p["maxPumpSpeed"])
    n["plant"] = calculated(PLANT, p_md, ["a1", "a2", "b"])  # EhaPlant's model (4) at mid-stroke
    # EhaPlant's series compliance V_A V_B / (V_A + V_B) of the two chambers, in units of A_p [m],
    # at mid-stroke and at the ends of the reference's motion (bottom, bottom + stroke).
    _, r = start_values(REFERENCE)
    area, dead, stroke, mid = (float(p[k]) for k in ("A_p", "deadVolume", "stroke", "midStrokePosition"))

    def v_c(x):
        va, vb = dead + area * (stroke / 2 + x - mid), dead + area * (stroke / 2 - x + mid)
        return va * vb / (va + vb) / area
    ends = (float(r["bottom"]), float(r["bottom"]) + float(r["stroke"]))
    n["plant_vc_mid"], n["plant_vc_ends"] = v_c(mid), max(v_c(x) for x in ends)
    n["w_h"] = math.sqrt(-n["a1"])
    n["f_h"] = n["w_h"] / (2 * math.pi)
    n["zeta_h"] = -n["a2"] / (2 * n["w_h"])
    n["v_per_volt"] = -n["b"] / n["a1"]
    n["flow_per_volt"] = n["D_p"] * n["K_a"]
    return n


def report(n) -> str:
    a1, a2, b = n["a1"], n["a2"], n["b"]
    A_p, D_p, m_p, beta, C_t, V_c, K_a = (n[k] for k in ("A_p", "D_p", "m_p", "beta_e", "C_t", "V_c", "K_a"))
    lines = [
        f"a1 = {a1:.6g} 1/s2 (formula -A_p^2 beta_e/(m_p V_c) = {-A_p**2 * beta / (m_p * V_c):.6g})",
        f"a2 = {a2:.6g} 1/s (formula -C_t beta_e/V_c = {-C_t * beta / V_c:.6g})",
        f"b  = {b:.6g} m/(s3 V) (formula beta_e A_p D_p K_a/(m_p V_c) = {beta * A_p * D_p * K_a / (m_p * V_c):.6g})",
        f"hydraulic natural frequency sqrt(-a1) = {n['w_h']:.2f} rad/s = {n['f_h']:.2f} Hz, "
        f"damping -a2/(2 sqrt(-a1)) = {n['zeta_h']:.3f}",
        f"steady piston speed per volt -b/a1 = D_p K_a/A_p = {n['v_per_volt']:.5f} m/s per V "
        f"(pump speed K_a = {K_a} rad/s per V, flow D_p K_a = {n['flow_per_volt']:.4g} m3/s per V)",
        f"the reference's cruise speed {CRUISE:.3f} m/s (TrapezoidReference v_max) needs "
        f"{CRUISE / n['v_per_volt']:.2f} V at steady state, before friction and leakage",
        f"u_max = {n['u_max']} V: pump speed {K_a * n['u_max']:.1f} rad/s, steady speed "
        f"{n['v_per_volt'] * n['u_max']:.3f} m/s",
        f"EhaPlant maxPumpSpeed = {n['maxPumpSpeed']:.2f} rad/s is reached at u = {n['maxPumpSpeed'] / K_a:.2f} V",
    ]
    for name in ("k_b", "k_min", "k_s_fixed", "k_max"):
        lines.append(f"{name} = {n[name]:.0f} m/s3 is {n[name] / b:.3f} V of switching action (k/b)")
    lam, width = n["lambda"], n["boundaryLayer"]
    lines.append(f"lambda = {lam} 1/s: S_c = [{lam**2:.0f}, {2 * lam:.0f}, 1]; the error dynamics on "
                 f"s = 0 are (p + lambda)^2, time constant 1/lambda = {1e3 / lam:.1f} ms")
    lines.append(f"boundaryLayer = {width} m/s2 on s equals a steady position error width/lambda^2 = "
                 f"{1e3 * width / lam**2:.4f} mm; the Legacy preset's {LEGACY_LAYER} m/s2 at its lambda = "
                 f"{LEGACY_LAMBDA:g}: {1e3 * LEGACY_LAYER / LEGACY_LAMBDA**2:.4f} mm")
    lines.append(f"x2 Ts/2 at the cruise speed (the bias of a zero-order hold on y) = "
                 f"{1e3 * CRUISE * n['Ts'] / 2:.2f} mm")
    return "\n".join(lines)


def items(n) -> list:
    b, K_a = n["b"], n["K_a"]
    g = lambda x: f"{x:g}"
    cp, tu, kc = "guide/connect-your-plant.md", "guide/tuning.md", "library/keso-control.md"
    f = n["advisorFraction"]
    return [
        # The advisor's fraction: an exponentially weighted average with a 1 s time constant, so a
        # condition holding from t = 0 on reaches f at t = -ln(1 - f) s.
        Phrase("guide/diagnostics.md", "A condition that starts holding permanently crosses {} after about {} s.",
               (g(f), f"{-math.log(1 - f):.1f}")),
        Phrase(cp, "(`maxPumpSpeed` = {} rad/s, reached at u = {} V)",
               (f"{n['maxPumpSpeed']:.2f}", f"{n['maxPumpSpeed'] / K_a:.2f}")),
        Phrase(cp, "- 1 V is {} rad/s of pump speed and D_p K_a = {} m³/s of pump flow;",
               (g(K_a), sci(n["flow_per_volt"], 3))),
        Phrase(cp, "−b/a1 = D_p K_a / A_p = {} m/s; `u_max` = {} V is {} m/s;",
               (f"{n['v_per_volt']:.4f}", g(n["u_max"]), f"{n['v_per_volt'] * n['u_max']:.3f}")),
        Phrase(cp, "the reference's cruise speed, {} m/s, needs {} V before friction and leakage",
               (f"{CRUISE:.3f}", f"{CRUISE / n['v_per_volt']:.2f}")),
        Phrase(cp, "For Table 1: a1 = {} 1/s², a2 = {} 1/s, b = {} m/(s³·V)",
               (minus(f"{n['a1']:.6g}"), minus(f"{n['a2']:.5g}"), f"{b:.6g}")),
        Phrase(cp, "the series compliance of the two chambers, which at mid-stroke is {} A_p with its dead "
               "volume (Table 1: 0.5 A_p;", (f"{n['plant_vc_mid']:.3f}",)),
        Phrase("library/eha-plant.md", "an oil column {} softer for the calibrated default)",
               (f"{100 * (1 - n['plant']['a1'] / n['a1']):.0f} %",)),
        Phrase(cp, "(EhaPlant: {} A_p at the ends of the reference motion)", (f"{n['plant_vc_ends']:.3f}",)),
        Phrase(cp, "EhaPlant's calculated `a1`, `a2`, `b`, read with fmpy, are those of its own chambers at "
               "mid-stroke: {} 1/s², {} 1/s, {} m/(s³·V)).",
               (minus(f"{n['plant']['a1']:.6g}"), minus(f"{n['plant']['a2']:.5g}"), f"{n['plant']['b']:.6g}")),
        Phrase(cp, "√(−a1) = {} rad/s ({} Hz) with damping −a2/(2√(−a1)) = {} for Table 1",
               (f"{n['w_h']:.2f}", f"{n['f_h']:.2f}", f"{n['zeta_h']:.3f}")),
        Phrase(tu, "oil-column mode is at √(−a1) = {} rad/s ({} Hz) for Table 1 (`plant_numbers.py`), "
               "so {} ms samples it about {} times per period (1/{} Hz = {} ms).",
               (f"{n['w_h']:.2f}", f"{n['f_h']:.2f}", g(1e3 * n["Ts"]),
                f"{1 / (n['f_h'] * n['Ts']):.0f}", f"{n['f_h']:.2f}", f"{1e3 / n['f_h']:.1f}")),
        Phrase(tu, "The default λ = √(−a1) = {} 1/s for Table 1 gives a {} ms time constant",
               (f"{n['lambda']:.1f}", f"{1e3 / n['lambda']:.2f}")),
        Phrase(tu, "In volts of switching action, k/b: {} m/s³ is {} V for Table 1",
               (f"{n['k_b']:.0f}", f"{n['k_b'] / b:.3f}")),
        Phrase(tu, "`k_max` = {} m/s³, which is {} V of switching action for Table 1",
               (f"{n['k_max']:.0f}", f"{n['k_max'] / b:.1f}")),
        Phrase(tu, "at the `Legacy` preset's λ = {} 1/s that is a steady position error of width/λ² = {} mm",
               (f"{LEGACY_LAMBDA:g}", f"{1e3 * LEGACY_LAYER / LEGACY_LAMBDA**2:.4g}")),
        Phrase(tu, "{} V is {} m/s at steady state for Table 1",
               (g(n["u_max"]), f"{n['v_per_volt'] * n['u_max']:.3f}")),
        Phrase(kc, "the command toggles by ±k_s/b every sample ({} V at k_s = {})",
               (f"{n['k_s_fixed'] / b:.2f}", f"{n['k_s_fixed']:.0f}")),
        Phrase(kc, "would bias x1_hat by x2·Ts/2, {} mm at the {} m/s cruise speed",
               (f"{1e3 * CRUISE * n['Ts'] / 2:.2f}", f"{CRUISE:.2f}")),
    ]


def main(argv=None) -> int:
    argv = [a for a in (sys.argv[1:] if argv is None else argv) if a.startswith("--")]
    n = numbers()
    if not argv:
        print(report(n))
    return docgen.main(items(n), COMMAND, argv)


if __name__ == "__main__":
    sys.exit(main())
