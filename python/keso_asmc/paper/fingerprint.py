"""Bit-exact fingerprints of everything the FMUs compute, kept in python/keso_asmc/paper/golden/fingerprints.json.

Moving code between crates must not change a single output bit. This module runs

- every co-simulation run of Section IV as first recorded (`run_all(specs_for("golden"))`: IV.B-IV.D,
  not the later start-up and scenario runs):
  every result key, every recorded signal ("eha_experiments/<key>/<signal>", named as recorded
  before the main job moved into keso_asmc.paper);
- the runs the FMU tests compare against, through the tests' own helpers where they have one (keso_asmc.testing:
  test_fmi2.closed_loop / drive, test_kesoasmc.drive / run_pattern / NominalPlant,
  test_plant_fmus.drive, test_engines.jacobi), and the few runs the tests write inline
  (their input tables are repeated here, marked by the test they come from);
- the C smoke harness fmu-tests/smoke/fmu_loop.c, compiled with gcc as test_platforms.py does and
  run natively on the extracted FMUs of FMI 3.0 and of FMI 2.0 (its stdout prints every
  double as its bit pattern; the fingerprint is the sha256 of those bytes, n = lines);

and records for each signal {"n": number of samples, "sha256": sha256 of the samples as
little-endian float64 bytes} (a scalar counts as one sample; booleans as 0.0 / 1.0).

    python -m keso_asmc.paper fingerprint --check   # compare with the JSON, exit 1 on a mismatch
    python -m keso_asmc.paper fingerprint --write   # (re)write the JSON

The FMUs: $KESO_ASMC_DIST (default dist/) for all of them; the per-FMU variables of fmus.py
and conftest.py ($KESO_ASMC_FMU, $EHA_PLANT_FMU, $TRAPEZOID_REFERENCE_FMU), when set, still
override the FMI 3.0 files, as in the other tests. Deterministic: the plant's noise is seeded.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from ..fmus import FMU_FILES, ROOT, MissingFmu

GOLDEN = pathlib.Path(__file__).resolve().parent / "golden" / "fingerprints.json"
MODELS = ("TrapezoidReference", "KesoAsmc", "EhaPlant")
ROLES = {"KesoAsmc": "controller", "EhaPlant": "plant", "TrapezoidReference": "reference"}


# ------------------------------------------------------------------------------------------
# Where the FMUs are
# ------------------------------------------------------------------------------------------


def dist_dir() -> pathlib.Path:
    """$KESO_ASMC_DIST (as test_fmi2.py and test_engines.py), default dist/."""
    return pathlib.Path(os.environ.get("KESO_ASMC_DIST", ROOT / "dist"))


@contextlib.contextmanager
def pointed_at_dist():
    """While running: the per-FMU variables of fmus.py / conftest.py default to
    $KESO_ASMC_DIST/<name>.fmu, so that KESO_ASMC_DIST alone moves every run (the worker
    processes of run_all inherit it); restored afterwards."""
    saved = {env: os.environ.get(env) for _name, env in FMU_FILES.values()}
    try:
        for name, env in FMU_FILES.values():
            os.environ.setdefault(env, str(dist_dir() / name))
        yield
    finally:
        for env, value in saved.items():
            if value is None:
                os.environ.pop(env, None)
            else:
                os.environ[env] = value


def fmu_files() -> list[pathlib.Path]:
    """Every FMU the fingerprints need (FMI 3.0 and 2.0 of the three models)."""
    with pointed_at_dist():
        fmi3 = [pathlib.Path(os.environ[FMU_FILES[ROLES[m]][1]]) for m in MODELS]
        fmi3 += [dist_dir() / f"{m}.fmu" for m in MODELS]  # test_fmi2.py's and test_engines.py's
    fmi2 = [dist_dir() / f"{m}-fmi2.fmu" for m in MODELS]
    return list(dict.fromkeys(fmi3 + fmi2))


def missing_fmus() -> list[pathlib.Path]:
    return [p for p in fmu_files() if not p.exists()]


# ------------------------------------------------------------------------------------------
# Fingerprints
# ------------------------------------------------------------------------------------------


def digest(values) -> dict:
    arr = np.ascontiguousarray(values, dtype="<f8")
    return {"n": int(arr.size), "sha256": hashlib.sha256(arr.tobytes()).hexdigest()}


def add_columns(out: dict, prefix: str, rows, names):
    """rows: (n, len(names)) samples; one entry per column."""
    rows = np.asarray(rows, dtype=np.float64)
    assert rows.ndim == 2 and rows.shape[1] == len(names), (prefix, rows.shape)
    for i, name in enumerate(names):
        out[f"{prefix}/{name}"] = digest(rows[:, i])


def add_record(out: dict, prefix: str, rec):
    """A structured array (simulate_fmu's result): one entry per field."""
    for name in rec.dtype.names:
        out[f"{prefix}/{name}"] = digest(rec[name])


# ------------------------------------------------------------------------------------------
# The runs
# ------------------------------------------------------------------------------------------


def experiment_runs(out, jobs=None, progress=print):
    """Every run of `python -m keso_asmc.paper all`: each result key, each signal."""
    from ..cosim import run_all
    from .experiments import specs_for

    results = run_all(specs_for("golden"), jobs=jobs, progress=progress)
    for key, res in results.items():
        for signal, values in res.items():
            out[f"eha_experiments/{key}/{signal}"] = digest(values)


class _Slaves:
    """Instantiated fmpy slaves, freed on close (what the tests' fixtures do)."""

    def __init__(self, tmp: pathlib.Path):
        self.tmp = tmp
        self.made = []
        self._both = {}
        self._packaged = {}

    def both(self, name):  # test_fmi2.py's `both` fixture
        if name not in self._both:
            from ..testing import fmi2 as t2
            d = self.tmp / f"both-{name}"
            d.mkdir()
            self._both[name] = t2.Both(name, d)
        return self._both[name]

    def slave(self, name, version=2, instance="i"):  # test_fmi2.py's `slave` fixture
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        b = self.both(name)
        if version == 2:
            f = FMU2Slave(guid=b.md2.guid, unzipDirectory=b.dir2, modelIdentifier=name, instanceName=instance)
        else:
            f = FMU3Slave(guid=b.md3.guid, unzipDirectory=b.dir3, modelIdentifier=name, instanceName=instance)
        f.instantiate()
        self.made.append(f)
        return f

    def packaged(self, name):  # conftest.py's `packaged` fixture (the FMI 3.0 FMU, $<NAME>_FMU)
        if name not in self._packaged:
            from fmpy import extract

            from ..testing import archives as conftest
            path = conftest.fmu_archive(name)
            unzipdir = extract(str(path), unzipdir=str(self.tmp / f"packaged-{name}"))
            self._packaged[name] = conftest.Packaged(name, path, unzipdir)
        return self._packaged[name]

    def new(self, name, instance=None):  # conftest.py's `new_slave` / `new_instance`
        from fmpy.fmi3 import FMU3Slave

        p = self.packaged(name)
        f = FMU3Slave(guid=p.md.guid, unzipDirectory=p.unzipdir, modelIdentifier=p.md.coSimulation.modelIdentifier,
                      instanceName=instance or name.lower())
        f.instantiate()
        self.made.append(f)
        return f

    def close(self):
        while self.made:
            self.made.pop().freeInstance()


def _simulate_fmu(*args, **kw):
    """fmpy's simulate_fmu without its "missing input" warnings on stdout (the tests' inputs
    are partial on purpose)."""
    from fmpy import simulate_fmu

    with contextlib.redirect_stdout(io.StringIO()):
        return simulate_fmu(*args, **kw)


def fmi2_runs(out, s: _Slaves):
    """test_fmi2.py: the closed loop of both versions (test_plant_fmus.py's closed-loop test is
    the FMI 3.0 one: same coupling and defaults, a subset of these signals), simulate_fmu of the
    controller with its input table, and the synthetic drive of the FMU-state tests."""
    from ..testing import fmi2 as t2
    names = ["x_ref", "y", "u", "x1_hat", "d_hat", "k_s", "x", "p_L"]
    for version in (2, 3):
        add_columns(out, f"test_fmi2.closed_loop/fmi{version}", t2.closed_loop(s.slave, s.both, version), names)
        s.close()
    # test_simulate_fmu_gives_bitwise_the_samples_of_the_fmi3_fmu
    table = np.array([(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 0.01, 0.0), (0.5, 0.01, 0.004)],
                     dtype=[("time", float), ("x_ref", float), ("y", float)])
    kw = dict(stop_time=0.5, output_interval=1e-3, input=table,
              start_values={"controllerKind": 2, "lambda": 50.0, "R": 1e-8},
              output=["u", "x1_hat", "x2_hat", "d_hat", "k_s", "saturated"])
    add_record(out, "test_fmi2.simulate_fmu/fmi2", _simulate_fmu(str(s.both("KesoAsmc").path2), **kw))
    add_record(out, "test_fmi2.simulate_fmu/fmi3", _simulate_fmu(str(s.both("KesoAsmc").path3), **kw))
    # test_get_set_and_serialized_fmu_states_continue_identically: drive() from the start
    vr = s.both("KesoAsmc").vr
    f = s.slave("KesoAsmc", 2, "a")
    t2.start(f)
    add_columns(out, "test_fmi2.drive/fmi2", t2.drive(f, vr, 0, 300), ["u", "x1_hat", "x2_hat", "x3_hat", "d_hat", "k_s"])
    s.close()


def kesoasmc_runs(out, s: _Slaves):
    """test_kesoasmc.py: the nominal-plant closed loop, drive(), the step patterns, simulate_fmu."""
    from ..testing import kesoasmc as tk
    vr = s.packaged("KesoAsmc").vr
    # test_a_python_master_tracks_the_reference_on_the_nominal_plant
    f = s.new("KesoAsmc", "kesoasmc")
    tk.start(f)
    a1, a2, b = f.getFloat64([vr["a1"], vr["a2"], vr["b"]])
    plant = tk.NominalPlant(a1, a2, b, d=0.5)
    rows = []
    for k in range(2000):
        t = k * tk.TS
        y = plant.x[0]
        f.setFloat64([vr["x_ref"], vr["y"]], [tk.reference(t), y])
        f.doStep(t, tk.TS)
        u, d_hat = f.getFloat64([vr["u"], vr["d_hat"]])
        plant.advance(u, tk.TS)
        rows.append((y, u, d_hat))
    add_columns(out, "test_kesoasmc.nominal_plant", rows, ["y", "u", "d_hat"])
    s.close()
    # test_reset_gives_an_identical_rerun and the state tests: drive() from the start
    f = s.new("KesoAsmc", "kesoasmc")
    tk.start(f)
    add_columns(out, "test_kesoasmc.drive", tk.drive(f, vr, 0, 300), tk.OUTPUTS + ["saturated", "fault"])
    s.close()
    # test_step_sizes_below_at_and_above_ts_give_the_same_samples_as_fixed_steps
    for kind in ("Ts", "Ts/3", "10Ts", "jittered"):
        seen = tk.run_pattern(s.new("KesoAsmc", kind), vr, tk.pattern_points(kind))
        keys = sorted(seen)
        name = kind.replace("/", "_over_")  # no "/" inside a run's name
        add_columns(out, f"test_kesoasmc.run_pattern/{name}", [(k, *seen[k]) for k in keys], ["k"] + tk.OUTPUTS)
        s.close()
    # test_simulate_fmu_runs_with_an_input_table
    table = np.array(
        [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 0.01, 0.0), (0.5, 0.01, 0.0)],
        dtype=[("time", np.float64), ("x_ref", np.float64), ("y", np.float64)],
    )
    r = _simulate_fmu(s.packaged("KesoAsmc").path, stop_time=0.5, output_interval=tk.TS, input=table, output=["u", "e"])
    add_record(out, "test_kesoasmc.simulate_fmu", r)


