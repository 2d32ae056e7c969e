"""Bad input gives a clear message before any task runs; the .ssv is valid SSP 1.0; the three
engines agree on one run."""
import numpy as np
import pytest
from lxml import etree

from keso_asmc.tuner import engines, loop, outputs, study
from keso_asmc.tuner.evaluate import Task, run_task


def test_an_ssp_that_does_not_load_is_named_with_the_reason(tmp_path, dist):
    bad = tmp_path / "broken.ssp"
    bad.write_bytes(b"not a zip")
    with pytest.raises(study.StudyError, match=r"broken.ssp: not a loadable SSP \(BadZipFile"):
        study.load_study(None, {"ssp": str(bad)})
    with pytest.raises(study.StudyError, match="no such SSP file"):
        study.load_study(None, {"ssp": str(tmp_path / "absent.ssp")})


def test_an_fmu_that_does_not_load_is_named(tmp_path, dist):
    bad = tmp_path / "Plant.fmu"
    bad.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(study.StudyError, match=r"Plant.fmu: not a loadable FMU"):
        study.load_study(None, {"fmus": {"controller": str(dist / "KesoAsmc.fmu"), "plant": str(bad),
                                         "reference": str(dist / "TrapezoidReference.fmu")}})


def test_an_unknown_parameter_name_is_refused_with_a_hint(dist):
    with pytest.raises(study.StudyError, match=r"component 'controller' has no variable 'Lambda' \(did you mean 'lambda'\?\)"):
        study.load_study(None, {"tune": {"Lambda": "10:100:log"}})
    with pytest.raises(study.StudyError, match=r"controller\.u is a output Real, not a Real parameter"):
        study.load_study(None, {"tune": {"u": "1:2"}})


@pytest.mark.parametrize("rng,msg", [("100:10", "is empty"), ("5:5", "is empty"),
                                     ("0:10:log", "log-scale range needs low > 0"),
                                     ("a:b", "is not LOW:HIGH")])
def test_an_empty_or_malformed_range_is_refused(dist, rng, msg):
    with pytest.raises(study.StudyError, match=msg):
        study.load_study(None, {"tune": {"lambda": rng}})


def test_a_bad_variation_file_is_refused(dist, tmp_path):
    cfg = study.load_study(None, {})
    p = tmp_path / "v.toml"
    p.write_text('[vary.m]\nparameter = "plantMass"\ndist = "uniform"\nlow = 1.0\nhigh = 2.0\n')
    with pytest.raises(study.StudyError, match="has no parameter 'plantMass'"):
        study.load_variations(str(p), cfg)
    p.write_text('[vary.m]\nparameter = "loadMass"\ndist = "normal"\nmean = 1.0\n')
    with pytest.raises(study.StudyError, match="a normal needs mean, std"):
        study.load_variations(str(p), cfg)


def test_variations_are_seeded_per_sample_and_scale_the_loop_values(dist, tmp_path):
    cfg = study.load_study(None, {})
    p = tmp_path / "v.toml"
    p.write_text('seed = 3\n[vary.friction]\nscale = ["coulombFriction", "staticFriction"]\n'
                 'dist = "uniform"\nlow = 0.5\nhigh = 2.0\n')
    var = study.load_variations(str(p), cfg)
    a, b = var.draw(cfg, 4), var.draw(cfg, 6)
    assert a == b[:4]  # sample i does not depend on n
    coulomb, static = (float(cfg.value_of(cfg.plant, n)) for n in ("coulombFriction", "staticFriction"))
    assert coulomb > 0 and static > coulomb  # the loop's values (the plant FMU's start values)
    for values, plant in a:
        f = values["friction"]
        assert 0.5 <= f <= 2.0
        assert plant["coulombFriction"] == pytest.approx(coulomb * f)
        assert plant["staticFriction"] == pytest.approx(static * f)


