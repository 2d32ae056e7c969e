"""One co-simulation of the loop in a native engine (ecos via ecospy, libcosim via libcosimpy),
or in fmpy as the fallback. All three step the FMUs together and then pass the connections
(Jacobi), as fmu-tests/test_engines.py shows bit for bit; the native engines run the whole
stop time in one call (ecos: `step_until` with its CSV writer recording; libcosim: `step(n)`
with a buffered time-series observer), not a Python loop over the steps.

`run()` returns {dotted signal name: numpy array of the samples at t_k = k h, k = 0..n-1}.
"""
from __future__ import annotations

import csv
import importlib.util
import os
import pathlib
import stat
import tempfile

import numpy as np

from ..fmus import FMI2_TYPES, FMI3_TYPES
from .loop import Loop, LoopError, coerce

ENGINES = ("auto", "ecos", "libcosim", "fmpy", "sequential")


def choose_engine(loop: Loop, engine: str, reference_csv: bool) -> str:
    """auto: ecos for FMI 3.0, for a mixed loop and for an SSP; libcosim for FMI 2.0 FMUs given
    as files; fmpy (a Python master) for a CSV reference, which neither native engine feeds:
    ecospy 0.7.2's scenario actions do not reach the FMU inputs, libcosimpy has no table input."""
    if engine not in ENGINES:
        raise LoopError(f"unknown engine {engine!r} (one of {', '.join(ENGINES)})")
    if engine != "auto":
        if engine == "sequential":
            missing = [c for c in ("controller", "plant", "reference") if c not in loop.models]
            if missing or reference_csv:
                raise LoopError("the sequential engine runs the loop of components controller, plant and reference "
                                f"(missing: {', '.join(missing) or 'none'}; a CSV reference runs in fmpy)")
            return engine
        if engine == "libcosim" and (loop.fmi_version != 2):
            raise LoopError("libcosim runs FMI 2.0 FMUs only; use --engine ecos for FMI 3.0")
        if engine != "fmpy" and reference_csv:
            raise LoopError("a CSV reference runs in fmpy only (--engine fmpy or auto)")
        return engine
    if reference_csv:
        return "fmpy"
    if loop.ssp is not None or loop.fmi_version != 2:
        return "ecos"
    return "libcosim"


def read_reference_csv(path: str) -> dict:
    """A reference table: a header `time,<input>,...` (each <input> a dotted controller input,
    e.g. controller.x_ref, or a bare controller input name), one row per sample."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise LoopError(f"reference CSV {path}: {e.strerror}") from None
    if len(rows) < 2 or rows[0][0].strip() != "time":
        raise LoopError(f"reference CSV {path}: needs a header starting with `time` and at least one row")
    header = [h.strip() for h in rows[0]]
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=float)
    except ValueError as e:
        raise LoopError(f"reference CSV {path}: {e}") from None
    return {h: data[:, i] for i, h in enumerate(header)}


def _reference_values(reference, controller, n, h):
    """{dotted input: values at t_k} by zero-order hold of the table (the last row before t_k)."""
    t = np.arange(n) * h
    idx = np.clip(np.searchsorted(reference["time"], t + 1e-12, side="right") - 1, 0, None)
    out = {}
    for name, col in reference.items():
        if name == "time":
            continue
        dotted = name if "." in name else f"{controller}.{name}"
        out[dotted] = col[idx]
    return out


def _ecos():
    spec = importlib.util.find_spec("ecospy")
    if spec is None:
        raise LoopError("ecospy is not installed (python/requirements.txt)")
    binaries = pathlib.Path(spec.origin).parent / "binaries"
    for exe in ("ecos", "proxyfmu"):
        p = binaries / exe
        if p.exists() and not os.access(p, os.X_OK):
            try:
                p.chmod(p.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
            except OSError:
                pass
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure
    from ecospy.lib import EcosLib

    EcosLib.set_log_level("err")
    return EcosSimulation, EcosSimulationStructure


class _QuietStdout:
    """ecos prints its loading messages from C to file descriptor 1: they go to /dev/null, so
    the tuner's own output (JSON, tables) stays clean."""

    def __enter__(self):
        import sys

        try:
            sys.stdout.flush()
            self.saved = os.dup(1)
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, 1)
            os.close(null)
        except OSError:
            self.saved = None
        return self

    def __exit__(self, *exc):
        if self.saved is not None:
            os.dup2(self.saved, 1)
            os.close(self.saved)


