"""The benchmark tables of docs/src/developer/benchmarks.md, measured and generated.

    scripts/bench.sh            # measure everything, write benchmarks.json, regenerate the tables
    scripts/bench.sh --no-criterion   # keep the criterion part of the last run (faster)
    scripts/bench.sh --check    # the tables are what benchmarks.json renders to (no measuring)
    scripts/bench.sh --render   # regenerate the tables from benchmarks.json only

What it measures, in one run on one core (the process pins itself to CPU 0, every engine and
program it starts inherits that):

- the minimal C FMI 3.0 binary (benches/abi/minimal_fmu.c) and KesoAsmc.fmu, per call through
  dlopen (benches/abi/timing.c `calls`): fmi3DoStep (h = 1 ms), one fmi3SetFloat64, one
  fmi3GetFloat64; interleaved, REPEATS times, the median kept;
- the three FMI 3.0 FMUs in a closed loop with a bare C master (timing.c `loop`: the docs'
  order, the paper's IV.D loop with measurement noise, 10 s simulated), the plant once with its
  default integrator and once with the RK4 reference: the time per fmi3DoStep of each FMU and of
  the whole loop;
- the same closed loop in ecos (FMI 3.0 and FMI 2.0), libcosim (FMI 2.0) and an fmpy master
  (FMI 3.0, the docs' sequential order as keso_asmc.cosim does it): simulated seconds per wall
  second;
- the criterion benches of the control core and of the plant (cargo bench), their medians.

Every time is also given as a ratio to the minimal C binary's fmi3DoStep of the same run, the
machine's yardstick. The JSON keeps the raw numbers, the CPU model and the date; the tables are
rendered from it between `<!-- BEGIN bench NAME ... -->` and `<!-- END bench NAME -->`.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile

from keso_asmc.docgen import Block, render
from keso_asmc.docgen.machine import cpu_model

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = pathlib.Path(os.environ.get("KESO_ASMC_DIST", ROOT / "dist"))
PAGE = ROOT / "docs" / "src" / "developer" / "benchmarks.md"
DATA = ROOT / "docs" / "src" / "developer" / "benchmarks.json"
BUILD = ROOT / "target" / "bench"
REPEATS = 5
CALLS = 2_000_000  # per-call loops
LOOP_STEPS = 10_000  # 10 s at h = 1 ms
COMMAND = "scripts/bench.sh"

# The targets (issue 12; the control core's and the FMI layer's from the docs before it). A row
# without a target shows "–". Each is (limit, unit of the limit, "<=" or ">=").
TARGETS = {
    "plant_step": (5e3, "ns", "<="),  # EhaPlant fmi3DoStep, h = 1 ms
    "plant_10s": (50e-3, "s", "<="),  # the plant's share of a 10 s closed loop
    "plant_speedup": (10.0, "x", ">="),  # over the 10 us RK4
    "controller_step": (200.0, "ns", "<="),  # KesoAsmc fmi3DoStep
    # Issue 12, part 2 (the FMI call path): ratios to the minimal C binary of the same run.
    "set1": (4.0, "x", "<="),  # KesoAsmc fmi3SetFloat64 of one value / the minimal's
    "get1": (4.0, "x", "<="),  # KesoAsmc fmi3GetFloat64 of one value / the minimal's
    # KesoAsmc fmi3DoStep in the closed loop (timing.c `loop`) / one controller sample
    # (criterion), both of the same run: what the FMI glue adds to the sample where it runs
    "closed_loop_step": (1.5, "x", "<="),
    "ecos_fmi3": (100.0, "x", ">="),  # real time, one core
    "instantiate": (200e3, "ns", "<="),
    "control_sample": (60.0, "ns", "<="),  # issue 12, part 3 (Controller::new and the Riccati solve: no target)
}


# ------------------------------------------------------------------------------------------
# Measuring
# ------------------------------------------------------------------------------------------


def build_c():
    BUILD.mkdir(parents=True, exist_ok=True)
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-O2", "-o", str(BUILD / "timing"), str(ROOT / "benches/abi/timing.c"), "-ldl"], check=True)
    subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(BUILD / "minimal.so"),
                    str(ROOT / "benches/abi/minimal_fmu.c")], check=True)


class Fmu:
    """An FMI 3.0 archive of dist/, extracted: its library, token and value references."""

    def __init__(self, name: str, workdir: pathlib.Path):
        path = DIST / f"{name}.fmu"
        if not path.exists():
            sys.exit(f"{path} missing: build it with `cargo run --release -p xtask -- fmu --native-only`")
        self.path = path
        target = workdir / name
        with zipfile.ZipFile(path) as z:
            z.extractall(target)
            md = ET.fromstring(z.read("modelDescription.xml"))
        self.token = md.get("instantiationToken")
        ident = md.find("CoSimulation").get("modelIdentifier")
        self.lib = str(target / "binaries" / "x86_64-linux" / f"{ident}.so")
        self.vr = {v.get("name"): v.get("valueReference") for v in md.find("ModelVariables")}


def timing(*args) -> dict:
    out = subprocess.run([str(BUILD / "timing"), *map(str, args)], check=True, capture_output=True, text=True).stdout
    words = out.split()
    return {words[i]: float(words[i + 1]) for i in range(0, len(words), 2)}


def median_of(runs: list[dict]) -> dict:
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def measure_calls(ctrl: Fmu) -> dict:
    minimal, controller = [], []
    for _ in range(REPEATS):
        minimal.append(timing("calls", BUILD / "minimal.so", "x", CALLS, 1, 0))
        controller.append(timing("calls", ctrl.lib, ctrl.token, CALLS, ctrl.vr["y"], ctrl.vr["u"]))
    return {"minimal": median_of(minimal), "controller": median_of(controller)}


def loop_args(ctrl: Fmu, plant: Fmu, ref: Fmu, integrator: int) -> list:
    c, p, r = ctrl.vr, plant.vr, ref.vr
    return ["loop", LOOP_STEPS, p["noiseEnabled"], p["integrator"], integrator,
            ctrl.lib, ctrl.token, c["referenceSource"], c["x_ref"], c["dx_ref"], c["ddx_ref"], c["dddx_ref"],
            c["y"], c["u"], plant.lib, plant.token, p["u"], p["y"],
            ref.lib, ref.token, r["x_ref"], r["dx_ref"], r["ddx_ref"], r["dddx_ref"]]


def measure_loop(ctrl: Fmu, plant: Fmu, ref: Fmu) -> dict:
    out = {}
    for name, item in (("default", 1), ("rk4", 2)):
        runs = [timing(*loop_args(ctrl, plant, ref, item)) for _ in range(REPEATS if item == 1 else 3)]
        out[name] = median_of(runs)
    return out


COMPONENTS = {"reference": "TrapezoidReference", "controller": "KesoAsmc", "plant": "EhaPlant"}
CONNECTIONS = [  # the coupling of the docs (test_engines.py, the SSP)
    ("reference.x_ref", "controller.x_ref"), ("reference.dx_ref", "controller.dx_ref"),
    ("reference.ddx_ref", "controller.ddx_ref"), ("reference.dddx_ref", "controller.dddx_ref"),
    ("plant.y", "controller.y"), ("plant.x", "controller.x1_true"), ("plant.v", "controller.x2_true"),
    ("plant.a", "controller.x3_true"), ("controller.u", "plant.u"),
]
SIM_SECONDS = 10.0


def fmu_path(model: str, version: int) -> str:
    p = DIST / (f"{model}-fmi2.fmu" if version == 2 else f"{model}.fmu")
    if not p.exists():
        sys.exit(f"{p} missing: build it with `cargo run --release -p xtask -- fmu --native-only`")
    return str(p)


def ecos_run(version: int) -> float:
    import importlib.util
    import stat

    spec = importlib.util.find_spec("ecospy")
    binaries = pathlib.Path(spec.origin).parent / "binaries"
    for exe in ("ecos", "proxyfmu"):  # the wheel ships them without the run bit
        p = binaries / exe
        p.chmod(p.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure
    from ecospy.lib import EcosLib

    EcosLib.set_log_level("warn")
    ss = EcosSimulationStructure()
    for c, m in COMPONENTS.items():
        ss.add_model(c, fmu_path(m, version))
    for src, dst in CONNECTIONS:
        ss.make_real_connection(src.replace(".", "::"), dst.replace(".", "::"))
    sim = EcosSimulation(structure=ss, step_size=1e-3)
    assert sim.init()
    t0 = time.perf_counter()
    sim.step(int(SIM_SECONDS / 1e-3))
    wall = time.perf_counter() - t0
    sim.terminate()
    sim.free()
    return wall


def libcosim_run() -> float:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave
    from fmpy import read_model_description

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=1_000_000)
    for c, m in COMPONENTS.items():
        ex.add_local_slave(CosimLocalSlave(fmu_path=fmu_path(m, 2), instance_name=c))
    idx = {c: ex.slave_index_from_instance_name(c) for c in COMPONENTS}
    vr = {c: {v.name: v.valueReference for v in read_model_description(fmu_path(m, 2)).modelVariables}
          for c, m in COMPONENTS.items()}
    for src, dst in CONNECTIONS:
        (a, av), (b, bv) = src.split("."), dst.split(".")
        assert ex.connect_real_variables(idx[a], vr[a][av], idx[b], vr[b][bv]) == 0
    t0 = time.perf_counter()
    assert ex.step(int(SIM_SECONDS / 1e-3))
    return time.perf_counter() - t0


def fmpy_run() -> float:
    """The docs' sequential loop as keso_asmc.cosim runs it (IV.D: KESO-ASMC, noise)."""
    from keso_asmc.cosim import Archives, RunSpec, simulate
    from keso_asmc.fmus import Workdir

    spec = RunSpec("bench", "bench", SIM_SECONDS, {}, False, True)
    with Workdir() as workdir:
        archives = Archives(workdir)
        t0 = time.perf_counter()
        simulate(spec, archives)
        return time.perf_counter() - t0


