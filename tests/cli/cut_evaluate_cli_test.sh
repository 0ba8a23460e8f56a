#!/usr/bin/env bash
# End-to-end tests of `apprentice dataset cut` (examples/workbench cut at level
# operation: ids, metadata, frame ranges, streams and labels; bad input and
# its exit code) and `apprentice imitate evaluate` (a generated two-modality
# dataset, imitate_dataset.py: recognition from one modality, retrieval of the
# other, the JSON, and bad options).
# Usage: cut_evaluate_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -u
A="$1"
SRC="$2"
source "$SRC/tests/cli/test_lib.sh"

WB="$SRC/examples/workbench"

# --- dataset cut -------------------------------------------------------------------
expect_exit 0 "cut --help" -- "$A" dataset cut --help
contains "$WORK/out" "apprentice dataset cut kt --level gesture --out kt-gestures" "cut --help examples"
expect_exit 0 "cut" -- "$A" dataset cut "$WB" --level operation --out "$WORK/c"
contains "$WORK/out" "wrote $WORK/c: dataset workbench-operation" "cut says what it wrote"
contains "$WORK/out" "0 skipped with fewer than 2 frames" "cut counts the skipped segments"
expect_exit 0 "check the cut dataset" -- "$A" dataset check "$WORK/c"
python3 - "$WB" "$WORK/c" <<'PY' && ok || fail "cut: one demonstration per segment with its label, source and range"
import csv, json, sys
src, out = sys.argv[1:]
j = json.load(open(out + "/dataset.json"))
demos = {d["id"]: d for d in j["demonstrations"]}
# s1_1.labels.csv: grasp, pour, place (three segments in seconds).
first = demos["s1_1_001"]
assert first["subject"] == "s1" and first["trial"] == 1, first
meta = first["metadata"]
assert meta["class"] == "grasp" and meta["source"] == "s1_1", meta
assert int(meta["source_begin"]) == 0 and int(meta["source_end"]) > 0, meta
second = demos["s1_1_002"]["metadata"]
assert second["class"] == "pour" and second["source_begin"] == meta["source_end"], second
# The cut stream holds exactly the source's frames [begin, end), times included.
b, e = int(second["source_begin"]), int(second["source_end"])
body = [[float(v) for v in r] for r in list(csv.reader(open(src + "/s1_1.csv")))[1:]]
cut = [[float(v) for v in r] for r in list(csv.reader(open(out + "/s1_1_002.glove.csv")))[1:]]
assert cut == body[b:e], (len(cut), b, e)
assert all(d["metadata"]["class"] in ("grasp", "pour", "place") for d in demos.values())
PY
expect_exit 2 "cut into a non-empty folder" -- "$A" dataset cut "$WB" --level operation --out "$WORK/c"
contains "$WORK/err" "exists and is not an empty folder; pass --force to replace it" "cut refuses a non-empty OUT"
expect_exit 0 "cut --force" -- "$A" dataset cut "$WB" --level operation --out "$WORK/c" --force -q
expect_exit 2 "cut at an unknown level" -- "$A" dataset cut "$WB" --level gesture --out "$WORK/c2"
contains "$WORK/err" "operation" "an unknown level names the known ones"
expect_exit 3 "cut keeping nothing" -- "$A" dataset cut "$WB" --level operation --out "$WORK/c3" --min-frames 100000
contains "$WORK/err" "no segment of level operation kept" "cut says why nothing was kept"
[[ ! -e "$WORK/c3" ]] && ok || fail "a failed cut leaves no folder"
expect_exit 2 "cut --min-frames 0" -- "$A" dataset cut "$WB" --level operation --out "$WORK/c4" --min-frames 0
expect_exit 3 "cut of a missing dataset" -- "$A" dataset cut "$WORK/none" --level operation --out "$WORK/c5"

# --- imitate evaluate --------------------------------------------------------------
D="$WORK/d"
python3 "$SRC/tests/cli/imitate_dataset.py" "$D"
M="--modalities hand=hand_*,joints=joint_*"
expect_exit 0 "evaluate" -- "$A" imitate evaluate "$D" $M --from hand --to joints --states 1..4 --frames 40 \
  --groups first=joint_1 --json "$WORK/e.json"
contains "$WORK/out" "recognition of the gesture from hand (louo, 4 folds)" "evaluate names the protocol"
contains "$WORK/out" "RMSE of joints group first (1 channels)" "evaluate prints a table per group"
contains "$WORK/out" "wall time" "evaluate prints the wall time"
python3 - "$WORK/e.json" <<'PY' && ok || fail "evaluate --json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["format"] == "apprentice-imitation-retrieval" and j["from"] == "hand" and j["to"] == "joints", j
assert [g["name"] for g in j["groups"]] == ["all", "first"], j["groups"]
assert len(j["folds"]) == 4 and len(j["segments"]) == 12, j["folds"]
o = j["overall"]
assert o["segments"] == 12 and o["accuracy"] == 1.0, o
r = o["rmse"]
assert set(r) == {"retrieval", "retrieval-true-gesture", "mean-true-gesture", "mean-recognised-gesture"}
# Every gesture recognised: retrieval through the recognised and the true gesture agree.
assert 0 < r["retrieval"]["all"]["absolute"] == r["retrieval-true-gesture"]["all"]["absolute"], r
assert 0 < r["mean-true-gesture"]["first"]["start_given"], r
PY
expect_exit 2 "evaluate --to unknown" -- "$A" imitate evaluate "$D" $M --from hand --to arm
contains "$WORK/err" "--to arm: expected one of the modalities (hand, joints)" "evaluate names the modalities"
expect_exit 2 "evaluate --from = --to" -- "$A" imitate evaluate "$D" $M --from hand --to hand
expect_exit 2 "evaluate with a group matching nothing" -- "$A" imitate evaluate "$D" $M --from hand --to joints --groups v=vel_*
contains "$WORK/err" "--groups over the channels of modality joints: modality v: 'vel_*' matches no channel" "evaluate names the group"
expect_exit 2 "evaluate --protocol bad" -- "$A" imitate evaluate "$D" $M --from hand --to joints --protocol fold
expect_exit 2 "evaluate --interpolation bad" -- "$A" imitate evaluate "$D" $M --from hand --to joints --interpolation quadratic
expect_exit 3 "evaluate a missing dataset" -- "$A" imitate evaluate "$WORK/none" $M --from hand --to joints

finish
