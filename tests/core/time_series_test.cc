// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/time_series.h"
#include "test_util.h"

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"

namespace apprentice {
namespace {

using apprentice::testing::InvalidArgumentMessage;

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Tx2 frames with x(t, c) = 10 t + c, so every value names its position.
FrameMatrix Ramp(Eigen::Index frames, Eigen::Index channels = 2) {
  FrameMatrix x(frames, channels);
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index c = 0; c < channels; ++c)
      x(t, c) = 10.0 * static_cast<double>(t) + static_cast<double>(c);
  }
  return x;
}

std::vector<Channel> TwoChannels() { return {{"bend", "deg"}, {"press", "N"}}; }
std::vector<Channel> ThreeChannels() { return {{"a", ""}, {"b", "m"}, {"c", "N"}}; }

// ---------------------------------------------------------------------------
// Factory errors.

TEST(TimeSeriesFactoryTest, RejectsEmptyChannelName) {
  for (bool with_rate : {true, false}) {
    SCOPED_TRACE(with_rate ? "WithRate" : "WithTimestamps");
    std::string message = InvalidArgumentMessage([&] {
      std::vector<Channel> channels = {{"bend", ""}, {"", "N"}};
      if (with_rate) {
        TimeSeries::WithRate(Ramp(2), channels, 30.0);
      } else {
        TimeSeries::WithTimestamps(Ramp(2), channels, {0.0, 0.1});
      }
    });
    EXPECT_THAT(message, HasSubstr("channel 1 has an empty name"));
  }
}

TEST(TimeSeriesFactoryTest, RejectsDuplicateChannelName) {
  for (bool with_rate : {true, false}) {
    SCOPED_TRACE(with_rate ? "WithRate" : "WithTimestamps");
    std::string message = InvalidArgumentMessage([&] {
      std::vector<Channel> channels = {{"bend", "deg"}, {"bend", "N"}};
      if (with_rate) {
        TimeSeries::WithRate(Ramp(2), channels, 30.0);
      } else {
        TimeSeries::WithTimestamps(Ramp(2), channels, {0.0, 0.1});
      }
    });
    EXPECT_THAT(message, HasSubstr("channel name \"bend\" appears twice"));
  }
}

TEST(TimeSeriesFactoryTest, RejectsChannelCountOtherThanColumnCount) {
  EXPECT_THAT(
      InvalidArgumentMessage([] { TimeSeries::WithRate(Ramp(4, 2), ThreeChannels(), 30.0); }),
      HasSubstr("3 channel names for 2 columns"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                TimeSeries::WithTimestamps(Ramp(2, 3), TwoChannels(), {0.0, 1.0});
              }),
              HasSubstr("2 channel names for 3 columns"));
}

TEST(TimeSeriesFactoryTest, RejectsTimestampCountOtherThanFrameCount) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, 0.1});
              }),
              HasSubstr("2 timestamps for 3 frames"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                TimeSeries::WithTimestamps(Ramp(1), TwoChannels(), {0.0, 0.1});
              }),
              HasSubstr("2 timestamps for 1 frames"));
}

TEST(TimeSeriesFactoryTest, RejectsNonPositiveOrNonFiniteRate) {
  EXPECT_THAT(InvalidArgumentMessage([] { TimeSeries::WithRate(Ramp(2), TwoChannels(), 0.0); }),
              HasSubstr("sample rate 0 Hz, expected a positive finite rate"));
  EXPECT_THAT(InvalidArgumentMessage([] { TimeSeries::WithRate(Ramp(2), TwoChannels(), -30.0); }),
              HasSubstr("sample rate -30 Hz, expected a positive finite rate"));
  EXPECT_THAT(InvalidArgumentMessage([] { TimeSeries::WithRate(Ramp(2), TwoChannels(), kNaN); }),
              HasSubstr("sample rate nan Hz, expected a positive finite rate"));
  EXPECT_THAT(InvalidArgumentMessage([] { TimeSeries::WithRate(Ramp(2), TwoChannels(), kInf); }),
              HasSubstr("sample rate inf Hz, expected a positive finite rate"));
}

