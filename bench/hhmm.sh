#!/usr/bin/env bash
# The two-level HHMM (models/hhmm.h) against the HMM engine on Flatten() of the
# same product states: forward-backward, the E-step and Viterbi at T = 3000 on
# a seed-000-shaped model and a larger one (bench/hhmm_bench.cc). Prints
# Google Benchmark's table; items_per_second is frames per second.
#
#   bench/hhmm.sh [BUILD_DIR]     (`make bench` runs it on build/release)
#
# Environment: HHMM_BENCH_REPETITIONS (default 3; the median is reported).
# Informational only: nothing here is a test threshold.
set -euo pipefail
build="${1:-build/release}"
bin="$build/bench/hhmm_bench"
if [[ ! -x "$bin" ]]; then
  echo "hhmm.sh: $bin not found; build it with: cmake --build $build --target hhmm_bench" >&2
  exit 2
fi
"$bin" --benchmark_repetitions="${HHMM_BENCH_REPETITIONS:-3}" \
  --benchmark_report_aggregates_only=true --benchmark_counters_tabular=true
