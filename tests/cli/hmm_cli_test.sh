#!/usr/bin/env bash
# End-to-end tests of `apprentice hmm fit|select|score|decode|sample` on a copy
# of the shipped example dataset and on data sampled from the fixture models in
# tests/data/hmm/: exit codes, model files, determinism across thread counts and
# seeds, score totals, model recovery, BIC selection, decoded label files, plain
# CSV inputs, emission kinds and error messages.
# Every emission kind hmm fit offers trains: product-categorical and
# classifier-posterior on data sampled from the golden model files in
# tests/data/golden/; scaled-posterior (built from labelled frames by the HHMM
# recogniser) scores and decodes its golden model.
#   hmm_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

D="$WORK/workbench"
cp -r "$SRC/examples/workbench" "$D"
M="$WORK/m.json"

# --- help --------------------------------------------------------------------
expect_exit 0 "hmm fit --help" -- "$A" hmm fit --help
contains "$WORK/out" "apprentice hmm fit examples/workbench --states 3" "hmm fit --help"
expect_exit 0 "hmm score --help" -- "$A" hmm score --help
contains "$WORK/out" "Examples:" "hmm score --help"
expect_exit 0 "hmm decode --help" -- "$A" hmm decode --help
contains "$WORK/out" "states.labels.csv" "hmm decode --help"
expect_exit 2 "hmm without command" -- "$A" hmm
contains "$WORK/err" "expected a command after 'hmm': fit, select, score, decode, sample" "hmm without command"
expect_exit 0 "hmm select --help" -- "$A" hmm select --help
contains "$WORK/out" "--criterion" "hmm select --help"
contains "$WORK/out" "apprentice hmm select examples/workbench --states 1..8" "hmm select --help"
expect_exit 0 "hmm sample --help" -- "$A" hmm sample --help
contains "$WORK/out" "--length is then a maximum" "hmm sample --help"
contains "$WORK/out" "gaussian-diag, gmm-diag, categorical, gaussian-full, gmm-full, product-categorical" "hmm sample --help"
expect_exit 0 "hmm fit --help lists emissions" -- "$A" hmm fit --help
contains "$WORK/out" "gmm-diag:K" "hmm fit --help"
contains "$WORK/out" "product-categorical (one symbol channel per column)" "hmm fit --help"
contains "$WORK/out" "classifier-posterior (one column of classifier output classes" "hmm fit --help"
contains "$WORK/out" "--restarts" "hmm fit --help"

# --- fit ---------------------------------------------------------------------
expect_exit 0 "fit left-right" -- "$A" hmm fit "$D" --states 3 --topology left-right -o "$M" --json "$WORK/fit.json"
contains "$WORK/out" "3 states, 17 dimensions" "fit summary"
contains "$WORK/out" "per frame" "fit summary"
contains "$WORK/fit.json" '"format": "apprentice-hmm-fit"' "fit JSON"
contains "$WORK/fit.json" '"states_without_data": []' "fit JSON"
/usr/bin/python3 - "$WORK/fit.json" <<'EOF' && ok || fail "fit JSON: trace not non-decreasing or updates mismatch"
import json, sys
j = json.load(open(sys.argv[1]))
ll = j["log_likelihoods"]
assert len(ll) == j["updates"] + 1, (len(ll), j["updates"])
assert all(b >= a - 1e-9 * abs(a) for a, b in zip(ll, ll[1:])), ll
assert isinstance(j["converged"], bool)
EOF
expect_exit 0 "model check of the fitted model" -- "$A" model check "$M"
contains "$WORK/out" "valid hmm model (version 1), 3 states, gaussian-diag emission over 17 dimensions" "model check"
expect_exit 0 "fit quiet" -- "$A" hmm fit "$D" --states 2 -o "$WORK/q.json" -q
[[ -s "$WORK/out" ]] && fail "fit -q printed to stdout" || ok
expect_exit 0 "fit --json -" -- "$A" hmm fit "$D" --states 2 -o "$WORK/q.json" --json -
/usr/bin/python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["format"] == "apprentice-hmm-fit"' \
  "$WORK/out" && ok || fail "fit --json - is not only JSON on stdout"
expect_exit 0 "fit left-right:2 by stream name" -- "$A" hmm fit "$D" --states 4 --topology left-right:2 --stream glove -o "$WORK/lr2.json"

# Same model for any thread count: the files differ only in the provenance's
# thread count and in the command line, which names --threads.
strip() { grep -v '"threads"' "$1" | sed 's/--threads [0-9]* //'; }
for topology in ergodic left-right; do
  for t in 1 2; do
    expect_exit 0 "fit $topology --threads $t" -- "$A" --threads "$t" hmm fit "$D" --states 4 --seed 3 \
      --topology "$topology" -o "$WORK/t.json"
    mv "$WORK/t.json" "$WORK/t$t.json"
  done
  contains "$WORK/t1.json" '"threads": 1' "$topology: threads 1 provenance"
  contains "$WORK/t2.json" '"threads": 2' "$topology: threads 2 provenance"
  if cmp -s <(strip "$WORK/t1.json") <(strip "$WORK/t2.json"); then ok; else
    fail "$topology: models differ between --threads 1 and --threads 2"
    diff <(strip "$WORK/t1.json") <(strip "$WORK/t2.json") | head -5
  fi
done
# With the thread count from OMP_NUM_THREADS the command lines agree too.
for t in 1 2; do
  OMP_NUM_THREADS=$t "$A" hmm fit "$D" --states 4 --seed 3 -o "$WORK/t.json" -q && mv "$WORK/t.json" "$WORK/o$t.json"
done
if cmp -s <(grep -v '"threads"' "$WORK/o1.json") <(grep -v '"threads"' "$WORK/o2.json"); then ok; else
  fail "models differ between OMP_NUM_THREADS=1 and 2"
fi

