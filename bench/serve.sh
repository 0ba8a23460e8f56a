#!/usr/bin/env bash
# Load benchmark of `apprentice serve` (issue 19; docs/benchmarks.md, "Live
# server"): N concurrent WebSocket streams of glove + tracker frames at 100 Hz
# on loopback, played by `apprentice stream` from a demonstrator information
# system generated at 100 Hz (its processes last 13-18 s; each session repeats
# its recording until --seconds have passed). Reports, per run:
# - frames sent, frames the server counted and dropped: no frame may be lost;
# - per-frame latency p50 / p99 / max from the server's /metrics histogram
#   (bucket upper bounds: the quantile is the first bucket reaching it);
# - the server's RSS over time (sampled from /proc every second) and its CPU
#   time per stream;
# then the same with --knee-streams streams, to find where 100 Hz is no longer
# kept (sent frames falling behind real time, latency growing).
#
#   bench/serve.sh [BUILD_DIR] [--streams 32] [--seconds 600] [--knee-streams 256]
#                  [--knee-seconds 120] [--no-knee]
#
# The default is the full run (10 minutes at 32 streams, 2 minutes at 256).
# Informational only: nothing here is a test threshold, but the script exits 1
# when a frame was lost.
set -euo pipefail
build="build/release"
streams=32
seconds=600
knee_streams=256
knee_seconds=120
knee=1
while (($# > 0)); do
  case "$1" in
    --streams) streams=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --knee-streams) knee_streams=$2; shift 2 ;;
    --knee-seconds) knee_seconds=$2; shift 2 ;;
    --no-knee) knee=0; shift ;;
    -*) echo "serve.sh: unknown option $1" >&2; exit 2 ;;
    *) build=$1; shift ;;
  esac
done
cli="$build/apps/cli/apprentice"
source "$(dirname "$0")/../tests/cli/serve_port.sh"
[[ -x $cli ]] || { echo "serve.sh: $cli not found; build apprentice_cli first" >&2; exit 2; }
command -v curl >/dev/null || { echo "serve.sh: curl is needed for /metrics" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "serve.sh: GNU time is needed (scripts/install-deps.sh --bench)" >&2; exit 2; }

