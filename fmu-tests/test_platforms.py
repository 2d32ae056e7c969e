"""The platform binaries inside every FMU (issue 6): x86_64 Linux, x86_64 Windows and aarch64
Linux for FMI 3.0 (binaries/x86_64-linux, x86_64-windows, aarch64-linux), x86_64 Linux and
Windows for FMI 2.0 (binaries/linux64, win64).

Each binary is really loaded: fmu-tests/smoke/fmu_loop.c, compiled with gcc, mingw-w64 and
aarch64-linux-gnu-gcc, loads the three FMUs of one FMI version from the extracted archives
(dlopen / LoadLibrary), runs the closed loop reference -> controller -> plant through the
fmi3 (or fmi2) functions, and prints every sample bit-exactly. The Windows run goes through
wine, the aarch64 run through qemu-aarch64; both are compared with the Linux run. The export
and import tables are read with the cross binutils (independent of xtask's own check).

NATIVE_ONLY=1 (the packaging then builds the Linux binary only) skips this module.
"""
import os
import pathlib
import shutil
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description

from keso_asmc.testing.platforms import HARNESS, STEPS, MODELS, LOOP_VARIABLES, PLATFORMS, VERSIONS, COMPILERS, folder, binary_in

ROOT = pathlib.Path(__file__).resolve().parent.parent

if os.environ.get("NATIVE_ONLY", "0") not in ("", "0"):
    pytest.skip("NATIVE_ONLY set: the FMUs carry the native binary only", allow_module_level=True)


WINDOWS_SYSTEM_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "ucrtbase.dll", "advapi32.dll", "bcrypt.dll",
    "bcryptprimitives.dll", "userenv.dll", "ws2_32.dll",
}
EXPORTS = {"fmi3": ("fmi3", 75, set()), "fmi2": ("fmi2", 44, set())}


def archive(model, version):
    return ROOT / "dist" / f"{model}{VERSIONS[version]}.fmu"


def cases():
    """(platform, version) for every binary an FMU of that version should carry."""
    return [(p, v) for v in VERSIONS for p in PLATFORMS if folder(p, v) is not None]


def require_version(version):
    if version == "fmi2" and not archive("KesoAsmc", "fmi2").exists():
        pytest.skip("no FMI 2.0 FMUs packaged (dist/*-fmi2.fmu)")


@pytest.fixture(scope="session")
def extracted(tmp_path_factory):
    """extracted(model, version) -> (unzip dir, model description), once per session."""
    cache = {}

    def get(model, version):
        if (model, version) not in cache:
            path = archive(model, version)
            if not path.exists():
                pytest.fail(f"{path} missing: build it with `cargo run -p xtask -- fmu`")
            d = extract(str(path), unzipdir=str(tmp_path_factory.mktemp(f"{model}{version}")))
            cache[model, version] = (d, read_model_description(str(path)))
        return cache[model, version]

    return get


def tool(*names):
    """The first of `names` on PATH."""
    for name in names:
        path = shutil.which(name)
        if path is not None:
            return path
    pytest.fail(f"{' or '.join(names)} not installed (Debian packages: see .ci/run)")


@pytest.fixture(scope="session")
def harness(tmp_path_factory):
    """harness(platform) -> path of fmu_loop compiled for it."""
    out = tmp_path_factory.mktemp("harness")
    cache = {}

    def get(platform):
        if platform not in cache:
            exe = out / ("fmu_loop.exe" if platform == "x86_64-windows" else f"fmu_loop-{platform}")
            cmd = [tool(COMPILERS[platform]), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror",
                   "-o", str(exe), str(HARNESS)]
            if platform != "x86_64-windows":
                cmd.append("-ldl")
            subprocess.run(cmd, check=True)
            cache[platform] = exe
        return cache[platform]

    return get


def wine_env():
    env = dict(os.environ)
    # A persistent prefix next to the cross builds: created once (the slow part of wine's start).
    env.setdefault("WINEPREFIX", str(ROOT / "target" / "cross" / "wineprefix"))
    env["WINEDEBUG"] = "-all"
    env["WINEDLLOVERRIDES"] = "mscoree,mshtml="  # no Mono / Gecko installer dialogs
    env.pop("DISPLAY", None)
    return env


def command(platform, exe):
    if platform == "x86_64-windows":
        return [tool("wine", "wine64"), str(exe)], wine_env(), lambda p: "Z:" + str(p).replace("/", "\\")
    if platform == "aarch64-linux":
        return [tool("qemu-aarch64"), "-L", "/usr/aarch64-linux-gnu", str(exe)], None, str
    return [str(exe)], None, str


RUN_TIMES = {}


@pytest.fixture(scope="session")
def closed_loop(extracted, harness):
    """closed_loop(platform, version) -> array (STEPS, 4) of x_ref, y, u, x from that binary."""
    cache = {}

    def get(platform, version):
        if (platform, version) not in cache:
            cmd, env, host_path = command(platform, harness(platform))
            args = [version, str(STEPS)]
            for model in MODELS:
                d, md = extracted(model, version)
                vr = {v.name: v.valueReference for v in md.modelVariables}
                args += [host_path(binary_in(d, model, platform, version)), md.guid]
                args += [str(vr[name]) for name in LOOP_VARIABLES[model]]
            t0 = time.monotonic()
            r = subprocess.run(cmd + args, capture_output=True, text=True, env=env, timeout=600)
            RUN_TIMES[platform, version] = time.monotonic() - t0
            assert r.returncode == 0, f"{platform} {version}: exit {r.returncode}\n{r.stderr[-3000:]}"
            rows = [line.split() for line in r.stdout.splitlines()]
            assert len(rows) == STEPS and all(int(row[0]) == k for k, row in enumerate(rows)), r.stdout[-500:]
            bits = np.array([[int(h, 16) for h in row[1:]] for row in rows], dtype=np.uint64)
            cache[platform, version] = bits.view(np.float64)
            print(f"\n{platform} {version}: closed loop of {STEPS} steps in {RUN_TIMES[platform, version]:.1f} s",
                  file=sys.stderr)
        return cache[platform, version]

    return get


