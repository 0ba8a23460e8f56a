#!/usr/bin/env bash
# End-to-end tests of `apprentice imitate report` (report/imitation_report.h,
# docs/report.md section 5.1) on the generated two-modality dataset
# (imitate_dataset.py): a model without the wave, so that the dataset's waves
# give the ROC of recognition with rejection; one BIC chart per gesture, the
# J_tot matrix of gestures x models, the same bytes on a second run and with
# one thread, the ROC of an open-set eval result given with --json, and bad
# input with its exit code and message.
# Usage: imitate_report_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

# 12 demonstrations of circle, line and wave; the model knows the first two.
GEN="$(dirname "$0")/imitate_dataset.py"
D="$WORK/all"
python3 "$GEN" "$WORK/known" --without wave
python3 "$GEN" "$D"
M="--modalities hand=hand_*,joints=joint_*"
expect_exit 0 "fit without the wave" -- "$A" imitate fit "$WORK/known" $M --states 1..4 --frames 40 -o "$WORK/k.json" -q

expect_exit 0 "report --help" -- "$A" imitate report --help
contains "$WORK/out" "--max-channels" "help names --max-channels"
contains "$WORK/out" "apprentice imitate report seed002 --model m.json --from hand --out report.html" "help example"

# --- the page ----------------------------------------------------------------------
expect_exit 0 "report" -- "$A" imitate report "$D" --model "$WORK/k.json" --from hand --out "$WORK/r.html"
contains "$WORK/out" "wrote $WORK/r.html: 2 gestures, 12 demonstrations, observed hand" "report says what it wrote"
python3 - "$WORK/r.html" <<'PY' && ok || fail "the page: BIC per gesture, reproductions, ROC, J_tot 3 x 2, self-contained"
import re, sys
html = open(sys.argv[1], encoding="utf-8").read()
assert html.count(': state selection"') == 2, "one BIC chart per gesture"
for what in ("demonstrations", "reproduced"):  # per gesture and modality
    assert sum(html.count(f'{g}: {m} {what}"') for g in ("circle", "line") for m in ("hand", "joints")) == 4
assert "across modalities (observed: hand)" in html
assert "ROC of the dataset" in html and "ROC of 8 known and 4 unknown demonstrations" in html
m = re.search(r'<svg[^>]*aria-label="J_tot: test gestures x models".*?</svg>', html, re.S)
assert m and m.group(0).count('class="cell"') == 6, "J_tot: 3 gestures x 2 models"
for bad in ("<script", "http://", "https://", "url("):
    assert bad not in html, bad
PY
expect_exit 0 "report again, 1 thread" -- "$A" --threads 1 imitate report "$D" --model "$WORK/k.json" --from hand --out "$WORK/r1.html"
# The command line is in the page: the same one gives the same bytes.
expect_exit 0 "report again" -- "$A" imitate report "$D" --model "$WORK/k.json" --from hand --out "$WORK/r2.html"
sed 's/--threads 1 //; s/r1\.html/r2.html/' "$WORK/r1.html" >"$WORK/r1s.html"
cmp -s "$WORK/r1s.html" "$WORK/r2.html" && ok || fail "report: different bytes with another thread count"
ls "$WORK" | grep -q '\.tmp' && fail "a temporary file was left" || ok

# --- an open-set eval result -----------------------------------------------------------
C="$WORK/workbench"
mkdir -p "$C"
cp "$SRC"/examples/workbench/*.csv "$C/"
"$A" -q dataset init "$C" --pattern '{class}_{trial}.csv' --stream glove --level operation || fail "dataset init"
expect_exit 0 "eval --open-set 1" -- "$A" -q eval "$C" --method hmm-class --protocol kfold:2 --seed 3 --open-set 1 --json "$WORK/open.json"
expect_exit 0 "report --json" -- "$A" imitate report "$D" --model "$WORK/k.json" --json "$WORK/open.json" --out "$WORK/o.html"
contains "$WORK/o.html" "ROC of the open-set evaluation" "the eval result's ROC"
contains "$WORK/o.html" "per-model-quantile" "the eval result's rule"
expect_exit 0 "eval without --open-set" -- "$A" -q eval "$C" --method hmm-class --protocol kfold:2 --seed 3 --json "$WORK/closed.json"
expect_exit 3 "report --json of a closed-set result" -- "$A" imitate report "$D" --model "$WORK/k.json" --json "$WORK/closed.json" --out "$WORK/x.html"
contains "$WORK/err" "closed.json:/overall: expected an \"open_set\" member" "a closed-set result is refused at its pointer"
[[ -e "$WORK/x.html" ]] && fail "a refused report was written" || ok

# --- a model without the BIC rows ----------------------------------------------------
python3 - "$WORK/k.json" "$WORK/bare.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for g in j["gestures"]:
    g["selection"] = []
json.dump(j, open(sys.argv[2], "w"))
PY
expect_exit 3 "report of a model without BIC rows" -- "$A" imitate report "$D" --model "$WORK/bare.json" --out "$WORK/b.html"
contains "$WORK/err" "bare.json:/gestures/0/selection: expected at least one element" "no BIC rows: refused at the member"

# --- bad input -----------------------------------------------------------------------
expect_exit 2 "--from an unknown modality" -- "$A" imitate report "$D" --model "$WORK/k.json" --from foot --out "$WORK/x.html"
contains "$WORK/err" "modality 'foot' is not in the model" "--from an unknown modality"
expect_exit 2 "--max-demos 0" -- "$A" imitate report "$D" --model "$WORK/k.json" --max-demos 0 --out "$WORK/x.html"
expect_exit 2 "--out is the model" -- "$A" imitate report "$D" --model "$WORK/k.json" --out "$WORK/k.json"
python3 "$GEN" "$WORK/hand" --one-stream
expect_exit 3 "a dataset without the joints" -- "$A" imitate report "$WORK/hand" --model "$WORK/k.json" --out "$WORK/x.html"
contains "$WORK/err" "$WORK/hand" "the dataset is named"
[[ -e "$WORK/x.html" ]] && fail "a refused report was written" || ok

finish
