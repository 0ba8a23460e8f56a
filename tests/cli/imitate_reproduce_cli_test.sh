#!/usr/bin/env bash
# End-to-end tests of `apprentice imitate reproduce|generate`: the output
# folder (index.json, keypoints and every modality's trajectory at its own
# times, the arm's joints and hand), --gesture, the cross-modal reproduction
# of a dataset lacking the unobserved stream, the GMR envelope, and bad input
# with its exit code and message; nothing is written when a run is refused.
# Usage: imitate_reproduce_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -u
A="$1"
SRC="$2"
source "$SRC/tests/cli/test_lib.sh"

# The generated two-modality dataset (3 + 3 channels); seed 002's arm below.
M="--modalities hand=hand_*,joints=joint_*"
GEN="$SRC/tests/cli/imitate_dataset.py"
D="$WORK/d"
python3 "$GEN" "$D"
expect_exit 0 "fit" -- "$A" imitate fit "$D" $M --states 1..6 --frames 60 -o "$WORK/m.json" -q

# --- reproduce ---------------------------------------------------------------------
expect_exit 0 "reproduce --from hand" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --from hand --out "$WORK/rep"
contains "$WORK/out" "observed modalities: hand; J_tot of the reproduced trajectories" "reproduce names the observed modalities"
contains "$WORK/out" "wrote $WORK/rep: 12 demonstrations reproduced" "reproduce says what it wrote"
[[ -e "$WORK/rep.partial" ]] && fail "a .partial folder was left" || ok
python3 - "$WORK/rep" "$D" <<'PY' && ok || fail "reproduce: the index, the keypoints and each modality at its stream's times"
import csv, json, os, sys
rep, data = sys.argv[1:]
j = json.load(open(os.path.join(rep, "index.json")))
assert j["format"] == "apprentice-imitation-reproduction" and j["version"] == 1 and j["observed"] == "hand", j
assert len(j["demonstrations"]) == 12 and j["gesture"] is None
for d in j["demonstrations"]:
    assert d["gesture"] == d["truth"] == d["recognised"] and not d["given"], d
    assert 0 <= d["j_tot"] <= 1 and "arm" not in d
    assert set(d["files"]) == {"keypoints", "hand", "joints"}
    def rows(name):
        with open(os.path.join(rep, d["files"][name])) as f:
            return list(csv.reader(f))
    hand, joints, keys = rows("hand"), rows("joints"), rows("keypoints")
    assert hand[0] == ["time", "hand_x", "hand_y", "hand_z"], hand[0]
    assert joints[0] == ["time", "joint_1", "joint_2", "joint_3"], joints[0]
    assert keys[0][:3] == ["time", "frame", "state"] and keys[0][3:] == hand[0][1:] + joints[0][1:]
    assert d["keypoints"] == len(keys) - 1 >= 2
    # As many frames as the demonstration's own streams (15 Hz and 100 Hz).
    idx = json.load(open(os.path.join(data, "dataset.json")))
    demo = next(x for x in idx["demonstrations"] if x["id"] == d["id"])
    for stream, got in (("hand", hand), ("joints", joints)):
        with open(os.path.join(data, demo["streams"][stream])) as f:
            assert len(f.read().strip().split("\n")) == len(got), (d["id"], stream)
    times = [float(r[0]) for r in joints[1:]]
    assert times == sorted(times) and abs(times[1] - times[0] - 0.01) < 1e-9
PY

# --gesture: every demonstration by one model; --json to stdout only.
expect_exit 0 "reproduce --gesture line --json -" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --from hand --gesture line --out "$WORK/rep-line" --json -
python3 - "$WORK/out" <<'PY' && ok || fail "reproduce --gesture: every demonstration by the line model"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["gesture"] == "line" and all(d["gesture"] == "line" and d["given"] for d in j["demonstrations"])
own = [d["j_tot"] for d in j["demonstrations"] if d["truth"] == "line"]
other = [d["j_tot"] for d in j["demonstrations"] if d["truth"] != "line"]
assert max(own) < min(other), (own, other)
PY

