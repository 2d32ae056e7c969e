"""Independent co-simulation engines run the closed loop of the three FMUs, and the SSP file of
that loop (dist/KesoAsmcLoop.ssp) opens in them, compared sample by sample with fmpy masters.

libcosim (libcosimpy) and ecos (ecospy) step all FMUs together and only then pass the outputs
on (Jacobi): u computed at t_k reaches the plant at t_{k+1}, one sample later than in the
docs' sequential coupling. So they are compared with an fmpy master that steps the same way
(`jacobi`, below), not with the sequential loop of test_fmi2.py. The engines are FMI 2.0 only
(libcosim) or both (ecos); fmi-sim (crates.io) runs the FMI 3.0 controller from an input file.
"""
import copy
import os
import pathlib
import re
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from lxml import etree

from keso_asmc.testing.engines import DIST, N, TS_NS, COMPONENTS, CONNECTIONS, SIGNALS, fmu_file, jacobi, float_time

ROOT = pathlib.Path(__file__).resolve().parent.parent
SSP = DIST / "KesoAsmcLoop.ssp"


@pytest.fixture(scope="module")
def vrs():
    """vrs[version][component][variable] -> value reference."""
    return {ver: {c: {v.name: v.valueReference for v in read_model_description(str(fmu_file(m, ver))).modelVariables}
                  for c, m in COMPONENTS.items()} for ver in (2, 3)}


@pytest.fixture(scope="module")
def jacobi2(tmp_path_factory):
    return jacobi(tmp_path_factory.mktemp("jacobi2"), 2)


# ----------------------------------------------------------------------------------------
# libcosim
# ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    import libcosimpy.CosimExecution
    import libcosimpy.CosimObserver
    import libcosimpy.CosimSlave

    return libcosimpy


def run_libcosim(cosim, execution, vr):
    """Steps the execution N times, recording SIGNALS after each step with a last-value observer."""
    index = {c: execution.slave_index_from_instance_name(c) for c in COMPONENTS}
    observer = cosim.CosimObserver.CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = []
    for _ in range(N):
        assert execution.step()
        rows.append([observer.last_real_values(index[c], [vr[c][n]])[0]
                     for c, n in (s.split(".") for s in SIGNALS)])
    assert execution.status().current_time == N * TS_NS
    return np.array(rows), observer, index


def test_libcosim_runs_the_fmi2_closed_loop_bitwise_like_a_jacobi_fmpy_master(cosim, vrs, jacobi2):
    """Bitwise, once the fmpy master uses libcosim's time arithmetic: t_k = k * 1e6 ns / 1e9
    and h_k = t_{k+1} - t_k (which is not always 1e-3 exactly)."""
    vr = vrs[2]
    ex = cosim.CosimExecution.CosimExecution.from_step_size(step_size=TS_NS)
    for c, m in COMPONENTS.items():
        ex.add_local_slave(cosim.CosimSlave.CosimLocalSlave(fmu_path=str(fmu_file(m, 2)), instance_name=c))
    idx = {c: ex.slave_index_from_instance_name(c) for c in COMPONENTS}
    for src, dst in CONNECTIONS:
        (a, av), (b, bv) = src.split("."), dst.split(".")
        assert ex.connect_real_variables(idx[a], vr[a][av], idx[b], vr[b][bv]) == 0  # cosim_success
    rows, _, _ = run_libcosim(cosim, ex, vr)
    assert np.array_equal(rows, jacobi2)
    # a real closed loop: the plant follows the 1 m reference
    assert np.ptp(rows[:, 0]) > 0.9
    assert np.max(np.abs(rows[:, 6] - rows[:, 0])) < 7.5e-3