# ----------------------------------------------------------------------------------------
# The archives
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_every_fmu_carries_exactly_the_binaries_of_its_platforms(model, version):
    require_version(version)
    names = zipfile.ZipFile(archive(model, version)).namelist()
    binaries = sorted(n for n in names if n.startswith("binaries/"))
    expected = sorted(f"binaries/{folder(p, version)}/{model}{PLATFORMS[p][2]}" for p, v in cases() if v == version)
    assert binaries == expected


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_fmpy_info_lists_the_linux_and_windows_platforms_and_validation_reports_nothing(model, version):
    """fmpy 0.3.32 knows linux64/win64 (and their FMI 3.0 tuples) but has no name for
    aarch64-linux, so `fmpy info` lists the two x86_64 platforms; aarch64 is checked above."""
    require_version(version)
    from fmpy.validation import validate_fmu

    path = archive(model, version)
    r = subprocess.run([sys.executable, "-m", "fmpy", "info", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    out = r.stdout
    platforms = next(line for line in out.splitlines() if line.strip().startswith("Platforms"))
    assert platforms.split(None, 1)[1].strip() == "linux64, win64", out
    assert validate_fmu(str(path)) == []


# ----------------------------------------------------------------------------------------
# Export and import tables, read with the cross binutils
# ----------------------------------------------------------------------------------------


def pe_exports_and_dlls(dll):
    out = subprocess.run([tool("x86_64-w64-mingw32-objdump"), "-p", str(dll)], capture_output=True,
                         text=True, check=True).stdout
    dlls = sorted({line.split(":", 1)[1].strip().lower() for line in out.splitlines() if "DLL Name:" in line})
    table = out.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    # lines like "\t[   0] fmi3CancelStep" (older binutils: "[   0] +base[   1]  0000 fmi3...")
    names = sorted(line.split()[-1] for line in table.splitlines() if line.strip().startswith("["))
    return names, dlls


def elf_exports(so, nm):
    out = subprocess.run([tool(nm), "-D", "--defined-only", str(so)], capture_output=True, text=True,
                         check=True).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if line.strip())


@pytest.mark.parametrize("platform,version", [c for c in cases() if c[0] != "x86_64-linux"])
@pytest.mark.parametrize("model", MODELS)
def test_the_cross_binary_exports_exactly_the_fmi_functions(extracted, model, platform, version):
    require_version(version)
    d, _ = extracted(model, version)
    path = binary_in(d, model, platform, version)
    if platform == "x86_64-windows":
        names, dlls = pe_exports_and_dlls(path)
        foreign = [x for x in dlls if x not in WINDOWS_SYSTEM_DLLS and not x.startswith("api-ms-win-")]
        assert not foreign, f"{path.name} needs non-system DLLs (mingw runtime?): {foreign}"
    else:
        names = elf_exports(path, "aarch64-linux-gnu-nm")
        header = subprocess.run([tool("aarch64-linux-gnu-readelf"), "-h", str(path)], capture_output=True,
                                text=True, check=True).stdout
        assert "AArch64" in header
    prefix, count, others = EXPORTS[version]
    assert [n for n in names if not n.startswith(prefix) and n not in others] == []
    assert len([n for n in names if n.startswith(prefix)]) == count


# ----------------------------------------------------------------------------------------
# Loading and running every binary
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("version", VERSIONS)
def test_the_linux_closed_loop_of_the_harness_tracks_the_reference(closed_loop, version):
    """The reference run the others are compared with is a working loop (bounds of
    test_plant_fmus.py's closed-loop test), not two harnesses agreeing on garbage."""
    require_version(version)
    s = closed_loop("x86_64-linux", version)
    x_ref, u, x = s[:, 0], s[:, 2], s[:, 3]
    err = x - x_ref
    assert np.all(np.isfinite(s))
    assert np.ptp(x_ref) > 0.99  # the reference moves 1 m
    assert np.max(np.abs(err)) < 7.5e-3
    assert np.sqrt(np.mean(err**2)) < 1.5e-3
    assert np.max(np.abs(u)) <= 15.0


@pytest.mark.parametrize("platform,version", [c for c in cases() if c[0] != "x86_64-linux"])
def test_the_cross_binaries_run_the_closed_loop_like_linux(closed_loop, platform, version):
    """Same Rust code, same IEEE doubles: the samples of the Windows (wine) and aarch64 (qemu)
    binaries must equal Linux's bit for bit."""
    require_version(version)
    linux = closed_loop("x86_64-linux", version)
    other = closed_loop(platform, version)
    assert other.shape == linux.shape
    scale = np.max(np.abs(linux), axis=0)  # per signal: x_ref, y, u, x
    deviation = np.max(np.abs(other - linux), axis=0) / scale
    identical = np.count_nonzero(other.view(np.uint64) == linux.view(np.uint64))
    print(f"\n{platform} {version}: {identical}/{linux.size} samples bit-identical to Linux, "
          f"max relative deviation {deviation.max():.1e}", file=sys.stderr)
    # Measured: every sample bit-identical on both (no FMA contraction in Rust, and libm's
    # results agree here). Any difference at all is a finding to look at before relaxing this.
    assert identical == linux.size, dict(zip(("x_ref", "y", "u", "x"), deviation))
