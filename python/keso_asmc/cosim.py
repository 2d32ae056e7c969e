"""The co-simulation master: KesoAsmc.fmu + a plant FMU + TrapezoidReference.fmu, h = Ts, in the
coupling order of docs/src/coupling.md (`sequential`, the one loop of the main job and of the
quickstart; the tuner's engines, ecos and libcosim, and its fmpy fallback step all FMUs first
and then pass the connections: keso_asmc.tuner.engines).

At each communication point t_k = k h:

1. read the reference (x_ref, dx_ref, ddx_ref, dddx_ref) and the plant outputs (y, x, v, a,
   pressures) at t_k;
2. set the controller inputs: the reference with its supplied derivatives, y, and for a
   known-state run the plant's true x, v, a as x1_true, x2_true, x3_true;
3. doStep the controller (t_k, h) and read u and its diagnostics (the sample at t_k);
   in an observer comparison (IV.B, `RunSpec.observers`) this controller is the DRIVING
   instance, and then every observe-only instance (observeOnly = true) gets y(t_k) and
   u_applied = the driver's u of the previous step (the command the plant received over
   [t_{k-1}, t_k); 0 at k = 0, where the plant's u starts), is stepped (t_k, h) and read;
4. set the plant's u (the driver's u of step 3), doStep the plant (t_k, h);
5. doStep the reference (t_k, h).

Each run instantiates every FMU once (an observer comparison: one controller instance per
observer plus the driver). Every signal is recorded at t_k; the tracking error is e = x - x_ref
with the plant's TRUE position (the controller's own `e` output is y - x_ref).
"""
from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np

from .fmus import FmuArchive, Instance, MissingFmu, Workdir

REFERENCE_OUTPUTS = ["x_ref", "dx_ref", "ddx_ref", "dddx_ref"]
PLANT_OUTPUTS = ["y", "x", "v", "a", "p_L", "p_A", "p_B", "F_rope"]
CONTROLLER_OUTPUTS = ["u", "x1_hat", "x2_hat", "x3_hat", "d_hat", "s_hat", "k_s", "k_s0"]
KNOWN_STATE_INPUTS = ["x1_true", "x2_true", "x3_true"]
OBSERVE_ONLY_INPUTS = ["y", "u_applied"]
# The coupling of docs/src/coupling.md as connections (from, to), with the reference derivatives
# and the known-state inputs (unused with the default parameters): the SSP's (xtask/src/ssp.rs),
# the tuner's default mapping and the tests' Jacobi reference.
CONNECTIONS = [
    ("reference.x_ref", "controller.x_ref"),
    ("reference.dx_ref", "controller.dx_ref"),
    ("reference.ddx_ref", "controller.ddx_ref"),
    ("reference.dddx_ref", "controller.dddx_ref"),
    ("plant.y", "controller.y"),
    ("plant.x", "controller.x1_true"),
    ("plant.v", "controller.x2_true"),
    ("plant.a", "controller.x3_true"),
    ("controller.u", "plant.u"),
]


@dataclass(frozen=True)
class RunSpec:
    """One co-simulation run."""

    key: str  # identifier, e.g. "B.noisy.K1"
    label: str  # for tables and plots, e.g. "KESO (K1)"
    stop_time: float  # [s]
    controller: dict = field(default_factory=dict)  # KesoAsmc parameters by name
    known_state: bool = False  # the law uses the plant's true x, v, a
    noise: bool = False  # plant measurement noise (Section IV.B.2)
    plant: dict = field(default_factory=dict)  # further EhaPlant parameters
    # Observer comparison (IV.B): (key, observer parameters) pairs. The spec's own controller
    # parameters (and known_state) define the DRIVING instance, whose u goes to the plant; each
    # observer runs in its own observe-only instance (observeOnly = true, no law) fed the same y
    # and u_applied = the driver's previous u, so every observer sees the same y and u, as in the
    # paper. Each observer's output u must repeat its u_applied (checked sample for sample).
    observers: tuple = ()