def plant_runs(out, s: _Slaves):
    """test_plant_fmus.py: the plant's drive() with noise, simulate_fmu with its input table,
    the white noise alone, the reference over a cycle."""
    from ..testing import plant as tp
    vr = s.packaged("EhaPlant").vr
    # test_plant_serialized_state_restored_here_and_in_another_instance_continues_identically
    f = s.new("EhaPlant", "a")
    f.setBoolean([vr["noiseEnabled"]], [True])
    tp.start(f)
    add_columns(out, "test_plant_fmus.drive_noisy", tp.drive(f, vr, 0, 250), tp.PLANT_OUTPUTS)
    s.close()
    # test_simulate_fmu_runs_the_plant_with_an_input_table
    table = np.array(
        [(0.0, 10.0), (0.3, 10.0), (0.3, 0.0), (0.5, 0.0)],
        dtype=[("time", np.float64), ("u", np.float64)],
    )
    r = _simulate_fmu(s.packaged("EhaPlant").path, stop_time=0.5, output_interval=tp.TS, input=table,
                     output=["x", "v", "y", "omega", "p_L"])
    add_record(out, "test_plant_fmus.simulate_fmu", r)
    # test_noise_has_the_papers_per_sample_variance_at_one_sample_per_step
    f = s.new("EhaPlant")
    f.setBoolean([vr["noiseEnabled"]], [True])
    f.setFloat64([vr["noiseAmplitude1"], vr["noiseAmplitude2"]], [0.0, 0.0])
    tp.start(f)
    noise = []
    for k in range(4000):
        f.doStep(k * tp.TS, tp.TS)
        noise.append(f.getFloat64([vr["noise"]])[0])
    out["test_plant_fmus.noise/noise"] = digest(noise)
    s.close()
    # test_simulate_fmu_runs_the_reference_over_a_cycle
    add_record(out, "test_plant_fmus.reference_cycle",
               _simulate_fmu(s.packaged("TrapezoidReference").path, stop_time=5.0, output_interval=tp.TS))


