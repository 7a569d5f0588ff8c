#!/usr/bin/env bash
# Runs two `freexo` binaries on the bundled sample data, command for command, and compares every
# file they write and everything they print, byte for byte (issue 33: a refactor must not change
# an output). Usage, from the repository root:
#   scripts/same_outputs.sh OLD_BIN NEW_BIN [OUT_DIR] [TRACKING_CSV]
# OLD_BIN, NEW_BIN: two builds of `freexo` (e.g. from `git worktree add`). OUT_DIR (default a
# temporary folder) receives OUT_DIR/old and OUT_DIR/new. TRACKING_CSV: a closed-loop run
# (scripts/closed_loop.py simulate) for `freexo tracking`, which no bundled file feeds; skipped
# when not given.
# What is normalised before comparing, and only that, in text files only: elapsed times printed
# or written by the batch engine and the demo (`1.2 s`, `"elapsed_s": 1.23`, frames/s), the
# training date of a model file (`"date"`), the per-file seconds column of a batch's status
# table, and the order in which parallel jobs report on stderr. Both binaries run in the same
# folder (then moved to OUT_DIR/old and OUT_DIR/new), since the outputs record their inputs' paths. Everything else must match exactly; the script lists each file that differs and exits 1.
set -euo pipefail
old=$(readlink -f "$1")
new=$(readlink -f "$2")
out=${3:-$(mktemp -d)}
tracking_csv=${4:-}
adl_map='boire=reach_to_mouth,tete=touch_head,dessiner=clean_table,dents=brush_teeth,dent=brush_teeth,manger=eat,aisselle=wash_armpit,statique=static'
run_all() {
  local bin=$1 o=$2
  rm -rf "$o"
  mkdir -p "$o"
  # Every command's stdout and stderr are kept (with its exit code) and compared too.
  run() {
    local name=$1
    shift
    local rc=0
    "$bin" "$@" >"$o/$name.stdout" 2>"$o/$name.stderr" || rc=$?
    echo "$rc" >"$o/$name.rc"
  }
  run info info
  run synth synth -o "$o/synth" --seed 1
  run convert convert datasets/synthetic/c3d -o "$o/markers"
  run convert_csv convert datasets/synthetic/nexus_csv -o "$o/markers_csv"
  run convert_real convert datasets/real -o "$o/real"
  run angles angles "$o/markers" -o "$o/angles"
  run train train "$o"/angles/session1/*.angles.parquet -o "$o/model.json" --gamma 0.5 --lambda 0.25 --p 0.5
  run evaluate evaluate --model "$o/model.json" "$o"/angles/session2/*.angles.parquet -o "$o/eval"
  run ik ik --model "$o/model.json" "$o"/angles/session2/*.angles.parquet -o "$o/ik"
  run report report "$o/eval" "$o/ik" -o "$o/report"
  run mcap mcap "$o"/markers/session2/session2_touch_head.parquet \
    "$o"/angles/session2/session2_touch_head.angles.parquet \
    "$o"/eval/session2_touch_head.predictions.parquet "$o"/ik/session2_touch_head.ik.parquet \
    -o "$o/session2_touch_head.mcap"
  run demo demo --data "$o/angles" -o "$o/demo"
  run adl demo --data datasets/adl --markers s2m_shoulder --motion-map "$adl_map" -o "$o/adl"
  if [ -n "$tracking_csv" ]; then
    run tracking tracking "$tracking_csv" -o "$o/tracking"
  fi
}
# Elapsed times and, in progress output (stderr), the order in which parallel jobs finished.
normalise() {
  case "$1" in
    *.stderr) sed -E 's/^\[[0-9]+\/[0-9]+\] //' "$1" | sort ;;
    *) cat "$1" ;;
  esac | sed -E \
    -e 's/"(elapsed_s|seconds|wall_s|time_s_total)": *[0-9.e+-]+/"\1": T/g' \
    -e 's/"date": *"[0-9T:Z-]+"/"date": D/g' \
    -e 's/[0-9]+(\.[0-9]+)? ?(s|ms|µs)\b/T\2/g' \
    -e 's/[0-9]+(\.[0-9]+)? (frames|files|MB)\/s/R \2\/s/g' \
    -e 's/^((ok|skipped|FAILED) +[^ ]+ +[0-9]+ +)[0-9]+\.[0-9]+/\1T/'
}
# Both run in the same folder, then moved apart: the outputs record their inputs' paths.
rm -rf "$out/old" "$out/new"
run_all "$old" "$out/run"
mv "$out/run" "$out/old"
run_all "$new" "$out/run"
mv "$out/run" "$out/new"
n=0
differ=0
while IFS= read -r -d '' f; do
  rel=${f#"$out/old/"}
  n=$((n + 1))
  g="$out/new/$rel"
  if [ ! -f "$g" ]; then
    echo "only in old: $rel"
    differ=$((differ + 1))
  elif ! cmp -s "$f" "$g"; then
    case "$rel" in
      *.parquet | *.mcap | *.png | *.c3d | *.fmu)
        echo "differs: $rel"
        differ=$((differ + 1))
        ;;
      *)
        if ! cmp -s <(normalise "$f") <(normalise "$g"); then
          echo "differs: $rel"
          { diff <(normalise "$f") <(normalise "$g") || true; } | head -5
          differ=$((differ + 1))
        else
          echo "same after normalising times: $rel"
        fi
        ;;
    esac
  fi
done < <(find "$out/old" -type f -print0 | sort -z)
while IFS= read -r -d '' g; do
  rel=${g#"$out/new/"}
  [ -e "$out/old/$rel" ] || { echo "only in new: $rel"; differ=$((differ + 1)); }
done < <(find "$out/new" -type f -print0 | sort -z)
echo "same_outputs: $n files compared, $differ differ ($out)"
[ "$differ" -eq 0 ]
