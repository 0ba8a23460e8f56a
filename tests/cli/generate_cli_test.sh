#!/usr/bin/env bash
# End-to-end tests of `apprentice dataset generate seed000`: the written folder
# passes `dataset check` with both label levels and the 24 Table 2 channels,
# the same seed gives the same bytes (any thread count) and another seed other
# data, bad options exit 2 with the option named, an existing non-empty DIR is
# refused without --force and nothing is left half-written.
#   generate_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

# --- help --------------------------------------------------------------------
expect_exit 0 "generate seed000 --help" -- "$A" dataset generate seed000 --help
contains "$WORK/out" "apprentice dataset generate seed000 --out seed000" "seed000 --help examples"
contains "$WORK/out" "--repetitions" "seed000 --help options"
expect_exit 2 "generate without a scenario" -- "$A" dataset generate
contains "$WORK/err" "expected a command after 'generate': seed000" "generate alone names the scenario"

# --- the default: one user x 4 repetitions (seed 000 section 7) -----------------
expect_exit 0 "generate seed000" -- "$A" dataset generate seed000 --out "$WORK/s"
contains "$WORK/out" "wrote $WORK/s: dataset seed000, 80 demonstrations, 1 subjects" "generate summary"
contains "$WORK/out" "24 channels" "generate channels"
[[ -e "$WORK/s.partial" ]] && fail "s.partial left behind" || ok
expect_exit 0 "check seed000" -- "$A" dataset check "$WORK/s"
contains "$WORK/out" "dataset seed000: 80 demonstrations, 1 subjects" "check summary"
contains "$WORK/out" "stream tracking: 24 channels (hnd_mot_x, hnd_mot_y, hnd_mot_z, hnd_ori_w" "check channels"
contains "$WORK/out" "obj_cls_mug, obj_cls_bottle" "check one-hot channels"
contains "$WORK/out" "level activity:" "activity level"
contains "$WORK/out" "level primitive:" "primitive level"
for label in APPRH GRTOP GRMID GRBOT LIFT TILT UNTLT PUTBK RETRT POUR DRINK SHIFT; do
  contains "$WORK/out" "$label " "label $label"
done
if grep -qE '^\(unlabelled\) +0$' "$WORK/out"; then ok; else fail "unlabelled frames"; fi
contains "$WORK/s/dataset.json" '"split": "train"' "split metadata"
contains "$WORK/s/dataset.json" '"trial": 4' "repetition as trial"
contains "$WORK/s/dataset.json" '"generator": "apprentice-demonstrator seed000 1"' "generator metadata"

# --- determinism -------------------------------------------------------------
expect_exit 0 "generate 2 repetitions" -- "$A" dataset generate seed000 --out "$WORK/r" --repetitions 2 -q
expect_exit 0 "generate again, 1 thread" -- "$A" dataset generate seed000 --out "$WORK/s1" --repetitions 2 --threads 1 -q
[[ -s "$WORK/out" ]] && fail "generate -q printed to stdout" || ok
if diff -r "$WORK/r" "$WORK/s1" >/dev/null; then ok; else fail "same seed, different bytes"; fi
expect_exit 0 "generate, another seed" -- "$A" dataset generate seed000 --out "$WORK/s2" --repetitions 2 --seed 2 -q
if diff -q "$WORK/r/mug-POUR-s1-r1.tracking.csv" "$WORK/s2/mug-POUR-s1-r1.tracking.csv" >/dev/null; then
  fail "another seed gave the same recording"
else ok; fi

# --- the multi-user variant with chained activities ----------------------------
expect_exit 0 "generate 2 subjects, chains" -- "$A" dataset generate seed000 --out "$WORK/m" --subjects 2 --repetitions 1 --chains 2 --chain-length 3
contains "$WORK/out" "44 demonstrations, 2 subjects" "multi-user summary"
expect_exit 0 "check multi-user" -- "$A" dataset check "$WORK/m" --json "$WORK/m.json"
contains "$WORK/m.json" '"subjects": 2' "multi-user check json"
contains "$WORK/m/dataset.json" '"id": "chain-s2-002"' "chain ids"

# --- bad options and existing folders ------------------------------------------
expect_exit 2 "--subjects 5" -- "$A" dataset generate seed000 --out "$WORK/b" --subjects 5
contains "$WORK/err" "--subjects" "--subjects named"
expect_exit 2 "--repetitions 0" -- "$A" dataset generate seed000 --out "$WORK/b" --repetitions 0
contains "$WORK/err" "--repetitions" "--repetitions named"
expect_exit 2 "--chain-length 9" -- "$A" dataset generate seed000 --out "$WORK/b" --chain-length 9
expect_exit 2 "--seed not a number" -- "$A" dataset generate seed000 --out "$WORK/b" --seed x
expect_exit 2 "no --out" -- "$A" dataset generate seed000
[[ -e "$WORK/b" || -e "$WORK/b.partial" ]] && fail "a refused run wrote something" || ok
expect_exit 2 "existing folder" -- "$A" dataset generate seed000 --out "$WORK/s2" --repetitions 1
contains "$WORK/err" "exists and is not an empty folder; pass --force" "existing folder message"
contains "$WORK/s2/dataset.json" '"trial": 2' "the refused run left the old folder"
expect_exit 0 "--force replaces it" -- "$A" dataset generate seed000 --out "$WORK/s2" --repetitions 1 --force -q
if grep -q '"trial": 2' "$WORK/s2/dataset.json"; then fail "--force kept the old dataset"; else ok; fi
mkdir -p "$WORK/empty"
expect_exit 0 "an empty folder is fine" -- "$A" dataset generate seed000 --out "$WORK/empty" --repetitions 1 -q

finish
