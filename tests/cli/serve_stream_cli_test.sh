#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# `apprentice stream` against `apprentice serve` (issue 19): 8 streams at once,
# in real time (the demonstrator's processes last 13-18 s, so about 20 s), on
# a server bound to port 0 (parallel tests never collide). Asserts
# - no frame lost: every session's frames_sent equals the recording's frames
#   and the frames the server counted, and the top-level total adds up;
# - the same decisions as the live pipeline: each stream's committed
#   operations equal `pbd live --json` on the same recording, exactly (the
#   server runs the same LiveSegmenter per session);
# - the same decisions as the batch pipeline within the documented live lag
#   (docs/pbd.md section 5.2): live operations matched in order to `pbd
#   segment`'s (after the commit rule's rules 4-5) of the same code starting
#   within lag_s = 3 s, with the precision and recall of the library's own
#   test (tests/pbd/live_test.cc AgreesWithBatchWithinTheLag); where a stream
#   is identical to batch, its final process equals `pbd classify`'s;
# - the usage errors of `apprentice stream` and a refused connection (exit 1);
# - seed-001 recogniser sessions (`stream --recognizer`): the gestures received
#   equal `recognize run`'s labels at a lag longer than the recordings.
# (`pbd live --json` prints times to 6 decimals: starts are compared to 5.)
# Cost: 36 s on a loaded 2-core machine (streaming 18 s, the rest generation, training and the batch runs).
set -uo pipefail
A="$1"
SRC="$2"
source "$SRC/tests/cli/test_lib.sh"
source "$SRC/tests/cli/serve_port.sh"

R="$WORK/is"
"$A" -q pbd generate --out "$R" --subjects 2 --demos-per-operation 6 --processes-per-object 4 \
  --seed 1 --objects bottle_big,hammer_big >/dev/null && ok || fail "pbd generate"
"$A" -q pbd train "$R" >/dev/null && ok || fail "pbd train"

# --- usage errors (no server needed) ------------------------------------------------
expect_exit 2 "stream without --to" -- "$A" stream "$R"
expect_exit 2 "stream to an http URL" -- "$A" stream "$R" --to http://127.0.0.1:1
contains "$WORK/err" "ws://HOST:PORT" "a bad URL says what is expected"
expect_exit 2 "stream at a negative rate" -- "$A" stream "$R" --to ws://127.0.0.1:1 --rate -1
expect_exit 3 "stream from a folder that is no source" -- "$A" stream "$WORK" --to ws://127.0.0.1:1
contains "$WORK/err" "dataset.json" "a bad source names what is expected"
# A port nobody listens on: every session fails, exit 1, and says why.
expect_exit 1 "stream to a closed port" -- "$A" stream "$R" --to ws://127.0.0.1:1 --rate 0 --timeout 5
contains "$WORK/out" "cannot connect" "a refused connection is reported"

# --- the server ----------------------------------------------------------------------
mkdir -p "$WORK/plans"
"$A" serve --models "$R" --port 0 --plans "$WORK/plans" >"$WORK/serve.out" 2>"$WORK/serve.err" &
server=$!
port=$(serve_port "$WORK/serve.out" "$WORK/serve.err")
[[ -n $port ]] && ok || { fail "serve did not print its port"; cat "$WORK/serve.err"; finish; exit 1; }

# --- 8 streams in real time ------------------------------------------------------------
expect_exit 0 "stream 8 sessions" -- "$A" stream "$R" --to "ws://127.0.0.1:$port" --sessions 8 \
  --json "$WORK/stream.json"
contains "$WORK/out" "8 sessions" "stream prints its summary"
# A dataset folder (the information system's raw recordings without
# information-system.json: every demonstration is played, operation
# demonstrations too) and --repeat: the first demonstration twice in one
# session, as fast as possible; its times continue, so no frame is refused.
mkdir -p "$WORK/ds"
cp -r "$R"/. "$WORK/ds"/ && rm "$WORK/ds/information-system.json"
expect_exit 0 "stream a dataset folder, --repeat 2" -- "$A" stream "$WORK/ds" --to "ws://127.0.0.1:$port" \
  --sessions 1 --repeat 2 --rate 0 --json "$WORK/repeat.json"
