// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/derivative.h"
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

std::vector<double> Times(Eigen::Index n) {
  const FrameMatrix t = ReadFixture("times.csv");
  return std::vector<double>(t.data(), t.data() + n);
}

std::vector<Channel> Names(Eigen::Index n) {
  std::vector<Channel> c;
  for (Eigen::Index i = 0; i < n; ++i) c.push_back({"c" + std::to_string(i), "m"});
  return c;
}

TEST(SignalDerivative, MatchesNumpyGradientWithTimestamps) {
  const FrameMatrix x = ReadFixture("input.csv");
  const std::vector<double> t = Times(x.rows());
  // numpy.gradient(x, times, axis=0)
  EXPECT_TRUE(Matches(Gradient(x, t), ReadFixture("gradient_times.csv")));
  auto ts = TimeSeries::WithTimestamps(x, Names(3), t);
  EXPECT_TRUE(Matches(Velocity(ts).frames(), ReadFixture("gradient_times.csv")));
  // numpy.gradient(numpy.gradient(x, times, axis=0), times, axis=0)
  EXPECT_TRUE(Matches(Acceleration(ts).frames(), ReadFixture("gradient2_times.csv")));
}

TEST(SignalDerivative, MatchesNumpyGradientWithARate) {
  const FrameMatrix x = ReadFixture("input.csv");
  // numpy.gradient(x, 1 / 50.0, axis=0)
  EXPECT_TRUE(Matches(Gradient(x, 1 / 50.0), ReadFixture("gradient_rate50.csv")));
  auto ts = TimeSeries::WithRate(x, Names(3), 50.0, 3.0);
  EXPECT_TRUE(Matches(Velocity(ts).frames(), ReadFixture("gradient_rate50.csv")));
  // numpy.gradient(numpy.gradient(x, 1 / 50.0, axis=0), 1 / 50.0, axis=0)
  EXPECT_TRUE(Matches(Acceleration(ts).frames(), ReadFixture("gradient2_rate50.csv")));
}

TEST(SignalDerivative, NanPropagatesLikeNumpy) {
  // numpy.gradient(nan_input, times[:60], axis=0)
  EXPECT_TRUE(Matches(Gradient(ReadFixture("nan_input.csv"), Times(60)),
                      ReadFixture("nan_gradient_times.csv")));
}

TEST(SignalDerivative, ExactOnQuadraticsWithUnequalSteps) {
  // The central formula for unequal steps is second-order accurate: exact on t^2.
  const std::vector<double> t = {0.0, 0.1, 0.25, 0.3, 0.7, 0.75};
  FrameMatrix x(6, 1);
  for (int i = 0; i < 6; ++i) x(i, 0) = t[static_cast<size_t>(i)] * t[static_cast<size_t>(i)];
  const FrameMatrix v = Gradient(x, t);
  for (int i = 1; i < 5; ++i) EXPECT_NEAR(v(i, 0), 2 * t[static_cast<size_t>(i)], 1e-14);
  EXPECT_NEAR(v(0, 0), 0.1, 1e-14);         // (0.01 - 0) / 0.1, one-sided
  EXPECT_NEAR(v(5, 0), 0.7 + 0.75, 1e-14);  // (0.5625 - 0.49) / 0.05
}

TEST(SignalDerivative, NamesUnitsAndTimeAxis) {
  auto ts = TimeSeries::WithTimestamps(RandomFrames(4, 2, 1), {{"x", "m"}, {"bend", ""}},
                                       {0.0, 0.5, 0.75, 2.0});
  TimeSeries v = Velocity(ts);
  EXPECT_EQ(v.channels(), (std::vector<Channel>{{"x_velocity", "m/s"}, {"bend_velocity", ""}}));
  EXPECT_EQ(v.timestamps(), ts.timestamps());
  TimeSeries a = Acceleration(ts);
  EXPECT_EQ(a.channels(),
            (std::vector<Channel>{{"x_acceleration", "m/s^2"}, {"bend_acceleration", ""}}));
  auto rated = TimeSeries::WithRate(RandomFrames(4, 1, 2), {{"x", "m"}}, 20.0, 1.0);
  EXPECT_EQ(Velocity(rated).rate_hz(), 20.0);
  EXPECT_EQ(Velocity(rated).start_time(), 1.0);
}

