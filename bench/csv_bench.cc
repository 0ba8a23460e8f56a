// SPDX-License-Identifier: Apache-2.0
//
// CSV reading throughput: apprentice::io against a naive std::getline +
// std::strtod reader, on an in-memory recording and on plain and gzip files.
// bench/csv.sh runs this and adds numpy.loadtxt and pandas.read_csv.
//
//   csv_bench [--rows=N] [benchmark flags]   run the benchmarks
//   csv_bench [--rows=N] --write-csv PATH    write the generated CSV and exit
//
// Bytes processed are always the uncompressed CSV size, so the MB/s of the
// gzip benchmark is comparable with the plain ones.

#include <malloc.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "apprentice/core/time_series.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/file.h"

namespace {

constexpr int kChannels = 12;
constexpr long kDefaultRows = 200'000;
constexpr double kRateHz = 1000.0;

// A glove + arm recording as a sensor logger writes it: a `time` column in
// seconds (1 kHz with +/-50 us jitter, microsecond resolution) and 12 channels
// printed with "{:.6g}": 5 joint angles (deg), 3 forces (N), 3 accelerations
// (m/s^2) and one small-magnitude channel (below 1e-4 in about 44 % of the
// rows, which "{:.6g}" prints in exponent form, e.g. 9.62817e-05).
std::string GenerateRecordingCsv(long rows) {
  std::mt19937_64 rng(20240611);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(-50e-6, 50e-6);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);

  double freq[kChannels];
  double ph[kChannels];
  for (int c = 0; c < kChannels; ++c) {
    freq[c] = 0.2 + 0.15 * c;
    ph[c] = phase(rng);
  }

  fmt::memory_buffer buf;
  buf.reserve(static_cast<size_t>(rows) * 120);
  fmt::format_to(std::back_inserter(buf), "time");
  for (int c = 0; c < kChannels; ++c) fmt::format_to(std::back_inserter(buf), ",c{}", c);
  buf.push_back('\n');

  double previous = -1.0;
  for (long i = 0; i < rows; ++i) {
    // Rounded to the microsecond as printed; steps are >= 900 us, so the
    // printed times are strictly increasing.
    double t =
        std::round((static_cast<double>(i) / kRateHz + (i > 0 ? jitter(rng) : 0.0)) * 1e6) / 1e6;
    if (!(t > previous)) t = previous + 1e-6;
    previous = t;
    fmt::format_to(std::back_inserter(buf), "{:.6f}", t);
    for (int c = 0; c < kChannels; ++c) {
      const double s = std::sin(2.0 * std::numbers::pi * freq[c] * t + ph[c]);
      double v;
      if (c < 5) {
        v = 60.0 * s + 0.5 * noise(rng);  // Joint angle, degrees.
      } else if (c < 8) {
        v = std::max(0.0, 8.0 + 6.0 * s + 0.2 * noise(rng));  // Grip force, N.
      } else if (c < 11) {
        v = (c == 10 ? 9.81 : 0.0) + 2.0 * s + 0.3 * noise(rng);  // Acceleration, m/s^2.
      } else {
        v = 1e-4 * (1.2 + s) * (1.0 + 0.05 * noise(rng));  // Small magnitude.
      }
      fmt::format_to(std::back_inserter(buf), ",{:.6g}", v);
    }
    buf.push_back('\n');
  }
  return std::string(buf.data(), buf.size());
}

// The reader people write first: a string stream, std::getline per line,
// fields split at ',' and converted with std::strtod, into one growing vector.
std::vector<double> NaiveGetlineStrtod(const std::string& csv, size_t* num_columns) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // Header.
  *num_columns = static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;
  std::vector<double> values;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    size_t start = 0;
    for (;;) {
      const size_t comma = line.find(',', start);
      values.push_back(std::strtod(line.c_str() + start, nullptr));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  return values;
}

struct Fixture {
  std::string csv;
  std::string plain_path;
  std::string gzip_path;
  size_t gzip_bytes = 0;
};

Fixture* g_fixture = nullptr;

std::string MakeTempPath(const char* suffix) {
  std::string tmpl =
      (std::filesystem::temp_directory_path() / "apprentice-csv-bench-XXXXXX").string() + suffix;
  const int fd = ::mkstemps(tmpl.data(), static_cast<int>(std::strlen(suffix)));
  if (fd < 0) throw std::runtime_error(fmt::format("mkstemps({}): {}", tmpl, std::strerror(errno)));
  ::close(fd);
  return tmpl;
}

