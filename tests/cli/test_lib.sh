# Shared helpers of the CLI end-to-end scripts; sourced after setting A (the
# binary) and SRC (the source tree). Provides WORK (a scratch folder removed at
# exit), ok / fail, expect_exit CODE WHAT -- CMD..., contains FILE TEXT WHAT, and
# finish (prints "N passed, M failed" and returns non-zero on any failure).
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

finish() {
  echo "$passed passed, $failed failed"
  [[ $failed -eq 0 ]]
}
