#!/usr/bin/env bash
# End-to-end tests of `apprentice dataset import jigsaws|ts|libras` on the
# hand-made fixtures of tests/data/import: the written folders pass `dataset
# check`, both JIGSAWS layouts give byte-identical folders, a one-task import
# equals its golden folder, --task all imports every task present into one
# two-level dataset that `eval` reads, malformed input exits 3 with
# file:line:column and leaves no output, DIR is not overwritten without --force.
#   import_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

I="$SRC/tests/data/import"

# --- help --------------------------------------------------------------------
expect_exit 0 "import --help" -- "$A" dataset import --help
contains "$WORK/out" "apprentice dataset import ts GunPoint_TRAIN.ts" "import --help"
expect_exit 0 "import jigsaws --help" -- "$A" dataset import jigsaws --help
contains "$WORK/out" "--include-unlabelled" "import jigsaws --help"
expect_exit 2 "import without a format" -- "$A" dataset import
contains "$WORK/err" "expected a command after 'import': jigsaws, ts, libras" "import alone"

# --- JIGSAWS -----------------------------------------------------------------
expect_exit 0 "import jigsaws (shared layout)" -- "$A" dataset import jigsaws "$I/jigsaws_a" --task knot_tying --out "$WORK/ja"
contains "$WORK/out" "wrote $WORK/ja: dataset jigsaws-knot_tying, 2 demonstrations (1 trials without a transcription skipped), 14 frames, 76 channels" "jigsaws summary"
expect_exit 0 "check the jigsaws import" -- "$A" dataset check "$WORK/ja"
contains "$WORK/out" "dataset jigsaws-knot_tying: 2 demonstrations, 2 subjects, 14 frames" "jigsaws check"
contains "$WORK/out" "level gesture:" "jigsaws gesture level"
contains "$WORK/ja/dataset.json" '"skill_level": "N"' "jigsaws meta"
contains "$WORK/ja/dataset.json" '"unit": "rad/s"' "jigsaws units"
[[ -e "$WORK/ja.partial" ]] && fail "ja.partial left behind" || ok
# A one-task import's bytes are those written before --task all existed.
if diff -r "$SRC/tests/data/golden/jigsaws_knot_tying" "$WORK/ja"; then ok; else fail "the one-task import differs from tests/data/golden/jigsaws_knot_tying"; fi
expect_exit 0 "import jigsaws (original layout)" -- "$A" dataset import jigsaws "$I/jigsaws_b" --task Knot_Tying --out "$WORK/jb" -q
[[ -s "$WORK/out" ]] && fail "import -q printed to stdout" || ok
if diff -r "$WORK/ja" "$WORK/jb" >/dev/null; then ok; else fail "the two JIGSAWS layouts gave different folders"; fi
expect_exit 0 "include unlabelled" -- "$A" dataset import jigsaws "$I/jigsaws_a" --task KNOTTYING --out "$WORK/ju" --include-unlabelled
contains "$WORK/out" "3 demonstrations, 19 frames" "include-unlabelled count"
expect_exit 0 "check include unlabelled" -- "$A" dataset check "$WORK/ju"
# Same output with one thread and with several.
expect_exit 0 "import jigsaws, 1 thread" -- "$A" dataset import jigsaws "$I/jigsaws_b" --task knot_tying --out "$WORK/j1" --threads 1 -q
if diff -r "$WORK/ja" "$WORK/j1" >/dev/null; then ok; else fail "--threads 1 changed the import"; fi

expect_exit 2 "unknown task" -- "$A" dataset import jigsaws "$I/jigsaws_a" --task knitting --out "$WORK/jx"
contains "$WORK/err" "expected knot_tying, needle_passing or suturing" "unknown task message"
expect_exit 3 "not a JIGSAWS folder" -- "$A" dataset import jigsaws "$I/ts" --task knot_tying --out "$WORK/jx"
contains "$WORK/err" "expected a JIGSAWS folder with kinematics/knot_tying/" "layout message"

