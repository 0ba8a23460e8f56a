// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/median.h"
#include "signal_test_util.h"
#include "test_util.h"

#include <cmath>
#include <limits>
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

const std::vector<EdgeMode> kStreamableModes = {EdgeMode::kReflect, EdgeMode::kNearest,
                                                EdgeMode::kMirror, EdgeMode::kConstant};
const std::vector<EdgeMode> kAllModes = {EdgeMode::kReflect, EdgeMode::kNearest, EdgeMode::kMirror,
                                         EdgeMode::kConstant, EdgeMode::kWrap};

TEST(SignalMedian, MatchesScipyForEveryWindow) {
  const FrameMatrix x = ReadFixture("input.csv");
  for (int k : {1, 3, 5, 7, 9, 11, 21, 25, 31, 41}) {
    // scipy.ndimage.median_filter(x, size=(k, 1), mode='reflect')
    EXPECT_TRUE(Matches(MedianFilter(x, {.window = k}),
                        ReadFixture("median_k" + std::to_string(k) + "_reflect.csv")))
        << "window " << k;
  }
}

TEST(SignalMedian, MatchesScipyForEveryMode) {
  const FrameMatrix x = ReadFixture("input.csv");
  for (EdgeMode mode : kAllModes) {
    // scipy.ndimage.median_filter(x, size=(7, 1), mode=mode, cval=-0.5)
    EXPECT_TRUE(Matches(MedianFilter(x, {.window = 7, .mode = mode, .cval = -0.5}),
                        ReadFixture("median_k7_" + std::string(ToString(mode)) + ".csv")))
        << ToString(mode);
  }
}

TEST(SignalMedian, RepeatMatchesScipyAppliedTwice) {
  // scipy.ndimage.median_filter(scipy.ndimage.median_filter(x, size=(7, 1)), size=(7, 1))
  EXPECT_TRUE(Matches(MedianFilter(ReadFixture("input.csv"), {.window = 7, .repeat = 2}),
                      ReadFixture("median_k7_reflect_repeat2.csv")));
}

TEST(SignalMedian, WindowLongerThanTheSeriesExtendsPeriodicallyLikeScipy) {
  const FrameMatrix shortx = ReadFixture("short.csv");  // 5 frames
  for (EdgeMode mode : kAllModes) {
    // scipy.ndimage.median_filter(short, size=(13, 1), mode=mode, cval=0.75)
    EXPECT_TRUE(Matches(MedianFilter(shortx, {.window = 13, .mode = mode, .cval = 0.75}),
                        ReadFixture("short_median_k13_" + std::string(ToString(mode)) + ".csv")))
        << ToString(mode);
  }
}

TEST(SignalMedian, NanIgnoredInTheWindowAndKeptWhereMissing) {
  const FrameMatrix x = ReadFixture("nan_input.csv");
  // numpy.nanmedian over reflect windows of 5, NaN where the input is NaN.
  EXPECT_TRUE(Matches(MedianFilter(x, {.window = 5, .nan = NanPolicy::kIgnore}),
                      ReadFixture("nan_median_k5_ignore.csv")));
  // numpy.median over reflect windows of 5: NaN whenever the window holds one.
  EXPECT_TRUE(Matches(MedianFilter(x, {.window = 5, .nan = NanPolicy::kPropagate}),
                      ReadFixture("nan_median_k5_propagate.csv")));
}

TEST(SignalMedian, EvenCountOfValuesGivesTheMeanOfTheMiddleTwo) {
  FrameMatrix x(3, 1);
  x << 1.0, kNaN, 4.0;
  // Frame 0 (reflect): window [1, 1, NaN] -> 1; frame 2: [NaN, 4, 4] -> 4.
  FrameMatrix y = MedianFilter(x, {.window = 3});
  EXPECT_EQ(y(0, 0), 1.0);
  EXPECT_TRUE(std::isnan(y(1, 0)));
  EXPECT_EQ(y(2, 0), 4.0);
  FrameMatrix z(4, 1);
  z << 1.0, 2.0, kNaN, 8.0;
  // Frame 1 with window 3: [1, 2, NaN] -> mean of 1 and 2.
  EXPECT_EQ(MedianFilter(z, {.window = 3})(1, 0), 1.5);
}

TEST(SignalMedian, RemovesIsolatedSpikes) {
  FrameMatrix x = FrameMatrix::Zero(30, 2);
  x(10, 0) = 100.0;
  x(20, 1) = -50.0;
  x(21, 1) = -50.0;  // two in a row: still under half of a window of 7
  EXPECT_EQ(MedianFilter(x, {.window = 7, .repeat = 2}), FrameMatrix::Zero(30, 2));
}

TEST(SignalMedian, KeepsTheTimeAxisAndChannelsOfASeries) {
  FrameMatrix x = RandomFrames(12, 2, 3);
  auto ts = TimeSeries::WithTimestamps(x, {{"a", "m"}, {"b", ""}},
                                       {0, 0.1, 0.3, 0.4, 0.5, 0.7, 0.8, 1, 1.1, 1.2, 1.5, 1.6});
  TimeSeries y = MedianFilter(ts, {.window = 5});
  EXPECT_EQ(y.channels(), ts.channels());
  EXPECT_EQ(y.timestamps(), ts.timestamps());
  EXPECT_EQ(y.frames(), MedianFilter(x, {.window = 5}));
  auto rated = TimeSeries::WithRate(x, {{"a", ""}, {"b", ""}}, 50.0, 2.0);
  TimeSeries z = MedianFilter(rated, {.window = 3});
  EXPECT_EQ(z.rate_hz(), 50.0);
  EXPECT_EQ(z.start_time(), 2.0);
}

