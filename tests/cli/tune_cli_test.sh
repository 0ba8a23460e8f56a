#!/usr/bin/env bash
# End-to-end tests of threshold tuning (issue 21 item 4): `pbd train
# --tune-thresholds [--tune-grid FILE]` on a tiny generated information system
# (the table, the trace, primitives.json and the recordings rewritten as a
# fresh `pbd generate` with the chosen thresholds writes them), an interrupted
# rewrite refused by plain train/evaluate and completed by a rerun, `pbd
# evaluate --protocol subjects --tune-thresholds`, and the usage and input
# errors.
#   tune_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

R="$WORK/is"
GEN=(--subjects 3 --demos-per-operation 6 --processes-per-object 6 --repetitions 1 --seed 4 --objects hammer_big)
GRID="$WORK/grid.json"
cat >"$GRID" <<'JSON'
{"format": "apprentice-pbd-tuning-grid", "version": 1, "search": "joint",
 "bending": {"open_max": [20, 30], "closed_min": [60]},
 "pressure": {"contact_min": [0.5], "strong_min": [2.5, 5]}}
JSON

expect_exit 0 "generate" -- "$A" -q pbd generate --out "$R" "${GEN[@]}"
cp -r "$R" "$WORK/original"

# --- usage and input errors --------------------------------------------------------
expect_exit 2 "--tune-grid without --tune-thresholds" -- "$A" pbd train "$R" --tune-grid "$GRID"
contains "$WORK/err" "requires --tune-thresholds" "--tune-grid alone"
expect_exit 2 "--tune-grid of a missing file" -- "$A" pbd train "$R" --tune-thresholds --tune-grid "$WORK/none.json"
echo '{"format": "apprentice-pbd-tuning-grid", "version": 1, "pressure": {"strong_min": [-1]}}' >"$WORK/bad-grid.json"
expect_exit 3 "a grid with a negative threshold" -- "$A" pbd train "$R" --tune-thresholds --tune-grid "$WORK/bad-grid.json"
contains "$WORK/err" "bad-grid.json:/pressure/strong_min/0: expected newtons > 0" "bad grid names the value"
expect_exit 2 "evaluate --protocol seed --tune-thresholds" -- "$A" pbd evaluate "$R" --protocol seed --tune-thresholds
cmp -s "$R/primitives.json" "$WORK/original/primitives.json" && ok || fail "a refused command changed primitives.json"

# --- train --tune-thresholds -------------------------------------------------------
expect_exit 0 "train --tune-thresholds" -- "$A" pbd train "$R" --no-optimise --tune-thresholds --tune-grid "$GRID"
contains "$WORK/out" "leave-one-subject-out over s1, s2, s3" "the tuning table names the folds"
contains "$WORK/out" "pressure contact/strong" "the tuning table"
contains "$WORK/out" "trace in $R/threshold-tuning.json" "the trace is named"
contains "$WORK/out" "models and configuration written" "training follows"
[[ $(grep -c '^1 ' "$WORK/out") -eq 4 ]] && ok || fail "the table lists the 4 joint points"
contains "$R/threshold-tuning.json" '"status": "done"' "the trace is complete"
contains "$R/threshold-tuning.json" '"format": "apprentice-pbd-threshold-tuning"' "the trace's format"
# The recordings are what a fresh generate with the chosen thresholds writes.
expect_exit 0 "generate with the chosen thresholds" -- "$A" -q pbd generate --out "$WORK/fresh" "${GEN[@]}" --thresholds "$R/primitives.json"
if diff -r -q -x models -x configuration -x threshold-tuning.json -x dataset.json "$R" "$WORK/fresh" >"$WORK/diff"; then ok; else
  fail "rewritten tree differs from a fresh generate"
  head -5 "$WORK/diff"
fi
expect_exit 0 "train the copy, 1 thread" -- "$A" -q --threads 1 pbd train "$WORK/original" --no-optimise --tune-thresholds --tune-grid "$GRID"
cmp -s "$R/primitives.json" "$WORK/original/primitives.json" && ok || fail "the choice depends on the thread count"

# --- an interrupted rewrite ----------------------------------------------------------
sed -i 's/"status": "done"/"status": "rewriting"/' "$R/threshold-tuning.json"
expect_exit 3 "train after an interrupted rewrite" -- "$A" pbd train "$R"
contains "$WORK/err" "threshold-tuning.json:/status" "the refusal names the journal"
contains "$WORK/err" "--tune-thresholds" "the refusal says what to run"
expect_exit 3 "evaluate after an interrupted rewrite" -- "$A" pbd evaluate "$R" --protocol subjects
expect_exit 0 "the rerun completes it" -- "$A" -q pbd train "$R" --no-optimise --tune-thresholds --tune-grid "$GRID"
contains "$R/threshold-tuning.json" '"status": "done"' "the rerun's trace is complete"
cmp -s "$R/primitives.json" "$WORK/fresh/primitives.json" && ok || fail "the rerun chose otherwise"

# --- evaluate --tune-thresholds ------------------------------------------------------
expect_exit 0 "evaluate --protocol subjects --tune-thresholds" -- "$A" pbd evaluate "$R" --protocol subjects --no-optimise --tune-thresholds --tune-grid "$GRID" --json "$WORK/metrics.json"
contains "$WORK/out" "thresholds tuned per fold" "the per-fold table"
[[ $(grep -cE '^s[123] ' "$WORK/out") -eq 3 ]] && ok || fail "one tuned row per held-out subject"
contains "$WORK/metrics.json" '"protocol": "subjects"' "the metrics JSON"

finish