# --- score -------------------------------------------------------------------
expect_exit 0 "score" -- "$A" hmm score "$D" --model "$M" --json "$WORK/score.json"
contains "$WORK/out" "total" "score table"
contains "$WORK/out" "s3_2" "score table"
contains "$WORK/score.json" '"format": "apprentice-hmm-score"' "score JSON"
/usr/bin/python3 - "$WORK/score.json" "$WORK/fit.json" <<'EOF' && ok || fail "score JSON: total != sum or != training trace"
import json, sys
j = json.load(open(sys.argv[1]))
demos = j["demonstrations"]
assert len(demos) == 6, len(demos)
assert [d["id"] for d in demos] == ["s1_1", "s1_2", "s2_1", "s2_2", "s3_1", "s3_2"]
total = sum(d["log_likelihood"] for d in demos)
assert abs(total - j["total_log_likelihood"]) <= 1e-9 * abs(total), (total, j["total_log_likelihood"])
# The fitted model's log-likelihood is the last entry of the training trace.
fit = json.load(open(sys.argv[2]))["log_likelihoods"][-1]
assert abs(fit - total) <= 1e-9 * abs(total), (fit, total)
EOF
total=$(/usr/bin/python3 -c 'import json,sys; print("%.4f" % json.load(open(sys.argv[1]))["total_log_likelihood"])' "$WORK/score.json")
contains "$WORK/out" "$total" "score table prints the JSON total"