def test_family_members_take_turns_and_their_values_are_what_the_factors_scale(dist, tmp_path):
    cfg = study.load_study(None, {})
    p = tmp_path / "v.toml"
    p.write_text('[members.default]\n[members.heavy]\ncarriageMass = 900.0\n'
                 '[vary.mass]\nscale = ["carriageMass"]\ndist = "uniform"\nlow = 0.7\nhigh = 1.3\n')
    var = study.load_variations(str(p), cfg)
    draws = var.draw(cfg, 4)
    assert [v["member"] for v, _ in draws] == ["default", "heavy", "default", "heavy"]
    base = float(cfg.value_of(cfg.plant, "carriageMass"))
    for values, plant in draws:
        member_mass = 900.0 if values["member"] == "heavy" else base
        assert plant["carriageMass"] == pytest.approx(member_mass * values["mass"])
    p.write_text('[members.bad]\nplantMass = 1.0\n')
    with pytest.raises(study.StudyError, match="members.bad.plantMass"):
        study.load_variations(str(p), cfg)


def test_the_ssv_is_valid_ssp_1_0_and_the_validator_can_fail(tmp_path):
    p = outputs.write_ssv(str(tmp_path / "best.ssv"), {"lambda": 42.5, "R": 1e-9})
    outputs.validate_ssv(p)
    doc = etree.parse(p)
    ns = {"ssv": outputs.SSV_NS}
    assert [(e.get("name"), float(e[0].get("value"))) for e in doc.findall(".//ssv:Parameter", ns)] == [
        ("lambda", 42.5), ("R", 1e-9)]
    broken = tmp_path / "broken.ssv"
    broken.write_text(open(p).read().replace('version="1.0" ', ""))  # version is required
    with pytest.raises(ValueError, match="not valid against SystemStructureParameterValues.xsd"):
        outputs.validate_ssv(str(broken))


def test_the_engines_agree_on_the_ssp_loop(dist):
    """ecos (its CSV writer keeps 6 decimals: 1 um), libcosim and fmpy: the same Jacobi coupling."""
    cfg = study.load_study(None, {"stop_time": 1.0})
    sig = list(cfg.signals.values())
    runs = {e: engines.run(cfg.loop, e, cfg.start_for({"lambda": 55.0}), 1.0, sig) for e in ("ecos", "libcosim", "fmpy")}
    x = {e: r["plant.x"] for e, r in runs.items()}
    assert len(x["ecos"]) == len(x["libcosim"]) == len(x["fmpy"]) == 1000
    assert np.max(np.abs(x["libcosim"] - x["fmpy"])) < 1e-12
    assert np.max(np.abs(x["ecos"] - x["fmpy"])) <= 5.1e-7
    assert np.ptp(x["fmpy"]) > 0.05  # it moved
    default = engines.run(cfg.loop, "libcosim", cfg.start_for({}), 1.0, sig)["plant.x"]
    assert not np.allclose(default, x["libcosim"], atol=1e-9)  # lambda reached the controller