def _controller_parameters(spec: RunSpec) -> dict:
    # The reference FMU supplies exact derivatives: use them (referenceSource = Supplied).
    params = {"referenceSource": "Supplied"}
    if spec.known_state:
        params["useKnownState"] = True
    params.update(spec.controller)
    return params


class Archives:
    """The three FMUs, extracted once into a temporary directory."""

    def __init__(self, workdir: str):
        self.controller = FmuArchive.open("controller", workdir)
        self.plant = FmuArchive.open("plant", workdir)
        self.reference = FmuArchive.open("reference", workdir)
        self.plant.require(["u"] + PLANT_OUTPUTS[:4] + ["noiseEnabled"], "the plant coupling")
        self.reference.require(REFERENCE_OUTPUTS, "the reference coupling")
        self.controller.require(
            ["x_ref", "dx_ref", "ddx_ref", "dddx_ref", "y"] + CONTROLLER_OUTPUTS, "the controller coupling"
        )

    def check(self, spec: RunSpec):
        if spec.known_state:
            self.controller.require(KNOWN_STATE_INPUTS + ["useKnownState"], f"the known-state run `{spec.label}`")
        if spec.observers:
            self.controller.require(OBSERVE_ONLY_INPUTS + ["observeOnly"], f"the observer comparison `{spec.label}`")


@dataclass
class Record:
    """The samples of `sequential` at t_k, k = 0..n-1 (rows), one column per name."""

    reference: np.ndarray  # ref_outputs
    plant: np.ndarray  # plant_outputs
    controller: np.ndarray  # CONTROLLER_OUTPUTS of the driving controller
    observers: np.ndarray  # (observer, k, CONTROLLER_OUTPUTS)
    u_applied: np.ndarray  # the u each observer was given at t_k (the driver's previous u)


def sequential(ref: Instance, ctl: Instance, plant: Instance, n: int, h: float, *, ref_outputs, plant_outputs,
               controller_inputs, u_input: str = "u", u_gain: float = 1.0, observers=()) -> Record:
    """n steps of h from t_0 = 0 in the coupling order (module docstring), the instances started.

    controller_inputs: (controller input, "reference" or "plant", output name, gain) in the order
    they are set, e.g. ("y", "plant", "y", 1.0): input = gain * output at t_k. The plant gets
    u_gain * u on `u_input`. observers: observe-only controller instances, each given
    (the controller's `y` input, the driver's previous u) on (y, u_applied) and stepped after
    the driver."""
    read_ref = ref.float_reader(ref_outputs)
    read_plant = plant.float_reader(plant_outputs)
    write_ctl, step_ctl, read_ctl = (ctl.float_writer([c[0] for c in controller_inputs]), ctl.stepper(),
                                     ctl.float_reader(CONTROLLER_OUTPUTS))
    sources = [(0 if source == "reference" else 1,
                (ref_outputs if source == "reference" else plant_outputs).index(name), gain)
               for _input, source, name, gain in controller_inputs]
    i_y = [c[0] for c in controller_inputs].index("y") if observers else None
    loop = [(w.float_writer(OBSERVE_ONLY_INPUTS), w.stepper(), w.float_reader(CONTROLLER_OUTPUTS))
            for w in observers]
    write_u = plant.float_writer([u_input])
    step_plant, step_ref = plant.stepper(), ref.stepper()

    rec = Record(np.empty((n, len(ref_outputs))), np.empty((n, len(plant_outputs))),
                 np.empty((n, len(CONTROLLER_OUTPUTS))), np.empty((len(observers), n, len(CONTROLLER_OUTPUTS))),
                 np.empty(n))
    u_prev = 0.0  # the plant's u over [t_{k-1}, t_k); it starts at 0
    for k in range(n):
        t = k * h
        signals = (read_ref(), read_plant())
        rec.reference[k] = signals[0]
        rec.plant[k] = signals[1]
        values = [signals[s][i] if g == 1.0 else g * signals[s][i] for s, i, g in sources]
        write_ctl(values)
        step_ctl(t, h)
        rec.controller[k] = read_ctl()
        rec.u_applied[k] = u_prev
        if loop:
            obs_in = (values[i_y], u_prev)
            for j, (write, step, read) in enumerate(loop):
                write(obs_in)
                step(t, h)
                rec.observers[j, k] = read()
        u_prev = rec.controller[k, 0]
        write_u((u_prev if u_gain == 1.0 else u_gain * u_prev,))
        step_plant(t, h)
        step_ref(t, h)
    return rec


