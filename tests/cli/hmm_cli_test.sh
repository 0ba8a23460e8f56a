#!/usr/bin/env bash
# End-to-end tests of `apprentice hmm fit|score|decode` on a copy of the
# shipped example dataset: exit codes, model files, determinism across thread
# counts, score totals, decoded label files and error messages.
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
contains "$WORK/err" "expected a command after 'hmm': fit, score, decode" "hmm without command"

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
contains "$WORK/err" "inside the dataset folder" "decode --out = dataset folder"
expect_exit 2 "decode --out = dataset folder with slash" -- "$A" hmm decode "$D" --model "$M" --out "$D/"
expect_exit 2 "decode --out inside the dataset folder" -- "$A" hmm decode "$D" --model "$M" --out "$D/states"
expect_exit 2 "decode --out = dataset folder via .." -- "$A" hmm decode "$D" --model "$M" --out "$D/../workbench"
[[ -z "$(find "$D" -name '*.states.*')" ]] && ok || fail "a refused decode wrote into the dataset folder"

finish