def test_every_engine_sets_an_fmi2_enumeration_and_applies_the_ssp_values(dist, tmp_path):
    """libcosim and ecos drop FMI 2.0 Enumeration variables: controllerKind = SMC reaches the
    controller through its Integer override in all three engines. And a value edited in the SSP's
    parameter set (surfacePerMode: the default lambda = 0 takes lambda = surfacePerMode
    sqrt(-a1) from the nominal model), which ecos applies only when given the set's name, reaches it in
    all three, as fmpy's run shows."""
    import zipfile

    def x(cfg, start):
        runs = {e: engines.run(cfg.loop, e, cfg.start_for(start), 1.0, ["plant.x"])["plant.x"]
                for e in ("ecos", "libcosim", "fmpy")}
        assert np.max(np.abs(runs["libcosim"] - runs["fmpy"])) < 1e-12
        assert np.max(np.abs(runs["ecos"] - runs["fmpy"])) <= 5.1e-7
        return runs["fmpy"]

    cfg = study.load_study(None, {"stop_time": 1.0})
    default = x(cfg, {})
    assert not np.allclose(x(cfg, {"controllerKind": 2}), default, atol=1e-6)  # SMC = 2 (KesoAsmc.toml)
    edited = tmp_path / "surface.ssp"
    new = 1.5 * float(cfg.loop.ssp_parameters["controller"]["surfacePerMode"])
    with zipfile.ZipFile(dist / "KesoAsmcLoop.ssp") as src, zipfile.ZipFile(edited, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "SystemStructure.ssd":
                ssd = etree.fromstring(data)
                (p,) = ssd.iterfind(".//ssd:Component[@name='controller']//ssv:Parameter[@name='surfacePerMode']/ssv:Real",
                                    loop.NS)
                p.set("value", repr(new))
                data = etree.tostring(ssd, xml_declaration=True, encoding="UTF-8")
            dst.writestr(name, data)
    lam = study.load_study(None, {"stop_time": 1.0, "ssp": str(edited)})
    assert not np.allclose(x(lam, {}), default, atol=1e-6)
    assert np.array_equal(x(lam, {}), x(cfg, {"surfacePerMode": new}))


def test_fmi3_fmus_given_as_files_run_in_ecos(dist):
    cfg = study.load_study(None, {"fmus": {"controller": str(dist / "KesoAsmc.fmu"), "plant": str(dist / "EhaPlant.fmu"),
                                           "reference": str(dist / "TrapezoidReference.fmu")}, "stop_time": 1.0})
    assert cfg.engine == "ecos" and cfg.loop.fmi_version == 3
    (task,) = [Task("t0-v0", cfg.engine, cfg.start_for({}), 1.0, cfg.signals, {"u_max": 15.0, "k_max": 8000.0,
                                                                                "position_limits": (-0.1, 1.1)})]
    m = run_task(cfg.loop, task)["metrics"]
    assert 0 < m["MAE"] < 5 and m["max_u"] <= 15.0 and not m["endstop"]


def test_a_csv_reference_replaces_the_reference_fmu(dist, tmp_path):
    """The trapezoid sampled into a CSV (fmpy feeds it; the native engines cannot): the same
    tracking as with the reference FMU."""
    ref = study.load_study(None, {"stop_time": 2.0})
    rec = engines.run(ref.loop, "fmpy", {}, 2.0, ["reference.x_ref", "reference.dx_ref", "reference.ddx_ref"])
    csv = tmp_path / "ref.csv"
    with open(csv, "w") as f:
        f.write("time,x_ref,dx_ref,ddx_ref\n")
        for k in range(2000):
            f.write(f"{k * 1e-3!r},{float(rec['reference.x_ref'][k])!r},{float(rec['reference.dx_ref'][k])!r},{float(rec['reference.ddx_ref'][k])!r}\n")
    fm = {"controller": str(dist / "KesoAsmc-fmi2.fmu"), "plant": str(dist / "EhaPlant-fmi2.fmu")}
    cfg = study.load_study(None, {"fmus": fm, "reference_csv": str(csv), "stop_time": 2.0})
    assert cfg.engine == "fmpy" and cfg.signals["reference"] == "controller.x_ref"
    lim = {"u_max": 15.0, "k_max": 8000.0, "position_limits": (-0.1, 1.1)}
    with_csv = run_task(cfg.loop, Task("a", "fmpy", {}, 2.0, cfg.signals, lim, reference=cfg.reference))["metrics"]
    with_fmu = run_task(ref.loop, Task("b", "ecos", {}, 2.0, ref.signals, lim))["metrics"]
    assert with_csv["MAE"] == pytest.approx(with_fmu["MAE"], rel=0.05)
    assert with_csv["MAE"] > 0.01


def test_the_cli_reports_bad_input_in_one_line_before_starting_a_cluster(dist, tmp_path):
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    r = subprocess.run([sys.executable, "-m", "keso_asmc.tuner", "tune", "--param", "k_max=9000:100", "--out", str(tmp_path)],
                       cwd=root, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip() == "error: parameter 'k_max': the range [9000.0, 100.0] is empty (low must be below high)"
    assert not (tmp_path / "study.db").exists()