def test_the_jacobi_master_with_float_time_differs_from_libcosim_by_rounding_only(tmp_path, jacobi2):
    """t_k = k * 1e-3 and h = 1e-3 (a float master) instead of libcosim's nanoseconds: the
    plant's integration sees step sizes differing in the last bit, so the samples differ by
    rounding, far below 1e-9 of each signal's range; docs/src/engines.md states the order of
    magnitude measured (10^-12), which must be that of the largest relative difference."""
    rows = jacobi(tmp_path, 2, t_of=lambda k: k * 1e-3, h_of=lambda k: 1e-3)
    assert not np.array_equal(rows, jacobi2)
    scale = np.max(np.abs(jacobi2), axis=0)
    assert np.all(np.max(np.abs(rows - jacobi2), axis=0) <= 1e-9 * scale)
    rel = float(np.max(np.max(np.abs(rows - jacobi2), axis=0) / scale))
    page = (ROOT / "docs" / "src" / "engines.md").read_text()
    stated = re.search(r"\(≈10⁻([⁰¹²³⁴⁵⁶⁷⁸⁹]+) relative, tested below 10⁻⁹\)", page)
    assert stated, "engines.md no longer states the measured rounding difference"
    exponent = -int(stated.group(1).translate(str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹", "0123456789")))
    assert round(np.log10(rel)) == exponent, rel


def test_the_jacobi_coupling_is_not_the_readme_sequential_one_but_tracks_as_well(tmp_path, jacobi2):
    """In the docs' order the controller's u reaches the plant in the same step; Jacobi
    passes it one step later: different samples, same tracking quality."""
    seq = jacobi(tmp_path, 2, sequential=True)
    assert seq[0, 2] == jacobi2[0, 2]  # the first command is computed from the same y(0)
    assert not np.allclose(seq[:, 6], jacobi2[:, 6], rtol=0, atol=1e-9)
    for rows in (seq, jacobi2):
        assert np.max(np.abs(rows[:, 6] - rows[:, 0])) < 7.5e-3


# ----------------------------------------------------------------------------------------
# The SSP file: dist/KesoAsmcLoop.ssp (xtask/src/ssp.rs)
# ----------------------------------------------------------------------------------------

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


@pytest.fixture(scope="module")
def ssd():
    if not SSP.exists():
        pytest.fail(f"{SSP} missing: build it with `cargo run -p xtask -- fmu`")
    with zipfile.ZipFile(SSP) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


def test_the_ssp_carries_the_ssd_and_the_three_fmi2_fmus_as_packaged(ssd):
    with zipfile.ZipFile(SSP) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd"] + sorted(
            f"resources/{m}-fmi2.fmu" for m in COMPONENTS.values())
        for m in COMPONENTS.values():
            assert z.read(f"resources/{m}-fmi2.fmu") == fmu_file(m, 2).read_bytes(), m
    comps = ssd.findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert {c.get("name"): c.get("source") for c in comps} == {
        c: f"resources/{m}-fmi2.fmu" for c, m in COMPONENTS.items()}


def test_the_ssd_has_the_readme_coupling_every_connector_and_every_parameter_default(ssd):
    conns = [(f"{c.get('startElement')}.{c.get('startConnector')}", f"{c.get('endElement')}.{c.get('endConnector')}")
             for c in ssd.findall("ssd:System/ssd:Connections/ssd:Connection", NS)]
    assert conns == CONNECTIONS
    type_of = {"Real": "Real", "Boolean": "Boolean", "Integer": "Integer", "Enumeration": "Integer"}
    for comp in ssd.findall("ssd:System/ssd:Elements/ssd:Component", NS):
        md = read_model_description(str(fmu_file(COMPONENTS[comp.get("name")], 2)))
        io = {v.name: v for v in md.modelVariables if v.causality in ("input", "output")}
        connectors = {c.get("name"): (c.get("kind"), etree.QName(c[0]).localname)
                      for c in comp.findall("ssd:Connectors/ssd:Connector", NS)}
        assert connectors == {n: (v.causality, type_of[v.type]) for n, v in io.items()}
        params = {p.get("name"): (etree.QName(p[0]).localname, p[0].get("value"))
                  for p in comp.findall(".//ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS)}
        # an Enumeration is in the set by its Integer override, at the override's default 0 (use
        # the Enumeration; test_enumeration_parameters_...), not by itself
        by_name = {v.name: v for v in md.modelVariables}
        overridden = {v.name for v in md.modelVariables
                      if v.type == "Enumeration" and f"{v.name}Integer" in by_name}
        expected = {v.name: (type_of[v.type], str(v.start).lower() if v.type == "Boolean" else str(v.start))
                    for v in md.modelVariables if v.causality == "parameter" and v.name not in overridden}
        assert all(expected[f"{n}Integer"] == ("Integer", "0") for n in overridden)
        assert params.keys() == expected.keys()
        for n, (ty, text) in params.items():
            assert ty == expected[n][0], n
            if ty == "Real":
                assert float(text) == float(expected[n][1]), n
            else:
                assert text == expected[n][1], n
    (algo,) = ssd.findall("ssd:DefaultExperiment//osp:FixedStepAlgorithm", NS)
    assert float(algo.get("baseStepSize")) == 1e-3
    assert float(ssd.find("ssd:DefaultExperiment", NS).get("stopTime")) == 5.0


def test_libcosim_opens_the_ssp_and_runs_it_bitwise_like_the_jacobi_fmpy_master(cosim, vrs, jacobi2):
    """The whole setup from the one file: step size from the SSD, connections, parameters."""
    ex = cosim.CosimExecution.CosimExecution.from_ssp_file(str(SSP))
    assert ex.num_slaves() == 3
    rows, observer, index = run_libcosim(cosim, ex, vrs[2])
    assert np.array_equal(rows, jacobi2)


def edited_ssp(path, ssd, edits):
    """A copy of the SSP at `path` whose SSD's parameter sets give {(component, parameter name):
    value} instead of the defaults."""
    ssd = copy.deepcopy(ssd)
    for (comp, name), value in edits.items():
        (p,) = ssd.findall(f".//ssd:Component[@name='{comp}']//ssv:Parameter[@name='{name}']", NS)
        p[0].set("value", repr(value))
    with zipfile.ZipFile(SSP) as src, zipfile.ZipFile(path, "w") as dst:
        for name in src.namelist():
            data = etree.tostring(ssd, xml_declaration=True, encoding="UTF-8") if name == "SystemStructure.ssd" else src.read(name)
            dst.writestr(name, data)
    return path


def enumeration_entry(ssd, comp, name):
    """The SSD's parameter-set entry that sets the FMI 2.0 Enumeration `name` of `comp`: one
    naming the Enumeration itself or its FMI 2.0 Integer override `<name>Integer`."""
    md = read_model_description(str(fmu_file(COMPONENTS[comp], 2)))
    (enum,) = [v for v in md.modelVariables if v.name == name and v.type == "Enumeration"]
    names = {name, f"{name}Integer"}
    entries = [p for p in ssd.findall(f".//ssd:Component[@name='{comp}']//ssv:Parameter", NS)
               if p.get("name") in names]
    assert len(entries) == 1, f"{comp}.{name}: {len(entries)} entries in the parameter set"
    return entries[0].get("name"), {i.name: int(i.value) for i in enum.declaredType.items}


#: The SMC baseline (Sec. IV.D) instead of ASMC, set in the SSP by its item's value.
SMC = ("controller", "controllerKind", "SMC")


def test_a_parameter_edited_in_the_ssp_reaches_the_fmu_in_libcosim(cosim, vrs, tmp_path, ssd, jacobi2):
    """surfacePerMode (controller; the default lambda = 0 takes the sliding surface from the
    nominal model, lambda = surfacePerMode sqrt(-a1)) set to 1.5 x its default in the SSD:
    libcosim's run equals the Jacobi master given the same value, and differs from the default
    run."""
    p = ssd.find(".//ssd:Component[@name='controller']//ssv:Parameter[@name='surfacePerMode']/ssv:Real", NS)
    new = 1.5 * float(p.get("value"))
    edited = edited_ssp(tmp_path / "edited.ssp", ssd, {("controller", "surfacePerMode"): new})
    ex = cosim.CosimExecution.CosimExecution.from_ssp_file(str(edited))
    rows, observer, index = run_libcosim(cosim, ex, vrs[2])
    assert observer.last_real_values(index["controller"], [vrs[2]["controller"]["surfacePerMode"]]) == [new]
    expected = jacobi(tmp_path, 2, start_values={"controller": {"surfacePerMode": new}})
    assert np.array_equal(rows, expected)
    assert not np.array_equal(rows, jacobi2)


def test_enumeration_parameters_are_in_the_ssp_under_a_name_libcosim_sets_as_an_integer(cosim, ssd):
    """libcosim drops FMI 2.0 Enumeration variables from the model ("FMI 2.0 Enumeration
    variable type not supported, variable [...] will be ignored") and with them every SSP
    parameter value naming them; each Enumeration parameter is in the parameter set under
    its Integer override, which libcosim lists as an Integer with the override's own value
    reference."""
    ex = cosim.CosimExecution.CosimExecution.from_ssp_file(str(SSP))
    index = {i.name.decode(): i.index for i in ex.slave_infos()}
    seen = 0
    for comp, model in COMPONENTS.items():
        md = read_model_description(str(fmu_file(model, 2)))
        listed = {v.name.decode(): (v.reference, v.type) for v in ex.slave_variables(index[comp])}
        for v in md.modelVariables:
            if v.type == "Enumeration" and v.causality == "parameter":
                entry, _ = enumeration_entry(ssd, comp, v.name)
                (o,) = [w for w in md.modelVariables if w.name == entry]
                assert (o.type, o.valueReference) == ("Integer", v.valueReference + 1000), (comp, entry)
                assert listed.get(entry) == (o.valueReference, cosim.CosimEnums.CosimVariableType.INTEGER.value), (comp, entry)
                seen += 1
    assert seen >= 4  # observerKind, controllerKind, referenceSource, integrator


def test_an_enumeration_edited_in_the_ssp_reaches_the_fmu_in_libcosim(cosim, vrs, tmp_path, ssd, jacobi2):
    """controllerKind = SMC in the SSD: libcosim's run equals the Jacobi master given SMC and
    differs from the default (ASMC) run."""
    comp, name, item = SMC
    entry, items = enumeration_entry(ssd, comp, name)
    edited = edited_ssp(tmp_path / "smc.ssp", ssd, {(comp, entry): items[item]})
    rows, _, _ = run_libcosim(cosim, cosim.CosimExecution.CosimExecution.from_ssp_file(str(edited)), vrs[2])
    assert not np.array_equal(rows, jacobi2)
    assert np.array_equal(rows, jacobi(tmp_path, 2, start_values={comp: {name: items[item]}}))


# ----------------------------------------------------------------------------------------
# ecos
# ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ecos():
    """ecospy, with the run bit on the `ecos` and `proxyfmu` executables its wheel ships
    without one (libecosc.so needs Debian's libtbb12)."""
    import importlib.util
    import stat

    spec = importlib.util.find_spec("ecospy")
    assert spec is not None, "ecospy not installed (python/requirements.txt)"
    binaries = pathlib.Path(spec.origin).parent / "binaries"
    for exe in ("ecos", "proxyfmu"):
        p = binaries / exe
        p.chmod(p.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure
    from ecospy.lib import EcosLib

    EcosLib.set_log_level("warn")
    return EcosSimulation, EcosSimulationStructure


def run_ecos(sim, parameter_set=None):
    assert sim.init(parameter_set=parameter_set)
    rows = []
    for _ in range(N):
        sim.step()
        rows.append([sim.get_real(s.replace(".", "::")) for s in SIGNALS])
    assert sim.get_time() == float_time(N)
    sim.terminate()
    sim.free()
    return np.array(rows)


@pytest.mark.parametrize("version", [2, 3])
def test_ecos_runs_the_closed_loop_bitwise_like_a_jacobi_fmpy_master(ecos, tmp_path, version):
    """Both FMI versions; bitwise once the fmpy master accumulates time as ecos does."""
    EcosSimulation, EcosSimulationStructure = ecos
    ss = EcosSimulationStructure()
    for c, m in COMPONENTS.items():
        ss.add_model(c, str(fmu_file(m, version)))
    for src, dst in CONNECTIONS:
        ss.make_real_connection(src.replace(".", "::"), dst.replace(".", "::"))
    rows = run_ecos(EcosSimulation(structure=ss, step_size=1e-3))
    assert np.array_equal(rows, jacobi(tmp_path, version, t_of=float_time, h_of=lambda k: 1e-3))
    assert np.max(np.abs(rows[:, 6] - rows[:, 0])) < 7.5e-3


def test_ecos_opens_the_ssp_and_runs_it_bitwise_like_the_jacobi_fmpy_master(ecos, tmp_path):
    EcosSimulation, _ = ecos
    rows = run_ecos(EcosSimulation(ssp_path=str(SSP), step_size=1e-3))
    assert np.array_equal(rows, jacobi(tmp_path, 2, t_of=float_time, h_of=lambda k: 1e-3))


def parameter_set_name(ssd):
    """The one name all the SSD's parameter sets have: ecos applies the sets of the one name
    it is given at init, across components, and none by default."""
    names = {s.get("name") for s in ssd.findall(".//ssv:ParameterSet", NS)}
    assert len(names) == 1, names
    return names.pop()


def test_the_ssp_parameter_set_edited_in_every_component_reaches_the_fmus_in_ecos(ecos, tmp_path, ssd):
    """Given the parameter set's name, ecos applies every component's values: surfacePerMode
    (controller, a Real), controllerKind = SMC (an Enumeration, by its Integer override; ecos
    drops FMI 2.0 Enumeration variables too) and the plant's integrator (an Enumeration:
    RK4 instead of DormandPrince45), as the Jacobi master given the same values; without the
    name, ecos applies none."""
    EcosSimulation, _ = ecos
    comp, name, item = SMC
    entry, items = enumeration_entry(ssd, comp, name)
    integrator, integrators = enumeration_entry(ssd, "plant", "integrator")
    lam = 1.5 * float(ssd.find(".//ssd:Component[@name='controller']//ssv:Parameter[@name='surfacePerMode']/ssv:Real", NS).get("value"))
    edited = edited_ssp(tmp_path / "edited.ssp", ssd, {(comp, entry): items[item], ("controller", "surfacePerMode"): lam,
                                                       ("plant", integrator): integrators["RK4"]})
    default = jacobi(tmp_path, 2, t_of=float_time, h_of=lambda k: 1e-3)
    assert np.array_equal(run_ecos(EcosSimulation(ssp_path=str(edited), step_size=1e-3)), default)
    rows = run_ecos(EcosSimulation(ssp_path=str(edited), step_size=1e-3), parameter_set=parameter_set_name(ssd))
    expected = jacobi(tmp_path, 2, t_of=float_time, h_of=lambda k: 1e-3,
                      start_values={comp: {name: items[item], "surfacePerMode": lam}, "plant": {"integrator": integrators["RK4"]}})
    assert not np.array_equal(rows, default)
    assert np.array_equal(rows, expected)


# ----------------------------------------------------------------------------------------
# fmi-sim (crates.io), the FMI 3.0 controller from an input file
# ----------------------------------------------------------------------------------------

FMI_SIM_VERSION = "0.7.0"
FMI_SIM = ROOT / "target" / "tools" / "bin" / "fmi-sim"


@pytest.fixture(scope="module")
def fmi_sim():
    """target/tools/bin/fmi-sim, pinned; `cargo install`ed here with KESO_ASMC_FMI_SIM=1 (a cold
    install compiles about 300 crates: 17 min measured on the 2 shared cores, too long for CI),
    a no-op once installed."""
    import subprocess

    if os.environ.get("KESO_ASMC_FMI_SIM") == "1":
        subprocess.run(["cargo", "install", "fmi-sim", "--version", FMI_SIM_VERSION, "--locked",
                        "--root", str(ROOT / "target" / "tools")], check=True)
    if not FMI_SIM.exists():
        pytest.skip("fmi-sim not installed: run with KESO_ASMC_FMI_SIM=1 to install it into target/tools")
    # fmi-sim 0.7.0 prints its version as an "Error: " and exits 1
    out = subprocess.run([str(FMI_SIM), "--version"], capture_output=True, text=True,
                         env={**os.environ, "RUST_BACKTRACE": "0"})
    assert f"fmi-sim {FMI_SIM_VERSION}" in out.stdout + out.stderr
    return str(FMI_SIM)


def without_units(src, dst):
    """The FMU with no units in its modelDescription: fmi-sim 0.7.0's parser (fmi-schema 0.8.0,
    strict) knows no `unit` attribute on Float64 variables and spells the BaseUnit exponents
    `A` and `K` in lower case, so it refuses the (XSD-valid) packaged description."""
    import re

    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as o:
        for name in z.namelist():
            data = z.read(name)
            if name == "modelDescription.xml":
                text = re.sub(r"\s*<UnitDefinitions>.*?</UnitDefinitions>", "", data.decode(), flags=re.S)
                data = re.sub(r' unit="[^"]*"', "", text).encode()
            o.writestr(name, data)
    return str(dst)


def run_fmi_sim(fmi_sim, fmu, tmp_path, table, n):
    import csv
    import subprocess

    inp, out = tmp_path / "in.csv", tmp_path / "out.csv"
    with open(inp, "w") as f:
        f.write("time,x_ref,y\n")
        for row in table:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    subprocess.run([fmi_sim, "--model", fmu, "-i", str(inp), "-o", str(out), "co-simulation",
                    "--step", "0.001", "-s", "0", "-f", repr(n * 1e-3), "-n", "0"],
                   check=True, capture_output=True, env={**os.environ, "RUST_BACKTRACE": "0"})
    with open(out) as f:
        return list(csv.DictReader(f))


def test_fmi_sim_0_7_refuses_the_packaged_controller_as_it_is(fmi_sim, tmp_path):
    """Why the next test strips the units; fails (and the workaround can go) once a pinned
    fmi-sim reads the packaged FMU."""
    import subprocess

    with pytest.raises(subprocess.CalledProcessError) as e:
        run_fmi_sim(fmi_sim, str(fmu_file("KesoAsmc", 3)), tmp_path, [(0.0, 0.0, 0.0), (0.01, 0.0, 0.0)], 10)
    assert 'unknown field "A" in element "BaseUnit"' in e.value.stderr.decode()


def test_fmi_sim_runs_the_fmi3_controller_from_an_input_file_bitwise_like_fmpy(fmi_sim, tmp_path):
    """Input file with one row per sample (x_ref and y, sines); fmi-sim sets the first row in
    initialization mode and row k before the step from t_k; fmpy does the same by hand."""
    import math

    n = 1000
    ts = [k * 1e-3 for k in range(n + 1)]
    table = [(t, 0.01 * math.sin(7 * t), 0.009 * math.sin(7 * t - 0.2)) for t in ts]
    rows = run_fmi_sim(fmi_sim, without_units(fmu_file("KesoAsmc", 3), tmp_path / "KesoAsmc.fmu"), tmp_path, table, n)
    names = ["u", "x1_hat", "x2_hat", "x3_hat", "d_hat", "k_s"]
    got = np.array([[float(r[c]) for c in names] for r in rows])
    assert [float(r["time"]) for r in rows] == pytest.approx(ts, abs=1e-12)

    path = fmu_file("KesoAsmc", 3)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=str(tmp_path / "x")),
                  modelIdentifier="KesoAsmc", instanceName="c")
    f.instantiate()
    f.enterInitializationMode(startTime=0.0)
    f.setFloat64([vr["x_ref"], vr["y"]], list(table[0][1:]))
    f.exitInitializationMode()
    want = [f.getFloat64([vr[c] for c in names])]
    for k in range(n):
        f.setFloat64([vr["x_ref"], vr["y"]], list(table[k][1:]))
        f.doStep(ts[k], 1e-3)
        want.append(f.getFloat64([vr[c] for c in names]))
    f.terminate()
    f.freeInstance()
    assert np.array_equal(got, np.array(want))
    assert np.any(got[:, 0] != 0.0)


# ----------------------------------------------------------------------------------------
# Communication steps of several Ts (issue 11): the engines give the fmpy numbers
# ----------------------------------------------------------------------------------------


def tracking(rows):
    """(MAE, max |e|) of e = plant.x - reference.x_ref after each step."""
    e = rows[:, SIGNALS.index("plant.x")] - rows[:, SIGNALS.index("reference.x_ref")]
    return float(np.mean(np.abs(e))), float(np.max(np.abs(e)))


def engine_runs_at(ecos, cosim, vrs, ratio):
    """The closed loop at h = ratio Ts for 5 s in ecos (FMI 2.0 and 3.0) and libcosim (FMI 2.0),
    controller defaults (Ts = 1 ms): {engine: rows}."""
    h, n = ratio * 1e-3, 5 * 1000 // ratio
    out = {}
    EcosSimulation, EcosSimulationStructure = ecos
    for version in (2, 3):
        ss = EcosSimulationStructure()
        for c, m in COMPONENTS.items():
            ss.add_model(c, str(fmu_file(m, version)))
        for src, dst in CONNECTIONS:
            ss.make_real_connection(src.replace(".", "::"), dst.replace(".", "::"))
        sim = EcosSimulation(structure=ss, step_size=h)
        assert sim.init()
        rows = []
        for _ in range(n):
            sim.step()
            rows.append([sim.get_real(x.replace(".", "::")) for x in SIGNALS])
        sim.terminate()
        sim.free()
        out[f"ecos, FMI {version}.0"] = np.array(rows)
    vr = vrs[2]
    ex = cosim.CosimExecution.CosimExecution.from_step_size(step_size=ratio * TS_NS)
    for c, m in COMPONENTS.items():
        ex.add_local_slave(cosim.CosimSlave.CosimLocalSlave(fmu_path=str(fmu_file(m, 2)), instance_name=c))
    idx = {c: ex.slave_index_from_instance_name(c) for c in COMPONENTS}
    for src, dst in CONNECTIONS:
        (a, av), (b, bv) = src.split("."), dst.split(".")
        assert ex.connect_real_variables(idx[a], vr[a][av], idx[b], vr[b][bv]) == 0
    observer = cosim.CosimObserver.CosimObserver.create_last_value()
    ex.add_observer(observer)
    rows = []
    for _ in range(n):
        assert ex.step()
        rows.append([observer.last_real_values(idx[c], [vr[c][v]])[0] for c, v in (x.split(".") for x in SIGNALS)])
    out["libcosim, FMI 2.0"] = np.array(rows)
    return out


@pytest.mark.parametrize("ratio", [2, 5])
def test_ecos_and_libcosim_at_several_ts_give_the_fmpy_numbers_within_1_percent(ecos, cosim, vrs, tmp_path, ratio):
    """h = 2 Ts and 5 Ts with Ts = 1 ms (issue 11): each engine's MAE and max |e| within 1 % of
    an fmpy master coupling the FMUs the same way (Jacobi, u one step later than in the
    sequential loop of keso_asmc/paper/commstep.py), and no end-stop contact."""
    h, n = ratio * 1e-3, 5 * 1000 // ratio
    fmpy_rows = jacobi(tmp_path, 2, t_of=lambda k: k * h, h_of=lambda k: h, n=n)
    mae, max_e = tracking(fmpy_rows)
    print(f"\nh = {ratio} Ts: fmpy (Jacobi) MAE {mae * 1e3:.4f} mm, max |e| {max_e * 1e3:.3f} mm")
    # The table of docs/src/guide/communication-step.md ("Other engines") shows these rows.
    rows_of_page = [f"| {ratio} Ts | fmpy, Jacobi, FMI 2.0 | {mae * 1e3:.4f} | {max_e * 1e3:.3f} |"]
    for engine, rows in engine_runs_at(ecos, cosim, vrs, ratio).items():
        m, x = tracking(rows)
        print(f"h = {ratio} Ts: {engine}: MAE {m * 1e3:.4f} mm, max |e| {x * 1e3:.3f} mm")
        rows_of_page.append(f"| {ratio} Ts | {engine} | {m * 1e3:.4f} | {x * 1e3:.3f} |")
        assert m == pytest.approx(mae, rel=0.01), engine
        assert x == pytest.approx(max_e, rel=0.01), engine
        assert np.max(np.abs(rows[:, SIGNALS.index("plant.x")] - 0.5)) < 0.6, engine
    page = (pathlib.Path(__file__).resolve().parent.parent / "docs" / "src" / "guide" / "communication-step.md").read_text()
    for row in rows_of_page:
        assert row in page, f"communication-step.md lacks (or has a stale) row: {row}"
