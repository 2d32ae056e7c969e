#!/usr/bin/env bash
# The hardening checks of the docs' Developer / Hardening page that are more than `cargo test`, on the release
# FMU binaries through their C API (crates/fmu-test-support/examples/fmu_harness.rs):
#   1. valgrind memcheck: a 5 s closed loop of the three FMUs and 1000 instantiate/free cycles
#      of each: 0 errors, 0 bytes definitely or indirectly lost;
#   2. threads: 16 closed loops on 16 threads equal, bit for bit, the same runs in sequence;
#   3. soak: SOAK_SECONDS (default 3600) of simulated time at 1 kHz: no NaN, u and k_s within
#      their bounds, resident memory after the first and the last second within 1 MiB;
#   4. fuzz smoke: each cargo-fuzz target over its committed corpus, then FUZZ_SECONDS
#      (default 20) of new inputs.
# Needs valgrind and cargo-fuzz (`cargo install cargo-fuzz --locked`); .ci/run installs both.
set -euo pipefail
cd "$(dirname "$0")/.."

need() { command -v "$1" >/dev/null || { echo "hardening.sh: $1 is missing ($2)" >&2; exit 1; }; }
need valgrind "apt-get install valgrind"
cargo fuzz --version >/dev/null 2>&1 || { echo "hardening.sh: cargo-fuzz is missing (cargo install cargo-fuzz --locked)" >&2; exit 1; }

cargo build --quiet --release -p fmu-test-support --example fmu_harness
# The FMU binaries (FMI 3.0) into target/release, as xtask builds them.
for package in keso-asmc-fmu eha-plant-fmu trapezoid-reference-fmu; do
  cargo rustc --quiet --release -p "$package" --features fmi3 --lib --crate-type cdylib
done
h=target/release/examples/fmu_harness
log=$(mktemp)
trap 'rm -f "$log"' EXIT

for args in "closed-loop 5" "cycles 1000"; do
  start=$SECONDS
  if ! timeout 600 valgrind --error-exitcode=1 --leak-check=full \
      --errors-for-leak-kinds=definite,indirect --show-leak-kinds=definite,indirect \
      "$h" $args >"$log" 2>&1; then
    cat "$log" >&2
    echo "hardening.sh: valgrind memcheck failed on: fmu_harness $args" >&2
    exit 1
  fi
  echo "valgrind fmu_harness $args: $(grep -o 'ERROR SUMMARY: [0-9]* errors' "$log"); $(grep -Eo '(definitely|indirectly) lost: [0-9,]+ bytes' "$log" | paste -sd, - || true) [$((SECONDS - start)) s]"
  grep -q "ERROR SUMMARY: 0 errors" "$log"
done

start=$SECONDS
timeout 300 "$h" threads 16 2
echo "  [$((SECONDS - start)) s]"

start=$SECONDS
RSS_GROWTH_LIMIT_KIB=1024 timeout 1200 "$h" closed-loop "${SOAK_SECONDS:-3600}"
echo "  [$((SECONDS - start)) s]"

for target in state_deserialize c_api_sequence; do
  start=$SECONDS
  # New inputs go to a scratch corpus (libFuzzer writes to the first directory), so the
  # committed corpus stays as it is.
  scratch=$(mktemp -d)
  (cd fuzz && RUSTC_BOOTSTRAP=1 timeout 900 cargo fuzz run "$target" "$scratch" "corpus/$target" -- \
     -max_total_time="${FUZZ_SECONDS:-20}" -print_final_stats=1 >"$log" 2>&1) || { tail -50 "$log" >&2; exit 1; }
  echo "fuzz $target: $(grep -Eo 'stat::number_of_executed_units: [0-9]+' "$log"), no crash [$((SECONDS - start)) s]"
  rm -rf "$scratch"
done
