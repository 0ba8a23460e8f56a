// SPDX-License-Identifier: Apache-2.0
// The seed 001 §4.3 preprocessing chain (median 7 applied twice, Gaussian
// σ = 2, velocity from timestamps, min–max scaling fitted on the data) on
// 12-channel recordings, timed in process; bench/signal.sh runs the same chain
// in scipy on the same data and prints the ratio.
//
//   signal_bench SEQUENCES FRAMES [--write-csv PATH]
// Prints one JSON line: {"peer": "apprentice", "task": "seed001_chain", "frames",
// "seconds", "frames_per_second", "checksum"}.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/io/csv.h"
#include "apprentice/signal/derivative.h"
#include "apprentice/signal/gaussian.h"
#include "apprentice/signal/median.h"
#include "apprentice/signal/scaling.h"

using namespace apprentice;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: signal_bench SEQUENCES FRAMES [--write-csv PATH]\n");
    return 2;
  }
  const int sequences = std::stoi(argv[1]);
  const int frames = std::stoi(argv[2]);
  const int channels = 12;
  // A 1 kHz glove/arm-like recording: smooth random walks plus sensor noise and spikes.
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<TimeSeries> data;
  for (int s = 0; s < sequences; ++s) {
    FrameMatrix x(frames, channels);
    std::vector<double> t(static_cast<size_t>(frames));
    for (int c = 0; c < channels; ++c) {
      double v = 0.0;
      for (int f = 0; f < frames; ++f) {
        v += 0.01 * noise(rng);
        x(f, c) = v + 0.05 * noise(rng) + (f % 97 == 0 ? 3.0 : 0.0);
      }
    }
    for (int f = 0; f < frames; ++f) t[static_cast<size_t>(f)] = 0.001 * f;
    std::vector<Channel> names;
    for (int c = 0; c < channels; ++c) names.push_back({fmt::format("c{}", c), ""});
    data.push_back(TimeSeries::WithTimestamps(std::move(x), std::move(names), std::move(t)));
  }
  if (argc == 5 && std::string(argv[3]) == "--write-csv") {
    std::string out;
    for (const auto& s : data)
      out += io::FormatTimeSeriesCsv(s);  // Concatenated; headers mark starts.
    std::FILE* f = std::fopen(argv[4], "wb");
    if (f == nullptr) return 1;
    std::fwrite(out.data(), 1, out.size(), f);
    std::fclose(f);
    return 0;
  }
  // Best of three runs, as the scipy side of bench/signal.sh measures. Both
  // sides write into buffers allocated once (our output-buffer overloads,
  // scipy's output= arguments): in a fresh process the page faults of new
  // output buffers cost more on this VM than the filtering itself.
  double seconds = std::numeric_limits<double>::infinity();
  double checksum = 0.0;
  FrameMatrix median, smooth;
  std::vector<FrameMatrix> velocity(data.size());
  for (int run = 0; run < 3; ++run) {
    const auto t0 = std::chrono::steady_clock::now();
    signal::ScalingFitter fitter(signal::ScalingType::kMinMax, channels);
    for (size_t i = 0; i < data.size(); ++i) {
      signal::MedianFilter(data[i].frames(), {.window = 7, .repeat = 2}, median);
      signal::GaussianFilter(median, {.sigma = 2.0}, smooth);
      signal::Gradient(smooth, data[i].timestamps(), velocity[i]);
      fitter.Add(velocity[i]);
    }
    const signal::Scaling scaling = fitter.Finish();
    checksum = 0.0;
    for (auto& v : velocity) {
      for (Eigen::Index t = 0; t < v.rows(); ++t) {
        std::span<double> row(v.row(t).data(), static_cast<size_t>(channels));
        signal::ApplyScaling(scaling, row, row);
      }
      checksum += v.sum();
    }
    seconds = std::min(
        seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const double total = static_cast<double>(sequences) * frames;
  fmt::print(
      "{{\"peer\": \"apprentice\", \"task\": \"seed001_chain\", \"frames\": {}, \"seconds\": {}, "
      "\"frames_per_second\": {}, \"checksum\": {}}}\n",
      total, seconds, total / seconds, checksum);
  return 0;
}
