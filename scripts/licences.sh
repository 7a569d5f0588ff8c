#!/usr/bin/env bash
# Licence gate and third-party notices (see THIRD-PARTY.md, docs/licence.md).
#
#   bash scripts/licences.sh            check (CI): no network needed
#   bash scripts/licences.sh generate   rewrite licenses/THIRD-PARTY-{fmu,freexo,python}.html
#
# check:
#   1. `cargo deny --offline check licenses`: every crate compiled into the workspace's crates
#      (normal + build dependencies, Linux and Windows targets) carries a licence approved in
#      deny.toml; an unapproved or missing licence fails.
#   2. licenses/THIRD-PARTY-*.html equal what `cargo about generate` writes now (after a
#      dependency change: run `bash scripts/licences.sh generate` and commit the result).
#   3. every workspace crate declares `license = "MIT OR Apache-2.0"` and has LICENSE-MIT and
#      LICENSE-APACHE beside its manifest (links to the top-level files, so `cargo package`
#      ships them).
# Both tools are installed by scripts/setup.sh (pinned versions); the crates they read are
# fetched there too (`cargo fetch`), so this script runs offline.
set -euo pipefail
cd "$(dirname "$0")/.."

mode="${1:-check}"
# Artifact name -> the crate whose dependency graph is compiled into it.
artifacts=("fmu:fmu/Cargo.toml" "freexo:pipeline/Cargo.toml" "python:python/Cargo.toml")

generate_into() { # <dir>
  local dir="$1" name manifest
  for a in "${artifacts[@]}"; do
    name="${a%%:*}"; manifest="${a#*:}"
    cargo about generate --frozen -c about.toml --manifest-path "$manifest" \
      -o "$dir/THIRD-PARTY-$name.html" licenses/about.hbs 2>"$dir/about-$name.log" || {
      cat "$dir/about-$name.log" >&2
      echo "licences: cargo about failed for $manifest" >&2
      exit 1
    }
  done
}

case "$mode" in
  generate)
    tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
    generate_into "$tmp"
    for a in "${artifacts[@]}"; do
      name="${a%%:*}"
      mv "$tmp/THIRD-PARTY-$name.html" "licenses/THIRD-PARTY-$name.html"
      echo "licences: wrote licenses/THIRD-PARTY-$name.html"
    done
    ;;
  check)
    cargo deny --offline --log-level error check licenses
    tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
    generate_into "$tmp"
    for a in "${artifacts[@]}"; do
      name="${a%%:*}"
      if ! cmp -s "$tmp/THIRD-PARTY-$name.html" "licenses/THIRD-PARTY-$name.html"; then
        echo "licences: licenses/THIRD-PARTY-$name.html is out of date:" \
          "run \`bash scripts/licences.sh generate\` and commit it" >&2
        exit 1
      fi
    done
    cargo metadata --offline --no-deps --format-version 1 | python3 -c '
import json, os, sys
bad = []
for p in json.load(sys.stdin)["packages"]:
    manifest, lic = p["manifest_path"], p["license"]
    d = os.path.dirname(manifest)
    if lic != "MIT OR Apache-2.0":
        bad.append(f"{manifest}: license = {lic!r}, want MIT OR Apache-2.0")
    for f in ("LICENSE-MIT", "LICENSE-APACHE"):
        path = os.path.join(d, f)
        if not os.path.isfile(path) or open(path, "rb").read() != open(f, "rb").read():
            bad.append(f"{path}: missing or not the top-level {f}")
if bad:
    sys.exit("licences: " + "\n  ".join(["crate metadata:"] + bad))
'
    echo "licences: ok (dependency licences approved, notices current, crate metadata consistent)"
    ;;
  *)
    echo "usage: bash scripts/licences.sh [check|generate]" >&2
    exit 2
    ;;
esac
