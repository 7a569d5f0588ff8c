#!/usr/bin/env bash
# Builds the `freexo` binary and runs the main job on the bundled sample data: the paper's
# experiment end to end, convert → angles → train → evaluate → ik → report → mcap, on the
# synthetic sessions in datasets/synthetic (regenerated deterministically when missing).
# Needs only Rust (cargo, with the C compiler rustup's linker already needs): it installs no apt
# package and no Python venv and builds nothing but the binary — what only the tests need
# (the FMU's tool chains, Spark, Ray, the wheel, the licence tools) is scripts/setup.sh's job,
# run by scripts/test.sh. Outputs go to $FREEXO_DEMO_OUT (default target/demo). Extra
# arguments go to `freexo demo`, e.g. `scripts/demo.sh --quick`. FREEXO_BIN=PATH uses a built
# binary instead of building one.
set -euo pipefail
# The repository root, also when called through a symlinked scripts/ folder (the docs check).
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.."
if [ -z "${FREEXO_BIN:-}" ]; then
  command -v cargo >/dev/null 2>&1 || {
    echo "demo: cargo not found: install Rust first (https://rustup.rs)" >&2
    exit 1
  }
  # `--workspace`: features resolved as for the whole workspace (the binary is the same), so
  # that this build and `cargo test --workspace --release` share every compiled unit
  # (docs/contributing.md#one-build-for-the-demo-and-the-tests). Only the binary is built.
  cargo build --release --locked --workspace --bin freexo
  FREEXO_BIN=target/release/freexo
fi
out=${FREEXO_DEMO_OUT:-target/demo}
if [ ! -d datasets/synthetic/c3d ]; then
  "$FREEXO_BIN" synth -o datasets/synthetic --seed 1
fi
"$FREEXO_BIN" convert datasets/synthetic/c3d -o "$out/markers"
"$FREEXO_BIN" angles "$out/markers" -o "$out/angles"
"$FREEXO_BIN" demo --data "$out/angles" -o "$out" "$@"
