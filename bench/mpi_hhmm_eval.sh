#!/usr/bin/env bash
# Distributed `hhmm fit` and `eval` (docs/benchmarks.md, "Distributed
# training"): seed 000's demonstrator with 4 subjects x 2 repetitions (480
# recordings, 24 channels), 1, 2 and 4 processes of 1 thread each:
# - hhmm fit --iterations 5 (the E-steps' chunks spread), and --iterations 0
#   (the sharded read, the spread starts and the estimate from the labels) to
#   take the start apart;
# - eval --method hhmm --protocol louo (4 folds spread over the ranks);
# - with JIGSAWS_DATASET, hhmm fit --level gesture --top-level task on it
#   (`apprentice dataset import jigsaws DIR --task all --out
#   JIGSAWS_DATASET`), --iterations 0 and 5.
# Prints per run the wall time, the exchanges and their seconds and bytes
# (rank 0's `mpi:` line, APPRENTICE_MPI_TIMES=1), the load average, and
# whether the model / result equals the one-process one (provenance and
# timings aside).
#   bench/mpi_hhmm_eval.sh WORK_DIR [BUILD_DIR [JIGSAWS_DATASET]]
set -euo pipefail
work="${1:?usage: bench/mpi_hhmm_eval.sh WORK_DIR [BUILD_DIR [JIGSAWS_DATASET]]}"
build="${2:-build/release}"
jigsaws="${3:-}"
A="$build/apps/cli/apprentice"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMP_NUM_THREADS=1
mkdir -p "$work"
data="$work/seed000-4s"
[[ -e "$data/dataset.json" ]] || "$A" -q dataset generate seed000 --subjects 4 --repetitions 2 --out "$data"
strip() {
  awk '/^  "provenance": \{/ { skip = 1 } !skip { print } skip && /^  \},?$/ { skip = 0 }' "$1" |
    awk '/"seconds": \{/ { s = 1 } !s { print } s && /\},?$/ { s = 0 }'
}
printf '| command | processes | wall s | exchanges | exchange s | merge s | bytes | same | load |\n'
printf '|---|---|---|---|---|---|---|---|---|\n'
run() {  # run NAME NP OUT ARGS...
  local name="$1" np="$2" out="$3"
  shift 3
  local start wall line same=yes
  start=$(date +%s.%N)
  APPRENTICE_MPI_TIMES=1 mpirun --oversubscribe -np "$np" "$A" "$@" >"$out.out" 2>"$out.err"
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  line=$(grep '^mpi:' "$out.err" || echo "mpi: exchanges 0 exchange_s 0 merge_s 0 bytes 0")
  cmp -s <(strip "${out%.np*}.np1.json") <(strip "$out.json") || same=NO
  echo "$line" | awk -v c="$name" -v np="$np" -v wall="$wall" -v same="$same" \
    -v load="$(cut -d' ' -f1 /proc/loadavg)" \
    '{ printf "| %s | %d | %.2f | %d | %.3f | %.4f | %d | %s | %s |\n", c, np, wall, $3, $5, $7, $9, same, load }'
}
HH=(--level primitive --top-level activity --semi-supervised)
for its in 0 5; do
  for np in 1 2 4; do
    run "hhmm fit --iterations $its" "$np" "$work/hhmm.it$its.np$np" hhmm fit "$data" "${HH[@]}" \
      --iterations "$its" -o "$work/hhmm.it$its.np$np.json"
  done
done
for np in 1 2 4; do
  run "eval hhmm louo" "$np" "$work/eval.np$np" eval "$data" --method hhmm --level primitive \
    --top-level activity --features all --protocol louo --json "$work/eval.np$np.json"
done
if [[ -n "$jigsaws" ]]; then
  for its in 0 5; do
    for np in 1 2 4; do
      run "hhmm fit jigsaws --iterations $its" "$np" "$work/jigsaws.it$its.np$np" hhmm fit "$jigsaws" \
        --level gesture --top-level task --iterations "$its" -o "$work/jigsaws.it$its.np$np.json"
    done
  done
fi
