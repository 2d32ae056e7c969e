#!/usr/bin/env bash
# The main job: build the FMUs (dist/), then co-simulate them with fmpy to reproduce the paper's
# Section IV (IV.B observers, IV.C switching gain, IV.D closed loop; `all`, about half a minute
# on 2 cores) and write out/report.md with its figures.
# Usage: ./scripts/run.sh [observers|switching|closed-loop|all]   (default: all)
# Needs: cargo, libclang (bindgen of the FMI headers), python3 with venv.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
experiment=${1:-all}

# The experiments load the native binaries only, so the main job skips the Windows and aarch64
# cross builds (minutes on a fresh machine) unless NATIVE_ONLY=0 asks for every platform.
NATIVE_ONLY=${NATIVE_ONLY:-1} cargo run --quiet --release -p xtask -- fmu

venv=${VENV:-.venv}
case "$venv" in /*) ;; *) venv="$root/$venv" ;; esac
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
# Pinned versions; a no-op when they are already installed (an older venv may lack matplotlib).
"$venv/bin/pip" install --quiet --disable-pip-version-check -r fmu-tests/requirements.txt

mkdir -p out
(cd fmu-tests && "$venv/bin/python" -m eha_experiments "$experiment" --out "$root/out")
echo "report: $root/out/report.md"
