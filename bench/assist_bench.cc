// SPDX-License-Identifier: Apache-2.0
//
// Seed 004's 20 Hz update (assist/online_learner.h) with D = 12 on a learned
// tree of 10 top-level nodes: ten primitives of 40 to 60 frames (each
// dimension at its own level per primitive, a smooth bump, noise 0.05)
// demonstrated twice before the timing, then further rounds of the same ten.
// Three timings, each an average over single frames (manual time: only the
// Push of the frame measured counts):
//   BM_Update/0 -- a frame that closes no segment (change-point detector,
//                  recognition, window model, prediction);
//   BM_Update/1 -- a frame that closes one (plus the tree insert, the node
//                  retraining, the recognisers and window rebuilt and replayed);
//   BM_Update/2 -- every frame of the demonstrations: the amortised cost.
// Counters: the tree's nodes, top-level nodes and segments at the end; the
// median, 99th percentile and slowest of the frames measured (on BM_Update/0
// the slowest are those whose recognition changes the window triple: the
// window is rebuilt and the predictor replayed); for
// BM_Update/1 insert_us, the time of PrimitiveTree::Insert alone (the closed
// segment inserted again into a copy of the tree, untimed in the manual time).
// bench/assist.sh runs it; informational only, never a test threshold.
//
//   assist_bench [benchmark flags]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "apprentice/assist/online_learner.h"

namespace {

using namespace apprentice;
using apprentice::assist::LearnerOptions;
using apprentice::assist::OnlineLearner;

constexpr int kDims = 12;
constexpr int kKinds = 10;

// `rounds` demonstrations of the ten primitives in order, one per round.
std::vector<FrameMatrix> Rounds(int rounds, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> level(-3, 3), length(40, 60);
  std::normal_distribution<double> noise(0.0, 0.05);
  Eigen::MatrixXd levels(kKinds, kDims);
  for (int k = 0; k < kKinds; ++k) {
    for (int d = 0; d < kDims; ++d) levels(k, d) = level(rng);
  }
  std::vector<FrameMatrix> out;
  for (int r = 0; r < rounds; ++r) {
    std::vector<int> lengths;
    int rows = 0;
    for (int k = 0; k < kKinds; ++k) rows += lengths.emplace_back(length(rng));
    FrameMatrix x(rows, kDims);
    int at = 0;
    for (int k = 0; k < kKinds; ++k) {
      for (int t = 0; t < lengths[k]; ++t, ++at) {
        const double s = static_cast<double>(t) / (lengths[k] - 1);
        for (int d = 0; d < kDims; ++d) {
          x(at, d) = levels(k, d) + 0.3 * std::sin(M_PI * s + 0.4 * d + k) + noise(rng);
        }
      }
    }
    out.push_back(std::move(x));
  }
  return out;
}

LearnerOptions Options() {
  LearnerOptions o;
  o.scale = Eigen::VectorXd::Constant(kDims, 2.0);
  // Repetitions of these primitives lie 16 to 21 nats/frame apart
  // (tests/assist/online_learner_test.cc), different ones far more.
  o.tree.cutoff = 200.0;
  return o;
}

void BM_Update(benchmark::State& state) {
  const int64_t which = state.range(0);
  const std::vector<FrameMatrix> rounds = Rounds(12, 7);
  OnlineLearner learner(Options());
  for (int r = 0; r < 2; ++r) {
    for (Eigen::Index t = 0; t < rounds[r].rows(); ++t) learner.Push(rounds[r].row(t).transpose());
    learner.Flush();
  }
  size_t round = 2;
  Eigen::Index t = 0;
  int64_t frames = 0;
  double insert_seconds = 0.0;
  std::vector<double> times;
  for (auto _ : state) {
    for (;;) {
      if (t == rounds[round].rows()) {
        learner.Flush();
        round = round + 1 == rounds.size() ? 2 : round + 1;
        t = 0;
      }
      const auto start = std::chrono::steady_clock::now();
      const assist::LearnerUpdate u = learner.Push(rounds[round].row(t++).transpose());
      const auto stop = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(u);
      if (which == 2 || (which == 1) == u.closed.has_value()) {
        const double seconds = std::chrono::duration<double>(stop - start).count();
        state.SetIterationTime(seconds);
        times.push_back(seconds);
        if (which == 1) {
          // The tree's share: the same segment inserted again into a copy.
          assist::PrimitiveTree copy = learner.tree();
          const FrameMatrix segment =
              rounds[round].middleRows(u.closed->start, u.closed->end - u.closed->start);
          const auto insert_start = std::chrono::steady_clock::now();
          copy.Insert(ConstFramesView(segment.data(), segment.rows(), segment.cols()));
          insert_seconds +=
              std::chrono::duration<double>(std::chrono::steady_clock::now() - insert_start)
                  .count();
        }
        ++frames;
        break;
      }
    }
  }
  int top_level = 0;
  for (const assist::TreeNode& n : learner.tree().nodes()) top_level += n.parent < 0 ? 1 : 0;
  state.counters["nodes"] = static_cast<double>(learner.tree().nodes().size());
  state.counters["top_level"] = top_level;
  // Order statistics of the frames measured: robust to a loaded machine.
  std::sort(times.begin(), times.end());
  state.counters["median_us"] = 1e6 * times[times.size() / 2];
  state.counters["p99_us"] = 1e6 * times[times.size() * 99 / 100];
  state.counters["max_us"] = 1e6 * times.back();
  if (which == 1) state.counters["insert_us"] = 1e6 * insert_seconds / static_cast<double>(frames);
  state.counters["segments"] = static_cast<double>(learner.tree().num_segments());
  state.SetItemsProcessed(frames);
}

// Fixed iteration counts keep the tree near its size after the training
// rounds (about 40 to 60 segments): 2000 frames, 10 closing frames, 1000 frames.
BENCHMARK(BM_Update)->Arg(0)->Iterations(2000)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update)->Arg(1)->Iterations(10)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update)->Arg(2)->Iterations(1000)->UseManualTime()->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