# An existing non-empty DIR needs --force.
expect_exit 2 "refuse to overwrite" -- "$A" dataset import jigsaws "$I/jigsaws_a" --task knot_tying --out "$WORK/ja"
contains "$WORK/err" "exists and is not an empty folder; pass --force" "overwrite message"
expect_exit 0 "overwrite with --force" -- "$A" dataset import libras "$I/libras/movement_libras_tiny.data" --out "$WORK/ja" --force
contains "$WORK/ja/dataset.json" '"name": "libras"' "forced overwrite"
[[ -e "$WORK/ja/Knot_Tying_B001.kinematics.csv" ]] && fail "--force kept old files" || ok

# Malformed trees: exit 3, the location, and no output at all.
B="$WORK/bad"
cp -r "$I/jigsaws_a" "$B"
printf '1 3 G1\n3 5 G11\n' >"$B/transcriptions/knot_tying/Knot_Tying_C001.txt"
expect_exit 3 "overlapping segments" -- "$A" dataset import jigsaws "$B" --task knot_tying --out "$WORK/jbad"
contains "$WORK/err" "$B/transcriptions/knot_tying/Knot_Tying_C001.txt:2:1: expected a start after the previous segment's end 3" "overlap location"
[[ -e "$WORK/jbad" || -e "$WORK/jbad.partial" ]] && fail "a failed import left output" || ok
printf '1 3 G1\n4 7 G11\n' >"$B/transcriptions/knot_tying/Knot_Tying_C001.txt"
expect_exit 3 "segment past the end" -- "$A" dataset import jigsaws "$B" --task knot_tying --out "$WORK/jbad"
contains "$WORK/err" "Knot_Tying_C001.txt:2:3: expected an end frame ≤ 6" "past-the-end location"
printf '1 3 G1\n4 6 X11\n' >"$B/transcriptions/knot_tying/Knot_Tying_C001.txt"
expect_exit 3 "unknown label" -- "$A" dataset import jigsaws "$B" --task knot_tying --out "$WORK/jbad"
contains "$WORK/err" "Knot_Tying_C001.txt:2:5: expected a gesture label G<number>, found \"X11\"" "label location"
cp "$I/jigsaws_a/transcriptions/knot_tying/Knot_Tying_C001.txt" "$B/transcriptions/knot_tying/"
sed -i '3s/^[^,]*,/oops,/' "$B/kinematics/knot_tying/Knot_Tying_B001.csv"
expect_exit 3 "bad number" -- "$A" dataset import jigsaws "$B" --task knot_tying --out "$WORK/jbad"
contains "$WORK/err" "Knot_Tying_B001.csv:3:1:" "bad number location"
cp "$I/jigsaws_a/kinematics/knot_tying/Knot_Tying_B001.csv" "$B/kinematics/knot_tying/"
rm "$B/meta/meta_file_Knot_Tying.txt"
expect_exit 3 "missing meta" -- "$A" dataset import jigsaws "$B" --task knot_tying --out "$WORK/jbad"
contains "$WORK/err" "meta_file_Knot_Tying.txt" "missing meta message"
expect_exit 0 "--no-meta" -- "$A" dataset import jigsaws "$B" --task knot_tying --out "$WORK/jnometa" --no-meta
[[ -e "$WORK/jbad" || -e "$WORK/jbad.partial" ]] && fail "a failed import left output" || ok