def jacobi(instances: dict, connections, n: int, h: float, signals, inputs=None) -> dict:
    """The other coupling order, that of ecos and libcosim (docs/src/engines.md): every FMU
    steps from t_k, then every connection passes its value. `instances` {component: Instance}
    with their start values set, not yet initialized; connections [("comp.output", "comp.input")];
    inputs {"comp.input": values at t_k} set before each step (a table's zero-order hold).
    Initialization exchanges the connections once per FMU, as libcosim iterates. Returns
    {signal: samples at t_k, k = 0..n-1} for the dotted `signals`."""
    def reader(dotted):
        comp, _, name = dotted.partition(".")
        read = instances[comp].float_reader([name])
        return lambda: read()[0]

    def writer(dotted):
        comp, _, name = dotted.partition(".")
        write = instances[comp].float_writer([name])
        return lambda x: write((x,))

    conns = [(reader(a), writer(b)) for a, b in connections]
    record = [reader(s) for s in signals]
    feed = [(writer(dotted), values) for dotted, values in (inputs or {}).items()]
    steps = [inst.stepper() for inst in instances.values()]

    def exchange():
        values = [get() for get, _ in conns]
        for (_, put), x in zip(conns, values):
            put(x)

    for inst in instances.values():
        inst.enter_initialization(0.0)
    for _ in instances:
        exchange()
    for put, values in feed:
        put(float(values[0]))
    for inst in instances.values():
        inst.slave.exitInitializationMode()
    out = np.empty((n, len(signals)))
    for k in range(n):
        for put, values in feed:
            put(float(values[k]))
        out[k] = [get() for get in record]
        for step in steps:
            step(k * h, h)
        exchange()
    return {s: out[:, i] for i, s in enumerate(signals)}