def engine_runs(out, tmp: pathlib.Path):
    """test_engines.py: the Jacobi fmpy master the libcosim (FMI 2.0, nanosecond time) and the
    ecos (FMI 2.0 and 3.0, accumulated float time) runs are compared with bitwise."""
    from ..testing import engines as te
    runs = {
        "fmi2-libcosim-time": dict(version=2),
        "fmi2-ecos-time": dict(version=2, t_of=te.float_time, h_of=lambda k: 1e-3),
        "fmi3-ecos-time": dict(version=3, t_of=te.float_time, h_of=lambda k: 1e-3),
    }
    for name, kw in runs.items():
        d = tmp / f"jacobi-{name}"
        d.mkdir()
        add_columns(out, f"test_engines.jacobi/{name}", te.jacobi(d, **kw), te.SIGNALS)


def harness_runs(out, tmp: pathlib.Path):
    """fmu-tests/smoke/fmu_loop.c natively (gcc), FMI 3.0 and FMI 2.0, as test_platforms.py runs it."""
    from fmpy import extract, read_model_description

    from ..testing import platforms as tpl
    gcc = shutil.which(tpl.COMPILERS["x86_64-linux"])
    if gcc is None:
        raise RuntimeError("gcc not installed: needed for the smoke harness fmu-tests/smoke/fmu_loop.c")
    exe = tmp / "fmu_loop"
    subprocess.run([gcc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(tpl.HARNESS), "-ldl"],
                   check=True)
    for version, suffix in tpl.VERSIONS.items():
        args = [version, str(tpl.STEPS)]
        for model in tpl.MODELS:
            path = dist_dir() / f"{model}{suffix}.fmu"
            d = extract(str(path), unzipdir=str(tmp / f"harness-{model}{suffix}"))
            md = read_model_description(str(path))
            vr = {v.name: v.valueReference for v in md.modelVariables}
            args += [str(tpl.binary_in(d, model, "x86_64-linux", version)), md.guid]
            args += [str(vr[name]) for name in tpl.LOOP_VARIABLES[model]]
        r = subprocess.run([str(exe)] + args, capture_output=True, timeout=600)
        if r.returncode != 0:
            raise RuntimeError(f"fmu_loop {version}: exit {r.returncode}\n{r.stderr.decode()[-3000:]}")
        out[f"fmu_loop.c/{version}/stdout"] = {"n": r.stdout.count(b"\n"),
                                               "sha256": hashlib.sha256(r.stdout).hexdigest()}


