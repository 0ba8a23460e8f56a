#!/usr/bin/env bash
# `mpirun --oversubscribe -np 4 apprentice ...` against the one-process run
# (docs/distributed.md): hmm fit's model is the same bytes for 1, 2 and 4
# processes (provenance aside: command line, "processes"), Gaussian,
# mixture and symbol kinds, ergodic and left-right, with sharded reading (a rank reads the
# files of its chunks; one rank without any); the model reads back and scores as the one-process one;
# hhmm fit's model (sharded reading too; EM and the estimate alone) and features fit's
# pipeline are the same bytes for 1, 2 and 4 processes; bad input is reported once and every rank exits 3; eval's result file is
# the same for 1, 2 and 4 processes (provenance and timings aside); a rank killed in the
# middle of training ends the job with an error instead of a hang; commands
# that do not run distributed refuse. Skipped (exit 77) without mpirun.
#   mpi_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=../cli/test_lib.sh
source "$SRC/tests/cli/test_lib.sh"

if ! command -v mpirun >/dev/null 2>&1; then
  echo "mpirun not found: skipped"
  exit 77
fi
# CI runs as root, and containers lack the shared-memory single copy: set
# here only, for this test's processes.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none
# 4 ranks x 1 thread on a 2-core machine.
export OMP_NUM_THREADS=1
run() {  # run NP ARGS...: the binary under mpirun with NP processes
  local np="$1"
  shift
  timeout 60 mpirun --oversubscribe -np "$np" "$A" "$@"
}
# The file without its provenance object (the command line and the process
# count differ by design), byte for byte otherwise.
strip_provenance() {
  awk '/^  "provenance": \{/ { skip = 1 } !skip { print } skip && /^  \},?$/ { skip = 0 }' "$1"
}
same_bytes() {  # same_bytes A B WHAT
  if cmp -s <(strip_provenance "$1") <(strip_provenance "$2"); then ok; else
    fail "$3: $(basename "$1") and $(basename "$2") differ"
    diff <(strip_provenance "$1") <(strip_provenance "$2") | head -5 | sed 's/^/  | /'
  fi
}

# bad_input WHAT FILE LINE OUTPUT NP ARGS...: the run of ARGS on NP processes
# exits 3 on every rank, reports FILE:LINE: once and writes no OUTPUT.
bad_input() {
  local what="$1" file="$2" line="$3" output="$4" np="$5"
  shift 5
  run "$np" "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  if [[ $rc -eq 3 ]]; then ok; else fail "$what: exit $rc, expected 3"; sed 's/^/  | /' "$WORK/err" | head -5; fi
  local n
  n=$(grep -c "^error: .*$(basename "$file"):$line:" "$WORK/err")
  if [[ $n -eq 1 ]]; then ok; else fail "$what: reported $n times, expected once"; sed 's/^/  | /' "$WORK/err" | head -8; fi
  if [[ -e "$output" ]]; then fail "$what wrote $(basename "$output")"; else ok; fi
}

# --- data: 24 sampled sequences (so 4 ranks hold 6 chunks each) -----------------
G="$WORK/gen"
expect_exit 0 "sample training data" -- "$A" hmm sample "$SRC/tests/data/golden/hmm_v1_gaussian_diag.json" \
  --sequences 24 --length 60 --seed 5 --out "$G"

# --- hmm fit: the same model for 1, 2 and 4 processes ----------------------------
expect_exit 0 "hmm fit alone" -- "$A" hmm fit "$G" --states 3 --iterations 8 --tolerance -1 -o "$WORK/m1.json" -q
for np in 2 4; do
  expect_exit 0 "hmm fit -np $np" -- run "$np" hmm fit "$G" --states 3 --iterations 8 --tolerance -1 \
    -o "$WORK/m$np.json"
  same_bytes "$WORK/m1.json" "$WORK/m$np.json" "hmm fit -np $np"
  contains "$WORK/m$np.json" "\"processes\": $np" "hmm fit -np $np provenance"
