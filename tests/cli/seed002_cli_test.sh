#!/usr/bin/env bash
# End-to-end tests of `apprentice dataset generate seed002`: the written folder
# passes `dataset check` with its two streams (joints at 100 Hz, hand at
# 15 Hz) and section 4's split, the same seed gives the same bytes (any
# thread count), bad options exit 2 with the option named, and an existing
# non-empty DIR is refused without --force.
#   seed002_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

# --- help --------------------------------------------------------------------
expect_exit 0 "generate seed002 --help" -- "$A" dataset generate seed002 --help
contains "$WORK/out" "apprentice dataset generate seed002 --out seed002" "seed002 --help examples"
contains "$WORK/out" "--repetitions" "seed002 --help options"
expect_exit 2 "generate without a scenario" -- "$A" dataset generate
contains "$WORK/err" "seed000, seed002" "generate alone names both scenarios"

# --- the default: 8 subjects x 6 gestures (seed 002 section 4) ------------------
expect_exit 0 "generate seed002" -- "$A" dataset generate seed002 --out "$WORK/s"
contains "$WORK/out" "wrote $WORK/s: dataset seed002, 48 demonstrations, 8 subjects" "generate summary"
[[ -e "$WORK/s.partial" ]] && fail "s.partial left behind" || ok
expect_exit 0 "check seed002" -- "$A" dataset check "$WORK/s"
contains "$WORK/out" "dataset seed002: 48 demonstrations, 8 subjects" "check summary"
contains "$WORK/out" "stream joints: 4 channels (joint_flexion, joint_abduction, joint_rotation, joint_elbow), 100 Hz" "joints stream"
contains "$WORK/out" "stream hand: 3 channels (hand_x, hand_y, hand_z), 15 Hz" "hand stream"
expect_exit 0 "check --json" -- "$A" dataset check "$WORK/s" --json "$WORK/s.json"
contains "$WORK/s.json" '"demonstrations": 48' "check json"
for g in A B C wave knock drink; do
  contains "$WORK/s/dataset.json" "\"class\": \"$g\"" "class $g"
done
contains "$WORK/s/dataset.json" '"id": "knock-s8-r1"' "ids"
contains "$WORK/s/dataset.json" '"upper_arm_m": "' "link lengths in the metadata"
contains "$WORK/s/dataset.json" '"generator": "apprentice-demonstrator seed002 1"' "generator metadata"
[[ $(grep -c '"split": "train"' "$WORK/s/dataset.json") == 24 ]] && ok || fail "24 train gestures"
[[ $(grep -c '"split": "test"' "$WORK/s/dataset.json") == 24 ]] && ok || fail "24 test gestures"
head -1 "$WORK/s/A-s1-r1.joints.csv" >"$WORK/h"
contains "$WORK/h" "joint_flexion,joint_abduction,joint_rotation,joint_elbow" "joints CSV header"
# 100 Hz and 15 Hz over the same gesture: about 100 / 15 as many joint frames.
nj=$(($(wc -l <"$WORK/s/wave-s2-r1.joints.csv") - 1))
nh=$(($(wc -l <"$WORK/s/wave-s2-r1.hand.csv") - 1))
if ((nj * 15 >= (nh - 1) * 100 && (nj - 1) * 15 <= (nh + 1) * 100)); then ok; else
  fail "joint frames $nj and hand frames $nh are not 100 Hz and 15 Hz of one gesture"
fi

# --- determinism -------------------------------------------------------------
expect_exit 0 "generate 2 repetitions" -- "$A" dataset generate seed002 --out "$WORK/r" --subjects 2 --repetitions 2 -q
expect_exit 0 "generate again, 1 thread" -- "$A" dataset generate seed002 --out "$WORK/r1" --subjects 2 --repetitions 2 --threads 1 -q
[[ -s "$WORK/out" ]] && fail "generate -q printed to stdout" || ok
if diff -r "$WORK/r" "$WORK/r1" >/dev/null; then ok; else fail "same seed, different bytes"; fi
contains "$WORK/r/dataset.json" '"trial": 2' "repetition as trial"
expect_exit 0 "generate, another seed" -- "$A" dataset generate seed002 --out "$WORK/o" --subjects 1 --seed 2 -q
if diff -q "$WORK/r/A-s1-r1.hand.csv" "$WORK/o/A-s1-r1.hand.csv" >/dev/null; then
  fail "another seed gave the same recording"
else ok; fi

# --- bad options and existing folders ------------------------------------------
expect_exit 2 "--subjects 9" -- "$A" dataset generate seed002 --out "$WORK/b" --subjects 9
contains "$WORK/err" "--subjects" "--subjects named"
expect_exit 2 "--repetitions 0" -- "$A" dataset generate seed002 --out "$WORK/b" --repetitions 0
contains "$WORK/err" "--repetitions" "--repetitions named"
expect_exit 2 "--seed not a number" -- "$A" dataset generate seed002 --out "$WORK/b" --seed x
expect_exit 2 "no --out" -- "$A" dataset generate seed002
[[ -e "$WORK/b" || -e "$WORK/b.partial" ]] && fail "a refused run wrote something" || ok
expect_exit 2 "existing folder" -- "$A" dataset generate seed002 --out "$WORK/o" --subjects 2
contains "$WORK/err" "exists and is not an empty folder; pass --force" "existing folder message"
[[ -e "$WORK/o/A-s2-r1.hand.csv" ]] && fail "the refused run wrote into the old folder" || ok
expect_exit 0 "--force replaces it" -- "$A" dataset generate seed002 --out "$WORK/o" --subjects 2 --force -q
[[ -e "$WORK/o/A-s2-r1.hand.csv" ]] && ok || fail "--force did not write the new dataset"
mkdir -p "$WORK/empty"
expect_exit 0 "an empty folder is fine" -- "$A" dataset generate seed002 --out "$WORK/empty" --subjects 1 -q

finish
