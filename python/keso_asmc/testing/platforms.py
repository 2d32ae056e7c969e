"""The C smoke harness fmu-tests/smoke/fmu_loop.c and where each platform's binary is in an FMU
(fmu-tests/test_platforms.py and the golden fingerprints)."""
import pathlib

from ..fmus import ROOT

HARNESS = ROOT / "fmu-tests" / "smoke" / "fmu_loop.c"
STEPS = 5000  # one 5 s cycle of the reference: rope pick-up and landing included
MODELS = ("TrapezoidReference", "KesoAsmc", "EhaPlant")
# Variables the harness reads and writes, in its argument order.
LOOP_VARIABLES = {"TrapezoidReference": ("x_ref",), "KesoAsmc": ("x_ref", "y", "u"), "EhaPlant": ("u", "y", "x")}
# platform -> (folder in FMI 3.0, folder in FMI 2.0 or None, binary suffix)
PLATFORMS = {
    "x86_64-linux": ("x86_64-linux", "linux64", ".so"),
    "x86_64-windows": ("x86_64-windows", "win64", ".dll"),
    "aarch64-linux": ("aarch64-linux", None, ".so"),
}
VERSIONS = {"fmi3": "", "fmi2": "-fmi2"}  # archive name suffix per FMI version
# The C compiler of the harness and how to run it, per platform.
COMPILERS = {"x86_64-linux": "gcc", "x86_64-windows": "x86_64-w64-mingw32-gcc", "aarch64-linux": "aarch64-linux-gnu-gcc"}


def folder(platform, version):
    f3, f2, _ = PLATFORMS[platform]
    return f3 if version == "fmi3" else f2


def binary_in(unzipdir, model, platform, version):
    return pathlib.Path(unzipdir) / "binaries" / folder(platform, version) / (model + PLATFORMS[platform][2])


def loop_arguments(unzip_root, binaries=None, version="fmi3", platform="x86_64-linux"):
    """fmu_loop's arguments for the FMUs of dist/, unzipped under `unzip_root`: the version, STEPS,
    then per model its binary, its token and the value references of LOOP_VARIABLES.
    `binaries` maps a model to what replaces its binary's path (the harness's "c-library").
    Raises FileNotFoundError for an FMU that is not built."""
    from fmpy import extract, read_model_description

    args = [version, str(STEPS)]
    for model in MODELS:
        fmu = ROOT / "dist" / f"{model}{VERSIONS[version]}.fmu"
        if not fmu.exists():
            raise FileNotFoundError(f"{fmu} missing: build the FMUs first (cargo run -p xtask -- fmu)")
        d = extract(str(fmu), unzipdir=str(pathlib.Path(unzip_root) / model))
        md = read_model_description(str(fmu))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        binary = (binaries or {}).get(model) or str(binary_in(d, model, platform, version))
        args += [binary, md.guid] + [str(vr[name]) for name in LOOP_VARIABLES[model]]
    return args
