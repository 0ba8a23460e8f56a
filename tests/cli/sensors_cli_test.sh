#!/usr/bin/env bash
# End-to-end tests of set-ups without a sensor group (issue 21 item 2): an
# information system from `pbd generate --sensors glove,orientation` (no
# tracker) and one of the tracker only, trained, evaluated, segmented,
# classified and run live; the files the set-up has and lacks, the warnings,
# the undefined location metrics, and the refusal of a set-up without any
# sensor.
#   sensors_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

GEN=(--subjects 2 --demos-per-operation 6 --processes-per-object 10 --seed 5 --objects bottle_big)
G="$WORK/glove"
T="$WORK/tracker"

# --- generate without the tracker ------------------------------------------------
expect_exit 0 "generate glove + orientation" -- "$A" pbd generate --out "$G" "${GEN[@]}" --sensors glove,orientation
contains "$WORK/err" "no position (tracker) sensor" "generate warns about the tracker"
contains "$WORK/err" "hand_xyz, hand_z, hand_rpy, demo_short" "the warning names the variables left out"
contains "$G/primitives.json" '"sensors"' "primitives.json records the set-up"
demo=$(ls -d "$G"/bottle_big/G/demonstrations/* | head -1)
proc=$(ls -d "$G"/bottle_big/processes/* | head -1)
for f in glove.csv finger_bending.csv hand_rotation.csv hand_orientation.csv demo_long.csv recording.json; do
  [[ -f "$demo/$f" ]] && ok || fail "glove set-up: $f missing"
done
for f in tracker.csv hand.csv hand_xyz.csv hand_z.csv hand_rpy.csv demo_short.csv; do
  [[ ! -e "$demo/$f" ]] && ok || fail "glove set-up: $f written although the tracker is absent"
done
if grep -q "pos_x" "$demo/glove.csv"; then fail "glove set-up: a position channel was written"; else ok; fi
if grep -q "hand_xyz:" "$demo/demo_long.csv"; then fail "glove set-up: demo_long merges hand_xyz"; else ok; fi
expect_exit 0 "dataset check on the glove set-up" -- "$A" dataset check "$G"
# The files the set-up keeps are byte for byte the full set-up's (same seed).
expect_exit 0 "generate the full set-up" -- "$A" -q pbd generate --out "$WORK/full" "${GEN[@]}"
if grep -q '"sensors"' "$WORK/full/primitives.json"; then fail "full set-up: primitives.json names sensors"; else ok; fi
full_demo="$WORK/full/bottle_big/G/demonstrations/$(basename "$demo")"
full_proc="$WORK/full/bottle_big/processes/$(basename "$proc")"
for pair in "$demo:$full_demo" "$proc:$full_proc"; do
  for f in "${pair%%:*}"/*; do
    name=$(basename "$f")
    [[ $name == glove.csv || $name == demo_long.csv ]] && continue
    if cmp -s "$f" "${pair#*:}/$name"; then ok; else fail "glove set-up: $name differs from the full set-up's"; fi
  done
done

# primitives extract on the tree's raw recordings: the set-up's levels only; without
# --sensors the missing tracker is an error that says how to declare the set-up.
expect_exit 0 "extract glove-only recordings" -- "$A" primitives extract "$G" --out "$WORK/prim" --sensors glove,orientation
contains "$WORK/err" "no position (tracker) sensor" "extract warns"
contains "$WORK/prim/primitives.json" '"orientation"' "extract records the set-up"
first=$(basename "$demo")
[[ -f "$WORK/prim/$first.hand_rotation.labels.csv" && ! -e "$WORK/prim/$first.hand_xyz.labels.csv" ]] && ok ||
  fail "extract: levels of the set-up only"
expect_exit 2 "extract glove-only recordings as a full set-up" -- "$A" primitives extract "$G" --out "$WORK/prim2"
contains "$WORK/err" 'no channel "pos_x" (hand position)' "the missing channel is named"
contains "$WORK/err" "streams.sensors or --sensors" "the error says how to declare the set-up"

# --- train, evaluate, segment, classify, live --------------------------------------
expect_exit 0 "train the glove set-up" -- "$A" pbd train "$G"
contains "$WORK/err" "no position (tracker) sensor" "train warns"
vars=$(python3 -c 'import json,sys; print(",".join(json.load(open(sys.argv[1]))["variables"]))' "$G/bottle_big/G/models/markov.json")
[[ "$vars" == "hand_rotation,hand_orientation,finger_bending,finger_pressure,demo_long" ]] && ok ||
  fail "glove set-up models: variables $vars"
# demo_long's models are over the set-up's vocabulary (MergedVariables without the
# tracker: 177 symbols, not the default list's 311), and a lone file checks.
vsize=$(python3 -c 'import json,sys; print(" ".join(str(m["vocabulary_size"]) for m in json.load(open(sys.argv[1]))["models"]["demo_long"]))' "$G/bottle_big/G/models/markov.json")
[[ "$vsize" == "177 177 177" ]] && ok || fail "glove set-up demo_long models: vocabulary sizes $vsize"
expect_exit 0 "model check a glove set-up model" -- "$A" model check "$G/bottle_big/G/models/markov.json"
expect_exit 0 "evaluate the glove set-up" -- "$A" pbd evaluate "$G" --protocol both --json "$WORK/g.json" --report "$WORK/g.html"
[[ -s "$WORK/g.html" ]] && ok || fail "evaluate: no report without locations"
contains "$WORK/out" "–" "undefined metrics print as a dash"
python3 - "$WORK/g.json" <<'EOF' && ok || fail "glove set-up metrics: loc_ metrics not null or op_ metrics missing"
import json, sys
for p in json.load(open(sys.argv[1]))["protocols"]:
    m = p["overall"]
    assert m["processes"] > 0, m
    for k in ("loc_perfect", "loc_100", "proc_perfect", "proc_perfect5"):
        assert m[k] is None, (p["protocol"], k, m[k])
    for k in ("op_perfect", "op_100", "proc_classification", "performance"):
        assert isinstance(m[k], float), (p["protocol"], k, m[k])
EOF
expect_exit 0 "segment a glove-only process" -- "$A" pbd segment "$G" --object bottle_big "$proc" --json "$WORK/seg.json"
if grep -q '"location": "L' "$WORK/seg.json"; then fail "segment: a location without a position sensor"; else ok; fi
expect_exit 0 "classify a glove-only process" -- "$A" pbd classify "$G" --object bottle_big "$proc" --plan "$WORK/plan.json"
# Live: the glove's columns, the position columns empty (ignored by the set-up).
awk -F, 'BEGIN { OFS = ","; n = split("time bend_thumb bend_index bend_middle bend_ring bend_little press_thumb press_index press_middle press_ring press_little pos_x pos_y pos_z quat_w quat_x quat_y quat_z", want, " ") }
  NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; line = ""
            for (k = 1; k <= n; k++) line = line (k > 1 ? "," : "") want[k]; print line; next }
  { line = sprintf("%.6f", (NR - 2) / 30)
    for (k = 2; k <= n; k++) line = line "," (want[k] in col ? $(col[want[k]]) : ""); print line }' \
  "$proc/glove.csv" > "$WORK/frames.csv"
expect_exit 0 "live on glove-only frames" -- bash -c "\"$A\" pbd live \"$G\" --object bottle_big --plan \"$WORK/live-plan.json\" < \"$WORK/frames.csv\""
contains "$WORK/out" "process:" "live prints the process"
contains "$WORK/live-plan.json" '"apprentice-action-plan"' "live writes an action plan"

# --- the tracker only ----------------------------------------------------------------
expect_exit 0 "generate the tracker only" -- "$A" pbd generate --out "$T" "${GEN[@]}" --sensors position
contains "$WORK/err" "no glove (bending, pressure) sensor" "tracker-only warns about the glove"
contains "$WORK/err" "no orientation (quaternion) sensor" "tracker-only warns about the orientation"
tdemo=$(ls -d "$T"/bottle_big/G/demonstrations/* | head -1)
for f in tracker.csv hand.csv hand_xyz.csv hand_z.csv demo_short.csv demo_long.csv; do
  [[ -f "$tdemo/$f" ]] && ok || fail "tracker set-up: $f missing"
done
for f in glove.csv finger_bending.csv hand_rotation.csv hand_rpy.csv hand_contact.csv; do
  [[ ! -e "$tdemo/$f" ]] && ok || fail "tracker set-up: $f written although the glove is absent"
done
# Calibration of the tracker only: the motion threshold from the data, the glove's and
# the rotation's kept as given.
expect_exit 0 "calibrate the tracker only" -- "$A" primitives calibrate "$T" --sensors position --rest-seconds 0.6 -o "$WORK/tcal.json"
python3 - "$WORK/tcal.json" <<'EOF2' && ok || fail "tracker calibration: glove thresholds changed or motion not calibrated"
import json, sys
c = json.load(open(sys.argv[1]))
t = c["thresholds"]
assert t["bending"]["open_max"] == [30] * 5 and t["pressure"]["contact_min"] == [0.5] * 5, t
assert t["gesture"]["threshold"] == 10 and t["motion"]["threshold"] != 0.01, t
assert c["streams"]["sensors"] == ["position"], c["streams"]
EOF2
expect_exit 0 "train the tracker only" -- "$A" -q pbd train "$T"
expect_exit 0 "evaluate the tracker only" -- "$A" -q pbd evaluate "$T" --protocol seed --json "$WORK/t.json"
python3 - "$WORK/t.json" <<'EOF' && ok || fail "tracker set-up: loc_perfect undefined"
import json, sys
m = json.load(open(sys.argv[1]))["protocols"][0]["overall"]
assert isinstance(m["loc_perfect"], float), m
EOF

# --- refusals ------------------------------------------------------------------------
# Models trained for other demo_long variables than primitives.json's: refused where
# they are read, naming the file, the sizes and what to do.
cp "$G/primitives.json" "$WORK/glove-primitives.json"
python3 - "$G/primitives.json" <<'EOF'
import json, sys
c = json.load(open(sys.argv[1]))
c["streams"]["demo_long_variables"] = ["hand_rotation", "hand_orientation", "finger_bending", "finger_pressure"]
json.dump(c, open(sys.argv[1], "w"))
EOF
expect_exit 3 "models over another demo_long vocabulary" -- "$A" pbd evaluate "$G" --protocol seed
contains "$WORK/err" "bottle_big/G/models/markov.json:/models/demo_long/0/vocabulary_size: expected 174" "the mismatch is located"
contains "$WORK/err" "found 177" "the mismatch names the models' size"
contains "$WORK/err" "retrain" "the mismatch says to retrain"
cp "$WORK/glove-primitives.json" "$G/primitives.json"
expect_exit 2 "an unknown sensor group" -- "$A" pbd generate --out "$WORK/x" "${GEN[@]}" --sensors glove,sonar
contains "$WORK/err" '"sonar"' "the unknown group is named"
printf '{"format": "apprentice-primitive-config", "version": 1, "streams": {"sensors": []}}\n' > "$WORK/none.json"
expect_exit 3 "a set-up without any sensor" -- "$A" pbd generate --out "$WORK/x" "${GEN[@]}" --thresholds "$WORK/none.json"
contains "$WORK/err" "none.json" "no sensor: the file is named"
contains "$WORK/err" "at least one sensor group" "no sensor: the message says what is expected"
[[ ! -e "$WORK/x" ]] && ok || fail "a refused set-up left $WORK/x"
# A primitives.json naming an absent sensor's files missing: the tree is checked
# against its own set-up (a full set-up's tree misses nothing).
rm "$demo/finger_bending.csv"
expect_exit 3 "a glove set-up missing a primitive file" -- "$A" pbd train "$G"
contains "$WORK/err" "finger_bending" "the missing file is named"

finish
