"""Communication step h against the controller's sample time Ts (issue 11).

The closed loop of the three FMI 3.0 FMUs, TrapezoidReference -> KesoAsmc -> EhaPlant, stepped
by fmpy's FMU3Slave in the README's sequential order (at each communication point t: the
controller gets x_ref(t) and y(t) and steps, the plant gets the u read after that step and
steps, then the reference steps), 5 s (one cycle of the 1 m trapezoid), no noise, the
controller's defaults except Ts. Measured at each communication point: e = x - x_ref with the
plant's TRUE position, after each step (t = h, 2h, ..., 5 s); MAE = mean |e|, max |e|; end-stop contact (|x - midStrokePosition| >=
stroke / 2 anywhere); and the warnings the controller logged (logging on).

    python -m keso_asmc.paper.commstep [--docs | --check]   # prints the tables; --docs writes them into the page, --check compares

`fmu-tests/test_communication_step.py` asserts the issue's targets on the same runs, and
`docs/src/guide/communication-step.md` shows the table this command prints.
"""
from __future__ import annotations

import datetime
import sys
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np
from .. import docgen
from ..cosim import sequential
from ..docgen.machine import cpu_model
from ..fmus import FmuArchive, Instance

STOP = 5.0
#: (h, Ts) of the table; Ts = 0 follows the communication step.
CASES = [
    (1e-3, 1e-3),
    (2e-3, 1e-3),
    (5e-3, 1e-3),
    (10e-3, 1e-3),
    (1e-3, 0.7e-3),
    (0.5e-3, 1e-3),
    (2e-3, 0.0),
    (10e-3, 0.0),
]
#: w_ref [rad/s] at h = Ts = 1 ms: up to w_ref Ts = 2, the largest the FMU accepts.
BANDWIDTHS = [500.0, 1000.0, 2000.0]
WARNING = 1  # fmi3Warning
#: The h != Ts messages: a handled condition, logged at fmi3OK under this category.
HANDLED = b"logHandledConditions"


@dataclass
class Result:
    h: float
    ts: float
    mae: float
    max_e: float
    end_stop: bool
    warnings: list = field(default_factory=list)
    x: np.ndarray = None
    u: np.ndarray = None


class _Loop:
    """The three FMUs extracted once."""

    def __init__(self, workdir):
        self.parts = {role: FmuArchive.open(role, workdir) for role in ("reference", "controller", "plant")}

    def instance(self, role, logger=None):
        """A bare instantiated fmpy slave of `role` and its value references by name."""
        inst = Instance(self.parts[role], role, logger)
        return inst.slave, {name: v.valueReference for name, v in inst.vars.items()}

    def stroke(self):
        v = self.parts["plant"].variables
        return float(v["midStrokePosition"].start), float(v["stroke"].start)


def run(loop: _Loop, h: float, ts: float, stop: float = STOP, controller: dict | None = None) -> Result:
    """One run of the docs' loop (keso_asmc.cosim.sequential) at a communication step h."""
    warnings = []

    def log(env, status, category, message):
        if status == WARNING or category == HANDLED:
            warnings.append(message.decode())

    ref = Instance(loop.parts["reference"], "reference")
    ctl = Instance(loop.parts["controller"], "controller", log)
    plant = Instance(loop.parts["plant"], "plant")
    try:
        ctl.set_parameters({"Ts": ts, **(controller or {})})
        for f in (ref, ctl, plant):
            f.start(0.0)
        n = int(round(stop / h))
        rec = sequential(ref, ctl, plant, n, h, ref_outputs=["x_ref"], plant_outputs=["y", "x"],
                         controller_inputs=[("x_ref", "reference", "x_ref", 1.0), ("y", "plant", "y", 1.0)])
        xr = np.append(rec.reference[:, 0], ref.value("x_ref"))
        x = np.append(rec.plant[:, 1], plant.value("x"))
        u = rec.controller[:, 0].copy()
    finally:
        for f in (ref, ctl, plant):
            f.free()
    e = (x - xr)[1:]  # after each step, as the engines' observers record it
    mid, stroke = loop.stroke()
    return Result(h, ts, float(np.mean(np.abs(e))), float(np.max(np.abs(e))),
                  bool(np.any(np.abs(x - mid) >= stroke / 2)), warnings, x, u)