TEST(TimeSeriesFactoryTest, RejectsNonFiniteStartTime) {
  EXPECT_THAT(
      InvalidArgumentMessage([] { TimeSeries::WithRate(Ramp(2), TwoChannels(), 30.0, kNaN); }),
      HasSubstr("start time is not finite"));
  EXPECT_THAT(
      InvalidArgumentMessage([] { TimeSeries::WithRate(Ramp(2), TwoChannels(), 30.0, -kInf); }),
      HasSubstr("start time is not finite"));
}

TEST(TimeSeriesFactoryTest, RejectsNonFiniteTimestamps) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, kNaN, 0.2});
              }),
              HasSubstr("timestamp of frame 1 is not finite"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, 0.1, kInf});
              }),
              HasSubstr("timestamp of frame 2 is not finite"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                TimeSeries::WithTimestamps(Ramp(2), TwoChannels(), {-kInf, 0.1});
              }),
              HasSubstr("timestamp of frame 0 is not finite"));
}

TEST(TimeSeriesFactoryTest, RejectsNonIncreasingTimestamps) {
  // Equal neighbours are not strictly increasing.
  EXPECT_THAT(
      InvalidArgumentMessage([] {
        TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, 0.5, 0.5});
      }),
      HasSubstr("timestamp of frame 2 is 0.5 after 0.5, expected strictly increasing times"));
  EXPECT_THAT(
      InvalidArgumentMessage([] {
        TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {1.0, 0.25, 2.0});
      }),
      HasSubstr("timestamp of frame 1 is 0.25 after 1, expected strictly increasing times"));
}

TEST(TimeSeriesFactoryTest, AcceptsEmptySeries) {
  TimeSeries r = TimeSeries::WithRate(FrameMatrix(0, 2), TwoChannels(), 30.0, 2.0);
  EXPECT_EQ(r.num_frames(), 0);
  EXPECT_EQ(r.num_channels(), 2);
  EXPECT_EQ(r.start_time(), 2.0);
  EXPECT_EQ(r.end_time(), 2.0);  // 2 + 0/30
  TimeSeries t = TimeSeries::WithTimestamps(FrameMatrix(0, 2), TwoChannels(), {});
  EXPECT_EQ(t.num_frames(), 0);
  EXPECT_EQ(t.start_time(), 0.0);
  EXPECT_EQ(t.end_time(), 0.0);
  EXPECT_EQ(t.FrameAtOrAfter(-1.0), 0);
}

// ---------------------------------------------------------------------------
// Accessors and times.

TEST(TimeSeriesTest, KeepsFramesChannelsAndRate) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(4), TwoChannels(), 30.0);
  EXPECT_EQ(ts.num_frames(), 4);
  EXPECT_EQ(ts.num_channels(), 2);
  EXPECT_EQ(ts.frames(), Ramp(4));
  EXPECT_EQ(ts.channels(), TwoChannels());
  ASSERT_TRUE(ts.rate_hz().has_value());
  EXPECT_EQ(*ts.rate_hz(), 30.0);
  EXPECT_FALSE(ts.has_timestamps());
  EXPECT_TRUE(ts.timestamps().empty());
  EXPECT_EQ(ts.FindChannel("press"), 1);
  EXPECT_EQ(ts.FindChannel("nope"), std::nullopt);
  EXPECT_EQ(ts.ChannelIndex("bend"), 0);
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.ChannelIndex("flex"); }),
              HasSubstr("no channel named \"flex\", expected one of: bend, press"));
}