TEST(SignalMedian, EmptyAndSingleFrameInputs) {
  EXPECT_EQ(MedianFilter(FrameMatrix(0, 3)).rows(), 0);
  FrameMatrix one(1, 2);
  one << 3.0, -1.0;
  EXPECT_EQ(MedianFilter(one, {.window = 9}), one);
  EXPECT_EQ(MedianFilter(FrameMatrix(4, 0)).cols(), 0);
}

TEST(SignalMedian, StreamingEqualsBatchExactly) {
  int cases = 0;
  for (double nan_fraction : {0.0, 0.15}) {
    for (Eigen::Index frames : {0, 1, 2, 3, 6, 17, 97}) {
      const FrameMatrix x =
          RandomFrames(frames, 5, static_cast<unsigned>(frames * 7 + 1), nan_fraction);
      for (int k : {1, 3, 5, 7, 9, 13, 33, 35, 41}) {
        for (int repeat : {1, 2, 3}) {
          for (EdgeMode mode : kStreamableModes) {
            for (NanPolicy nan : {NanPolicy::kIgnore, NanPolicy::kPropagate}) {
              for (double cval : {0.25, kNaN}) {
                if (mode != EdgeMode::kConstant && !std::isnan(cval)) continue;
                const MedianOptions o{
                    .window = k, .repeat = repeat, .mode = mode, .cval = cval, .nan = nan};
                StreamingMedian stream(5, o);
                EXPECT_EQ(stream.latency(), repeat * (k / 2));
                ExpectIdentical(StreamAll(stream, x), MedianFilter(x, o),
                                "frames " + std::to_string(frames) + " window " +
                                    std::to_string(k) + " repeat " + std::to_string(repeat) +
                                    " mode " + std::string(ToString(mode)) + " nan " +
                                    std::string(ToString(nan)));
                ++cases;
              }
            }
          }
        }
      }
    }
  }
  EXPECT_GT(cases, 1000);
}

TEST(SignalMedian, FlushResetsForTheNextSequence) {
  const FrameMatrix a = RandomFrames(40, 3, 1), b = RandomFrames(25, 3, 2);
  StreamingMedian stream(3, {.window = 7, .repeat = 2});
  ExpectIdentical(StreamAll(stream, a), MedianFilter(a, {.window = 7, .repeat = 2}), "first");
  ExpectIdentical(StreamAll(stream, b), MedianFilter(b, {.window = 7, .repeat = 2}), "second");
  // Reset drops a half-pushed sequence.
  for (Eigen::Index t = 0; t < 10; ++t) stream.Push({a.row(t).data(), 3});
  stream.Reset();
  ExpectIdentical(StreamAll(stream, b), MedianFilter(b, {.window = 7, .repeat = 2}), "reset");
}

TEST(SignalMedian, InvalidOptionsSayWhatWasExpected) {
  const FrameMatrix x = RandomFrames(10, 2, 1);
  EXPECT_EQ(InvalidArgumentMessage([&] { MedianFilter(x, {.window = 4}); }),
            "median window: expected an odd integer ≥ 1, found 4");
  EXPECT_EQ(InvalidArgumentMessage([&] { MedianFilter(x, {.window = 0}); }),
            "median window: expected an odd integer ≥ 1, found 0");
  EXPECT_EQ(InvalidArgumentMessage([&] { MedianFilter(x, {.window = -3}); }),
            "median window: expected an odd integer ≥ 1, found -3");
  EXPECT_EQ(InvalidArgumentMessage([&] { MedianFilter(x, {.repeat = 0}); }),
            "median repeat: expected an integer ≥ 1, found 0");
  EXPECT_THAT(InvalidArgumentMessage([&] { MedianFilter(x, {.mode = EdgeMode::kInterp}); }),
              HasSubstr("median edge mode: \"interp\" is only for Savitzky-Golay"));
  EXPECT_EQ(InvalidArgumentMessage(
                [&] { MedianFilter(x, {.cval = std::numeric_limits<double>::infinity()}); }),
            "median cval: expected a finite number or NaN, found inf");
  EXPECT_EQ(InvalidArgumentMessage([&] { StreamingMedian(2, {.mode = EdgeMode::kWrap}); }),
            "streaming median: edge mode \"wrap\" reads the end of a sequence before its start, "
            "so it cannot be streamed; expected reflect, nearest, mirror or constant");
  EXPECT_EQ(InvalidArgumentMessage([&] { StreamingMedian(-1); }),
            "streaming median: expected a channel count ≥ 0, found -1");
  StreamingMedian stream(2);
  const std::vector<double> frame = {1.0, 2.0, 3.0};
  EXPECT_EQ(InvalidArgumentMessage([&] { stream.Push(frame); }),
            "streaming median: expected a frame of 2 values, found 3");
}

}  // namespace
}  // namespace apprentice::signal
