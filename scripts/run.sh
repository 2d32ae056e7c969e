#!/usr/bin/env bash
# The main job: build the FMUs, then run the paper's Section IV.D closed-loop comparison and
# write the report to out/.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ -f xtask/src/main.rs ] && grep -q '"fmu"' xtask/src/main.rs; then
  cargo run --quiet --release -p xtask -- fmu
fi
mkdir -p out
cargo run --quiet --release --example paper_closed_loop -- out/report.md
echo "report: $(pwd)/out/report.md"
