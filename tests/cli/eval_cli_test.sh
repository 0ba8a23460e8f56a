#!/usr/bin/env bash
# End-to-end tests of `apprentice eval` on a tiny dataset generated here (3
# subjects × 2 trials, 3 gestures cycling, 2 channels whose means separate the
# gestures under deterministic pseudo-noise): exit codes, the printed table,
# the result JSON, the HTML report, determinism across --threads, the SVM
# output cache shared by svm and svm-hmm, and error messages.
#   eval_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

D="$WORK/tiny"
# shellcheck source=tiny_gesture_dataset.sh
source "$(dirname "$0")/tiny_gesture_dataset.sh"
make_tiny_gesture_dataset "$D"

FAST=(--features all --scaling z-score --sigma 0 --subsample 2)

# --- help and errors -------------------------------------------------------------
expect_exit 0 "eval --help" -- "$A" eval --help
contains "$WORK/out" "apprentice eval jigsaws-kt --method svm-hmm --protocol louo" "eval --help"
contains "$WORK/out" "hmm-network" "eval --help"
expect_exit 2 "unknown method" -- "$A" eval "$D" --method crf
contains "$WORK/err" '--method "crf": expected one of svm, svm-hmm, hmm-network, gmm-hmm-network, hhmm, hhmm-svm, svm-summary, hmm-class' "unknown method"
expect_exit 2 "unknown feature set" -- "$A" eval "$D" --method svm --features elbow
contains "$WORK/err" '"elbow"' "unknown feature set"
expect_exit 2 "bad context" -- "$A" eval "$D" --method svm --context 3,x
contains "$WORK/err" "--context 3,x" "bad context"
expect_exit 2 "bad duration" -- "$A" eval "$D" --method svm-hmm --duration left-right:0
contains "$WORK/err" "left-right:N" "bad duration"
expect_exit 2 "bad decode" -- "$A" eval "$D" --method svm-hmm --decode mpm --json "$WORK/bad-decode.json"
if [[ -e "$WORK/bad-decode.json" ]]; then fail "a refused --decode wrote its --json file"; else ok; fi
contains "$WORK/err" 'decode: expected viterbi or posterior, found "mpm"' "bad decode"
expect_exit 2 "variant without svm-hmm" -- "$A" eval "$D" --method svm --emission scaled
contains "$WORK/err" "expected --method svm-hmm" "variant without svm-hmm"
expect_exit 2 "bad trial normalization" -- "$A" eval "$D" --method svm --trial-normalization median
contains "$WORK/err" "--trial-normalization" "bad trial normalization"
expect_exit 2 "trial normalization channels matching nothing" -- "$A" --threads 1 eval "$D" --method svm "${FAST[@]}" --trial-normalization center --trial-normalization-channels '*_gripper_angle'
contains "$WORK/err" 'expected patterns matching a feature channel, found "*_gripper_angle"' "trial normalization channels matching nothing"
expect_exit 2 "unknown protocol" -- "$A" eval "$D" --method svm --protocol halves
expect_exit 3 "missing dataset" -- "$A" eval "$WORK/nowhere" --method svm

