#!/usr/bin/env bash
# End-to-end tests of `apprentice assist live` (docs/cli.md, the protocol in
# docs/formats.md section 9.2): a model learned by `assist learn` from a small
# generated 12-D stream (three primitives repeated), then live runs from stdin
# and TCP, text and JSON, the partner's commands through a pipe answered line
# by line, --learn --save, and hostile input (a 2 GB line, NaN, wrong field
# counts, time going backwards, unknown nodes) refused with <stdin>:LINE:COLUMN
# and exit 3 in bounded memory.
#   assist_live.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

# Seed 004's 12-D input at 20 Hz: three primitives (push along x, turn about z
# pressing down, pull back along y), each 2 s, repeated; a little noise. With
# fewer channels, the first ones of these.
# gen.py OUT_CSV REPEATS SEED CHANNELS
cat > "$WORK/gen.py" <<'PY'
import random, sys
out, repeats, seed, channels = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
rng = random.Random(seed)
d = len(channels.split(","))
prims = [
    lambda s: [0.3 * s, 0.0, 0.1, 0, 0, 0, 8, 0, -2, 0, 0, 0],
    lambda s: [0.3, 0.0, 0.1, 0, 0, 1.5, 0, 0, -12, 0, 0, 0.8],
    lambda s: [0.3 * (1 - s), 0.2 * s, 0.1, 0, 0, 0, -6, 6, -2, 0, 0, 0],
]
with open(out, "w") as f:
    f.write("time," + channels + "\n")
    t = 0
    for _ in range(repeats):
        for p in prims:
            for k in range(40):
                v = [x + rng.gauss(0, 0.01 if i < 6 else 0.2) for i, x in enumerate(p(k / 40)[:d])]
                f.write("%.2f," % (t / 20) + ",".join("%.5f" % x for x in v) + "\n")
                t += 1
PY
if "$A" assist --help | grep -q "^  learn "; then
  # The model: `assist learn` on two generated 12-D demonstrations.
  CHANNELS=pos_x,pos_y,pos_z,ang_vel_x,ang_vel_y,ang_vel_z,force_x,force_y,force_z,torque_x,torque_y,torque_z
  mkdir -p "$WORK/data"
  python3 "$WORK/gen.py" "$WORK/data/demo1.csv" 4 1 "$CHANNELS"
  python3 "$WORK/gen.py" "$WORK/data/demo2.csv" 4 2 "$CHANNELS"
  expect_exit 0 "dataset init" -- "$A" -q dataset init "$WORK/data"
  expect_exit 0 "assist learn" -- "$A" -q assist learn "$WORK/data" --rate 20 -o "$WORK/tree.json"
else
  # Without `assist learn` in this build: the primitive-tree golden model (3 channels).
  cp "$SRC/tests/data/golden/primitive_tree_v1.json" "$WORK/tree.json"
  CHANNELS=$(python3 -c 'import json, sys; print(",".join(json.load(open(sys.argv[1]))["channels"]))' "$WORK/tree.json")
fi
python3 "$WORK/gen.py" "$WORK/frames.csv" 3 3 "$CHANNELS"
HEADER="time,$CHANNELS"
D=$(($(tr -cd , <<< "$CHANNELS" | wc -c) + 1))
FRAMES=$(($(wc -l < "$WORK/frames.csv") - 1))
T="$WORK/tree.json"
cp "$T" "$WORK/tree.orig.json"

# --- help and usage -----------------------------------------------------------------
expect_exit 0 "live --help" -- "$A" assist live --help
contains "$WORK/out" "Example" "live --help"
contains "$WORK/out" "answer N" "live --help names the commands"
expect_exit 2 "live without --model" -- "$A" assist live
expect_exit 2 "--save without --learn" -- bash -c "\"$A\" assist live --model \"$T\" --save \"$WORK/x.json\" < \"$WORK/frames.csv\""
expect_exit 2 "--port out of range" -- "$A" assist live --model "$T" --port 70000
expect_exit 2 "--anchor out of its names" -- "$A" assist live --model "$T" --anchor frame
[[ ! -e "$WORK/x.json" ]] && ok || fail "--save without --learn wrote a file"

