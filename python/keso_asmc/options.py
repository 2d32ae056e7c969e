"""The command-line options that name a user's plant, shared by the quickstart, every tuner
command and the model identification: one spelling everywhere.

    --fmu plant=PATH                 the plant FMU (the tuner also takes controller=, reference=)
    --signal position=plant.NAME     the plant's TRUE position for the metrics (default plant.x;
                                     refused, never guessed, when the plant has no x)
    --connect A.out=B.in             a connection (repeat); replaces the default one into B.in
    --plant-start NAME=VALUE         a start value of the plant (repeat)
    --parameters FILE.ssv            the controller's start values as an SSP parameter set (what
                                     `tuner identify` and `tuner tune` write)
    --keep-temp                      keep the run's temporary copies of the FMUs

The values of NAME=VALUE are text as typed: the loader sets them with the setter of the
variable's declared type (keso_asmc.fmus), so `noise_seed=5` reaches an Int32 as 5 and
`sensor_noise_on=false` a Boolean as false.
"""
from __future__ import annotations

#: The signal roles --signal names (the tuner's metrics and constraints).
SIGNAL_ROLES = ("position", "reference", "command", "switching_gain")


class OptionError(ValueError):
    """A malformed option; the message names the option and the expected form."""


def number_or_text(value: str):
    """true/false as booleans, numbers as floats (an integer-valued float reaches an Int32 as an
    integer), anything else (an enumeration item, a string) as the text."""
    low = value.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return float(value)
    except ValueError:
        return value


def name_values(items, allowed=None, option: str = "NAME=VALUE") -> dict:
    """{NAME: value} from NAME=VALUE items; OptionError for a malformed item or a name outside
    `allowed`."""
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise OptionError(f"{option}: expected NAME=VALUE, not {item!r}")
        if allowed and name not in allowed:
            raise OptionError(f"{option}: {name!r} is not one of {', '.join(allowed)}")
        out[name] = number_or_text(value)
    return out


def component_paths(items, option: str = "--fmu") -> dict:
    """{component: path} from COMPONENT=PATH items (a bare path ending in .fmu: the plant)."""
    out = {}
    for item in items or []:
        if "=" not in item and item.endswith(".fmu"):
            item = f"plant={item}"
        comp, sep, path = item.partition("=")
        if not sep or not comp or not path:
            raise OptionError(f"{option} takes COMPONENT=PATH (e.g. plant=my_plant.fmu), not {item!r}")
        out[comp] = path
    return out


def signals(items) -> dict:
    """{role: "component.variable"} from ROLE=COMPONENT.VARIABLE items (--signal)."""
    out = {}
    for item in items or []:
        role, sep, dotted = item.partition("=")
        if not sep or "." not in dotted:
            raise OptionError(f"--signal takes ROLE=COMPONENT.VARIABLE (e.g. position=plant.rod_position), "
                              f"not {item!r}")
        if role not in SIGNAL_ROLES:
            raise OptionError(f"--signal: the role {role!r} is not one of {', '.join(SIGNAL_ROLES)}")
        out[role] = dotted
    return out


def connections(items) -> list:
    """[(from, to)] from A.out=B.in items (--connect)."""
    out = []
    for item in items or []:
        a, sep, b = item.partition("=")
        if not sep or "." not in a or "." not in b:
            raise OptionError(f"--connect takes FROM.OUTPUT=TO.INPUT (e.g. controller.u=plant.pump_command), "
                              f"not {item!r}")
        out.append((a.strip(), b.strip()))
    return out


def wiring(default: list, given: list, has) -> tuple[list, list]:
    """The loop's connections: the given ones, then each default connection whose two ends
    exist (`has(dotted)`) and whose input no given connection feeds. Returns (connections,
    dropped defaults; a default whose output the given ones already route into the same
    component is replaced, not dropped)."""
    fed = {b for _a, b in given}
    rewired = {(a, b.split(".")[0]) for a, b in given}
    kept, dropped = list(given), []
    for a, b in default:
        if b in fed or (a, b.split(".")[0]) in rewired:
            continue
        if has(a) and has(b):
            kept.append((a, b))
        else:
            dropped.append((a, b))
    return kept, dropped


