#!/usr/bin/env bash
# End-to-end tests of `apprentice hhmm fit|decode|score` and `model check` of
# kind hhmm on tests/data/hhmm/two_level (levels primitive and activity; free
# primitives APPRH and RETRT; POUR and DRINK sharing GRASP and TILT): fit ->
# model check -> decode -> score, the decoded label files against the truth,
# determinism, usage errors (exit 2) and bad input (exit 3).
#   hhmm_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

D="$WORK/two_level"
cp -r "$SRC/tests/data/hhmm/two_level" "$D"
M="$WORK/m.json"

# --- help --------------------------------------------------------------------
expect_exit 0 "hhmm fit --help" -- "$A" hhmm fit --help
contains "$WORK/out" "apprentice hhmm fit kt-np --level gesture --top-level task -o hhmm.json" "hhmm fit --help"
contains "$WORK/out" "--semi-supervised" "hhmm fit --help"
contains "$WORK/out" "G3@Suturing" "hhmm fit --help"
expect_exit 0 "hhmm decode --help" -- "$A" hhmm decode --help
contains "$WORK/out" "OUT/<id>.<level>.labels.csv" "hhmm decode --help"
expect_exit 2 "hhmm without command" -- "$A" hhmm
contains "$WORK/err" "fit, decode, score" "hhmm without command"

# --- fit, check, decode, score ---------------------------------------------------
expect_exit 0 "fit" -- "$A" hhmm fit "$D" --level primitive --top-level activity -o "$M"
contains "$WORK/out" "4 activities (activity), 5 primitives (2 shared) over 6 trials" "fit summary"
expect_exit 0 "model check" -- "$A" model check "$M"
contains "$WORK/out" "valid hhmm model (version 1), 4 activities (activity) over 5 primitives (primitive)" "model check"
contains "$WORK/out" "shared primitives: GRASP, TILT" "model check"
contains "$WORK/out" "free primitives: APPRH, RETRT" "model check"
contains "$WORK/out" "DRINK: GRASP, TILT, LIFT" "model check"
expect_exit 0 "model check --json" -- "$A" model check "$M" --json -
/usr/bin/python3 - "$WORK/out" <<'EOF' && ok || fail "model check --json: unexpected description"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["kind"] == "hhmm" and d["primitives"] == 5 and d["activities"] == 4, d
assert d["shared_primitives"] == ["GRASP", "TILT"] and d["free_primitives"] == ["APPRH", "RETRT"], d
EOF

# The fitted model and the golden file against docs/schemas/model-hhmm.schema.json
# (where python3 has jsonschema; the reader's own checks are the tests above).
if python3 -c 'import jsonschema, referencing' 2>/dev/null; then
  python3 - "$SRC/docs/schemas" "$M" "$SRC/tests/data/golden/hhmm_v1_gaussian_diag.json" <<'EOF' && ok || fail "schema: a file does not validate"
import json, sys, jsonschema
from referencing import Registry, Resource
h, m = (json.load(open(f"{sys.argv[1]}/model-{k}.schema.json")) for k in ("hhmm", "hmm"))
registry = Registry().with_resources([(s["$id"], Resource.from_contents(s)) for s in (h, m)])
validator = jsonschema.Draft202012Validator(h, registry=registry)
for path in sys.argv[2:]:
    errors = [e.message for e in validator.iter_errors(json.load(open(path)))]
    assert not errors, (path, errors[:3])
bad = json.load(open(sys.argv[2]))
bad["primitives"][0]["shared"] = "yes"
assert list(validator.iter_errors(bad)), "the schema accepts a string for shared"
EOF
else
  echo "skipped: the schema check (python3 without jsonschema)"
fi

