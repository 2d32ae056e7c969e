"""The quickstart's four runs (examples/quickstart.py) as docs/src/guide/fmpy.md shows them.

    python docs/tools/quickstart_numbers.py [--docs | --check]

Runs the shipped SSP in fmpy's simulate_ssp (Jacobi), the fmpy master with dist/EhaPlant.fmu
and with dist/EhaPlant-fmi2.fmu (sequential), and the SSP with EhaPlant-fmi2.fmu swapped in,
all with the FMUs' defaults (the quickstart's default 10 s: two 5 s cycles, Ts = 1 ms, plant noise
off: deterministic), and
prints per run max |x - x_ref|, its time, the maximum over the last second and max |u|.
`--docs` writes the table and the numbers quoted in the prose into fmpy.md and README.md,
`--check` fails when they differ (python/keso_asmc/docgen/blocks.py; python/tests/test_docs_numbers.py
runs it).
"""
import importlib.util
import pathlib
import sys
import tempfile

import numpy as np
from fmpy import read_model_description

from keso_asmc import docgen
from keso_asmc.docgen import Block, Phrase

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("quickstart", ROOT / "examples" / "quickstart.py")
q = importlib.util.module_from_spec(spec)
spec.loader.exec_module(q)

COMMAND = "python docs/tools/quickstart_numbers.py"


def stats(r) -> dict:
    err = np.abs(r["x"] - r["x_ref"])
    return {"max": err.max(), "at": r["t"][np.argmax(err)], "last": err[r["t"] >= r["t"][-1] - 1.0].max(),
            "u": np.abs(r["u"]).max(), "r": r}


def measure() -> dict:
    with tempfile.TemporaryDirectory(prefix="quickstart-") as tmp:
        runs = {
            "ssp": stats(q.run_ssp()),
            "fmi3": stats(q.run_master(q.DIST / "EhaPlant.fmu")),
            "fmi2": stats(q.run_master(q.DIST / "EhaPlant-fmi2.fmu")),
            "swap": stats(q.run_ssp(q.swap_plant(q.DIST / "EhaPlant-fmi2.fmu", pathlib.Path(tmp) / "mine.ssp"))),
        }
    start = {v.name: v.start for v in read_model_description(str(q.DIST / "EhaPlant.fmu")).modelVariables}
    runs["load"], runs["g"] = float(start["loadMass"]), float(start["gravity"])
    return runs


def table(d) -> str:
    row = lambda name, s: f"| {name} | {1e3 * s['max']:.3f} mm | {1e3 * s['last']:.3f} mm | {s['u']:.2f} V |"
    a, b = d["fmi3"]["r"], d["fmi2"]["r"]
    same = np.array_equal(a["x"], b["x"]) and np.array_equal(a["u"], b["u"])
    return "\n".join([
        "| run | max abs(x − x_ref) | in the last second | max abs(u) |",
        "|---|---|---|---|",
        row("`dist/KesoAsmcLoop.ssp` in `simulate_ssp` (Jacobi)", d["ssp"]),
        row("`--plant dist/EhaPlant.fmu` (FMI 3.0, sequential master)", d["fmi3"]),
        (f"| `--plant dist/EhaPlant-fmi2.fmu` (FMI 2.0) | {1e3 * d['fmi2']['max']:.3f} mm (the same samples) | | |"
         if same else row("`--plant dist/EhaPlant-fmi2.fmu` (FMI 2.0)", d["fmi2"])),
        row("`--swap-plant dist/EhaPlant-fmi2.fmu`", d["swap"]),
    ])


def items(d) -> list:
    mm = lambda s: f"{1e3 * s['max']:.3f}"
    fp = "guide/fmpy.md"
    return [
        Block.of_script(fp, "quickstart runs", table(d), COMMAND),
        Phrase(fp, "The largest error comes at t = {} s with the SSP and {} s with the sequential master",
               (f"{d['ssp']['at']:.3f}", f"{d['fmi3']['at']:.3f}")),
        Phrase(fp, "where the rope takes the {} kg load off its buffer", (f"{d['load']:.0f}",)),
        Phrase(fp, "one step later than in the sequential master ([Other engines](../engines.md)): {} "
               "against {} mm.", (mm(d["ssp"]), mm(d["fmi3"]))),
        Phrase(fp, "Measured effect: a force of at most {} N (the command, max abs(u)) against the {} kN weight "
               "of the load ({} kg × {} m/s², EhaPlant's `loadMass` and `gravity`); max |x − x_ref| {} mm "
               "with it, {} mm with the plant swapped in",
               (f"{d['ssp']['u']:.0f}", f"{d['load'] * d['g'] / 1e3:.2f}", f"{d['load']:.0f}", f"{d['g']:g}",
                mm(d["ssp"]), mm(d["swap"]))),
        Phrase("README.md", "python examples/quickstart.py # prints max |x - x_ref| ({} mm), writes",
               (f"{1e3 * d['ssp']['max']:.2f}",)),
    ]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    d = measure()
    if not argv:
        print(table(d))
        return 0
    return docgen.main(items(d), COMMAND, argv)


if __name__ == "__main__":
    sys.exit(main())
