#!/usr/bin/env bash
# End-to-end tests of `apprentice imitate fit|recognize|cost` and `model check`
# of an imitation model, on a generated two-modality dataset
# (imitate_dataset.py): outputs, recognition from either modality, rejection of
# a gesture no model knows, the J_tot matrix, determinism across thread
# counts, the schema, and bad input with its exit code and message.
# Usage: imitate_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -u
A="$1"
SRC="$2"
source "$SRC/tests/cli/test_lib.sh"

GEN="$SRC/tests/cli/imitate_dataset.py"
D="$WORK/d"
python3 "$GEN" "$D"
M="--modalities hand=hand_*,joints=joint_*"

# --- fit ---------------------------------------------------------------------------
expect_exit 0 "fit" -- "$A" imitate fit "$D" $M --states 1..6 --frames 60 -o "$WORK/m.json" --json "$WORK/fit.json"
contains "$WORK/out" "modality hand: 3 channels of stream hand (hand_x, hand_y, hand_z)" "fit names the modalities"
contains "$WORK/out" "gesture line: 4 demonstrations; PCA components hand 1" "fit prints the components"
contains "$WORK/out" "states  log-likelihood  parameters" "fit prints the BIC table"
contains "$WORK/out" "wrote $WORK/m.json: 3 gestures over 2 modalities, 60 frames" "fit says what it wrote"
python3 - "$WORK/fit.json" <<'PY' && ok || fail "fit --json: components and one BIC row per state count"
import json, sys
j = json.load(open(sys.argv[1]))
assert [g["name"] for g in j["gestures"]] == ["circle", "line", "wave"], j
for g in j["gestures"]:
    assert [r["states"] for r in g["selection"]] == [1, 2, 3, 4, 5, 6]
    assert g["modalities"]["hand"]["components"] in (1, 2)
PY
expect_exit 0 "model check" -- "$A" model check "$WORK/m.json"
contains "$WORK/out" "valid imitation model (version 1), 3 gestures by 'class', 60 frames" "model check"
expect_exit 0 "model check --json" -- "$A" model check "$WORK/m.json" --json -
contains "$WORK/out" '"kind": "imitation"' "model check --json"

# The default modality: every channel of the primary stream.
expect_exit 0 "fit with the default modality" -- "$A" imitate fit "$D" --states 2 --frames 30 -o "$WORK/m1.json"
contains "$WORK/out" "modality hand: 3 channels of stream hand" "the default modality is the primary stream"

# The same model for any thread count (the provenance records the threads).
expect_exit 0 "fit --threads 1" -- "$A" imitate fit "$D" $M --states 1..4 --frames 40 --threads 1 -o "$WORK/t1.json" -q
expect_exit 0 "fit --threads 2" -- "$A" imitate fit "$D" $M --states 1..4 --frames 40 --threads 2 -o "$WORK/t2.json" -q
python3 - "$WORK/t1.json" "$WORK/t2.json" <<'PY' && ok || fail "the model depends on the thread count"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
del a["provenance"], b["provenance"]
assert a == b
PY

# --- recognize ---------------------------------------------------------------------
expect_exit 0 "recognize" -- "$A" imitate recognize "$D" --model "$WORK/m.json"
contains "$WORK/out" "observed modalities: hand+joints" "recognize names the observed modalities"
contains "$WORK/out" "accuracy: 12 of 12 (100.0 %)" "recognize from both modalities"
expect_exit 0 "recognize --from hand" -- "$A" imitate recognize "$D" --model "$WORK/m.json" --from hand --json "$WORK/r.json"
contains "$WORK/out" "accuracy: 12 of 12 (100.0 %)" "recognize from the hand path only"
python3 - "$WORK/r.json" <<'PY' && ok || fail "recognize --json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["observed"] == "hand" and j["accuracy"] == 1.0 and j["with_truth"] == 12, j
d = j["demonstrations"][0]
assert d["truth"] == "circle" and d["best"] == "circle" and set(d["per_frame"]) == {"circle", "line", "wave"}
assert d["accepted"] == (d["score"] >= 0)
PY
expect_exit 0 "recognize --from joints" -- "$A" imitate recognize "$D" --model "$WORK/m.json" --from joints
contains "$WORK/out" "accuracy: 12 of 12 (100.0 %)" "recognize from the joints only"

