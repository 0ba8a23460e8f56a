#!/usr/bin/env bash
# Distributed `hmm fit` scaling (docs/benchmarks.md, "Distributed training"):
# W2 of the shared harness (../shared/bench, 50 x 2000 frames, N = 30, D = 24)
# and a generated workload 10x larger (500 sequences of the same model), as
# one CSV file per sequence (9 significant digits); 1, 2 and 4 processes of 1 thread each, 10
# Baum-Welch updates from the k-means++ start (--tolerance -1). Prints per run
# the wall time, the E-step exchange time per iteration and the merge time
# per iteration (the `mpi:` line rank 0 prints with APPRENTICE_MPI_TIMES=1)
# and checks that every model equals the one-process model byte for byte
# (provenance aside).
#   bench/mpi.sh WORK_DIR [BUILD_DIR]
set -euo pipefail
work="${1:?usage: bench/mpi.sh WORK_DIR [BUILD_DIR]}"
build="${2:-build/release}"
here=$(cd "$(dirname "$0")" && pwd)
shared="$here/../../shared/bench"
[[ -d "$shared" ]] || shared="$here/../shared/bench"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMP_NUM_THREADS=1
mkdir -p "$work"
# The CSV folders: W2 itself and W2x10 (the same generator, 10x the sequences).
/usr/bin/python3 - "$shared" "$work" <<'PY'
import os, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import gen_workloads as g
work = sys.argv[2]
for name, n_seq in (("W2", 50), ("W2x10", 500)):
    out = os.path.join(work, name)
    if os.path.exists(os.path.join(out, "done")):
        continue
    os.makedirs(out, exist_ok=True)
    seed, N, D, T = 102, 30, 24, 2000   # gen_workloads.gauss_w2's model and seed
    rng = np.random.default_rng(seed)
    start, trans = rng.dirichlet(np.ones(N)), g.sticky_ergodic(rng, N, 0.85)
    means, var = rng.normal(0, 1.5, (N, D)), rng.uniform(0.5, 1.5, (N, D))
    s = g.sample_states(rng, start, trans, n_seq, T)
    X = means[s] + np.sqrt(var[s]) * rng.standard_normal((len(s), D))
    header = ",".join(f"x{d}" for d in range(D))
    for k in range(n_seq):
        np.savetxt(os.path.join(out, f"seq{k:04d}.csv"), X[k * T:(k + 1) * T], fmt="%.9g",
                   delimiter=",", header=header, comments="")
    open(os.path.join(out, "done"), "w").close()
    print(f"wrote {out}: {n_seq} x {T} frames", file=sys.stderr)
PY
strip() { awk '/^  "provenance": \{/ { skip = 1 } !skip { print } skip && /^  \},?$/ { skip = 0 }' "$1"; }
printf '| workload | processes | wall s | exchange ms/iteration | merge ms/iteration | bytes/iteration | same model |\n|---|---|---|---|---|---|---|\n'
for w in W2 W2x10; do
  for np in 1 2 4; do
    cmd=(mpirun --oversubscribe -np "$np" "$build/apps/cli/apprentice" hmm fit "$work/$w" --states 30
         --iterations 10 --tolerance -1 -o "$work/$w.np$np.json")
    start=$(date +%s.%N)
    APPRENTICE_MPI_TIMES=1 "${cmd[@]}" >"$work/$w.np$np.out" 2>"$work/$w.np$np.err"
    wall=$(echo "$(date +%s.%N) - $start" | bc)
    line=$(grep '^mpi:' "$work/$w.np$np.err" || echo "mpi: exchanges 0 exchange_s 0 merge_s 0 bytes 0")
    same=yes
    cmp -s <(strip "$work/$w.np1.json") <(strip "$work/$w.np$np.json") || same=NO
    echo "$line" | awk -v w="$w" -v np="$np" -v wall="$wall" -v same="$same" '{
      n = $3 > 1 ? $3 - 1 : 0  # the E-steps: every exchange but the closing agreement
      printf "| %s | %d | %.2f | %.2f | %.2f | %d | %s |\n", w, np, wall,
        n ? 1000 * $5 / n : 0, n ? 1000 * $7 / n : 0, n ? $9 / n : 0, same }'
  done
done
