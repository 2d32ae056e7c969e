#!/usr/bin/env bash
# Mutation testing (cargo-mutants, configured in .cargo/mutants.toml) over the control core
# (crates/keso-control) and the KesoAsmc FMU glue (fmus/KesoAsmc/src/model.rs): every mutant is
# a small change of the source (an operator swapped, a function's result replaced, ...) that the
# tests should notice. Writes target/mutation/<part>/mutants.out/, then the compact summary
# docs/src/developer/mutants.json and the table of docs/src/developer/mutation.md
# (scripts/mutants.py; `scripts/mutants.py --check` verifies the table, run by fmu-tests/).
#
# Slow, so not part of scripts/test.sh nor of CI: most of an hour on one core of this 2-core
# machine (the docs page gives the measured time of the last run). Pinned to one core
# (MUTANTS_CPU, default 1), one build at a time.
#
# Needs: cargo-mutants, cargo-nextest, python3.
# Usage: scripts/mutants.sh [control|glue]...   (default: both)
#        scripts/mutants.sh retest [control|glue]...  re-test only the mutants the last full run
#        missed or timed out (after new tests were written), into target/mutation/<part>-retest/
set -euo pipefail
cd "$(dirname "$0")/.."

cpu=${MUTANTS_CPU:-1}
retest=
if [ "${1:-}" = retest ]; then retest=1; shift; fi
parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(control glue)
export CARGO_BUILD_JOBS=1

for part in "${parts[@]}"; do
  case "$part" in
    control) args=(-p keso-control) ;;
    # The glue's tests are its own (keso-asmc-fmu) and those that load it through the C ABI
    # (fmu-test-support: tunables, hardening, misuse matrix).
    glue) args=(-p keso-asmc-fmu -f fmus/KesoAsmc/src/model.rs
                --test-package keso-asmc-fmu --test-package fmu-test-support) ;;
    *) echo "unknown part $part (control or glue)" >&2; exit 2 ;;
  esac
  out=target/mutation/$part
  if [ -n "$retest" ]; then
    # --iterate skips the mutants the copied output lists as caught or unviable.
    rm -rf "$out-retest"
    cp -a "$out" "$out-retest"
    out=$out-retest
    args+=(--iterate)
  fi
  # Exit status 2 (missed mutants) and 3 (timeouts) are results, not failures of the run.
  # (The run's time is in its outcomes.json: start_time, end_time.)
  status=0
  taskset -c "$cpu" cargo mutants -j 1 --output "$out" "${args[@]}" || status=$?
  case "$status" in 0|2|3) ;; *) echo "cargo mutants failed ($status)" >&2; exit "$status" ;; esac
done

python3 scripts/mutants.py --write
