#!/usr/bin/env bash
# CSV reading throughput: apprentice::io (bench/csv_bench, Google Benchmark)
# against a naive std::getline + std::strtod reader, numpy.loadtxt and
# pandas.read_csv, on the same generated recording (200k rows, time + 12
# channels, ~22.7 MB). Prints one Markdown table (MB = 10^6 bytes of
# uncompressed CSV per second) for docs/benchmarks.md: throughput by
# wall-clock time, and by CPU time, which other processes competing for the
# cores disturb much less.
#
#   bench/csv.sh BUILD_DIR        (`make bench` runs it on build/release)
#
# Environment: CSV_BENCH_MIN_TIME (seconds per benchmark run, default 1),
# CSV_BENCH_REPETITIONS (default 3; the best repetition is reported),
# PYTHON (default /usr/bin/python3, where Debian's numpy and pandas live).
# Informational only: nothing here is a test threshold; the exit status only
# says whether the benchmarks could run.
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

# One process per benchmark: glibc's heap state carries over between
# benchmarks in one process, and page faults are expensive enough on this kind
# of VM (~14 µs each) that a buffer coming back warm from the heap rather than
# fresh from mmap changes a result severalfold. Google Benchmark's console
# output goes to stderr as progress.
# csv_bench writes its temporary plain and gzip copies under TMPDIR: ours, so
# the trap removes them even when a run is interrupted.
export TMPDIR="$tmp"
mapfile -t benchmarks < <("$bench_bin" --benchmark_list_tests)
if ((${#benchmarks[@]} == 0)); then
  echo "csv.sh: $bench_bin lists no benchmarks" >&2
  exit 1
fi
for name in "${benchmarks[@]}"; do
  "$bench_bin" --benchmark_filter="^${name}\$" --benchmark_min_time="$min_time" \
    --benchmark_repetitions="$repetitions" --benchmark_out="$tmp/bench.${name%%/*}.json" \
    --benchmark_out_format=json >&2
done

# The same CSV, byte for byte, for the Python peers; each peer runs in its own
# process too, best of 3 calls with time.perf_counter around the call only.
"$bench_bin" --write-csv "$tmp/recording.csv"
cat >"$tmp/peer.py" <<'PY'
import sys
import time

reader, path = sys.argv[1], sys.argv[2]
if reader == "numpy":
    import numpy

    version = numpy.__version__

    def call():
        return numpy.loadtxt(path, delimiter=",", skiprows=1)
else:
    import pandas

    version = pandas.__version__

    def call():
        return pandas.read_csv(path)  # engine="c", the default.

best_wall = best_cpu = float("inf")
for _ in range(3):
    c0 = time.process_time()
    t0 = time.perf_counter()
    result = call()
    t1 = time.perf_counter()
    c1 = time.process_time()
    best_wall = min(best_wall, t1 - t0)
    best_cpu = min(best_cpu, c1 - c0)
    del result
print(version, best_wall, best_cpu)
PY
"$python" "$tmp/peer.py" numpy "$tmp/recording.csv" >"$tmp/peer.numpy"
"$python" "$tmp/peer.py" pandas "$tmp/recording.csv" >"$tmp/peer.pandas"

"$python" - "$tmp" "$repetitions" <<'PY'
import glob
import json
import os
import sys

tmp, repetitions = sys.argv[1], sys.argv[2]
size = os.path.getsize(os.path.join(tmp, "recording.csv"))
MB = 1e6

# Best repetition of each Google Benchmark run, by wall-clock time (the
# reported throughput) and by CPU time (robust to other processes competing
# for the cores).
best, best_cpu = {}, {}
to_seconds = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
ctx = None
for path in sorted(glob.glob(os.path.join(tmp, "bench.*.json"))):
    with open(path) as f:
        report = json.load(f)
    ctx = report["context"]
    if int(ctx["csv_bytes"]) != size:
        sys.exit(f"csv.sh: csv_bench measured {ctx['csv_bytes']} bytes but wrote {size}")
    for b in report["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration" or "error_occurred" in b:
            continue
        name = b["run_name"].split("/")[0]
        best[name] = max(best.get(name, 0.0), b["bytes_per_second"] / MB)
        cpu_mbs = size / (b["cpu_time"] * to_seconds[b["time_unit"]]) / MB
        best_cpu[name] = max(best_cpu.get(name, 0.0), cpu_mbs)

peers = {}
for peer in ("numpy", "pandas"):
    with open(os.path.join(tmp, f"peer.{peer}")) as f:
        version, wall, cpu = f.read().split()
    peers[peer] = (version, size / float(wall) / MB, size / float(cpu) / MB)

# (label, benchmark or peer, the apprentice benchmark it is compared with, like for like)
memory, plain = "BM_ApprenticeParseInMemory", "BM_ApprenticeReadPlainFile"
rows = [
    ("apprentice ParseTimeSeriesCsv, in memory", memory, None),
    ("apprentice ReadTimeSeriesCsv, plain file", plain, None),
    ("apprentice ReadTimeSeriesCsv, plain file, cold memory", "BM_ApprenticeReadPlainFileCold", None),
    ("apprentice ReadTimeSeriesCsv, gzip file", "BM_ApprenticeReadGzipFile", None),
    ("(I/O only) apprentice ReadInputFile, plain file", "BM_ReadInputFilePlain", None),
    ("(I/O only) apprentice ReadInputFile, gzip file", "BM_ReadInputFileGzip", None),
    ("naive getline + strtod, in memory", "BM_NaiveGetlineStrtod", memory),
    (f"numpy {peers['numpy'][0]} loadtxt, plain file", "numpy", plain),
    (f"pandas {peers['pandas'][0]} read_csv (C engine), plain file", "pandas", plain),
]


def mbs(key):
    return (peers[key][1], peers[key][2]) if key in peers else (best[key], best_cpu[key])


print(f"CSV: {ctx['csv_rows']} rows x {ctx['csv_columns']} columns, {size / MB:.1f} MB "
      f"({int(ctx['csv_gzip_bytes']) / MB:.1f} MB gzip); best of {repetitions} Google Benchmark "
      "repetitions (one process per benchmark), best of 3 calls in Python")
print()
print("| reader | MB/s | apprentice ÷ reader | MB/s by CPU time | apprentice ÷ reader by CPU time |")
print("|---|---:|---:|---:|---:|")
for label, key, ref in rows:
    wall, cpu = mbs(key)
    if ref is None:
        ratio = ratio_cpu = "—"
    else:
        against = "in memory" if ref == memory else "plain file"
        ratio = f"{mbs(ref)[0] / wall:.2f}× (vs apprentice {against})"
        ratio_cpu = f"{mbs(ref)[1] / cpu:.2f}×"
    print(f"| {label} | {wall:.0f} | {ratio} | {cpu:.0f} | {ratio_cpu} |")
print()
memory, plain = best[memory], best[plain]
verdict = "meets" if plain >= 200 else "is below"
print(f"apprentice plain-file reading {verdict} the 200 MB/s goal ({plain:.0f} MB/s; in memory {memory:.0f} MB/s).")
PY