TEST(TimeSeriesTest, RateSeriesTimesAreStartPlusFrameOverRate) {
  // Rate 30 Hz, 4 frames: frame t at t/30, end at 4/30.
  TimeSeries ts = TimeSeries::WithRate(Ramp(4), TwoChannels(), 30.0);
  EXPECT_EQ(ts.start_time(), 0.0);
  for (int64_t t = 0; t < 4; ++t) EXPECT_DOUBLE_EQ(ts.Time(t), static_cast<double>(t) / 30.0) << t;
  EXPECT_DOUBLE_EQ(ts.end_time(), 4.0 / 30.0);
  EXPECT_EQ(ts.Time(4), ts.end_time());  // Time(T) is end_time().
  EXPECT_DOUBLE_EQ(ts.duration(), 4.0 / 30.0);

  // With a start time of 1.5 s every time shifts by 1.5; the duration does not.
  TimeSeries shifted = TimeSeries::WithRate(Ramp(4), TwoChannels(), 30.0, 1.5);
  EXPECT_EQ(shifted.start_time(), 1.5);
  EXPECT_DOUBLE_EQ(shifted.Time(2), 1.5 + 2.0 / 30.0);
  EXPECT_DOUBLE_EQ(shifted.end_time(), 1.5 + 4.0 / 30.0);
  EXPECT_NEAR(shifted.duration(), 4.0 / 30.0, 1e-15);
}

TEST(TimeSeriesTest, TimestampSeriesEndsOneMeanSpacingAfterTheLastFrame) {
  // {0, 0.1, 0.3}: mean spacing (0.3 - 0) / 2 = 0.15, so end = 0.3 + 0.15 = 0.45.
  TimeSeries ts = TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, 0.1, 0.3});
  EXPECT_TRUE(ts.has_timestamps());
  EXPECT_EQ(ts.rate_hz(), std::nullopt);
  EXPECT_EQ(ts.timestamps(), (std::vector<double>{0.0, 0.1, 0.3}));
  EXPECT_EQ(ts.start_time(), 0.0);
  EXPECT_EQ(ts.Time(0), 0.0);
  EXPECT_EQ(ts.Time(1), 0.1);
  EXPECT_EQ(ts.Time(2), 0.3);
  EXPECT_DOUBLE_EQ(ts.end_time(), 0.45);
  EXPECT_EQ(ts.Time(3), ts.end_time());
  EXPECT_DOUBLE_EQ(ts.duration(), 0.45);

  // {2, 2.5, 4}: start 2, spacing (4 - 2) / 2 = 1, end 5, duration 3 (all exact in binary).
  TimeSeries late = TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {2.0, 2.5, 4.0});
  EXPECT_EQ(late.start_time(), 2.0);
  EXPECT_EQ(late.end_time(), 5.0);
  EXPECT_EQ(late.duration(), 3.0);
}

TEST(TimeSeriesTest, SingleFrameTimestampSeriesEndsWhereItStarts) {
  TimeSeries ts = TimeSeries::WithTimestamps(Ramp(1), TwoChannels(), {7.25});
  EXPECT_EQ(ts.start_time(), 7.25);
  EXPECT_EQ(ts.end_time(), 7.25);
  EXPECT_EQ(ts.duration(), 0.0);
  EXPECT_EQ(ts.Time(1), 7.25);
}

TEST(TimeSeriesTest, TimeRejectsFramesOutsideZeroToT) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(4), TwoChannels(), 30.0);
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.Time(5); }), HasSubstr("frame 5 outside [0, 4]"));
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.Time(-1); }), HasSubstr("frame -1 outside [0, 4]"));
}

// ---------------------------------------------------------------------------
// FrameAtOrAfter.

// The contract, by brute force: the first t in [0, T) with Time(t) >= s, else T.
int64_t FirstFrameAtOrAfter(const TimeSeries& ts, double seconds) {
  for (int64_t t = 0; t < ts.num_frames(); ++t) {
    if (ts.Time(t) >= seconds) return t;
  }
  return ts.num_frames();
}