done
if grep -q '"processes"' "$WORK/m1.json"; then fail "one-process model records processes"; else ok; fi
# The reader takes the member (and the model scores as the one-process one).
expect_exit 0 "model check of a 4-process model" -- "$A" model check "$WORK/m4.json"
expect_exit 0 "hmm score with a 4-process model" -- "$A" hmm score "$G" --model "$WORK/m4.json" --json "$WORK/s4.json"
expect_exit 0 "hmm score with the one-process model" -- "$A" hmm score "$G" --model "$WORK/m1.json" --json "$WORK/s1.json"
if cmp -s "$WORK/s1.json" "$WORK/s4.json"; then ok; else fail "scores of the 1- and 4-process models differ"; fi
# Rank 0 alone prints the summary.
run 4 hmm fit "$G" --states 3 --iterations 2 -o "$WORK/m4b.json" >"$WORK/out" 2>"$WORK/err"
if [[ $(grep -c '^wrote ' "$WORK/out") -eq 1 ]]; then ok; else fail "hmm fit -np 4 summary printed $(grep -c '^wrote ' "$WORK/out") times"; fi
# A mixture (k-means++ start, every emission array exchanged) and an ergodic categorical.
expect_exit 0 "gmm fit alone" -- "$A" hmm fit "$G" --states 2 --emission gmm-diag:2 --iterations 4 -o "$WORK/g1.json" -q
expect_exit 0 "gmm fit -np 4" -- run 4 hmm fit "$G" --states 2 --emission gmm-diag:2 --iterations 4 -o "$WORK/g4.json"
same_bytes "$WORK/g1.json" "$WORK/g4.json" "gmm fit -np 4"
# Sharded reading (each rank reads its chunks' files): the left-right start
# (uniform and, restart 1, jittered segmentation) with full covariances, and
# 4 ranks on 3 CSV files (one rank holds no chunk).
LR=(--states 3 --topology left-right --restarts 2 --emission gaussian-full --iterations 3)
expect_exit 0 "left-right fit alone" -- "$A" hmm fit "$G" "${LR[@]}" -o "$WORK/l1.json" -q
expect_exit 0 "left-right fit -np 4" -- run 4 hmm fit "$G" "${LR[@]}" -o "$WORK/l4.json"
same_bytes "$WORK/l1.json" "$WORK/l4.json" "left-right fit -np 4"
C3="$WORK/three"
mkdir -p "$C3"
for f in $(ls "$G"/*.csv | grep -v labels | head -3); do cp "$f" "$C3/"; done
expect_exit 0 "3 files alone" -- "$A" hmm fit "$C3" --states 2 --iterations 3 -o "$WORK/c1.json" -q
expect_exit 0 "3 files -np 4" -- run 4 hmm fit "$C3" --states 2 --iterations 3 -o "$WORK/c4.json"
same_bytes "$WORK/c1.json" "$WORK/c4.json" "3 files -np 4"
# Every other kind reads sharded too (docs/distributed.md): the mixtures'
# per-state k-means over per-chunk frames (left-right with a jittered restart,
# and full covariances), the symbol kinds' counts (restart 1: the ergodic
# factors) -- each the one-process bytes.
MX=(--states 2 --topology left-right --restarts 2 --emission gmm-diag:2 --iterations 2)
expect_exit 0 "left-right gmm fit alone" -- "$A" hmm fit "$G" "${MX[@]}" -o "$WORK/x1.json" -q
expect_exit 0 "left-right gmm fit -np 2" -- run 2 hmm fit "$G" "${MX[@]}" -o "$WORK/x2.json"
same_bytes "$WORK/x1.json" "$WORK/x2.json" "left-right gmm fit -np 2"
GF=(--states 2 --emission gmm-full:2 --iterations 2)
expect_exit 0 "gmm-full fit alone" -- "$A" hmm fit "$G" "${GF[@]}" -o "$WORK/f1.json" -q
expect_exit 0 "gmm-full fit -np 4" -- run 4 hmm fit "$G" "${GF[@]}" -o "$WORK/f4.json"
same_bytes "$WORK/f1.json" "$WORK/f4.json" "gmm-full fit -np 4"
Y="$WORK/symbols"
expect_exit 0 "sample symbol data" -- "$A" hmm sample "$SRC/tests/data/golden/hmm_v1_categorical.json" \
  --sequences 24 --length 40 --seed 3 --out "$Y"
CA=(--states 2 --emission categorical --restarts 2 --iterations 3)
expect_exit 0 "categorical fit alone" -- "$A" hmm fit "$Y" "${CA[@]}" -o "$WORK/y1.json" -q
for np in 2 4; do
  expect_exit 0 "categorical fit -np $np" -- run "$np" hmm fit "$Y" "${CA[@]}" -o "$WORK/y$np.json"
  same_bytes "$WORK/y1.json" "$WORK/y$np.json" "categorical fit -np $np"
done
PC="$WORK/product"
expect_exit 0 "sample product data" -- "$A" hmm sample "$SRC/tests/data/golden/hmm_v1_product_categorical.json" \
  --sequences 24 --length 40 --seed 4 --out "$PC"
PR=(--states 2 --emission product-categorical --topology left-right --iterations 3)
expect_exit 0 "product fit alone" -- "$A" hmm fit "$PC" "${PR[@]}" -o "$WORK/q1.json" -q
expect_exit 0 "product fit -np 4" -- run 4 hmm fit "$PC" "${PR[@]}" -o "$WORK/q4.json"
same_bytes "$WORK/q1.json" "$WORK/q4.json" "product fit -np 4"
# A value that is no symbol in one rank's file: reported once, exit 3 everywhere.
YB="$WORK/bad-symbols"
cp -r "$Y" "$YB"
bad=$(ls "$YB"/*.csv | grep -v labels | sed -n 20p)
sed -i '5s/.*/1.5/' "$bad"
bad_input "bad symbol -np 4" "$bad" 5 "$WORK/bad-y.json" 4 hmm fit "$YB" "${CA[@]}" -o "$WORK/bad-y.json"

# --- hhmm fit: sharded reading, the estimate from labels and the E-steps spread ------
# The same model for 1, 2 and 4 processes: EM (--iterations 3) and the
# estimate alone (--iterations 0, chains of 2 states: each state's start over
# per-chunk frames; the mixtures' and the symbol kinds' starts are checked on
# 1 to 5 simulated ranks by tests/recognition/hhmm_recognizer_test.cc).
S0="$WORK/seed000"
expect_exit 0 "generate seed000" -- "$A" -q dataset generate seed000 --out "$S0" --repetitions 2
HH=(--level primitive --top-level activity --iterations 3 --semi-supervised)
H0=(--level primitive --top-level activity --iterations 0 --primitive-states 2)
expect_exit 0 "hhmm fit alone" -- "$A" -q hhmm fit "$S0" "${HH[@]}" -o "$WORK/h1.json"
expect_exit 0 "hhmm estimate alone" -- "$A" -q hhmm fit "$S0" "${H0[@]}" -o "$WORK/z1.json"
for np in 2 4; do
  expect_exit 0 "hhmm fit -np $np" -- run "$np" hhmm fit "$S0" "${HH[@]}" -o "$WORK/h$np.json"
  same_bytes "$WORK/h1.json" "$WORK/h$np.json" "hhmm fit -np $np"
  contains "$WORK/h$np.json" "\"processes\": $np" "hhmm fit -np $np provenance"
  expect_exit 0 "hhmm estimate -np $np" -- run "$np" hhmm fit "$S0" "${H0[@]}" -o "$WORK/z$np.json"
  same_bytes "$WORK/z1.json" "$WORK/z$np.json" "hhmm estimate -np $np"
done
# A bad value in a file of rank 3 of 4 (demonstration 30 of 40), and an
# unknown label in a labels file of rank 1 of 2: reported once with the file's
# line, exit 3 on every rank, no model.
HB="$WORK/seed000-bad"
cp -r "$S0" "$HB"
bad="$HB/box-HANDOVER-s1-r1.tracking.csv"
sed -i '5s/^[^,]*,/x,/' "$bad"
bad_input "hhmm bad input -np 4" "$bad" 5 "$WORK/bad-h.json" 4 hhmm fit "$HB" "${HH[@]}" -o "$WORK/bad-h.json"
cp "$S0/$(basename "$bad")" "$bad"
labels=$(python3 -c 'import json, sys; d = json.load(open(sys.argv[1]))["demonstrations"][22]; print(d["labels"]["primitive"]["file"])' "$HB/dataset.json")
sed -i '3s/,[^,]*$/,NOPE/' "$HB/$labels"
bad_input "hhmm unknown label -np 2" "$labels" 3 "$WORK/bad-h.json" 2 hhmm fit "$HB" "${HH[@]}" \
  -o "$WORK/bad-h.json"

# --- eval: folds spread over the ranks, the same result file -------------------------
# The result without provenance and without timings ("seconds" objects, which
# are wall clock) is the same bytes for 1, 2 and 4 processes.
strip_timings() {
  strip_provenance "$1" | awk '/"seconds": \{/ { s = 1 } !s { print } s && /\},?$/ { s = 0 }'
}
same_result() {  # same_result A B WHAT
  if [[ -s "$1" ]] && cmp -s <(strip_timings "$1") <(strip_timings "$2"); then ok; else
    fail "$3: $(basename "$1") and $(basename "$2") differ"
    diff <(strip_timings "$1") <(strip_timings "$2") | head -5 | sed 's/^/  | /'
  fi
}
SEG=(--method svm-hmm --protocol kfold:4 --level state --features all --subsample 2)
expect_exit 0 "eval svm-hmm alone" -- "$A" -q eval "$G" "${SEG[@]}" --json "$WORK/e1.json"
for np in 2 4; do
  expect_exit 0 "eval svm-hmm -np $np" -- run "$np" eval "$G" "${SEG[@]}" --json "$WORK/e$np.json"
  same_result "$WORK/e1.json" "$WORK/e$np.json" "eval svm-hmm -np $np"
  contains "$WORK/e$np.json" "\"processes\": $np" "eval -np $np provenance"
done
# Rank 0 alone prints the table.
if [[ $(grep -c '^overall' "$WORK/out") -eq 1 ]]; then ok; else fail "eval -np 4 printed the table $(grep -c '^overall' "$WORK/out") times"; fi
# Isolated classification (its own fold outputs): a class per sequence.
K="$WORK/classes"
cp -r "$G" "$K"
sed -i 's/^      "id": "seq[0-9]*[02468]",/&\n      "metadata": {"class": "even"},/; s/^      "id": "seq[0-9]*[13579]",/&\n      "metadata": {"class": "odd"},/' "$K/dataset.json"
expect_exit 0 "eval hmm-class alone" -- "$A" -q eval "$K" --method hmm-class --protocol kfold:3 --json "$WORK/k1.json"
expect_exit 0 "eval hmm-class -np 2" -- run 2 eval "$K" --method hmm-class --protocol kfold:3 --json "$WORK/k2.json"
same_result "$WORK/k1.json" "$WORK/k2.json" "eval hmm-class -np 2"

# --- features fit: the same pipeline for 1, 2 and 4 processes (per-chunk sums) --------
P="$WORK/pipeline.json"
echo '[{"median": {"window": 3}}, {"scale": {"type": "z-score"}}, {"pca": {"components": 1}},
      {"velocity": {"append": true}}, {"scale": {}}]' >"$P"
