"""Every Linux binary in every FMU loads on an old glibc: it needs glibc's own libraries only
(no libgcc_s, libstdc++ or other runtime: the FMI standard recommends linking such runtimes
statically) and no glibc symbol version above 2.17 (the manylinux2014 baseline: RHEL/CentOS
7 and later, Ubuntu 14.04 and later, most HPC clusters). Read with binutils' readelf,
independent of the packaging's own check (xtask/src/cross.rs: check_linux_runtime)."""
import pathlib
import re
import shutil
import subprocess
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
MAX_GLIBC = (2, 17)
GLIBC_LIBRARIES = {"libc.so.6", "libm.so.6", "libdl.so.2", "libpthread.so.0", "librt.so.1",
                   "ld-linux-x86-64.so.2", "ld-linux-aarch64.so.1"}
FMUS = sorted(DIST.glob("*.fmu"))


def linux_binaries(fmu):
    with zipfile.ZipFile(fmu) as z:
        return [n for n in z.namelist() if n.startswith("binaries/") and n.endswith(".so")]


@pytest.mark.skipif(shutil.which("readelf") is None, reason="readelf (binutils) not installed")
@pytest.mark.parametrize("fmu", FMUS, ids=[f.name for f in FMUS])
def test_every_linux_binary_needs_only_glibc_up_to_2_17(fmu, tmp_path):
    names = linux_binaries(fmu)
    assert names, f"{fmu.name} has no Linux binary"
    for name in names:
        so = tmp_path / name.replace("/", "_")
        so.write_bytes(zipfile.ZipFile(fmu).read(name))
        text = subprocess.run(["readelf", "-d", "-V", "-W", str(so)], check=True, capture_output=True,
                              text=True).stdout
        needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", text))
        assert needed, f"{name}: no NEEDED entries read"
        assert needed <= GLIBC_LIBRARIES, f"{fmu.name} {name} needs {sorted(needed - GLIBC_LIBRARIES)}"
        versions = {tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_(\d+\.\d+)", text)}
        assert versions, f"{name}: no GLIBC versions read"
        newest = max(versions)
        assert newest <= MAX_GLIBC, f"{fmu.name} {name} needs GLIBC_{newest[0]}.{newest[1]}"
