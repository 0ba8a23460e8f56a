#!/usr/bin/env bash
# Seed 004's 20 Hz online learner update (assist/online_learner.h) with D = 12
# on a learned tree of 10 nodes: a frame that closes no segment, one that closes
# one, and the amortised cost per frame (bench/assist_bench.cc). Prints Google
# Benchmark's table (manual time: only the measured frame's Push counts).
#
#   bench/assist.sh [BUILD_DIR]     (`make bench` runs it on build/release)
#
# Environment: ASSIST_BENCH_REPETITIONS (default 3; the median is reported).
# Informational only: nothing here is a test threshold.
set -euo pipefail
build="${1:-build/release}"
bin="$build/bench/assist_bench"
if [[ ! -x "$bin" ]]; then
  echo "assist.sh: $bin not found; build it with: cmake --build $build --target assist_bench" >&2
  exit 2
fi
"$bin" --benchmark_repetitions="${ASSIST_BENCH_REPETITIONS:-3}" \
  --benchmark_report_aggregates_only=true --benchmark_counters_tabular=true
