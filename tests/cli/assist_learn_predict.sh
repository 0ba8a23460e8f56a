#!/usr/bin/env bash
# End-to-end tests of `apprentice assist learn` and `assist predict` on a small
# generated dataset (three 3-D primitives A B C repeated, labelled by phase):
# learn -> model check (text, --json, the schema) -> predict --level, the
# output folder written at once, a refused existing folder, a corrupt model
# (exit 3 at its JSON Pointer, no output), usage errors (exit 2).
#   assist_learn_predict.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

D="$WORK/d"
python3 - "$D" <<'PY' || fail "generate the dataset"
import json, math, os, random, sys
root = sys.argv[1]
os.makedirs(root)
rng = random.Random(4)
channels = ["a_x", "a_y", "b_z"]
demos = []
for r in range(4):
    rid = f"rec_{r + 1}"
    rows, labels = [], []
    for _ in range(3):
        for kind in range(3):
            n = rng.randint(30, 45)
            start = len(rows)
            for t in range(n):
                rows.append([3.0 * ((kind + d) % 3) + 0.5 * t / n + rng.gauss(0, 0.05) for d in range(3)])
            labels.append((start, len(rows), "ABC"[kind]))
    with open(f"{root}/{rid}.robot.csv", "w") as f:
        f.write(",".join(channels) + "\n")
        for row in rows:
            f.write(",".join(repr(v) for v in row) + "\n")
    with open(f"{root}/{rid}.phase.labels.csv", "w") as f:
        f.write("start,end,label\n")
        for s, e, l in labels:
            f.write(f"{s},{e},{l}\n")
    demos.append({"id": rid, "streams": {"robot": {"file": f"{rid}.robot.csv", "rate_hz": 20}},
                  "labels": {"phase": {"file": f"{rid}.phase.labels.csv", "units": "frames"}}})
json.dump({"format": "apprentice-dataset", "version": 1, "name": "abc",
           "streams": [{"name": "robot", "channels": [{"name": c} for c in channels]}],
           "levels": {"phase": ["A", "B", "C"]}, "demonstrations": demos},
          open(f"{root}/dataset.json", "w"), indent=2)
PY

expect_exit 2 "absurd --rate" -- "$A" assist learn "$D" -o "$WORK/absurd.json" --rate 1e9
[[ ! -e "$WORK/absurd.json" ]] || fail "absurd --rate left a model file"
expect_exit 0 "assist learn --help" -- "$A" assist learn --help
contains "$WORK/out" "--channels" "learn --help"
expect_exit 0 "assist learn" -- "$A" assist learn "$D" -o "$WORK/t.json" --recordings rec_1 rec_2 rec_3 --cutoff 50 --states 3
contains "$WORK/out" "$WORK/t.json: 3 recordings" "learn summary"
expect_exit 2 "--cutoff excludes --relative-cutoff" -- "$A" assist learn "$D" -o "$WORK/both.json" --cutoff 50 --relative-cutoff 0.2
[[ ! -e "$WORK/both.json" ]] || fail "--cutoff with --relative-cutoff left a model file"
expect_exit 0 "learn --json" -- "$A" assist learn "$D" -o "$WORK/t2.json" --channels 'a_*' --json "$WORK/learn.json" -q
contains "$WORK/learn.json" '"channels": [' "learn JSON"
if python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["channels"] == ["a_x", "a_y"]' "$WORK/learn.json"; then ok; else fail "--channels a_* picks a_x, a_y"; fi

expect_exit 0 "model check" -- "$A" model check "$WORK/t.json"
contains "$WORK/out" "valid primitive-tree model (version 1), 3 channels, 3 states per primitive" "model check text"
expect_exit 0 "model check --json" -- "$A" model check "$WORK/t.json" --json "$WORK/check.json"
contains "$WORK/check.json" '"kind": "primitive-tree"' "model check JSON"
if python3 -c 'import jsonschema' 2>/dev/null; then
  python3 - "$SRC/docs/schemas/model-primitive-tree.schema.json" "$SRC/tests/data/golden/primitive_tree_v1.json" "$WORK/t.json" "$WORK/t2.json" <<'PY' && ok || fail "schema: the golden file or a learned model does not validate, or a bad edit does"
import copy, json, sys, jsonschema
validator = jsonschema.Draft202012Validator(json.load(open(sys.argv[1])))
for path in sys.argv[2:]:
    errors = [e.message for e in validator.iter_errors(json.load(open(path)))]
    assert not errors, (path, errors[:3])
gold = json.load(open(sys.argv[2]))
for edit in (lambda j: j.update(rate=-1), lambda j: j["options"]["window"].update(policy="thirds"),
             lambda j: j["nodes"][0].update(parent=-2), lambda j: j["graph"][0].update(count=0),
             lambda j: j["nodes"][0]["model"]["hmm"]["variances"][0].__setitem__(0, 0.0)):
    bad = copy.deepcopy(gold)
    edit(bad)
    assert list(validator.iter_errors(bad)), "the schema accepts a bad edit"
PY
else
  echo "skipped: the schema check (python3 without jsonschema)"
fi

