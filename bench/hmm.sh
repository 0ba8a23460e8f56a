#!/usr/bin/env bash
# HMM engine against the shared peer harness (../shared/bench/) on the same
# workload files and initial models.
#   bench/hmm.sh WORKLOAD_ROOT [--with-peers] [BUILD_DIR]
# Runs build/release/bench/hmm_bench for 1 and 2 threads on W1 W2 W3 W5 and
# prints one table: our seconds, the fastest peer's (measured now with
# --with-peers, else the harness's recorded results_today.jsonl), the ratio,
# our log-likelihood minus numpy-ref's (the arbiter), and the ratio to the
# arithmetic bound of limits_today.txt. JSON lines of every measurement go to
# stdout first.
set -euo pipefail
root="${1:?usage: bench/hmm.sh WORKLOAD_ROOT [--with-peers] [BUILD_DIR]}"
with_peers=0
build=build/release
for a in "${@:2}"; do
  if [[ "$a" == "--with-peers" ]]; then with_peers=1; else build="$a"; fi
done
here=$(cd "$(dirname "$0")" && pwd)
shared="$here/../../shared/bench"
[[ -d "$shared" ]] || shared="$here/../shared/bench"
[[ -d "$shared" ]] || { echo "bench/hmm.sh: ../shared/bench not found" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ ! -f "$root/W5/meta.json" ]]; then
  /usr/bin/python3 "$shared/gen_workloads.py" "$root" >&2
fi
for threads in 1 2; do
  for w in W1 W2 W3 W5; do
    "$build/bench/hmm_bench" "$root/$w" "$w" "$threads" | tee -a "$tmp/ours.jsonl"
  done
done
if [[ $with_peers -eq 1 ]]; then
  bash "$shared/run_peers.sh" "$tmp/peers.jsonl" "$root" | tee /dev/stderr >/dev/null
  cat "$tmp/peers.jsonl"
  peers="$tmp/peers.jsonl"
else
  peers="$shared/results_today.jsonl"
fi
/usr/bin/python3 - "$tmp/ours.jsonl" "$peers" "$shared/limits_today.txt" <<'PY'
import json, sys
ours = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
peers = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
bounds = {}
for line in open(sys.argv[3]):
    f = line.split()
    if len(f) == 6 and not line.startswith("#") and f[0] != "workload":
        bounds[(f[0], f[1], 1)] = float(f[4]); bounds[(f[0], f[1], 2)] = float(f[5])
ref = {(p["workload"], p["task"]): p["loglik"] for p in peers if p["peer"] == "numpy-ref"}
print()
print(f"peers from {sys.argv[2]}")
print(f"{'wl':3} {'task':8} {'thr':>3} {'ours s':>9} {'fastest peer':>22} {'peer s':>8} {'ratio':>7} {'dloglik (rel)':>14} {'x bound':>8}")
for o in ours:
    if o.get("task") is None:
        print(f"{o['workload']:3} {'-':8} {o['threads']:>3} {'skipped: ' + o.get('note', '')}")
        continue
    w, t, th = o["workload"], o["task"], o["threads"]
    cands = [p for p in peers if p["workload"] == w and p["task"] == t and p["peer"] != "numpy-ref"
             and p.get("seconds") and p.get("threads") == 1]
    best = min(cands, key=lambda p: p["seconds"]) if cands else None
    r = ref.get((w, t))
    d = "" if r is None or o["loglik"] is None else f"{(o['loglik'] - r) / abs(r):.1e}"
    b = bounds.get((w, t, th))
    print(f"{w:3} {t:8} {th:>3} {o['seconds']:9.4f} {best['peer'] if best else '-':>22} "
          f"{best['seconds'] if best else float('nan'):8.3f} {best['seconds'] / o['seconds'] if best else float('nan'):6.1f}x "
          f"{d:>14} {o['seconds'] / b if b else float('nan'):7.1f}x")
PY
