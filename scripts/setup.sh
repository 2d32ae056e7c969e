#!/usr/bin/env bash
# Set-up that the two README commands need on a fresh machine, done by them (sourced by
# scripts/run.sh and scripts/test.sh; idempotent, quick when everything is there):
#   setup_system [cross] [test] [target]  Debian packages, installed with apt-get when missing (as
#                                root; otherwise prints the exact command and stops);
#   setup_venv                   the Python venv ($VENV, default .venv) with the pinned
#                                python/requirements.txt, the package keso_asmc (python/,
#                                installed editable: `pip install -e python`), and
#                                xtask/requirements.txt (cargo-zigbuild and zig, which link
#                                the Linux binaries against glibc 2.17);
#   setup_cargo_fuzz             cargo-fuzz (the fuzz smoke of scripts/hardening.sh).
# mdBook is installed by scripts/docs.sh (pinned, into target/tools).

# libclang-dev: bindgen in fmi-sys; python3-venv: the venv; libtbb12: ecospy's libecosc.so.
SETUP_BASE="libclang-dev python3-venv libtbb12"
# libxml2-utils: xmllint for the XSD check; valgrind: memcheck in scripts/hardening.sh; chromium:
# the headless-browser test of out/report.html (python/tests/test_report_html.py).
SETUP_TEST="libxml2-utils valgrind chromium"
# Debian's compiler with its std sources for the -Zbuild-std cross builds of the Windows and
# aarch64 binaries (xtask/src/cross.rs), their linkers, and wine/qemu for the smoke tests.
SETUP_CROSS="rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64 gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user wine64"
# The same compiler and std sources build the control core without std for the Cortex-M
# targets (setup_thumb); the firmware of scripts/target.sh also needs lld (Debian's rustc links
# with rust-lld, a link to lld-22), arm-none-eabi-size and QEMU's Cortex-M boards.
SETUP_TARGET="lld-22 binutils-arm-none-eabi qemu-system-arm"

setup_system() {
  local want="$SETUP_BASE" missing=() p
  for arg in "$@"; do
    case "$arg" in
      cross) want="$want $SETUP_CROSS" ;;
      test) want="$want $SETUP_TEST" ;;
      target) want="$want $SETUP_TARGET" ;;
    esac
  done
  for p in $want; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "missing Debian packages; install them first:" >&2
    echo "  sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
  echo "installing Debian packages: ${missing[*]} (about a minute)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${missing[@]}" >/dev/null
}

setup_venv() {
  venv=${VENV:-.venv}
  case "$venv" in /*) ;; *) venv="$(pwd)/$venv" ;; esac
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
  fi
  # Pinned versions (the FMU tests, the main job, the tuner; cargo-zigbuild and zig for the
  # glibc 2.17 Linux builds); a no-op when an existing venv already has them.
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r python/requirements.txt \
    -r xtask/requirements.txt
  # The package itself, editable (the checkout's python/keso_asmc is what runs); installed
  # again only when the venv has none or another checkout's.
  local here
  here=$("$venv/bin/python" -c 'import keso_asmc, pathlib; print(pathlib.Path(keso_asmc.__file__).resolve().parents[1])' 2>/dev/null || true)
  if [ "$here" != "$(pwd -P)/python" ]; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps -e python
  fi
}

setup_cargo_fuzz() {
  cargo fuzz --version >/dev/null 2>&1 || {
    echo "installing cargo-fuzz (about a minute)"
    cargo install --quiet cargo-fuzz --locked
  }
}

# The no-std build of the control core for Cortex-M (scripts/test.sh): Debian's compiler with
# its core sources (rust-web-src, in SETUP_CROSS), -Zbuild-std=core; sets THUMB_CARGO and
# THUMB_RUSTC (overridable as for the cross builds: CROSS_CARGO, CROSS_RUSTC).
setup_thumb() {
  THUMB_CARGO=${CROSS_CARGO:-/usr/bin/cargo}
  THUMB_RUSTC=${CROSS_RUSTC:-/usr/bin/rustc}
  if [ ! -x "$THUMB_CARGO" ] || [ ! -x "$THUMB_RUSTC" ] ||
    [ ! -d "$("$THUMB_RUSTC" --print sysroot)/lib/rustlib/src/rust/library/core" ]; then
    echo "the Cortex-M build needs Debian's rustc-web, cargo-web and rust-web-src" >&2
    echo "  (setup_system cross installs them)" >&2
    exit 1
  fi
}
