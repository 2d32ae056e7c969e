#!/usr/bin/env bash
# The main job: build the FMUs (dist/), then co-simulate them with fmpy to reproduce the paper's
# Section IV (IV.B observers, IV.C switching gain, IV.D closed loop; `all`, about half a minute
# on 2 cores) and write out/report.md with its figures.
# Usage: ./scripts/run.sh [observers|switching|closed-loop|startup|all|scenarios|pid-tune] [OPTIONS]
#        (default: all; OPTIONS go to `python -m keso_asmc.paper`, e.g. --scenario no-rope)
# Installs what it needs when missing (scripts/setup.sh: Debian packages, the venv).
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/setup.sh
root=$(pwd)
experiment=${1:-all}
shift || true

if [ "${NATIVE_ONLY:-1}" = 1 ]; then setup_system; else setup_system cross; fi

# The venv first: it holds the zig linker of the FMU build (xtask/requirements.txt) too.
setup_venv

# The experiments load the native binaries only, so the main job skips the Windows and aarch64
# cross builds (minutes on a fresh machine) unless NATIVE_ONLY=0 asks for every platform.
NATIVE_ONLY=${NATIVE_ONLY:-1} cargo run --quiet --release -p xtask -- fmu
if [ "${NATIVE_ONLY:-1}" = 1 ]; then
  echo "dist/: FMUs with the Linux x86_64 binary only. For Windows and aarch64 Linux too, and a"
  echo "bundle with checksums and licences (dist/release/): cargo run --release -p xtask -- release"
  echo "(cross toolchains: . scripts/setup.sh && setup_system cross)"
fi

mkdir -p out
"$venv/bin/python" -m keso_asmc.paper "$experiment" --out "$root/out" "$@"
echo "report: $root/out/report.md"
