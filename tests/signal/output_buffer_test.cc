// SPDX-License-Identifier: Apache-2.0
// The output-buffer overloads of the batch filters: the same bits as the
// returning form, memory reused when the shape is unchanged, and an output
// that overlaps the input refused (the filters read the input while writing).

#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/signal/derivative.h"
#include "apprentice/signal/gaussian.h"
#include "apprentice/signal/median.h"
#include "apprentice/signal/moving_average.h"
#include "apprentice/signal/savgol.h"
#include "signal_test_util.h"
#include "test_util.h"

namespace apprentice::signal {
namespace {

using testing::ExpectIdentical;
using testing::RandomFrames;

// Runs `into(x, out)` twice on inputs of one shape and checks it equals
// `returning(x)` bit for bit and keeps out's memory the second time.
template <class Into, class Returning>
void CheckOverload(Into into, Returning returning, const char* what) {
  const FrameMatrix a = RandomFrames(50, 3, 7, 0.05);
  const FrameMatrix b = RandomFrames(50, 3, 8, 0.05);
  FrameMatrix out;
  into(a, out);
  ExpectIdentical(out, returning(a), what);
  const double* memory = out.data();
  into(b, out);
  ExpectIdentical(out, returning(b), what);
  EXPECT_EQ(out.data(), memory) << what << ": same shape, expected the buffer to be reused";
  // A buffer of another shape is resized.
  const FrameMatrix c = RandomFrames(20, 3, 9);
  into(c, out);
  ExpectIdentical(out, returning(c), what);
}

TEST(OutputBufferTest, MedianEqualsReturningForm) {
  const MedianOptions o{.window = 5, .repeat = 2};
  CheckOverload([&](const FrameMatrix& x, FrameMatrix& out) { MedianFilter(x, o, out); },
                [&](const FrameMatrix& x) { return MedianFilter(x, o); }, "median");
}

TEST(OutputBufferTest, GaussianEqualsReturningForm) {
  const GaussianOptions o{.sigma = 1.5, .mode = EdgeMode::kMirror};
  CheckOverload([&](const FrameMatrix& x, FrameMatrix& out) { GaussianFilter(x, o, out); },
                [&](const FrameMatrix& x) { return GaussianFilter(x, o); }, "gaussian");
}

TEST(OutputBufferTest, MovingAverageEqualsReturningForm) {
  const MovingAverageOptions o{.window = 5};
  CheckOverload([&](const FrameMatrix& x, FrameMatrix& out) { MovingAverageFilter(x, o, out); },
                [&](const FrameMatrix& x) { return MovingAverageFilter(x, o); }, "moving average");
}

TEST(OutputBufferTest, SavgolEqualsReturningForm) {
  const SavgolOptions o{.window = 7, .polyorder = 2};
  CheckOverload([&](const FrameMatrix& x, FrameMatrix& out) { SavgolFilter(x, o, out); },
                [&](const FrameMatrix& x) { return SavgolFilter(x, o); }, "savgol");
}

TEST(OutputBufferTest, GradientEqualsReturningForm) {
  std::vector<double> times;
  for (int t = 0; t < 50; ++t) times.push_back(0.01 * t + 0.001 * (t % 3));
  CheckOverload(
      [&](const FrameMatrix& x, FrameMatrix& out) {
        Gradient(x, std::span<const double>(times).first(static_cast<size_t>(x.rows())), out);
      },
      [&](const FrameMatrix& x) {
        return Gradient(x, std::span<const double>(times).first(static_cast<size_t>(x.rows())));
      },
      "gradient (times)");
  CheckOverload([&](const FrameMatrix& x, FrameMatrix& out) { Gradient(x, 0.02, out); },
                [&](const FrameMatrix& x) { return Gradient(x, 0.02); }, "gradient (spacing)");
}

TEST(OutputBufferTest, OverlappingOutputIsRefused) {
  FrameMatrix x = RandomFrames(30, 2, 3);
  FrameMatrix copy = x;
  APPRENTICE_EXPECT_THROW_WITH(MedianFilter(x, MedianOptions{}, x), InvalidArgument,
                               "expected an output buffer separate from the input");
  APPRENTICE_EXPECT_THROW_WITH(GaussianFilter(x, GaussianOptions{}, x), InvalidArgument,
                               "gaussian filter");
  APPRENTICE_EXPECT_THROW_WITH(Gradient(x, 0.1, x), InvalidArgument, "derivative");
  // A block of the output's own memory counts as overlapping too.
  APPRENTICE_EXPECT_THROW_WITH(
      MovingAverageFilter(x.topRows(10), MovingAverageOptions{.window = 3}, x), InvalidArgument,
      "moving average");
  ExpectIdentical(x, copy, "input left untouched by the refused calls");
}

}  // namespace
}  // namespace apprentice::signal