# --- text and JSON lines ---------------------------------------------------------------
expect_exit 0 "live from stdin" -- bash -c "\"$A\" assist live --model \"$T\" < \"$WORK/frames.csv\""
[[ $(grep -c '^frame ' "$WORK/out") -eq $FRAMES ]] && ok || fail "one frame line per frame: $(grep -c '^frame ' "$WORK/out") for $FRAMES"
contains "$WORK/out" "end: $FRAMES frames" "live counts the frames, not the header"
# The model's primitives are recognised and predicted: some frame has a node and a prediction.
grep -q '^frame .* node=[0-9].* prediction=[-0-9]' "$WORK/out" && ok || fail "no frame with a node and a prediction"
cp "$WORK/out" "$WORK/text.out"
# Without the header the model's order is used; the same frames give the same lines.
tail -n +2 "$WORK/frames.csv" > "$WORK/noheader.csv"
expect_exit 0 "live without a header" -- bash -c "\"$A\" assist live --model \"$T\" < \"$WORK/noheader.csv\""
cmp -s "$WORK/out" "$WORK/text.out" && ok || fail "frames without the header differ"
# A header in another order reorders the columns: the same lines.
python3 - "$WORK/frames.csv" "$WORK/reordered.csv" <<'PY'
import sys
rows = [l.rstrip("\n").split(",") for l in open(sys.argv[1])]
order = [0] + list(range(len(rows[0]) - 1, 0, -1))
open(sys.argv[2], "w").write("".join(",".join(r[k] for k in order) + "\n" for r in rows))
PY
expect_exit 0 "live with a reordered header" -- bash -c "\"$A\" assist live --model \"$T\" < \"$WORK/reordered.csv\""
cmp -s "$WORK/out" "$WORK/text.out" && ok || fail "a reordered header gives other lines"
expect_exit 0 "live --json" -- bash -c "\"$A\" assist live --model \"$T\" --json < \"$WORK/frames.csv\""
python3 - "$WORK/out" "$FRAMES" "$D" <<'PY' && ok || fail "--json lines"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
frames = [l for l in lines if "frame" in l]
n, d = int(sys.argv[2]), int(sys.argv[3])
assert len(frames) == n, len(frames)
p = [l["prediction"] for l in frames if l["prediction"] is not None]
assert p and len(p[-1]["mean"]) == d and len(p[-1]["variance"]) == d
assert all(v >= 0 for v in p[-1]["variance"])
assert [l["line"] for l in frames] == list(range(2, n + 2))
PY

# --- the partner's commands, answered line by line through a pipe --------------------
coproc LIVE { "$A" assist live --model "$T" 2>"$WORK/co.err"; }
sed -n 2p "$WORK/frames.csv" >&"${LIVE[1]}"
read -r -t 20 reply <&"${LIVE[0]}" && [[ $reply == "frame 0 "* ]] && ok || fail "no frame line before the next input: '${reply:-}'"
echo "label 0 push along x" >&"${LIVE[1]}"
read -r -t 20 reply <&"${LIVE[0]}" && [[ $reply == 'ok label node=0 label="push along x"' ]] && ok || fail "label not acknowledged: '${reply:-}'"
echo "answer 1" >&"${LIVE[1]}"
read -r -t 20 reply <&"${LIVE[0]}" && [[ $reply == "ok answer next=1 "* ]] && ok || fail "answer not acknowledged: '${reply:-}'"
echo "flush" >&"${LIVE[1]}"
read -r -t 20 reply <&"${LIVE[0]}" && [[ $reply == "ok flush" ]] && ok || fail "flush not acknowledged: '${reply:-}'"
live_pid=$LIVE_PID
exec {LIVE[1]}>&-
wait "$live_pid" && ok || fail "live driven through a pipe: $(cat "$WORK/co.err")"
# Labels given in the stream show on the following frames.
{ sed -n 1p "$WORK/frames.csv"; echo "label 0 push"; echo "label 1 turn"; echo "label 2 pull"; tail -n +2 "$WORK/frames.csv"; } > "$WORK/labelled.csv"
expect_exit 0 "live with labels" -- bash -c "\"$A\" assist live --model \"$T\" < \"$WORK/labelled.csv\""
grep -q '^frame .* label="\(push\|turn\|pull\)"' "$WORK/out" && ok || fail "labels not shown on frames"

# --- --learn and --save ------------------------------------------------------------------
expect_exit 0 "live --learn --save" -- bash -c "\"$A\" assist live --model \"$T\" --learn --save \"$WORK/grown.json\" < \"$WORK/labelled.csv\""
contains "$WORK/grown.json" '"primitive-tree"' "saved model kind"
cmp -s "$T" "$WORK/tree.orig.json" && ok || fail "--learn changed the input model"
expect_exit 0 "live on the saved model" -- bash -c "\"$A\" assist live --model \"$WORK/grown.json\" < \"$WORK/frames.csv\""
grep -q '^frame .* label="\(push\|turn\|pull\)"' "$WORK/out" && ok || fail "the saved model lost its labels"