# --- JIGSAWS, every task (--task all) ----------------------------------------
# jigsaws_all: Knot_Tying and Needle_Passing in the shared layout, Suturing in
# the original one (make_fixtures.py).
J="$I/jigsaws_all"
expect_exit 0 "import jigsaws --task all" -- "$A" dataset import jigsaws "$J" --task all --out "$WORK/jall"
contains "$WORK/out" "wrote $WORK/jall: dataset jigsaws-all, 7 demonstrations (1 trials without a transcription skipped), 180 frames, 76 channels" "--task all summary"
contains "$WORK/out" "tasks: Knot_Tying 2, Needle_Passing 3, Suturing 2" "--task all task counts"
contains "$WORK/err" "skipped 1 trials without a transcription: Knot_Tying_B002" "--task all skip warning"
expect_exit 0 "check the --task all import" -- "$A" dataset check "$WORK/jall"
contains "$WORK/out" "dataset jigsaws-all: 7 demonstrations, 4 subjects, 180 frames" "--task all check"
contains "$WORK/out" "level gesture:" "--task all gesture level"
contains "$WORK/out" "level task:" "--task all task level"
contains "$WORK/jall/Suturing_B001.task.labels.csv" "0,26,Suturing" "task label file"
contains "$WORK/jall/Needle_Passing_B001.kinematics.csv" "master_left_pos_x" "task-prefixed ids"
[[ -e "$WORK/jall.partial" ]] && fail "jall.partial left behind" || ok
expect_exit 0 "--task all, 1 thread" -- "$A" dataset import jigsaws "$J" --task ALL --out "$WORK/jall1" --threads 1 -q
if diff -r "$WORK/jall" "$WORK/jall1" >/dev/null; then ok; else fail "--threads 1 changed the --task all import"; fi
# One task of the same tree: one level, the old name.
expect_exit 0 "one task of the three" -- "$A" dataset import jigsaws "$J" --task needle_passing --out "$WORK/jnp"
contains "$WORK/out" "dataset jigsaws-needle_passing, 3 demonstrations, 74 frames" "one task of the three"
[[ -e "$WORK/jnp/Needle_Passing_B001.task.labels.csv" ]] && fail "a one-task import wrote a task level" || ok
# Options apply to every task.
expect_exit 0 "--task all --include-unlabelled" -- "$A" dataset import jigsaws "$J" --task all --out "$WORK/jallu" --include-unlabelled -q
expect_exit 0 "check --task all --include-unlabelled" -- "$A" dataset check "$WORK/jallu"
contains "$WORK/out" "8 demonstrations" "--task all --include-unlabelled count"
# Without the third task's folder: two tasks.
J2="$WORK/two"
cp -r "$J" "$J2"
rm -r "$J2/Suturing"
expect_exit 0 "--task all, two tasks" -- "$A" dataset import jigsaws "$J2" --task all --out "$WORK/jtwo"
contains "$WORK/out" "tasks: Knot_Tying 2, Needle_Passing 3" "two tasks"
if grep -q Suturing "$WORK/jtwo/dataset.json"; then fail "an absent task is in the dataset"; else ok; fi
# The svm-hmm evaluation runs on the two-level dataset, at either level.
EFAST=(--features all --scaling z-score --sigma 0 --subsample 1)
expect_exit 0 "eval --level gesture on --task all" -- "$A" --threads 1 eval "$WORK/jall" --level gesture --method svm-hmm --protocol louo "${EFAST[@]}" --json "$WORK/jall-eval.json"
contains "$WORK/out" "svm-hmm on jigsaws-all (louo, level gesture)" "eval on --task all"
contains "$WORK/out" "subject E" "eval folds over all tasks' subjects"
contains "$WORK/jall-eval.json" '"level": "gesture"' "eval JSON level"
expect_exit 0 "eval --level task on --task all" -- "$A" --threads 1 eval "$WORK/jall" --level task --method hmm-network --protocol louo "${EFAST[@]}"
contains "$WORK/out" "hmm-network on jigsaws-all (louo, level task)" "eval at the task level"
# A broken third task: exit 3 naming the file, nothing written.
J3="$WORK/broken"
cp -r "$J" "$J3"
printf '1 8 G1\n8 26 G4\n' >"$J3/Suturing/transcriptions/Suturing_B001.txt"
expect_exit 3 "--task all, a broken task" -- "$A" dataset import jigsaws "$J3" --task all --out "$WORK/jallbad"
contains "$WORK/err" "$J3/Suturing/transcriptions/Suturing_B001.txt:2:1: expected a start after the previous segment's end 8" "broken task location"
rm -r "$J3/Suturing/kinematics"
expect_exit 3 "--task all, a task without kinematics" -- "$A" dataset import jigsaws "$J3" --task all --out "$WORK/jallbad"
contains "$WORK/err" "$J3/Suturing: expected the Suturing kinematics in kinematics/suturing/ (the shared copy) or Suturing/kinematics/AllGestures/ (the original release), found neither" "task without kinematics"
# No task at all.
expect_exit 3 "--task all, no task present" -- "$A" dataset import jigsaws "$I/ts" --task all --out "$WORK/jallbad"
contains "$WORK/err" "$I/ts: expected at least one JIGSAWS task for --task all, found none (looked for kinematics/knot_tying/, Knot_Tying/kinematics/AllGestures/" "no task message"
[[ -e "$WORK/jallbad" || -e "$WORK/jallbad.partial" ]] && fail "a failed --task all import left output" || ok

