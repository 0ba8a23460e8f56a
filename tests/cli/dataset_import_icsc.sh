#!/usr/bin/env bash
# End-to-end tests of `apprentice dataset import icsc` on tests/data/icsc
# (make_fixtures.py): the three layouts, --channels seed004, --kind and
# --rate; hostile MAT files exit 3 naming the file, print nothing from
# libmatio and leave no output folder; the real recordings when present.
#   dataset_import_icsc.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

I="$SRC/tests/data/icsc"

expect_exit 0 "import icsc --help" -- "$A" dataset import icsc --help
contains "$WORK/out" "--channels" "import icsc --help"

expect_exit 0 "import wiping" -- "$A" dataset import icsc "$I/wiping.mat" --out "$WORK/w"
contains "$WORK/out" "wrote $WORK/w: dataset icsc-wiping, 2 demonstrations, 10 frames, 26 channels" "wiping summary"
expect_exit 0 "check wiping" -- "$A" dataset check "$WORK/w"
contains "$WORK/out" "level phase:" "wiping phase level"
contains "$WORK/w/dataset.json" '"source": "wiping.mat"' "wiping metadata"
contains "$WORK/w/dataset.json" '"unit": "N m"' "wiping units"

expect_exit 0 "import wiping seed004" -- "$A" dataset import icsc "$I/wiping.mat" --channels seed004 --out "$WORK/w12"
contains "$WORK/out" "12 channels" "seed004 channel count"
if [[ $(head -1 "$WORK/w12/wiping_01.robot.csv") == *"pos_x,pos_y,pos_z,ang_vel_x,ang_vel_y,ang_vel_z,force_x,force_y,force_z,torque_x,torque_y,torque_z" ]]; then ok; else fail "seed004 header: $(head -1 "$WORK/w12/wiping_01.robot.csv")"; fi

expect_exit 0 "import grating --rate" -- "$A" dataset import icsc "$I/grating.mat" --rate 50 --out "$WORK/g"
expect_exit 0 "check grating" -- "$A" dataset check "$WORK/g"
contains "$WORK/out" "7 channels (pos_x, pos_y, pos_z, quat_x, quat_y, quat_z, quat_w), 50 Hz" "grating rate"
expect_exit 0 "import peeling" -- "$A" dataset import icsc "$I/peeling.mat" --kind peeling --out "$WORK/p" -q
expect_exit 0 "check peeling" -- "$A" dataset check "$WORK/p"
contains "$WORK/out" "passive_torque_z), 100 Hz" "peeling channels"

expect_exit 2 "seed004 on grating" -- "$A" dataset import icsc "$I/grating.mat" --channels seed004 --out "$WORK/x"
contains "$WORK/err" "needs wiping data" "seed004 on grating message"
expect_exit 2 "unknown kind" -- "$A" dataset import icsc "$I/grating.mat" --kind rolling --out "$WORK/x"
expect_exit 3 "wrong kind" -- "$A" dataset import icsc "$I/grating.mat" --kind wiping --out "$WORK/x"
contains "$WORK/err" "expected a variable proc_data (wiping data), found Data, True_states" "wrong kind message"

for f in not_mat v73 missing wrong_class wrong_shape label_length nan inf bad_label bomb nested_bomb short_data char_bytes sparse many_cells absurd_dims truncated corrupt_start corrupt; do
  expect_exit 3 "hostile $f" -- "$A" dataset import icsc "$I/$f.mat" --out "$WORK/x"
  contains "$WORK/err" "error: $I/$f.mat: " "hostile $f names the file"
  if [[ $(wc -l <"$WORK/err") -eq 1 ]]; then ok; else fail "hostile $f: more than the one error line on stderr"; sed 's/^/  | /' "$WORK/err"; fi
  [[ -e "$WORK/x" || -e "$WORK/x.partial" ]] && fail "hostile $f left output" || ok
done
expect_exit 3 "nan located" -- "$A" dataset import icsc "$I/nan.mat" --out "$WORK/x"
contains "$WORK/err" "variable Data{1}: expected finite numbers, found nan at row 3, column 2" "nan message"
expect_exit 3 "bomb refused" -- "$A" dataset import icsc "$I/bomb.mat" --out "$WORK/x"
contains "$WORK/err" "expected at most 16777216 elements, found dimensions 20000x20000" "bomb message"

# The real recordings (never copied into the tree), when present.
R="$SRC/../shared/data/icsc_hmm"
if [[ -f "$R/circular_wiping_dataset.mat" ]]; then
  expect_exit 0 "import real wiping" -- "$A" dataset import icsc "$R/circular_wiping_dataset.mat" --channels seed004 --out "$WORK/rw"
  contains "$WORK/out" "dataset icsc-wiping, 4 demonstrations, 4911 frames, 12 channels" "real wiping summary"
  expect_exit 0 "import real peeling" -- "$A" dataset import icsc "$R/proc-data-noObj.mat" --out "$WORK/rp"
  contains "$WORK/out" "dataset icsc-peeling, 2 demonstrations, 21153 frames, 26 channels" "real peeling summary"
else
  echo "skipping the real recordings: $R is absent"
fi

finish
