#!/usr/bin/env bash
# A C program on antisway.h, built for a Cortex-M4F control board and run on QEMU's emulated
# mps2-an386 (docs/firmware.md): the bare-metal library (the `c-runtime` feature, no std),
# newlib with semihosting (rdimon: printf, fopen and the arguments go through QEMU to this
# machine), board.c and mps2-an386.ld around the program. Needs qemu-system-arm,
# gcc-arm-none-eabi, libnewlib-arm-none-eabi (Debian) and the thumbv7em-none-eabihf target.
#
#   firmware/c-m4/run.sh crates/antisway-ffi/tests/c/closed_loop.c controllers/paper_pid.toml - -
#   firmware/c-m4/run.sh --build firmware/c-m4/pil.c   # build only; prints the ELF's path
#
# Paths in the arguments are relative to the repository root (the program's working directory).
set -euo pipefail
build_only=0
if [ "${1:-}" = --build ]; then build_only=1; shift; fi
[ $# -ge 1 ] || { echo "usage: $0 [--build] PROGRAM.c [ARGUMENT ...]" >&2; exit 2; }
root=$(cd "$(dirname "$0")/../.." && pwd)
program=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
cd "$root"
out=target/board-c-m4
cargo rustc --quiet --release --target thumbv7em-none-eabihf --no-default-features \
  --features c-runtime -p antisway-ffi --crate-type staticlib --target-dir "$out"
name=$(basename "$program" .c)
elf=$out/$name.elf
# -isystem: Debian's arm-none-eabi-gcc finds its own freestanding stdint.h before newlib's,
# which leaves inttypes.h without PRIx64; newlib's headers first fix that.
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard \
  -isystem /usr/include/newlib -std=c99 -O2 -ffp-contract=off -Wall -Werror \
  --specs=rdimon.specs -T firmware/c-m4/mps2-an386.ld -Wl,--no-warn-execstack \
  -I crates/antisway-ffi/include "$program" firmware/c-m4/board.c \
  "$out/thumbv7em-none-eabihf/release/libantisway_ffi.a" -lm -o "$elf"
if [ "$build_only" = 1 ]; then echo "$root/$elf"; exit 0; fi
args=$(printf ',arg=%s' "$name" "${@:2}")
exec qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -monitor none -serial none \
  -semihosting-config "enable=on,target=native$args" -kernel "$elf"
