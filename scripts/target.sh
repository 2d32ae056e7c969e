#!/usr/bin/env bash
# The controller on a Cortex-M in QEMU: records the FMU closed loop (fmu_loop.c with the
# FMUs of dist/, one 5 s cycle, KESO-ASMC with its defaults), builds firmware/ with that
# recording in flash for a Cortex-M7 (QEMU mps2-an500, double-precision FPU) and a Cortex-M4F
# (mps2-an386, single-precision FPU: f64 in software), runs both in qemu-system-arm with
# semihosting and compares their u with the FMU's sample by sample; the results and the
# instructions per sample (-icount) go to target/replay/<cpu>.json, the firmware's size to
# target/replay/<cpu>.size. Needs the FMUs (cargo run -p xtask -- fmu), the cross set-up of
# scripts/setup.sh (Debian's compiler with its core sources) and qemu-system-arm, lld-22 and
# binutils-arm-none-eabi (setup_system target). Exits 1 when a run fails or a command is not
# the FMU's bit for bit.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/setup.sh
setup_system target cross
setup_venv
setup_thumb

out=target/replay
mkdir -p "$out"
"$venv/bin/python" -m keso_asmc.testing.target record "$out"

# The C library's static library as firmware links it: plain ARM objects exporting every
# keso_ function (the release profile's LTO would leave LLVM bitcode that GNU tools cannot read).
RUSTC="$THUMB_RUSTC" RUSTC_BOOTSTRAP=1 "$THUMB_CARGO" build --quiet --profile firmware -p keso-control-c \
  --no-default-features --target thumbv7em-none-eabihf -Zbuild-std=core --target-dir target/thumb
lib=target/thumb/thumbv7em-none-eabihf/firmware/libkeso_control_c.a
exported=$(arm-none-eabi-nm --defined-only "$lib" | grep -c ' T keso_' || true)
if [ "$exported" -lt 8 ]; then
  echo "target.sh: $lib exports $exported keso_ functions for arm-none-eabi tools (want 8)" >&2
  exit 1
fi
echo "$lib: $exported keso_ functions, plain ARM objects"

status=0
for cpu in cortex-m7:mps2-an500 cortex-m4:mps2-an386; do
  name=${cpu%%:*} machine=${cpu##*:}
  dir=target/firmware/$name
  (cd firmware && KESO_REPLAY="$(pwd)/../$out/replay.bin" RUSTC="$THUMB_RUSTC" RUSTC_BOOTSTRAP=1 \
    RUSTFLAGS="-C link-arg=-Tlink.x -C target-cpu=$name" \
    "$THUMB_CARGO" build --quiet --release --target thumbv7em-none-eabihf -Zbuild-std=core \
    --target-dir "../$dir")
  elf=$dir/thumbv7em-none-eabihf/release/keso-firmware
  arm-none-eabi-size -A "$elf" > "$out/$name.size"
  timeout 600 qemu-system-arm -M "$machine" -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" > "$out/$name.log"
  "$venv/bin/python" -m keso_asmc.testing.target compare "$out" "$name" "$out/$name.log" || status=1
done
exit $status
