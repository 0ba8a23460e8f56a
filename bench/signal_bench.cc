// SPDX-License-Identifier: Apache-2.0
// The seed 001 section 4.3 preprocessing chain (median 7 applied twice, Gaussian
// sigma = 2, velocity from timestamps, min-max scaling fitted on the data) on
// 12-channel recordings, timed in process; bench/signal.sh runs the same chain
// in scipy on the same data and prints the ratio.
//
//   signal_bench SEQUENCES FRAMES [--write-csv PATH]
// Prints one JSON line: {"peer": "apprentice", "task": "seed001_chain", "frames",
// "seconds", "frames_per_second", "checksum"}.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/io/csv.h"
#include "apprentice/primitives/discretisers.h"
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

  // The seed 003 Table 1 discretisers (every primitive variable at once) on
  // glove + tracker steps: smooth finger flexion, pressure, a wandering hand
  // pose. Batch over whole recordings and the streaming form, best of three.
  {
    const int steps = frames;
    std::vector<primitives::HandSamples> hands(static_cast<size_t>(sequences));
    for (auto& h : hands) {
      h.flexion.resize(steps, 5);
      h.pressure.resize(steps, 5);
      h.position.resize(steps, 3);
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
      for (int t = 0; t < steps; ++t) {
        for (int f = 0; f < 5; ++f) {
          h.flexion(t, f) = 45.0 + 40.0 * std::sin(0.01 * t + f) + noise(rng);
          h.pressure(t, f) = std::max(0.0, 2.0 * std::sin(0.013 * t + f) + 0.05 * noise(rng));
        }
        p += 0.004 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        // Element by element: GCC 12's -Warray-bounds misfires on a fixed-size
        // 3-vector assigned into a dynamic row under -march=native (AVX-512).
        for (int a = 0; a < 3; ++a) h.position(t, a) = p(a);
        q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(
                     0.02 * noise(rng),
                     Eigen::Vector3d(noise(rng), noise(rng), noise(rng)).normalized())))
                .normalized();
        h.orientation.push_back(q);
      }
    }
    const primitives::Thresholds thresholds;
    auto time_best = [&](auto&& run) {
      double best = std::numeric_limits<double>::infinity();
      for (int r = 0; r < 3; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        run();
        best = std::min(
            best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      return best;
    };
    int64_t count = 0;
    const double batch = time_best([&] {
      count = 0;
      for (const auto& h : hands) {
        for (const auto& symbols : primitives::Discretise(h, thresholds)) {
          count += static_cast<int>(symbols.orientation) + (symbols.contact ? 1 : 0);
        }
      }
    });
    const double streaming = time_best([&] {
      primitives::StreamingDiscretiser d(thresholds);
      count = 0;
      for (const auto& h : hands) {
        d.Reset();
        for (int64_t t = 0; t < h.size(); ++t) {
          count += static_cast<int>(d.Push(h.at(t)).orientation);
        }
      }
    });
    for (auto [task, secs] : {std::pair{"table1_discretisers_batch", batch},
                              std::pair{"table1_discretisers_streaming", streaming}}) {
      fmt::print(
          "{{\"peer\": \"apprentice\", \"task\": \"{}\", \"frames\": {}, \"seconds\": {}, "
          "\"frames_per_second\": {}, \"checksum\": {}}}\n",
          task, total, secs, total / secs, count);
    }
  }
  return 0;
}
