// SPDX-License-Identifier: Apache-2.0
// Tests of the one parallel loop (core/parallel.h): every job writes its own
// slot and the slots are the same for any thread count, the exception of the
// lowest index is rethrown after all jobs ran, and progress is reported on
// the calling thread only, increasing, ending with the job count;
// ParallelForOrdered consumes every result once, in index order.

#include "apprentice/core/parallel.h"

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace apprentice {
namespace {

// A job whose cost varies with its index, so a dynamic schedule reorders.
double Job(int64_t i) {
  double sum = 0.0;
  for (int64_t k = 0; k < (i % 7) * 2000; ++k) sum += std::sin(static_cast<double>(k + i));
  return sum + static_cast<double>(i);
}

TEST(ParallelFor, SlotsAreTheSameForAnyThreadCount) {
  const int64_t n = 257;
  std::vector<double> expected(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) expected[static_cast<size_t>(i)] = Job(i);
  for (int threads : {0, 1, 2, 3, 8}) {
    std::vector<double> slots(static_cast<size_t>(n), -1.0);
    std::vector<std::atomic<int>> runs(static_cast<size_t>(n));
    ParallelFor(n, threads, [&](int64_t i) {
      slots[static_cast<size_t>(i)] = Job(i);
      ++runs[static_cast<size_t>(i)];
    });
    EXPECT_EQ(slots, expected) << threads << " threads";  // bit for bit
    for (int64_t i = 0; i < n; ++i) EXPECT_EQ(runs[static_cast<size_t>(i)].load(), 1) << i;
  }
}

TEST(ParallelFor, RethrowsTheLowestIndexAfterRunningEveryJob) {
  for (int threads : {1, 4}) {
    std::atomic<int> ran{0};
    try {
      ParallelFor(50, threads, [&](int64_t i) {
        ++ran;
        if (i == 41 || i == 17 || i == 30) throw std::runtime_error("job " + std::to_string(i));
      });
      FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "job 17") << threads << " threads";
    }
    EXPECT_EQ(ran.load(), 50) << threads << " threads";
  }
}

TEST(ParallelForOrdered, ConsumesEveryResultOnceInIndexOrderForAnyThreadCount) {
  // A sum reduced in index order: the same bits for any thread count (the
  // sum of these values depends on its order), every index once, one
  // consume at a time, and few results alive beyond their turn.
  const int64_t n = 301;
  double expected = 0.0;
  for (int64_t i = 0; i < n; ++i) expected += Job(i) * 1e-3;
  for (int threads : {0, 1, 2, 3, 8}) {
    std::vector<int64_t> order;
    std::atomic<int> inside{0}, alive{0}, most_alive{0};
    double sum = 0.0;
    ParallelForOrdered(
        n, threads,
        [&](int64_t i) {
          const int now = ++alive;
          int seen = most_alive.load();
          while (now > seen && !most_alive.compare_exchange_weak(seen, now)) {
          }
          return Job(i) * 1e-3;
        },
        [&](int64_t i, double value) {
          EXPECT_EQ(++inside, 1);
          order.push_back(i);
          sum += value;
          --alive;
          --inside;
        });
    EXPECT_EQ(sum, expected) << threads << " threads";  // bit for bit
    ASSERT_EQ(order.size(), static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) EXPECT_EQ(order[static_cast<size_t>(i)], i);
    if (threads == 1) {
      EXPECT_EQ(most_alive.load(), 1);  // each consumed before the next runs
    }
  }
}

TEST(ParallelForOrdered, StopsConsumingAtTheFirstFailureAndRethrowsIt) {
  for (int threads : {1, 4}) {
    std::vector<int64_t> consumed;
    try {
      ParallelForOrdered(
          40, threads,
          [&](int64_t i) {
            if (i == 23 || i == 11) throw std::runtime_error("job " + std::to_string(i));
            return i;
          },
          [&](int64_t, int64_t value) { consumed.push_back(value); });
      FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "job 11") << threads << " threads";
    }
    ASSERT_EQ(consumed.size(), 11u) << threads << " threads";
    for (int64_t i = 0; i < 11; ++i) EXPECT_EQ(consumed[static_cast<size_t>(i)], i);
  }
}

TEST(ParallelFor, ProgressOnTheCallingThreadOnlyAndIncreasing) {
  const std::thread::id caller = std::this_thread::get_id();
  for (int threads : {1, 2, 4}) {
    for (int64_t n : {int64_t{1}, int64_t{2}, int64_t{97}}) {
      std::vector<int64_t> calls;
      bool elsewhere = false;
      ParallelFor(
          n, threads, [&](int64_t i) { (void)Job(i); },
          [&](int64_t done) {
            if (std::this_thread::get_id() != caller) elsewhere = true;
            calls.push_back(done);  // safe only because it runs on one thread
          });
      EXPECT_FALSE(elsewhere) << threads << " threads, n = " << n;
      ASSERT_FALSE(calls.empty());
      EXPECT_EQ(calls.back(), n);
      for (size_t k = 1; k < calls.size(); ++k) EXPECT_GT(calls[k], calls[k - 1]);
      EXPECT_GE(calls.front(), 1);
    }
  }
  // No jobs: no call.
  int none = 0;
  ParallelFor(
      0, 2, [](int64_t) {}, [&](int64_t) { ++none; });
  EXPECT_EQ(none, 0);
}

class CountingReporter : public Reporter {
 public:
  void Log(LogLevel, std::string_view) override {}
  void Progress(std::string_view task, int64_t done, int64_t total) override {
    last_task = std::string(task);
    last_done = done;
    last_total = total;
    ++calls;
  }
  std::string last_task;
  int64_t last_done = 0, last_total = 0;
  int calls = 0;
};

TEST(ProgressOf, ForwardsToTheReporterOrNowhere) {
  CountingReporter reporter;
  ParallelFor(
      10, 2, [](int64_t) {}, ProgressOf(&reporter, "fold", 10));
  EXPECT_EQ(reporter.last_task, "fold");
  EXPECT_EQ(reporter.last_done, 10);
  EXPECT_EQ(reporter.last_total, 10);
  EXPECT_GE(reporter.calls, 1);
  ParallelFor(
      10, 2, [](int64_t) {}, ProgressOf(nullptr, "fold", 10));  // silent
}

}  // namespace
}  // namespace apprentice
