"""Parameter defaults the docs quote in prose, against the FMUs' start values.

    python docs/tools/defaults.py [--docs | --check]

The start values are read from fmus/<Name>/<Name>.toml (the source of the model descriptions
and of the generated variable tables). Each phrase below leaves the quoted default open and
says which variable (and scale, e.g. s -> ms) it is; `--check` fails when a page quotes a
value the FMU does not start with, or when a phrase is gone from its page; `--docs` rewrites
the values (python/keso_asmc/docgen/blocks.py; python/tests/test_docs_numbers.py runs the check).
"""
import pathlib
import sys
import tomllib

from keso_asmc import docgen
from keso_asmc.docgen import Phrase

ROOT = pathlib.Path(__file__).resolve().parents[2]
COMMAND = "python docs/tools/defaults.py"


def starts() -> dict:
    out = {}
    for name in ("KesoAsmc", "EhaPlant", "TrapezoidReference"):
        d = tomllib.loads((ROOT / "fmus" / name / f"{name}.toml").read_text())
        out[name] = {v["name"]: v.get("start") for v in d["variables"]}
    out["core"] = dict(CORE_DEFAULTS)
    return out


# The control core's defaults (keso_control::ControllerConfig::default()) are KesoAsmc's `Legacy`
# preset (fmus/KesoAsmc/src/preset.rs LEGACY; its test legacy_gives_the_control_cores_defaults
# checks that they agree), not the FMU's start values: the pages on the core quote these.
CORE_DEFAULTS = {"boundaryLayer": 0.5, "lambda": 40.0, "w_ref": 500.0, "u_max": 15.0, "du_max": 1e4}

