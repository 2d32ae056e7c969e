"""What KesoAsmc's outputs look like when the controller and the plant disagree
(docs/src/guide/diagnostics.md, docs/src/guide/tuning.md).

    python docs/tools/mismatch_signatures.py [--docs | --check]

Runs the quickstart's fmpy master (examples/quickstart.py: dist/KesoAsmc.fmu,
dist/TrapezoidReference.fmu, dist/EhaPlant.fmu, sequential coupling, Ts = 1 ms, one 5 s
cycle) once matched and once per mismatch, and prints per run: max |x - x_ref|, max |u|, the
share of samples with |u| at u_max, max k_s, the share of samples with k_s at k_max,
max |d_hat|, the share of samples with |s_hat| within the boundary layer; for the wrong-sign
run, d_hat/u at a few instants. Deterministic (the plant's noise is off by default): the
output does not depend on the CPU. `--docs` writes the table and the numbers quoted in the
prose into the pages, `--check` fails when the pages differ (python/keso_asmc/docgen/blocks.py;
python/tests/test_docs_numbers.py runs it).
"""
import importlib.util
import pathlib
import sys

import numpy as np

from keso_asmc import docgen
from keso_asmc.docgen import Block, Phrase

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("quickstart", ROOT / "examples" / "quickstart.py")
q = importlib.util.module_from_spec(spec)
spec.loader.exec_module(q)

COMMAND = "python docs/tools/mismatch_signatures.py"
U_MAX, K_MAX, LAYER = 15.0, 8000.0, 0.5  # KesoAsmc.toml defaults (u_max, k_max); the Legacy preset's boundaryLayer
A_P, K_A, M_P = 0.007854, 25.13, 1300.0

CASES = [
    ("matched (defaults)", {}, {}),
    ("sign: plant extends on negative u", {"u_gain": -1.0}, {}),
    ("units: plant's y in mm fed as m", {"y_gain": 1000.0}, {}),
    ("model: controller A_p 20 % low", {}, {"A_p": 0.8 * A_P}),
    ("model: controller K_a × 2", {}, {"K_a": 2 * K_A}),
    ("model: controller m_p = 500 kg (carriage only)", {}, {"m_p": 500.0}),
    ("model: controller m_p × 2", {}, {"m_p": 2 * M_P}),
]
RATIO_TIMES = (0.5, 1.0, 3.0, 4.0)


def measure() -> list:
    rows = []
    for label, kw, ctl in CASES:
        r = q.run_master(q.DIST / "EhaPlant.fmu", controller_parameters=ctl, stop_time=5.0, **kw)
        err = np.abs(r["x"] - r["x_ref"])
        u, ks, d = r["u"][:-1], r["k_s"][:-1], r["d_hat"][:-1]
        rows.append({
            "label": label, "err": err.max(), "u": np.abs(u).max(),
            "u_sat": np.mean(np.abs(u) >= 0.999 * U_MAX), "ks": ks.max(),
            "ks_max": np.mean(ks >= 0.999 * K_MAX), "d": np.abs(d).max(),
            "layer": np.mean(np.abs(r["s_hat"][:-1]) <= LAYER), "samples": len(u),
            "ratios": [r["d_hat"][int(t * 1000)] / r["u"][int(t * 1000)] for t in RATIO_TIMES],
        })
    return rows


def minus(s: str) -> str:
    return s.replace("-", "−") if not s.startswith("1e") else s


def pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def table(rows) -> str:
    lines = ["| case | max abs(x − x_ref) [mm] | max abs(u) [V] | u at u_max | max k_s [m/s³] "
             "| k_s at k_max | max abs(d_hat) [V] | abs(s_hat) within the layer |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['label']} | {1e3 * r['err']:.3g} | {r['u']:.2f} | {pct(r['u_sat'])} "
                     f"| {r['ks']:.0f} | {pct(r['ks_max'])} | {r['d']:.3g} | {pct(r['layer'])} |")
    return "\n".join(lines)


def items(rows) -> list:
    m, sign = rows[0], rows[1]
    by = {r["label"]: r for r in rows}
    mm = lambda r: f"{1e3 * r['err']:.3g}"
    worst_model = max(r["err"] for r in rows[3:]) / m["err"]
    ratio = lambda x: minus(f"{x:.2f}")
    return [
        Block.of_script("guide/diagnostics.md", "mismatch signatures", table(rows), COMMAND),
        Phrase("guide/diagnostics.md", "(The percentages are shares of the {} samples, rounded;",
               (f"{m['samples']}",)),
        Phrase("guide/diagnostics.md", "(matched run: max {} V of 15)", (f"{m['u']:.2f}",)),
        Phrase("guide/diagnostics.md", "a few volts (matched run: max {} V)", (f"{m['d']:.3g}",)),
        Phrase("guide/diagnostics.md", "(matched run: {} of the samples, rounded)", (pct(m["layer"]),)),
        Phrase("guide/diagnostics.md", "falling back (matched run: max {})", (f"{m['ks']:.0f}",)),
        Phrase("guide/diagnostics.md", "on the paper's reference (matched run: max {} mm)", (mm(m),)),
        Phrase("guide/diagnostics.md", "u sits on ±u_max for {} of the run, the piston runs away "
               "(here into the end stop, {} m off)", (pct(sign["u_sat"]), f"{sign['err']:.2g}")),
        Phrase("guide/diagnostics.md", "up to 2 u_max (max abs(d_hat) {} V):", (f"{sign['d']:.3g}",)),
        Phrase("guide/diagnostics.md", "a disturbance of about −2u ({} u at t = 0.5 s), once it sits "
               "on the end stop as −u ({} u at t = 3 s, {} u at 4 s;",
               tuple(ratio(sign["ratios"][i]) for i in (0, 2, 3))),
        Phrase("guide/diagnostics.md", "k_s at k_max {} of the time and d_hat in the thousands of "
               "volts (max {} V)", (pct(rows[2]["ks_max"]), f"{rows[2]['d']:.3g}")),
        Phrase("guide/diagnostics.md", "(here up to {} times the matched error)", (f"{worst_model:.1f}",)),
        Phrase("guide/connect-your-plant.md", "quickstart's fmpy master peaks at {} V over the cycle",
               (f"{m['u']:.2f}",)),
        Phrase("guide/tuning.md", "max |x − x_ref| {} mm matched; {} mm with the controller's A_p "
               "20 % low; {} mm with its K_a doubled; {} mm with m_p = 500 kg (the carriage "
               "alone); {} mm with m_p doubled.",
               tuple(mm(by[k]) for k in ("matched (defaults)", "model: controller A_p 20 % low",
                                         "model: controller K_a × 2",
                                         "model: controller m_p = 500 kg (carriage only)",
                                         "model: controller m_p × 2"))),
    ]


def main(argv=None) -> int:
    rows = measure()
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print(table(rows))
        print()
        print("wrong sign, d_hat/u at t = " + ", ".join(
            f"{t} s: {x:.2f}" for t, x in zip(RATIO_TIMES, rows[1]["ratios"])))
    return docgen.main(items(rows), COMMAND, argv)


if __name__ == "__main__":
    sys.exit(main())