void WritePlain(const std::string& path, std::string_view content) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error(fmt::format("{}: {}", path, std::strerror(errno)));
  const size_t n = std::fwrite(content.data(), 1, content.size(), f);
  if (std::fclose(f) != 0 || n != content.size())
    throw std::runtime_error(fmt::format("{}: write failed", path));
}

// gzip with zlib's default level (6), as `gzip` does.
void WriteGzip(const std::string& path, std::string_view content) {
  gzFile gz = gzopen(path.c_str(), "wb");
  if (gz == nullptr) throw std::runtime_error(fmt::format("{}: gzopen failed", path));
  size_t done = 0;
  while (done < content.size()) {
    const auto chunk = static_cast<unsigned>(std::min<size_t>(content.size() - done, 1u << 20));
    if (gzwrite(gz, content.data() + done, chunk) != static_cast<int>(chunk)) {
      gzclose(gz);
      throw std::runtime_error(fmt::format("{}: gzwrite failed", path));
    }
    done += chunk;
  }
  if (gzclose(gz) != Z_OK) throw std::runtime_error(fmt::format("{}: gzclose failed", path));
}

// Both readers must agree bit for bit (from_chars and glibc's strtod both
// round correctly), and the shape must be the generated one.
void CheckReadersAgree(const Fixture& fx, long rows) {
  const apprentice::TimeSeries ts = apprentice::io::ParseTimeSeriesCsv(fx.csv, "generated.csv");
  size_t cols = 0;
  const std::vector<double> naive = NaiveGetlineStrtod(fx.csv, &cols);
  if (ts.num_frames() != rows || ts.num_channels() != kChannels || !ts.has_timestamps() ||
      cols != kChannels + 1 || naive.size() != static_cast<size_t>(rows) * cols) {
    throw std::runtime_error(
        fmt::format("shape mismatch: apprentice {}x{}, naive {} values in {} columns",
                    ts.num_frames(), ts.num_channels(), naive.size(), cols));
  }
  for (long r = 0; r < rows; ++r) {
    const double* row = naive.data() + static_cast<size_t>(r) * cols;
    if (row[0] != ts.timestamps()[static_cast<size_t>(r)]) {
      throw std::runtime_error(fmt::format("time of row {} differs", r));
    }
    for (int c = 0; c < kChannels; ++c) {
      if (row[c + 1] != ts.frames()(r, c))
        throw std::runtime_error(fmt::format("row {} column {} differs", r, c));
    }
  }
  for (const std::string* path : {&fx.plain_path, &fx.gzip_path}) {
    const apprentice::TimeSeries f = apprentice::io::ReadTimeSeriesCsv(*path);
    if (f.frames() != ts.frames() || f.timestamps() != ts.timestamps()) {
      throw std::runtime_error(fmt::format("{} reads back differently", *path));
    }
  }
}