# (page, template, ((fmu, variable, scale), ...)): the value on the page is start * scale.
K, P, R, C = "KesoAsmc", "EhaPlant", "TrapezoidReference", "core"
MS, MM, US = 1e3, 1e3, 1e6
PHRASES = [
    ("faq.md", "stays at its limit `u_max` ({} V)", ((K, "u_max", 1),)),
    ("faq.md", "(1 V = {} rad/s of pump speed by default, `K_a`)", ((K, "K_a", 1),)),
    ("faq.md", "the controller's Ts is {} ms.", ((K, "Ts", MS),)),
    ("coupling.md", "the paper's loop runs with the controller's Ts ({} ms)", ((K, "Ts", MS),)),
    ("guide/communication-step.md", "Set this to Ts ({} ms by default)", ((K, "Ts", MS),)),
    ("guide/communication-step.md", "Ts = 10 ms with the default w_ref = {} rad/s is refused", ((K, "w_ref", 1),)),
    ("guide/connect-your-plant.md", "tracking differentiator of bandwidth `w_ref` = {} rad/s |", ((K, "w_ref", 1),)),
    ("guide/connect-your-plant.md", "with K_a = {} rad/s per V (Table 1;", ((K, "K_a", 1),)),
    ("guide/connect-your-plant.md", "EhaPlant models it as a {} ms lag (`speedTimeConstant`)",
     ((P, "speedTimeConstant", MS),)),
    ("guide/connect-your-plant.md", "| `A_p` | piston area | m² | {} (the area", ((K, "A_p", 1),)),
    ("guide/connect-your-plant.md", "| `D_p` | pump displacement | m³/rad | {} (", ((K, "D_p", 1),)),
    ("guide/connect-your-plant.md", "| `m_p` | moving mass | kg | {} |", ((K, "m_p", 1),)),
    ("guide/connect-your-plant.md", "| `beta_e` | effective bulk modulus | Pa | {} (", ((K, "beta_e", 1),)),
    ("guide/connect-your-plant.md", "| `C_t` | total leakage coefficient | m³/(s·Pa) | {} |", ((K, "C_t", 1),)),
    ("guide/connect-your-plant.md", "| `V_c` | effective chamber volume | m³ | {} (0.5 A_p", ((K, "V_c", 1),)),
    ("guide/connect-your-plant.md", "| `K_a` | motor speed-loop gain | rad/(s·V) | {} |", ((K, "K_a", 1),)),
    ("guide/connect-your-plant.md", "| `Ts` | the sample period ({} ms);", ((K, "Ts", MS),)),
    ("guide/connect-your-plant.md", "the command limit, V ({} by default)", ((K, "u_max", 1),)),
    ("guide/diagnostics.md", "inside ±{} m/s² (the `Legacy` preset's `boundaryLayer`)", ((C, "boundaryLayer", 1),)),
    ("guide/diagnostics.md", "near k_min = {}, rising", ((K, "k_min", 1),)),
    ("guide/diagnostics.md", "stuck at `k_max` ({}):", ((K, "k_max", 1),)),
    ("guide/diagnostics.md", "`advisorGainTime` (default {} s)", ((K, "advisorGainTime", 1),)),
    ("guide/diagnostics.md", "`advisorFraction` (default {}) of the last second", ((K, "advisorFraction", 1),)),
    ("guide/diagnostics.md", "`advisorStroke` (default {} m)", ((K, "advisorStroke", 1),)),
    ("guide/diagnostics.md", "`advisorObserverError` (default {} mm)", ((K, "advisorObserverError", MM),)),
    ("guide/diagnostics.md", "the layer is the `Legacy` preset's `boundaryLayer` = {} m/s²; the default sgn keeps ŝ "
     "chattering inside it.)", ((C, "boundaryLayer", 1),)),
    ("guide/glossary.md", "`boundaryLayer` = {} m/s² by default", ((K, "boundaryLayer", 1),)),
    ("guide/glossary.md", "all poles at −ω0 (`w0` = {} rad/s by default)", ((K, "w0", 1),)),
    ("guide/glossary.md", "`Ts` = {} ms by default", ((K, "Ts", MS),)),
    ("guide/glossary.md", "a 4th-order one (`w_ref` = {} rad/s)", ((K, "w_ref", 1),)),
    ("guide/glossary.md", "and one of bandwidth `w_s` = {} rad/s", ((K, "w_s", 1),)),
    ("guide/simulink.md", "the controller's `Ts`** ({} s by default)", ((K, "Ts", 1),)),
    ("guide/tuning.md", "`Ts` ({} ms by default,", ((K, "Ts", MS),)),
    ("guide/tuning-tool.md", "defaults (lambda = {}, w_ref = {}, R = {}, boundary layer {}) are not changed",
     ((K, "lambda", 1), (K, "w_ref", 1), (K, "R", 1), (K, "boundaryLayer", 1))),
    ("guide/tuning.md", "`k_min` = {} is the floor of the adaptive gain", ((K, "k_min", 1),)),
    ("guide/tuning.md", "tracking differentiator of bandwidth `w_s` = {} rad/s.", ((K, "w_s", 1),)),
    ("guide/tuning.md", "- `boundaryLayer` (default {}: the paper's sgn) replaces sgn", ((K, "boundaryLayer", 1),)),
    ("guide/tuning.md", "- `u_max` ({} V): set it", ((K, "u_max", 1),)),
    ("guide/tuning.md", "`du_max` ({} V/s) limits the rate", ((K, "du_max", 1),)),
    ("library/keso-control.md", "a boundary layer of width {} m/s² by default", ((C, "boundaryLayer", 1),)),
    ("library/keso-control.md", "- **λ**: {} rad/s; **reference derivatives**: a fourth-order tracking differentiator "
     "({} rad/s) unless the caller supplies them; **u_max**: {} V, rate limit {} V/s.",
     ((C, "lambda", 1), (C, "w_ref", 1), (C, "u_max", 1), (C, "du_max", 1))),
    ("library/eha-plant.md", "`max_step` = {} µs (`Integrator::Rk4`)", ((P, "maxStep", US),)),
    ("fmus/EhaPlant.md", "`tolerance` (default {}), a PI", ((P, "tolerance", 1),)),
    ("fmus/EhaPlant.md", "(`maxStep` = {} µs by default)", ((P, "maxStep", US),)),
    ("fmus/KesoAsmc.md", "(the parameter `Ts`, {} ms by default;", ((K, "Ts", MS),)),
    ("README.md", "// KESO-ASMC, Table 1, Ts = {} ms", ((K, "Ts", MS),)),
    ("library/keso-control.md", "// KESO-ASMC, Table 1, Ts = {} ms", ((K, "Ts", MS),)),
    ("fmus/EhaPlant.md", "lifting an {} kg load by rope from a {} kg carriage (Table 1's {} kg moving mass;",
     ((P, "loadMass", 1), (P, "carriageMass", 1), (K, "m_p", 1))),
    ("fmus/EhaPlant.md", "the per-sample variance is therefore the paper's {} m²", ((P, "noiseVariance", 1),)),
    ("library/eha-plant.md", "lifting an {} kg load by rope from a {} kg carriage (Table 1's {} kg moving mass;",
     ((P, "loadMass", 1), (P, "carriageMass", 1), (K, "m_p", 1))),
    ("fmus/TrapezoidReference.md", "Defaults: {} m, {} m, {} s, {} s, {} s, {} s, {} s,",
     tuple((R, n, 1) for n in ("bottom", "stroke", "period", "startDwell", "moveTime", "accelTime", "topDwell"))),
]


def items(s) -> list:
    r = {k: float(v) for k, v in s[R].items() if isinstance(v, (int, float))}
    v_max = r["stroke"] / (r["moveTime"] - r["accelTime"])  # trapezoid: ramp, cruise, ramp in moveTime
    out = [Phrase("fmus/TrapezoidReference.md", "giving a cruise speed of {} m/s and a ramp acceleration of {} m/s²",
                  (f"{v_max:.3f}", f"{v_max / r['accelTime']:.3f}"))]
    for page, template, refs in PHRASES:
        values = []
        for fmu, var, scale in refs:
            v = s[fmu][var]
            if v is None:
                raise SystemExit(f"{fmu}.{var} has no start value")
            x = float(v) * scale
            values.append(float(f"{x:.12g}"))  # 1e-3 s * 1e3 = 1.0000000000000002 ms
        out.append(Phrase(page, template, tuple(values)))
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    return docgen.main(items(starts()), COMMAND, argv)


if __name__ == "__main__":
    sys.exit(main())