work=$(mktemp -d)
server=""
cleanup() {
  [[ -n $server ]] && kill "$server" 2>/dev/null
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# 100 Hz: the demonstrator's version-1 configuration with only rate_hz changed.
echo '{"format": "apprentice-demonstrator", "version": 1, "rate_hz": 100}' > "$work/config.json"
"$cli" -q pbd generate --out "$work/is" --config "$work/config.json" --subjects 2 \
  --demos-per-operation 6 --processes-per-object 4 --seed 1 --objects bottle_big,hammer_big
"$cli" -q pbd train "$work/is"
shortest=$(for p in "$work"/is/*/processes/*; do echo $(($(wc -l < "$p/glove.csv") - 1)); done |
           sort -n | head -1)

run() {  # run STREAMS SECONDS
  local n=$1 s=$2
  local repeat=$(((s * 100 + shortest - 1) / shortest))
  "$cli" serve --models "$work/is" --port 0 --max-sessions $((n + 8)) --queue 4096 \
    >"$work/serve.out" 2>"$work/serve.err" &
  server=$!
  local port
  port=$(serve_port "$work/serve.out" "$work/serve.err")
  [[ -n $port ]] || { cat "$work/serve.err" >&2; exit 1; }
  # RSS (kB) and CPU ticks of the server, once a second, while streaming.
  python3 - "$server" "$work/samples.txt" <<'EOF' &
import os, sys, time
pid, out = sys.argv[1], sys.argv[2]
with open(out, "w") as f:
    start = time.monotonic()
    while os.path.exists(f"/proc/{pid}"):
        try:
            rss = [l for l in open(f"/proc/{pid}/status") if l.startswith("VmRSS")][0].split()[1]
            stat = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
            f.write(f"{time.monotonic() - start:.1f} {rss} {int(stat[11]) + int(stat[12])}\n")
            f.flush()
        except (OSError, IndexError):
            break
        time.sleep(1)
EOF
  local sampler=$!
  local t0
  t0=$(date +%s.%N)
  # The client's own CPU time (user + system) from GNU time.
  /usr/bin/time -f "%U %S" -o "$work/client-time.txt" "$cli" -q stream "$work/is" --to "ws://127.0.0.1:$port" --sessions "$n" --rate 1 \
    --repeat "$repeat" --timeout 120 --json "$work/stream.json" >"$work/stream.out" 2>&1 ||
    { echo "stream failed:"; tail -5 "$work/stream.out"; }
  local client_cpu
  client_cpu=$(awk 'END { print $1 + $2 }' "$work/client-time.txt")
  local t1
  t1=$(date +%s.%N)
  curl -s "http://127.0.0.1:$port/metrics" > "$work/metrics.txt"
  kill -TERM "$server"
  wait "$server" || true
  server=""
  wait "$sampler" 2>/dev/null || true
  python3 - "$n" "$repeat" "$t0" "$t1" "$work" "$client_cpu" <<'EOF'
import json, re, sys, os
n, repeat, t0, t1, work = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
client_cpu = float(sys.argv[6])
wall = t1 - t0
r = json.load(open(os.path.join(work, "stream.json")))
sent = r["frames_sent"]
counted = sum(max(0, s["server_frames"]) for s in r["sessions"])
failed = [s for s in r["sessions"] if s["failure"] or s["server_frames"] != s["frames_sent"]]
metrics = open(os.path.join(work, "metrics.txt")).read()
def value(name):
    m = re.search(rf"^{name}(?:{{[^}}]*}})? ([0-9.eE+-]+)$", metrics, re.M)
    return float(m.group(1)) if m else float("nan")
dropped = value("apprentice_frames_dropped_total")
# The per-frame latency histogram: the first *_seconds_bucket family.
buckets = {}
family = None
for name, le, count in re.findall(r'^(\w+)_bucket\{[^}]*le="([^"]+)"[^}]*\} ([0-9.eE+]+)$', metrics, re.M):
    if family is None and "latency" in name:
        family = name
    if name == family:
        buckets[float("inf") if le == "+Inf" else float(le)] = buckets.get(float("inf") if le == "+Inf" else float(le), 0) + float(count)
def quantile(q):
    if not buckets:
        return float("nan")
    total = max(buckets.values())
    for le in sorted(buckets):
        if buckets[le] >= q * total:
            return le
# No maximum is exported: the bound of the bucket holding the slowest frame.
def max_bound():
    total = max(buckets.values()) if buckets else 0
    return min((le for le, c in buckets.items() if c >= total), default=float("nan"))
max_latency = max_bound()
mean_latency = value(family + "_sum") / max(1.0, value(family + "_count")) if family else float("nan")
lag = max(s.get("max_lag_s", 0) for s in r["sessions"])
samples = [l.split() for l in open(os.path.join(work, "samples.txt"))]
rss = [int(s[1]) / 1024 for s in samples]
ticks = int(samples[-1][2]) - int(samples[0][2]) if len(samples) > 1 else 0
span = float(samples[-1][0]) - float(samples[0][0]) if len(samples) > 1 else wall
hz = os.sysconf("SC_CLK_TCK")
cpu = ticks / hz
print(f"{n} streams at 100 Hz, {wall:.0f} s: {sent} frames sent, {counted} counted by the server, "
      f"{dropped:.0f} dropped, {len(failed)} sessions failed or short; the latest frame was sent "
      f"{lag * 1e3:.0f} ms after its due time")
print(f"  latency ({family}): mean {mean_latency * 1e3:.3f} ms, p50 <= {quantile(0.5) * 1e3:.2f} ms, "
      f"p99 <= {quantile(0.99) * 1e3:.2f} ms, max <= {max_latency * 1e3:.2f} ms; "
      f"largest output queue {value('apprentice_queue_depth_max'):.0f} messages")
third = max(1, len(rss) // 3)
print(f"  RSS MB: first {rss[0]:.0f}, after a third {rss[third - 1]:.0f}, max {max(rss):.0f}, last {rss[-1]:.0f} "
      f"({len(rss)} samples)")
print(f"  CPU: {cpu:.1f} s over {span:.0f} s = {100 * cpu / max(span, 1e-9):.0f} % of a core, "
      f"{1e3 * cpu / max(span, 1e-9) / n:.1f} ms per stream per second; the client "
      f"{client_cpu:.1f} s = {100 * client_cpu / wall:.0f} % of a core ({sent / wall:.0f} frames/s in all)")
json.dump({"streams": n, "seconds": wall, "frames_sent": sent, "frames_counted": counted,
           "frames_dropped": dropped, "failed_sessions": len(failed),
           "max_send_lag_s": lag, "latency_mean_s": mean_latency, "latency_p50_s": quantile(0.5), "latency_p99_s": quantile(0.99), "latency_max_s": max_latency,
           "rss_mb": rss, "cpu_s": cpu, "client_cpu_s": client_cpu}, open(os.path.join(work, f"result-{n}.json"), "w"))
sys.exit(1 if failed or sent != counted or dropped > 0 else 0)
EOF
}

status=0
run "$streams" "$seconds" || status=1
if ((knee)); then run "$knee_streams" "$knee_seconds" || status=1; fi
exit $status
