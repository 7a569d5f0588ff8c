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
# The binary exactly as scripts/demo.sh builds it (the docs check runs the demo verbatim): only
# the CLI's own features, so its units differ from the workspace's below and are built once here.
step "  cargo build (demo)" cargo build --release --locked -p freexo-pipeline --bin freexo
step "  cargo test" cargo test --workspace --release
if [ -d tests/python ] && ls tests/python/test_*.py >/dev/null 2>&1; then
  step "  cargo xtask fmu" cargo xtask fmu
  step "  pytest" .venv/bin/python -m pytest -q tests/python
fi
