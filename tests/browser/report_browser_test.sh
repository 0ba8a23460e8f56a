#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The reports as a person sees them: renders the HTML reports the CLI writes
# in Debian's chromium at 1400 px (check_reports.mjs, playwright-core) and
# checks that no table and no element is wider than the page and that the
# folds' raw details stay in closed <details>. Reports checked:
# - a pbd report of the built-in demonstrator (seed 003; a small run);
# - the imitation report (`imitate report`, seed 002) of a small seed002
#   dataset, observed from the hand path;
# - evaluation reports of examples/workbench: svm-hmm (its per-fold decoder
#   selection is the largest "details") and gmm-hmm-network;
# - the JIGSAWS Knot_Tying LOUO report (hmm-network), only when the recordings
#   are at $APPRENTICE_DATA/jigsaws (default ../shared/data next to the
#   source); they are not shipped, so elsewhere this one is left out with a note.
# The reports and a full-page screenshot of each (NAME.png) are kept in OUT_DIR
# for people to look at.
#
# Usage: report_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR
# Exit 0 = pass, 1 = fail, 77 = skipped: node, the npm packages
# (scripts/install-deps.sh runs `npm ci` in tests/browser) or chromium absent.
set -euo pipefail

cli=${1:?usage: report_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR}
src=${2:?usage: report_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR}
out=${3:?usage: report_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR}
here=$src/tests/browser
chromium=${CHROMIUM:-/usr/bin/chromium}

source "$here/browser_lib.sh"
require_browser

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
out=$(cd "$out" && pwd)  # absolute: node runs in $here
rm -f "$out"/*.html "$out"/*.png

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
run() {  # run LOG ARGS...: the CLI, its output in $work/LOG, shown on failure
  local log=$work/$1
  shift
  "$cli" "$@" >"$log" 2>&1 || { cat "$log" >&2; fail "apprentice $* exited with $?"; }
}

# A small seed 003 run: 2 subjects, 6 demonstrations per operation, 4
# processes per object (under 5 s); the tables have every object and variable.
run generate.log pbd generate --out "$work/is" --subjects 2 --demos-per-operation 6 \
  --processes-per-object 4 --seed 1
run train.log pbd train "$work/is"
run evaluate.log pbd evaluate "$work/is" --report "$out/pbd.html"

# Seed 002: 2 subjects x 6 gestures, BIC over 1-6 states (a few seconds).
run seed002.log dataset generate seed002 --out "$work/s2" --subjects 2
run imitate-fit.log imitate fit "$work/s2" --modalities 'hand=hand_*,joints=joint_*' \
  --states 1..6 -o "$work/s2.json"
run imitate-report.log imitate report "$work/s2" --model "$work/s2.json" --from hand \
  --out "$out/imitation-seed002.html"

fast=(--protocol louo --level operation --features all --scaling z-score --sigma 0 --subsample 2)
run svm-hmm.log --threads 2 eval "$src/examples/workbench" --method svm-hmm "${fast[@]}" \
  --report "$out/workbench-svm-hmm.html"
run gmm.log --threads 2 eval "$src/examples/workbench" --method gmm-hmm-network "${fast[@]}" \
  --report "$out/workbench-gmm-hmm-network.html"

data=${APPRENTICE_DATA:-$src/../shared/data}
if [[ -d $data/jigsaws/kinematics ]]; then
  run import.log dataset import jigsaws "$data/jigsaws" --task knot_tying --out "$work/kt"
  run jigsaws.log eval "$work/kt" --method hmm-network --protocol louo --level gesture \
    --report "$out/jigsaws-knot_tying-hmm-network-louo.html"
else
  echo "note: JIGSAWS not found at $data/jigsaws (not shipped): its report is not checked"
fi

cd "$here"
node check_reports.mjs "$out" "$out"/*.html
