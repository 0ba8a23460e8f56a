#!/usr/bin/env bash
# End-to-end tests of `apprentice eval --method imitation` (seed 002 under a
# protocol, issue 17): on a generated two-modality dataset (imitate_dataset.py)
# the closed-set table and JSON (per-fold states and PCA components), the
# open set with the imitation rejection rule (its name in the JSON, the
# schema, the same bytes for --threads 1 and 2, `results table`), seed 002's
# split on the demonstrator recognised from the hand path, and the usage
# errors (exit 2).
#   eval_imitation_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

D="$WORK/d"
python3 "$SRC/tests/cli/imitate_dataset.py" "$D"
IM=(--method imitation --protocol louo --modalities 'hand=hand_*,joints=joint_*' --states 1..6 --frames 40)

expect_exit 0 "eval --help" -- "$A" eval --help
contains "$WORK/out" "imitation         seed 002" "help describes the method"
contains "$WORK/out" "--modalities" "help names --modalities"
contains "$WORK/out" "--from" "help names --from"

# --- closed set, from the hand path only ---------------------------------------------
expect_exit 0 "closed set from hand" -- "$A" eval "$D" "${IM[@]}" --from hand --json "$WORK/closed.json"
contains "$WORK/out" "imitation on two-modalities (louo), percent" "table title"
python3 - "$WORK/closed.json" <<'PY' && ok || fail "closed-set result JSON"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["method"] == "imitation" and r["overall"]["series"] == 12, r["overall"]
assert r["overall"]["accuracy"] == 1.0, r["overall"]
assert "auroc" not in r["overall"], r["overall"].keys()
c = r["configuration"]
assert c["from"] == ["hand"] and c["frames"] == 40 and c["max_states"] == 6, c
assert [m["name"] for m in c["modalities"]] == ["hand", "joints"], c
assert len(r["folds"]) == 4
for f in r["folds"]:
    d = f["details"]
    assert set(d["states"]) == {"circle", "line", "wave"}, d
    assert all(1 <= n <= 6 for n in d["states"].values()), d
    assert all(set(v) == {"hand", "joints"} for v in d["components"].values()), d
    assert "rejection_thresholds" not in d
PY

# --- open set: the seed's margin rule ----------------------------------------------
expect_exit 0 "open set, 1 thread" -- "$A" --threads 1 eval "$D" "${IM[@]}" --from hand --open-set 1 --seed 2 --json "$WORK/one.json"
contains "$WORK/out" "open set (1 held out per fold, rule margin)" "open-set table names the rule"
expect_exit 0 "open set, 2 threads" -- "$A" --threads 2 eval "$D" "${IM[@]}" --from hand --open-set 1 --seed 2 --json "$WORK/two.json"
expect_exit 0 "open set, likelihood rule" -- "$A" eval "$D" "${IM[@]}" --open-set 1 --rule likelihood --rejection-quantile 0.2 --json "$WORK/lik.json"
python3 - "$WORK/one.json" "$WORK/two.json" "$WORK/lik.json" "$WORK/closed.json" "$SRC/docs/schemas/evaluation-result.schema.json" <<'PY' && ok || fail "open-set result JSON"
import json, sys
one, two, lik, closed, schema = (json.load(open(p)) for p in sys.argv[1:])
try:  # The schema where python3 has jsonschema.
    import jsonschema
    for r in (one, closed):
        jsonschema.validate(r, schema)
except ImportError:
    pass
o = one["overall"]
assert o["rejection_threshold_rule"] == "margin", o
assert o["open_set"]["known"] + o["open_set"]["unknown"] == 12, o
assert o["auroc"] is not None and 0 <= o["auroc"] <= 1, o
for f in one["folds"]:
    for p in f["predictions"]:
        assert p["accepted"] == (p["score"] >= 0), p
        assert p["predicted"] == (p["best_class"] if p["accepted"] else None), p
    assert set(f["details"]["rejection_thresholds"]) == set(f["details"]["states"]), f["details"]
    assert len(f["details"]["states"]) == 2, f["details"]
assert one["configuration"]["rule"] == "margin" and one["configuration"]["reject_quantile"] == 0.1
assert lik["overall"]["rejection_threshold_rule"] == "likelihood"
assert lik["configuration"]["reject_quantile"] == 0.2 and lik["configuration"]["from"] == []
for r in (one, two):
    r.pop("seconds"); r.pop("provenance")
    for f in r["folds"]:
        f.pop("seconds")
assert json.dumps(one, sort_keys=True) == json.dumps(two, sort_keys=True), "threads changed the result"
PY
expect_exit 0 "results table" -- "$A" results table "$WORK/one.json" "$WORK/closed.json"
contains "$WORK/out" "| imitation (open set 1) | louo |" "results table marks the open-set row"

# --- seed 002 section 4: train on subjects 1-4 (both modalities), test from the hand path --
expect_exit 0 "generate seed002" -- "$A" -q dataset generate seed002 --out "$WORK/s"
expect_exit 0 "seed002 split from hand" -- "$A" eval "$WORK/s" --method imitation --protocol split --modalities 'hand=hand_*,joints=joint_*' --from hand --json "$WORK/s.json"
python3 - "$WORK/s.json" <<'PY' && ok || fail "seed002 split result"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["overall"]["series"] == 24, r["overall"]
assert r["overall"]["accuracy"] >= 0.75, r["overall"]
d = r["folds"][0]["details"]
assert set(d["states"]) == {"A", "B", "C", "wave", "knock", "drink"}, d
assert all(1 <= n <= 20 for n in d["states"].values()), d
PY

# --- usage errors (exit 2) ---------------------------------------------------------
expect_exit 2 "unknown --from modality" -- "$A" eval "$D" "${IM[@]}" --from gaze
contains "$WORK/err" "gaze" "unknown modality named"
expect_exit 2 "empty --from entry" -- "$A" eval "$D" "${IM[@]}" --from hand,
contains "$WORK/err" "--from \"hand,\": expected comma-separated modality names, found an empty one" "empty --from entry"
expect_exit 2 "pattern matching nothing" -- "$A" eval "$D" --method imitation --protocol louo --modalities 'hand=nothing_*'
contains "$WORK/err" "nothing_*" "pattern named"
expect_exit 2 "bad rule" -- "$A" eval "$D" "${IM[@]}" --rule nearest
contains "$WORK/err" "margin" "rule names the choices"
expect_exit 2 "bad states" -- "$A" eval "$D" "${IM[@]}" --states 6..2
expect_exit 2 "bad topology" -- "$A" eval "$D" "${IM[@]}" --topology circular
contains "$WORK/err" "--topology circular" "topology named"
expect_exit 2 "--modalities with hmm-class" -- "$A" eval "$D" --method hmm-class --protocol louo --modalities 'hand=hand_*'
contains "$WORK/err" '--modalities: expected --method imitation, found "hmm-class"' "imitation options refused elsewhere"
expect_exit 2 "--from with svm" -- "$A" eval "$D" --method svm --from hand
contains "$WORK/err" '--from: expected --method imitation, found "svm"' "imitation options refused for per-frame methods"
expect_exit 2 "quantile without open set" -- "$A" eval "$D" "${IM[@]}" --rejection-quantile 0.2
contains "$WORK/err" "--rejection-quantile: expected --open-set K, found a closed-set run" "quantile without open set"
expect_exit 2 "K = classes" -- "$A" eval "$D" "${IM[@]}" --open-set 3
contains "$WORK/err" "the dataset has 3 classes" "K too large"

finish