def compute(jobs=None, progress=print) -> dict:
    """{name: {"n", "sha256"}} of every run above, from the FMUs of $KESO_ASMC_DIST (dist/)."""
    say = progress or (lambda line: None)
    missing = missing_fmus()
    if missing:
        raise MissingFmu(f"missing: {', '.join(map(str, missing))}: build the FMUs with "
                         "`cargo run --release -p xtask -- fmu` (or point $KESO_ASMC_DIST at them)")
    out = {}
    with pointed_at_dist(), tempfile.TemporaryDirectory(prefix="fingerprint-") as tmp:
        tmp = pathlib.Path(tmp)
        slaves = _Slaves(tmp)
        groups = [
            ("keso_asmc.paper all", lambda: experiment_runs(out, jobs, progress=lambda line: None)),
            ("test_fmi2.py", lambda: fmi2_runs(out, slaves)),
            ("test_kesoasmc.py", lambda: kesoasmc_runs(out, slaves)),
            ("test_plant_fmus.py", lambda: plant_runs(out, slaves)),
            ("test_engines.py", lambda: engine_runs(out, tmp)),
            ("fmu_loop.c", lambda: harness_runs(out, tmp)),
        ]
        try:
            for label, run in groups:
                t0 = time.perf_counter()
                before = len(out)
                run()
                say(f"  {label:<22} {len(out) - before:4d} signals in {time.perf_counter() - t0:5.1f} s")
        finally:
            slaves.close()
    return out