def run_cases(cases=CASES, progress=None):
    with tempfile.TemporaryDirectory(prefix="commstep-") as workdir:
        loop = _Loop(workdir)
        out = []
        for h, ts in cases:
            t0 = time.perf_counter()
            out.append(run(loop, h, ts))
            if progress:
                progress(f"  h = {h * 1e3:g} ms, Ts = {ts * 1e3:g} ms: {time.perf_counter() - t0:.1f} s")
        return out


def table(results) -> str:
    base = next((r for r in results if r.h == r.ts == 1e-3), None)
    lines = ["| h [ms] | Ts [ms] | MAE [mm] | MAE / MAE(h = Ts = 1 ms) | max \\|e\\| [mm] | end-stop contact | messages |",
             "|---|---|---|---|---|---|---|"]
    for r in results:
        ratio = f"{r.mae / base.mae:.2f}" if base else "–"
        ts = "0 (follow h)" if r.ts == 0 else f"{r.ts * 1e3:g}"
        lines.append(f"| {r.h * 1e3:g} | {ts} | {r.mae * 1e3:.3f} | {ratio} | {r.max_e * 1e3:.2f} | "
                     f"{'yes' if r.end_stop else 'no'} | {len(r.warnings)} |")
    return "\n".join(lines)


def bandwidth_table(runs) -> str:
    """The w_ref rows at h = Ts = 1 ms, from {w_ref: Result}."""
    lines = ["| w_ref [rad/s] | w_ref Ts | MAE [mm] | max \\|e\\| [mm] | messages |", "|---|---|---|---|---|"]
    for w, r in runs.items():
        lines.append(f"| {w:g} | {w * 1e-3:g} | {r.mae * 1e3:.3f} | {r.max_e * 1e3:.2f} | {len(r.warnings)} |")
    return "\n".join(lines)


def bandwidth_runs(loop) -> dict:
    return {w: run(loop, 1e-3, 1e-3, controller={"w_ref": w}) for w in BANDWIDTHS}


COMMAND = "python -m keso_asmc.paper.commstep"
DOC = "guide/communication-step.md"
PAGE = docgen.path(DOC)


def doc_blocks(steps: str, bandwidths: str) -> list:
    """The two tables of docs/src/guide/communication-step.md as generated blocks
    (python/keso_asmc/docgen/blocks.py: `--docs` writes them, `--check` compares)."""
    return [docgen.Block.of_script(DOC, "commstep steps", steps, COMMAND),
            docgen.Block.of_script(DOC, "commstep bandwidths", bandwidths, COMMAND)]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    t0 = time.perf_counter()
    results = run_cases(progress=lambda line: print(line, flush=True))
    print()
    print(f"closed loop TrapezoidReference -> KesoAsmc -> EhaPlant (FMI 3.0, fmpy FMU3Slave, sequential), "
          f"{STOP:g} s, no noise, controller defaults; {cpu_model()}, "
          f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC")
    print()
    steps = table(results)
    print(steps)
    print()
    for r in results:
        for w in r.warnings[:1]:
            print(f"h = {r.h * 1e3:g} ms, Ts = {r.ts * 1e3:g} ms, first warning: {w}")
    print()
    print("the reference differentiator's bandwidth at h = Ts = 1 ms (w_ref Ts > 2 is refused):")
    print()
    with tempfile.TemporaryDirectory(prefix="commstep-") as workdir:
        bandwidths = bandwidth_table(bandwidth_runs(_Loop(workdir)))
    print(bandwidths)
    rc = 0
    if "--docs" in argv or "--check" in argv:
        rc = docgen.main(doc_blocks(steps, bandwidths), COMMAND, argv)
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return rc


if __name__ == "__main__":
    sys.exit(main())