def integer_override(m, var):
    """An FMI 2.0 Enumeration parameter's Integer override `<name>Integer` (an Integer
    parameter of its own: 0 = follow the Enumeration, an item value = use that item), or
    None. libcosim and ecos drop FMI 2.0 Enumeration variables from the model, so they set
    an Enumeration's item through its override; the project's FMI 2.0 FMUs declare one per
    Enumeration parameter. fmpy sets it too where there is one: the SSP's parameter set
    holds the override, which is in effect whatever the Enumeration says."""
    if m.fmi_version != 2:
        return None
    v = m.variables.get(f"{var.name}Integer")
    return v if v is not None and v.type == "Integer" and v.causality == "parameter" else None


def _start_items(loop: Loop, starts: dict, engine: str):
    for comp, values in starts.items():
        for name, value in values.items():
            m, var = loop.variable(f"{comp}.{name}", "start value")
            value = coerce(var, value)
            if var.type == "Enumeration" and engine in ("ecos", "libcosim"):
                override = integer_override(m, var)
                if override is None:
                    raise LoopError(f"{comp}.{name} is an Enumeration without an FMI 2.0 Integer override "
                                    f"`{name}Integer`, which {engine} cannot set; use --engine fmpy or leave "
                                    "it at the loop's value")
                var = override
            yield comp, m, var, value


def run_ecos(loop: Loop, paths: dict, starts: dict, stop_time: float, signals: list, reference=None):
    if reference is not None:
        raise LoopError("a CSV reference runs in fmpy (ecospy 0.7.2's scenario actions do not reach the FMU inputs)")
    EcosSimulation, EcosSimulationStructure = _ecos()
    n = int(round(stop_time / loop.step_size))
    ss = None
    with _QuietStdout():
        if paths["__ssp__"] is not None:
            sim = EcosSimulation(ssp_path=paths["__ssp__"], step_size=loop.step_size)
        else:
            ss = EcosSimulationStructure()
            for comp in loop.models:
                ss.add_model(comp, paths[comp])
            for a, b in loop.connections:
                ss.make_real_connection(a.replace(".", "::", 1), b.replace(".", "::", 1))
            sim = EcosSimulation(structure=ss, step_size=loop.step_size)
    if paths["__ssp__"] is not None:
        # ecos applies an SSP's parameter values only when given a parameter set's name at
        # init (and then that name's sets only): the SSD's values are set like start values.
        starts = {c: {**loop.ssp_parameters.get(c, {}), **starts.get(c, {})}
                  for c in {*loop.ssp_parameters, *starts}}
    try:
        for comp, _m, var, value in _start_items(loop, starts, "ecos"):
            ident = f"{comp}::{var.name}"
            {"Real": sim.set_real, "Boolean": sim.set_bool, "Integer": sim.set_integer,
             "String": sim.set_string}[var.type](ident, value)
        fd, out = tempfile.mkstemp(suffix=".csv", prefix="ecos-")
        os.close(fd)
        try:
            idents = [s.replace(".", "::", 1) for s in signals]
            for s in signals:
                loop.variable(s, "recorded signal")
            sim.add_csv_writer(out, identifiers=idents)
            with _QuietStdout():
                ok = sim.init()
            if not ok:
                raise RuntimeError("ecos: initialization failed")
            sim.step(n)
            got = sim.get_time()
            if abs(got - n * loop.step_size) > 0.5 * loop.step_size:
                raise RuntimeError(f"ecos stopped at t = {got} s of {stop_time} s")
            sim.terminate()
            table = _read_ecos_csv(out, n)
        finally:
            os.unlink(out)
    finally:
        sim.free()
        if ss is not None:
            ss.free()
    return {s: table[s.replace(".", "::", 1)] for s in signals}


def _read_ecos_csv(path, n):
    with open(path) as f:
        header = [h.strip() for h in f.readline().split(",")]
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    names = [h.split("[")[0] for h in header]
    if data.shape[0] < n:
        raise RuntimeError(f"ecos recorded {data.shape[0]} samples of {n}")
    return {name: data[:n, i] for i, name in enumerate(names)}