# Open set: models of circle and line only; the waves are answered unknown.
python3 "$GEN" "$WORK/known" --without wave
expect_exit 0 "fit without the wave" -- "$A" imitate fit "$WORK/known" $M --states 1..6 --frames 60 -o "$WORK/k.json" -q
expect_exit 0 "recognize --reject" -- "$A" imitate recognize "$D" --model "$WORK/k.json" --reject --json "$WORK/k.json.out"
python3 - "$WORK/k.json.out" <<'PY' && ok || fail "--reject: every wave is unknown"
import json, sys
j = json.load(open(sys.argv[1]))
waves = [d for d in j["demonstrations"] if d["truth"] == "wave"]
assert len(waves) == 4 and all(d["answer"] == "unknown" and not d["accepted"] for d in waves), waves
known = [d for d in j["demonstrations"] if d["truth"] != "wave"]
assert max(d["score"] for d in waves) < max(d["score"] for d in known)
PY

# --- cost --------------------------------------------------------------------------
expect_exit 0 "cost" -- "$A" imitate cost "$D" --model "$WORK/m.json" --json "$WORK/c.json"
contains "$WORK/out" "gesture  demos  circle" "cost prints the J_tot matrix"
python3 - "$WORK/c.json" <<'PY' && ok || fail "cost: each gesture's own model has the lowest J_tot"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["models"] == ["circle", "line", "wave"]
for row in j["matrix"]:
    own = j["models"].index(row["truth"])
    assert row["demonstrations"] == 4 and min(row["j_tot"]) == row["j_tot"][own], row
    assert all(0 <= v <= 1 for v in row["j_tot"])
d = j["demonstrations"][0]["models"]["circle"]
assert set(d["modalities"]) == {"hand", "joints"} and len(d["e"]) == len(d["w"]) == len(d["j"])
PY
expect_exit 0 "cost --from hand" -- "$A" imitate cost "$D" --model "$WORK/m.json" --from hand
contains "$WORK/out" "observed: hand" "cost from the hand path"

# --- schema --------------------------------------------------------------------------
if python3 -c 'import jsonschema' 2>/dev/null; then
  python3 - "$SRC/docs/schemas/model-imitation.schema.json" "$SRC/tests/data/golden/imitation_v1.json" "$WORK/m.json" <<'PY' && ok || fail "schema: the golden file or a fitted model does not validate, or a bad edit does"
import copy, json, sys, jsonschema
validator = jsonschema.Draft202012Validator(json.load(open(sys.argv[1])))
for path in sys.argv[2:]:
    errors = [e.message for e in validator.iter_errors(json.load(open(path)))]
    assert not errors, (path, errors[:3])
gold = json.load(open(sys.argv[2]))
for edit in (lambda j: j.update(rejection_rule="vote"), lambda j: j["modalities"][0].update(sigma_min=-1),
             lambda j: j["gestures"][0]["hmm"]["emission"].update(type="categorical"),
             lambda j: j["gestures"][0]["thresholds"][0].update(margin=-1), lambda j: j.update(frames=1),
             lambda j: j["gestures"][0]["pca"][0].update(whiten=True)):
    bad = copy.deepcopy(gold)
    edit(bad)
    assert list(validator.iter_errors(bad)), "the schema accepts a bad edit"
PY
else
  echo "skipped: the schema check (python3 without jsonschema)"
fi