expect_exit 0 "assist predict --level" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/p" --level phase --recordings rec_4 --json "$WORK/p.json"
contains "$WORK/out" "phase: frame accuracy" "predict summary"
for f in rec_4.predict.csv rec_4.segments.csv scores.json; do
  [[ -f "$WORK/p/$f" ]] && ok || fail "predict wrote no $f"
done
[[ -e "$WORK/p.partial" ]] && fail "predict left p.partial" || ok
contains "$WORK/p/rec_4.predict.csv" "node,state,part,mean_a_x,mean_a_y,mean_b_z,var_a_x" "predict CSV header"
contains "$WORK/p/rec_4.segments.csv" "start,end,node" "segments CSV header"
python3 - "$WORK/p.json" <<'PY' && ok || fail "predict scores"
import json, sys
s = json.load(open(sys.argv[1]))["scores"]
assert s["frame_accuracy"] > 0.6, s
assert 0 <= s["edit_score"] <= 1 and s["predicted_frames"] > 100, s
assert set(s["rmse"]) == {"a", "b"} and all(0 < v < 4 for v in s["rmse"].values()), s
PY
# Without --learn the model file's tree is used as it is: the same output twice.
contains "$WORK/t.json" '"anchor": "observed"' "learn keeps the default anchor"
python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["anchor"] == "observed"' "$WORK/p.json" && ok || fail "predict names the model's anchor"
expect_exit 0 "predict --anchor model" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/pm" --level phase --recordings rec_4 --anchor model --json "$WORK/pm.json" -q
python3 - "$WORK/p.json" "$WORK/pm.json" <<'PYTHON' && ok || fail "predict --anchor model"
import json, sys
p, m = (json.load(open(f)) for f in sys.argv[1:])
assert m["anchor"] == "model", m["anchor"]
# The replay's recognition does not depend on the anchor, its predictions do.
assert m["scores"]["frame_accuracy"] == p["scores"]["frame_accuracy"]
assert m["scores"]["rmse"] != p["scores"]["rmse"], (m["scores"]["rmse"], p["scores"]["rmse"])
assert m["scores"]["rmse_hold"] == p["scores"]["rmse_hold"]
PYTHON
expect_exit 2 "learn --anchor frame" -- "$A" assist learn "$D" -o "$WORK/anchor.json" --anchor frame
contains "$WORK/err" "--anchor" "the --anchor usage error names the option"
[[ ! -e "$WORK/anchor.json" ]] || fail "a refused --anchor left a model file"
expect_exit 2 "predict --anchor frame" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/pa" --anchor frame
[[ ! -e "$WORK/pa" ]] || fail "a refused --anchor left an output folder"
expect_exit 0 "learn --anchor model" -- "$A" assist learn "$D" -o "$WORK/tm.json" --recordings rec_1 --states 3 --anchor model -q
if grep -q '"anchor"' "$WORK/tm.json"; then fail "learn --anchor model wrote an anchor"; else ok; fi
expect_exit 0 "predict again" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/p2" --level phase --recordings rec_4 -q
cmp -s "$WORK/p/rec_4.predict.csv" "$WORK/p2/rec_4.predict.csv" && ok || fail "two replays differ"
expect_exit 0 "predict --learn" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/p3" --learn -q

expect_exit 2 "predict into a non-empty folder" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/p"
expect_exit 2 "a channel glob matching nothing" -- "$A" assist learn "$D" -o "$WORK/x.json" --channels 'c_*'
contains "$WORK/err" "matches no channel" "glob message"
expect_exit 2 "an unknown recording" -- "$A" assist learn "$D" -o "$WORK/x.json" --recordings rec_9
expect_exit 2 "an unknown level" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/x" --level task
[[ -e "$WORK/x.json" || -e "$WORK/x" ]] && fail "a refused command wrote output" || ok

# A SIGKILL just before the folder's commit (the test hook of
# io/folder_transaction.h) leaves no output folder; a rerun writes it.
APPRENTICE_TEST_PAUSE_BEFORE_COMMIT=1 "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/k" -q &
pid=$!
for _ in $(seq 600); do
  [[ -f "$WORK/k.partial/.apprentice-partial" && $(ls -A "$WORK/k.partial" | wc -l) -ge 9 ]] && break
  sleep 0.05
done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[[ -e "$WORK/k" ]] && fail "a killed predict left its output folder" || ok
expect_exit 0 "predict after a killed run" -- "$A" assist predict "$D" --model "$WORK/t.json" --out "$WORK/k" -q
[[ -f "$WORK/k/rec_1.predict.csv" && ! -e "$WORK/k.partial" ]] && ok || fail "the rerun after a kill"

python3 - "$WORK/t.json" "$WORK/bad.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["nodes"][0]["model"]["hmm"]["transitions"][0][0] = 2.0
json.dump(j, open(sys.argv[2], "w"))
PY
expect_exit 3 "a corrupt model (model check)" -- "$A" model check "$WORK/bad.json"
contains "$WORK/err" "bad.json:/nodes/0/model/hmm/transitions/0" "model check error pointer"
expect_exit 3 "a corrupt model (predict)" -- "$A" assist predict "$D" --model "$WORK/bad.json" --out "$WORK/x"
[[ -e "$WORK/x" || -e "$WORK/x.partial" ]] && fail "a corrupt model left output" || ok

finish