def simulate(spec: RunSpec, archives: Archives) -> dict:
    """Runs one spec; returns {key: recorded signals as numpy arrays ("t" = t_k)}: one entry,
    or one per observer of spec.observers, sharing the plant and reference signals, the driver's
    u as `u`, the driver's own outputs as `driver_<name>` and the observers' input `u_applied`
    (each observer's own u output, which repeats it, is `u_repeated`)."""
    archives.check(spec)
    members = list(spec.observers)
    driver = Instance(archives.controller, "controller")
    watchers = [Instance(archives.controller, f"observer-{i}") for i in range(len(members))]
    plant = Instance(archives.plant, "plant")
    ref = Instance(archives.reference, "reference")
    try:
        law = _controller_parameters(spec)
        driver.set_parameters(law)
        for watcher, (_key, obs) in zip(watchers, members):
            # The law's parameters too (Ts, the model), then observe-only and the observer's own.
            watcher.set_parameters({**law, "observeOnly": True, **obs})
        plant.set_parameters({"noiseEnabled": spec.noise, **spec.plant})
        for inst in (driver, *watchers, plant, ref):
            inst.start(0.0)
        h = driver.get(["Ts"])[0]
        for watcher, (key, _obs) in zip(watchers, members):
            if watcher.get(["Ts"])[0] != h:
                raise RuntimeError(f"{spec.label}: observer {key} samples at a different Ts than the driver")
        n = int(round(spec.stop_time / h))

        plant_names = [x for x in PLANT_OUTPUTS if x in plant.vars]
        inputs = [(name, "reference", name, 1.0) for name in REFERENCE_OUTPUTS] + [("y", "plant", "y", 1.0)]
        if spec.known_state:
            inputs += [(true, "plant", name, 1.0) for true, name in zip(KNOWN_STATE_INPUTS, ("x", "v", "a"))]
        rec = sequential(ref, driver, plant, n, h, ref_outputs=REFERENCE_OUTPUTS, plant_outputs=plant_names,
                         controller_inputs=inputs, observers=watchers)
        rec_ref, rec_plant, rec_driver, rec_obs, u_applied = (rec.reference, rec.plant, rec.controller,
                                                              rec.observers, rec.u_applied)

        for j, (key, _obs) in enumerate(members):
            if not np.array_equal(rec_obs[j, :, 0], u_applied):
                raise RuntimeError(f"{spec.label}: observer {key}'s u does not repeat the u_applied it was "
                                   "given, so it is not observing the driven plant's input")
        shared = {"t": np.arange(n) * h, "Ts": h, "lambda": driver.get(["lambdaInUse"])[0]}  # lambda = 0: from the model
        for i, name in enumerate(REFERENCE_OUTPUTS):
            shared[name] = rec_ref[:, i]
        for i, name in enumerate(plant_names):
            shared[name] = rec_plant[:, i]
        shared["e"] = shared["x"] - shared["x_ref"]  # true tracking error
        if not members:
            for i, name in enumerate(CONTROLLER_OUTPUTS):
                shared[name] = rec_driver[:, i]
            return {spec.key: shared}
        for i, name in enumerate(CONTROLLER_OUTPUTS):
            shared[f"driver_{name}"] = rec_driver[:, i]
        shared["u_applied"] = u_applied
        out = {}
        for j, (key, _obs) in enumerate(members):
            res = dict(shared)
            for i, name in enumerate(CONTROLLER_OUTPUTS):
                res[name] = rec_obs[j, :, i]
            res["u_repeated"] = res["u"]  # the observer's own u output (= u_applied, checked)
            res["u"] = rec_driver[:, 0]  # the command the plant received (the driver's)
            out[key] = res
        return out
    finally:
        for inst in (ref, plant, *watchers, driver):
            inst.free()


# ------------------------------------------------------------------------------------------
# Running many specs, two at a time on this 2-core machine, with a progress line per run
# ------------------------------------------------------------------------------------------

_archives = None


def _worker_init(workdir):
    global _archives
    _archives = Archives(workdir)


def _worker_run(spec: RunSpec):
    t0 = time.perf_counter()
    result = simulate(spec, _archives)
    return spec.key, result, time.perf_counter() - t0


def run_all(specs, jobs: int | None = None, progress=print) -> dict:
    """Runs every spec (in `jobs` worker processes); returns {key: signals}."""
    specs = list(specs)
    jobs = jobs or min(len(specs), os.cpu_count() or 1, 2)
    results = {}
    t_start = time.perf_counter()
    with Workdir() as workdir:
        # Open the archives here first so that a missing FMU fails with its message at once.
        Archives(workdir)
        if jobs <= 1:
            _worker_init(workdir)
            for spec in specs:
                key, res, dt = _worker_run(spec)
                results.update(res)
                progress(f"  {spec.label:<34} {spec.stop_time:5.1f} s simulated in {dt:5.2f} s (elapsed {time.perf_counter() - t_start:5.1f} s)")
        else:
            labels = {s.key: s for s in specs}
            with ProcessPoolExecutor(jobs, initializer=_worker_init, initargs=(workdir,)) as pool:
                futures = [pool.submit(_worker_run, s) for s in specs]
                for fut in as_completed(futures):
                    key, res, dt = fut.result()
                    results.update(res)
                    s = labels[key]
                    progress(
                        f"  {s.label:<34} {s.stop_time:5.1f} s simulated in {dt:5.2f} s "
                        f"(elapsed {time.perf_counter() - t_start:5.1f} s)"
                    )
    return results


__all__ = ["RunSpec", "simulate", "run_all", "MissingFmu", "Archives"]
