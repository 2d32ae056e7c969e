"""The user's closed loop: an SSP file, or FMU files plus connections, read once on the client.

A `Loop` is a plain, picklable description: the FMU (or SSP) BYTES travel inside it to the dask
workers (scattered once per study), so the workers need no shared disk. On a worker,
`Loop.materialize()` writes the bytes into a per-process cache directory keyed by their hash.
"""
from __future__ import annotations

import hashlib
import io
import os
import tempfile
import zipfile
from dataclasses import dataclass, field

from lxml import etree

from ..cosim import CONNECTIONS
from ..options import did_you_mean

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


class LoopError(ValueError):
    """The loop (SSP, FMU, mapping or parameter names) is not usable; the message says why."""


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str  # Real / Integer / Boolean / String / Enumeration (FMI 2 spelling; FMI 3 mapped)
    causality: str
    variability: str
    start: object = None
    declared: str = ""  # the declared type as the model description spells it (FMI 3: Int32, ...)
    unit: str = ""  # the unit the model description gives (for the reports' tables)


@dataclass
class Model:
    """One FMU of the loop."""

    name: str  # component / instance name
    data: bytes  # the .fmu bytes
    fmi_version: int  # 2 or 3
    model_identifier: str
    guid: str
    variables: dict  # name -> Variable

    def require(self, name: str, what: str):
        if name not in self.variables:
            hint = did_you_mean(name, self.variables)
            raise LoopError(f"{what}: component {self.name!r} has no variable {name!r}{hint}")
        return self.variables[name]


@dataclass
class Loop:
    models: dict  # component name -> Model
    connections: list  # [("comp.var", "comp.var")]
    step_size: float
    ssp: bytes | None = None  # the SSP file as given (None: built from FMUs)
    ssp_parameters: dict = field(default_factory=dict)  # comp -> {name: value} from the SSD
    source: str = ""

    @property
    def fmi_version(self) -> int:
        versions = {m.fmi_version for m in self.models.values()}
        return 3 if versions == {3} else 2 if versions == {2} else 0  # 0: mixed

    def variable(self, dotted: str, what: str = "signal") -> tuple[Model, Variable]:
        comp, _, var = dotted.partition(".")
        if comp not in self.models:
            raise LoopError(f"{what} {dotted!r}: no component {comp!r} in the loop (components: "
                            f"{', '.join(sorted(self.models))})")
        m = self.models[comp]
        return m, m.require(var, what)

    def digest(self) -> str:
        h = hashlib.sha256()
        for name in sorted(self.models):
            h.update(name.encode())
            h.update(hashlib.sha256(self.models[name].data).digest())
        if self.ssp is not None:
            h.update(hashlib.sha256(self.ssp).digest())
        return h.hexdigest()[:16]

    # -- on a worker -----------------------------------------------------------------------
    def materialize(self) -> dict:
        """Writes the FMU (and SSP) bytes into a cache directory of this process; returns
        {component: fmu path, "__ssp__": ssp path or None}."""
        root = os.path.join(tempfile.gettempdir(), f"keso-tuner-{os.getpid()}", self.digest())
        paths = {}
        os.makedirs(root, exist_ok=True)
        for name, m in self.models.items():
            p = os.path.join(root, f"{name}.fmu")
            if not os.path.exists(p):
                _atomic_write(p, m.data)
            paths[name] = p
        paths["__ssp__"] = None
        if self.ssp is not None:
            p = os.path.join(root, "loop.ssp")
            if not os.path.exists(p):
                _atomic_write(p, self.ssp)
            paths["__ssp__"] = p
        return paths


def _atomic_write(path, data):
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


_FMI3_TYPES = {"Float64": "Real", "Float32": "Real", "Int64": "Integer", "Int32": "Integer",
               "Int16": "Integer", "Int8": "Integer", "UInt64": "Integer", "UInt32": "Integer",
               "UInt16": "Integer", "UInt8": "Integer", "Boolean": "Boolean", "String": "String",
               "Enumeration": "Enumeration"}