TEST(TimeSeriesFrameAtOrAfterTest, RateSeriesAtExactFrameTimes) {
  // At 10 Hz frame t is at t/10.0; asking for exactly that time gives t.
  TimeSeries ts = TimeSeries::WithRate(Ramp(5), TwoChannels(), 10.0);
  for (int64_t t = 0; t < 5; ++t) EXPECT_EQ(ts.FrameAtOrAfter(ts.Time(t)), t) << t;
  // The literals are the same doubles as t/10.0 (both correctly rounded).
  EXPECT_EQ(ts.FrameAtOrAfter(0.0), 0);
  EXPECT_EQ(ts.FrameAtOrAfter(0.3), 3);
  EXPECT_EQ(ts.FrameAtOrAfter(0.4), 4);
  // Every frame time at 30 Hz, where t/30 is inexact for most t.
  TimeSeries fast = TimeSeries::WithRate(Ramp(100), TwoChannels(), 30.0, 0.7);
  for (int64_t t = 0; t < 100; ++t) EXPECT_EQ(fast.FrameAtOrAfter(fast.Time(t)), t) << t;
}

TEST(TimeSeriesFrameAtOrAfterTest, RateSeriesBetweenFrames) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(5), TwoChannels(), 10.0);
  EXPECT_EQ(ts.FrameAtOrAfter(0.05), 1);  // between 0 and 0.1
  EXPECT_EQ(ts.FrameAtOrAfter(0.21), 3);  // between 0.2 and 0.3
  EXPECT_EQ(ts.FrameAtOrAfter(-3.0), 0);  // before the start
  EXPECT_EQ(ts.FrameAtOrAfter(0.41), 5);  // after the last frame: T
  EXPECT_EQ(ts.FrameAtOrAfter(100.0), 5);
  // One ulp either side of a frame time.
  const double t2 = ts.Time(2);
  EXPECT_EQ(ts.FrameAtOrAfter(std::nextafter(t2, kInf)), 3);
  EXPECT_EQ(ts.FrameAtOrAfter(std::nextafter(t2, -kInf)), 2);

  TimeSeries shifted = TimeSeries::WithRate(Ramp(5), TwoChannels(), 10.0, 2.0);
  EXPECT_EQ(shifted.FrameAtOrAfter(2.15), 2);  // Time(1) = 2.1 < 2.15 <= Time(2) = 2.2
  EXPECT_EQ(shifted.FrameAtOrAfter(1.0), 0);
}

TEST(TimeSeriesFrameAtOrAfterTest, RateSeriesRoundingCases) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(5), TwoChannels(), 10.0);
  // 0.1 * 3 is 0.30000000000000004, one ulp above Time(3) = 3 / 10.0 =
  // 0.29999999999999998890: frame 3 is *before* it, so the first frame at or
  // after it is 4 (a naive ceil(s * rate) would say 4 too, but
  // ceil(s * rate - 1e-9) says 3 and must be corrected).
  ASSERT_GT(0.1 * 3, ts.Time(3));
  EXPECT_EQ(ts.FrameAtOrAfter(0.1 * 3), 4);
  // Repeated sums of 0.1 drift above and below the exact frame times k / 10;
  // check a long 10 Hz series against the contract at each of them.
  TimeSeries long_ts = TimeSeries::WithRate(Ramp(200), TwoChannels(), 10.0);
  double s = 0.0;
  for (int k = 0; k <= 210; ++k, s += 0.1) {
    EXPECT_EQ(long_ts.FrameAtOrAfter(s), FirstFrameAtOrAfter(long_ts, s)) << "s = " << s;
  }
  // And at k * 0.1 (a different rounding of the same decimal times).
  for (int k = 0; k <= 210; ++k) {
    const double sk = static_cast<double>(k) * 0.1;
    EXPECT_EQ(long_ts.FrameAtOrAfter(sk), FirstFrameAtOrAfter(long_ts, sk)) << "s = " << sk;
  }
}

