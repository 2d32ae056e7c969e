"""Every FMU of the project by model name: dist/<Name>.fmu, or $<NAME>_FMU (fmu-tests/conftest.py's
`packaged` fixture and the golden fingerprints)."""
import os
import pathlib

from fmpy import read_model_description

from ..fmus import ROOT


class Packaged:
    """One packaged FMU: archive path, extraction directory, model description, vr by name."""

    def __init__(self, name, path, unzipdir):
        self.name = name
        self.path = str(path)
        self.unzipdir = unzipdir
        self.md = read_model_description(self.path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}


def fmu_archive(name):
    env = "".join("_" + c if c.isupper() and i else c for i, c in enumerate(name)).upper() + "_FMU"
    return pathlib.Path(os.environ.get(env, ROOT / "dist" / f"{name}.fmu"))
