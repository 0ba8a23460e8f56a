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
// These three run with LearnerOptions::insert_delay = 0 (the insert inside
// the closing Push). BM_Delayed runs the default delayed insert (K = 4 frames,
// on the learner's worker thread): whole demonstrations per iteration, every
// frame timed, and the medians, 99th percentiles and slowest of the closing
// frames (K frames before a `closed` report), the applying frames (those
// reporting `closed`) and all others as counters; `late` counts the applying
// frames whose worker was not done when their Push began (that Push waits).
// bench/assist.sh runs it; informational only, never a test threshold.
//
//   assist_bench [benchmark flags]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include <time.h>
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
  // The absolute cutoff, as the figures of docs/benchmarks.md were measured.
  o.tree.cutoff = 200.0;
  o.tree.relative_cutoff = 0;
  return o;
}

// CPU time of the calling thread (POSIX CLOCK_THREAD_CPUTIME_ID): a frame's
// own work, without the time the thread was not running.
double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Median, 99th percentile and slowest of `times` (seconds) as counters
// `<name>_median_us`, ... (order statistics: robust to a loaded machine).
void Quantiles(benchmark::State& state, const std::string& name, std::vector<double> times) {
  if (times.empty()) return;
  std::sort(times.begin(), times.end());
  state.counters[name + "_median_us"] = 1e6 * times[times.size() / 2];
  state.counters[name + "_p99_us"] = 1e6 * times[times.size() * 99 / 100];
  state.counters[name + "_max_us"] = 1e6 * times.back();
}

void BM_Update(benchmark::State& state) {
  const int64_t which = state.range(0);
  const std::vector<FrameMatrix> rounds = Rounds(12, 7);
  LearnerOptions options = Options();
  options.insert_delay = 0;
  OnlineLearner learner(options);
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
  Quantiles(state, "frame", std::move(times));
  if (which == 1) state.counters["insert_us"] = 1e6 * insert_seconds / static_cast<double>(frames);
  state.counters["segments"] = static_cast<double>(learner.tree().num_segments());
  state.SetItemsProcessed(frames);
}

void BM_Delayed(benchmark::State& state) {
  const std::vector<FrameMatrix> rounds = Rounds(12, 7);
  OnlineLearner learner(Options());
  const int64_t k = learner.options().insert_delay;
  for (int r = 0; r < 2; ++r) {
    for (Eigen::Index t = 0; t < rounds[r].rows(); ++t) learner.Push(rounds[r].row(t).transpose());
    learner.Flush();
  }
  size_t round = 2;
  std::vector<double> closing, applying, other;
  std::vector<double> closing_cpu, applying_cpu, other_cpu;
  int64_t late = 0;  // Applying frames whose worker was not done yet (the Push waits).
  for (auto _ : state) {
    const FrameMatrix& x = rounds[round];
    round = round + 1 == rounds.size() ? 2 : round + 1;
    std::vector<double> times(static_cast<size_t>(x.rows()));
    std::vector<double> cpu(static_cast<size_t>(x.rows()));
    std::vector<char> kind(static_cast<size_t>(x.rows()), 0);  // 1 closing, 2 applying
    double total = 0.0;
    // From a close (an insert pending) to its applying frame the frames are
    // pushed at 20 Hz, as a live stream gives them: the worker has its K * 50 ms.
    std::optional<std::chrono::steady_clock::time_point> paced;
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      if (paced) {
        *paced += std::chrono::milliseconds(50);
        std::this_thread::sleep_until(*paced);
      }
      const bool waits = learner.insert_pending() && !learner.insert_ready();
      const double cpu_start = ThreadSeconds();
      const auto start = std::chrono::steady_clock::now();
      const assist::LearnerUpdate u = learner.Push(x.row(t).transpose());
      const auto stop = std::chrono::steady_clock::now();
      cpu[static_cast<size_t>(t)] = ThreadSeconds() - cpu_start;
      benchmark::DoNotOptimize(u);
      if (u.closed && waits) ++late;
      times[static_cast<size_t>(t)] = std::chrono::duration<double>(stop - start).count();
      total += times[static_cast<size_t>(t)];
      if (u.closed) {
        kind[static_cast<size_t>(t)] = 2;
        if (t >= k) kind[static_cast<size_t>(t - k)] = 1;
        paced.reset();
      } else if (!paced && learner.insert_pending()) {
        paced = start;
      }
    }
    const auto start = std::chrono::steady_clock::now();
    learner.Flush();
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(total);
    for (size_t t = 0; t < times.size(); ++t) {
      (kind[t] == 1 ? closing : kind[t] == 2 ? applying : other).push_back(times[t]);
      (kind[t] == 1 ? closing_cpu : kind[t] == 2 ? applying_cpu : other_cpu).push_back(cpu[t]);
    }
  }
  state.counters["insert_delay"] = static_cast<double>(k);
  state.counters["closes"] = static_cast<double>(closing.size());
  state.counters["late"] = static_cast<double>(late);
  Quantiles(state, "close", std::move(closing));
  Quantiles(state, "apply", std::move(applying));
  Quantiles(state, "other", std::move(other));
  Quantiles(state, "close_cpu", std::move(closing_cpu));
  Quantiles(state, "apply_cpu", std::move(applying_cpu));
  Quantiles(state, "other_cpu", std::move(other_cpu));
  state.counters["segments"] = static_cast<double>(learner.tree().num_segments());
}

// The machine's own floor for the slowest frame: no learner, the caller's
// thread reads the clock in a loop (gaps between reads are time it did not
// run) while a second thread computes, as the insert worker does during
// BM_Delayed; as long as BM_Delayed's ten demonstrations. On a shared or
// virtual machine its largest gap is what a frame's wall time can lose to
// the scheduler, whatever the frame computes (docs/benchmarks.md).
void BM_Stall(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  double worst = 0.0;
  int64_t stalls = 0;  // Gaps over 1 ms.
  for (auto _ : state) {
    const auto end = Clock::now() + std::chrono::seconds(1);
    std::thread busy([end] {
      volatile double x = 0.0;
      while (Clock::now() < end) x = x + 1.0;
    });
    auto last = Clock::now();
    const auto begin = last;
    while (last < end) {
      const auto now = Clock::now();
      const double gap = std::chrono::duration<double>(now - last).count();
      worst = std::max(worst, gap);
      stalls += gap > 1e-3 ? 1 : 0;
      last = now;
    }
    busy.join();
    state.SetIterationTime(std::chrono::duration<double>(last - begin).count());
  }
  state.counters["gap_max_us"] = 1e6 * worst;
  state.counters["gaps_over_1ms"] = static_cast<double>(stalls);
}

// Fixed iteration counts keep the tree near its size after the training
// rounds (about 40 to 60 segments): 2000 frames, 10 closing frames, 1000 frames.
BENCHMARK(BM_Update)->Arg(0)->Iterations(2000)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update)->Arg(1)->Iterations(10)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update)->Arg(2)->Iterations(1000)->UseManualTime()->Unit(benchmark::kMicrosecond);
// Ten demonstrations (about 100 closes and 5000 frames), whole Flush included.
BENCHMARK(BM_Delayed)->Iterations(10)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Stall)->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