TEST(TimeSeriesFrameAtOrAfterTest, TimestampSeries) {
  TimeSeries ts = TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, 0.1, 0.3});
  EXPECT_EQ(ts.FrameAtOrAfter(-1.0), 0);
  EXPECT_EQ(ts.FrameAtOrAfter(0.0), 0);
  EXPECT_EQ(ts.FrameAtOrAfter(0.05), 1);
  EXPECT_EQ(ts.FrameAtOrAfter(0.1), 1);
  EXPECT_EQ(ts.FrameAtOrAfter(0.2), 2);
  EXPECT_EQ(ts.FrameAtOrAfter(0.3), 2);
  EXPECT_EQ(ts.FrameAtOrAfter(0.31), 3);  // past the last frame: T
  // 0.1 * 3 = 0.30000000000000004 > 0.3, the stored time of frame 2.
  EXPECT_EQ(ts.FrameAtOrAfter(0.1 * 3), 3);
}

TEST(TimeSeriesFrameAtOrAfterTest, InfiniteSeconds) {
  TimeSeries rate = TimeSeries::WithRate(Ramp(5), TwoChannels(), 10.0);
  TimeSeries stamps = TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, 0.1, 0.3});
  EXPECT_EQ(rate.FrameAtOrAfter(-kInf), 0);
  EXPECT_EQ(rate.FrameAtOrAfter(kInf), 5);
  EXPECT_EQ(stamps.FrameAtOrAfter(-kInf), 0);
  EXPECT_EQ(stamps.FrameAtOrAfter(kInf), 3);
}

// No frame time is >= NaN, so by the contract ("T when none is") the answer is
// T, as the brute-force reading of the contract says.
TEST(TimeSeriesFrameAtOrAfterTest, NaNSecondsInRateSeries) {
  TimeSeries rate = TimeSeries::WithRate(Ramp(5), TwoChannels(), 10.0);
  ASSERT_EQ(FirstFrameAtOrAfter(rate, kNaN), 5);
  // Must not convert ceil(NaN) to int64_t (undefined behaviour) on the way.
  int64_t frame = -1;
  try {
    frame = rate.FrameAtOrAfter(kNaN);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "FrameAtOrAfter(NaN) threw: " << e.what();
  }
  EXPECT_EQ(frame, 5);
}

TEST(TimeSeriesFrameAtOrAfterTest, NaNSecondsInTimestampSeries) {
  TimeSeries stamps = TimeSeries::WithTimestamps(Ramp(3), TwoChannels(), {0.0, 0.1, 0.3});
  ASSERT_EQ(FirstFrameAtOrAfter(stamps, kNaN), 3);
  EXPECT_EQ(stamps.FrameAtOrAfter(kNaN), 3);
}

// ---------------------------------------------------------------------------
// Views and slices.

TEST(TimeSeriesViewTest, FramesIsAViewSharingMemory) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(4, 3), ThreeChannels(), 30.0);
  auto view = ts.Frames(1, 3);
  EXPECT_EQ(view.rows(), 2);
  EXPECT_EQ(view.cols(), 3);
  // Row-major and contiguous: row 1 starts 3 doubles after row 0.
  EXPECT_EQ(view.data(), ts.frames().data() + 3);
  EXPECT_EQ(view.outerStride(), 3);
  EXPECT_EQ(view(0, 0), 10.0);
  EXPECT_EQ(view(1, 2), 22.0);
  // The whole range and an empty range are valid.
  EXPECT_EQ(ts.Frames(0, 4).data(), ts.frames().data());
  EXPECT_EQ(ts.Frames(4, 4).rows(), 0);
  // A ConstFramesView can wrap it without a copy.
  ConstFramesView map(view.data(), view.rows(), view.cols());
  EXPECT_EQ(map(1, 1), 21.0);
}

TEST(TimeSeriesViewTest, FramesRejectsRangesOutsideTheSeries) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(4), TwoChannels(), 30.0);
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.Frames(2, 1); }),
              HasSubstr("frame range [2, 1) outside the series' [0, 4)"));
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.Frames(-1, 2); }), HasSubstr("frame range [-1, 2)"));
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.Frames(0, 5); }), HasSubstr("frame range [0, 5)"));
}