void BM_ApprenticeParseInMemory(benchmark::State& state) {
  const std::string& csv = g_fixture->csv;
  for (auto _ : state) {
    apprentice::TimeSeries ts = apprentice::io::ParseTimeSeriesCsv(csv, "generated.csv");
    benchmark::DoNotOptimize(ts.frames().data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(csv.size()));
}

void BM_ApprenticeReadPlainFile(benchmark::State& state) {
  for (auto _ : state) {
    apprentice::TimeSeries ts = apprentice::io::ReadTimeSeriesCsv(g_fixture->plain_path);
    benchmark::DoNotOptimize(ts.frames().data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(g_fixture->csv.size()));
}

void BM_ApprenticeReadGzipFile(benchmark::State& state) {
  for (auto _ : state) {
    apprentice::TimeSeries ts = apprentice::io::ReadTimeSeriesCsv(g_fixture->gzip_path);
    benchmark::DoNotOptimize(ts.frames().data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(g_fixture->csv.size()));
  state.counters["gzip_ratio"] =
      static_cast<double>(g_fixture->csv.size()) / static_cast<double>(g_fixture->gzip_bytes);
}

// As BM_ApprenticeReadPlainFile, but every iteration starts with the freed
// heap returned to the kernel (malloc_trim), so buffers are first-touched as in
// a fresh process such as one `apprentice` command: this machine's page faults
// are expensive, and the warm benchmarks above reuse glibc's heap.
void BM_ApprenticeReadPlainFileCold(benchmark::State& state) {
  for (auto _ : state) {
    state.PauseTiming();
    malloc_trim(0);
    state.ResumeTiming();
    apprentice::TimeSeries ts = apprentice::io::ReadTimeSeriesCsv(g_fixture->plain_path);
    benchmark::DoNotOptimize(ts.frames().data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(g_fixture->csv.size()));
}

// The I/O half of the file benchmarks alone (ReadInputFile, no parsing).
void BM_ReadInputFile(benchmark::State& state, const std::string* path) {
  for (auto _ : state) {
    std::string bytes = apprentice::io::ReadInputFile(*path);
    benchmark::DoNotOptimize(bytes.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(g_fixture->csv.size()));
}

void BM_NaiveGetlineStrtod(benchmark::State& state) {
  const std::string& csv = g_fixture->csv;
  for (auto _ : state) {
    size_t cols = 0;
    std::vector<double> values = NaiveGetlineStrtod(csv, &cols);
    benchmark::DoNotOptimize(values.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(csv.size()));
}

// Wall-clock time throughout: the Python peers in bench/csv.sh are timed with
// time.perf_counter, and file reads spend part of their time in the kernel.
BENCHMARK(BM_ApprenticeParseInMemory)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ApprenticeReadPlainFile)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ApprenticeReadGzipFile)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ApprenticeReadPlainFileCold)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_NaiveGetlineStrtod)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  // Our own flags first; the rest goes to Google Benchmark.
  long rows = kDefaultRows;
  std::string write_csv;
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    std::string_view a = argv[i];
    if (a == "--write-csv" && i + 1 < argc) {
      write_csv = argv[++i];
    } else if (a.starts_with("--write-csv=")) {
      write_csv = std::string(a.substr(12));
    } else if (a.starts_with("--rows=")) {
      rows = std::strtol(argv[i] + 7, nullptr, 10);
      if (rows <= 0) {
        fmt::print(stderr, "csv_bench: --rows expects a positive count, found {}\n", a.substr(7));
        return 2;
      }
    } else {
      rest.push_back(argv[i]);
    }
  }

  Fixture fx;
  fx.csv = GenerateRecordingCsv(rows);
  if (!write_csv.empty()) {
    try {
      WritePlain(write_csv, fx.csv);
    } catch (const std::exception& e) {
      fmt::print(stderr, "csv_bench: {}\n", e.what());
      return 1;
    }
    return 0;
  }

  int code = 0;
  try {
    fx.plain_path = MakeTempPath(".csv");
    fx.gzip_path = MakeTempPath(".csv.gz");
    WritePlain(fx.plain_path, fx.csv);
    WriteGzip(fx.gzip_path, fx.csv);
    fx.gzip_bytes = std::filesystem::file_size(fx.gzip_path);
    CheckReadersAgree(fx, rows);
    g_fixture = &fx;
    // Registered here: they take the temporary paths.
    benchmark::RegisterBenchmark("BM_ReadInputFilePlain", BM_ReadInputFile, &fx.plain_path)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("BM_ReadInputFileGzip", BM_ReadInputFile, &fx.gzip_path)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();

    benchmark::AddCustomContext("csv_rows", std::to_string(rows));
    benchmark::AddCustomContext("csv_columns", std::to_string(kChannels + 1));
    benchmark::AddCustomContext("csv_bytes", std::to_string(fx.csv.size()));
    benchmark::AddCustomContext("csv_gzip_bytes", std::to_string(fx.gzip_bytes));
    int bargc = static_cast<int>(rest.size());
    benchmark::Initialize(&bargc, rest.data());
    if (benchmark::ReportUnrecognizedArguments(bargc, rest.data())) {
      code = 2;
    } else {
      benchmark::RunSpecifiedBenchmarks();
      benchmark::Shutdown();
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "csv_bench: {}\n", e.what());
    code = 1;
  }
  std::error_code ec;
  if (!fx.plain_path.empty()) std::filesystem::remove(fx.plain_path, ec);
  if (!fx.gzip_path.empty()) std::filesystem::remove(fx.gzip_path, ec);
  return code;
}
