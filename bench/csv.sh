#!/usr/bin/env bash
# CSV reading throughput: apprentice::io (bench/csv_bench, Google Benchmark)
# against a naive std::getline + std::strtod reader, numpy.loadtxt and
# pandas.read_csv, on the same generated recording (200k rows, time + 12
# channels, ~22.7 MB). Prints one Markdown table (MB = 10^6 bytes of
# uncompressed CSV per second) for docs/benchmarks.md.
#
#   bench/csv.sh BUILD_DIR        (`make bench` runs it on build/release)
#
# Environment: CSV_BENCH_MIN_TIME (seconds per benchmark run, default 1),
# CSV_BENCH_REPETITIONS (default 3; the best repetition is reported),
# PYTHON (default /usr/bin/python3, where Debian's numpy and pandas live).
# Informational only: nothing here is a test threshold, the exit status only
# reports whether the benchmarks could run.
set -euo pipefail

if [[ $# -ne 1 ]]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
bench_bin="$1/bench/csv_bench"
if [[ ! -x "$bench_bin" ]]; then
  echo "csv.sh: $bench_bin not found; build it with: cmake --build $1 --target csv_bench" >&2
  exit 2
fi
python="${PYTHON:-/usr/bin/python3}"
if ! "$python" -c 'import numpy, pandas' 2>/dev/null; then
  echo "csv.sh: $python cannot import numpy and pandas (scripts/install-deps.sh --bench installs them)" >&2
  exit 2
fi
min_time="${CSV_BENCH_MIN_TIME:-1}"
repetitions="${CSV_BENCH_REPETITIONS:-3}"

tmp="$(mktemp -d "${TMPDIR:-/tmp}/apprentice-csv-bench.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

# Google Benchmark's own console output goes to stderr as progress.
"$bench_bin" --benchmark_min_time="$min_time" --benchmark_repetitions="$repetitions" \
  --benchmark_out="$tmp/csv_bench.json" --benchmark_out_format=json >&2
# The same CSV, byte for byte, for the Python peers.
"$bench_bin" --write-csv "$tmp/recording.csv"

"$python" - "$tmp/csv_bench.json" "$tmp/recording.csv" "$repetitions" <<'EOF'
import json
import os
import sys
import time

import numpy
import pandas

bench_json, csv_path, repetitions = sys.argv[1], sys.argv[2], sys.argv[3]
size = os.path.getsize(csv_path)

with open(bench_json) as f:
    report = json.load(f)
ctx = report["context"]
if int(ctx["csv_bytes"]) != size:
    sys.exit(f"csv.sh: csv_bench measured {ctx['csv_bytes']} bytes but wrote {size}")

# Best repetition (highest throughput) of each Google Benchmark run.
best = {}
for b in report["benchmarks"]:
    if b.get("run_type", "iteration") != "iteration" or "error_occurred" in b:
        continue
    name = b["run_name"].split("/")[0]
    best[name] = max(best.get(name, 0.0), b["bytes_per_second"] / 1e6)


def best_of_3(read):
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        result = read()
        times.append(time.perf_counter() - t0)
        del result
    return size / min(times) / 1e6


numpy_mbs = best_of_3(lambda: numpy.loadtxt(csv_path, delimiter=",", skiprows=1))
pandas_mbs = best_of_3(lambda: pandas.read_csv(csv_path))

memory = best["BM_ApprenticeParseInMemory"]
plain = best["BM_ApprenticeReadPlainFile"]
# (label, MB/s, the apprentice reader it is compared with: like for like)
rows = [
    ("apprentice ParseTimeSeriesCsv, in memory", memory, None),
    ("apprentice ReadTimeSeriesCsv, plain file", plain, None),
    ("apprentice ReadTimeSeriesCsv, plain file, cold memory", best["BM_ApprenticeReadPlainFileCold"], None),
    ("apprentice ReadTimeSeriesCsv, gzip file", best["BM_ApprenticeReadGzipFile"], None),
    ("(I/O only) ReadInputFile, plain file", best["BM_ReadInputFilePlain"], None),
    ("(I/O only) ReadInputFile, gzip file", best["BM_ReadInputFileGzip"], None),
    ("naive getline + strtod, in memory", best["BM_NaiveGetlineStrtod"], ("in memory", memory)),
    (f"numpy {numpy.__version__} loadtxt, plain file", numpy_mbs, ("plain file", plain)),
    (f"pandas {pandas.__version__} read_csv (C engine), plain file", pandas_mbs, ("plain file", plain)),
]

print(f"CSV: {ctx['csv_rows']} rows x {ctx['csv_columns']} columns, {size / 1e6:.1f} MB "
      f"({int(ctx['csv_gzip_bytes']) / 1e6:.1f} MB gzip); best of {repetitions} "
      "Google Benchmark repetitions, best of 3 calls in Python")
print()
print("| reader | MB/s | apprentice ÷ reader |")
print("|---|---:|---:|")
for label, mbs, ref in rows:
    ratio = "—" if ref is None else f"{ref[1] / mbs:.2f}× (apprentice {ref[0]})"
    print(f"| {label} | {mbs:.0f} | {ratio} |")
print()
verdict = "meets" if plain >= 200 else "is below"
print(f"apprentice plain-file reading {verdict} the 200 MB/s goal ({plain:.0f} MB/s; in memory {memory:.0f} MB/s).")
EOF
