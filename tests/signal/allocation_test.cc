// SPDX-License-Identifier: Apache-2.0
// The streaming filters allocate nothing per frame after construction: this
// file replaces the global operator new of the test program with a counting
// one (std::vector, which holds every streaming buffer, allocates through it).
// Sanitizer builds keep their own allocator, and the test is skipped there.

#include <atomic>
#include <cstdlib>
#include <new>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "apprentice/signal/derivative.h"
#include "apprentice/signal/gaussian.h"
#include "apprentice/signal/median.h"
#include "apprentice/signal/moving_average.h"
#include "apprentice/signal/savgol.h"
#include "signal_test_util.h"

#if defined(__SANITIZE_ADDRESS__)
#define APPRENTICE_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define APPRENTICE_TEST_SANITIZED 1
#endif
#endif

#ifndef APPRENTICE_TEST_SANITIZED
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace apprentice::signal {
namespace {

using testing::RandomFrames;

// Allocations made by pushing all of `x` and flushing, twice (the second
// sequence reuses the buffers of the first).
template <class Streaming, class PushFn>
long AllocationsWhileStreaming(Streaming& filter, const FrameMatrix& x, PushFn push) {
#ifdef APPRENTICE_TEST_SANITIZED
  (void)filter;
  (void)x;
  (void)push;
  return 0;
#else
  const long before = g_allocations.load();
  for (int round = 0; round < 2; ++round) {
    for (Eigen::Index t = 0; t < x.rows(); ++t) push(filter, t);
    filter.Flush();
  }
  return g_allocations.load() - before;
#endif
}

TEST(SignalStreaming, NoAllocationPerFrame) {
#ifdef APPRENTICE_TEST_SANITIZED
  GTEST_SKIP() << "the sanitizer's allocator cannot be counted";
#endif
  const FrameMatrix x = RandomFrames(300, 12, 5, 0.05);
  auto push = [&](auto& f, Eigen::Index t) {
    f.Push(std::span<const double>(x.row(t).data(), 12));
  };
  StreamingMedian median(12, {.window = 7, .repeat = 2});
  EXPECT_EQ(AllocationsWhileStreaming(median, x, push), 0);
  StreamingMedian long_median(12, {.window = 45});  // the selection (non-network) path
  EXPECT_EQ(AllocationsWhileStreaming(long_median, x, push), 0);
  StreamingGaussian gaussian(12, {.sigma = 2.0});
  EXPECT_EQ(AllocationsWhileStreaming(gaussian, x, push), 0);
  StreamingMovingAverage average(12, {.window = 5});
  EXPECT_EQ(AllocationsWhileStreaming(average, x, push), 0);
  StreamingSavgol savgol(12, {.window = 9, .polyorder = 3});
  EXPECT_EQ(AllocationsWhileStreaming(savgol, x, push), 0);
  for (int order : {1, 2}) {
    StreamingDerivative derivative(12, {.order = order});
    EXPECT_EQ(AllocationsWhileStreaming(derivative, x,
                                        [&](StreamingDerivative& d, Eigen::Index t) {
                                          d.Push(0.01 * static_cast<double>(t),
                                                 std::span<const double>(x.row(t).data(), 12));
                                        }),
              0);
  }
}

}  // namespace
}  // namespace apprentice::signal