# --- svm, then svm-hmm sharing the cache ------------------------------------------
C="$WORK/cache"
expect_exit 0 "svm louo" -- "$A" --threads 1 eval "$D" --method svm "${FAST[@]}" --cache "$C" --json "$WORK/svm.json"
contains "$WORK/out" "overall" "svm table"
contains "$WORK/out" "subject S2" "svm table per fold"
contains "$WORK/svm.json" '"frame_accuracy"' "svm JSON"
contains "$WORK/svm.json" '"method": "svm"' "svm JSON"
contains "$WORK/svm.json" '"cache": "miss"' "svm JSON cache"
if grep -q '"inner_svms"' "$WORK/svm.json"; then fail "svm fitted the inner SVMs it does not read"; else ok; fi
n=$(find "$C" -name '*.outputs' | wc -l)
if [[ $n -eq 3 ]]; then ok; else fail "cache: $n output files, expected 3 (one per fold)"; fi
expect_exit 0 "svm-hmm louo" -- "$A" --threads 2 eval "$D" --method svm-hmm "${FAST[@]}" --cache "$C" --json "$WORK/hmm.json" --report "$WORK/hmm.html"
contains "$WORK/hmm.json" '"cache": "disk"' "svm-hmm reuses the cache"
contains "$WORK/hmm.json" '"cache_inner": "miss"' "svm-hmm fits the inner SVMs svm left out"
contains "$WORK/hmm.json" '"inner_svms"' "svm-hmm inner SVM stage time"
contains "$WORK/hmm.json" '"best_configuration": true' "bare svm-hmm"
contains "$WORK/hmm.html" "<svg" "HTML report"
contains "$WORK/hmm.json" '"hmm_selection"' "bare svm-hmm records its per-fold selection"
expect_exit 0 "svm-hmm posterior variant" -- "$A" --threads 1 eval "$D" --method svm-hmm "${FAST[@]}" --cache "$C" --decode posterior --emission-weight 0.05 --transition-pseudo-count 0 --json "$WORK/post.json"
contains "$WORK/post.json" '"decode": "posterior"' "posterior variant JSON"
if grep -q '"hmm_selection"' "$WORK/post.json"; then fail "a fixed variant ran the selection"; else ok; fi
edit() { sed -n '/"overall"/,$p' "$1" | grep -m1 '"edit_score"' | sed 's/[^0-9.]//g'; }
if awk -v a="$(edit "$WORK/hmm.json")" -v b="$(edit "$WORK/svm.json")" 'BEGIN { exit !(a > b) }'; then ok; else
  fail "svm-hmm edit $(edit "$WORK/hmm.json") not above svm's $(edit "$WORK/svm.json")"
fi

# Per-trial centring changes the features, so the SVMs are refitted (new cache keys).
expect_exit 0 "svm louo, trials centred" -- "$A" --threads 1 eval "$D" --method svm "${FAST[@]}" --trial-normalization center --trial-normalization-channels '*_pos_x' --cache "$C" --json "$WORK/centred.json"
contains "$WORK/centred.json" '"cache": "miss"' "trial centring misses the cache"
contains "$WORK/centred.json" '"trial_normalisation": "center"' "trial centring in the JSON"
contains "$WORK/centred.json" '"*_pos_x"' "trial centring channels in the JSON"
n=$(find "$C" -name '*.outputs' | wc -l)
if [[ $n -eq 6 ]]; then ok; else fail "cache after centring: $n output files, expected 6"; fi

# --- results select: per fold the configuration of best inner score --------------
expect_exit 0 "svm-hmm louo, trials centred" -- "$A" --threads 1 eval "$D" --method svm-hmm "${FAST[@]}" --trial-normalization center --trial-normalization-channels '*_pos_x' --cache "$C" --json "$WORK/hmm-centred.json"
contains "$WORK/hmm-centred.json" '"cache": "disk"' "centred svm-hmm reuses the centred svm's fits"
expect_exit 0 "results select" -- "$A" results select "$WORK/hmm.json" "$WORK/hmm-centred.json" --json "$WORK/select.json"
contains "$WORK/out" "| fold | chosen | inner scores |" "results select table"
contains "$WORK/out" "trial center *_pos_x" "results select names the configurations"
contains "$WORK/out" "| 6 trials |" "results select pools the 6 labelled trials"
contains "$WORK/select.json" '"format": "apprentice-fold-selection"' "results select JSON"
contains "$WORK/select.json" '"inner_scores"' "results select JSON folds"
expect_exit 3 "results select of a fixed decoder" -- "$A" results select "$WORK/hmm.json" "$WORK/svm.json" --json "$WORK/select-bad.json"
contains "$WORK/err" 'svm.json:/folds/0/details: expected an "hmm_selection" table' "results select without inner scores"
if [[ -e "$WORK/select-bad.json" ]]; then fail "a refused results select wrote its --json file"; else ok; fi
printf '{"format": "apprentice-evaluation",\n  "kind": ' >"$WORK/truncated.json"
expect_exit 3 "results select of a truncated file" -- "$A" results select "$WORK/truncated.json"
contains "$WORK/err" "truncated.json:2:" "results select names line of a syntax error"

