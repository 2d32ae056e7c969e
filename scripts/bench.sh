#!/usr/bin/env bash
# The benchmark tables of docs/src/developer/benchmarks.md: builds the FMUs (native, release),
# the minimal C FMI binary and the C timer (benches/abi/), then runs scripts/bench.py, which
# measures on one core, writes docs/src/developer/benchmarks.json and regenerates the tables.
#   ./scripts/bench.sh                 # everything (about 10 min on a 2-core machine)
#   ./scripts/bench.sh --no-criterion  # without cargo bench (keeps its last medians)
#   ./scripts/bench.sh --check         # the tables are what benchmarks.json renders to
#   ./scripts/bench.sh --render        # regenerate the tables from benchmarks.json only
# Needs: cargo, a C compiler, the venv with the package keso_asmc (fmpy, ecospy, libcosimpy;
# made by scripts/setup.sh::setup_venv when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/setup.sh
setup_venv
python=${PYTHON:-$venv/bin/python}
case "${1:-}" in
  --check | --render) exec "$python" scripts/bench.py "$@" ;;
esac
cargo run --quiet --release -p xtask -- fmu --native-only
exec "$python" scripts/bench.py "$@"
