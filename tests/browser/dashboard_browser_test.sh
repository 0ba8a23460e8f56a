#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The dashboard as a person sees it: `apprentice serve` on port 0 over a small
# trained demonstrator information system (as tests/cli train one: 2 s), one
# demonstrator process streamed in real time by `apprentice stream`, the page
# opened in Debian's chromium by check_dashboard.mjs (playwright-core), which
# waits for the plots to hold 20 points, checks the DOM and writes
# OUT_DIR/dashboard.png; then a seed-004 predictor session (the golden
# primitive-tree file served beside the objects, tests/cli/xyz_dataset.py
# streamed at twice real time): its predicted-motion plot, and
# OUT_DIR/dashboard-predictor.png. Cost: 18 s (+ the predictor part)
# on a loaded 2-core machine.
#
# Usage: dashboard_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR
# Exit 0 = pass, 1 = fail, 77 = skipped: node, the npm packages
# (scripts/install-deps.sh runs `npm ci` in tests/browser) or chromium absent.
set -euo pipefail

cli=${1:?usage: dashboard_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR}
src=${2:?usage: dashboard_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR}
out=${3:?usage: dashboard_browser_test.sh APPRENTICE_CLI SOURCE_DIR OUT_DIR}
here=$src/tests/browser
chromium=${CHROMIUM:-/usr/bin/chromium}

source "$here/browser_lib.sh"
source "$src/tests/cli/serve_port.sh"
require_browser

work=$(mktemp -d)
server=""
streamer=""
cleanup() {
  [[ -n $streamer ]] && kill "$streamer" 2>/dev/null
  [[ -n $server ]] && kill "$server" 2>/dev/null
  wait 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -f "$out/dashboard.png" "$out/dashboard-predictor.png"
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

"$cli" -q pbd generate --out "$work/is" --subjects 2 --demos-per-operation 6 \
  --processes-per-object 1 --seed 1 --objects bottle_big >/dev/null || fail "pbd generate"
"$cli" -q pbd train "$work/is" >/dev/null || fail "pbd train"

cp "$src/tests/data/golden/primitive_tree_v1.json" "$work/is/tree.json"
"$cli" serve --models "$work/is" --port 0 >"$work/serve.out" 2>"$work/serve.err" &
server=$!
port=$(serve_port "$work/serve.out" "$work/serve.err")
[[ -n $port ]] || fail "serve printed no port: $(cat "$work/serve.err")"
python3 "$src/tests/cli/xyz_dataset.py" "$work/xyz" 1 2 || fail "xyz dataset"

# The page is opened first (check_dashboard.mjs writes READY_FILE), then the
# process is streamed in real time (about 14 s): long enough for 20 points of
# each plot and committed operations.
ops=$(python3 -c 'import json,sys; print(",".join(o["code"] for o in json.load(open(sys.argv[1]))["operations"]))' \
  "$work/is/bottle_big/object.json")
cd "$here"
READY_FILE="$work/ready" PREDICTOR_READY_FILE="$work/predictor-ready" \
  node check_dashboard.mjs "$port" "$out" bottle_big "$ops" 20 &
checker=$!
for _ in $(seq 600); do [[ -f $work/ready ]] && break; sleep 0.1; done
"$cli" stream "$work/is" --to "ws://127.0.0.1:$port" >"$work/stream.out" 2>&1 &
streamer=$!
status=0
wait "$streamer" || fail "apprentice stream failed: $(cat "$work/stream.out")"
streamer=""
for _ in $(seq 600); do [[ -f $work/predictor-ready ]] && break; sleep 0.1; done
"$cli" stream "$work/xyz" --to "ws://127.0.0.1:$port" --predictor tree --rate 2 \
  >"$work/predict.out" 2>&1 &
streamer=$!
wait "$checker" || status=$?
wait "$streamer" || fail "apprentice stream --predictor failed: $(cat "$work/predict.out")"
streamer=""
exit $status
