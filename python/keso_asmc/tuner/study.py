"""The study file (TOML): the loop, the signals, the parameters to tune with their ranges, the
fixed start values, the cost and its constraints; and the plant-variation file of the robust
mode and of the Monte-Carlo command. Everything is checked on the client before the first task.
"""
from __future__ import annotations

import math
import os
import sys
import tomllib
from dataclasses import dataclass, field

import numpy as np

from .. import ROOT as _ROOT
from .. import options
from . import loop as L
from .engines import choose_engine, read_reference_csv


class StudyError(ValueError):
    """A bad study or variation file: the message says which entry and why."""


@dataclass
class Range:
    name: str  # controller parameter
    low: float
    high: float
    log: bool = False

    def check(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise StudyError(f"parameter {self.name!r}: the range [{self.low}, {self.high}] is not finite")
        if not self.low < self.high:
            raise StudyError(f"parameter {self.name!r}: the range [{self.low}, {self.high}] is empty "
                             "(low must be below high)")
        if self.log and self.low <= 0:
            raise StudyError(f"parameter {self.name!r}: a log-scale range needs low > 0 (got {self.low})")


@dataclass
class Cost:
    activity_weight: float = 0.1  # [mm s per V/s]: cost = IAE [mm s] + w * mean |du/dt| [V/s]
    position_limits: tuple = (-0.1, 1.1)  # [m] the end stops: contact = x beyond them
    max_saturated_fraction: float = 0.05  # |u| >= u_max at most this fraction of samples
    max_pinned_fraction: float = 0.01  # k_s at k_max at most this fraction of samples
    penalty: float = 1000.0  # added per violated constraint
    robust: str = "mean_std"  # or "worst"
    kappa: float = 1.0  # cost = mean + kappa std over the variations


@dataclass
class Study:
    loop: L.Loop
    engine: str
    stop_time: float
    controller: str
    plant: str
    signals: dict  # role -> dotted name (position, reference, command, switching_gain)
    tune: list  # [Range]
    start: dict = field(default_factory=dict)  # comp -> {name: value}
    cost: Cost = field(default_factory=Cost)
    reference: dict | None = None  # CSV table
    sampler: str = "tpe"
    seed: int = 0
    trials: int = 40
    batch: int = 0  # trials asked at a time; 0: the number of worker threads
    timeout: float = 120.0  # per evaluation [s]
    test_hooks: dict = field(default_factory=dict)  # [_test] section, for the tuner's own tests
    path: str = ""

    def start_for(self, params: dict, plant: dict | None = None) -> dict:
        starts = {c: dict(v) for c, v in self.start.items()}
        starts.setdefault(self.controller, {}).update(params)
        if plant:
            starts.setdefault(self.plant, {}).update(plant)
        return starts

    def value_of(self, comp: str, name: str, params: dict | None = None):
        """The value a parameter will have: tuned, else a start value, else the SSP's, else the
        FMU's start."""
        if params and comp == self.controller and name in params:
            return params[name]
        if name in self.start.get(comp, {}):
            return self.start[comp][name]
        if name in self.loop.ssp_parameters.get(comp, {}):
            return self.loop.ssp_parameters[comp][name]
        m = self.loop.models[comp]
        var = m.variables.get(name)
        return None if var is None else var.start


def _resolve(base_dir, p):
    return p if os.path.isabs(p) else os.path.normpath(os.path.join(base_dir, p))


def load_toml(path: str) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise StudyError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise StudyError(f"{path}: not valid TOML ({e})") from None


def parse_range(name: str, spec) -> Range:
    if isinstance(spec, dict):
        try:
            r = Range(name, float(spec["low"]), float(spec["high"]), bool(spec.get("log", False)))
        except KeyError as e:
            raise StudyError(f"parameter {name!r}: missing {e.args[0]!r} (give low and high)") from None
    elif isinstance(spec, (list, tuple)) and len(spec) in (2, 3):
        r = Range(name, float(spec[0]), float(spec[1]), len(spec) == 3 and spec[2] == "log")
    elif isinstance(spec, str):  # CLI: low:high[:log]
        parts = spec.split(":")
        if len(parts) not in (2, 3):
            raise StudyError(f"parameter {name!r}: give the range as LOW:HIGH[:log], not {spec!r}")
        try:
            r = Range(name, float(parts[0]), float(parts[1]), len(parts) == 3 and parts[2] == "log")
        except ValueError:
            raise StudyError(f"parameter {name!r}: {spec!r} is not LOW:HIGH[:log] with numbers") from None
    else:
        raise StudyError(f"parameter {name!r}: a range is {{low, high, log}} or [low, high, 'log']")
    r.check()
    return r


def _has(loop, dotted: str) -> bool:
    comp, _, name = dotted.partition(".")
    return comp in loop.models and name in loop.models[comp].variables


def _outputs(model) -> list:
    return [v.name for v in model.variables.values() if v.causality == "output"]


def _inputs(model) -> list:
    return [v.name for v in model.variables.values() if v.causality == "input"]


def _default_fmus(fmus: dict, controller: str, plant: str, dist: str, reference_csv: bool):
    """--fmu plant=PATH alone: the controller and the reference are the project's FMUs from
    dist/ (of the plant's FMI version, so an FMI 2.0 loop stays one for libcosim)."""
    if plant not in fmus:
        return
    suffix = ""
    if controller not in fmus or ("reference" not in fmus and not reference_csv):
        with open(fmus[plant], "rb") as f:
            suffix = "-fmi2" if L.read_fmu(plant, f.read(), fmus[plant]).fmi_version == 2 else ""
    wanted = {controller: f"KesoAsmc{suffix}.fmu"}
    if not reference_csv:
        wanted["reference"] = f"TrapezoidReference{suffix}.fmu"
    for comp, name in wanted.items():
        if comp not in fmus:
            path = os.path.join(dist, name)
            if not os.path.exists(path):
                raise StudyError(f"the loop has no component {comp!r} and {path} is missing: give it with "
                                 f"--fmu {comp}=PATH, or build dist/ with `cargo run --release -p xtask -- fmu`")
            fmus[comp] = path


def _check_fed(loop, controller: str, plant: str):
    """The controller's measurement and the plant's command are connected (else a run would
    control nothing)."""
    if controller not in loop.models or plant not in loop.models:
        return
    ends = {b for _a, b in loop.connections}
    cm, pm = loop.models[controller], loop.models[plant]
    if "y" in cm.variables and f"{controller}.y" not in ends:
        raise StudyError(f"nothing feeds {controller}.y (the measured position): connect the plant's measured "
                         f"output with --connect {plant}.NAME={controller}.y (the plant's outputs: "
                         f"{', '.join(_outputs(pm))})")
    if "u" in cm.variables and not any(a == f"{controller}.u" and b.startswith(plant + ".") for a, b in loop.connections):
        raise StudyError(f"{controller}.u (the command) reaches no input of {plant!r}: connect it with "
                         f"--connect {controller}.u={plant}.NAME (the plant's inputs: {', '.join(_inputs(pm))})")


def load_study(path: str | None, overrides: dict | None = None) -> Study:
    """Reads the study TOML (or none: the example loop dist/KesoAsmcLoop.ssp) and applies the
    command-line overrides: ssp, fmus, reference_csv, tune {name: 'low:high[:log]'},
    stop_time, engine, trials, seed, sampler, timeout, batch, and the plant options of
    keso_asmc.options: signals {role: dotted}, connections [(from, to)], plant_start {name:
    value}, parameters {name: value} (the controller's)."""
    o = overrides or {}
    cfg = load_toml(path) if path else {}
    base = os.path.dirname(os.path.abspath(path)) if path else os.getcwd()
    lc = dict(cfg.get("loop", {}))
    if o.get("ssp"):
        lc = {k: v for k, v in lc.items() if k != "fmus"}
        lc["ssp"] = os.path.abspath(o["ssp"])
    if o.get("fmus"):
        lc.pop("ssp", None)
        lc["fmus"] = {k: os.path.abspath(v) for k, v in o["fmus"].items()}
    if o.get("reference_csv"):
        lc["reference_csv"] = os.path.abspath(o["reference_csv"])
    default = os.environ.get("KESO_ASMC_DIST", os.path.join(str(_ROOT), "dist"))
    if "ssp" not in lc and "fmus" not in lc:
        lc["ssp"] = os.path.normpath(os.path.join(default, "KesoAsmcLoop.ssp"))
    controller = lc.get("controller", "controller")
    plant = lc.get("plant", "plant")
    given = [tuple(c) for c in o.get("connections") or []]
    try:
        if "ssp" in lc:
            if given:
                raise StudyError("--connect changes the wiring of FMU files (--fmu); an SSP brings its own "
                                 "connections (edit them in the SSP, or give the FMUs with --fmu)")
            loop = L.from_ssp(_resolve(base, lc["ssp"]))
        else:
            fmus = {k: _resolve(base, v) for k, v in lc["fmus"].items()}
            _default_fmus(fmus, controller, plant, default, bool(lc.get("reference_csv")))
            loop = L.from_fmus(fmus, [], float(lc.get("step_size", 1e-3)))
            if "connections" in lc:  # the study's own wiring replaces the project's
                given = [tuple(c) for c in lc["connections"]] + given
                defaults = []
            else:
                defaults = L.DEFAULT_CONNECTIONS
            loop.connections, dropped = options.wiring(defaults, given, lambda d: _has(loop, d))
            for a, b in loop.connections:
                loop.variable(a, "connection")
                loop.variable(b, "connection")
            if dropped:
                print("the default wiring dropped " + ", ".join(f"{a} -> {b}" for a, b in dropped)
                      + " (an end is missing in the loop's FMUs; add a connection with --connect FROM=TO)",
                      file=sys.stderr)
            _check_fed(loop, controller, plant)
    except L.LoopError as e:
        raise StudyError(str(e)) from None
    reference = None
    if lc.get("reference_csv"):
        try:
            reference = read_reference_csv(_resolve(base, lc["reference_csv"]))
        except L.LoopError as e:
            raise StudyError(str(e)) from None
    for comp in (controller, plant):
        if comp not in loop.models:
            how = ("give it with --fmu " + comp + "=PATH" if "fmus" in lc else
                   "name the loop's components with loop.controller / loop.plant in the study file")
            raise StudyError(f"the loop has no component {comp!r} (components: {', '.join(sorted(loop.models))}); "
                             + how)
    sig = {"reference": "reference.x_ref", "command": f"{controller}.u",
           "switching_gain": f"{controller}.k_s"}
    if reference is not None or "reference" not in loop.models:
        sig["reference"] = f"{controller}.x_ref"
    sig.update(cfg.get("signals", {}))
    sig.update(o.get("signals") or {})
    if "position" not in sig:
        pm = loop.models[plant]
        try:
            sig["position"] = options.position_signal(plant, pm.variables, _outputs(pm))
        except options.OptionError as e:
            raise StudyError(str(e)) from None
    if sig.get("switching_gain") and sig["switching_gain"].split(".", 1)[1] not in loop.models[controller].variables:
        sig["switching_gain"] = ""
    for role, dotted in sig.items():
        if dotted:
            try:
                loop.variable(dotted, f"signal {role}")
            except L.LoopError as e:
                raise StudyError(str(e)) from None
    tune_cfg = dict(cfg.get("tune", {}))
    tune_cfg.update(o.get("tune") or {})
    if not tune_cfg:
        tune_cfg = {"lambda": {"low": 10.0, "high": 150.0, "log": True},
                    "R": {"low": 1e-11, "high": 1e-7, "log": True}}
    tune = [parse_range(n, s) for n, s in tune_cfg.items()]
    cm = loop.models[controller]
    for r in tune:
        try:
            var = cm.require(r.name, "tuned parameter")
        except L.LoopError as e:
            raise StudyError(str(e)) from None
        if var.causality != "parameter" or var.type != "Real":
            raise StudyError(f"tuned parameter {r.name!r}: {controller}.{r.name} is a {var.causality} "
                             f"{var.type}, not a Real parameter")
    start = {c: dict(v) for c, v in cfg.get("start", {}).items()}
    if o.get("parameters"):
        start.setdefault(controller, {}).update(o["parameters"])
    if o.get("plant_start"):
        start.setdefault(plant, {}).update(o["plant_start"])
    for comp, values in start.items():
        for name, value in values.items():
            try:
                _m, var = loop.variable(f"{comp}.{name}", "start value")
                L.coerce(var, value)
            except L.LoopError as e:
                raise StudyError(str(e)) from None
            except ValueError:
                raise StudyError(f"start value {comp}.{name} = {value!r}: not a {var.declared or var.type}") from None
    cc = cfg.get("cost", {})
    cost = Cost(**{k: (tuple(v) if k == "position_limits" else v) for k, v in cc.items()})
    if cost.robust not in ("mean_std", "worst"):
        raise StudyError(f"cost.robust is 'mean_std' or 'worst', not {cost.robust!r}")
    oc = dict(cfg.get("optimizer", {}))
    for k in ("trials", "seed", "sampler", "timeout", "batch"):
        if o.get(k) is not None:
            oc[k] = o[k]
    stop_time = float(o.get("stop_time") or lc.get("stop_time", 10.0))
    if not stop_time > 0:
        raise StudyError(f"stop_time must be > 0 (got {stop_time})")
    try:
        engine = choose_engine(loop, o.get("engine") or lc.get("engine", "auto"), reference is not None)
    except L.LoopError as e:
        raise StudyError(str(e)) from None
    sampler = oc.get("sampler", "tpe")
    if sampler not in ("tpe", "cmaes", "random"):
        raise StudyError(f"optimizer.sampler is tpe, cmaes or random, not {sampler!r}")
    return Study(loop=loop, engine=engine, stop_time=stop_time, controller=controller, plant=plant, signals=sig,
                 tune=tune, start=start, cost=cost, reference=reference, sampler=sampler,
                 seed=int(oc.get("seed", 0)), trials=int(oc.get("trials", 40)), batch=int(oc.get("batch", 0)),
                 timeout=float(oc.get("timeout", 120.0)), test_hooks=dict(cfg.get("_test", {})),
                 path=path or "")


# ------------------------------------------------------------------------------------------
# Plant variations
# ------------------------------------------------------------------------------------------

DISTS = ("uniform", "loguniform", "normal", "lognormal", "integers")


@dataclass
class Factor:
    name: str
    dist: str
    args: dict
    targets: list  # plant parameters it sets (scale: multiplies them)
    scale: bool

    def sample(self, rng):
        a = self.args
        if self.dist == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.dist == "loguniform":
            return float(math.exp(rng.uniform(math.log(a["low"]), math.log(a["high"]))))
        if self.dist == "normal":
            return float(rng.normal(a["mean"], a["std"]))
        if self.dist == "lognormal":
            return float(a["median"] * math.exp(rng.normal(0.0, a["sigma"])))
        return int(rng.integers(int(a["low"]), int(a["high"])))

    def bounds(self):
        a = self.args
        if self.dist in ("uniform", "loguniform", "integers"):
            return float(a["low"]), float(a["high"])
        if self.dist == "normal":
            return a["mean"] - 3 * a["std"], a["mean"] + 3 * a["std"]
        return a["median"] * math.exp(-3 * a["sigma"]), a["median"] * math.exp(3 * a["sigma"])


@dataclass
class Variations:
    factors: list
    seed: int = 1
    samples: int = 8
    fixed: dict = field(default_factory=dict)  # plant start values of every variation (e.g. noiseEnabled)
    # Named base plants of a family ([members.NAME] tables): sample i is built on member
    # i mod len(members), the factors then vary it (a scaled parameter scales the member's value).
    members: dict = field(default_factory=dict)

    def draw(self, study: Study, n: int | None = None, offset: int = 0):
        """n variations [(factor values, plant start values)], sample i drawn from its own
        generator (seed, i): the same i gives the same plant whatever n is."""
        out = []
        names = list(self.members)
        for i in range(offset, offset + (n or self.samples)):
            rng = np.random.default_rng([self.seed, i])
            values, plant = {}, dict(self.fixed)
            if names:
                member = names[i % len(names)]
                values["member"] = member
                plant.update(self.members[member])
            for f in self.factors:
                x = f.sample(rng)
                values[f.name] = x
                for t in f.targets:
                    if f.scale:
                        base = plant[t] if t in plant else study.value_of(study.plant, t)
                        plant[t] = float(base) * x
                    else:
                        plant[t] = x
            out.append((values, plant))
        return out


def load_variations(path: str, study: Study) -> Variations:
    cfg = load_toml(path)
    pm = study.loop.models[study.plant]
    factors = []
    for name, spec in cfg.get("vary", {}).items():
        dist = spec.get("dist", "uniform")
        if dist not in DISTS:
            raise StudyError(f"{path}: vary.{name}: dist is one of {', '.join(DISTS)}, not {dist!r}")
        need = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "integers": ("low", "high"),
                "normal": ("mean", "std"), "lognormal": ("median", "sigma")}[dist]
        missing = [k for k in need if k not in spec]
        if missing:
            raise StudyError(f"{path}: vary.{name}: a {dist} needs {', '.join(need)} (missing {', '.join(missing)})")
        args = {k: spec[k] for k in need}
        if dist in ("uniform", "loguniform", "integers") and not args["low"] < args["high"]:
            raise StudyError(f"{path}: vary.{name}: the range [{args['low']}, {args['high']}] is empty")
        if dist == "loguniform" and args["low"] <= 0:
            raise StudyError(f"{path}: vary.{name}: loguniform needs low > 0")
        scale = "scale" in spec
        targets = list(spec["scale"]) if scale else [spec.get("parameter", name)]
        for t in targets:
            if t not in pm.variables:
                raise StudyError(f"{path}: vary.{name}: the plant {study.plant!r} has no parameter {t!r}"
                                 f"{options.did_you_mean(t, pm.variables)}")
            if scale and study.value_of(study.plant, t) is None:
                raise StudyError(f"{path}: vary.{name}: {t!r} has no start value to scale")
        factors.append(Factor(name, dist, args, targets, scale))
    fixed = dict(cfg.get("plant", {}))
    for t in fixed:
        if t not in pm.variables:
            raise StudyError(f"{path}: plant.{t}: the plant {study.plant!r} has no parameter {t!r}"
                             f"{options.did_you_mean(t, pm.variables)}")
    members = {}
    for name, values in cfg.get("members", {}).items():
        if not isinstance(values, dict):
            raise StudyError(f"{path}: members.{name} is a table of plant parameters")
        for t in values:
            if t not in pm.variables:
                raise StudyError(f"{path}: members.{name}.{t}: the plant {study.plant!r} has no parameter {t!r}"
                                 f"{options.did_you_mean(t, pm.variables)}")
        members[name] = dict(values)
    return Variations(factors, seed=int(cfg.get("seed", 1)), samples=int(cfg.get("samples", 8)), fixed=fixed,
                      members=members)