# --- decode ------------------------------------------------------------------
expect_exit 0 "decode" -- "$A" hmm decode "$D" --model "$M" --out "$WORK/decoded/run1"
contains "$WORK/out" "wrote 6 state label files" "decode summary"
n=$(ls "$WORK/decoded/run1"/*.states.labels.csv 2>/dev/null | wc -l)
[[ $n -eq 6 ]] && ok || fail "decode wrote $n label files, expected 6"
for f in "$WORK/decoded/run1"/*.states.labels.csv; do
  [[ "$(head -1 "$f")" == "start,end,label" ]] && ok || fail "$(basename "$f"): header '$(head -1 "$f")'"
done
# Segments tile the demonstration: first starts at 0, each starts where the last ended, last ends at T.
frames=$(($(wc -l <"$D/s1_1.csv") - 1))
awk -F, -v T="$frames" 'NR == 1 { next } { if ($1 != prev || $3 !~ /^s[0-2]$/) bad = 1; prev = $2 }
  END { exit (bad || prev != T) }' "$WORK/decoded/run1/s1_1.states.labels.csv" && ok ||
  fail "s1_1 segments do not tile 0..$frames with labels s0..s2"
[[ -z "$(find "$D" -name '*.states.*')" ]] && ok || fail "decode wrote into the dataset folder"

# --- a user's transition mask and initial states ---------------------------------
expect_exit 0 "fit --mask --initial-states" -- "$A" hmm fit "$D" --states 3 --mask '1,1,0;0,1,1;1,0,1' \
  --initial-states 0,1 -o "$WORK/mask.json"
/usr/bin/python3 - "$WORK/mask.json" <<'EOF' && ok || fail "masked transitions or the excluded initial state are not 0 after training"
import json, sys
j = json.load(open(sys.argv[1]))
a, pi = j["transmat"], j["initial"]
assert a[0][2] == 0 and a[1][0] == 0 and a[2][1] == 0, a
assert a[0][1] > 0 and a[1][2] > 0 and a[2][0] > 0, a
assert pi[2] == 0, pi
EOF
expect_exit 2 "--mask of the wrong size" -- "$A" hmm fit "$D" --states 3 --mask '1,1;0,1' -o "$WORK/x.json"
contains "$WORK/err" "transition mask is 2×2, expected 3×3 (the states)" "--mask of the wrong size"
expect_exit 2 "--mask with a 2" -- "$A" hmm fit "$D" --states 3 --mask '1,1,2;0,1,1;1,0,1' -o "$WORK/x.json"
contains "$WORK/err" "--mask row 0 entry 2 is '2', expected 0 or 1" "--mask with a 2"
expect_exit 2 "--mask not square" -- "$A" hmm fit "$D" --states 3 --mask '1,1,1;0,1;1,0,1' -o "$WORK/x.json"
contains "$WORK/err" "--mask row 1 has 2 entries, expected 3 (a square mask)" "--mask not square"
expect_exit 2 "--initial-states out of range" -- "$A" hmm fit "$D" --states 3 --initial-states 5 -o "$WORK/x.json"
contains "$WORK/err" "initial state 5, expected a state in [0, 3)" "--initial-states out of range"
expect_exit 2 "--initial-states not a number" -- "$A" hmm fit "$D" --states 3 --initial-states 0,x -o "$WORK/x.json"
contains "$WORK/err" "--initial-states entry 'x', expected a state number >= 0" "--initial-states x"
[[ ! -e "$WORK/x.json" ]] && ok || fail "a rejected fit wrote a model"

# --- errors ------------------------------------------------------------------
expect_exit 2 "--states 0" -- "$A" hmm fit "$D" --states 0 -o "$WORK/x.json"
expect_exit 2 "--topology zigzag" -- "$A" hmm fit "$D" --states 2 --topology zigzag -o "$WORK/x.json"
contains "$WORK/err" "expected ergodic, left-right or left-right:MAXJUMP" "--topology zigzag"
expect_exit 2 "--topology left-right:0" -- "$A" hmm fit "$D" --states 2 --topology left-right:0 -o "$WORK/x.json"
expect_exit 2 "missing -o" -- "$A" hmm fit "$D" --states 2
contains "$WORK/err" "--output is required" "missing -o"
expect_exit 2 "missing --states" -- "$A" hmm fit "$D" -o "$WORK/x.json"
expect_exit 2 "unknown --stream" -- "$A" hmm fit "$D" --states 2 --stream video -o "$WORK/x.json"
contains "$WORK/err" "expected one of: glove" "unknown --stream"
[[ -e "$WORK/x.json" ]] && fail "a failed fit wrote a model" || ok
expect_exit 3 "bad dataset folder" -- "$A" hmm fit "$BAD/datasets/json_syntax" --states 2 -o "$WORK/x.json"
contains "$WORK/err" "dataset.json" "bad dataset folder"
expect_exit 3 "bad dataset folder (score)" -- "$A" hmm score "$BAD/datasets/json_syntax" --model "$M"

cat >"$WORK/two.json" <<'EOF'
{
  "format": "apprentice-model",
  "kind": "hmm",
  "version": 1,
  "provenance": {"apprentice_version": "0.1.0", "git_commit": "unknown", "command_line": "", "seed": null,
                 "threads": 1, "cpu": "unknown", "build_flags": ""},
  "states": 2,
  "initial": [0.5, 0.5],
  "transmat": [[0.9, 0.1], [0.2, 0.8]],
  "emission": {"type": "gaussian-diag", "dimensions": 2, "means": [[0, 0], [1, 1]], "variances": [[1, 1], [1, 1]]}
}
EOF
expect_exit 0 "hand-written 2-dimensional model is valid" -- "$A" model check "$WORK/two.json"
contains "$WORK/out" "over 2 dimensions" "hand-written model"
expect_exit 3 "score with a 2-dimensional model" -- "$A" hmm score "$D" --model "$WORK/two.json"
contains "$WORK/err" "two.json: model has 2 dimensions, expected 17 (the channels of stream glove)" "dimension mismatch"
expect_exit 3 "decode with a 2-dimensional model" -- "$A" hmm decode "$D" --model "$WORK/two.json" --out "$WORK/d2"
contains "$WORK/err" "two.json" "decode dimension mismatch"
expect_exit 3 "score with a missing model file" -- "$A" hmm score "$D" --model "$WORK/none.json"
expect_exit 3 "score with a malformed model" -- "$A" hmm score "$D" --model "$BAD/model_row_sum.json"

expect_exit 2 "decode --out = dataset folder" -- "$A" hmm decode "$D" --model "$M" --out "$D"
contains "$WORK/err" "inside the input folder" "decode --out = dataset folder"
expect_exit 2 "decode --out = dataset folder with slash" -- "$A" hmm decode "$D" --model "$M" --out "$D/"
expect_exit 2 "decode --out inside the dataset folder" -- "$A" hmm decode "$D" --model "$M" --out "$D/states"
expect_exit 2 "decode --out = dataset folder via .." -- "$A" hmm decode "$D" --model "$M" --out "$D/../workbench"
[[ -z "$(find "$D" -name '*.states.*')" ]] && ok || fail "a refused decode wrote into the dataset folder"


# --- sample ------------------------------------------------------------------
T3="$SRC/tests/data/hmm/three_state.json"
S="$WORK/sampled"
expect_exit 0 "sample" -- "$A" hmm sample "$T3" --sequences 12 --length 150 --seed 5 --out "$S"
contains "$WORK/out" "wrote 12 sequences (1800 frames) with their true states to $S" "sample summary"
[[ -f "$S/dataset.json" && -f "$S/seq00.signal.csv" && -f "$S/seq11.state.labels.csv" ]] && ok ||
  fail "sample did not write dataset.json, seq00.signal.csv and seq11.state.labels.csv"
[[ "$(head -1 "$S/seq00.signal.csv")" == "x0,x1" ]] && ok || fail "sampled CSV header '$(head -1 "$S/seq00.signal.csv")'"
expect_exit 0 "dataset check of a sample" -- "$A" dataset check "$S"
contains "$WORK/out" "12" "dataset check of a sample"
expect_exit 0 "sample again, same seed" -- "$A" hmm sample "$T3" --sequences 12 --length 150 --seed 5 --out "$WORK/sampled2"
diff -r "$S" "$WORK/sampled2" >/dev/null && ok || fail "same seed, different sampled bytes"
expect_exit 0 "sample --threads 2" -- "$A" --threads 2 hmm sample "$T3" --sequences 12 --length 150 --seed 5 --out "$WORK/sampled3"
diff -r "$S" "$WORK/sampled3" >/dev/null && ok || fail "sample differs with --threads 2"
expect_exit 0 "sample, other seed" -- "$A" hmm sample "$T3" --sequences 12 --length 150 --seed 6 --out "$WORK/sampled4"
diff -rq "$S" "$WORK/sampled4" >/dev/null && fail "seeds 5 and 6 sampled the same bytes" || ok
# Exit probabilities: sequences end when the chain exits, --length is a maximum;
# the labels use the model's state names.
expect_exit 0 "sample with exits" -- "$A" hmm sample "$SRC/tests/data/hmm/exits.json" --sequences 30 --length 40 --seed 2 --out "$WORK/exits"
/usr/bin/python3 - "$WORK/exits" <<'PY' && ok || fail "sample with exits: lengths or labels wrong"
import csv, glob, os, sys
lengths = [sum(1 for _ in open(f)) - 1 for f in sorted(glob.glob(os.path.join(sys.argv[1], "*.signal.csv")))]
assert len(lengths) == 30 and max(lengths) <= 40 and min(lengths) < 40, lengths
rows = list(csv.reader(open(os.path.join(sys.argv[1], "seq00.state.labels.csv"))))
assert rows[0] == ["start", "end", "label"] and rows[1][2] == "reach", rows
PY
expect_exit 2 "sample into a non-empty folder" -- "$A" hmm sample "$T3" --length 10 --out "$S"
contains "$WORK/err" "exists and is not an empty folder" "sample into a non-empty folder"
# Every kind with a generative form samples; classifier-posterior has none in hmm sample.
for kind in gaussian_full gmm_full product_categorical; do
  expect_exit 0 "sample a $kind model" -- "$A" hmm sample "$SRC/tests/data/golden/hmm_v1_$kind.json" --sequences 2 --length 20 --out "$WORK/golden_$kind"
  expect_exit 0 "dataset check of a $kind sample" -- "$A" dataset check "$WORK/golden_$kind"
done
[[ "$(head -1 "$WORK/golden_product_categorical/seq0.signal.csv")" == "x0,x1" ]] && ok ||
  fail "product-categorical sample header '$(head -1 "$WORK/golden_product_categorical/seq0.signal.csv")'"
expect_exit 0 "score a product-categorical sample" -- "$A" hmm score "$WORK/golden_product_categorical" --model "$SRC/tests/data/golden/hmm_v1_product_categorical.json"
expect_exit 3 "sample a classifier-posterior model" -- "$A" hmm sample "$SRC/tests/data/golden/hmm_v1_classifier_posterior.json" --length 10 --out "$WORK/cp"
contains "$WORK/err" "hmm_v1_classifier_posterior.json: emission classifier-posterior, expected one of: gaussian-diag, gmm-diag, categorical, gaussian-full, gmm-full, product-categorical" "sample a classifier-posterior model"
[[ -e "$WORK/cp" ]] && fail "a refused sample wrote $WORK/cp" || ok

# --- fit recovers the generating model -----------------------------------------
expect_exit 0 "score the sample under the true model" -- "$A" hmm score "$S" --model "$T3" --json "$WORK/truth.json"
expect_exit 0 "fit the sample" -- "$A" hmm fit "$S" --states 3 --restarts 3 --seed 1 -o "$WORK/f3.json" --json "$WORK/f3trace.json"
contains "$WORK/out" "best of 3 restarts" "fit --restarts summary"
/usr/bin/python3 - "$WORK/truth.json" "$WORK/f3trace.json" <<'PY' && ok || fail "fit does not recover the generating log-likelihood"
import json, sys
truth = json.load(open(sys.argv[1]))["total_log_likelihood"]
fit = json.load(open(sys.argv[2]))
best = fit["final_log_likelihood"]
frames = 1800
# Maximum likelihood fits the sample at least as well as the truth, and by
# little per frame (3 states, 2 dimensions, 1800 frames).
assert truth - 1e-6 * abs(truth) <= best <= truth + 0.02 * frames, (truth, best)
assert len(fit["restarts"]) == 3 and fit["restarts"][fit["best_restart"]]["final_log_likelihood"] == best
assert all(r["final_log_likelihood"] <= best for r in fit["restarts"])
assert fit["emission"] == "gaussian-diag"
PY
expect_exit 0 "score the fitted model" -- "$A" hmm score "$S" --model "$WORK/f3.json" --json "$WORK/f3score.json"
/usr/bin/python3 - "$WORK/f3score.json" "$WORK/f3trace.json" <<'PY' && ok || fail "score total != fit's final log-likelihood"
import json, sys
total = json.load(open(sys.argv[1]))["total_log_likelihood"]
best = json.load(open(sys.argv[2]))["final_log_likelihood"]
assert abs(total - best) <= 1e-9 * abs(total), (total, best)
PY

# --- select ------------------------------------------------------------------
expect_exit 0 "select 1..6" -- "$A" hmm select "$S" --states 1..6 --restarts 2 --seed 1 --json "$WORK/sel.json" -o "$WORK/best.json"
contains "$WORK/out" "best: 3 states (lowest BIC over 1800 frames); wrote $WORK/best.json" "select summary"
head -1 "$WORK/out" | grep -q "states  *log-likelihood  *parameters  *BIC  *AIC  *updates  *converged  *best" && ok ||
  fail "select table header: $(head -1 "$WORK/out")"
/usr/bin/python3 - "$WORK/sel.json" <<'PY' && ok || fail "select JSON: best is not the minimum BIC at 3 states"
import json, math, sys
j = json.load(open(sys.argv[1]))
rows = j["rows"]
assert j["format"] == "apprentice-hmm-select" and j["criterion"] == "bic"
assert [r["states"] for r in rows] == [1, 2, 3, 4, 5, 6]
assert j["best_states"] == 3 == min(rows, key=lambda r: r["bic"])["states"]
for r in rows:
    n, d = r["states"], 2
    assert r["parameters"] == (n - 1) + n * (n - 1) + 2 * n * d, r
    assert abs(r["bic"] - (-2 * r["log_likelihood"] + r["parameters"] * math.log(1800))) < 1e-6
    assert abs(r["aic"] - (-2 * r["log_likelihood"] + 2 * r["parameters"])) < 1e-6
    assert len(r["restart_log_likelihoods"]) == 2
PY
expect_exit 0 "model check of the selected model" -- "$A" model check "$WORK/best.json"
contains "$WORK/out" "3 states, gaussian-diag emission over 2 dimensions" "selected model"
expect_exit 0 "select --criterion aic --json -" -- "$A" hmm select "$S" --states 2..4 --criterion aic --json -
/usr/bin/python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["criterion"]=="aic" and j["best_states"]==min(j["rows"],key=lambda r:r["aic"])["states"]' \
  "$WORK/out" && ok || fail "select --json - is not only JSON with the AIC best"
expect_exit 0 "select one count" -- "$A" hmm select "$S" --states 2 --topology left-right
contains "$WORK/out" "best: 2 states" "select one count"

# The selected and the restarted models are identical for any thread count.
for t in 1 2; do
  # Same output names, so that the recorded command lines differ only in --threads.
  expect_exit 0 "select --threads $t" -- "$A" --threads "$t" hmm select "$S" --states 1..5 --restarts 2 \
    --topology left-right --seed 4 -o "$WORK/sel.json" --json "$WORK/selt.json" -q
  mv "$WORK/sel.json" "$WORK/sel$t.json" && mv "$WORK/selt.json" "$WORK/selt$t.json"
  expect_exit 0 "fit --restarts --threads $t" -- "$A" --threads "$t" hmm fit "$S" --states 4 --restarts 3 \
    --seed 4 -o "$WORK/rst.json"
  mv "$WORK/rst.json" "$WORK/rst$t.json"
done
cmp -s <(strip "$WORK/sel1.json") <(strip "$WORK/sel2.json") && ok || fail "select: models differ between --threads 1 and 2"
cmp -s "$WORK/selt1.json" "$WORK/selt2.json" && ok || fail "select: tables differ between --threads 1 and 2"
cmp -s <(strip "$WORK/rst1.json") <(strip "$WORK/rst2.json") && ok || fail "fit --restarts: models differ between --threads 1 and 2"

# --- plain CSV inputs and emission kinds ----------------------------------------
C="$WORK/csvs"
mkdir -p "$C"
for k in 00 01 02 03 04 05; do cp "$S/seq$k.signal.csv" "$C/run$k.csv"; done
cp "$S/seq00.state.labels.csv" "$C/run00.labels.csv"  # Not a sequence.
expect_exit 0 "fit a folder of CSVs" -- "$A" hmm fit "$C" --states 3 -o "$WORK/csvfit.json"
contains "$WORK/out" "3 states, 2 dimensions" "fit a folder of CSVs"
expect_exit 0 "score one CSV" -- "$A" hmm score "$C/run03.csv" --model "$WORK/csvfit.json"
contains "$WORK/out" "run03" "score one CSV"
expect_exit 0 "score a folder of CSVs" -- "$A" hmm score "$C" --model "$WORK/csvfit.json" --json "$WORK/csvscore.json"
/usr/bin/python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); assert [d["id"] for d in j["demonstrations"]]==["run%02d"%k for k in range(6)], j' \
  "$WORK/csvscore.json" && ok || fail "folder of CSVs: ids not run00..run05 in order"
expect_exit 0 "decode one CSV" -- "$A" hmm decode "$C/run01.csv" --model "$WORK/csvfit.json" --out "$WORK/csvdec"
[[ -f "$WORK/csvdec/run01.states.labels.csv" ]] && ok || fail "decode of one CSV wrote no run01.states.labels.csv"
expect_exit 2 "decode into the CSV folder" -- "$A" hmm decode "$C" --model "$WORK/csvfit.json" --out "$C/x"
expect_exit 2 "--stream with plain CSVs" -- "$A" hmm fit "$C" --states 2 --stream glove -o "$WORK/x.json"
contains "$WORK/err" "is not a dataset folder" "--stream with plain CSVs"

expect_exit 0 "fit gmm-diag:2" -- "$A" hmm fit "$S" --states 3 --emission gmm-diag:2 --topology left-right -o "$WORK/gmm.json"
contains "$WORK/out" "3 states, 2 dimensions, 2 components" "fit gmm-diag:2"
contains "$WORK/gmm.json" '"type": "gmm-diag"' "gmm-diag model file"
# Full covariances train too; a full model fits this data at least as well as the diagonal one.
expect_exit 0 "fit gaussian-full" -- "$A" hmm fit "$S" --states 3 --emission gaussian-full --topology left-right -o "$WORK/full.json"
contains "$WORK/full.json" '"type": "gaussian-full"' "gaussian-full model file"
expect_exit 0 "fit gmm-full:2" -- "$A" hmm fit "$S" --states 3 --emission gmm-full:2 --topology left-right -o "$WORK/gmmfull.json"
contains "$WORK/gmmfull.json" '"type": "gmm-full"' "gmm-full model file"
expect_exit 0 "decode with a gmm-full model" -- "$A" hmm decode "$S" --model "$WORK/gmmfull.json" --out "$WORK/gmmfulldec"
expect_exit 0 "model check of a gmm-full fit" -- "$A" model check "$WORK/gmmfull.json"
contains "$WORK/out" "gmm-full emission over 2 dimensions" "model check of a gmm-full fit"
expect_exit 0 "score with a gmm-diag model" -- "$A" hmm score "$S" --model "$WORK/gmm.json"
expect_exit 0 "decode with a gmm-diag model" -- "$A" hmm decode "$S" --model "$WORK/gmm.json" --out "$WORK/gmmdec"
expect_exit 0 "sample a gmm-diag model" -- "$A" hmm sample "$WORK/gmm.json" --sequences 4 --length 200 --seed 3 --out "$WORK/gmmsample"
contains "$WORK/out" "wrote 4 sequences (800 frames)" "sample a gmm-diag model"
[[ "$(head -1 "$WORK/gmmsample/seq0.signal.csv")" == "x0,x1" ]] && ok || fail "gmm-diag sample header '$(head -1 "$WORK/gmmsample/seq0.signal.csv")'"
expect_exit 0 "dataset check of a gmm-diag sample" -- "$A" dataset check "$WORK/gmmsample"
expect_exit 0 "score a gmm-diag sample" -- "$A" hmm score "$WORK/gmmsample" --model "$WORK/gmm.json"

# Categorical: the true state of the sample as one integer column per file.
Q="$WORK/symbols"
mkdir -p "$Q"
/usr/bin/python3 - "$S" "$Q" <<'PY'
import csv, glob, os, sys
for f in sorted(glob.glob(os.path.join(sys.argv[1], "*.state.labels.csv"))):
    seq = os.path.basename(f).split(".")[0]
    with open(os.path.join(sys.argv[2], seq + ".csv"), "w") as out:
        out.write("symbol\n")
        for row in list(csv.reader(open(f)))[1:]:
            for t in range(int(row[0]), int(row[1])):
                out.write(row[2][1:] + "\n")
PY
expect_exit 0 "fit categorical" -- "$A" hmm fit "$Q" --states 3 --emission categorical --restarts 2 -o "$WORK/cat.json"
contains "$WORK/out" "3 states, 3 symbols" "fit categorical"
expect_exit 0 "model check categorical" -- "$A" model check "$WORK/cat.json"
contains "$WORK/out" "categorical emission over 3 symbols" "model check categorical"
expect_exit 0 "score categorical" -- "$A" hmm score "$Q" --model "$WORK/cat.json"
expect_exit 0 "sample a categorical model" -- "$A" hmm sample "$WORK/cat.json" --sequences 5 --length 100 --seed 4 --out "$WORK/catsample"
expect_exit 0 "dataset check of a categorical sample" -- "$A" dataset check "$WORK/catsample"
/usr/bin/python3 - "$WORK/catsample" <<'PY' && ok || fail "categorical sample: not one column x0 of symbols 0..2"
import glob, os, sys
files = sorted(glob.glob(os.path.join(sys.argv[1], "*.signal.csv")))
assert len(files) == 5, files
for f in files:
    lines = open(f).read().split()
    assert lines[0] == "x0" and len(lines) == 101, (f, lines[:3], len(lines))
    assert set(lines[1:]) <= {"0", "1", "2"}, (f, set(lines[1:]))
PY
expect_exit 0 "sample a categorical model again" -- "$A" hmm sample "$WORK/cat.json" --sequences 5 --length 100 --seed 4 --out "$WORK/catsample2"
diff -r "$WORK/catsample" "$WORK/catsample2" >/dev/null && ok || fail "categorical sample: same seed, different bytes"
expect_exit 0 "fit a categorical sample" -- "$A" hmm fit "$WORK/catsample" --states 3 --emission categorical -o "$WORK/catrefit.json"
expect_exit 0 "select categorical" -- "$A" hmm select "$Q" --states 1..4 --emission categorical --json "$WORK/catsel.json"
/usr/bin/python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); r=j["rows"]; assert j["emission"]=="categorical" and r[2]["parameters"]==2+6+3*2, r[2]' \
  "$WORK/catsel.json" && ok || fail "select categorical: parameter count of 3 states over 3 symbols is not 14"
printf 'symbol\n0\n1.5\n' >"$WORK/frac.csv"
expect_exit 3 "categorical with a fraction" -- "$A" hmm fit "$WORK/frac.csv" --states 1 --emission categorical -o "$WORK/x.json"
contains "$WORK/err" "frac.csv:3: value 1.5 in value column 1, expected a symbol" "categorical with a fraction"
expect_exit 3 "categorical with two columns" -- "$A" hmm fit "$C" --states 2 --emission categorical -o "$WORK/x.json"
contains "$WORK/err" "2 value columns, expected 1" "categorical with two columns"

# Product-categorical: symbols of two channels sampled from the golden model
# (reach, grasp, lift; left-to-right), read back as hmm score reads them.
GP="$SRC/tests/data/golden/hmm_v1_product_categorical.json"
P="$WORK/product"
expect_exit 0 "sample product-categorical data" -- "$A" hmm sample "$GP" --sequences 40 --length 30 --seed 7 --out "$P"
expect_exit 0 "score the product sample under the true model" -- "$A" hmm score "$P" --model "$GP" --json "$WORK/pctruth.json"
expect_exit 0 "fit product-categorical" -- "$A" hmm fit "$P" --states 3 --topology left-right \
  --emission product-categorical --restarts 2 --seed 1 -o "$WORK/pc.json" --json "$WORK/pctrace.json"
contains "$WORK/out" "3 states, 2 channels" "fit product-categorical"
contains "$WORK/out" "best of 2 restarts" "fit product-categorical"
expect_exit 0 "model check product-categorical" -- "$A" model check "$WORK/pc.json"
contains "$WORK/out" "3 states, product-categorical emission" "model check product-categorical"
expect_exit 0 "score the product-categorical fit" -- "$A" hmm score "$P" --model "$WORK/pc.json" --json "$WORK/pcscore.json"
/usr/bin/python3 - "$WORK/pc.json" "$WORK/pctrace.json" "$WORK/pcscore.json" "$WORK/pctruth.json" "$GP" <<'PY' && ok || fail "product-categorical fit: model, trace or recovery wrong"
import json, sys
m, trace, score, truth, gold = (json.load(open(f)) for f in sys.argv[1:])
e = m["emission"]
assert e["type"] == "product-categorical" and e["channels"] == 2 and e["symbols"] == [3, 2], e
for channel in e["probabilities"]:
    for row in channel:
        assert abs(sum(row) - 1) < 1e-9, row
assert trace["emission"] == "product-categorical" and len(trace["restarts"]) == 2
best = trace["final_log_likelihood"]
total = score["total_log_likelihood"]
assert abs(total - best) <= 1e-9 * abs(total), (total, best)
# Maximum likelihood fits the sample at least as well as the generating model,
# and (left-to-right fixes the state order) each probability within 0.15 of it
# (1200 frames; the fit is within 0.1).
assert best >= truth["total_log_likelihood"] - 1e-6 * abs(best), (best, truth["total_log_likelihood"])
for fitted, true in zip(e["probabilities"], gold["emission"]["probabilities"]):
    for a, b in zip(fitted, true):
        assert max(abs(x - y) for x, y in zip(a, b)) < 0.15, (a, b)
PY
expect_exit 0 "decode with a product-categorical fit" -- "$A" hmm decode "$P" --model "$WORK/pc.json" --out "$WORK/pcdec"
n=$(ls "$WORK/pcdec"/*.states.labels.csv 2>/dev/null | wc -l)
[[ $n -eq 40 ]] && ok || fail "product-categorical decode wrote $n label files, expected 40"
expect_exit 0 "select product-categorical" -- "$A" hmm select "$P" --states 1..4 --topology left-right \
  --emission product-categorical --restarts 2 --json "$WORK/pcsel.json"
head -1 "$WORK/out" | grep -q "states  *log-likelihood  *parameters  *BIC  *AIC  *updates  *converged  *best" && ok ||
  fail "select product-categorical table header: $(head -1 "$WORK/out")"
contains "$WORK/out" "best: 3 states (lowest BIC over 1200 frames)" "select product-categorical"
/usr/bin/python3 - "$WORK/pcsel.json" <<'PY' && ok || fail "select product-categorical: parameter counts or best wrong"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["emission"] == "product-categorical" and j["best_states"] == 3
for r in j["rows"]:
    n = r["states"]
    # Left-to-right chain n - 1, channels with 3 and 2 symbols n * (2 + 1).
    assert r["parameters"] == (n - 1) + 3 * n, r
PY
expect_exit 2 "product-categorical:2" -- "$A" hmm fit "$P" --states 2 --emission product-categorical:2 -o "$WORK/x.json"
contains "$WORK/err" "takes no component count" "product-categorical:2"

# Classifier-posterior: the golden model's classifier outputs, drawn from the
# categorical model with the golden confusion as B (the same generative model;
# hmm sample has no classifier-posterior draw).
GC="$SRC/tests/data/golden/hmm_v1_classifier_posterior.json"
/usr/bin/python3 - "$GC" "$WORK/confusion_as_categorical.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
e = j["emission"]
j["emission"] = {"type": "categorical", "symbols": e["classes"], "probabilities": e["confusion"]}
json.dump(j, open(sys.argv[2], "w"), indent=2)
PY
K="$WORK/classes"
expect_exit 0 "sample classifier outputs" -- "$A" hmm sample "$WORK/confusion_as_categorical.json" --sequences 40 --length 20 --seed 8 --out "$K"
expect_exit 0 "fit classifier-posterior" -- "$A" hmm fit "$K" --states 3 --topology left-right \
  --emission classifier-posterior --restarts 3 -o "$WORK/cp.json" --json "$WORK/cptrace.json"
contains "$WORK/out" "3 states, 4 classes" "fit classifier-posterior"
expect_exit 0 "model check classifier-posterior" -- "$A" model check "$WORK/cp.json"
contains "$WORK/out" "3 states, classifier-posterior emission over 4 classes" "model check classifier-posterior"
expect_exit 0 "score the classifier-posterior fit" -- "$A" hmm score "$K" --model "$WORK/cp.json" --json "$WORK/cpscore.json"
/usr/bin/python3 - "$WORK/cp.json" "$WORK/cptrace.json" "$WORK/cpscore.json" "$GC" <<'PY' && ok || fail "classifier-posterior fit: not a trainable, near-diagonal confusion"
import json, sys
m, trace, score, gold = (json.load(open(f)) for f in sys.argv[1:])
e = m["emission"]
assert e["type"] == "classifier-posterior" and e["classes"] == 4 and e["trainable"] is True, e
total = score["total_log_likelihood"]
assert abs(total - trace["final_log_likelihood"]) <= 1e-9 * abs(total)
# Near-diagonal: state i's most frequent output is class i, within 0.1 of the
# golden confusion (800 frames; the fit is within 0.04).
for i, (row, true) in enumerate(zip(e["confusion"], gold["emission"]["confusion"])):
    assert max(range(4), key=lambda c: row[c]) == i and row[i] > 0.75, (i, row)
    assert max(abs(a - b) for a, b in zip(row, true)) < 0.1, (row, true)
PY
expect_exit 0 "decode with a classifier-posterior fit" -- "$A" hmm decode "$K" --model "$WORK/cp.json" --out "$WORK/cpdec"
contains "$WORK/out" "wrote 40 state label files" "decode with a classifier-posterior fit"
expect_exit 0 "select classifier-posterior" -- "$A" hmm select "$K" --states 2..3 --topology left-right \
  --emission classifier-posterior --json "$WORK/cpsel.json"
/usr/bin/python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["emission"]=="classifier-posterior" and [r["parameters"] for r in j["rows"]]==[1+2*3, 2+3*3], j["rows"]' \
  "$WORK/cpsel.json" && ok || fail "select classifier-posterior: a trainable confusion is not N(C - 1) parameters"
expect_exit 3 "classifier-posterior with two columns" -- "$A" hmm fit "$P" --states 2 --emission classifier-posterior -o "$WORK/x.json"
contains "$WORK/err" "2 value columns, expected 1" "classifier-posterior with two columns"

# Scaled-posterior (the hybrid HMM/ANN emission the HHMM recogniser builds from
# labelled frames): the golden model scores and decodes frames of class
# posteriors (one column per class), checked against a forward and a Viterbi
# pass in Python; it cannot be fitted by hmm fit nor sampled.
GS="$SRC/tests/data/golden/hmm_v1_scaled_posterior.json"
expect_exit 0 "model check scaled-posterior" -- "$A" model check "$GS"
contains "$WORK/out" "valid hmm model (version 1), 4 states, scaled-posterior emission over 3 classes" "model check scaled-posterior"
expect_exit 0 "model check scaled-posterior --json" -- "$A" model check "$GS" --json -
/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["emission"]=="scaled-posterior" and d["classes"]==3 and d["states"]==4, d' \
  "$WORK/out" && ok || fail "model check scaled-posterior --json: unexpected description"
Q="$WORK/posteriors"
mkdir -p "$Q"
# Trial a: reach, grasp, lift; trial b: a missing frame (nan) and posteriors of
# exactly 0, which the golden floor 0.0001 keeps finite.
/usr/bin/python3 - "$Q" <<'PY'
import sys
rows = {"a": [(0.9, 0.05, 0.05)] * 6 + [(0.2, 0.7, 0.1)] * 8 + [(0.05, 0.15, 0.8)] * 6,
        "b": [(1.0, 0.0, 0.0)] * 4 + [("nan", "nan", "nan")] + [(0.0, 1.0, 0.0)] * 5 + [(0.0, 0.25, 0.75)] * 5}
for name, frames in rows.items():
    with open(f"{sys.argv[1]}/{name}.csv", "w") as f:
        f.write("reach,grasp,lift\n")
        for r in frames:
            f.write(",".join(str(v) for v in r) + "\n")
PY
expect_exit 0 "score scaled-posterior" -- "$A" hmm score "$Q" --model "$GS" --json "$WORK/spscore.json"
contains "$WORK/out" "total              35" "score scaled-posterior"
expect_exit 0 "decode scaled-posterior" -- "$A" hmm decode "$Q" --model "$GS" --out "$WORK/spdec"
contains "$WORK/out" "wrote 2 state label files" "decode scaled-posterior"
/usr/bin/python3 - "$GS" "$Q" "$WORK/spscore.json" "$WORK/spdec" <<'PY' && ok || fail "scaled-posterior score or decode differs from the formula"
import json, math, sys
m = json.load(open(sys.argv[1]))
e, A, pi = m["emission"], m["transmat"], m["initial"]
names, n = m["state_names"], m["states"]
score = json.load(open(sys.argv[3]))
def log(v):
    return math.log(v) if v > 0 else -math.inf
def emissions(frame):
    if any(math.isnan(q) for q in frame):
        return [0.0] * n  # missing frame: likelihood 1
    return [e["weight"] * (math.log(max(frame[c], e["floor"])) - math.log(e["priors"][c]))
            for c in e["state_classes"]]
def lse(v):
    top = max(v)
    return top if top == -math.inf else top + math.log(sum(math.exp(x - top) for x in v))
for d in score["demonstrations"]:
    frames = [[float(v) for v in line.split(",")]
              for line in open(f"{sys.argv[2]}/{d['id']}.csv").read().split("\n")[1:] if line]
    b = [emissions(f) for f in frames]
    alpha = [log(pi[i]) + b[0][i] for i in range(n)]
    delta, back = list(alpha), []
    for t in range(1, len(frames)):
        alpha = [lse([alpha[j] + log(A[j][i]) for j in range(n)]) + b[t][i] for i in range(n)]
        best = [max(range(n), key=lambda j: delta[j] + log(A[j][i])) for i in range(n)]
        delta = [delta[best[i]] + log(A[best[i]][i]) + b[t][i] for i in range(n)]
        back.append(best)
    ll = lse(alpha)
    assert math.isfinite(ll) and abs(ll - d["log_likelihood"]) <= 1e-9 * max(1.0, abs(ll)), (d, ll)
    path = [max(range(n), key=lambda i: delta[i])]
    for best in reversed(back):
        path.append(best[path[-1]])
    path.reverse()
    segments, start = [], 0
    for t in range(1, len(path) + 1):
        if t == len(path) or path[t] != path[start]:
            segments.append(f"{start},{t},{names[path[start]]}")
            start = t
    written = open(f"{sys.argv[4]}/{d['id']}.states.labels.csv").read().split("\n")
    assert written[0] == "start,end,label" and [w for w in written[1:] if w] == segments, (written, segments)
    assert names[path[0]] == "reach" and names[path[-1]] == "lift", path
PY
printf 'reach,grasp\n0.5,0.5\n' >"$WORK/two_classes.csv"
expect_exit 3 "score scaled-posterior on 2 columns" -- "$A" hmm score "$WORK/two_classes.csv" --model "$GS"
contains "$WORK/err" "hmm_v1_scaled_posterior.json: model has 3 class columns, expected 2" "score scaled-posterior on 2 columns"
printf 'reach,grasp,lift\n0.5,0.25,0.25\n1.5,0,0\n' >"$WORK/not_posteriors.csv"
expect_exit 3 "decode scaled-posterior with a posterior above 1" -- "$A" hmm decode "$WORK/not_posteriors.csv" --model "$GS" --out "$WORK/spbad"
contains "$WORK/err" "frame 1 has posterior 1.5 for class 0, expected a value in [0, 1]" "decode scaled-posterior with a posterior above 1"
expect_exit 3 "sample a scaled-posterior model" -- "$A" hmm sample "$GS" --length 10 --out "$WORK/sp"
contains "$WORK/err" "hmm_v1_scaled_posterior.json: emission scaled-posterior, expected one of: gaussian-diag, gmm-diag, categorical, gaussian-full, gmm-full, product-categorical" "sample a scaled-posterior model"
[[ -e "$WORK/sp" ]] && fail "a refused sample wrote $WORK/sp" || ok
expect_exit 2 "fit --emission scaled-posterior" -- "$A" hmm fit "$Q" --states 2 --emission scaled-posterior -o "$WORK/x.json"
contains "$WORK/err" "--emission scaled-posterior: unknown emission" "fit --emission scaled-posterior"

# Every golden hmm file against docs/schemas/model-hmm.schema.json, and edits
# the schema refuses (where python3 has jsonschema; the reader's own checks
# are the tests above and tests/io/hmm_file_test.cc).
if python3 -c 'import jsonschema' 2>/dev/null; then
  python3 - "$SRC/docs/schemas/model-hmm.schema.json" "$SRC"/tests/data/golden/hmm_v1_*.json <<'PY' && ok || fail "schema: a golden hmm file does not validate, or a bad edit does"
import copy, json, sys, jsonschema
validator = jsonschema.Draft202012Validator(json.load(open(sys.argv[1])))
kinds = set()
for path in sys.argv[2:]:
    j = json.load(open(path))
    errors = [e.message for e in validator.iter_errors(j)]
    assert not errors, (path, errors[:3])
    kinds.add(j["emission"]["type"])
enum = validator.schema["properties"]["emission"]["properties"]["type"]["enum"]
assert kinds == set(enum), ("a kind without a golden file, or a golden kind the schema lacks", kinds, enum)
gold = json.load(open([p for p in sys.argv[2:] if p.endswith("scaled_posterior.json")][0]))
for edit in ({"weight": 0}, {"floor": 1}, {"priors": [0.5, 0.0, 0.5]}, {"state_classes": [0, -1, 1, 2]},
             {"trainable": False}, {"classes": 0}):
    bad = copy.deepcopy(gold)
    bad["emission"].update(edit)
    assert list(validator.iter_errors(bad)), ("the schema accepts", edit)
bad = copy.deepcopy(gold)
del bad["emission"]["floor"]
assert list(validator.iter_errors(bad)), "the schema accepts a scaled-posterior emission without floor"
PY
else
  echo "skipped: the schema check (python3 without jsonschema)"
fi

# --- errors of the new options ---------------------------------------------------
expect_exit 2 "select --states 5..2" -- "$A" hmm select "$S" --states 5..2
contains "$WORK/err" "--states 5..2: expected MIN..MAX with integers 1 <= MIN <= MAX" "select --states 5..2"
expect_exit 2 "select --states 0..3" -- "$A" hmm select "$S" --states 0..3
expect_exit 2 "select --states abc" -- "$A" hmm select "$S" --states abc
expect_exit 2 "select --criterion mdl" -- "$A" hmm select "$S" --states 1..2 --criterion mdl
contains "$WORK/err" "expected bic or aic" "select --criterion mdl"
expect_exit 2 "unknown emission" -- "$A" hmm fit "$S" --states 2 --emission poisson -o "$WORK/x.json"
contains "$WORK/err" "--emission poisson: unknown emission, expected one of: gaussian-diag, gmm-diag:K, categorical, gaussian-full, gmm-full:K, product-categorical, classifier-posterior" "unknown emission"
expect_exit 2 "gmm-diag without K" -- "$A" hmm fit "$S" --states 2 --emission gmm-diag -o "$WORK/x.json"
contains "$WORK/err" "expected gmm-diag:K" "gmm-diag without K"
expect_exit 2 "gmm-diag:0" -- "$A" hmm fit "$S" --states 2 --emission gmm-diag:0 -o "$WORK/x.json"
expect_exit 2 "categorical:3" -- "$A" hmm select "$S" --states 2 --emission categorical:3
contains "$WORK/err" "takes no component count" "categorical:3"
expect_exit 2 "--restarts 0" -- "$A" hmm fit "$S" --states 2 --restarts 0 -o "$WORK/x.json"
printf 'a,b\n1,2\n3\n' >"$WORK/ragged.csv"
expect_exit 3 "CSV with a short row" -- "$A" hmm fit "$WORK/ragged.csv" --states 1 -o "$WORK/x.json"
contains "$WORK/err" "ragged.csv:3:2:" "CSV with a short row"
mkdir -p "$WORK/mixed" && printf 'a,b\n1,2\n' >"$WORK/mixed/a.csv" && printf 'a,b,c\n1,2,3\n' >"$WORK/mixed/b.csv"
expect_exit 3 "CSVs with different columns" -- "$A" hmm score "$WORK/mixed" --model "$WORK/csvfit.json"
contains "$WORK/err" "b.csv:1:1: 3 value columns, expected 2" "CSVs with different columns"
mkdir -p "$WORK/empty"
expect_exit 3 "folder without CSVs" -- "$A" hmm fit "$WORK/empty" --states 2 -o "$WORK/x.json"
contains "$WORK/err" "no CSV files" "folder without CSVs"
expect_exit 3 "score a 2-D model on 17 channels" -- "$A" hmm score "$D" --model "$WORK/csvfit.json"
[[ -e "$WORK/x.json" ]] && fail "a failed fit wrote a model" || ok
finish
