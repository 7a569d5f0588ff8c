#!/usr/bin/env bash
# Sets up (idempotently) and runs every test: Rust unit/integration tests of the whole workspace
# (release profile: the same artifacts as the benches and the packed FMU), then the Python
# co-simulation and oracle tests under tests/ against the packed FMU, and the docs check
# (tests/python/test_docs.py: links, named files and the runnable examples of every page).
# Prints the time of each step (and pytest the time of each test file) at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/steps.sh
if [ -z "${STEP_LOG:-}" ]; then
  STEP_LOG=$(mktemp)
  trap 'step_summary; rm -f "$STEP_LOG"' EXIT
fi
step "  setup" bash scripts/setup.sh
export FREEXO_PYTHON="$PWD/.venv/bin/python"
# No import circle between the modules of a crate (cargo forbids them between crates).
step "  module circles" python3 scripts/module_circles.py
step "  cargo test" cargo test --workspace --release
# The binary exactly as scripts/demo.sh builds it (the docs check runs the demo verbatim). Its
# units are the ones cargo test just built (xtask/Cargo.toml aligns the features), so this
# compiles nothing; if it does, the alignment has drifted and CI would build the CLI twice.
demo_build_is_shared() {
  local log rc=0
  log=$(mktemp)
  cargo build --release --locked --workspace --bin freexo 2>&1 | tee "$log" >&2 || rc=$?
  local compiled
  compiled=$(grep -c '^ *Compiling ' "$log" || true)
  rm -f "$log"
  [ "$rc" -eq 0 ] || return "$rc"
  if [ "$compiled" -gt 0 ]; then
    echo "test.sh: the demo's build compiled $compiled crates that cargo test had built with" \
      "other features: align them in xtask/Cargo.toml (docs/contributing.md#one-build-for-the-demo-and-the-tests)" >&2
    return 1
  fi
}
step "  cargo build (demo)" demo_build_is_shared
if [ -d tests/python ] && ls tests/python/test_*.py >/dev/null 2>&1; then
  step "  cargo xtask fmu" cargo xtask fmu
  step "  pytest" .venv/bin/python -m pytest -q tests/python
fi
