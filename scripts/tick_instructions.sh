#!/usr/bin/env bash
# Instructions per 1 ms controller tick along the ADL trajectory, counted by callgrind (so the
# figure does not depend on the machine's load): the tick bench in its FREEXO_TICK_PROFILE mode
# is run twice under valgrind, with N1 and N2 ticks after the same set-up, and the difference of
# the instruction totals is divided by N2 - N1. Usage: scripts/tick_instructions.sh [N1 N2]
set -euo pipefail
cd "$(dirname "$0")/.."
n1=${1:-1000}
n2=${2:-3000}
cargo bench -p freexo-fmu --bench tick --no-run
bin=$(ls -t target/release/deps/tick-* | grep -v '\.d$' | head -1)
out=$(mktemp -d)
total() {
    FREEXO_TICK_PROFILE=$1 valgrind --tool=callgrind --callgrind-out-file="$out/cg.$1" \
        "$bin" >"$out/log.$1" 2>&1
    grep -o '^summary: [0-9]*' "$out/cg.$1" | cut -d' ' -f2
}
i1=$(total "$n1")
i2=$(total "$n2")
grep -h '^profile' "$out/log.$n1" "$out/log.$n2"
echo "instructions per tick: $(( (i2 - i1) / (n2 - n1) )) (callgrind totals $i1 at $n1 ticks, $i2 at $n2)"
rm -rf "$out"
