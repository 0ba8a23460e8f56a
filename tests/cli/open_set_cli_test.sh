#!/usr/bin/env bash
# End-to-end tests of `apprentice eval --open-set K` (recognition with
# rejection, issue 17) on examples/workbench as three classes: the printed
# open-set table, the result JSON's open-set members (and the schema, where
# python3 has jsonschema), bit-identical results for --threads 1 and 2, the
# report, `results table` reading the file, and the usage errors.
#   open_set_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

C="$WORK/workbench"
mkdir -p "$C"
cp "$SRC"/examples/workbench/*.csv "$C/"
"$A" -q dataset init "$C" --pattern '{class}_{trial}.csv' --stream glove --level operation || fail "dataset init"
HMM=(--method hmm-class --protocol kfold:2 --seed 3)

expect_exit 0 "eval --help" -- "$A" eval --help
contains "$WORK/out" "--open-set" "help names --open-set"
contains "$WORK/out" "--rejection-quantile" "help names --rejection-quantile"

# --- the open-set run --------------------------------------------------------------
expect_exit 0 "open set, 1 thread" -- "$A" --threads 1 eval "$C" "${HMM[@]}" --open-set 1 --json "$WORK/one.json" --report "$WORK/one.html"
contains "$WORK/out" "open set (1 held out per fold, rule per-model-quantile:0.05)" "open-set table title"
contains "$WORK/out" "AUROC" "open-set table header"
[[ -s "$WORK/one.html" ]] && ok || fail "open-set report not written"
expect_exit 0 "open set, 2 threads" -- "$A" --threads 2 eval "$C" "${HMM[@]}" --open-set 1 --json "$WORK/two.json"
expect_exit 0 "closed set" -- "$A" eval "$C" "${HMM[@]}" --json "$WORK/closed.json"
python3 - "$WORK/one.json" "$WORK/two.json" "$WORK/closed.json" <<'PY' && ok || fail "open-set result JSON"
import json, sys
one, two, closed = (json.load(open(p)) for p in sys.argv[1:])
o = one["overall"]
assert o["rejection_threshold_rule"] == "per-model-quantile:0.05", o
assert o["auroc"] is None or 0 <= o["auroc"] <= 1, o
assert o["operating_point_accuracy"] == o["open_set"]["accuracy"], o
assert o["open_set"]["held_out"] == 1 and o["open_set"]["roc"][0]["threshold"] is None, o
assert o["open_set"]["known"] + o["open_set"]["unknown"] == o["series"], o
held = [f["open_set"]["unknown_classes"] for f in one["folds"]]
assert len(held) == 2 and all(len(h) == 1 for h in held) and held[0] != held[1], held
for f in one["folds"]:
    for p in f["predictions"]:
        assert p["accepted"] == (p["score"] >= 0), p
        assert p["predicted"] == (p["best_class"] if p["accepted"] else None), p
        assert p["best_class"] not in f["open_set"]["unknown_classes"], p
    assert set(f["details"]["rejection_thresholds"]) == set(f["details"]["states"]), f["details"]
assert one["configuration"]["open_set"] == 1 and one["configuration"]["rejection_quantile"] == 0.05
# Bit-identical for any thread count, but for the times and the provenance.
for r in (one, two):
    r.pop("seconds"); r.pop("provenance")
    for f in r["folds"]:
        f.pop("seconds")
assert json.dumps(one, sort_keys=True) == json.dumps(two, sort_keys=True), "threads changed the result"
# A closed-set run writes none of it.
assert "auroc" not in closed["overall"] and "open_set" not in closed["configuration"], closed["overall"].keys()
assert all("open_set" not in f for f in closed["folds"])
PY
if python3 -c 'import jsonschema' 2>/dev/null; then
  python3 - "$SRC/docs/schemas/evaluation-result.schema.json" "$WORK/one.json" "$WORK/closed.json" <<'PY' && ok || fail "schema: an open-set or closed-set result does not validate"
import json, sys, jsonschema
schema = json.load(open(sys.argv[1]))
for path in sys.argv[2:]:
    jsonschema.validate(json.load(open(path)), schema)
PY
fi
expect_exit 0 "results table of an open-set result" -- "$A" results table "$WORK/one.json" "$WORK/closed.json"
contains "$WORK/out" "| hmm-class | kfold:2 |" "results table row"
contains "$WORK/out" "| hmm-class (open set 1) | kfold:2 |" "results table marks the open-set row"
contains "$WORK/out" "Recognition with rejection (--open-set K), at the operating point:" "results table open-set table"

# --- usage errors (exit 2) ---------------------------------------------------------
expect_exit 2 "K = classes" -- "$A" eval "$C" "${HMM[@]}" --open-set 3
contains "$WORK/err" "--open-set 3: expected 1 <= K <= classes - 1 = 2 (the dataset has 3 classes" "K too large names the class count"
expect_exit 0 "K = classes - 1: one known class (novelty detection)" -- "$A" eval "$C" "${HMM[@]}" --open-set 2
expect_exit 2 "open set with svm-summary" -- "$A" eval "$C" --method svm-summary --protocol kfold:2 --open-set 1
contains "$WORK/err" '--open-set: expected --method hmm-class or imitation, found "svm-summary"' "svm-summary refused"
expect_exit 2 "open set with a per-frame method" -- "$A" eval "$C" --method svm --level operation --open-set 1
contains "$WORK/err" '--open-set and --rejection-quantile: expected --method hmm-class or imitation, found "svm"' "segmentation method refused"
expect_exit 2 "rejection quantile 1" -- "$A" eval "$C" "${HMM[@]}" --open-set 1 --rejection-quantile 1
contains "$WORK/err" "--rejection-quantile: expected [0, 1), found 1" "quantile out of range"
expect_exit 2 "rejection quantile without --open-set" -- "$A" eval "$C" "${HMM[@]}" --rejection-quantile 0.1
contains "$WORK/err" "--rejection-quantile: expected --open-set K, found a closed-set run" "quantile without open set"
expect_exit 2 "negative K" -- "$A" eval "$C" "${HMM[@]}" --open-set -1

finish