python3 - "$WORK/repeat.json" "$WORK/ds/dataset.json" <<'EOF2' && ok || fail "stream --repeat 2 of a dataset"
import json, sys
r = json.load(open(sys.argv[1]))
first = json.load(open(sys.argv[2]))["demonstrations"][0]
frames = sum(1 for _ in open(sys.argv[2].rsplit("/", 1)[0] + "/" + first["streams"]["glove"]["file"])) - 1
s = r["sessions"][0]
assert s["recording"] == first["id"], (s["recording"], first["id"])
assert s["frames_sent"] == 2 * frames == s["server_frames"] == r["frames_sent"], (s, frames)
assert not s["errors"] and s["end_reason"] == "client", s
EOF2
kill -TERM "$server"
wait "$server" && ok || fail "serve did not exit 0 on SIGTERM: $(tail -3 "$WORK/serve.err")"

# The live and batch pipelines on every recording.
for p in "$R"/*/processes/*; do
  object=$(basename "$(dirname "$(dirname "$p")")")
  id=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["id"])' "$p/recording.json")
  frames "$p" > "$WORK/$id.csv"
  "$A" pbd live "$R" --object "$object" --json < "$WORK/$id.csv" > "$WORK/$id.live" 2>/dev/null ||
    fail "pbd live on $id"
  "$A" pbd segment "$R" --object "$object" "$p" --json "$WORK/$id.segment.json" >/dev/null ||
    fail "pbd segment on $id"
  "$A" pbd classify "$R" --object "$object" "$p" --plan "$WORK/$id.plan.json" >/dev/null ||
    fail "pbd classify on $id"
done

python3 - "$WORK" <<'EOF' && ok || fail "the streams' results differ from the live / batch pipelines"
import json, sys, os
work = sys.argv[1]
LAG = 3.0  # LiveOptions::lag_s (docs/pbd.md section 5.2)
out = json.load(open(os.path.join(work, "stream.json")))
sessions = out["sessions"]
assert len(sessions) == 8, len(sessions)
assert out["frames_sent"] == sum(s["frames_sent"] for s in sessions), "frames_sent is not the total"
problems = []
matched = live_ops = batch_ops = identical = 0
for s in sessions:
    rid = s["recording"]
    frames = sum(1 for _ in open(os.path.join(work, rid + ".csv"))) - 1
    if not (s["frames_sent"] == frames == s["server_frames"]):
        problems.append(f"{rid}: {frames} frames, sent {s['frames_sent']}, server {s['server_frames']}")
    if s["failure"] or s["errors"] or s["end_reason"] != "client":
        problems.append(f"{rid}: failure {s['failure']}, errors {s['errors'][:2]}, end {s['end_reason']}")
    got = [(o["operation"], o["location"], round(o["start_s"], 5)) for o in s["operations"]]
    live = [json.loads(l) for l in open(os.path.join(work, rid + ".live")) if l.startswith("{")]
    live = [(o["operation"], o["location"], round(o["start_s"], 5)) for o in live if "operation" in o]
    if got != live:
        problems.append(f"{rid}: served {got} but pbd live {live}")
    if [st["operation"] for st in s["plan"]] != [g[0] for g in got] or not s["plan_final"]:
        problems.append(f"{rid}: final plan {s['plan']} (final {s['plan_final']}) is not the committed operations")
    # Batch after the commit rule's rules 4-5: later than the last kept, no
    # same operation within lag/2 of a kept one.
    kept = []
    for o in json.load(open(os.path.join(work, rid + ".segment.json")))["operations"]:
        if kept and o["start_s"] <= kept[-1]["start_s"]:
            continue
        if any(k["operation"] == o["operation"] and abs(k["start_s"] - o["start_s"]) <= LAG / 2 for k in kept):
            continue
        kept.append(o)
    nxt = m = 0
    for code, _, start in got:
        for b in range(nxt, len(kept)):
            if kept[b]["operation"] == code and abs(kept[b]["start_s"] - start) <= LAG:
                m += 1
                nxt = b + 1
                break
    matched += m
    live_ops += len(got)
    batch_ops += len(kept)
    if m == len(got) == len(kept):
        identical += 1
        plan = json.load(open(os.path.join(work, rid + ".plan.json")))
        if plan.get("process") != s["process"]:
            problems.append(f"{rid}: identical to batch but process {s['process']} vs pbd classify {plan.get('process')}")
precision, recall = matched / max(1, live_ops), matched / max(1, batch_ops)
print(f"8 streams: {identical} identical to batch within the lag, precision {precision:.2f}, recall {recall:.2f}")
if precision < 0.75 or recall < 0.85:
    problems.append(f"live vs batch: precision {precision:.2f} (>= 0.75), recall {recall:.2f} (>= 0.85)")
for p in problems:
    print("  " + p)
sys.exit(1 if problems else 0)
EOF
# Every session's plan file was written (the server's --plans).
[[ $(ls "$WORK/plans" | wc -l) -ge 8 ]] && ok || fail "serve wrote $(ls "$WORK/plans" | wc -l) plan files, expected 8"

# --- seed-001 recogniser sessions (stream --recognizer) ------------------------------
# A recogniser fitted by `recognize fit` on the tiny gesture dataset (a Viterbi
# decoder: a session decodes by Viterbi whatever the file's rule, and a bare
# fit may choose posterior marginals), served with a lag longer than every
# recording: each session's gestures (one per frame, in frame order) are
# `recognize run`'s labels exactly (SvmHmmInputStream equals the batch Viterbi
# then; docs/serve.md section 8). 12 sessions, each recording twice
# at once. Then the refusals: an unknown recogniser (exit 1), --recognizer with
# --predictor or --object (exit 2).
source "$SRC/tests/cli/tiny_gesture_dataset.sh"
make_tiny_gesture_dataset "$WORK/gestures"
mkdir -p "$WORK/recognizers"
"$A" -q recognize fit "$WORK/gestures" -o "$WORK/recognizers/gest.json" \
  --train S2_1,S2_2,S3_1,S3_2 --features all --scaling z-score --sigma 1 --context 5 \
  --subsample 2 --decode viterbi && ok || fail "recognize fit"
"$A" -q recognize run "$WORK/gestures" --model "$WORK/recognizers/gest.json" --out "$WORK/labels" &&
  ok || fail "recognize run"
"$A" serve --models "$WORK/recognizers" --port 0 --recognizer-lag 100000 >"$WORK/serve3.out" \
  2>"$WORK/serve3.err" &
server=$!
port=$(serve_port "$WORK/serve3.out" "$WORK/serve3.err")
[[ -n $port ]] && ok || fail "serve of a recogniser did not print its port: $(cat "$WORK/serve3.err")"
expect_exit 0 "stream --recognizer" -- "$A" stream "$WORK/gestures" --to "ws://127.0.0.1:$port" \
  --recognizer gest --sessions 12 --rate 0 --json "$WORK/gestures.json"
contains "$WORK/out" "(recognizer gest): " "stream --recognizer prints a line per session"
contains "$WORK/out" "12 sessions" "stream --recognizer prints its summary"
python3 - "$WORK/gestures.json" "$WORK/labels" <<'EOF3' && ok || fail "stream --recognizer: the gestures differ from recognize run"
import csv, json, os, sys
r = json.load(open(sys.argv[1]))
assert len(r["sessions"]) == 12 and r["gestures"] == r["frames_sent"], (len(r["sessions"]), r["gestures"])
for s in r["sessions"]:
    rows = list(csv.DictReader(open(os.path.join(sys.argv[2], s["recording"] + ".labels.csv"))))
    batch = [row["label"] for row in rows for _ in range(int(row["start"]), int(row["end"]))]
    assert s["recognizer"] == "gest" and s["failure"] is None and not s["errors"], s["failure"]
    assert s["server_frames"] == s["frames_sent"] == len(batch), (s["recording"], s["frames_sent"])
    assert [g["frame"] for g in s["gestures"]] == list(range(len(batch))), s["recording"]
    assert [g["label"] for g in s["gestures"]] == batch, s["recording"]
    assert all(g["label"] == "G%d" % (g["id"] + 1) for g in s["gestures"]), s["recording"]
EOF3
expect_refused_model "$A" "$WORK/gestures" "ws://127.0.0.1:$port" recognizer
expect_exit 2 "stream --recognizer with --predictor" -- "$A" stream "$WORK/gestures" \
  --to "ws://127.0.0.1:$port" --recognizer gest --predictor tree
kill -TERM "$server"
wait "$server" && ok || fail "serve of a recogniser did not exit 0 on SIGTERM"

finish
