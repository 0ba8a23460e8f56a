#!/usr/bin/env bash
# The seed 001 §4.3 preprocessing chain (median 7 ×2, Gaussian σ = 2, velocity
# from timestamps, min–max fitted on the data) on 1000 recordings × 1000 frames
# × 12 channels: apprentice (bench/signal_bench) against the same chain in
# scipy, in one run, with the ratio and the multiple of real time at 1 kHz.
#   bench/signal.sh [BUILD_DIR]
set -euo pipefail
build="${1:-build/release}"
sequences=1000
frames=1000
all=$("$build/bench/signal_bench" "$sequences" "$frames")
echo "$all"
ours=$(echo "$all" | grep '"seed001_chain"')
peer=$(/usr/bin/python3 - "$sequences" "$frames" <<'PY'
import json, sys, time
import numpy as np
from scipy import ndimage
S, T = int(sys.argv[1]), int(sys.argv[2])
rng = np.random.default_rng(42)
data = [np.cumsum(0.01 * rng.standard_normal((T, 12)), axis=0) + 0.05 * rng.standard_normal((T, 12)) for _ in range(S)]
t = 0.001 * np.arange(T)
best = float("inf")
m1, m2, g = (np.empty((T, 12)) for _ in range(3))  # output buffers, as ours
for _ in range(3):
    t0 = time.perf_counter()
    vel = []
    for x in data:
        ndimage.median_filter(x, size=(7, 1), mode="reflect", output=m1)
        ndimage.median_filter(m1, size=(7, 1), mode="reflect", output=m2)
        ndimage.gaussian_filter1d(m2, 2.0, axis=0, mode="reflect", truncate=4.0, output=g)
        vel.append(np.gradient(g, t, axis=0))
    lo = np.mean([v.min(0) for v in vel], axis=0)
    hi = np.mean([v.max(0) for v in vel], axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    for v in vel:
        v -= lo
        v /= span
    best = min(best, time.perf_counter() - t0)
import scipy
print(json.dumps({"peer": f"scipy-{scipy.__version__}", "task": "seed001_chain", "frames": S * T,
                  "seconds": best, "frames_per_second": S * T / best}))
PY
)
echo "$peer"
/usr/bin/python3 - "$ours" "$peer" "$all" <<'PY'
import json, sys
o, p = json.loads(sys.argv[1]), json.loads(sys.argv[2])
rest = [json.loads(l) for l in sys.argv[3].splitlines() if '"table1_' in l]
print()
print(f"{'chain':14} {'ours frames/s':>14} {p['peer'] + ' frames/s':>22} {'ratio':>7} {'x real time @1 kHz':>19}")
print(f"{'seed 001 §4.3':14} {o['frames_per_second']:14.0f} {p['frames_per_second']:22.0f} "
      f"{o['frames_per_second'] / p['frames_per_second']:6.1f}x {o['frames_per_second'] / 1000:18.0f}x")
print()
# Seed 003 §3.3 samples the glove every 0.15 s (6.7 Hz); no peer implements Table 1.
print(f"{'Table 1 discretisers':30} {'steps/s':>12} {'x real time @1 kHz':>19} {'x real time @6.7 Hz':>20}")
for r in rest:
    print(f"{r['task'].replace('table1_discretisers_', ''):30} {r['frames_per_second']:12.0f} "
          f"{r['frames_per_second'] / 1000:18.0f}x {r['frames_per_second'] * 0.15:19.0f}x")
PY
