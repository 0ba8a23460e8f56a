#!/usr/bin/env bash
# End-to-end tests of `apprentice primitives extract|calibrate` on the tiny
# hand-made dataset tests/data/primitives/good (glove with a time column +
# tracker at 10 Hz, three demonstrations): the new dataset it writes (label
# levels, demo_long events, configuration), that the input is never
# modified, determinism, exact label files worked out by hand, calibration,
# and exit codes / locations of errors.
#   primitives_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

P="$SRC/tests/data/primitives"
D="$WORK/good"
cp -r "$P/good" "$D"
snapshot() { (cd "$1" && find . -type f -exec sha256sum {} + | sort); }
before=$(snapshot "$D")

# --- help ----------------------------------------------------------------------
expect_exit 0 "primitives extract --help" -- "$A" primitives extract --help
contains "$WORK/out" "apprentice primitives extract recordings/ --out recordings-primitives/" "extract --help"
expect_exit 0 "primitives calibrate --help" -- "$A" primitives calibrate --help
contains "$WORK/out" "Examples:" "calibrate --help"
expect_exit 2 "primitives without command" -- "$A" primitives
contains "$WORK/err" "expected a command after 'primitives': extract, calibrate" "primitives without command"

# --- extract with the defaults (0.15 s steps) -------------------------------------
O="$WORK/prim"
expect_exit 0 "extract" -- "$A" primitives extract "$D" --out "$O"
contains "$WORK/out" "wrote $O: 3 demonstrations, 10 primitive levels + demo_long events" "extract summary"
contains "$WORK/out" "demonstration" "extract table"
for f in dataset.json primitives.json d1.glove.csv d1.tracker.csv d1.operation.labels.csv \
  d1.hand_xyz.labels.csv d1.hand_z.labels.csv d1.finger_bending.labels.csv d2.demo_short.labels.csv \
  cal.hand_rpy.labels.csv d1.demo_long.events.csv; do
  [[ -f "$O/$f" ]] && ok || fail "extract did not write $f"
done
[[ "$(snapshot "$D")" == "$before" ]] && ok || fail "extract modified its input"
expect_exit 0 "dataset check of the output" -- "$A" dataset check "$O"
contains "$WORK/out" "hand_orientation" "output levels"
# The written configuration is the one used (the defaults) and reads back.
contains "$O/primitives.json" '"format": "apprentice-primitive-config"' "primitives.json"
contains "$O/primitives.json" '"step_s": 0.15' "primitives.json"
# The output index declares every vocabulary in full (stable ids).
/usr/bin/python3 - "$O/dataset.json" <<'EOF' && ok || fail "output dataset.json vocabularies"
import json, sys
j = json.load(open(sys.argv[1]))
lv = j["levels"]
assert len(lv["hand_xyz"]) == 125 and lv["hand_xyz"][0] == "none" and lv["hand_xyz"][25] == "+x", lv["hand_xyz"][:3]
assert len(lv["finger_bending"]) == 21 and lv["finger_bending"][0] == "open5_half0_closed0"
assert lv["operation"] == ["grasp", "place"]
assert set(j["demonstrations"][0]["labels"]) >= {"operation", "hand_z", "demo_short"}
assert j["demonstrations"][0]["metadata"] == {"object": "bottle"}
EOF

