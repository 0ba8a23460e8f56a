#!/usr/bin/env bash
# Distributed `hmm fit` scaling (docs/benchmarks.md, "Distributed training"):
# W2 of the shared harness (../shared/bench, 50 x 2000 frames, N = 30, D = 24)
# and a generated workload 10x larger (500 sequences of the same model), as
# one CSV file per sequence (9 significant digits); 1, 2 and 4 processes of 1 thread each, 10
# Baum-Welch updates from the k-means++ start (--tolerance -1), and a run
# with --iterations 0 (the sharded read and the distributed start). Prints
# per N the wall times, the E-step exchange and merge times and bytes per
# iteration, the start's exchanges (the `mpi:` lines rank 0 prints with
# APPRENTICE_MPI_TIMES=1), the load average, and checks that every model
# equals the one-process model byte for byte (provenance aside).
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
# Per workload and N: the fit with 10 updates, and the same with --iterations 0
# (read + start + one E-step to score the start): their difference over 10 is
# the cost of an iteration, the latter minus one E-step the start's.
mpi_line() { grep '^mpi:' "$1" || echo "mpi: exchanges 0 exchange_s 0 merge_s 0 bytes 0"; }
printf '| workload | processes | wall s | read + start s | s/iteration | exchange ms/iteration | merge ms/iteration | bytes/iteration | start exchanges | start bytes | same model | load |\n'
printf '|---|---|---|---|---|---|---|---|---|---|---|---|\n'
for w in W2 W2x10; do
  for np in 1 2 4; do
    for its in 0 10; do
      cmd=(mpirun --oversubscribe -np "$np" "$build/apps/cli/apprentice" hmm fit "$work/$w" --states 30
           --iterations "$its" --tolerance -1 -o "$work/$w.np$np.it$its.json")
      start=$(date +%s.%N)
      APPRENTICE_MPI_TIMES=1 "${cmd[@]}" >"$work/$w.np$np.it$its.out" 2>"$work/$w.np$np.it$its.err"
      echo "$(date +%s.%N) - $start" | bc >"$work/$w.np$np.it$its.wall"
    done
    same=yes
    cmp -s <(strip "$work/$w.np1.it10.json") <(strip "$work/$w.np$np.it10.json") || same=NO
    load=$(cut -d' ' -f1 /proc/loadavg)
    paste -d' ' <(mpi_line "$work/$w.np$np.it0.err") <(mpi_line "$work/$w.np$np.it10.err") |
      awk -v w="$w" -v np="$np" -v same="$same" -v load="$load" \
        -v w0="$(cat "$work/$w.np$np.it0.wall")" -v w10="$(cat "$work/$w.np$np.it10.wall")" '{
      # $3 $5 $7 $9: the start run (its E-step is one of 10 equal ones); $12 ...: the full run.
      it_x = ($14 - $5) / 10; it_m = ($16 - $7) / 10; it_b = ($18 - $9) / 10
      start_n = $3 > 0 ? $3 - 2 : 0   # less the scoring E-step and the closing agreement
      start_b = $9 - it_b
      printf "| %s | %d | %.2f | %.2f | %.3f | %.2f | %.3f | %d | %d | %d | %s | %s |\n", w, np, w10,
        w0, (w10 - w0) / 10, 1000 * it_x, 1000 * it_m, it_b, start_n, (start_b > 0 ? start_b : 0),
        same, load }'
  done
done