# Cross-modal from a dataset without the joints stream: the joints are
# reproduced on the hand's time span at the model's frames.
python3 "$GEN" "$WORK/handonly" --one-stream
expect_exit 0 "reproduce without the joints stream" -- "$A" imitate reproduce "$WORK/handonly" --model "$WORK/m.json" --from hand --out "$WORK/rep-hand"
python3 - "$WORK/rep-hand" <<'PY' && ok || fail "reproduce: the unobserved stream at the model's frames"
import csv, json, os, sys
rep = sys.argv[1]
j = json.load(open(os.path.join(rep, "index.json")))
d = j["demonstrations"][0]
with open(os.path.join(rep, d["files"]["joints"])) as f:
    rows = list(csv.reader(f))
assert len(rows) == 61, len(rows)
PY
expect_exit 3 "reproduce from the joints without the joints stream" -- "$A" imitate reproduce "$WORK/handonly" --model "$WORK/m.json" --from joints --out "$WORK/x1"
contains "$WORK/err" "no stream joints (modality joints)" "the observed stream missing"
[[ -e "$WORK/x1" || -e "$WORK/x1.partial" ]] && fail "a refused reproduce left a folder" || ok

# --- the arm, on the seed-002 scenario -----------------------------------------------
expect_exit 0 "seed002" -- "$A" dataset generate seed002 --out "$WORK/s2" --subjects 2 -q
expect_exit 0 "fit seed002" -- "$A" imitate fit "$WORK/s2" $M --states 1..5 --frames 50 -o "$WORK/s2.json" -q
expect_exit 0 "reproduce --arm" -- "$A" imitate reproduce "$WORK/s2" --model "$WORK/s2.json" --from hand --arm upper=0.3,forearm=0.27,elbow=0:140 --out "$WORK/arm"
contains "$WORK/out" "arm J_tot  w_x/w_theta" "reproduce --arm prints the arm's J_tot and weights"
python3 - "$WORK/arm" <<'PY' && ok || fail "reproduce --arm: joints within the limits, the weights and J_tot"
import csv, json, os, sys
rep = sys.argv[1]
j = json.load(open(os.path.join(rep, "index.json")))
assert j["arm"]["hand"] == "hand" and j["arm"]["joints"] == "joints" and j["arm"]["forearm_m"] == 0.27
for d in j["demonstrations"]:
    a = d["arm"]
    assert 0 <= a["j_tot"] <= 1 and 0 <= a["w_hand"] <= 1 and 0 <= a["w_joints"] <= 1, a
    with open(os.path.join(rep, d["files"]["arm"])) as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", "joint_flexion", "joint_abduction", "joint_rotation", "joint_elbow",
                       "hand_x", "hand_y", "hand_z"], rows[0]
    for r in rows[1:]:
        assert -1e-9 <= float(r[4]) <= 140 + 1e-9, r
PY
expect_exit 0 "reproduce --arm default,elbow=0:120 --gesture A" -- "$A" imitate reproduce "$WORK/s2" --model "$WORK/s2.json" --from hand --gesture A --arm default,elbow=0:120 --out "$WORK/arm2" --json "$WORK/arm2.json" -q
python3 - "$WORK/arm2.json" <<'PY' && ok || fail "--arm default,elbow=0:120: the default lengths"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["arm"]["upper_arm_m"] == 0.3 and j["arm"]["forearm_m"] == 0.27, j["arm"]
assert all(d["gesture"] == "A" for d in j["demonstrations"])
PY
expect_exit 2 "--arm with a bad entry" -- "$A" imitate reproduce "$WORK/s2" --model "$WORK/s2.json" --from hand --arm wrist=0:10 --out "$WORK/x2"
contains "$WORK/err" "--arm entry 'wrist=0:10': expected upper=M, forearm=M or JOINT=LO:HI" "--arm with a bad entry"
expect_exit 2 "--arm with a bad length" -- "$A" imitate reproduce "$WORK/s2" --model "$WORK/s2.json" --from hand --arm upper=-1 --out "$WORK/x2"
contains "$WORK/err" "--arm upper=-1:" "--arm with a bad length"
expect_exit 3 "--arm on a model without an arm" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --from hand --arm default --out "$WORK/x2"
contains "$WORK/err" "exactly one modality of 3 channels (the hand path) and one of 4" "--arm on a model without an arm"
[[ -e "$WORK/x2" ]] && fail "a refused --arm wrote a folder" || ok