# --- exact streams with one step per frame (hand-derived, see the fixture) ----------
O0="$WORK/prim0"
expect_exit 0 "extract step 0" -- "$A" primitives extract "$D" --thresholds "$P/step0.json" --out "$O0"
# d1: z falls 3 cm/frame at frames 5-9; the 2- and 3-step rules still span it
# at frames 10-11: a -z run of 7 steps (long). It rises at 25-29 (5 steps, long).
printf 'start,end,label\n0,5,none\n5,12,-z_long\n12,25,none\n25,30,+z_long\n' >"$WORK/want"
cmp -s "$WORK/want" "$O0/d1.hand_z.labels.csv" && ok || { fail "d1 hand_z"; diff "$WORK/want" "$O0/d1.hand_z.labels.csv"; }
# Flexion 10 (0-14), 22, 34, 46, 58, 70: open <= 30 < half <= 60 < closed.
printf 'start,end,label\n0,16,open5_half0_closed0\n16,19,open0_half5_closed0\n19,30,open0_half0_closed5\n' >"$WORK/want"
cmp -s "$WORK/want" "$O0/d1.finger_bending.labels.csv" && ok || { fail "d1 finger_bending"; diff "$WORK/want" "$O0/d1.finger_bending.labels.csv"; }
# 3-step mean flexion change > 10 deg from frame 15 to 21 (frame 22: 70 - 70).
printf 'start,end,label\n0,15,none\n15,22,closing\n22,30,none\n' >"$WORK/want"
cmp -s "$WORK/want" "$O0/d1.hand_gesture.labels.csv" && ok || { fail "d1 hand_gesture"; diff "$WORK/want" "$O0/d1.hand_gesture.labels.csv"; }
# Thumb and index: 1 N (contact) at 18-19 and 25-29, 6 N (strong) at 20-24.
printf 'start,end,label\n0,18,none5_contact0_strong0\n18,20,none3_contact2_strong0\n20,25,none3_contact0_strong2\n25,30,none3_contact2_strong0\n' >"$WORK/want"
cmp -s "$WORK/want" "$O0/d1.finger_pressure.labels.csv" && ok || { fail "d1 finger_pressure"; diff "$WORK/want" "$O0/d1.finger_pressure.labels.csv"; }
# Roll of 11 deg per frame at 20-24; hand z leaves the vertical (33 deg > 30) at 22.
printf 'start,end,label\n0,20,none\n20,25,+roll\n25,30,none\n' >"$WORK/want"
cmp -s "$WORK/want" "$O0/d1.hand_rotation.labels.csv" && ok || { fail "d1 hand_rotation"; diff "$WORK/want" "$O0/d1.hand_rotation.labels.csv"; }
printf 'start,end,label\n0,22,+yaw\n22,30,random\n' >"$WORK/want"
cmp -s "$WORK/want" "$O0/d1.hand_orientation.labels.csv" && ok || { fail "d1 hand_orientation"; diff "$WORK/want" "$O0/d1.hand_orientation.labels.csv"; }
# demo_long: every change in time order, ties in variable order.
contains "$O0/d1.demo_long.events.csv" "time,frame,label" "demo_long header"
contains "$O0/d1.demo_long.events.csv" "0.5,5,hand_xyz:-z" "demo_long event"
/usr/bin/python3 - "$O0/d1.demo_long.events.csv" <<'EOF' && ok || fail "demo_long events not ordered or wrong count"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
frames = [int(r["frame"]) for r in rows]
assert frames == sorted(frames), frames
# 7 merged variables start at frame 0; then hand_xyz 3, hand_z 3, rotation 2,
# orientation 1, bending 2, pressure 3, gesture 2 changes.
assert len(rows) == 7 + 3 + 3 + 2 + 1 + 2 + 3 + 2, len(rows)
assert rows[0]["label"] == "hand_xyz:none" and rows[6]["label"] == "hand_gesture:none"
EOF

# --- determinism -----------------------------------------------------------------
expect_exit 0 "extract again, 1 thread" -- "$A" --threads 1 primitives extract "$D" --out "$WORK/prim_t1"
[[ "$(snapshot "$O")" == "$(snapshot "$WORK/prim_t1")" ]] && ok || fail "extract is not deterministic"

# --- refusals: never write into or over the input ------------------------------------
expect_exit 2 "out = dataset" -- "$A" primitives extract "$D" --out "$D"
contains "$WORK/err" "expected a new folder elsewhere" "out = dataset"
expect_exit 2 "out = dataset/" -- "$A" primitives extract "$D" --out "$D/"
expect_exit 2 "out inside dataset" -- "$A" primitives extract "$D" --out "$D/sub"
[[ -e "$D/sub" ]] && fail "out inside dataset was created" || ok
expect_exit 2 "out exists non-empty" -- "$A" primitives extract "$D" --out "$O"
contains "$WORK/err" "exists and is not an empty folder" "out exists"
mkdir "$WORK/empty"
expect_exit 0 "out exists empty" -- "$A" primitives extract "$D" --out "$WORK/empty" -q
[[ -s "$WORK/out" ]] && fail "extract -q printed" || ok
[[ "$(snapshot "$D")" == "$before" ]] && ok || fail "a refused extract modified its input"
# A primitive output is not a valid input: its levels would be overwritten.
expect_exit 3 "extract of an extract" -- "$A" primitives extract "$O" --out "$WORK/again"
contains "$WORK/err" "dataset.json:/levels/hand_xyz: level hand_xyz is a primitive variable" "extract of an extract"

# --- errors in the configuration or the data ---------------------------------------
expect_exit 3 "syntax error in thresholds" -- "$A" primitives extract "$D" --thresholds "$P/bad_syntax.json" --out "$WORK/x1"
contains "$WORK/err" "bad_syntax.json:4:" "syntax error location"
expect_exit 3 "inconsistent thresholds" -- "$A" primitives extract "$D" --thresholds "$P/bad_value.json" --out "$WORK/x2"
contains "$WORK/err" "bad_value.json:/thresholds/bending/closed_min/2: expected a finite number > open_max (30), found 25" "bad value"
expect_exit 3 "missing thresholds file" -- "$A" primitives extract "$D" --thresholds "$WORK/none.json" --out "$WORK/x3"
contains "$WORK/err" "none.json" "missing thresholds"
expect_exit 2 "channel not in the data" -- "$A" primitives extract "$D" --thresholds "$P/bad_channels.json" --out "$WORK/x4"
contains "$WORK/err" 'no channel "height" (hand position)' "missing channel"
# A zero quaternion at frame 7: line 9, column 12 (time column + 10 channels before quat_w).
expect_exit 3 "zero quaternion" -- "$A" primitives extract "$P/bad_quat" --out "$WORK/x5"
contains "$WORK/err" "d2.glove.csv:9:12: quaternion (0, 0, 0, 0) has norm 0, expected a rotation" "zero quaternion"
[[ -e "$WORK/x5/dataset.json" ]] && fail "a failed extract wrote dataset.json" || ok
expect_exit 2 "extract without --out" -- "$A" primitives extract "$D"
expect_exit 3 "extract of a missing dataset" -- "$A" primitives extract "$WORK/nothing" --out "$WORK/x6"

