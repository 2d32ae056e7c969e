"""The parameter dialog an engineer expects: every Float64 parameter and input of the three FMUs
has a range (`min`, `max` or both) where a physical or stability bound exists, and the ones
without say why (`range_reason` in the FMU's TOML, the one source of the model description);
the quantities engineers read in other units show in those units (`display_unit`), and the
model descriptions carry both, so an importer's dialog shows them and the FMU refuses a value
outside the range.

`pytest -s` prints the list of variables without a range, each with its reason.
"""
import math
import pathlib
import tomllib
import xml.etree.ElementTree as ET
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMUS = ["KesoAsmc", "EhaPlant", "TrapezoidReference"]

# The display unit an engineer picks for each quantity, by variable (the list: D_p in
# cm^3/rev, K_a in rpm/V, C_t in L/(min bar), A_p in cm^2, volumes in L, forces in kN, pressures
# in bar or MPa, positions in mm, short times in ms).
EXPECTED_DISPLAY = {
    "KesoAsmc": {"A_p": "cm2", "D_p": "cm3/rev", "C_t": "L/(min.bar)", "V_c": "L", "K_a": "rpm/V",
                 "beta_e": "MPa", "Ts": "ms", "T_f": "ms", "T_t": "ms", "x_ref": "mm", "y": "mm"},
    "EhaPlant": {"A_p": "cm2", "D_p": "cm3/rev", "C_t": "L/(min.bar)", "V_c": "L", "deadVolume": "L",
                 "K_a": "rpm/V", "beta_e": "MPa", "p_L": "bar", "reliefPressure": "bar", "F_ext": "kN",
                 "coulombFriction": "kN", "staticFriction": "kN", "stroke": "mm", "x": "mm",
                 "speedTimeConstant": "ms", "maxPumpSpeed": "rpm"},
    "TrapezoidReference": {"stroke": "mm", "x_ref": "mm"},
}
# One engineering value per display unit, to check the factor: (variable, SI value, shown as).
DISPLAYED = [
    ("EhaPlant", "D_p", 1.7e-5, 106.8),  # cm^3/rev: 1.7e-5 m^3/rad x 2 pi rad/rev
    ("EhaPlant", "K_a", 25.13, 240.0),  # rpm/V
    ("EhaPlant", "C_t", 4e-10, 2.4),  # L/(min bar)
    ("EhaPlant", "A_p", 0.007854, 78.54),  # cm^2: a 100 mm bore
    ("EhaPlant", "deadVolume", 0.0038, 3.8),  # L
    ("EhaPlant", "reliefPressure", 25e6, 250.0),  # bar
    ("EhaPlant", "speedTimeConstant", 0.003, 3.0),  # ms
]


def spec(fmu):
    with open(ROOT / "fmus" / fmu / f"{fmu}.toml", "rb") as f:
        return tomllib.load(f)


def settable_reals(fmu):
    return [v for v in spec(fmu)["variables"]
            if v["type"] == "Float64" and v["causality"] in ("parameter", "input")]


@pytest.mark.parametrize("fmu", FMUS)
def test_every_real_parameter_and_input_has_a_range_or_says_why_not(fmu):
    unbounded = []
    for v in settable_reals(fmu):
        bounded = "min" in v or "max" in v
        reason = v.get("range_reason", "").strip()
        assert bounded or len(reason) > 30, f"{fmu}.{v['name']}: give min/max or a range_reason"
        assert not (bounded and reason), f"{fmu}.{v['name']}: a range and a reason for having none"
        if "min" in v and "max" in v:
            assert v["min"] < v["max"], v["name"]
        if "start" in v and bounded:
            assert v.get("min", -math.inf) <= v["start"] <= v.get("max", math.inf), \
                f"{fmu}.{v['name']}: the start value is outside its own range"
        if not bounded:
            unbounded.append((v["name"], reason))
    print(f"\n{fmu}: {len(unbounded)} of {len(settable_reals(fmu))} real parameters and inputs without a range:")
    for name, reason in unbounded:
        print(f"  {name}: {reason}")
    # Most have a bound: what is left are signals in the user's frame and a few sign-free values.
    assert len(unbounded) <= 10


@pytest.mark.parametrize("fmu", FMUS)
def test_the_engineering_display_units_are_declared(fmu):
    variables = {v["name"]: v for v in spec(fmu)["variables"]}
    for name, unit in EXPECTED_DISPLAY[fmu].items():
        assert variables[name].get("display_unit") == unit, f"{fmu}.{name}: display unit {unit}"


@pytest.mark.parametrize("fmu,name,value,shown", DISPLAYED)
def test_a_display_unit_shows_the_value_an_engineer_reads(fmu, name, value, shown):
    s = spec(fmu)
    var = next(v for v in s["variables"] if v["name"] == name)
    unit = next(u for u in s["units"] if u["name"] == var["unit"])
    display = next(d for d in unit["display"] if d["name"] == var["display_unit"])
    assert display["factor"] * value + display.get("offset", 0.0) == pytest.approx(shown, rel=2e-3)


def model_description(fmu):
    path = ROOT / "dist" / f"{fmu}.fmu"
    if not path.exists():
        pytest.skip(f"dist/{fmu}.fmu missing: cargo run --release -p xtask -- fmu")
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


@pytest.mark.parametrize("fmu", FMUS)
def test_the_model_description_carries_the_ranges_and_display_units(fmu):
    root = model_description(fmu)
    xml = {e.get("name"): e for e in root.find("ModelVariables")}
    for v in settable_reals(fmu):
        e = xml[v["name"]]
        for bound in ("min", "max"):
            if bound in v:
                assert float(e.get(bound)) == v[bound], f"{fmu}.{v['name']} {bound}"
            else:
                assert e.get(bound) is None
        if "display_unit" in v:
            assert e.get("displayUnit") == v["display_unit"]
    units = {u.get("name"): {d.get("name") for d in u.findall("DisplayUnit")}
             for u in root.find("UnitDefinitions")}
    for u in spec(fmu)["units"]:
        assert units[u["name"]] == {d["name"] for d in u.get("display", [])}


def test_the_fmu_refuses_a_value_below_its_minimum():
    """The FMI layer enforces the declared range: KesoAsmc's A_p = -1 (min 0) is an error with a
    message naming the variable, not a value the controller runs with."""
    from keso_asmc.fmus import FmuArchive, Instance, Workdir

    path = ROOT / "dist" / "KesoAsmc.fmu"
    if not path.exists():
        pytest.skip("dist/KesoAsmc.fmu missing")
    messages = []
    with Workdir() as workdir:
        ctl = Instance(FmuArchive.load(path, workdir, "controller"), "controller",
                       log=lambda env, status, category, message: messages.append(message))
        try:
            with pytest.raises(Exception):
                ctl.set_parameters({"A_p": -1.0})
        finally:
            ctl.slave.freeInstance()  # still instantiated: terminate would be a misuse
    text = [m.decode() if isinstance(m, bytes) else str(m) for m in messages]
    assert any("A_p" in m and "minimum" in m for m in text), text