TEST(SignalDerivative, ShortAndInvalidInputs) {
  EXPECT_EQ(Gradient(FrameMatrix(0, 2), 0.1).rows(), 0);
  FrameMatrix two(2, 1);
  two << 1.0, 3.0;
  EXPECT_EQ(Gradient(two, 0.5)(0, 0), 4.0);
  EXPECT_EQ(Gradient(two, 0.5)(1, 0), 4.0);
  EXPECT_EQ(InvalidArgumentMessage([&] { Gradient(FrameMatrix(1, 2), 0.1); }),
            "derivative: expected at least 2 frames (a difference needs two), found 1");
  EXPECT_EQ(InvalidArgumentMessage([&] {
              Velocity(TimeSeries::WithRate(FrameMatrix(1, 1), {{"x", ""}}, 10.0));
            }),
            "derivative: expected at least 2 frames (a difference needs two), found 1");
  EXPECT_EQ(InvalidArgumentMessage([&] { Gradient(two, 0.0); }),
            "derivative spacing: expected a positive finite number of seconds, found 0");
  EXPECT_EQ(InvalidArgumentMessage([&] { Gradient(two, std::vector<double>{0.0}); }),
            "derivative: 1 times for 2 frames, expected one per frame");
  EXPECT_EQ(InvalidArgumentMessage([&] {
              Gradient(two, std::vector<double>{1.0, 1.0});
            }),
            "derivative: time 1 of frame 1, expected finite times that strictly increase");
  EXPECT_EQ(InvalidArgumentMessage([&] {
              Gradient(two, std::vector<double>{kNaN, 1.0});
            }),
            "derivative: time nan of frame 0, expected finite times that strictly increase");
}

// Pushes every frame with its time, flushes, and checks the latency.
FrameMatrix StreamAll(StreamingDerivative& d, const FrameMatrix& x, const std::vector<double>& t) {
  FrameMatrix out(x.rows(), x.cols());
  Eigen::Index produced = 0;
  auto take = [&](const ConstFramesView& frames) {
    for (Eigen::Index i = 0; i < frames.rows(); ++i) out.row(produced++) = frames.row(i);
  };
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    take(d.Push(t[static_cast<size_t>(i)], {x.row(i).data(), static_cast<size_t>(x.cols())}));
    EXPECT_EQ(produced, std::max<Eigen::Index>(0, i + 1 - d.latency()));
  }
  take(d.Flush());
  EXPECT_EQ(produced, x.rows());
  return out;
}

TEST(SignalDerivative, StreamingEqualsBatchExactly) {
  const std::vector<double> all_times = Times(80);
  for (double nan_fraction : {0.0, 0.1}) {
    for (Eigen::Index frames : {0, 2, 3, 4, 5, 80}) {
      const FrameMatrix x =
          RandomFrames(frames, 4, static_cast<unsigned>(frames + 3), nan_fraction);
      const std::vector<double> t(all_times.begin(), all_times.begin() + frames);
      std::vector<double> rated_t;
      for (Eigen::Index i = 0; i < frames; ++i) rated_t.push_back(static_cast<double>(i) / 25.0);
      for (int order : {1, 2}) {
        const std::string what =
            "frames " + std::to_string(frames) + " order " + std::to_string(order);
        StreamingDerivative timed(4, {.order = order});
        FrameMatrix expected = Gradient(x, t);
        if (order == 2) expected = Gradient(expected, t);
        ExpectIdentical(StreamAll(timed, x, t), expected, what + " timestamps");

        StreamingDerivative rated(4, {.order = order, .rate_hz = 25.0});
        if (frames == 0) continue;
        auto ts = TimeSeries::WithRate(x, Names(4), 25.0);
        const TimeSeries batch = order == 1 ? Velocity(ts) : Acceleration(ts);
        ExpectIdentical(StreamAll(rated, x, rated_t), batch.frames(), what + " rate");
      }
    }
  }
}

TEST(SignalDerivative, StreamingRejectsBadTimesAndSingleFrames) {
  StreamingDerivative d(2);
  const std::vector<double> f = {1.0, 2.0};
  d.Push(1.0, f);
  EXPECT_EQ(InvalidArgumentMessage([&] { d.Push(1.0, f); }),
            "streaming derivative: expected a finite time after 1, found 1");
  EXPECT_EQ(InvalidArgumentMessage([&] { d.Push(kNaN, f); }),
            "streaming derivative: expected a finite time after 1, found nan");
  EXPECT_EQ(InvalidArgumentMessage([&] { d.Flush(); }),
            "derivative: expected at least 2 frames (a difference needs two), found 1");
  // The failed flush reset the stream.
  EXPECT_EQ(d.Push(0.0, f).rows(), 0);
  EXPECT_EQ(d.Push(0.5, std::vector<double>{2.0, 2.0}).rows(), 1);
  EXPECT_EQ(d.Flush().rows(), 1);
  EXPECT_EQ(d.Flush().rows(), 0);
  EXPECT_EQ(InvalidArgumentMessage([&] { d.Push(0.0, std::vector<double>{1.0}); }),
            "streaming derivative: expected a frame of 2 values, found 1");
  EXPECT_EQ(InvalidArgumentMessage([&] { StreamingDerivative(2, {.order = 3}); }),
            "derivative order: expected 1 (velocity) or 2 (acceleration), found 3");
  EXPECT_EQ(InvalidArgumentMessage([&] { StreamingDerivative(2, {.rate_hz = -5.0}); }),
            "derivative rate: expected a positive finite rate in Hz, found -5");
}

}  // namespace
}  // namespace apprentice::signal
