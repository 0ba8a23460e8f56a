# Shared helpers of the CLI end-to-end scripts; sourced after setting A (the
# binary) and SRC (the source tree). Provides WORK (a scratch folder removed at
# exit), ok / fail, expect_exit CODE WHAT -- CMD..., contains FILE TEXT WHAT,
# refused FILE OUT WHAT -- CMD..., and finish (prints "N passed, M failed" and
# returns non-zero on any failure).
BAD="$SRC/tests/data/bad"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
passed=0
failed=0

ok() { passed=$((passed + 1)); }
fail() { echo "FAIL: $*"; failed=$((failed + 1)); }

# expect_exit CODE DESCRIPTION -- COMMAND...
expect_exit() {
  local code="$1" what="$2"
  shift 3
  "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  if [[ $rc -eq $code ]]; then ok; else
    fail "$what: exit $rc, expected $code"
    sed 's/^/  | /' "$WORK/err" | head -5
  fi
}
contains() {  # contains FILE TEXT DESCRIPTION
  if grep -qF -- "$2" "$1"; then ok; else fail "$3: $(basename "$1") lacks '$2'"; sed 's/^/  | /' "$1" | head -5; fi
}

# One frame per line: the glove's and the tracker's columns side by side, in
# the live order (picked by their header names); the demonstrator's streams
# are sampled uniformly at 30 Hz (no time column), so the time is the row's.
frames() {  # frames RECORDING_FOLDER [PRINTF_FORMAT_OF_THE_TIME]
  paste -d, "$1/glove.csv" "$1/tracker.csv" | awk -F, -v tfmt="${2:-%.6f}" '
    BEGIN { OFS = ","; n = split("time bend_thumb bend_index bend_middle bend_ring bend_little press_thumb press_index press_middle press_ring press_little pos_x pos_y pos_z quat_w quat_x quat_y quat_z", want, " ") }
    NR == 1 { for (i = 1; i <= NF; i++) if (!($i in col)) col[$i] = i
              if (!("time" in col)) { col["time"] = NF + 1; synth = 1 }
              line = ""; for (k = 1; k <= n; k++) { if (!(want[k] in col)) { print "missing column " want[k] > "/dev/stderr"; exit 1 }
                                                    line = line (k > 1 ? "," : "") want[k] }
              print line; next }
    { if (synth) $(NF + 1) = sprintf(tfmt, (NR - 2) / 30)
      line = ""; for (k = 1; k <= n; k++) line = line (k > 1 ? "," : "") $(col[want[k]]); print line }'
}

# refused FILE OUT DESCRIPTION -- COMMAND...: exit 3 with one error line naming
# FILE, and neither OUT nor OUT.partial left behind.
refused() {
  local file="$1" out="$2" what="$3"
  shift 3
  expect_exit 3 "$what" "$@"
  contains "$WORK/err" "error: $file: " "$what names the file"
  if [[ $(wc -l <"$WORK/err") -eq 1 ]]; then ok; else fail "$what: more than the one error line on stderr"; sed 's/^/  | /' "$WORK/err"; fi
  [[ -e "$out" || -e "$out.partial" ]] && fail "$what left output" || ok
}

finish() {
  echo "$passed passed, $failed failed"
  [[ $failed -eq 0 ]]
}
