"""The numbers of docs/src/experiments.md outside its generated tables: the calibration's fit
table, the calibrated plant's parameter table (the values, the search ranges and the physical
numbers derived from them), issue 13's verdict paragraph and the size of `all`.

    python -m keso_asmc.docgen page-numbers [--docs | --check]

Sources: the plain-Rust loop of the calibration (calibrate.evaluate, the default and the
long-rope plant), the EhaPlant.fmu and KesoAsmc.fmu of dist/ (start values, the rope force at
rest, the calculated a1), calibrate.PARAMETERS and TARGETS, scenarios.LONG_ROPE and the run list
of `all`, and one co-simulation of the FMUs (the long-rope plant's IV.C run with k_s = 500).
Deterministic. `--docs` writes the block and the phrases into the page, `--check`
fails when they differ (python/keso_asmc/docgen/blocks.py; python/tests/test_docs_numbers.py runs it).
"""
from __future__ import annotations

import math

from .. import docgen
from ..cosim import run_all
from ..docgen import Block, Phrase
from ..fmus import ROOT, FmuArchive, Instance, Workdir
from . import calibrate, scenarios
from .experiments import LARGE_OFFSET, START_OFFSET, specs_for, switching_metrics

COMMAND = "python -m keso_asmc.docgen page-numbers"
PAGE = "experiments.md"
G = 9.81
CRUISE = 1.0 / 1.5  # [m/s] the reference's cruise speed
RATED_PRESSURE = 16.5e6  # [Pa] the pressure the page sizes the friction against


def sig3(x: float) -> str:
    """Three significant digits, trailing zeros kept: 0.250, 1.71, 21.7, 442."""
    return f"{x:#.3g}".rstrip(".")


def sci(x: float) -> str:
    """3.8e-3, 3.14e-3 as the page writes small volumes."""
    mant, exp = f"{x:.3g}".split("e") if "e" in f"{x:.3g}" else (f"{x / 10 ** math.floor(math.log10(x)):.3g}",
                                                              str(math.floor(math.log10(x))))
    return f"{mant}e{int(exp)}"


def pct(x: float, digits: int = 0) -> str:
    return f"{100 * x:.{digits}f} %"


def fmu_values(name: str, outputs=()) -> tuple[dict, dict]:
    with Workdir() as workdir:
        archive = FmuArchive.load(ROOT / "dist" / f"{name}.fmu", workdir, name)
        start = {v.name: v.start for v in archive.md.modelVariables}
        f = Instance(archive, "numbers")
        try:
            f.start(0.0)
            out = dict(zip(outputs, f.get(list(outputs))))
        finally:
            f.free()
    return start, out


def measure() -> dict:
    calibrate.build()
    start, plant = fmu_values("EhaPlant", ("F_rope", "a1"))
    ctl_start, ctl = fmu_values("KesoAsmc", ("a1",))
    specs = specs_for("all")
    smc500 = [s for s in scenarios.apply(specs, "long-rope") if s.key == "C.SMC500"]
    cosim = switching_metrics(run_all(smc500, jobs=1, progress=lambda line: None)["C.SMC500"])
    return {"cal": calibrate.evaluate({}), "long": calibrate.evaluate(scenarios.parameters("long-rope")),
            "p": {k: float(v) for k, v in start.items() if k in LONG_ROPE_KEYS},
            "F_rope": plant["F_rope"], "a1_plant": plant["a1"], "a1_ctl": ctl["a1"],
            "k_b": float(ctl_start["k_b"]), "A_p": float(ctl_start["A_p"]),
            "long_cosim_smc500": cosim["max_e"], "runs": len(specs), "simulated": sum(s.stop_time for s in specs)}


LONG_ROPE_KEYS = tuple(scenarios.LONG_ROPE)
PAPER = {(k, m): v for k, m, v, _w in calibrate.TARGETS}