# ------------------------------------------------------------------------------------------
# The JSON
# ------------------------------------------------------------------------------------------


def dumps(entries: dict) -> str:
    return json.dumps(entries, indent=1, sort_keys=True) + "\n"


def load(path=GOLDEN) -> dict:
    with open(path) as f:
        return json.load(f)


def differences(golden: dict, got: dict) -> list[str]:
    """One line per entry that differs, is missing or is new."""
    lines = []
    for name in sorted(set(golden) | set(got)):
        g, c = golden.get(name), got.get(name)
        if g == c:
            continue
        if c is None:
            lines.append(f"{name}: recorded but not computed any more")
        elif g is None:
            lines.append(f"{name}: computed but not recorded (n = {c['n']})")
        else:
            lines.append(f"{name}: n {g['n']} -> {c['n']}, sha256 {g['sha256'][:16]}... -> {c['sha256'][:16]}...")
    return lines


def main(write=False, jobs=None) -> int:
    t0 = time.perf_counter()
    print(f"fingerprints of the FMUs in {dist_dir()}", flush=True)
    try:
        got = compute(jobs=jobs, progress=lambda line: print(line, flush=True))
    except MissingFmu as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{len(got)} signals fingerprinted in {time.perf_counter() - t0:.1f} s")
    if write:
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(dumps(got))
        print(f"wrote {GOLDEN}")
        return 0
    if not GOLDEN.exists():
        print(f"error: {GOLDEN} missing: record it with `python -m keso_asmc.paper fingerprint --write`",
              file=sys.stderr)
        return 2
    diff = differences(load(), got)
    for line in diff:
        print(f"MISMATCH {line}")
    if diff:
        print(f"{len(diff)} of {len(got)} fingerprints differ from {GOLDEN}", file=sys.stderr)
        return 1
    print(f"all {len(got)} fingerprints equal {GOLDEN}")
    return 0