def run_libcosim(loop: Loop, paths: dict, starts: dict, stop_time: float, signals: list, reference=None):
    if reference is not None:
        raise LoopError("a CSV reference runs in fmpy only")
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    n = int(round(stop_time / loop.step_size))
    ns = int(round(loop.step_size * 1e9))
    if paths["__ssp__"] is not None:
        ex = CosimExecution.from_ssp_file(paths["__ssp__"], step_size=ns)
    else:
        ex = CosimExecution.from_step_size(step_size=ns)
        for comp in loop.models:
            ex.add_local_slave(CosimLocalSlave(fmu_path=paths[comp], instance_name=comp))
    idx = {c: ex.slave_index_from_instance_name(c) for c in loop.models}
    if paths["__ssp__"] is None:
        for a, b in loop.connections:
            (ma, va), (mb, vb) = loop.variable(a), loop.variable(b)
            if ex.connect_real_variables(idx[ma.name], va.vr, idx[mb.name], vb.vr) != 0:
                raise LoopError(f"libcosim refuses the connection {a} -> {b}")
    for comp, _m, var, value in _start_items(loop, starts, "libcosim"):
        setter = {"Real": ex.real_initial_value, "Boolean": ex.boolean_initial_value,
                  "Integer": ex.integer_initial_value, "String": ex.string_initial_value}[var.type]
        if not setter(idx[comp], var.vr, value):
            raise LoopError(f"libcosim refuses the start value {comp}.{var.name} = {value!r}")
    obs = CosimObserver.create_time_series(buffer_size=n + 8)
    ex.add_observer(obs)
    watched = []
    for s in signals:
        m, var = loop.variable(s, "recorded signal")
        if var.type != "Real":
            raise LoopError(f"libcosim records Real signals only, not {s} ({var.type})")
        obs.start_time_series(idx[m.name], var.vr, CosimVariableType.REAL)
        watched.append((s, idx[m.name], var.vr))
    if not ex.step(n):
        raise RuntimeError("libcosim: a step failed")
    out = {}
    for s, i, vr in watched:
        _t, steps, values = obs.time_series_real_samples(i, vr, 0, n + 1)
        if len(values) < n:
            raise RuntimeError(f"libcosim recorded {len(values)} samples of {n} for {s}")
        out[s] = np.asarray(values[:n], dtype=float)
    return out


#: The key of run()'s result under which the fmpy engine returns the FMUs' warnings of a loop of
#: FMI 3.0 FMUs (the log messages of status Warning or worse, "component: message"); ecos and
#: libcosim give no access to the FMUs' log, so their results lack it (and an FMI 2.0 loop's is None).
WARNINGS = "__warnings__"


def run_fmpy(loop: Loop, paths: dict, starts: dict, stop_time: float, signals: list, reference=None):
    """The fallback: keso_asmc.cosim.jacobi in fmpy (Jacobi like the engines, float time t_k = k h);
    FMI 3.0 FMUs log, and their warnings come back under WARNINGS."""
    from ..cosim import jacobi
    from ..fmus import FmuArchive, Instance, Workdir

    n = int(round(stop_time / loop.step_size))
    h = loop.step_size
    ssp_values = loop.ssp_parameters if paths["__ssp__"] is not None else {}
    instances = {}
    warnings = []

    def logger(comp):
        def log(_env, status, _category, message):
            if status >= 1:  # fmi3Warning and worse
                warnings.append(f"{comp}: {message.decode(errors='replace') if message else ''}")
        return log

    with Workdir() as tmp:
        try:
            for comp, m in loop.models.items():
                archive = FmuArchive.load(paths[comp], tmp, comp)
                inst = Instance(archive, comp, log=logger(comp) if archive.fmi_version == 3 else None)
                instances[comp] = inst
                values = {**ssp_values.get(comp, {}), **starts.get(comp, {})}
                for name, value in values.items():
                    var = m.require(name, "start value")
                    value = coerce(var, value)
                    if var.type == "Enumeration":
                        # as in ecos and libcosim: the SSP's parameter set sets the override,
                        # which would otherwise win over a start value given for the Enumeration
                        var = integer_override(m, var) or var
                    _set(inst.slave, m.fmi_version, var, value)
            inputs = None
            if reference is not None:
                controller = "controller" if "controller" in loop.models else list(loop.models)[0]
                inputs = _reference_values(reference, controller, n, h)
            rec = jacobi(instances, loop.connections, n, h, signals, inputs)
            # fmpy takes a log callback of FMI 3.0 FMUs only: an FMI 2.0 FMU's warnings are not counted
            rec[WARNINGS] = warnings if all(m.fmi_version == 3 for m in loop.models.values()) else None
            return rec
        finally:
            for inst in instances.values():
                try:
                    inst.free()
                except Exception:
                    pass