def fit_table(d) -> str:
    def col(r):
        return [" / ".join(sig3(r[k]["max_e"]) for k in ("C.SMC200", "C.SMC500", "C.ASMC")) + " mm",
                f"{r['C.ASMC']['max_ks']:.0f}", f"{sig3(r['B.clean.K1']['x1_mean'])} mm",
                " / ".join(sig3(r[k]["MAE"]) for k in ("D.ASMC", "D.SMC", "D.PID")) + " mm"]
    paper = [" / ".join(f"{PAPER[(k, 'max_e')]:g}" for k in ("C.SMC200", "C.SMC500", "C.ASMC")) + " mm",
             f"{PAPER[('C.ASMC', 'max_ks')]:g}", f"{PAPER[('B.clean.K1', 'x1_mean')]:g} mm",
             " / ".join(f"{PAPER[(k, 'MAE')]:g}" for k in ("D.ASMC", "D.SMC", "D.PID")) + " mm"]
    names = ["IV.C max \\|e\\|, k_s = 200 / 500 / adaptive", "IV.C peak k_s, adaptive",
             "IV.B KESO (K1) noise-free mean \\|x̃1\\|", "Table 3 MAE KESO-ASMC / KESO-SMC / PID"]
    rows = ["| quantity | paper | calibrated default | long-rope |", "|---|---|---|---|"]
    for name, p, c, lr in zip(names, paper, col(d["cal"]), col(d["long"])):
        rows.append(f"| {name} | {p} | {c} | {lr} |")
    return "\n".join(rows)