expect_exit 0 "features fit alone" -- "$A" features fit "$G" --pipeline "$P" -o "$WORK/p0.json" -q
for np in 1 2 4; do
  expect_exit 0 "features fit -np $np" -- run "$np" features fit "$G" --pipeline "$P" -o "$WORK/p$np.json"
  same_bytes "$WORK/p0.json" "$WORK/p$np.json" "features fit -np $np"
done
contains "$WORK/p4.json" "\"processes\": 4" "features fit -np 4 provenance"
run 4 features fit "$G" --pipeline "$P" -o "$WORK/p4.json" >"$WORK/out" 2>&1
if [[ $(grep -c '^wrote ' "$WORK/out") -eq 1 ]]; then ok; else fail "features fit -np 4 summary printed $(grep -c '^wrote ' "$WORK/out") times"; fi

# --- bad input: one report, exit 3 on every rank ------------------------------------
B="$WORK/bad"
cp -r "$G" "$B"
first=$(ls "$B"/*.csv | grep -v labels | sed -n 7p)
sed -i '5s/^[^,]*,/x,/' "$first"
run 4 hmm fit "$B" --states 3 --iterations 2 -o "$WORK/bad.json" >"$WORK/out" 2>"$WORK/err"
rc=$?
if [[ $rc -eq 3 ]]; then ok; else fail "bad input -np 4: exit $rc, expected 3"; sed 's/^/  | /' "$WORK/err" | head -5; fi
n=$(grep -c "^error: .*$(basename "$first"):5:" "$WORK/err")
if [[ $n -eq 1 ]]; then ok; else fail "bad input -np 4: reported $n times, expected once"; sed 's/^/  | /' "$WORK/err" | head -8; fi
if [[ -e "$WORK/bad.json" ]]; then fail "bad input -np 4 wrote a model"; else ok; fi
run 2 eval "$B" "${SEG[@]}" --json "$WORK/bad-eval.json" >"$WORK/out" 2>"$WORK/err"
rc=$?
if [[ $rc -eq 3 ]]; then ok; else fail "eval bad input -np 2: exit $rc, expected 3"; sed 's/^/  | /' "$WORK/err" | head -5; fi
n=$(grep -c "^error: .*$(basename "$first"):5:" "$WORK/err")
if [[ $n -eq 1 ]]; then ok; else fail "eval bad input -np 2: reported $n times, expected once"; sed 's/^/  | /' "$WORK/err" | head -8; fi
if [[ -e "$WORK/bad-eval.json" ]]; then fail "eval bad input -np 2 wrote a result"; else ok; fi

run 2 features fit "$B" --pipeline "$P" -o "$WORK/bad-p.json" >"$WORK/out" 2>"$WORK/err"
rc=$?
if [[ $rc -eq 3 ]]; then ok; else fail "features fit bad input -np 2: exit $rc, expected 3"; sed 's/^/  | /' "$WORK/err" | head -5; fi
n=$(grep -c "^error: .*$(basename "$first"):5:" "$WORK/err")
if [[ $n -eq 1 ]]; then ok; else fail "features fit bad input -np 2: reported $n times, expected once"; sed 's/^/  | /' "$WORK/err" | head -8; fi
if [[ -e "$WORK/bad-p.json" ]]; then fail "features fit bad input -np 2 wrote a pipeline"; else ok; fi

# --- a rank killed in the middle of training: the job fails, no hang -----------------
start=$SECONDS
APPRENTICE_MPI_TEST_KILL=2:3 run 4 hmm fit "$G" --states 3 --iterations 50 --tolerance -1 \
  -o "$WORK/killed.json" >"$WORK/out" 2>"$WORK/err"
rc=$?
if [[ $rc -ne 0 && $rc -ne 124 ]]; then ok; else fail "killed rank: exit $rc, expected a failure (124 = hang)"; fi
contains "$WORK/err" "signal 9" "killed rank: mpirun names the signal"
if [[ -e "$WORK/killed.json" ]]; then fail "killed rank: a model was written"; else ok; fi
echo "killed-rank run: $((SECONDS - start)) s"

# --- commands that do not run distributed refuse -------------------------------------
expect_exit 2 "hmm score -np 2" -- run 2 hmm score "$G" --model "$WORK/m1.json"
contains "$WORK/err" "'hmm score' does not run distributed" "hmm score -np 2"

finish
