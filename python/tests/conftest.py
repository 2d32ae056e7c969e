"""Fixtures of the tuner's tests: the FMUs from dist/ ($KESO_ASMC_DIST overrides), a small
study file, and one LocalCluster of 2 workers shared by the module's tests."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIST = pathlib.Path(os.environ.get("KESO_ASMC_DIST", ROOT / "dist"))
NEEDED = ["KesoAsmcLoop.ssp", "KesoAsmc.fmu", "EhaPlant.fmu", "TrapezoidReference.fmu",
          "KesoAsmc-fmi2.fmu", "EhaPlant-fmi2.fmu", "TrapezoidReference-fmi2.fmu"]


@pytest.fixture(scope="session")
def dist():
    missing = [n for n in NEEDED if not (DIST / n).exists()]
    if missing:
        pytest.skip(f"{DIST} lacks {', '.join(missing)}: build them with "
                    "`cargo run --release -p xtask -- fmu --native-only` (or set KESO_ASMC_DIST)")
    return DIST


SMALL = """
[loop]
ssp = "{ssp}"
stop_time = 1.0
[tune]
lambda = {{ low = 10.0, high = 150.0, log = true }}
R = {{ low = 1e-11, high = 1e-7, log = true }}
boundaryLayer = {{ low = 0.05, high = 5.0, log = true }}
[optimizer]
seed = 7
trials = 8
batch = 2
timeout = 60.0
{extra}
"""


@pytest.fixture
def small_study(dist, tmp_path):
    """Writes a study TOML (8 trials of 1 s, batch 2) with optional extra TOML; returns its path."""
    def make(extra="", name="study.toml", **loop):
        text = SMALL.format(ssp=loop.get("ssp", dist / "KesoAsmcLoop.ssp"), extra=extra)
        p = tmp_path / name
        p.write_text(text)
        return str(p)
    return make


@pytest.fixture(scope="session")
def quickstart():
    """examples/quickstart.py as a module (it is a script, not part of the package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("quickstart", ROOT / "examples" / "quickstart.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def foreign_plant_fmu() -> str:
    """The foreign plant FMU (FMI 3.0, other names and units than EhaPlant; see
    foreign/PressCylinder.py), built by pythonfmu3 once per source into
    <temp>/keso-asmc-foreign-plant/."""
    from foreign.build import build_foreign_plant

    return build_foreign_plant()


@pytest.fixture(scope="module")
def runner(dist):
    from keso_asmc.tuner.cluster import Runner

    r = Runner(None, workers=2)
    yield r
    r.close()


@pytest.fixture(scope="session")
def paper_results():
    """Every run of the main job (`all`: IV.B-IV.D and the start offset), once per session, for
    the tests of the report's figures and of its HTML version."""
    from keso_asmc.cosim import run_all
    from keso_asmc.fmus import MissingFmu
    from keso_asmc.paper.experiments import specs_for

    try:
        return run_all(specs_for("all"), jobs=2, progress=lambda line: None)
    except MissingFmu as exc:
        pytest.skip(str(exc))