def _set(f, version, var, value):
    """The setter of the variable's declared type (keso_asmc.fmus: an FMI 3.0 Int32 with
    fmi3SetInt32, not fmi3SetInt64)."""
    types = FMI3_TYPES if version == 3 else FMI2_TYPES
    getattr(f, f"set{types[var.declared or var.type][1]}")([var.vr], [value])


def run_sequential(loop: Loop, paths: dict, starts: dict, stop_time: float, signals: list, reference=None):
    """The main job's coupling order (keso_asmc.cosim.sequential, docs/src/coupling.md): the
    controller steps on the samples at t_k and its u reaches the plant in the same step, as in a
    sampled controller and in the plain-Rust loops of eha-plant; Jacobi (ecos, libcosim, fmpy)
    gives the plant the previous step's u. Start values by the variable's declared type, an
    Enumeration by item name or value. The components are controller, plant and reference; every
    connection into the controller is from one of the other two, and controller.u feeds the plant."""
    from ..cosim import CONTROLLER_OUTPUTS, sequential
    from ..fmus import FmuArchive, Instance, Workdir

    n = int(round(stop_time / loop.step_size))
    h = loop.step_size
    ssp_values = loop.ssp_parameters if paths["__ssp__"] is not None else {}
    into = [(a.partition(".")[0], a.partition(".")[2], b.partition(".")[2]) for a, b in loop.connections
            if b.startswith("controller.")]
    u_to = [b.partition(".")[2] for a, b in loop.connections if a == "controller.u" and b.startswith("plant.")]
    if not u_to or any(src not in ("reference", "plant") for src, _o, _i in into):
        raise LoopError("sequential: controller.u must feed the plant and the controller's inputs come from the "
                        "plant or the reference")
    wanted = {"reference": [], "plant": []}
    for src, out, _inp in into:
        wanted[src].append(out)
    for s in signals:
        comp, _, name = s.partition(".")
        if comp in wanted:
            wanted[comp].append(name)
        elif comp != "controller" or name not in CONTROLLER_OUTPUTS:
            raise LoopError(f"sequential: cannot record {s} (controller outputs: {', '.join(CONTROLLER_OUTPUTS)})")
    wanted = {c: list(dict.fromkeys(v)) for c, v in wanted.items()}
    if not wanted["reference"]:
        wanted["reference"] = ["x_ref"]
    instances = {}
    with Workdir() as tmp:
        try:
            for comp in ("controller", "plant", "reference"):
                inst = Instance(FmuArchive.load(paths[comp], tmp, comp), comp)
                instances[comp] = inst
                inst.set_parameters({**ssp_values.get(comp, {}), **starts.get(comp, {})})
            for inst in instances.values():
                inst.start(0.0)
            inputs = [(inp, src, out, 1.0) for src, out, inp in into]
            rec = sequential(instances["reference"], instances["controller"], instances["plant"], n, h,
                             ref_outputs=wanted["reference"], plant_outputs=wanted["plant"],
                             controller_inputs=inputs, u_input=u_to[0])
        finally:
            for inst in instances.values():
                try:
                    inst.free()
                except Exception:
                    pass
    out = {}
    for s in signals:
        comp, _, name = s.partition(".")
        table, names = {"reference": (rec.reference, wanted["reference"]), "plant": (rec.plant, wanted["plant"]),
                        "controller": (rec.controller, CONTROLLER_OUTPUTS)}[comp]
        out[s] = np.asarray(table[:, names.index(name)], dtype=float)
    return out


RUNNERS = {"ecos": run_ecos, "libcosim": run_libcosim, "fmpy": run_fmpy, "sequential": run_sequential}


def run(loop: Loop, engine: str, starts: dict, stop_time: float, signals: list, reference=None):
    """One co-simulation; `engine` already chosen (choose_engine)."""
    paths = loop.materialize()
    return RUNNERS[engine](loop, paths, starts, stop_time, signals, reference)
