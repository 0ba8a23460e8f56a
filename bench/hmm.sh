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
# hmmlearn has no runner in ../shared/bench (it is not a Debian package): its
# figures of results_2026-12-24.jsonl are scaled to this run as that README
# says, hmmlearn_s x (numpy-ref_s now / numpy-ref_s of the same round there),
# with numpy-ref run here APPRENTICE_BENCH_REPEAT times (fastest kept; about
# 10 s each). The scaled hmmlearn lines take part in "fastest peer" and are
# printed as JSON too ("scaled_from" names the file). --no-hmmlearn skips it.
set -euo pipefail
root="${1:?usage: bench/hmm.sh WORKLOAD_ROOT [--with-peers] [--no-hmmlearn] [BUILD_DIR]}"
with_peers=0
with_hmmlearn=1
build=build/release
for a in "${@:2}"; do
  case "$a" in
    --with-peers) with_peers=1 ;;
    --no-hmmlearn) with_hmmlearn=0 ;;
    *) build="$a" ;;
  esac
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
hmmlearn_file="$shared/results_2026-12-24.jsonl"
: > "$tmp/numpy_now.jsonl"
if [[ $with_hmmlearn -eq 1 && -f "$hmmlearn_file" ]]; then
  if [[ $with_peers -eq 1 ]]; then
    grep '"numpy-ref"' "$peers" > "$tmp/numpy_now.jsonl" || true
  elif /usr/bin/python3 -c 'import numpy' 2>/dev/null; then
    for ((r = 0; r < ${APPRENTICE_BENCH_REPEAT:-1}; ++r)); do
      (cd "$shared" && OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
        /usr/bin/python3 peer_numpy.py "$root") >> "$tmp/numpy_now.jsonl"
    done
  else
    echo "bench/hmm.sh: no numpy for /usr/bin/python3: hmmlearn not scaled" >&2
  fi
fi
/usr/bin/python3 - "$tmp/ours.jsonl" "$peers" "$shared/limits_today.txt" \
  "$tmp/numpy_now.jsonl" "$hmmlearn_file" <<'PY'
import json, os, sys
ours = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
peers = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
numpy_now = {}
for l in open(sys.argv[4]):
    if l.strip():
        p = json.loads(l)
        k = (p["workload"], p["task"])
        numpy_now[k] = min(numpy_now.get(k, float("inf")), p["seconds"])
def scaled(path, only_hmmlearn):
    """The peer lines of a recorded file, each scaled to this run by numpy-ref
    (its own round's numpy-ref line there against the fastest numpy-ref now);
    the fastest round of each peer, workload and task is kept."""
    then = [json.loads(l) for l in open(path) if l.strip()]
    ref_then = {(p["workload"], p["task"], p.get("round")): p["seconds"]
                for p in then if p["peer"] == "numpy-ref"}
    best = {}
    for p in then:
        key = (p["workload"], p["task"], p.get("round"))
        if p["peer"] in ("numpy-ref", "apprentice") or not p.get("seconds"):
            continue
        if only_hmmlearn and not p["peer"].startswith("hmmlearn"):
            continue
        if key not in ref_then or key[:2] not in numpy_now:
            continue
        s = p["seconds"] * numpy_now[key[:2]] / ref_then[key]
        k = (p["peer"], p["workload"], p["task"], p.get("threads"))
        if k not in best or s < best[k]["seconds"]:
            best[k] = dict(p, peer=p["peer"] + "*", seconds=round(s, 6),
                           scaled_from=os.path.basename(path), numpy_ref_now=numpy_now[key[:2]])
    return list(best.values())
if numpy_now:
    # Peers recorded in a file ran on a machine of another speed (or this one
    # at another load): each is scaled, none taken as recorded. Peers measured
    # now (--with-peers) stand as they are, with hmmlearn's scaled beside them.
    recorded = sys.argv[2].endswith("results_today.jsonl")
    lines = scaled(sys.argv[2], False) if recorded else []
    if recorded:
        peers = [p for p in peers if p["peer"] == "numpy-ref"]
    if os.path.exists(sys.argv[5]):
        lines += scaled(sys.argv[5], not recorded)
    peers += lines
    for p in lines:
        print(json.dumps(p))
bounds = {}
for line in open(sys.argv[3]):
    f = line.split()
    if len(f) == 6 and not line.startswith("#") and f[0] != "workload":
        bounds[(f[0], f[1], 1)] = float(f[4]); bounds[(f[0], f[1], 2)] = float(f[5])
ref = {(p["workload"], p["task"]): p["loglik"] for p in peers if p["peer"] == "numpy-ref"}
print()
print(f"peers from {sys.argv[2]}" + (f" and {os.path.basename(sys.argv[5])}; * = scaled by numpy-ref run now" if numpy_now else ""))
print(f"{'wl':3} {'task':8} {'thr':>3} {'ours s':>9} {'fastest peer':>24} {'peer s':>8} {'ratio':>7} {'dloglik (rel)':>14} {'x bound':>8}")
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
    print(f"{w:3} {t:8} {th:>3} {o['seconds']:9.4f} {best['peer'] if best else '-':>24} "
          f"{best['seconds'] if best else float('nan'):8.3f} {best['seconds'] / o['seconds'] if best else float('nan'):6.1f}x "
          f"{d:>14} {o['seconds'] / b if b else float('nan'):7.1f}x")
PY