# --- bad input ---------------------------------------------------------------------
expect_exit 2 "a glob matching nothing" -- "$A" imitate fit "$D" --modalities "hand=foot_*" -o "$WORK/x.json"
contains "$WORK/err" "modality hand: 'foot_*' matches no channel, expected a glob over the channels: hand_x" "a glob matching nothing"
expect_exit 2 "an unknown channel name" -- "$A" imitate fit "$D" --modalities "hand=hand_x|hand_w" -o "$WORK/x.json"
[[ -e "$WORK/x.json" ]] && fail "a refused fit wrote a model" || ok
expect_exit 2 "a modality over two streams" -- "$A" imitate fit "$D" --modalities "all=*_1|hand_*" -o "$WORK/x.json"
contains "$WORK/err" "modality all ('*_1|hand_*') matches channels of two streams (hand and joints" "a modality over two streams"
expect_exit 2 "a channel in two modalities" -- "$A" imitate fit "$D" --modalities "a=hand_*,b=hand_x" -o "$WORK/x.json"
contains "$WORK/err" "channel hand_x of stream hand is matched by modalities a and b" "a channel in two modalities"
expect_exit 2 "a malformed --modalities" -- "$A" imitate fit "$D" --modalities "hand" -o "$WORK/x.json"
contains "$WORK/err" "--modalities entry 'hand': expected NAME=GLOB" "a malformed --modalities"
expect_exit 2 "a bad --sigma-min" -- "$A" imitate fit "$D" $M --sigma-min hand=-1 -o "$WORK/x.json"
contains "$WORK/err" "--sigma-min entry 'hand=-1': expected MODALITY=VALUE" "a bad --sigma-min"
expect_exit 2 "--sigma-max of an unknown modality" -- "$A" imitate fit "$D" $M --sigma-max foot=1 -o "$WORK/x.json"
contains "$WORK/err" "sigma of modality 'foot': no such modality, expected one of: hand, joints" "--sigma-max of an unknown modality"
expect_exit 2 "a bad --states" -- "$A" imitate fit "$D" $M --states 3..2 -o "$WORK/x.json"
contains "$WORK/err" "--states 3..2: expected MIN..MAX" "a bad --states"
expect_exit 2 "a bad --rule" -- "$A" imitate fit "$D" $M --rule vote -o "$WORK/x.json"
contains "$WORK/err" "rejection rule 'vote': expected margin or likelihood" "a bad --rule"
expect_exit 2 "the model over the dataset" -- "$A" imitate fit "$D" $M -o "$D/dataset.json"
python3 "$GEN" "$WORK/nolabel" --no-class
expect_exit 3 "a dataset without the label key" -- "$A" imitate fit "$WORK/nolabel" $M -o "$WORK/x.json"
contains "$WORK/err" "dataset.json: demonstration circle_s0 has no metadata 'class'" "a dataset without the label key"
expect_exit 3 "--label-key absent from the dataset" -- "$A" imitate fit "$D" $M --label-key gesture -o "$WORK/x.json"
contains "$WORK/err" "has no metadata 'gesture'" "--label-key absent from the dataset"
expect_exit 2 "--from an unknown modality" -- "$A" imitate recognize "$D" --model "$WORK/m.json" --from foot
contains "$WORK/err" "modality 'foot' is not in the model, expected one of: hand, joints" "--from an unknown modality"
expect_exit 2 "cost --from an unknown modality" -- "$A" imitate cost "$D" --model "$WORK/m.json" --from hand,foot
python3 "$GEN" "$WORK/handonly" --one-stream
expect_exit 3 "a dataset without a modality's stream" -- "$A" imitate recognize "$WORK/handonly" --model "$WORK/m.json"
contains "$WORK/err" "demonstration circle_s0: no stream joints (modality joints)" "a dataset without a modality's stream"
# ... which recognises from the hand path of a model of one modality.
expect_exit 0 "recognize a one-stream dataset with --from" -- "$A" imitate recognize "$WORK/handonly" --model "$WORK/m1.json"
# Unlabelled demonstrations are recognised without an accuracy.
expect_exit 0 "recognize without truth" -- "$A" imitate recognize "$WORK/nolabel" --model "$WORK/m.json"
grep -q "accuracy" "$WORK/out" && fail "an accuracy without truth" || ok
python3 - "$WORK/m.json" "$WORK/bad.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["gestures"][1]["thresholds"].pop()
json.dump(j, open(sys.argv[2], "w"))
PY
expect_exit 3 "a model without a threshold" -- "$A" imitate recognize "$D" --model "$WORK/bad.json"
contains "$WORK/err" "bad.json:/gestures/1: gesture line: expected 3 thresholds" "a model without a threshold"
expect_exit 3 "model check of a bad model" -- "$A" model check "$WORK/bad.json"
expect_exit 3 "a model of another kind" -- "$A" imitate cost "$D" --model "$SRC/tests/data/golden/hmm_v1_gaussian_diag.json"
contains "$WORK/err" "kind" "a model of another kind"

finish