# --- .ts ---------------------------------------------------------------------
expect_exit 0 "import ts" -- "$A" dataset import ts "$I/ts/Tiny_TRAIN.ts" "$I/ts/Tiny_TEST.ts" --rate 10 --out "$WORK/tiny"
contains "$WORK/out" "wrote $WORK/tiny: dataset Tiny, 5 demonstrations, 15 frames, 2 channels" "ts summary"
expect_exit 0 "check the ts import" -- "$A" dataset check "$WORK/tiny"
contains "$WORK/out" "stream series: 2 channels (dim_0, dim_1), 10 Hz" "ts check"
contains "$WORK/tiny/dataset.json" '"id": "Tiny_test_0002"' "ts ids"
contains "$WORK/tiny/dataset.json" '"class": "down"' "ts class metadata"
expect_exit 0 "import uneven ts with missing values" -- "$A" dataset import ts "$I/ts/uneven.ts" --out "$WORK/uneven"
expect_exit 0 "check uneven" -- "$A" dataset check "$WORK/uneven"
contains "$WORK/out" "1 missing values" "missing value kept"
T="$WORK/stamped.ts"
sed 's/@timeStamps false/@timeStamps true/' "$I/ts/Tiny_TEST.ts" >"$T"
expect_exit 3 "@timeStamps true" -- "$A" dataset import ts "$T" --out "$WORK/tbad"
contains "$WORK/err" "$T:2:13: expected @timeStamps false: time-stamped .ts files are not supported" "timestamps message"
T="$WORK/order.ts"
sed -e '3d' "$I/ts/Tiny_TEST.ts" >"$T"
awk 'NR==6{print "@missing false"} {print}' "$T" >"$T.tmp" && mv "$T.tmp" "$T"
expect_exit 3 "header out of order" -- "$A" dataset import ts "$T" --out "$WORK/tbad"
contains "$WORK/err" "$T:6:1: expected @missing before @equalLength" "order message"
T="$WORK/label.ts"
sed 's/:down$/:sideways/' "$I/ts/Tiny_TEST.ts" >"$T"
expect_exit 3 "undeclared class" -- "$A" dataset import ts "$T" --out "$WORK/tbad"
contains "$WORK/err" "$T:11:13: expected a class label declared by @classLabel (up, down), found \"sideways\"" "class message"
[[ -e "$WORK/tbad" || -e "$WORK/tbad.partial" ]] && fail "a failed ts import left output" || ok

# --- Libras ------------------------------------------------------------------
expect_exit 0 "import libras" -- "$A" dataset import libras "$I/libras/movement_libras_tiny.data" --out "$WORK/libras"
contains "$WORK/out" "dataset libras, 3 demonstrations, 135 frames, 2 channels" "libras summary"
expect_exit 0 "check libras" -- "$A" dataset check "$WORK/libras"
contains "$WORK/libras/dataset.json" '"class_name": "tremble"' "libras class name"
L="$WORK/bad.data"
sed '2s/,6\r$/,16\r/' "$I/libras/movement_libras_tiny.data" >"$L"
expect_exit 3 "libras class out of range" -- "$A" dataset import libras "$L" --out "$WORK/lbad"
contains "$WORK/err" "$L:2:" "libras location"
contains "$WORK/err" "expected the class as an integer 1–15, found \"16\"" "libras message"
[[ -e "$WORK/lbad" || -e "$WORK/lbad.partial" ]] && fail "a failed libras import left output" || ok

finish
