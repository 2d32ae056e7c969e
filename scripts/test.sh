#!/usr/bin/env bash
# Every test of the project: the Rust tests of the whole workspace (unit, integration,
# benchmarks run once as tests), then the FMU tests with fmpy when they exist.
# Needs: cargo, libclang (bindgen of the FMI headers), python3 with venv.
# The FMUs carry Windows and aarch64 binaries too (cross builds, smoke tests under wine and
# qemu; packages in .ci/run). NATIVE_ONLY=1 skips both, for quick local runs.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --workspace --all-targets

if compgen -G "fmu-tests/test_*.py" >/dev/null; then
  venv=${VENV:-.venv}
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
  fi
  # Pinned versions; a no-op when an existing venv already has them.
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r fmu-tests/requirements.txt
  cargo run --quiet --release -p xtask -- fmu
  "$venv/bin/python" -m pytest fmu-tests -q
fi

# Bad input, memory, threads, soak, fuzz smoke (README "Bad input"); needs valgrind and
# cargo-fuzz. HARDENING=0 skips it for quick local runs.
if [ "${HARDENING:-1}" != 0 ]; then
  ./scripts/hardening.sh
fi
