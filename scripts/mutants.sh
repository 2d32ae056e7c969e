#!/usr/bin/env bash
# Mutation testing (cargo-mutants, configured in .cargo/mutants.toml) over the control core
# (crates/keso-control) and the KesoAsmc FMU glue (fmus/KesoAsmc/src/model.rs, sampling.rs,
# advice.rs): every mutant is a small change of the source (an operator swapped, a function's
# result replaced, ...) that the tests should notice. Writes target/mutation/<run>/mutants.out/, then the compact summary
# docs/src/developer/mutants.json and the tables of docs/src/developer/mutation.md
# (scripts/mutants.py; `scripts/mutants.py --check` verifies the tables, run by python/tests/).
#
# Slow, so not part of scripts/test.sh nor of CI: most of an hour and a half on one core of this
# 2-core machine (the docs page gives the measured time of each run). Pinned to one core
# (MUTANTS_CPU, default 1), one build at a time.
#
# Needs: cargo-mutants, cargo-nextest; the venv with the package keso_asmc (scripts/setup.sh).
# Usage: scripts/mutants.sh [control|glue]...   full run of each part (default: both), into
#          target/mutation/<part>/ (replacing the part's earlier file runs and re-tests)
#        scripts/mutants.sh file <part> <path>  run only the mutants of one source file of a
#          part, into target/mutation/<part>-file-<file stem>/; the summary takes that file's
#          counts from it instead of from the part's full run (e.g. a file the full run excluded)
#        scripts/mutants.sh retest [control|glue]...  for each run of the part (full and file
#          runs), re-test only the mutants it missed or timed out that no re-test has caught yet
#          (after new tests were written), into <run>-retest, then <run>-retest2, ...
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/setup.sh
setup_venv
python=${PYTHON:-$venv/bin/python}

cpu=${MUTANTS_CPU:-1}
mode=full
case "${1:-}" in
  retest) mode=retest; shift ;;
  file) mode=file; shift ;;
esac
export CARGO_BUILD_JOBS=1

part_args() {
  case "$1" in
    control) args=(-p keso-control) ;;
    # The glue's tests are its own (keso-asmc-fmu) and those that load it through the C ABI
    # (fmu-test-support: tunables, hardening, misuse matrix).
    glue) args=(-p keso-asmc-fmu -f fmus/KesoAsmc/src/model.rs -f fmus/KesoAsmc/src/sampling.rs
                -f fmus/KesoAsmc/src/advice.rs
                --test-package keso-asmc-fmu --test-package fmu-test-support) ;;
    *) echo "unknown part $1 (control or glue)" >&2; exit 2 ;;
  esac
}

run() {  # output directory, then cargo-mutants arguments
  local out=$1 status=0
  shift
  # Exit status 2 (missed mutants) and 3 (timeouts) are results, not failures of the run.
  # (The run's time is in its outcomes.json: start_time, end_time.)
  taskset -c "$cpu" cargo mutants -j 1 --output "$out" "$@" || status=$?
  case "$status" in 0|2|3) ;; *) echo "cargo mutants failed ($status)" >&2; exit "$status" ;; esac
}

case "$mode" in
  full)
    parts=("$@")
    [ ${#parts[@]} -gt 0 ] || parts=(control glue)
    for part in "${parts[@]}"; do
      part_args "$part"
      rm -rf "target/mutation/$part" target/mutation/"$part"-file-* target/mutation/"$part"-retest*
      run "target/mutation/$part" "${args[@]}"
    done
    ;;
  file)
    [ $# -eq 2 ] || { echo "usage: $0 file <part> <path>" >&2; exit 2; }
    part_args "$1"
    stem=$(basename "$2" .rs)
    rm -rf "target/mutation/$1-file-$stem" target/mutation/"$1-file-$stem"-retest*
    # -f narrows the part to the one file (the glue part already names its only file).
    if [ "$1" = glue ]; then run "target/mutation/$1-file-$stem" "${args[@]}"
    else run "target/mutation/$1-file-$stem" "${args[@]}" -f "$2"; fi
    ;;
  retest)
    parts=("$@")
    [ ${#parts[@]} -gt 0 ] || parts=(control glue)
    for part in "${parts[@]}"; do
      part_args "$part"
      # Each run of the part; `mutants.py --retest` names its next re-test directory and writes
      # the mutants still to re-test, one -F regex (the exact name) per line.
      for base in target/mutation/"$part" target/mutation/"$part"-file-*; do
        case "$base" in *-retest*) continue ;; esac
        [ -d "$base/mutants.out" ] || continue
        "$python" scripts/mutants.py --retest "$base" > "$base.retest-names"
        next=$(head -1 "$base.retest-names")
        mapfile -t names < <(tail -n +2 "$base.retest-names" | grep -v "^$" || true)
        if [ ${#names[@]} -eq 0 ]; then echo "$base: nothing left to re-test"; continue; fi
        filters=()
        for n in "${names[@]}"; do filters+=(-F "$n"); done
        rm -rf "$next"
        run "$next" "${args[@]}" "${filters[@]}"
      done
    done
    ;;
esac

"$python" scripts/mutants.py --write
