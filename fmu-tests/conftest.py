"""Shared fixtures: the packaged FMU (dist/KesoAsmc.fmu, or $KESO_ASMC_FMU), extracted once."""
import os
import pathlib

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU = pathlib.Path(os.environ.get("KESO_ASMC_FMU", ROOT / "dist" / "KesoAsmc.fmu"))


@pytest.fixture(scope="session")
def fmu_path():
    if not FMU.exists():
        pytest.fail(f"{FMU} missing: build it with `cargo run -p xtask -- fmu`")
    return str(FMU)


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory):
    return extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("fmu")))


@pytest.fixture(scope="session")
def md(fmu_path):
    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def vr(md):
    return {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture
def new_instance(md, unzipdir):
    """Factory of instantiated FMU3Slave objects, freed after the test."""
    made = []

    def make(name="kesoasmc", logMessage=None, loggingOn=False):
        f = FMU3Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        f.instantiate(loggingOn=loggingOn, logMessage=logMessage)
        made.append(f)
        return f

    yield make
    for f in made:
        f.freeInstance()