def read_fmu(name: str, data: bytes, source: str) -> Model:
    """Parses the modelDescription.xml of FMU bytes (FMI 2.0 or 3.0, co-simulation)."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            md = etree.fromstring(z.read("modelDescription.xml"))
    except (zipfile.BadZipFile, KeyError, etree.XMLSyntaxError) as e:
        raise LoopError(f"{source}: not a loadable FMU ({e.__class__.__name__}: {e})") from None
    version = md.get("fmiVersion", "")
    variables = {}
    if version.startswith("2"):
        cs = md.find("CoSimulation")
        if cs is None:
            raise LoopError(f"{source}: FMI 2.0 FMU without co-simulation")
        ident, guid = cs.get("modelIdentifier"), md.get("guid")
        for sv in md.iterfind("ModelVariables/ScalarVariable"):
            t = sv[0] if len(sv) else None
            ty = etree.QName(t).localname if t is not None else "Real"
            start = t.get("start") if t is not None else None
            variables[sv.get("name")] = Variable(sv.get("name"), int(sv.get("valueReference")), ty,
                                                 sv.get("causality", "local"), sv.get("variability", "continuous"),
                                                 start, ty, (t.get("unit") or "") if t is not None else "")
        fmi = 2
    elif version.startswith("3"):
        cs = md.find("CoSimulation")
        if cs is None:
            raise LoopError(f"{source}: FMI 3.0 FMU without co-simulation")
        ident, guid = cs.get("modelIdentifier"), md.get("instantiationToken")
        mv = md.find("ModelVariables")
        for v in (mv if mv is not None else []):
            if not isinstance(v.tag, str):
                continue
            declared = etree.QName(v).localname
            ty = _FMI3_TYPES.get(declared, declared)
            variables[v.get("name")] = Variable(v.get("name"), int(v.get("valueReference")), ty,
                                                v.get("causality", "local"), v.get("variability", "continuous"),
                                                v.get("start"), declared, v.get("unit") or "")
        fmi = 3
    else:
        raise LoopError(f"{source}: unknown fmiVersion {version!r}")
    return Model(name, data, fmi, ident, guid, variables)


def from_ssp(path: str) -> Loop:
    try:
        with open(path, "rb") as f:
            data = f.read()
        z = zipfile.ZipFile(io.BytesIO(data))
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    except FileNotFoundError:
        raise LoopError(f"{path}: no such SSP file") from None
    except (zipfile.BadZipFile, KeyError, etree.XMLSyntaxError, IsADirectoryError) as e:
        raise LoopError(f"{path}: not a loadable SSP ({e.__class__.__name__}: {e})") from None
    models, params = {}, {}
    for comp in ssd.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        name, src = comp.get("name"), comp.get("source")
        try:
            fmu = z.read(src)
        except KeyError:
            raise LoopError(f"{path}: component {name!r} refers to {src!r}, which the SSP does not contain") from None
        models[name] = read_fmu(name, fmu, f"{path}:{src}")
        values = {}
        for p in comp.iterfind(".//ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS):
            values[p.get("name")] = p[0].get("value")
        params[name] = values
    conns = [(f"{c.get('startElement')}.{c.get('startConnector')}", f"{c.get('endElement')}.{c.get('endConnector')}")
             for c in ssd.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)]
    step = None
    algo = ssd.find("ssd:DefaultExperiment//osp:FixedStepAlgorithm", NS)
    if algo is not None:
        step = float(algo.get("baseStepSize"))
    loop = Loop(models, conns, step or 1e-3, ssp=data, ssp_parameters=params, source=path)
    for a, b in conns:
        loop.variable(a, "connection")
        loop.variable(b, "connection")
    return loop


def from_fmus(fmus: dict, connections: list, step_size: float) -> Loop:
    models = {}
    for name, path in fmus.items():
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError as e:
            raise LoopError(f"component {name!r}: cannot read {path} ({e.strerror})") from None
        models[name] = read_fmu(name, data, str(path))
    loop = Loop(models, [tuple(c) for c in connections], step_size, source=", ".join(map(str, fmus.values())))
    for a, b in loop.connections:
        loop.variable(a, "connection")
        loop.variable(b, "connection")
    return loop


# The coupling of the project's three FMUs (keso_asmc.cosim), the default mapping.
DEFAULT_CONNECTIONS = CONNECTIONS


def coerce(var: Variable, value):
    """A Python value of the variable's type (for set/start values)."""
    if var.type == "Real":
        return float(value)
    if var.type == "Boolean":
        if isinstance(value, str):
            return value.strip().lower() in ("true", "1")
        return bool(value)
    if var.type in ("Integer", "Enumeration"):
        return int(value)
    return str(value)