def items(d) -> list:
    p, lr, cal, long = d["p"], scenarios.LONG_ROPE, d["cal"], d["long"]
    rng = {name: (lo, hi) for name, lo, hi, _log, _why in calibrate.PARAMETERS}
    m_l, k_r, c_r, k_f, c_f = p["loadMass"], p["ropeStiffness"], p["ropeDamping"], p["floorStiffness"], p["floorDamping"]
    a_p = d["A_p"]
    static = calibrate.complete({"coulombFriction": 1.0})["staticFriction"]
    asmc, smc500 = cal["C.ASMC"], cal["C.SMC500"]
    ks0 = asmc["max_ks0"]
    long_e = [long[k]["max_e"] for k in ("C.SMC200", "C.SMC500", "C.ASMC")]
    row = lambda name, unit: (f"| `{name}` | {{}} {unit} | {{}} {unit} | {{}}-{{}} {unit} |",
                              (p[name], lr[name], *rng[name]))
    phrases = [
        Phrase(PAGE, "`all` is {} co-simulations ({} s simulated),", (str(d["runs"]), f"{d['simulated']:g}")),
        Phrase(PAGE, "(all {} runs in a fraction of a second;", (str(len(cal)),)),
        Phrase(PAGE, "from a start {} mm above the reference (`initialPosition = {}`; the observer seeds x1_hat = y), "
               "and KESO-ASMC once more from {} mm;",
               (f"{1e3 * START_OFFSET:.0f}", f"{START_OFFSET:g}", f"{1e3 * LARGE_OFFSET:.0f}")),
        Phrase(PAGE, "(`PlantParameters::long_rope()`: {} kg carriage, {} kg load on a {} N/m rope that goes slack "
               "near the bottom, a stiff {} N/m pad)",
               (lr["carriageMass"], lr["loadMass"], lr["ropeStiffness"], lr["floorStiffness"])),
        Phrase(PAGE, "(one {} kg mass, `loadMass = 0`,", (lr["carriageMass"] + lr["loadMass"],)),
        Phrase(PAGE, "for k_s = 500 the plain-Rust loop gives {} mm, the co-simulation {} mm)",
               (f"{long['C.SMC500']['max_e']:.2f}", f"{d['long_cosim_smc500']:.2f}")),
        Phrase(PAGE, "| `carriageMass` / `loadMass` | {} / {} kg | {} / {} kg | carriage {}-{} kg, total {} kg |",
               (p["carriageMass"], m_l, lr["carriageMass"], lr["loadMass"], *rng["carriageMass"],
                calibrate.TOTAL_MASS)),
        Phrase(PAGE, *row("ropeStiffness", "N/m")),
        Phrase(PAGE, "a long lift; rope-load mode {} rad/s |", (f"{math.sqrt(k_r / m_l):.0f}",)),
        Phrase(PAGE, *row("ropeDamping", "N s/m")),
        Phrase(PAGE, "| {} of critical with the load: rope", (pct(c_r / (2 * math.sqrt(k_r * m_l))),)),
        Phrase(PAGE, *row("ropePickupPosition", "m")),
        Phrase(PAGE, "hangs partly on the rope ({} kN) and is lifted off over the first {} m of the rise",
               (f"{d['F_rope'] / 1e3:.1f}", f"{p['ropePickupPosition'] + m_l * G / k_r:.2f}")),
        Phrase(PAGE, *row("floorStiffness", "N/m")),
        Phrase(PAGE, "as in lift pits ({} mm under the full load)", (f"{1e3 * m_l * G / k_f:.0f}",)),
        Phrase(PAGE, *row("floorDamping", "N s/m")),
        Phrase(PAGE, "| {} of critical with the load on the buffer", (pct(c_f / (2 * math.sqrt(k_f * m_l))),)),
        Phrase(PAGE, "| `deadVolume` | {} m³ ({} A_p) | {} m³ ({} A_p) | {}-{} A_p |",
               (sci(p["deadVolume"]), f"{p['deadVolume'] / a_p:.3g}", sci(lr["deadVolume"]),
                f"{lr['deadVolume'] / a_p:.3g}", rng["deadVolume"][0] / a_p, rng["deadVolume"][1] / a_p)),
        Phrase(PAGE, "the oil column is {} softer than Table 1's V_c = 0.5 A_p", (pct(1 - d["a1_plant"] / d["a1_ctl"]),)),
        Phrase(PAGE, "| `coulombFriction` / `staticFriction` | {} / {} N | {} / {} N | {}-{} N (static {}x) |",
               (p["coulombFriction"], p["staticFriction"], lr["coulombFriction"], lr["staticFriction"],
                *rng["coulombFriction"], static)),
        Phrase(PAGE, "plus guides, {} of the {} kN force at 16.5 MPa",
               (pct(p["coulombFriction"] / (a_p * RATED_PRESSURE), 1), f"{round(a_p * RATED_PRESSURE / 1e3, -1):.0f}")),
        Phrase(PAGE, *row("viscousFriction", "N s/m")),
        Phrase(PAGE, "seals and guides, {} kN at the 0.67 m/s cruise", (f"{p['viscousFriction'] * CRUISE / 1e3:.1f}",)),
        Phrase(PAGE, "IV.C within 3x of the paper's (<= {} / {} / {} mm)",
               tuple(f"{3 * PAPER[(k, 'max_e')]:.3g}" for k in ("C.SMC200", "C.SMC500", "C.ASMC"))),
        Phrase(PAGE, "**not met** for the adaptive gain ({} mm, {}x)",
               (sig3(asmc["max_e"]), f"{asmc['max_e'] / PAPER[('C.ASMC', 'max_e')]:.1f}")),
        Phrase(PAGE, "(the adaptive gain is {} behind k_s = 500)", (pct(asmc["max_e"] / smc500["max_e"] - 1),)),
        Phrase(PAGE, "KESO (K1) within 2x (<= {} mm)", (f"{2 * PAPER[('B.clean.K1', 'x1_mean')]:.2g}",)),
        Phrase(PAGE, "(KESO-ASMC {} behind KESO-SMC,", (pct(cal["D.ASMC"]["MAE"] / cal["D.SMC"]["MAE"] - 1),)),
        Phrase(PAGE, "at our chamber swaps is about {} m/s³ (k_s0 = |delta| + k_b peaks at about {}, k_s at {})",
               (f"{round(ks0 - d['k_b'], -1):.0f}", f"{round(ks0, -1):.0f}", f"{asmc['max_ks']:.0f}")),
        Phrase(PAGE, "The paper's {} implies an uncertainty of about {} m/s³ at its swaps together with errors of "
               "{}-{} mm",
               (f"{PAPER[('C.ASMC', 'max_ks')]:g}", f"{round(PAPER[('C.ASMC', 'max_ks')] - d['k_b'], -1):.0f}",
                f"{PAPER[('C.ASMC', 'max_e')]:g}", f"{PAPER[('C.SMC200', 'max_e')]:g}")),
        Phrase(PAGE, "the long-rope plant reaches k_s {} with {}-{} mm)",
               (f"{long['C.ASMC']['max_ks']:.0f}", f"{min(long_e):.2g}", sig3(max(long_e)))),
    ]
    return [Block.of_script(PAGE, "calibration fit", fit_table(d), COMMAND)] + phrases


def main(argv) -> int:
    d = measure()
    if not argv:
        print(fit_table(d))
        return 0
    return docgen.main(items(d), COMMAND, argv)
