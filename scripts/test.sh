#!/usr/bin/env bash
# Every test of the project: the Rust tests of the whole workspace (unit, integration,
# benchmarks run once as tests), the docs book (links, mdBook build), the FMU tests with
# fmpy, the tuner's tests, and the hardening checks. Installs what it needs when missing (scripts/setup.sh:
# Debian packages, the venv, cargo-fuzz; scripts/docs.sh: mdBook).
# The FMUs carry Windows and aarch64 binaries too (cross builds, smoke tests under wine and
# qemu). NATIVE_ONLY=1 skips both, HARDENING=0 the hardening checks, for quick local runs.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/setup.sh

if [ "${NATIVE_ONLY:-0}" = 1 ]; then setup_system test; else setup_system test cross; fi

cargo test --workspace --all-targets
# The control core and the C library without std for a Cortex-M7/M4F and a Cortex-M33
# (build-std of core with Debian's compiler; part of the cross set-up, so skipped with
# NATIVE_ONLY=1; the C library's static library, its cdylib is dropped for these targets).
if [ "${NATIVE_ONLY:-0}" != 1 ]; then
  setup_thumb
  for target in thumbv7em-none-eabihf thumbv8m.main-none-eabihf; do
    RUSTC="$THUMB_RUSTC" RUSTC_BOOTSTRAP=1 "$THUMB_CARGO" build --quiet -p keso-control -p keso-control-c \
      --no-default-features --target "$target" -Zbuild-std=core --target-dir target/thumb
  done
  # The C library for Windows (static and DLL, mingw as the FMUs' Windows binaries): the DLL
  # must export every keso_ function of the header.
  env -u CARGO RUSTC="$THUMB_RUSTC" RUSTC_BOOTSTRAP=1 \
    CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc \
    "$THUMB_CARGO" build --quiet --release -p keso-control-c --target x86_64-pc-windows-gnu \
    -Zbuild-std=std,panic_unwind --target-dir target/cross-c
  dll=target/cross-c/x86_64-pc-windows-gnu/release/keso_control_c.dll
  header_functions=$(grep -o 'keso_[a-z_]*(' crates/keso-control-c/include/keso_control.h | sort -u | wc -l)
  exported=$(x86_64-w64-mingw32-objdump -p "$dll" | grep -o ' keso_[a-z_]*$' | sort -u | wc -l)
  if [ "$exported" -ne "$header_functions" ]; then
    echo "test.sh: $dll exports $exported keso_ functions, the header declares $header_functions" >&2
    exit 1
  fi
fi
# The Rust examples of the README and the user pages (--all-targets runs no doc tests).
cargo test --doc -p page-examples

./scripts/docs.sh

setup_venv
cargo run --quiet --release -p xtask -- fmu
# The FMU conformance tests (fmu-tests/), then the tests of the package keso_asmc (python/tests:
# the main job, the tuner with small studies on dask, the --scheduler path, the .ssv, the docs).
"$venv/bin/python" -m pytest fmu-tests -q
"$venv/bin/python" -m pytest python/tests -q

# The controller on a Cortex-M7 and a Cortex-M4F in QEMU, replaying the FMU closed loop
# (docs: Developer / On the target); needs the cross set-up, so not with NATIVE_ONLY=1.
if [ "${NATIVE_ONLY:-0}" != 1 ]; then
  ./scripts/target.sh
fi

# Bad input, memory, threads, soak, fuzz smoke (docs: Developer / Hardening); needs valgrind
# and cargo-fuzz. HARDENING=0 skips it for quick local runs.
if [ "${HARDENING:-1}" != 0 ]; then
  setup_cargo_fuzz
  ./scripts/hardening.sh
fi