# --- bad input ---------------------------------------------------------------------
expect_exit 2 "--gesture unknown" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --gesture star --out "$WORK/x3"
contains "$WORK/err" "--gesture star: the model has no such gesture (it has circle, line, wave)" "--gesture unknown"
expect_exit 2 "reproduce into an existing folder" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --from hand --out "$WORK/rep"
expect_exit 0 "reproduce --force" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --from joints --out "$WORK/rep" --force -q
grep -q '"observed": "joints"' "$WORK/rep/index.json" && ok || fail "--force replaced the folder"
expect_exit 2 "reproduce into the dataset" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --out "$D"
expect_exit 2 "--from an unknown modality" -- "$A" imitate reproduce "$D" --model "$WORK/m.json" --from foot --out "$WORK/x3"
expect_exit 2 "reproduce without --out" -- "$A" imitate reproduce "$D" --model "$WORK/m.json"
expect_exit 3 "reproduce with a model of another kind" -- "$A" imitate reproduce "$D" --model "$SRC/tests/data/golden/hmm_v1_gaussian_diag.json" --out "$WORK/x3"
[[ -e "$WORK/x3" ]] && fail "a refused reproduce wrote a folder" || ok

# --- generate ----------------------------------------------------------------------
expect_exit 0 "generate --gesture wave" -- "$A" imitate generate --model "$WORK/m.json" --gesture wave --out "$WORK/gen" --frames 40
contains "$WORK/out" "wrote $WORK/gen: 1 gesture(s), 40 frames per modality" "generate says what it wrote"
python3 - "$WORK/gen" <<'PY' && ok || fail "generate: mean and std per channel on the normalised time"
import csv, json, os, sys
gen = sys.argv[1]
j = json.load(open(os.path.join(gen, "index.json")))
assert j["format"] == "apprentice-imitation-generation" and j["frames"] == 40
g = j["gestures"][0]
assert g["name"] == "wave" and set(g["files"]) == {"hand", "joints"}
with open(os.path.join(gen, g["files"]["hand"])) as f:
    rows = list(csv.reader(f))
assert rows[0] == ["time", "hand_x", "hand_x_std", "hand_y", "hand_y_std", "hand_z", "hand_z_std"]
assert len(rows) == 41 and float(rows[1][0]) == 0 and float(rows[-1][0]) == 1
assert all(float(v) >= 0 for r in rows[1:] for v in r[2::2])
PY
expect_exit 0 "generate every gesture" -- "$A" imitate generate --model "$WORK/m.json" --out "$WORK/gen-all"
[[ -f "$WORK/gen-all/circle.hand.csv" && -f "$WORK/gen-all/line.joints.csv" ]] && ok || fail "generate every gesture"
expect_exit 2 "generate --gesture unknown" -- "$A" imitate generate --model "$WORK/m.json" --gesture star --out "$WORK/x4"
contains "$WORK/err" "--gesture star: the model has no such gesture" "generate --gesture unknown"
expect_exit 2 "generate --frames 1" -- "$A" imitate generate --model "$WORK/m.json" --out "$WORK/x4" --frames 1
expect_exit 2 "generate over the model" -- "$A" imitate generate --model "$WORK/m.json" --out "$WORK/m.json"
expect_exit 3 "generate with a missing model" -- "$A" imitate generate --model "$WORK/none.json" --out "$WORK/x4"
[[ -e "$WORK/x4" ]] && fail "a refused generate wrote a folder" || ok

finish