def in_child(fn_name: str, *args) -> float:
    """Runs one engine in a fresh interpreter (pinned like this one), returns its wall time."""
    code = (f"import runpy; bench = runpy.run_path({str(pathlib.Path(__file__).resolve())!r}); "
            f"print(bench[{fn_name!r}](*{args!r}))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    return float(out.strip().splitlines()[-1])


def measure_engines() -> dict:
    out = {}
    for key, fn, args in (("ecos_fmi3", "ecos_run", (3,)), ("ecos_fmi2", "ecos_run", (2,)),
                          ("libcosim_fmi2", "libcosim_run", ()), ("fmpy_fmi3", "fmpy_run", ())):
        walls = [in_child(fn, *args) for _ in range(3)]
        out[key] = {"wall": statistics.median(walls), "simulated": SIM_SECONDS}
    return out


def measure_criterion() -> dict:
    """cargo bench of the control core and of the plant; every benchmark's median [ns]."""
    out = {}
    for package, bench in (("keso-control", "control"), ("eha-plant", "plant"), ("fmu-test-support", "fmi")):
        subprocess.run(["cargo", "bench", "-q", "-p", package, "--bench", bench, "--", "--noplot"], cwd=ROOT,
                       check=True, stdout=subprocess.DEVNULL)
    base = ROOT / "target" / "criterion"
    for est in base.glob("**/new/estimates.json"):
        bench_json = est.parent / "benchmark.json"
        if not bench_json.exists():
            continue
        title = json.loads(bench_json.read_text()).get("full_id")
        out[title] = json.loads(est.read_text())["median"]["point_estimate"]
    return out


def measure(criterion: bool) -> dict:
    os.sched_setaffinity(0, {0})
    build_c()
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        ctrl, plant, ref = Fmu("KesoAsmc", work), Fmu("EhaPlant", work), Fmu("TrapezoidReference", work)
        data = {
            "cpu": cpu_model(),
            "cores": os.cpu_count(),
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "load_before": os.getloadavg()[0],
            "calls": measure_calls(ctrl),
            "loop": measure_loop(ctrl, plant, ref),
            "engines": measure_engines(),
        }
    if criterion:
        data["criterion"] = measure_criterion()
    elif DATA.exists():
        old = json.loads(DATA.read_text())
        if "criterion" in old:
            data["criterion"] = old["criterion"]
            data["criterion_from"] = old.get("criterion_from", old["date"])
    data["load_after"] = os.getloadavg()[0]
    return data


# ------------------------------------------------------------------------------------------
# Rendering
# ------------------------------------------------------------------------------------------


def fmt_time(ns: float) -> str:
    if ns >= 1e9:
        return f"{ns / 1e9:.2f} s"
    if ns >= 1e6:
        return f"{ns / 1e6:.1f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.2f} µs"
    return f"{ns:.1f} ns"


def target_cells(key: str, value: float) -> tuple[str, str]:
    """(target text, met text) of a row, value in the target's unit."""
    if key not in TARGETS:
        return "–", "–"
    limit, unit, op = TARGETS[key]
    text = {"ns": fmt_time(limit), "s": fmt_time(limit * 1e9), "x": f"{limit:g}×"}[unit]
    ok = value <= limit if op == "<=" else value >= limit
    return f"{'≤' if op == '<=' else '≥'} {text}", "met" if ok else "**not met**"


def header(d: dict, what: str) -> str:
    return (f"Measured {d['date']} on {d['cpu']} ({d['cores']} cores, load average {d['load_before']:.1f} "
            f"before, {d['load_after']:.1f} after; shared with other work), by `{COMMAND}`{what}. "
            f"Ratios: to the minimal C FMI 3.0 binary's fmi3DoStep ({fmt_time(d['calls']['minimal']['doStep'])}) "
            "timed in the same run (`benches/abi/minimal_fmu.c`); "
            "absolute times differ from machine to machine, the ratios much less.\n")


def net_of_clock(loop: dict) -> dict:
    """A closed-loop record with the clock's own cost taken off each FMU's doStep: timing.c
    times each doStep between two clock reads, so each time holds that cost once, and it times
    an empty pair of reads at every step of the same loop ("timer"). A record from before the
    timer was measured has none and is returned as it is."""
    if "timer" not in loop:
        return loop
    return {k: v - loop["timer"] if k in ("controller", "plant", "reference") else v for k, v in loop.items()}


def clock_note(loop: dict) -> str:
    if "timer" not in loop:
        return ""
    return (f" The closed-loop doStep times are less the clock's own cost ({fmt_time(loop['timer'])}: "
            "the loop times an empty pair of clock reads at every step, as each doStep is timed), "
            "which a criterion sample does not contain either.")


def render_fmi(d: dict) -> str:
    m, c = d["calls"]["minimal"], d["calls"]["controller"]
    floor = m["doStep"]
    dp, rk = net_of_clock(d["loop"]["default"]), net_of_clock(d["loop"]["rk4"])
    timed = "timer" in dp
    rows = []

    def row(what, key, ns, minimal=None):
        base = minimal if minimal is not None else floor
        ratio_target = key in TARGETS and TARGETS[key][1] == "x"
        t, ok = target_cells(key, ns / base if ratio_target else ns) if key else ("–", "–")
        rows.append(f"| {what} | {t} | {fmt_time(ns)} | {ns / base:.1f}× | {ok} |")

    row("minimal C: `fmi3DoStep`", None, m["doStep"])
    row("minimal C: `fmi3SetFloat64` (1 value)", None, m["set1"], m["set1"])
    row("minimal C: `fmi3GetFloat64` (1 value)", None, m["get1"], m["get1"])
    row("KesoAsmc `fmi3DoStep`, h = Ts (one KESO-ASMC sample)", "controller_step", c["doStep"])
    sample = find(d.get("criterion", {}), "controller sample")
    if sample is not None:
        closed = dp["controller"]
        t, ok = target_cells("closed_loop_step", closed / sample)
        if "criterion_from" in d:  # the sample was timed in another run, under another load
            ok = "not judged (the sample is from another run)"
        clock = f", net of the clock's own {fmt_time(dp['timer'])} per step" if timed else ""
        rows.append(f"| KesoAsmc `fmi3DoStep` in the closed loop (`timing.c` `loop`, {fmt_time(closed)}{clock}) / one "
                    f"controller sample (criterion, {fmt_time(sample)}), same run | {t} | "
                    f"{closed / sample:.2f}× the sample | {closed / floor:.1f}× | {ok} |")
    row("KesoAsmc `fmi3SetFloat64` (1 value) / minimal C's", "set1", c["set1"], m["set1"])
    row("KesoAsmc `fmi3GetFloat64` (1 value) / minimal C's", "get1", c["get1"], m["get1"])
    row("EhaPlant `fmi3DoStep`, h = 1 ms, in the closed loop (DormandPrince45, default)", "plant_step", dp["plant"])
    row("EhaPlant `fmi3DoStep`, h = 1 ms, in the closed loop (RK4, maxStep = 10 µs)", None, rk["plant"])
    t, ok = target_cells("plant_10s", dp["plant"] * 1e4 / 1e9)
    rows.append(f"| EhaPlant: its share of a 10 s closed loop (10 000 steps, default) | {t} | "
                f"{fmt_time(dp['plant'] * 1e4)} | – | {ok} |")
    speed = rk["plant"] / dp["plant"]
    t, ok = target_cells("plant_speedup", speed)
    rows.append(f"| EhaPlant: default against RK4, same run | {t} | {speed:.0f}× faster | – | {ok} |")
    row("TrapezoidReference `fmi3DoStep`, in the closed loop", None, dp["reference"])
    crit = d.get("criterion", {})
    for label, prefix, key in (
            ("KesoAsmc `fmi3DoStep`, h = Ts, criterion (`cargo bench -p fmu-test-support --bench fmi`)",
             "fmi3DoStep h=Ts", "controller_step"),
            ("KesoAsmc instantiate + enter/exit initialization + free, criterion", "instantiate", "instantiate")):
        ns = find(crit, prefix)
        if ns is not None:
            row(label, key, ns)
    return (header(d, "") + "\n| what | target | this run | ratio | target met |\n|---|---|---|---|---|\n"
            + "\n".join(rows) + "\n\nSet/Get rows: the ratio is to the minimal C binary's own Set/Get. The plant "
            "is timed inside the closed loop of the three FMI 3.0 FMUs with a bare C master "
            "(`benches/abi/timing.c` `loop`: KESO-ASMC, measurement noise, "
            "the docs' order), since its cost depends on the motion; the controller with its inputs held "
            f"(`calls`). Medians of {REPEATS} runs (RK4: 3).{clock_note(dp)}\n")


def render_throughput(d: dict) -> str:
    floor = d["calls"]["minimal"]["doStep"]
    loop_ns = d["loop"]["default"]["loop"]
    rows = [f"| bare C master (`benches/abi/timing.c`), FMI 3.0 | – | {1e6 / loop_ns:.0f}× | "
            f"{fmt_time(loop_ns)} | {loop_ns / floor:.0f}× | – |"]
    names = {"ecos_fmi3": "ecos, FMI 3.0", "ecos_fmi2": "ecos, FMI 2.0", "libcosim_fmi2": "libcosim, FMI 2.0",
             "fmpy_fmi3": "fmpy master (`keso_asmc.cosim`), FMI 3.0"}
    for key, name in names.items():
        e = d["engines"][key]
        rt = e["simulated"] / e["wall"]
        per = e["wall"] / (e["simulated"] / 1e-3) * 1e9
        t, ok = target_cells(key, rt)
        rows.append(f"| {name} | {t} | {rt:.0f}× | {fmt_time(per)} | {per / floor:.0f}× | {ok} |")
    return (header(d, "") + "\n| engine (three FMUs, h = 1 ms, 10 s simulated, one core) | target | "
            "real time factor (simulated s / wall s) | wall time per step | ratio | target met |\n"
            "|---|---|---|---|---|---|\n" + "\n".join(rows)
            + "\n\nThe default plant integrator; the C master and fmpy in the docs' order (IV.D: KESO-ASMC, "
            "measurement noise), ecos and libcosim with their Jacobi stepping and the default parameters "
            "(the coupling of `fmu-tests/test_engines.py`). Each engine in its own process pinned to one core; "
            "medians of 3 runs.\n")


# (row label, criterion id or id prefix, target key)
CONTROL_ROWS = [
    ("one controller sample, KESO + ASMC", "controller sample", "control_sample"),
    ("KESO gain, continuous Riccati solve", "KESO gain", "riccati"),
    ("`Controller::new` (gain, discretization, filters)", "Controller::new", None),
]
PLANT_ROWS = [
    ("`Plant::advance(1 ms)` + outputs, following the reference (DormandPrince45, default)",
     "plant advance 1 ms + outputs (DormandPrince45)", None),
    ("`Plant::advance(1 ms)` + outputs, following the reference (RK4, 10 µs)",
     "plant advance 1 ms + outputs (RK4 10 us)", None),
    ("one right-hand side evaluation", "plant right-hand side", None),
    ("a 5 s reference cycle at 1 ms (DormandPrince45)", "plant cycle/5 s reference cycle at 1 ms (DormandPrince45)", None),
    ("a 5 s reference cycle at 1 ms (RK4, 10 µs)", "plant cycle/5 s reference cycle at 1 ms (RK4 10 us)", None),
]


def find(criterion: dict, prefix: str) -> float | None:
    """The median of the benchmark named `prefix`, or else of the one whose id starts with it."""
    if prefix in criterion:
        return criterion[prefix]
    hits = sorted(k for k in criterion if k.startswith(prefix))
    return criterion[hits[0]] if len(hits) == 1 else None


def render_criterion(d: dict, rows, what) -> str:
    crit = d.get("criterion", {})
    floor = d["calls"]["minimal"]["doStep"]
    lines = []
    for label, prefix, key in rows:
        ns = find(crit, prefix)
        if ns is None:
            lines.append(f"| {label} | – | not measured | – | – |")
            continue
        t, ok = target_cells(key, ns) if key else ("–", "–")
        ratio = f"{ns / floor:.1f}×" if ns < 1e6 else "–"  # a ratio for the per-call rows only
        lines.append(f"| {label} | {t} | {fmt_time(ns)} | {ratio} | {ok} |")
    note = ""
    if "criterion_from" in d:
        note = f" (the criterion medians are from the run of {d['criterion_from']})"
    return (header(d, note) + f"\n`{what}` (criterion medians)\n\n| what | target | this run | ratio | target met |\n"
            "|---|---|---|---|---|\n" + "\n".join(lines) + "\n")


BLOCKS = {
    "control": lambda d: render_criterion(d, CONTROL_ROWS, "cargo bench -p keso-control --bench control"),
    "fmi": render_fmi,
    "plant": lambda d: render_criterion(d, PLANT_ROWS, "cargo bench -p eha-plant --bench plant"),
    "throughput": render_throughput,
}


def blocks(d: dict) -> list[Block]:
    return [Block(PAGE, f"bench {name}", fn(d).removesuffix("\n"), COMMAND, f"{COMMAND} --check")
            for name, fn in BLOCKS.items()]


def rendered(page: str, d: dict) -> str:
    return render(page, blocks(d))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="fail if the tables are not what benchmarks.json renders to")
    ap.add_argument("--render", action="store_true", help="regenerate the tables from benchmarks.json, no measuring")
    ap.add_argument("--no-criterion", action="store_true", help="keep the criterion medians of the last run")
    args = ap.parse_args(argv)
    page = PAGE.read_text()
    if args.check or args.render:
        if not DATA.exists():
            print(f"{DATA} missing: run {COMMAND}", file=sys.stderr)
            return 1
        d = json.loads(DATA.read_text())
        for k in ("cpu", "date"):
            if not d.get(k):
                print(f"{DATA}: no `{k}`", file=sys.stderr)
                return 1
        new = rendered(page, d)
        if args.check:
            if new != page:
                print(f"{PAGE.relative_to(ROOT)}: the benchmark tables are not what "
                      f"{DATA.relative_to(ROOT)} renders to; run {COMMAND} (or --render)", file=sys.stderr)
                return 1
            print(f"{PAGE.relative_to(ROOT)}: benchmark tables up to date with {DATA.relative_to(ROOT)}")
            return 0
        PAGE.write_text(new)
        print(f"rendered {PAGE.relative_to(ROOT)}")
        return 0
    d = measure(criterion=not args.no_criterion)
    DATA.write_text(json.dumps(d, indent=1, sort_keys=True) + "\n")
    new = rendered(page, d)
    PAGE.write_text(new)
    for name, fn in BLOCKS.items():
        print(fn(d))
    print(f"wrote {DATA.relative_to(ROOT)} and {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
