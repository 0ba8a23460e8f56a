// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/moving_average.h"
#include "signal_test_util.h"
#include "test_util.h"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace apprentice::signal {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using testing::ExpectIdentical;
using ::testing::HasSubstr;
using testing::kNaN;
using testing::Matches;
using testing::RandomFrames;
using testing::ReadFixture;
using testing::StreamAll;

const std::vector<EdgeMode> kAllModes = {EdgeMode::kReflect, EdgeMode::kNearest, EdgeMode::kMirror,
                                         EdgeMode::kConstant, EdgeMode::kWrap};

TEST(SignalMovingAverage, MatchesScipyUniformFilter1d) {
  const FrameMatrix x = ReadFixture("input.csv");
  for (int k : {1, 3, 7, 15}) {
    // scipy.ndimage.uniform_filter1d(x, k, axis=0)
    EXPECT_TRUE(Matches(MovingAverageFilter(x, {.window = k}),
                        ReadFixture("uniform_k" + std::to_string(k) + "_reflect.csv")))
        << "window " << k;
  }
  for (EdgeMode mode : kAllModes) {
    // scipy.ndimage.uniform_filter1d(x, 5, axis=0, mode=mode, cval=1.5)
    EXPECT_TRUE(Matches(MovingAverageFilter(x, {.window = 5, .mode = mode, .cval = 1.5}),
                        ReadFixture("uniform_k5_" + std::string(ToString(mode)) + ".csv")))
        << ToString(mode);
  }
  const FrameMatrix shortx = ReadFixture("short.csv");
  for (EdgeMode mode : kAllModes) {
    // scipy.ndimage.uniform_filter1d(short, 11, axis=0, mode=mode, cval=0.75)
    EXPECT_TRUE(Matches(MovingAverageFilter(shortx, {.window = 11, .mode = mode, .cval = 0.75}),
                        ReadFixture("short_uniform_k11_" + std::string(ToString(mode)) + ".csv")))
        << ToString(mode);
  }
}

TEST(SignalMovingAverage, NanPolicies) {
  const FrameMatrix x = ReadFixture("nan_input.csv");
  // numpy.nanmean over reflect windows of 5, NaN where the input is NaN.
  EXPECT_TRUE(
      Matches(MovingAverageFilter(x, {.window = 5}), ReadFixture("nan_uniform_k5_ignore.csv")));
  // numpy.mean over reflect windows of 5 (NaN when the window holds one).
  EXPECT_TRUE(Matches(MovingAverageFilter(x, {.window = 5, .nan = NanPolicy::kPropagate}),
                      ReadFixture("nan_uniform_k5_propagate.csv")));
}

TEST(SignalMovingAverage, ConstantWithNanPadAveragesOnlyTheRealFrames) {
  FrameMatrix x(4, 1);
  x << 1.0, 2.0, 3.0, 10.0;
  FrameMatrix y = MovingAverageFilter(x, {.window = 3, .mode = EdgeMode::kConstant, .cval = kNaN});
  EXPECT_EQ(y(0, 0), 1.5);
  EXPECT_EQ(y(1, 0), 2.0);
  EXPECT_EQ(y(3, 0), 6.5);
}

TEST(SignalMovingAverage, StreamingEqualsBatchExactly) {
  for (double nan_fraction : {0.0, 0.1}) {
    for (Eigen::Index frames : {0, 1, 2, 4, 13, 80}) {
      const FrameMatrix x =
          RandomFrames(frames, 3, static_cast<unsigned>(frames + 100), nan_fraction);
      for (int k : {1, 3, 5, 9, 21}) {
        for (EdgeMode mode :
             {EdgeMode::kReflect, EdgeMode::kNearest, EdgeMode::kMirror, EdgeMode::kConstant}) {
          for (NanPolicy nan : {NanPolicy::kIgnore, NanPolicy::kPropagate}) {
            const MovingAverageOptions o{.window = k, .mode = mode, .cval = 0.5, .nan = nan};
            StreamingMovingAverage stream(3, o);
            EXPECT_EQ(stream.latency(), k / 2);
            ExpectIdentical(StreamAll(stream, x), MovingAverageFilter(x, o),
                            "frames " + std::to_string(frames) + " window " + std::to_string(k) +
                                " mode " + std::string(ToString(mode)));
          }
        }
      }
    }
  }
}

TEST(SignalMovingAverage, InvalidOptionsSayWhatWasExpected) {
  const FrameMatrix x = RandomFrames(10, 2, 1);
  EXPECT_EQ(InvalidArgumentMessage([&] { MovingAverageFilter(x, {.window = 2}); }),
            "moving average window: expected an odd integer ≥ 1, found 2");
  EXPECT_THAT(InvalidArgumentMessage([&] { MovingAverageFilter(x, {.mode = EdgeMode::kInterp}); }),
              HasSubstr("moving average edge mode: \"interp\" is only for Savitzky-Golay"));
  EXPECT_THAT(InvalidArgumentMessage([&] { StreamingMovingAverage(2, {.mode = EdgeMode::kWrap}); }),
              HasSubstr("streaming moving average: edge mode \"wrap\""));
  StreamingMovingAverage stream(2);
  EXPECT_EQ(InvalidArgumentMessage([&] { stream.Push(std::vector<double>{}); }),
            "streaming moving average: expected a frame of 2 values, found 0");
}

}  // namespace
}  // namespace apprentice::signal