# --- over TCP on localhost -------------------------------------------------------------------
port=$((20000 + RANDOM % 20000))
("$A" assist live --model "$T" --port "$port" > "$WORK/tcp.out" 2> "$WORK/tcp.err") &
server=$!
for _ in $(seq 50); do grep -q listening "$WORK/tcp.err" 2>/dev/null && break; sleep 0.1; done
if bash -c "cat \"$WORK/frames.csv\" > /dev/tcp/127.0.0.1/$port" 2>/dev/null; then ok; else fail "live: cannot connect to port $port"; fi
wait "$server" && ok || fail "live over TCP exited non-zero: $(cat "$WORK/tcp.err")"
cmp -s "$WORK/tcp.out" "$WORK/text.out" && ok || fail "live over TCP differs from stdin"

# --- hostile input: exit 3, located ----------------------------------------------------------
bad() {  # bad DESCRIPTION LOCATION TEXT (the lines after the header and two good frames)
  { sed -n 1,3p "$WORK/frames.csv"; printf '%b' "$3"; } > "$WORK/bad.csv"
  expect_exit 3 "$1" -- bash -c "\"$A\" assist live --model \"$T\" < \"$WORK/bad.csv\""
  contains "$WORK/err" "$2" "$1 located"
}
zeros() { printf '0%.0s,' $(seq "$1") | sed 's/,$//'; }  # zeros N: N comma-separated zeros
bad "NaN" "<stdin>:4:5:" "0.2,nan,$(zeros $((D - 1)))\n"
contains "$WORK/err" "field 2 (${CHANNELS%%,*}) is \"nan\", expected a finite number" "NaN message"
bad "infinity" "<stdin>:4:" "0.2,$(zeros $((D - 1))),1e999\n"
bad "an empty field" "<stdin>:4:5:" "0.2,,$(zeros $((D - 1)))\n"
bad "wrong field count" "<stdin>:4:1: $D fields, expected $((D + 1))" "0.2,$(zeros $((D - 1)))\n"
bad "too many fields" "<stdin>:4:1: $((D + 2)) fields" "0.2,$(zeros $((D + 1)))\n"
bad "time going backwards" "<stdin>:4:1: the time is \"0.01\"" "0.01,$(zeros "$D")\n"
bad "a repeated time" "<stdin>:4:1: the time is \"0.05\"" "0.05,$(zeros "$D")\n"
bad "an unknown node" "<stdin>:4:7:" 'label 9999 x\n'
bad "an answer naming an unknown node" "<stdin>:4:8:" 'answer 9999\n'
bad "an unknown command" "<stdin>:4:1: \"stop\" is not a command" 'stop\n'
bad "a header after frames" "<stdin>:4:1: a header after the first frame" "$HEADER\n"
bad "a NUL byte" "<stdin>:4:6: NUL byte" '0.2,0\0000\n'
first=${CHANNELS%%,*}
rest=${CHANNELS#*,}
printf 'time,%s,nope,%s\n' "$first" "${rest#*,}" > "$WORK/bad.csv"
expect_exit 3 "a header naming an unknown channel" -- bash -c "\"$A\" assist live --model \"$T\" < \"$WORK/bad.csv\""
contains "$WORK/err" "<stdin>:1:$((${#first} + 7)): header field 3 is \"nope\", expected a channel" "unknown channel located"
head -1 "$WORK/frames.csv" > "$WORK/header-only.csv"
expect_exit 3 "a header only" -- bash -c "\"$A\" assist live --model \"$T\" < \"$WORK/header-only.csv\""
contains "$WORK/err" "no frames" "header only: no frames"
# A 2 GB line is refused once it passes the 4 MiB line limit: the producer is cut off
# (SIGPIPE), the run ends at once, and memory stays far below the line's size.
cat > "$WORK/huge.sh" <<EOF
{ head -1 "$WORK/frames.csv"; head -c 2147483648 /dev/zero | tr '\\0' 1; } | "$A" assist live --model "$T"
EOF
if [[ -x /usr/bin/time ]]; then
  expect_exit 3 "a 2 GB line" -- /usr/bin/time -f "%M" -o "$WORK/rss" bash "$WORK/huge.sh"
  rss=$(tail -1 "$WORK/rss")
  echo "a 2 GB line: peak RSS $rss KiB"
  [[ $rss -lt 262144 ]] && ok || fail "a 2 GB line used $rss KiB"
else
  expect_exit 3 "a 2 GB line" -- bash "$WORK/huge.sh"
fi
contains "$WORK/err" "<stdin>:2:4194305: line longer than 4194304 bytes" "2 GB line located"

finish
