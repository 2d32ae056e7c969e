#!/usr/bin/env python3
"""The wall time of the README's two commands on a fresh clone, as the README states it.

    .venv/bin/python scripts/walltimes.py --measure   # clone HEAD twice, time each command, write the JSON and the README block
    .venv/bin/python scripts/walltimes.py --check     # the README block is what the JSON renders to (no run)
    .venv/bin/python scripts/walltimes.py --render    # rewrite the README block from the JSON

--measure clones the current commit into a temporary directory once per command, each with
nothing prepared: no target/ (every crate and FMU built from scratch, mdBook fetched), no
.venv and no pip cache, an empty CARGO_HOME (the crate registry fetched, cargo-fuzz installed
by the command itself) and a PATH without this machine's cargo tools (only the toolchain's
proxies). Then
`./scripts/run.sh`, resp. `NATIVE_ONLY=0 ./scripts/test.sh` (what `.ci/run` calls), with the
wall time of each. What it cannot take away is recorded instead: the Debian packages that were
already installed (the commands install them with apt-get when missing).
"""
from __future__ import annotations

import datetime
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

from keso_asmc.docgen.machine import cpu_model

from keso_asmc.docgen import Block, replace

ROOT = pathlib.Path(__file__).resolve().parent.parent
JSON = ROOT / "docs" / "src" / "developer" / "wall-times.json"
README = ROOT / "README.md"
COMMAND = ".venv/bin/python scripts/walltimes.py"
COMMANDS = [("run", "./scripts/run.sh", {}), ("test", "./scripts/test.sh", {"NATIVE_ONLY": "0"})]
TOOLCHAIN = ["cargo", "rustc", "rustup", "rustdoc", "rustfmt", "cargo-fmt", "cargo-clippy", "clippy-driver"]


def debian_packages() -> list[str]:
    """The packages scripts/setup.sh would install, all of them (base, test and cross)."""
    text = (ROOT / "scripts" / "setup.sh").read_text()
    pkgs = []
    for var in ("SETUP_BASE", "SETUP_TEST", "SETUP_CROSS"):
        line = next(x for x in text.splitlines() if x.startswith(var + "="))
        pkgs += line.split("=", 1)[1].strip().strip('"').split()
    return pkgs


def installed(pkg: str) -> bool:
    return subprocess.run(["dpkg", "-s", pkg], capture_output=True).returncode == 0


def fresh_env(home: pathlib.Path) -> dict:
    cargo_bin = pathlib.Path(os.environ.get("CARGO_HOME", pathlib.Path.home() / ".cargo")) / "bin"
    bindir = home / "bin"
    bindir.mkdir(parents=True)
    for tool in TOOLCHAIN:
        if (cargo_bin / tool).exists():
            (bindir / tool).symlink_to(cargo_bin / tool)
    path = [str(bindir)] + [p for p in os.environ["PATH"].split(":") if pathlib.Path(p) != cargo_bin]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CARGO", "VIRTUAL_ENV", "RUSTFLAGS"))}
    # A fresh machine has no pip or other user caches either.
    env.update(PATH=":".join(path), CARGO_HOME=str(home / "cargo-home"), XDG_CACHE_HOME=str(home / "cache"),
               PIP_CACHE_DIR=str(home / "cache" / "pip"),
               RUSTUP_HOME=os.environ.get("RUSTUP_HOME", str(pathlib.Path.home() / ".rustup")))
    env.pop("PYTHONPATH", None)
    return env


def measure() -> dict:
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                            check=True).stdout.strip()
    if subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT, capture_output=True,
                      text=True).stdout.strip():
        print("note: the work tree has uncommitted changes; the clone measures the commit", commit[:10])
    out = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
           "cpu": cpu_model(), "cores": os.cpu_count(), "commit": commit,
           "preinstalled_debian_packages": [p for p in debian_packages() if installed(p)],
           "load_before": round(os.getloadavg()[0], 1), "commands": {}}
    for name, cmd, extra in COMMANDS:
        with tempfile.TemporaryDirectory(prefix=f"fresh-{name}-") as tmp:
            tmp = pathlib.Path(tmp)
            clone = tmp / "clone"
            subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)], check=True)
            subprocess.run(["git", "checkout", "--quiet", commit], cwd=clone, check=True)
            env = {**fresh_env(tmp / "home"), **extra}
            log = tmp / "log.txt"
            print(f"{name}: {cmd} in {clone} (log {log}) ...", flush=True)
            t0 = time.monotonic()
            with open(log, "w") as f:
                rc = subprocess.run(cmd, cwd=clone, env=env, shell=True, stdout=f, stderr=subprocess.STDOUT).returncode
            seconds = time.monotonic() - t0
            print(f"{name}: exit {rc} after {seconds:.0f} s")
            if rc != 0:
                keep = ROOT / "target" / f"walltimes-{name}.log"
                keep.parent.mkdir(exist_ok=True)
                shutil.copy(log, keep)
                sys.exit(f"{cmd} failed on the fresh clone (exit {rc}); its log: {keep}")
            out["commands"][name] = {"command": (" ".join(f"{k}={v}" for k, v in extra.items()) + " " + cmd).strip(),
                                     "seconds": round(seconds, 1)}
    out["load_after"] = round(os.getloadavg()[0], 1)
    return out


def minutes(s: float) -> str:
    m, sec = divmod(int(round(s)), 60)
    return f"{m} min {sec:02d} s"


def render(d: dict) -> str:
    run, test = d["commands"]["run"], d["commands"]["test"]
    pre = d["preinstalled_debian_packages"]
    return (f"Wall time on a fresh clone with nothing built, no venv, an empty `CARGO_HOME` and no cargo tools, "
            f"measured {d['date']} on {d['cpu']} ({d['cores']} cores) at commit `{d['commit'][:10]}` by "
            f"`.venv/bin/python scripts/walltimes.py --measure`: `./scripts/run.sh` **{minutes(run['seconds'])}**, "
            f"`{test['command']}` (as `.ci/run`) **{minutes(test['seconds'])}**. "
            + (f"The Debian packages were already installed on that machine ({len(pre)} of the "
               f"{len(debian_packages())} that the set-up installs when missing), so their download and "
               "installation is not in these times." if pre else "Every Debian package was installed by the commands."))


def rendered_readme(text: str, d: dict) -> str:
    return replace(text, Block(README, "wall times", render(d), f"{COMMAND} --measure", "--check"))


def main(argv: list[str]) -> int:
    mode = argv[0] if argv else "--check"
    if mode == "--measure":
        d = measure()
        JSON.write_text(json.dumps(d, indent=1) + "\n")
    elif mode in ("--check", "--render"):
        d = json.loads(JSON.read_text())
    else:
        print(__doc__)
        return 2
    text = README.read_text()
    new = rendered_readme(text, d)
    if mode == "--check":
        if new != text:
            print(f"{README}: the wall-time block is not what {JSON} renders to: run `.venv/bin/python scripts/walltimes.py --render`",
                  file=sys.stderr)
            return 1
        return 0
    README.write_text(new)
    print(render(d))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