expect_exit 0 "decode" -- "$A" hhmm decode "$D" --model "$M" --out "$WORK/decoded"
contains "$WORK/out" "wrote 12 label files (primitive and activity) for 6 demonstrations" "decode summary"
# The training data decodes back to its labels at both levels.
for f in "$D"/*.labels.csv; do
  if cmp -s "$f" "$WORK/decoded/$(basename "$f")"; then ok; else
    fail "decoded $(basename "$f") differs from the truth"; diff "$f" "$WORK/decoded/$(basename "$f")" | head -5
  fi
done
expect_exit 0 "decode into the same folder again" -- "$A" -q hhmm decode "$D" --model "$M" --out "$WORK/decoded"

expect_exit 0 "score" -- "$A" hhmm score "$D" --model "$M"
contains "$WORK/out" "demonstration  frames  log-likelihood  per frame" "score table"
contains "$WORK/out" "total             295" "score table"
expect_exit 0 "score --json -" -- "$A" hhmm score "$D" --model "$M" --json -
/usr/bin/python3 - "$WORK/out" <<'EOF' && ok || fail "score --json: totals disagree"
import json, sys
j = json.load(open(sys.argv[1]))
s = sum(d["log_likelihood"] for d in j["demonstrations"])
assert abs(s - j["total_log_likelihood"]) <= 1e-9 * abs(s), (s, j["total_log_likelihood"])
assert len(j["demonstrations"]) == 6
EOF

# EM (supervised, semi-supervised), listed sharing, sub-chains, mixtures: each
# model checks and decodes; the same command gives the same bytes.
i=0
for opts in "--iterations 3" "--semi-supervised --iterations 3" "--shared GRASP" "--shared none" \
  "--primitive-states 2 --iterations 2" "--primitive-states fitted:4" "--emission gmm-diag:2" "--emission gaussian-full" "--cut-off-trials"; do
  i=$((i + 1))
  # shellcheck disable=SC2086
  expect_exit 0 "fit $opts" -- "$A" -q hhmm fit "$D" --level primitive --top-level activity $opts -o "$WORK/v$i.json"
  expect_exit 0 "model check ($opts)" -- "$A" model check "$WORK/v$i.json"
  expect_exit 0 "decode ($opts)" -- "$A" -q hhmm decode "$D" --model "$WORK/v$i.json" --out "$WORK/dv$i"
  cmp -s "$D/s1_2.activity.labels.csv" "$WORK/dv$i/s1_2.activity.labels.csv" && ok || fail "decode ($opts): activities of s1_2 differ"
done
expect_exit 0 "model check --shared GRASP" -- "$A" model check "$WORK/v3.json"
contains "$WORK/out" "POUR: GRASP, TILT@POUR" "listed sharing makes per-activity copies"
expect_exit 0 "fit again --iterations 3" -- "$A" -q --threads 1 hhmm fit "$D" --level primitive --top-level activity --iterations 3 -o "$WORK/again.json"
/usr/bin/python3 - "$WORK/v1.json" "$WORK/again.json" <<'EOF' && ok || fail "fit is not deterministic across thread counts"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for j in (a, b):
    del j["provenance"]
assert a == b
EOF

# --- usage errors (exit 2) -------------------------------------------------------
expect_exit 2 "fit without --top-level" -- "$A" hhmm fit "$D" --level primitive -o "$WORK/x.json"
contains "$WORK/err" "--top-level is required" "fit without --top-level"
expect_exit 2 "fit with one level twice" -- "$A" hhmm fit "$D" --level primitive --top-level primitive -o "$WORK/x.json"
contains "$WORK/err" "--level and --top-level are both primitive" "same level"
expect_exit 2 "fit unknown level" -- "$A" hhmm fit "$D" --level gesture --top-level activity -o "$WORK/x.json"
contains "$WORK/err" "label level \"gesture\" is not in" "unknown level"
expect_exit 2 "fit bad emission" -- "$A" hhmm fit "$D" --level primitive --top-level activity --emission gmm-diag -o "$WORK/x.json"
contains "$WORK/err" "expected gaussian-diag, gaussian-full, gmm-diag:K or gmm-full:K" "bad emission"
expect_exit 2 "fit bad --primitive-states" -- "$A" hhmm fit "$D" --level primitive --top-level activity --primitive-states 0 -o "$WORK/x.json"
for bad in fitted:0 fitted:x 5x; do
  expect_exit 2 "fit --primitive-states $bad" -- "$A" hhmm fit "$D" --level primitive --top-level activity --primitive-states "$bad" -o "$WORK/x.json"
  contains "$WORK/err" "--primitive-states: primitive states \"$bad\", expected N" "--primitive-states $bad"
done
expect_exit 2 "hmm fit offers no scaled-posterior" -- "$A" hmm fit "$D" --states 2 --emission scaled-posterior -o "$WORK/x.json"
expect_exit 2 "fit bad --shared" -- "$A" hhmm fit "$D" --level primitive --top-level activity --shared GRASP,,TILT -o "$WORK/x.json"
contains "$WORK/err" "shared primitives \"GRASP,,TILT\": an empty name" "bad --shared"
expect_exit 2 "decode into the input" -- "$A" hhmm decode "$D" --model "$M" --out "$D/decoded"
contains "$WORK/err" "inside the input folder" "decode into the input"
[[ -f "$WORK/x.json" ]] && fail "a refused fit wrote its model" || ok

# --- bad input (exit 3) ----------------------------------------------------------
expect_exit 3 "fit scaled-posterior on features" -- "$A" hhmm fit "$D" --level primitive --top-level activity --emission scaled-posterior -o "$WORK/x.json"
contains "$WORK/err" "trial 0 has 2 columns, expected 5 (one class posterior per label of level \"primitive\"" "scaled-posterior needs posterior columns"
expect_exit 3 "fit: a --shared name that is no label" -- "$A" hhmm fit "$D" --level primitive --top-level activity --shared G1 -o "$WORK/x.json"
contains "$WORK/err" "shared primitive \"G1\" is no label of the primitive level" "unknown shared label"
expect_exit 2 "fit: a CSV file is no dataset" -- "$A" hhmm fit "$D/s1_1.csv" --level primitive --top-level activity -o "$WORK/x.json"
/usr/bin/python3 - "$M" "$WORK/bad.json" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
j["activities"][1]["primitives"][0] = 42
json.dump(j, open(sys.argv[2], "w"))
EOF
expect_exit 3 "model check of a bad slot" -- "$A" model check "$WORK/bad.json"
contains "$WORK/err" "bad.json:/activities/1: slot 0 names primitive 42, expected 0 to 4" "bad slot"
expect_exit 3 "decode with a bad model" -- "$A" hhmm decode "$D" --model "$WORK/bad.json" --out "$WORK/never"
[[ -e "$WORK/never" ]] && fail "a refused decode created its folder" || ok
# Frames of another width than the model's.
/usr/bin/python3 - "$D/s1_1.csv" "$WORK/wide.csv" <<'EOF'
import sys
with open(sys.argv[1]) as f, open(sys.argv[2], "w") as g:
    for k, line in enumerate(f):
        g.write(line.rstrip("\n") + (",z\n" if k == 0 else ",0\n"))
EOF
expect_exit 3 "score frames of another width" -- "$A" hhmm score "$WORK/wide.csv" --model "$M"
contains "$WORK/err" "the trial has 3 columns, expected 2 (dimensions)" "wide frames"
expect_exit 3 "score with an hmm file" -- "$A" hhmm score "$D" --model "$SRC/tests/data/golden/hmm_v1_gaussian_diag.json"
contains "$WORK/err" "hhmm" "hmm file given to hhmm score"

# --- eval --method hhmm: both levels scored; results table and spread -------------
E=("$A" eval "$D" --method hhmm --level primitive --top-level activity --protocol louo
   --features all --scaling z-score --sigma 0)
expect_exit 0 "eval hhmm" -- "${E[@]}" --json "$WORK/e1.json" --report "$WORK/e1.html"
contains "$WORK/out" "top level activity: trial accuracy" "eval hhmm prints the top level"
contains "$WORK/e1.json" '"top_level"' "eval hhmm result has top_level"
# Each trial is a sequence of activities (APPRH, an activity, RETRT): no
# trial accuracy, and every output says why.
grep -q '"trial_accuracy"' "$WORK/e1.json" && fail "trials of several activities have a trial_accuracy" || ok
contains "$WORK/out" "trial accuracy not reported (trials hold several activity labels)" "eval hhmm says why"
contains "$WORK/e1.html" "No trial accuracy: held-out trials hold several activity labels" "report says why"
contains "$WORK/e1.html" "Confusion matrix (activity)" "eval hhmm report has the top level's confusion"
expect_exit 2 "downsampling a timestamped stream" -- "${E[@]}" --train-rate 15
contains "$WORK/err" "downsampling needs a uniformly sampled stream, found timestamps" "timestamps refused"
# Seed 000 section 9.1 on the demonstrator's scenario (30 Hz): training frames
# at about 3 Hz, test frames at 7.5 Hz, two random training sets.
S0="$WORK/seed000"
expect_exit 0 "generate seed000" -- "$A" -q dataset generate seed000 --out "$S0" --repetitions 2
S=("$A" eval "$S0" --method hhmm --level primitive --top-level activity --protocol split --features all)
expect_exit 0 "eval hhmm downsampled, seed 1" -- "${S[@]}" --train-rate 3 --test-rate 7.5 --seed 1 --json "$WORK/e2.json"
expect_exit 0 "eval hhmm downsampled, seed 2" -- "${S[@]}" --train-rate 3 --test-rate 7.5 --seed 2 --json "$WORK/e3.json"
contains "$WORK/e2.json" '"train_rate_hz": 3' "downsampling recorded"
expect_exit 0 "results spread" -- "$A" results spread "$WORK/e2.json" "$WORK/e3.json"
contains "$WORK/out" "2 runs" "results spread counts the runs"
contains "$WORK/out" "| activity | frame_accuracy |" "results spread has the top level"
grep -q "| activity | trial_accuracy |" "$WORK/out" && fail "results spread of multi-activity trials has trial_accuracy" || ok
contains "$WORK/out" "trial_accuracy of activity: not reported (trials hold several activity labels)" "results spread says why"
expect_exit 3 "results spread of different methods" -- "$A" results spread "$WORK/e1.json" "$SRC/tests/data/golden/hmm_v1_gaussian_diag.json"
# The hybrid of seed 000 section 8: the HHMM over the SVM's class posteriors,
# fitted chains, the decoder chosen per fold on the training trials.
H=("$A" eval "$S0" --method hhmm-svm --level primitive --top-level activity --protocol split --features all)
expect_exit 0 "eval hhmm-svm" -- "${H[@]}" --json "$WORK/h1.json"
/usr/bin/python3 - "$WORK/h1.json" <<'EOF' && ok || fail "eval hhmm-svm: not the scaled-posterior hybrid with a decoder chosen per fold"
import json, sys
j = json.load(open(sys.argv[1]))
h = j["configuration"]["hhmm"]
assert h["emission"] == "scaled-posterior" and h["fitted_states"] is True, h
assert h["decoder"] == "selected per fold", h
sel = j["folds"][0]["details"]["hhmm_selection"]
assert len(sel["candidates"]) == 28 and sel["chosen"]["decode"] in ("viterbi", "posterior"), sel
assert j["overall"]["frame_accuracy"] > 0.5 and j["top_level"]["overall"]["frame_accuracy"] > 0.5
EOF
expect_exit 0 "eval hhmm-svm --emission-weight" -- "${H[@]}" --emission-weight 0.5 --primitive-states 1 --json "$WORK/h2.json"
/usr/bin/python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); h=j["configuration"]["hhmm"]; assert h["decoder"]=="fixed" and h["emission_weight"]==0.5 and h["primitive_states"]==1 and not h["fitted_states"], h; assert "hhmm_selection" not in j["folds"][0]["details"]' \
  "$WORK/h2.json" && ok || fail "eval hhmm-svm --emission-weight: the decoder is not fixed"
expect_exit 2 "eval --emission-weight with hmm-network" -- "$A" eval "$S0" --method hmm-network --level primitive --emission-weight 0.5
expect_exit 0 "results table" -- "$A" results table "$WORK/e1.json"
contains "$WORK/out" "Two-level methods, the top level" "results table shows the top level"
contains "$WORK/out" "Trial accuracy -: the held-out trials hold several labels of the top level" "results table says why"
# JIGSAWS as a two-level problem with a third task present (the fixture has all
# three): one HHMM over every task, the task decoded above the gestures.
expect_exit 0 "import three tasks" -- "$A" -q dataset import jigsaws "$SRC/tests/data/import/jigsaws_all" --task all --out "$WORK/j3"
expect_exit 0 "eval hhmm task above gesture, three tasks" -- "$A" eval "$WORK/j3" --method hhmm --level gesture --top-level task --protocol louo --json "$WORK/j3.json"
contains "$WORK/j3.json" '"labels": [
      "Knot_Tying",
      "Needle_Passing",
      "Suturing"
    ]' "the top level names the three tasks"
# One task per trial: trial accuracy is reported, in the table too.
contains "$WORK/j3.json" '"trial_accuracy"' "JIGSAWS tasks have a trial_accuracy"
expect_exit 0 "results table, tasks" -- "$A" results table "$WORK/j3.json"
grep -q "Trial accuracy -:" "$WORK/out" && fail "results table explains a trial accuracy it has" || ok
expect_exit 2 "eval hhmm options with another method" -- "$A" eval "$D" --method hmm-network --level primitive --top-level activity
contains "$WORK/err" "expected --method hhmm or hhmm-svm" "hhmm options refused for hmm-network"
# Absurd parameters are refused before any work, naming the option; no result file.
for bad in "--primitive-states 0" "--primitive-states 5000" "--em-iterations -1" "--em-iterations 2000000000"; do
  # shellcheck disable=SC2086
  expect_exit 2 "eval hhmm $bad" -- "${E[@]}" $bad --json "$WORK/refused.json"
  contains "$WORK/err" "${bad%% *}" "eval hhmm $bad names the option"
  [[ ! -e "$WORK/refused.json" ]] || fail "eval hhmm $bad wrote a result"
done
for bad in "-1" "1e300" "nan"; do
  expect_exit 2 "eval --train-rate $bad" -- "${S[@]}" --train-rate "$bad" --json "$WORK/refused.json"
  contains "$WORK/err" "downsampling train rate: expected a rate in [0, 1e6] Hz" "--train-rate $bad"
  [[ ! -e "$WORK/refused.json" ]] || fail "eval --train-rate $bad wrote a result"
done
expect_exit 2 "eval hhmm without a top level" -- "$A" eval "$D" --method hhmm --level primitive
contains "$WORK/err" "expected a top level" "hhmm needs a top level"
finish
