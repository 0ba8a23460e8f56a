# Shared helpers of the hostile-input suite (tests/hostile/*_test.sh, issue 15),
# sourced after setting A (the binary), SRC (the source tree) and RUN_BOUNDED
# (tests/hostile/run_bounded.cc's binary); builds on tests/cli/test_lib.sh.
#
#   rejected CODE WHAT MESSAGE [--absent PATH]... -- COMMAND...
#
# runs COMMAND under run_bounded and checks, as one case each: the exit code;
# that standard error contains MESSAGE (a fixed string; "" skips the check);
# that every --absent PATH was not written (nor PATH.partial, nor the atomic
# writer's temporary .NAME.tmp.* beside it, io/file.h); and, when HOSTILE_MEMORY_MB is set (the release build:
# sanitizer allocators need more), that the child's peak RSS stayed under it.
# The output of the last case is in $WORK/out and $WORK/err.
# shellcheck source=../cli/test_lib.sh
source "$SRC/tests/cli/test_lib.sh"

rejected() {
  local code="$1" what="$2" message="$3"
  shift 3
  local absent=()
  while [[ $# -gt 0 && "$1" != "--" ]]; do
    [[ "$1" == "--absent" ]] || { fail "$what: rejected: unexpected argument '$1'"; return; }
    absent+=("$2")
    shift 2
  done
  shift  # --
  "$RUN_BOUNDED" "$WORK/rss" -- "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  if [[ $rc -eq $code ]]; then ok; else
    fail "$what: exit $rc, expected $code"
    sed 's/^/  | /' "$WORK/err" | head -5
  fi
  if [[ -n "$message" ]]; then contains "$WORK/err" "$message" "$what"; fi
  local path leftover
  for path in "${absent[@]}"; do
    leftover=$(compgen -G "$path" || compgen -G "$path.partial" ||
      compgen -G "$(dirname "$path")/.$(basename "$path").tmp.*" || true)
    if [[ -z "$leftover" ]]; then ok; else fail "$what: wrote $leftover"; fi
  done
  if [[ -n "${HOSTILE_MEMORY_MB:-}" ]]; then
    local kib
    kib=$(cat "$WORK/rss" 2>/dev/null || echo 0)
    if ((kib <= HOSTILE_MEMORY_MB * 1024)); then ok; else
      fail "$what: peak RSS $((kib / 1024)) MB, limit $HOSTILE_MEMORY_MB MB"
    fi
  fi
}
