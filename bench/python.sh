#!/usr/bin/env bash
# The Python module against pomegranate and the C++ engine / CLI on the shared
# harness's HMM workloads (docs/benchmarks.md, "Python module"):
#   bench/python.sh WORKLOAD_ROOT [BUILD_DIR]
# Runs, at OMP_NUM_THREADS=1: bench/python_bench.py (the Python API, and the CLI's
# `hmm fit` on the same sequences), build/release/bench/hmm_bench (the engine
# from C++, loading excluded) and the harness's pomegranate runner, on W1 W2 W3;
# prints the JSON lines, then one table with the binding's overhead per call and
# per fit.
set -euo pipefail
root="${1:?usage: bench/python.sh WORKLOAD_ROOT [BUILD_DIR]}"
build="${2:-build/release}"
here=$(cd "$(dirname "$0")" && pwd)
shared="$here/../../shared/bench"
[[ -d "$shared" ]] || shared="$here/../shared/bench"
[[ -d "$shared" ]] || { echo "bench/python.sh: ../shared/bench not found" >&2; exit 1; }
[[ -f "$root/W3/meta.json" ]] || /usr/bin/python3 "$shared/gen_workloads.py" "$root" >&2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OMP_NUM_THREADS=1
for w in W1 W2 W3; do "$build/bench/hmm_bench" "$root/$w" "$w" 1 | tee -a "$tmp/all.jsonl"; done
PYTHONPATH="$build/python" /usr/bin/python3 "$here/python_bench.py" "$root" \
  "$build/apps/cli/apprentice" W1 W2 W3 | tee -a "$tmp/all.jsonl"
(cd "$shared" && /usr/bin/python3 peer_pomegranate.py "$root" W1 W2 W3) | grep '"threads": 1' \
  | tee -a "$tmp/all.jsonl"
/usr/bin/python3 - "$tmp/all.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().startswith("{")]
def get(peer, w, task):
    for r in rows:
        if r["peer"].startswith(peer) and r["workload"] == w and r["task"] == task:
            return r
    return None
print()
print(f"{'wl':3} {'task':8} {'python s':>9} {'C++ s':>9} {'overhead s':>11} {'pomegranate s':>14} {'dloglik rel':>12}")
for w in ("W1", "W2", "W3"):
    for task in ("forward", "viterbi", "train"):
        p, c, g = get("apprentice-python", w, task), get("apprentice", w, task), get("pomegranate", w, task)
        if p is None or c is None:
            continue
        d = abs(p["loglik"] - c["loglik"]) / abs(c["loglik"]) if c.get("loglik") else float("nan")
        print(f"{w:3} {task:8} {p['seconds']:9.4f} {c['seconds']:9.4f} {p['seconds'] - c['seconds']:11.4f} "
              f"{(g['seconds'] if g else float('nan')):14.3f} {d:12.1e}")
print()
print(f"{'wl':3} {'us per call':>11} {'Hmm.fit s':>10} {'hmm fit (CLI) s':>16} {'same file':>9}")
for w in ("W1", "W2", "W3"):
    call, fit, cli = get("apprentice-python", w, "call"), get("apprentice-python", w, "fit"), get("apprentice-python", w, "cli_fit")
    if call and fit and cli:
        print(f"{w:3} {call['microseconds']:11.2f} {fit['seconds']:10.3f} {cli['seconds']:16.3f} {str(fit['same_file']):>9}")
PY
