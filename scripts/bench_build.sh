#!/usr/bin/env bash
# Build times of the `freexo` CLI (issue 33, docs/contributing.md#build-times-of-the-crates):
# a clean release build in a fresh target dir, then one incremental rebuild after touching each
# FILE given (a reader, an experiment stage, a figure, …), in that order.
#   scripts/bench_build.sh [--target DIR] FILE...
# Run from the repository root, with nothing else building: the figures are wall times on
# this machine. The dependencies are fetched first (`cargo fetch --locked`), so the clean build
# measures compiling only. Prints one line per build: `<what> <seconds> s`.
set -euo pipefail
target=$(mktemp -d)
if [ "${1:-}" = "--target" ]; then
  target=$2
  shift 2
fi
export CARGO_TARGET_DIR=$target
rm -rf "$target"
build() {
  local t0 t1 ds
  t0=$(date +%s%N)
  cargo build --release --locked --workspace --bin freexo -q
  t1=$(date +%s%N)
  ds=$(((t1 - t0) / 100000000))
  printf '%-36s %4d.%d s\n' "$1" $((ds / 10)) $((ds % 10))
}
cargo fetch --locked -q
build "clean release build"
for f in "$@"; do
  touch "$f"
  build "touch $f"
done