# --- determinism across --threads (without the cache) -----------------------------
strip() { grep -v -e '"seconds"' -e '_s"' -e '"threads"' -e '"command_line"' -e '"cache"' -e '": [0-9.e-]*,\?$' "$1"; }
expect_exit 0 "threads 1" -- "$A" --threads 1 eval "$D" --method svm-hmm --emission confusion --duration left-right:3 "${FAST[@]}" --json "$WORK/t1.json"
expect_exit 0 "threads 2" -- "$A" --threads 2 eval "$D" --method svm-hmm --emission confusion --duration left-right:3 "${FAST[@]}" --json "$WORK/t2.json"
scores() { sed -n '/"overall"/,/}/p' "$1"; }
if [[ -n "$(scores "$WORK/t1.json")" ]] && diff <(scores "$WORK/t1.json") <(scores "$WORK/t2.json") >/dev/null; then ok; else
  fail "overall scores differ between --threads 1 and 2"
fi

# --- the baselines ---------------------------------------------------------------
expect_exit 0 "hmm-network loso" -- "$A" eval "$D" --method hmm-network --protocol loso "${FAST[@]}" --json "$WORK/net.json"
contains "$WORK/out" "trial 1" "loso folds"
contains "$WORK/net.json" '"protocol": "loso"' "network JSON"

# --- hmm-class on constant channels (issue 21 item 9) -----------------------------
# examples/workbench as classes: qy and qz are 0 in every series (a tracker that
# never turns); thumb_pressure is made 999 throughout class s1 (a dead sensor
# reads its unloaded value). Exit 0, finite scores, one warning per channel.
C="$WORK/constant"
mkdir -p "$C"
cp "$SRC"/examples/workbench/*.csv "$C/"
for f in "$C"/s1_1.csv "$C"/s1_2.csv; do
  awk -F, -v OFS=, 'NR > 1 { $7 = 999 } 1' "$f" >"$f.tmp" && mv "$f.tmp" "$f"
done
"$A" -q dataset init "$C" --pattern '{class}_{trial}.csv' --stream glove --level operation || fail "dataset init constant"
expect_exit 0 "hmm-class on constant channels" -- "$A" eval "$C" --method hmm-class --protocol kfold:2 --json "$WORK/constant.json"
contains "$WORK/err" 'channel "qz" is 0 in every series: it cannot separate the classes' "constant channel warned"
contains "$WORK/err" 'channel "thumb_pressure" is constant in every series of class "s1" (999)' "channel constant in a class warned"
n=$(grep -c 'channel "qz"' "$WORK/err")
[[ $n -eq 1 ]] && ok || fail "qz warned $n times, expected once"
python3 - "$WORK/constant.json" <<'EOF' && ok || fail "hmm-class on constant channels: a score is not finite"
import json, math, sys
r = json.load(open(sys.argv[1]))
assert len(r["folds"]) == 2, r["folds"]
for f in r["folds"]:
    assert all(math.isfinite(v) for v in f["details"]["log_likelihood"].values()), f["details"]
assert 0 <= r["overall"]["accuracy"] <= 1, r["overall"]
EOF

# --- results table: the result files side by side ---------------------------------
expect_exit 0 "results table" -- "$A" results table "$WORK/svm.json" "$WORK/hmm.json" "$WORK/post.json" "$WORK/centred.json" "$WORK/net.json"
contains "$WORK/out" "| dataset | method | protocol | accuracy | edit |" "results table header"
contains "$WORK/out" "svm-hmm (scaled, fitted, selected, all, scaling z-score, subsample 2)" "results table bare svm-hmm"
contains "$WORK/out" "svm-hmm (scaled, fitted, w 0.05, posterior, pc 0, all, scaling z-score, subsample 2)" "results table posterior variant"
contains "$WORK/out" "svm (all, scaling z-score, trial center *_pos_x, subsample 2)" "results table trial normalisation"
contains "$WORK/out" "| hmm-network (all, scaling z-score) | loso |" "results table network row"
echo '{"format": "apprentice-model"}' >"$WORK/notresult.json"
expect_exit 3 "results table of a model file" -- "$A" results table "$WORK/notresult.json"
contains "$WORK/err" "apprentice-evaluation" "results table format error"

finish
