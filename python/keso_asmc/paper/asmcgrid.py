"""Does the adaptive law earn its place (issue 13, point 5)? IV.C's known-state, noise-free loop
on a plant scenario (default: the report's default plant), ASMC against fixed k_s = 500, over a
grid of the sliding surface's lambda and the bandwidth w_s of the differentiator in the
adaptation (19): max |e| over the last two cycles, ASMC's peak k_s and the time it spends at
k_max (8000). Plain-Rust loop (crates/eha-plant/examples/calibration_eval.rs), not the FMUs.

`python -m keso_asmc.paper asmc-grid [--scenario NAME] [--plant NAME=VALUE ...] [--docs | --check]`

`--docs` writes the two grids of the default plant, with the sentence that counts the wins, into
docs/src/experiments.md (blocks `asmc grid layer` and `asmc grid sgn`); `--check` recomputes them
and fails when the page differs (python/tests/test_docs_numbers.py runs it).
"""
from __future__ import annotations

from .. import docgen
from . import calibrate
from . import scenarios as plant_scenarios

COMMAND = "python -m keso_asmc.paper asmc-grid"

LAMBDAS = (20.0, 40.0, 60.0, 100.0)
BANDWIDTHS = (30.0, 100.0, 300.0, 1000.0)
# The switching function of (15) and (19): the controller's default boundary layer (0.5 m/s^2)
# and sgn as printed in the paper.
SWITCHING = (("boundary layer 0.5 m/s² (the controller's default)", 0.5), ("sgn (as printed in the paper)", 0.0))


def grid(plant, lambdas=LAMBDAS, bandwidths=BANDWIDTHS, boundary_layer=0.5):
    """{(lambda, w_s): {smc500, asmc, max_ks, t_cap}} (max |e| in mm, t_cap in s)."""
    out = {}
    for lam in lambdas:
        ctl = {"lambda": lam, "boundary_layer": boundary_layer}
        smc = calibrate.evaluate(plant, ctl, runs="C")["C.SMC500"]["max_e"]
        for w in bandwidths:
            a = calibrate.evaluate(plant, {**ctl, "w_s": w}, runs="C")["C.ASMC"]
            out[(lam, w)] = {"smc500": smc, "asmc": a["max_e"], "max_ks": a["max_ks"], "t_cap": a["t_cap"]}
    return out


def table(cells, lambdas=LAMBDAS, bandwidths=BANDWIDTHS):
    """Markdown: rows lambda, columns w_s; each cell `ASMC / SMC500 mm (peak k_s)`, bold where
    ASMC beats fixed 500 without reaching k_max."""
    head = "| lambda \\ w_s | " + " | ".join(f"{w:g} rad/s" for w in bandwidths) + " |"
    rows = [head, "|---|" + "---|" * len(bandwidths)]
    wins = 0
    for lam in lambdas:
        cells_row = []
        for w in bandwidths:
            c = cells[(lam, w)]
            win = c["asmc"] < c["smc500"] and c["t_cap"] == 0.0
            wins += win
            text = f"{c['asmc']:.3f} / {c['smc500']:.3f} (k_s ≤ {c['max_ks']:.0f}{', pinned' if c['t_cap'] else ''})"
            cells_row.append(f"**{text}**" if win else text)
        rows.append(f"| {lam:g} | " + " | ".join(cells_row) + " |")
    summary = (f"ASMC beats fixed k_s = 500 in max |e| without reaching k_max in {wins} of "
               f"{len(lambdas) * len(bandwidths)} cells (bold). Cell: ASMC / SMC k_s = 500 max |e| [mm] over the "
               "last two cycles, known state, no noise, and ASMC's peak k_s.")
    return "\n".join(rows) + "\n\n" + summary


def wins_sentence(cells, lead, lambdas=LAMBDAS, bandwidths=BANDWIDTHS) -> str:
    """`lead`, ASMC wins in n of N cells, where, by how much (in % of SMC's max |e|)."""
    won = {w: [lam for lam in lambdas if cells[(lam, w)]["asmc"] < cells[(lam, w)]["smc500"]
               and cells[(lam, w)]["t_cap"] == 0.0] for w in bandwidths}
    gains = [100 * (1 - cells[(lam, w)]["asmc"] / cells[(lam, w)]["smc500"]) for w, lams in won.items() for lam in lams]
    n = len(gains)
    text = f"{lead}, ASMC wins in {n} of {len(lambdas) * len(bandwidths)} cells"
    if n:
        where = "; ".join(f"with w_s = {w:g} rad/s at lambda = {', '.join(f'{lam:g}' for lam in lams)}"
                          for w, lams in won.items() if lams)
        lo, hi = f"{min(gains):.0f}", f"{max(gains):.0f}"
        text += f" ({where}), by {lo} %" if lo == hi else f" ({where}), by {lo}-{hi} %"
    return text + ":"


def doc_blocks(plant) -> list:
    """The page's two grids of `plant`, each after the sentence that counts its wins."""
    out = []
    for name, lead, bl in (("asmc grid layer", "With the controller's boundary layer (0.5 m/s²)", 0.5),
                           ("asmc grid sgn", "With sgn, as printed in the paper (`SwitchingFunction::Sign`)", 0.0)):
        cells = grid(plant, boundary_layer=bl)
        out.append(docgen.Block.of_script("experiments.md", name,
                                          wins_sentence(cells, lead) + "\n\n" + table(cells).split("\n\n")[0], COMMAND))
    return out


def tables(plant):
    """Markdown: one grid per switching function."""
    return "\n\n".join(f"Switching function {label}:\n\n{table(grid(plant, boundary_layer=bl))}"
                         for label, bl in SWITCHING)


def main(scenario=plant_scenarios.DEFAULT, overrides=None, docs=False, check=False):
    calibrate.build()
    plant = {**plant_scenarios.parameters(scenario), **(overrides or {})}
    if docs or check:
        if scenario != plant_scenarios.DEFAULT or overrides:
            raise SystemExit("asmc-grid --docs/--check: the page shows the default plant")
        return docgen.main(doc_blocks(plant), COMMAND, ["--docs"] if docs else ["--check"])
    text = tables(plant)
    print(f"plant scenario {scenario}\n")
    print(text)
    out = calibrate.OUT / f"asmc_grid_{scenario}.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(f"# ASMC against fixed k_s = 500, plant scenario {scenario} (python -m keso_asmc.paper asmc-grid)\n\n"
                   + text + "\n")
    print(f"written: {out}")
    return 0