def did_you_mean(name: str, names) -> str:
    """' (did you mean 'x'?)' for the closest of `names`, or ''."""
    import difflib

    close = [v for v in names if v.lower() == name.lower()] or difflib.get_close_matches(name, list(names), 1, 0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def position_signal(plant: str, variables: dict, outputs) -> str:
    """The default true position: plant.x when the plant has it; otherwise OptionError listing
    the plant's outputs (a silent fallback to the noisy measurement would misreport the
    error)."""
    if "x" in variables:
        return f"{plant}.x"
    raise OptionError(f"the plant {plant!r} has no variable 'x' for the true position: name it with "
                      f"--signal position={plant}.NAME (the plant's outputs: {', '.join(outputs) or 'none'})")


def read_parameter_set(path: str) -> dict:
    """{name: value} of an SSP 1.0 parameter set (.ssv): Real, Integer, Boolean, Enumeration and
    String parameters, as text for the typed setters."""
    from lxml import etree

    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    try:
        doc = etree.parse(path)
    except OSError:
        raise OptionError(f"--parameters {path}: no such file") from None
    except etree.XMLSyntaxError as e:
        raise OptionError(f"--parameters {path}: not an XML parameter set ({e})") from None
    out = {}
    for p in doc.iterfind(".//ssv:Parameters/ssv:Parameter", ns):
        value = next((c for c in p if isinstance(c.tag, str)), None)
        if value is None or value.get("value") is None:
            raise OptionError(f"--parameters {path}: parameter {p.get('name')!r} has no value")
        out[p.get("name")] = number_or_text(value.get("value"))
    if not out:
        raise OptionError(f"--parameters {path}: no ssv:Parameter in it (an SSP 1.0 parameter set?)")
    return out


def add_plant_options(ap, fmu_help: str = "the loop as FMU files (repeat: plant=PATH, controller=, reference=)",
                      required_fmu: bool = False, keep_temp: bool = True):
    """The options of the module docstring, on an argparse parser."""
    ap.add_argument("--fmu", action="append", default=[], metavar="COMPONENT=PATH", help=fmu_help,
                    required=required_fmu)
    ap.add_argument("--signal", action="append", default=[], metavar="ROLE=COMPONENT.NAME",
                    help="a signal of the metrics: position=plant.NAME (the true position; default "
                         "plant.x), reference=, command=, switching_gain= (repeat)")
    ap.add_argument("--connect", action="append", default=[], metavar="FROM.OUT=TO.IN",
                    help="a connection (repeat); replaces the default connection into TO.IN")
    ap.add_argument("--plant-start", action="append", default=[], metavar="NAME=VALUE",
                    help="a start value of the plant (repeat; typed by the plant's declaration)")
    ap.add_argument("--parameters", metavar="FILE.ssv",
                    help="the controller's start values as an SSP parameter set (from tuner identify or tune)")
    if keep_temp:
        ap.add_argument("--keep-temp", action="store_true",
                        help="keep the run's temporary copies of the FMUs (removed at exit otherwise)")


def plant_options(a) -> dict:
    """The parsed options as {fmus, signals, connections, plant_start, parameters, keep_temp};
    OptionError for a malformed one."""
    return {"fmus": component_paths(a.fmu), "signals": signals(a.signal), "connections": connections(a.connect),
            "plant_start": name_values(a.plant_start, option="--plant-start"),
            "parameters": read_parameter_set(a.parameters) if a.parameters else {},
            "keep_temp": bool(getattr(a, "keep_temp", False))}


def plant_fmu_names(o: dict, variables: dict) -> tuple[str, str]:
    """(command input, true position) of a plant run alone (identification, plant checks):
    the command from --connect controller.u=plant.NAME (default u), the position from --signal
    position=plant.NAME (default x, refused when the plant has none); OptionError with the
    plant's inputs or outputs when a name is not there."""
    inputs = [n for n, v in variables.items() if getattr(v, "causality", "") == "input"]
    outputs = [n for n, v in variables.items() if getattr(v, "causality", "") == "output"]
    command = next((b.split(".", 1)[1] for a, b in o["connections"] if a == "controller.u"), "u")
    if command not in variables:
        raise OptionError(f"the plant has no command input {command!r}{did_you_mean(command, variables)}: name it "
                          f"with --connect controller.u=plant.NAME (the plant's inputs: {', '.join(inputs)})")
    position = o["signals"].get("position") or position_signal("plant", variables, outputs)
    name = position.split(".", 1)[1]
    if name not in variables:
        raise OptionError(f"--signal position={position}: the plant has no {name!r}{did_you_mean(name, variables)} "
                          f"(its outputs: {', '.join(outputs)})")
    return command, name


def plant_fmu(o: dict) -> str:
    """The one FMU of --fmu plant=PATH (a bare PATH is taken as the plant)."""
    fmus = o["fmus"]
    if set(fmus) != {"plant"}:
        raise OptionError("give the plant FMU only: --fmu plant=PATH")
    return fmus["plant"]