TEST(TimeSeriesViewTest, ChannelSubsetPicksColumnsInTheGivenOrder) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(4, 3), ThreeChannels(), 30.0);
  const std::vector<Eigen::Index> picked = {2, 0};
  auto sub = ts.ChannelSubset(picked);
  ASSERT_EQ(sub.rows(), 4);
  ASSERT_EQ(sub.cols(), 2);
  for (Eigen::Index t = 0; t < 4; ++t) {
    EXPECT_EQ(sub(t, 0), 10.0 * static_cast<double>(t) + 2.0) << t;  // channel c
    EXPECT_EQ(sub(t, 1), 10.0 * static_cast<double>(t)) << t;        // channel a
  }
  // An indexed view of the series' own storage, not a copied matrix.
  static_assert(!std::is_same_v<std::decay_t<decltype(sub)>, FrameMatrix>);
  EXPECT_EQ(sub.nestedExpression().data(), ts.frames().data());
  const std::vector<Eigen::Index> repeated = {1, 1};
  FrameMatrix copy = ts.ChannelSubset(repeated);
  EXPECT_EQ(copy(2, 0), 21.0);
  EXPECT_EQ(copy(2, 1), 21.0);
}

TEST(TimeSeriesViewTest, ChannelSubsetRejectsUnknownIndices) {
  TimeSeries ts = TimeSeries::WithRate(Ramp(4, 3), ThreeChannels(), 30.0);
  const std::vector<Eigen::Index> too_big = {0, 3};
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.ChannelSubset(too_big); }),
              HasSubstr("channel index 3 outside [0, 3)"));
  const std::vector<Eigen::Index> negative = {-1};
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.ChannelSubset(negative); }),
              HasSubstr("channel index -1 outside [0, 3)"));
}

TEST(TimeSeriesSliceTest, RateSliceStartsAtTheFirstKeptFrame) {
  // 10 Hz from 1 s: frames at 1.0, 1.1, ..., 1.5. Slice(2, 5) keeps 1.2, 1.3, 1.4.
  TimeSeries ts = TimeSeries::WithRate(Ramp(6), TwoChannels(), 10.0, 1.0);
  TimeSeries s = ts.Slice(2, 5);
  EXPECT_EQ(s.num_frames(), 3);
  EXPECT_EQ(s.channels(), TwoChannels());
  ASSERT_TRUE(s.rate_hz().has_value());
  EXPECT_EQ(*s.rate_hz(), 10.0);
  EXPECT_EQ(s.start_time(), ts.Time(2));
  for (int64_t t = 0; t < 3; ++t) EXPECT_NEAR(s.Time(t), ts.Time(t + 2), 1e-12) << t;
  EXPECT_NEAR(s.end_time(), 1.5, 1e-12);  // 1.2 + 3/10
  EXPECT_EQ(s.frames(), ts.frames().middleRows(2, 3));
  EXPECT_EQ(s.frames()(0, 1), 21.0);
  // A slice is a copy, not a view.
  EXPECT_NE(s.frames().data(), ts.frames().data() + 4);
}

TEST(TimeSeriesSliceTest, TimestampSliceKeepsTheTimes) {
  TimeSeries ts = TimeSeries::WithTimestamps(Ramp(4), TwoChannels(), {0.0, 0.1, 0.3, 0.6});
  TimeSeries s = ts.Slice(1, 3);
  EXPECT_TRUE(s.has_timestamps());
  EXPECT_EQ(s.timestamps(), (std::vector<double>{0.1, 0.3}));
  EXPECT_EQ(s.start_time(), 0.1);
  EXPECT_DOUBLE_EQ(s.end_time(), 0.5);  // 0.3 + (0.3 - 0.1) / 1
  EXPECT_EQ(s.frames(), ts.frames().middleRows(1, 2));

  TimeSeries empty = ts.Slice(2, 2);
  EXPECT_EQ(empty.num_frames(), 0);
  EXPECT_EQ(empty.num_channels(), 2);
  EXPECT_THAT(InvalidArgumentMessage([&] { ts.Slice(3, 5); }), HasSubstr("frame range [3, 5)"));
}

}  // namespace
}  // namespace apprentice