# --- another channel naming: the shipped workbench example -------------------------
expect_exit 0 "extract workbench with a channel map" -- "$A" primitives extract "$SRC/examples/workbench" \
  --thresholds "$P/workbench.json" --out "$WORK/wb"
contains "$WORK/out" "wrote $WORK/wb: 6 demonstrations" "workbench summary"
contains "$WORK/wb/primitives.json" '"thumb_bend"' "workbench channel map kept"

# --- calibrate ---------------------------------------------------------------------
T="$WORK/cal.json"
expect_exit 0 "calibrate" -- "$A" primitives calibrate "$D" --demos cal -o "$T" --thresholds "$P/step0.json"
contains "$WORK/out" "wrote $T: calibrated from 1 recording" "calibrate summary"
contains "$WORK/out" "motion threshold" "calibrate summary"
/usr/bin/python3 - "$T" <<'EOF' && ok || fail "calibrated thresholds"
import json, sys
j = json.load(open(sys.argv[1]))
t = j["thresholds"]
# The cal fixture: rest flexion 8-10 deg +-0.5, range up to +60..75 deg (sin bump);
# rest x jitter of 1 mm every other frame; pressure noise 0.05 N.
for lo, hi in zip(t["bending"]["open_max"], t["bending"]["closed_min"]):
    assert 10 < lo < hi < 85, (lo, hi)
assert all(abs(c - 0.1) < 1e-12 for c in t["pressure"]["contact_min"]), t["pressure"]
# x jitter: |d1| = |d3| = 1 mm, |d2| = 0 -> phi_m = max(2 mm, 2 * 1 mm) = 2 mm.
assert abs(t["motion"]["threshold"] - 0.002) < 1e-12, t["motion"]
# flexion jitter +-0.5 deg: |mean 3-step change| = 1 deg -> max(2, 2 * 1) = 2.
assert abs(t["gesture"]["threshold"] - 2) < 1e-12, t["gesture"]
assert j["streams"]["step_s"] == 0, j["streams"]
EOF
expect_exit 0 "extract with calibrated thresholds" -- "$A" primitives extract "$D" --thresholds "$T" --out "$WORK/prim_cal" -q
expect_exit 2 "calibrate unknown demo" -- "$A" primitives calibrate "$D" --demos nope -o "$WORK/c2.json"
contains "$WORK/err" "--demos nope: no such demonstration, expected one of: d1, d2, cal" "unknown demo"
expect_exit 2 "calibrate on a hand that does not bend" -- "$A" primitives calibrate "$D" --demos d2 -o "$WORK/c3.json"
contains "$WORK/err" "every channel is dead (no finger bends and no pressure changes over 1 recording)" "no bending range"
expect_exit 2 "calibrate without -o" -- "$A" primitives calibrate "$D"
expect_exit 2 "calibrate bad margin" -- "$A" primitives calibrate "$D" --demos cal --margin 0.5 -o "$WORK/c4.json"
contains "$WORK/err" "calibration margin: expected a finite number >= 1, found 0.5" "bad margin"
expect_exit 3 "calibrate on bad data" -- "$A" primitives calibrate "$P/bad_quat" -o "$WORK/c5.json"
contains "$WORK/err" "d2.glove.csv:9:12" "calibrate bad data location"
[[ "$(snapshot "$D")" == "$before" ]] && ok || fail "calibrate modified its input"

# A dead sensor (the index fingertip stuck at 999) is reported, not calibrated.
DD="$WORK/dead"
cp -r "$P/good" "$DD"
/usr/bin/python3 - "$DD/cal.glove.csv" <<'EOF' && ok || fail "make a dead sensor"
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
k = rows[0].index("press_index")
for r in rows[1:]:
    r[k] = "999"
csv.writer(open(sys.argv[1], "w", newline=""), lineterminator="\n").writerows(rows)
EOF
expect_exit 0 "calibrate with a dead sensor" -- "$A" primitives calibrate "$DD" --demos cal -o "$WORK/dead.json" --thresholds "$P/step0.json"
contains "$WORK/err" "warning: the pressure channel of finger index (column press_index) is dead (always 999): its thresholds are kept (contact_min 0.5, strong_min 5)" "dead sensor warning"
contains "$WORK/out" "calibrated from 1 recording, 1 dead or quantised channel kept (see the warnings)" "dead sensor summary"
/usr/bin/python3 - "$WORK/dead.json" "$T" <<'EOF' && ok || fail "dead sensor thresholds"
import json, sys
dead, live = (json.load(open(f))["thresholds"] for f in sys.argv[1:])
assert dead["pressure"]["contact_min"][1] == 0.5 and dead["pressure"]["strong_min"][1] == 5, dead
for k in (0, 2, 3, 4):
    assert dead["pressure"]["contact_min"][k] == live["pressure"]["contact_min"][k], (k, dead)
assert dead["bending"] == live["bending"], dead
EOF

finish
