#!/usr/bin/env bash
# A SIGKILL of every folder-writing command mid-write leaves no output folder,
# and a rerun succeeds (the folder transaction, io/folder_transaction.h,
# docs/formats.md §8.1). Deterministic, without timing: the test-only hook
# APPRENTICE_TEST_PAUSE_BEFORE_COMMIT=1 makes the writer stop after its files
# and before the rename, so the kill always lands before the output appears;
# the test kills as soon as OUT.partial holds the marker and one more entry.
# The rerun (without the hook) must remove the leftover and give the same
# bytes as an uninterrupted run.
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

I="$SRC/tests/data/import"
W="$SRC/examples/workbench"

# kill_mid_write NAME -- COMMAND... (the output folder written as @OUT@)
kill_mid_write() {
  local name="$1"
  shift 2
  # The reference run writes a folder of the same name elsewhere (pbd generate
  # names the dataset after its folder).
  local out="$WORK/$name" ref="$WORK/reference/$name"
  local cmd=("${@//@OUT@/$out}") ref_cmd=("${@//@OUT@/$ref}")
  APPRENTICE_TEST_PAUSE_BEFORE_COMMIT=1 "${cmd[@]}" >"$WORK/kill.out" 2>"$WORK/kill.err" &
  local pid=$!
  while kill -0 "$pid" 2>/dev/null; do
    if [[ -f "$out.partial/.apprentice-partial" && $(ls -A "$out.partial" | wc -l) -ge 2 ]]; then
      break
    fi
    sleep 0.05
  done
  if ! kill -0 "$pid" 2>/dev/null; then
    wait "$pid"
    fail "$name: exited (code $?) before the kill"
    sed 's/^/  | /' "$WORK/kill.err" | head -5
    return
  fi
  kill -9 "$pid"
  wait "$pid" 2>/dev/null
  [[ ! -e "$out" ]] && ok || fail "$name: $out exists after a SIGKILL mid-write"
  [[ -f "$out.partial/.apprentice-partial" ]] && ok || fail "$name: the kill left no marked $out.partial"
  expect_exit 0 "$name: rerun after the kill" -- "${cmd[@]}"
  [[ -d "$out" && ! -e "$out.partial" ]] && ok || fail "$name: the rerun left no $out or kept $out.partial"
  expect_exit 0 "$name: an uninterrupted run" -- "${ref_cmd[@]}"
  diff -r "$out" "$ref" >"$WORK/diff" && ok || { fail "$name: the rerun differs from an uninterrupted run"; head -5 "$WORK/diff"; }
}

kill_mid_write import-jigsaws -- "$A" -q dataset import jigsaws "$I/jigsaws_a" --task knot_tying --out @OUT@
kill_mid_write import-ts -- "$A" -q dataset import ts "$I/ts/Tiny_TRAIN.ts" "$I/ts/Tiny_TEST.ts" --rate 10 --out @OUT@
kill_mid_write import-libras -- "$A" -q dataset import libras "$I/libras/movement_libras_tiny.data" --out @OUT@
kill_mid_write pbd-generate -- "$A" -q pbd generate --out @OUT@ --subjects 2 --demos-per-operation 2 \
  --processes-per-object 2 --seed 3 --objects bottle_big
expect_exit 0 "features fit" -- "$A" -q features fit "$SRC/tests/data/features/tiny" \
  --pipeline "$SRC/tests/data/features/seed001.json" -o "$WORK/pipeline.json"
kill_mid_write features-apply -- "$A" -q features apply "$SRC/tests/data/features/tiny" \
  --pipeline "$WORK/pipeline.json" --out @OUT@
kill_mid_write primitives-extract -- "$A" -q primitives extract "$W" \
  --thresholds "$SRC/tests/data/primitives/workbench.json" --out @OUT@
expect_exit 0 "hmm fit" -- "$A" -q hmm fit "$W" --states 3 --seed 7 -o "$WORK/model.json"
kill_mid_write hmm-sample -- "$A" -q hmm sample "$WORK/model.json" --sequences 3 --length 50 --seed 5 --out @OUT@
kill_mid_write hmm-decode -- "$A" -q hmm decode "$W" --model "$WORK/model.json" --out @OUT@
H="$SRC/tests/data/hhmm/two_level"
expect_exit 0 "hhmm fit" -- "$A" -q hhmm fit "$H" --level primitive --top-level activity -o "$WORK/hhmm.json"
kill_mid_write hhmm-decode -- "$A" -q hhmm decode "$H" --model "$WORK/hhmm.json" --out @OUT@

# hmm decode adds its files to an existing folder: a kill leaves that folder as it was.
mkdir -p "$WORK/decoded"
echo keep >"$WORK/decoded/mine.txt"
APPRENTICE_TEST_PAUSE_BEFORE_COMMIT=1 "$A" -q hmm decode "$W" --model "$WORK/model.json" --out "$WORK/decoded" \
  >/dev/null 2>&1 &
pid=$!
while kill -0 "$pid" 2>/dev/null && [[ $(ls -A "$WORK/decoded.partial" 2>/dev/null | wc -l) -lt 2 ]]; do sleep 0.05; done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[[ $(ls "$WORK/decoded") == "mine.txt" ]] && ok || fail "a killed decode changed its existing --out folder"
expect_exit 0 "decode into an existing folder after a kill" -- "$A" -q hmm decode "$W" --model "$WORK/model.json" --out "$WORK/decoded"
n=$(ls "$WORK/decoded"/*.states.labels.csv 2>/dev/null | wc -l)
[[ $n -ge 1 && -f "$WORK/decoded/mine.txt" && ! -e "$WORK/decoded.partial" ]] && ok ||
  fail "decode into an existing folder: $n label files, mine.txt kept?"
finish
