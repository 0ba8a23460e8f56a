#!/usr/bin/env bash
# End-to-end tests of `apprentice dataset import rosbag` on the reference bags
# that Debian's rosbag_storage wrote (tests/data/rosbag) and on the bags of the
# fuzz seed corpus (tests/io/rosbag_writer.h): every compression, --topics and
# --time; hostile bags exit 3 naming the file and leave no output folder.
#   dataset_import_rosbag.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

R="$SRC/tests/data/rosbag"
C="$SRC/tests/fuzz/corpus/rosbag"

expect_exit 0 "import rosbag --help" -- "$A" dataset import rosbag --help
contains "$WORK/out" "--topics" "import rosbag --help"

for c in none bz2 lz4; do
  expect_exit 0 "import reference $c" -- "$A" dataset import rosbag "$R/reference_$c.bag" --out "$WORK/r$c"
  contains "$WORK/out" "wrote $WORK/r$c: dataset rosbag, 1 demonstrations, 3 streams, 20 frames, 2 channels" "reference $c summary"
  expect_exit 0 "check reference $c" -- "$A" dataset check "$WORK/r$c"
  contains "$WORK/out" "stream tracker_pose: 7 channels (pos_x, pos_y, pos_z, quat_w, quat_x, quat_y, quat_z), timestamped" "reference $c pose stream"
  contains "$WORK/out" "stream ft: 6 channels (force_x, force_y, force_z, torque_x, torque_y, torque_z), timestamped" "reference $c wrench stream"
done
# The same bag in three compressions gives the same folder, byte for byte.
for c in bz2 lz4; do
  if diff <(cd "$WORK/rnone" && cat reference_none.*.csv) <(cd "$WORK/r$c" && cat reference_$c.*.csv) >/dev/null; then ok; else fail "reference $c differs from none"; fi
done
if [[ $(sed -n 2,3p "$WORK/rnone/reference_none.tracker_pose.csv" | tr '\n' ' ') == "0,0,0,0,0.9,0.1,0.2,0.3 0.02,2,4,6,0.9,0.1,0.2,0.3 " ]]; then ok; else fail "pose rows: $(sed -n 2,3p "$WORK/rnone/reference_none.tracker_pose.csv")"; fi
contains "$WORK/rnone/dataset.json" '"time_origin": "1700000000.500000000"' "time origin"

expect_exit 0 "import --topics --time receive" -- "$A" dataset import rosbag "$R/reference_lz4.bag" --topics /tracker/pose=tracker,/ft=wrench --time receive --out "$WORK/sel"
contains "$WORK/out" "2 streams, 10 frames, 7 channels" "selected topics summary"
contains "$WORK/sel/dataset.json" '"time_origin": "1700000000.503000000"' "receive time origin"
contains "$WORK/sel/dataset.json" '"topic_wrench": "/ft"' "topic metadata"
expect_exit 0 "import own bag" -- "$A" dataset import rosbag "$C/three_topics_bz2.bag" --out "$WORK/own" -q
expect_exit 0 "check own bag" -- "$A" dataset check "$WORK/own"
contains "$WORK/out" "stream glove: 2 channels (a, b), timestamped" "own bag joint names"

expect_exit 2 "bad --topics" -- "$A" dataset import rosbag "$R/reference_none.bag" --topics glove --out "$WORK/x"
contains "$WORK/err" "expected TOPIC[=STREAM] with a topic starting with '/'" "bad --topics message"
expect_exit 2 "bad --time" -- "$A" dataset import rosbag "$R/reference_none.bag" --time wall --out "$WORK/x"
expect_exit 3 "unknown topic" -- "$A" dataset import rosbag "$R/reference_none.bag" --topics /glove --out "$WORK/x"
contains "$WORK/err" "topic /glove: not in the bag, found topics: /glove/joints (sensor_msgs/JointState), /tracker/pose (geometry_msgs/PoseStamped), /ft (geometry_msgs/WrenchStamped)" "unknown topic message"
expect_exit 3 "wrong type" -- "$A" dataset import rosbag "$C/chatter.bag" --topics /chatter --out "$WORK/x"
contains "$WORK/err" "found type \"std_msgs/String\"" "wrong type message"

# Hostile bags: written here from the reference bag, and from the corpus.
head -c 4200 "$R/reference_bz2.bag" >"$WORK/truncated.bag"
printf '#ROSBAG V2.0\n\x00\xff\xff\xff' >"$WORK/huge.bag"
printf 'not a bag at all\n' >"$WORK/text.bag"
: >"$WORK/empty.bag"
for f in "$WORK/truncated.bag" "$WORK/huge.bag" "$WORK/text.bag" "$WORK/empty.bag" "$C/bomb_bz2.bag" "$C/bomb_lz4.bag" "$C/chatter.bag" "$C/wrong_md5.bag" "$C/out_of_order.bag"; do
  refused "$f" "$WORK/x" "hostile $(basename "$f")" -- "$A" dataset import rosbag "$f" --out "$WORK/x"
done
expect_exit 3 "bomb message" -- "$A" dataset import rosbag "$C/bomb_lz4.bag" --out "$WORK/x"
contains "$WORK/err" "the chunk inflates to more than 100 bytes, but declares size 100" "bomb message"
expect_exit 3 "huge message" -- "$A" dataset import rosbag "$WORK/huge.bag" --out "$WORK/x"
contains "$WORK/err" "byte 13: a record header of 4294967040 bytes, more than the limit of 67108864 bytes" "huge message"
expect_exit 3 "out of order message" -- "$A" dataset import rosbag "$C/out_of_order.bag" --out "$WORK/x"
contains "$WORK/err" "message 2 of topic /glove (sensor_msgs/JointState): expected a time after the previous message's 2.000000000, found 1.000000000" "out of order message"

finish
