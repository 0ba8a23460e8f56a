#!/usr/bin/env bash
# Runs the "Your own recordings" walkthrough of docs/pbd.md (section 8.1)
# literally: the ```sh blocks between the own-recordings-walkthrough markers,
# in a scratch folder beside a link to examples/, with `apprentice` on PATH.
# Their output must hold the result lines of the ```text blocks the page shows
# (the "wrote ...", "process: ..." and metric lines), so the page cannot rot.
#   walkthrough_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

PAGE="$SRC/docs/pbd.md"
section() {  # section FENCE: the lines of the FENCE blocks between the markers
  awk -v fence="$1" '
    /<!-- own-recordings-walkthrough:begin -->/ { on = 1; next }
    /<!-- own-recordings-walkthrough:end -->/ { on = 0 }
    on && /^```/ { if (inside) { inside = 0 } else if ($0 == "```" fence) { inside = 1 }; next }
    on && inside { print }' "$PAGE"
}
section sh > "$WORK/walkthrough.sh"
n=$(grep -c '^apprentice ' "$WORK/walkthrough.sh")
((n >= 6)) && ok || fail "walkthrough: $n apprentice commands found in $PAGE, expected at least 6"

mkdir -p "$WORK/run"
ln -s "$SRC/examples" "$WORK/run/examples"
PATH="$(cd "$(dirname "$A")" && pwd):$PATH"
[[ "$(basename "$A")" == apprentice ]] && ok || fail "walkthrough: the binary is not called apprentice"
(cd "$WORK/run" && bash -euo pipefail "$WORK/walkthrough.sh") >"$WORK/log" 2>&1 && ok || {
  fail "walkthrough: a command failed"
  tail -5 "$WORK/log" | sed 's/^/  | /'
}
section text | grep -E '^(wrote |process: |bottle  |G  |PW  |P  |G-P)' > "$WORK/expected"
m=$(wc -l < "$WORK/expected")
((m >= 10)) && ok || fail "walkthrough: $m result lines in the page, expected at least 10"
while IFS= read -r line; do
  contains "$WORK/log" "$line" "walkthrough output"
done < "$WORK/expected"
[[ -f "$WORK/run/plan.json" ]] && ok || fail "walkthrough: no plan.json"
# The two imports (folder, dataset.json) give the same tree but the names.
diffs=$(diff -rq -x dataset.json -x information-system.json -x models -x configuration \
  "$WORK/run/my-system" "$WORK/run/my-system-from-index")
[[ -z "$diffs" ]] && ok || fail "walkthrough: the two imports differ: $diffs"

finish
