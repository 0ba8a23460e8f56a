#!/usr/bin/env bash
# The suite's own instruments: run_bounded reports the child's exit code and a
# peak RSS that tracks what the child allocated, and `rejected` notices a
# leftover output, so the memory and "nothing written" checks of the other
# scripts can fail.
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=hostile_lib.sh
source "$(dirname "$0")/hostile_lib.sh"

"$RUN_BOUNDED" "$WORK/rss" -- bash -c 'exit 7'
[[ $? -eq 7 ]] && ok || fail "run_bounded passes on the exit code"
"$RUN_BOUNDED" "$WORK/rss" -- bash -c 'kill -KILL $$'
[[ $? -eq 137 ]] && ok || fail "run_bounded reports a signal as 128 + N"
"$RUN_BOUNDED" "$WORK/rss" -- /nonexistent/program
[[ $? -eq 127 ]] && ok || fail "run_bounded reports a program it cannot run"

# A child that holds 300 MB: the peak is at least that, and a small one is far below.
"$RUN_BOUNDED" "$WORK/rss" -- perl -e '$x = "a" x (300 * 1024 * 1024)'
big=$(cat "$WORK/rss")
((big >= 300 * 1024)) && ok || fail "peak RSS of a 300 MB child measured as $big KiB"
"$RUN_BOUNDED" "$WORK/rss" -- "$A" --version
small=$(cat "$WORK/rss")
((small < 64 * 1024)) && ok || fail "peak RSS of apprentice --version measured as $small KiB"

# `rejected` counts a file that should not exist, or a writer's leftover
# temporary of it, as a failure.
touch "$WORK/written" "$WORK/.kept.tmp.Ab12Cd"
for path in "$WORK/written" "$WORK/kept"; do
  before=$failed
  rejected 3 "self-test" "" --absent "$path" -- bash -c 'exit 3' >/dev/null
  if ((failed == before + 1)); then failed=$before; ok; else fail "rejected did not notice $path"; fi
done
finish
