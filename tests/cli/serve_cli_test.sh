#!/usr/bin/env bash
# End-to-end test of `apprentice serve` (docs/serve.md): start on port 0, read
# the bound ports from its first line, GET /health and /metrics with curl, one
# TCP session kept open, SIGTERM -> exit 0 with that session's plan written;
# usage errors. About 3 s.
#   serve_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

R="$WORK/is"
expect_exit 0 "serve --help" -- "$A" serve --help
contains "$WORK/out" "--tcp-port" "serve --help"
contains "$WORK/out" "Example" "serve --help"
expect_exit 2 "serve without --models" -- "$A" serve
expect_exit 2 "serve --queue 1" -- "$A" serve --models "$WORK" --queue 1
expect_exit 0 "generate" -- "$A" -q pbd generate --out "$R" --subjects 2 --demos-per-operation 4 \
  --processes-per-object 2 --seed 3 --objects bottle_big
expect_exit 0 "train" -- "$A" -q pbd train "$R" --sweeps 1

"$A" serve --models "$R" --port 0 --tcp-port 0 --plans "$WORK/plans" > "$WORK/serve.out" 2> "$WORK/serve.err" &
server=$!
for _ in $(seq 100); do grep -q listening "$WORK/serve.out" 2>/dev/null && break; sleep 0.05; done
contains "$WORK/serve.out" "listening http=127.0.0.1:" "serve prints the bound ports"
http=$(sed -n 's/.*http=[^:]*:\([0-9]*\).*/\1/p' "$WORK/serve.out")
tcp=$(sed -n 's/.*tcp=[^:]*:\([0-9]*\).*/\1/p' "$WORK/serve.out")
if command -v curl > /dev/null; then
  curl -s "http://127.0.0.1:$http/health" > "$WORK/health" && ok || fail "curl /health"
  contains "$WORK/health" '"status":"ok"' "/health"
  curl -s "http://127.0.0.1:$http/metrics" > "$WORK/metrics" && ok || fail "curl /metrics"
  contains "$WORK/metrics" "apprentice_frames_in_total" "/metrics"
  contains "$WORK/metrics" "apprentice_frame_latency_seconds_bucket" "/metrics"
else
  echo "skipped: curl is not installed"
fi
# A TCP session: half of a process recording, then the connection stays open
# until the server ends it.
proc=$(ls -d "$R"/bottle_big/processes/* | head -1)
frames "$proc" > "$WORK/frames.csv"
exec 3<>"/dev/tcp/127.0.0.1/$tcp"
{ echo "# object=bottle_big"; head -150 "$WORK/frames.csv"; } >&3
for _ in $(seq 100); do
  curl -s "http://127.0.0.1:$http/sessions" 2>/dev/null | grep -q '"frames":149' && break
  sleep 0.05
done
kill -TERM "$server"
wait "$server"
rc=$?
[[ $rc -eq 0 ]] && ok || fail "SIGTERM: exit $rc, expected 0 ($(cat "$WORK/serve.err"))"
cat <&3 > "$WORK/tcp.out"
exec 3<&-
contains "$WORK/tcp.out" '"reason":"shutdown"' "the session is told of the shutdown"
contains "$WORK/tcp.out" '"frames":149' "every frame decoded"
plan=$(ls "$WORK/plans"/*.plan.json 2>/dev/null | head -1)
[[ -n "$plan" ]] && ok || fail "SIGTERM: no plan file in $WORK/plans"
[[ -n "$plan" ]] && contains "$plan" '"apprentice-action-plan"' "the plan file"

# A DIR holding only model files -- a primitive-tree file and a seed-001
# recogniser -- is served (its predictor and recogniser sessions); one holding
# nothing servable is refused with exit 3.
mkdir -p "$WORK/empty" "$WORK/trees"
echo '{"format": "something-else"}' > "$WORK/empty/notes.json"
expect_exit 3 "serve a DIR with nothing to serve" -- "$A" serve --models "$WORK/empty" --port 0
contains "$WORK/err" "expected something to serve" "the refusal names what DIR lacks"
expect_exit 3 "serve a missing DIR" -- "$A" serve --models "$WORK/none" --port 0
cp "$SRC/tests/data/golden/primitive_tree_v1.json" "$WORK/trees/tree.json"
source "$SRC/tests/cli/tiny_gesture_dataset.sh"
make_tiny_gesture_dataset "$WORK/gestures"
expect_exit 0 "recognize fit" -- "$A" --quiet recognize fit "$WORK/gestures" -o "$WORK/trees/gest.json" \
  --train S2_1,S2_2,S3_1,S3_2 --features all --scaling z-score --sigma 1 --subsample 2
python3 "$SRC/tests/cli/xyz_dataset.py" "$WORK/xyz" 2 || fail "xyz dataset"
"$A" serve --models "$WORK/trees" --port 0 > "$WORK/serve2.out" 2> "$WORK/serve2.err" &
server=$!
source "$SRC/tests/cli/serve_port.sh"
http=$(serve_port "$WORK/serve2.out" "$WORK/serve2.err")
[[ -n $http ]] && ok || fail "serve a DIR of primitive-tree files: $(cat "$WORK/serve2.err")"
if command -v curl > /dev/null; then
  curl -s "http://127.0.0.1:$http/health" > "$WORK/health2" && ok || fail "curl /health"
  contains "$WORK/health2" '"predictors":["tree"]' "/health lists the predictor"
  contains "$WORK/health2" '"recognizers":["gest"]' "/health lists the recognizer"
fi
expect_exit 0 "stream --predictor" -- "$A" stream "$WORK/xyz" --to "ws://127.0.0.1:$http" \
  --predictor tree --rate 0 --json "$WORK/predict.json"
contains "$WORK/out" "predictions" "stream --predictor prints the predictions"
python3 - "$WORK/predict.json" <<'PY' && ok || fail "stream --predictor: every frame answered by a prediction"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["frames_sent"] == 2 * 216 and r["predictions"] == r["frames_sent"], r
for s in r["sessions"]:
    assert s["predictor"] == "tree" and s["server_frames"] == s["frames_sent"] == s["predictions"], s
    assert 0 < s["predicted"] <= s["predictions"] and not s["errors"] and s["failure"] is None, s
PY
expect_refused_model "$A" "$WORK/xyz" "ws://127.0.0.1:$http" predictor
kill -TERM "$server"
wait "$server"
finish
