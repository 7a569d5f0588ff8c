#!/usr/bin/env bash
# Idempotent set-up for a fresh Debian machine with only Rust and Python:
#   - apt: libclang-dev (bindgen, for fmi-sys), pkg-config, openjdk-17-jre-headless (Spark's
#     JVM; skipped when a `java` is already on PATH)
#   - the FMU's win64 binary (docs/fmu.md): rustup target x86_64-pc-windows-gnu; apt
#     gcc-mingw-w64-x86-64 (the linker named in .cargo/config.toml; `cargo xtask fmu` points
#     bindgen at its include folder), wine64 (the 64-bit loader) and wine (its `wine`/`wineserver`
#     launchers on PATH; Debian 12's wine64 alone installs only /usr/lib/wine/wine64) for
#     tests/python/test_windows.py
#   - a Python venv in .venv with tests/requirements.txt (fmpy, ezc3d, scipy, pyarrow, mcap,
#     duckdb, pytest, maturin, pyspark, ray[data])
#   - cargo-deny and cargo-about (pinned, from crates.io) for scripts/licences.sh, and every crate
#     of Cargo.lock fetched (cargo fetch) so that licence check runs offline
#   - the `freexo` Python package (python/) built by maturin into the workspace's target dir
#     (target/wheels) and installed into .venv; rebuilt only when its Rust or Python sources
#     changed (stamp: .venv/.freexo-wheel.sha256)
# Safe to run again: each step checks before it acts.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
for pkg in libclang-dev pkg-config; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
command -v java >/dev/null 2>&1 || dpkg -s openjdk-17-jre-headless >/dev/null 2>&1 \
  || need_apt+=(openjdk-17-jre-headless)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing apt packages: ${need_apt[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

# The Windows tool chain, without recommends (wine's would pull in wine32, fonts and a desktop).
need_win=()
for pkg in gcc-mingw-w64-x86-64 wine64 wine; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_win+=("$pkg")
done
if [ ${#need_win[@]} -gt 0 ]; then
  echo "setup: installing apt packages (win64 FMU): ${need_win[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_win[@]}" >/dev/null
fi
win_target=x86_64-pc-windows-gnu
if ! rustup target list --installed 2>/dev/null | grep -qx "$win_target"; then
  echo "setup: rustup target add $win_target"
  rustup target add "$win_target"
fi
# bindgen (fmi-sys) needs the mingw gcc's own headers (mm_malloc.h); xtask finds the folder the
# same way (its name carries the gcc version, e.g. 12-win32).
mingw_include=$(x86_64-w64-mingw32-gcc -print-file-name=include)
[ -f "$mingw_include/mm_malloc.h" ] || {
  echo "setup: $mingw_include has no mm_malloc.h: set BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu=-I<dir>" >&2
  exit 1
}

stamp=.venv/.requirements.sha256
want=$(sha256sum tests/requirements.txt | cut -d' ' -f1)
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: creating Python venv .venv"
  python3 -m venv .venv
  .venv/bin/pip install -q --upgrade pip
  .venv/bin/pip install -q -r tests/requirements.txt
  echo "$want" > "$stamp"
fi
# The offline wheelhouse of the cluster recipes (tests/python/test_clusters.py runs docs/cluster.md's
# `pip install` against it, so nothing downloads at test time): pandas, numpy, pyarrow, venv-pack.
wh_stamp=target/wheelhouse/.wheelhouse.sha256
wh_want=$(sha256sum tests/wheelhouse.txt | cut -d' ' -f1)
if [ "$(cat "$wh_stamp" 2>/dev/null)" != "$wh_want" ]; then
  echo "setup: downloading the cluster recipes' wheelhouse (target/wheelhouse)"
  rm -rf target/wheelhouse
  .venv/bin/pip download -q --only-binary :all: -d target/wheelhouse -r tests/wheelhouse.txt
  echo "$wh_want" > "$wh_stamp"
fi
# Licence tools (scripts/licences.sh): installed once per version, skipped when present.
install_cargo_tool() { # <crate> <version> [extra cargo install args]
  local crate="$1" version="$2"; shift 2
  if [ "$(cargo "${crate#cargo-}" --version 2>/dev/null)" != "$crate $version" ]; then
    echo "setup: cargo install $crate $version (a few minutes, once)"
    cargo install --locked --quiet "$crate" --version "$version" "$@"
  fi
}
install_cargo_tool cargo-deny 0.22.2
install_cargo_tool cargo-about 0.9.3 --features cli
# cargo-deny reads the manifest of every crate in Cargo.lock (Windows-only ones too).
cargo fetch --locked --quiet

# The Python package: a wheel per source state (every tracked file the crate builds from).
wheel_stamp=.venv/.freexo-wheel.sha256
wheel_want=$( { sha256sum Cargo.toml Cargo.lock; find core/src io/src io/presets study/src python -type f \
  \( -name '*.rs' -o -name '*.toml' -o -name '*.py' -o -name '*.pyi' -o -name 'py.typed' \) \
  -print0 | sort -z | xargs -0 sha256sum; sha256sum core/Cargo.toml io/Cargo.toml study/Cargo.toml; } \
  | sha256sum | cut -d' ' -f1)
if [ "$(cat "$wheel_stamp" 2>/dev/null)" != "$wheel_want" ] \
   || ! .venv/bin/python -c "import freexo" >/dev/null 2>&1; then
  echo "setup: building the freexo wheel (maturin, release, target/wheels)"
  rm -f target/wheels/freexo-*.whl
  .venv/bin/maturin build --release --quiet -m python/Cargo.toml --out target/wheels \
    --interpreter .venv/bin/python
  .venv/bin/pip install -q --force-reinstall --no-deps target/wheels/freexo-*.whl
  echo "$wheel_want" > "$wheel_stamp"
fi
echo "setup: ok (apt packages present, $win_target target installed, .venv ready, licence tools and freexo installed)"
