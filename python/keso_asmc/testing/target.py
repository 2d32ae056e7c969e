"""The replay on a Cortex-M in QEMU (scripts/target.sh): record the FMU closed loop, compare the
firmware's commands with it, and the cost per sample.

`record DIR` runs fmu-tests/smoke/fmu_loop.c over one 5 s cycle of the reference with the three
FMUs of dist/ (the KesoAsmc FMU with its defaults, KESO-ASMC) and writes DIR/replay.bin, the
(y, x_ref) the controller saw at each sample (little-endian f64 pairs, what the firmware has in
flash), and DIR/fmu-u.bin, the FMU's u. `compare DIR CPU LOG` reads the firmware's semihosting
output LOG (firmware/src/main.rs: one line per sample) and prints the comparison and the cost;
it exits 1 unless every sample is there and its u equals the FMU's bit for bit. `docs` (`--check`) writes (compares) the
table of docs/src/developer/target.md from target/replay/ (one writer: keso_asmc.docgen).
"""
from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

from .platforms import HARNESS, loop_arguments
from ..fmus import ROOT

#: QEMU's MPS2 boards clock SysTick with the 25 MHz processor clock, and -icount shift=0 makes
#: one instruction one nanosecond of virtual time: one SysTick tick is 40 instructions.
INSTRUCTIONS_PER_TICK = 40


def record(out: pathlib.Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        exe = tmp / "fmu_loop"
        subprocess.run(["gcc", "-std=c99", "-O2", "-o", str(exe), str(HARNESS), "-ldl"], check=True)
        try:
            args = loop_arguments(tmp)
        except FileNotFoundError as missing:
            sys.exit(str(missing))
        r = subprocess.run([str(exe)] + args, capture_output=True, text=True, check=True)
    rows = [line.split() for line in r.stdout.splitlines()]
    samples = np.array([[int(h, 16) for h in row[1:]] for row in rows], dtype=np.uint64).view(np.float64)
    x_ref, y, u = samples[:, 0], samples[:, 1], samples[:, 2]
    np.column_stack([y, x_ref]).astype("<f8").tofile(out / "replay.bin")
    u.astype("<f8").tofile(out / "fmu-u.bin")
    print(f"recorded {len(u)} samples of the FMU closed loop into {out}")


def compare(out: pathlib.Path, cpu: str, log: pathlib.Path) -> dict:
    want = np.fromfile(out / "fmu-u.bin", dtype="<f8")
    lines = [line.split() for line in log.read_text().splitlines() if line[:1].isdigit()]
    if len(lines) != len(want):
        sys.exit(f"{cpu}: {len(lines)} samples reported, {len(want)} replayed")
    u = np.array([int(row[1], 16) for row in lines], dtype=np.uint64).view(np.float64)
    ticks = np.array([int(row[8]) for row in lines])
    if not np.all(np.isfinite(u)):
        sys.exit(f"{cpu}: a non-finite command")
    differing = np.flatnonzero(u.view(np.uint64) != want.view(np.uint64))
    difference = np.abs(u - want)
    # Per-sample cost: the median and the largest, in instructions (SysTick ticks x 40).
    instructions = ticks * INSTRUCTIONS_PER_TICK
    result = {
        "cpu": cpu,
        "samples": int(len(u)),
        "differing_samples": int(differing.size),
        "max_abs_difference": float(difference.max()),
        "max_relative_difference": float((difference / np.maximum(np.abs(want), 1e-300)).max()),
        "first_differing_sample": int(differing[0]) if differing.size else None,
        "instructions_median": int(np.median(instructions)),
        "instructions_max": int(instructions.max()),
    }
    if differing.size == 0:
        print(f"{cpu}: bit-identical to the FMU on all {len(u)} samples")
    else:
        print(f"{cpu}: {differing.size} of {len(u)} commands differ from the FMU's, the first at "
              f"k = {differing[0]}; largest |du| = {difference.max():.3e} V")
    print(f"{cpu}: about {result['instructions_median']} instructions per sample "
          f"(median; largest {result['instructions_max']})")
    (out / f"{cpu}.json").write_text(json.dumps(result, indent=1) + "\n")
    # The same core computes the same bits: any difference is a failure.
    if differing.size:
        sys.exit(f"{cpu}: not bit-identical to the FMU")
    return result


PAGE = "developer/target.md"
CPUS = {"cortex-m7": ("Cortex-M7 (QEMU mps2-an500)", "double-precision FPU"),
        "cortex-m4": ("Cortex-M4F (QEMU mps2-an386)", "single-precision FPU: f64 in software")}


def _section(size_report: str, names) -> int:
    total = 0
    for line in size_report.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0] in names and parts[1].isdigit():
            total += int(parts[1])
    return total


def table(out: pathlib.Path) -> str:
    """The page's table from the results of the last scripts/target.sh."""
    import datetime

    from ..docgen.machine import cpu_model

    rows = ["| CPU | flash (code + data) | RAM (data + bss) | instructions per sample (median, largest) "
            "| u equal to the FMU's | largest difference |", "|---|---|---|---|---|---|"]
    for cpu, (name, fpu) in CPUS.items():
        result = json.loads((out / f"{cpu}.json").read_text())
        size = (out / f"{cpu}.size").read_text()
        flash = _section(size, {".vector_table", ".text", ".rodata", ".data"})
        ram = _section(size, {".data", ".bss", ".uninit"})
        equal = f"{result['samples'] - result['differing_samples']} of {result['samples']}"
        rows.append(f"| {name}, {fpu} | {flash / 1024:.1f} KiB | {ram} B (+ stack) "
                    f"| {result['instructions_median']}, {result['instructions_max']} | {equal} "
                    f"| {result['max_abs_difference']:.3g} V |")
    stamp = datetime.datetime.fromtimestamp((out / "cortex-m7.json").stat().st_mtime, datetime.timezone.utc)
    rows.append("")
    rows.append(f"Measured by `./scripts/target.sh` on {stamp:%Y-%m-%d} (QEMU on {cpu_model()}).")
    return "\n".join(rows)


def docs(out: pathlib.Path, check: bool) -> None:
    from ..docgen import Block, path, replace

    block = Block.of_script(PAGE, "target-cost", table(out), "python -m keso_asmc.testing.target docs")
    page = path(PAGE)
    text = page.read_text()
    new = replace(text, block)
    if check:
        if new != text:
            sys.exit(f"{page}: the table differs from target/replay/ (run the --docs command)")
    else:
        page.write_text(new)


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["docs"] and len(argv) == 2 and argv[1] in ("--docs", "--check"):
        docs(ROOT / "target" / "replay", argv[1] == "--check")
    elif argv[:1] == ["record"] and len(argv) == 2:
        record(pathlib.Path(argv[1]))
    elif argv[:1] == ["compare"] and len(argv) == 4:
        compare(pathlib.Path(argv[1]), argv[2], pathlib.Path(argv[3]))
    else:
        sys.exit("usage: python -m keso_asmc.testing.target record DIR | compare DIR CPU LOG | docs --docs|--check")


if __name__ == "__main__":
    main()
