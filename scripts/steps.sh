# Sourced by .ci/run and scripts/test.sh: `step NAME CMD...` runs CMD, prints how long it took,
# and records it; `step_summary` prints the table of every step so far (seconds, wall clock).
# The times are what docs/contributing.md#what-ci-runs reports.
STEP_LOG=${STEP_LOG:-}
step() {
  local name="$1" start=$SECONDS rc=0
  shift
  echo "== $name: $*" >&2
  "$@" || rc=$?
  local took=$((SECONDS - start))
  echo "== $name: ${took} s (exit $rc)" >&2
  if [ -n "$STEP_LOG" ]; then printf '%s\t%s\n' "$name" "$took" >>"$STEP_LOG"; fi
  return "$rc"
}
step_summary() {
  [ -n "$STEP_LOG" ] && [ -s "$STEP_LOG" ] || return 0
  echo "== step times (s):" >&2
  # Indented names are sub-steps of the step above them (scripts/test.sh inside .ci/run): not
  # added to the total twice.
  awk -F'\t' '{ printf "   %-28s %6d\n", $1, $2; if ($1 !~ /^ /) t += $2 } END { printf "   %-28s %6d\n", "total", t }' "$STEP_LOG" >&2
}
