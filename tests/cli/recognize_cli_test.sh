#!/usr/bin/env bash
# End-to-end tests of `apprentice recognize fit|run` on the tiny gesture
# dataset of tiny_gesture_dataset.sh: a recogniser fitted on the training
# subjects of one `eval --method svm-hmm --protocol louo` fold labels the held-out
# trials as that fold did (frame accuracy and segments of eval's result file),
# `model check` reads it, the same fit gives the same bytes, and bad input is
# refused with the documented exit codes.
#   recognize_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"
# shellcheck source=tiny_gesture_dataset.sh
source "$(dirname "$0")/tiny_gesture_dataset.sh"

D="$WORK/tiny"
make_tiny_gesture_dataset "$D"
FAST=(--features all --scaling z-score --sigma 0 --subsample 2)

# --- help --------------------------------------------------------------------------
expect_exit 0 "recognize --help" -- "$A" recognize --help
contains "$WORK/out" "apprentice recognize fit jigsaws-kt -o kt.json" "recognize --help"
expect_exit 0 "recognize fit --help" -- "$A" recognize fit --help
contains "$WORK/out" "--transition-pseudo-count" "recognize fit --help"
expect_exit 0 "recognize run --help" -- "$A" recognize run --help
contains "$WORK/out" "<id>.labels.csv" "recognize run --help"

# --- fit on an eval fold's training subjects, run on its held-out trials ------------
expect_exit 0 "eval svm-hmm louo" -- "$A" --quiet eval "$D" --method svm-hmm --protocol louo "${FAST[@]}" --json "$WORK/eval.json"
expect_exit 0 "recognize fit" -- "$A" recognize fit "$D" -o "$WORK/r.json" --train S2_1,S2_2,S3_1,S3_2 "${FAST[@]}"
contains "$WORK/out" "wrote $WORK/r.json: 3 labels at level gesture from 4 training demonstrations" "fit summary"
expect_exit 0 "recognize run" -- "$A" recognize run "$D" --model "$WORK/r.json" --out "$WORK/labels" --ids S1_1,S1_2
contains "$WORK/out" "wrote $WORK/labels: 2 label files (level gesture)" "run summary"
python3 - "$WORK/eval.json" "$WORK/labels" "$D" <<'PY' && ok || fail "run's labels are not eval's for the held-out subject"
import csv, json, sys
result = json.load(open(sys.argv[1]))
trials = {t["id"]: t for t in result["trials"]}
for trial in ("S1_1", "S1_2"):
    def frames(path):
        labels = []
        for row in csv.DictReader(open(path)):
            labels += [row["label"]] * (int(row["end"]) - int(row["start"]))
        return labels
    predicted = frames(f"{sys.argv[2]}/{trial}.labels.csv")
    truth = frames(f"{sys.argv[3]}/{trial}.labels.csv")
    lead = len(predicted) - len(truth)  # the unlabelled lead-in frames
    assert lead == 4, lead
    scored = predicted[lead:]
    accuracy = sum(p == t for p, t in zip(scored, truth)) / len(truth)
    runs = sum(1 for i, p in enumerate(scored) if i == 0 or scored[i - 1] != p)
    assert trials[trial]["fold"] == "subject S1", trials[trial]["fold"]
    assert abs(accuracy - trials[trial]["frame_accuracy"]) < 1e-12, (trial, accuracy, trials[trial])
    assert runs == trials[trial]["predicted_segments"], (trial, runs, trials[trial])
PY

# --- model check, same bytes, the schema -------------------------------------------
expect_exit 0 "model check" -- "$A" model check "$WORK/r.json"
contains "$WORK/out" "valid svm-hmm-recognizer (version 1), 3 labels at level 'gesture' (G1, G2, G3)" "model check"
expect_exit 0 "model check --json" -- "$A" model check "$WORK/r.json" --json "$WORK/check.json"
contains "$WORK/check.json" '"kind": "svm-hmm-recognizer"' "model check --json"
expect_exit 0 "recognize fit again" -- "$A" recognize fit "$D" -o "$WORK/r2.json" --train S2_1,S2_2,S3_1,S3_2 "${FAST[@]}"
python3 - "$WORK/r.json" "$WORK/r2.json" <<'PY' && ok || fail "the same fit wrote other model members"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for j in (a, b):
    j.pop("provenance")  # the command line and time differ
assert a == b
PY
if python3 -c 'import jsonschema, referencing' 2>/dev/null; then
  python3 - "$SRC/docs/schemas" "$WORK/r.json" <<'PY' && ok || fail "schema: a fitted recogniser does not validate, or a bad edit does"
import copy, json, sys, jsonschema
from referencing import Registry, Resource
schemas = [json.load(open(f"{sys.argv[1]}/{name}.schema.json"))
           for name in ("model-svm-hmm-recognizer", "model-hmm", "pipeline")]
registry = Registry().with_resources([(s["$id"], Resource.from_contents(s)) for s in schemas])
validator = jsonschema.Draft202012Validator(schemas[0], registry=registry)
good = json.load(open(sys.argv[2]))
errors = [e.message for e in validator.iter_errors(good)]
assert not errors, errors[:3]
for edit in (lambda j: j.update(kind="hmm"), lambda j: j["hmm"].update(decode="greedy"),
             lambda j: j["hmm"]["actions"][0].update(states=0), lambda j: j.update(labels=[]),
             lambda j: j.update(extra=1)):
    bad = copy.deepcopy(good)
    edit(bad)
    assert list(validator.iter_errors(bad)), "the schema accepts a bad edit"
PY
else
  echo "skipped: the schema check (python3 without jsonschema)"
fi

# --- bad input ---------------------------------------------------------------------
expect_exit 2 "an unknown --train id" -- "$A" recognize fit "$D" -o "$WORK/x.json" --train S9_1,S2_1 "${FAST[@]}"
contains "$WORK/err" '--train: expected ids of demonstrations of "tiny", found "S9_1"' "an unknown --train id"
[[ -e "$WORK/x.json" ]] && fail "a refused fit wrote a model" || ok
expect_exit 2 "a level the dataset lacks" -- "$A" recognize fit "$D" -o "$WORK/x.json" --level task
expect_exit 2 "one training subject's trial" -- "$A" recognize fit "$D" -o "$WORK/x.json" --train S2_1 "${FAST[@]}"
expect_exit 2 "a bad --decode" -- "$A" recognize fit "$D" -o "$WORK/x.json" --decode greedy
expect_exit 2 "output onto the dataset" -- "$A" recognize fit "$D" -o "$D/dataset.json"
printf '{"format": "apprentice-model", "version": 1, "kind": "svm-hmm-recognizer", "provenance": {}}\n' >"$WORK/bad.json"
expect_exit 3 "a malformed model" -- "$A" recognize run "$D" --model "$WORK/bad.json" --out "$WORK/l2"
contains "$WORK/err" "bad.json" "a malformed model names the file"
[[ -e "$WORK/l2" ]] && fail "a refused run wrote a folder" || ok
expect_exit 3 "model check of a malformed model" -- "$A" model check "$WORK/bad.json"
expect_exit 2 "run into a non-empty folder" -- "$A" recognize run "$D" --model "$WORK/r.json" --out "$WORK/labels"
expect_exit 2 "an unknown --ids id" -- "$A" recognize run "$D" --model "$WORK/r.json" --out "$WORK/l3" --ids nope

finish
