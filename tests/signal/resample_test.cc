// SPDX-License-Identifier: Apache-2.0
// Tests of signal/resample: ResampleToRate against numpy.interp and
// scipy.interpolate.interp1d, NormalizeLength against numpy.interp on
// numpy.linspace, Downsample against a brute-force numpy reference
// (tests/reference/make_resample_rotation_fixtures.py, fixtures in
// tests/data/reference/resample/), closed-form cases, and the streaming forms
// against the batch forms.

#include "apprentice/signal/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "signal_test_util.h"
#include "test_util.h"

namespace apprentice::signal {
namespace {

using testing::ExpectIdentical;
using testing::kNaN;
constexpr double kInf = std::numeric_limits<double>::infinity();
using testing::Matches;
using testing::RandomFrames;

/// A CSV of tests/data/reference/resample/ (header row, then numbers; "nan" = NaN).
FrameMatrix Fixture(const std::string& name) {
  return apprentice::testing::ReadReferenceFixture("resample", name);
}

std::vector<Channel> Names(Eigen::Index n) {
  std::vector<Channel> c;
  for (Eigen::Index i = 0; i < n; ++i) c.push_back({"c" + std::to_string(i), ""});
  return c;
}

/// A timestamped series from a fixture whose first column is the time.
TimeSeries Timestamped(const FrameMatrix& m) {
  std::vector<double> t(static_cast<size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) t[static_cast<size_t>(i)] = m(i, 0);
  FrameMatrix x = m.rightCols(m.cols() - 1);
  return TimeSeries::WithTimestamps(x, Names(x.cols()), t);
}

FrameMatrix Values(const FrameMatrix& m) { return m.rightCols(m.cols() - 1); }

void ExpectTimes(const TimeSeries& s, const FrameMatrix& fixture, double tolerance = 1e-12) {
  ASSERT_EQ(s.num_frames(), fixture.rows());
  for (int64_t i = 0; i < s.num_frames(); ++i) {
    EXPECT_NEAR(s.Time(i), fixture(i, 0), tolerance) << "frame " << i;
  }
}

/// Random strictly increasing times, with occasional long gaps.
std::vector<double> RandomTimes(Eigen::Index n, unsigned seed, double gap_probability) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t;
  double now = -0.3 + u(rng);
  for (Eigen::Index i = 0; i < n; ++i) {
    now += 0.005 + 0.05 * u(rng) + (u(rng) < gap_probability ? 0.6 * u(rng) : 0.0);
    t.push_back(now);
  }
  return t;
}

std::span<const double> Row(const FrameMatrix& m, Eigen::Index t) {
  return std::span<const double>(m.row(t).data(), static_cast<size_t>(m.cols()));
}

// ---------------------------------------------------------------------------
// ResampleToRate

TEST(ResampleToRate, MatchesNumpyInterpAndInterp1dOnIrregularTimes) {
  const TimeSeries in = Timestamped(Fixture("irregular_input.csv"));
  for (const char* rate : {"17", "40", "3"}) {
    for (auto method :
         {Interpolation::kLinear, Interpolation::kNearest, Interpolation::kPrevious}) {
      SCOPED_TRACE(std::string(rate) + " Hz " + std::string(ToString(method)));
      const FrameMatrix expected =
          Fixture(fmt::format("irregular_{}_{}.csv", ToString(method), rate));
      const TimeSeries out = ResampleToRate(in, {.rate_hz = std::stod(rate), .method = method});
      ASSERT_TRUE(out.rate_hz().has_value());
      EXPECT_EQ(*out.rate_hz(), std::stod(rate));
      EXPECT_EQ(out.start_time(), in.start_time());
      EXPECT_EQ(out.channels(), in.channels());
      ExpectTimes(out, expected);
      EXPECT_TRUE(Matches(out.frames(), Values(expected)));
    }
  }
}

TEST(ResampleToRate, GridEndsAtTheLastTimeNotAfterTheInput) {
  const TimeSeries in = Timestamped(Fixture("irregular_input.csv"));
  const double last = in.Time(in.num_frames() - 1);
  for (double rate : {0.7, 3.0, 17.0, 123.4}) {
    const TimeSeries out = ResampleToRate(in, {.rate_hz = rate});
    const int64_t k = out.num_frames();
    EXPECT_LE(in.start_time() + static_cast<double>(k - 1) / rate, last) << rate;
    EXPECT_GT(in.start_time() + static_cast<double>(k) / rate, last) << rate;
  }
}

TEST(ResampleToRate, IntegerDivisorOfARateCopiesFramesExactly) {
  // 30 Hz -> 10 Hz: u_k = k/10 = (3k)/30 exactly, so each output is input frame 3k.
  const FrameMatrix x = RandomFrames(31, 2, 5);
  const auto in = TimeSeries::WithRate(x, Names(2), 30.0, 0.0);
  const TimeSeries out = ResampleToRate(in, {.rate_hz = 10.0});
  ASSERT_EQ(out.num_frames(), 11);
  for (int64_t k = 0; k < 11; ++k) EXPECT_EQ(out.frames().row(k), x.row(3 * k)) << k;
}

TEST(ResampleToRate, LinearReproducesALinearSignal) {
  // x(t) = 2t - 1 and 0.5t sampled at irregular times: linear interpolation is exact.
  const auto t = RandomTimes(50, 3, 0.1);
  FrameMatrix x(50, 2);
  for (Eigen::Index i = 0; i < 50; ++i) {
    x(i, 0) = 2 * t[static_cast<size_t>(i)] - 1;
    x(i, 1) = 0.5 * t[static_cast<size_t>(i)];
  }
  const TimeSeries out =
      ResampleToRate(TimeSeries::WithTimestamps(x, Names(2), t), {.rate_hz = 25.0});
  for (int64_t k = 0; k < out.num_frames(); ++k) {
    EXPECT_NEAR(out.frames()(k, 0), 2 * out.Time(k) - 1, 1e-12);
    EXPECT_NEAR(out.frames()(k, 1), 0.5 * out.Time(k), 1e-12);
  }
}

TEST(ResampleToRate, LinearNaNNeighbourGivesNaNAndExactHitsCopy) {
  // Times 0, 1, 2 s; channel 0 = (0, NaN, 2), channel 1 = (0, 1, NaN); at 2 Hz
  // u = 0, 0.5, 1, 1.5, 2: numpy.interp gives (0, NaN, NaN, NaN, 2) and (0, 0.5, 1, NaN, NaN).
  FrameMatrix x(3, 2);
  x << 0, 0, kNaN, 1, 2, kNaN;
  const TimeSeries out = ResampleToRate(TimeSeries::WithRate(x, Names(2), 1.0), {.rate_hz = 2.0});
  FrameMatrix expected(5, 2);
  expected << 0, 0, kNaN, 0.5, kNaN, 1, kNaN, kNaN, 2, kNaN;
  EXPECT_TRUE(Matches(out.frames(), expected));
  // Nearest and previous copy the chosen frame, NaN or not: ties go to the earlier frame.
  FrameMatrix nearest(5, 2);
  nearest << 0, 0, 0, 0, kNaN, 1, kNaN, 1, 2, kNaN;
  EXPECT_TRUE(Matches(ResampleToRate(TimeSeries::WithRate(x, Names(2), 1.0),
                                     {.rate_hz = 2.0, .method = Interpolation::kNearest})
                          .frames(),
                      nearest));
  FrameMatrix previous(5, 2);
  previous << 0, 0, 0, 0, kNaN, 1, kNaN, 1, 2, kNaN;
  EXPECT_TRUE(Matches(ResampleToRate(TimeSeries::WithRate(x, Names(2), 1.0),
                                     {.rate_hz = 2.0, .method = Interpolation::kPrevious})
                          .frames(),
                      previous));
}

TEST(ResampleToRate, SingleFrameGivesThatFrame) {
  FrameMatrix x(1, 2);
  x << 3, 4;
  const TimeSeries out =
      ResampleToRate(TimeSeries::WithRate(x, Names(2), 30.0, 1.5), {.rate_hz = 7.0});
  ASSERT_EQ(out.num_frames(), 1);
  EXPECT_EQ(out.frames().row(0), x.row(0));
  EXPECT_EQ(out.start_time(), 1.5);
}

TEST(ResampleToRate, RejectsInvalidInput) {
  const auto in = TimeSeries::WithRate(RandomFrames(5, 1, 1), Names(1), 10.0);
  for (double bad : {0.0, -3.0, kNaN, kInf}) {
    APPRENTICE_EXPECT_THROW_WITH(ResampleToRate(in, {.rate_hz = bad}), InvalidArgument,
                                 "expected a positive finite rate in Hz, found");
  }
  APPRENTICE_EXPECT_THROW_WITH(
      ResampleToRate(TimeSeries::WithRate(FrameMatrix(0, 1), Names(1), 10.0), {.rate_hz = 5}),
      InvalidArgument, "expected at least 1 frame, found 0");
  APPRENTICE_EXPECT_THROW_WITH(ResampleToRate(in, {.rate_hz = 1e12}), InvalidArgument,
                               "expected at most 2^31 output frames");
  APPRENTICE_EXPECT_THROW_WITH(
      ParseInterpolation("spline"), InvalidArgument,
      "expected \"linear\", \"nearest\", \"previous\" or \"cubic\", found \"spline\"");
  for (auto m : {Interpolation::kLinear, Interpolation::kNearest, Interpolation::kPrevious,
                 Interpolation::kCubic}) {
    EXPECT_EQ(ParseInterpolation(ToString(m)), m);
  }
}

/// A CSV of tests/data/reference/spline/ (make_spline_fixtures.py).
FrameMatrix SplineFixture(const std::string& name) {
  return apprentice::testing::ReadReferenceFixture("spline", name);
}

TEST(ResampleToRate, CubicMatchesScipyCubicSplineAndANaNChannelIsNaN) {
  const TimeSeries in = Timestamped(Fixture("irregular_input.csv"));
  for (const char* rate : {"17", "40", "3"}) {
    SCOPED_TRACE(std::string(rate) + " Hz");
    const FrameMatrix expected = SplineFixture(fmt::format("irregular_cubic_{}.csv", rate));
    const TimeSeries out =
        ResampleToRate(in, {.rate_hz = std::stod(rate), .method = Interpolation::kCubic});
    ExpectTimes(out, expected);
    EXPECT_TRUE(Matches(out.frames(), Values(expected), 1e-12));
  }
  // A single frame is copied, as for the other methods.
  FrameMatrix one(1, 2);
  one << 3, 4;
  const TimeSeries single = ResampleToRate(TimeSeries::WithRate(one, Names(2), 30.0),
                                           {.rate_hz = 7.0, .method = Interpolation::kCubic});
  ASSERT_EQ(single.num_frames(), 1);
  EXPECT_EQ(single.frames().row(0), one.row(0));
}

TEST(ResampleToRate, CubicCopiesFramesOnTheGridExactly) {
  const FrameMatrix x = RandomFrames(31, 2, 5);
  const auto in = TimeSeries::WithRate(x, Names(2), 30.0, 0.0);
  const TimeSeries out = ResampleToRate(in, {.rate_hz = 10.0, .method = Interpolation::kCubic});
  ASSERT_EQ(out.num_frames(), 11);
  for (int64_t k = 0; k < 11; ++k) EXPECT_EQ(out.frames().row(k), x.row(3 * k)) << k;
}

// ---------------------------------------------------------------------------
// StreamingResampler

TEST(StreamingResampler, RefusesCubic) {
  APPRENTICE_EXPECT_THROW_WITH(
      StreamingResampler({.rate_hz = 5, .method = Interpolation::kCubic}, 2), InvalidArgument,
      "method \"cubic\" has no streaming form");
}

TEST(StreamingResampler, EqualsBatchOnRandomIrregularSeries) {
  for (unsigned seed = 0; seed < 12; ++seed) {
    const Eigen::Index n = 20 + 7 * seed;
    const auto t = RandomTimes(n, 100 + seed, 0.15);
    const FrameMatrix x = RandomFrames(n, 3, 200 + seed, 0.1);
    const auto series = TimeSeries::WithTimestamps(x, Names(3), t);
    for (auto method :
         {Interpolation::kLinear, Interpolation::kNearest, Interpolation::kPrevious}) {
      const ResampleOptions options{.rate_hz = 4.0 + 9.0 * seed, .method = method};
      SCOPED_TRACE(fmt::format("seed {} method {}", seed, ToString(method)));
      const TimeSeries batch = ResampleToRate(series, options);
      StreamingResampler stream(options, 3);
      // Twice, with a Reset-free Finish in between: Finish ends a sequence.
      for (int pass = 0; pass < 2; ++pass) {
        FrameMatrix out(batch.num_frames(), 3);
        Eigen::Index produced = 0;
        for (Eigen::Index i = 0; i < n; ++i) {
          const ConstFramesView frames = stream.Push(t[static_cast<size_t>(i)], Row(x, i));
          const auto times = stream.times();
          ASSERT_EQ(static_cast<Eigen::Index>(times.size()), frames.rows());
          for (Eigen::Index r = 0; r < frames.rows(); ++r, ++produced) {
            ASSERT_LT(produced, batch.num_frames());
            out.row(produced) = frames.row(r);
            EXPECT_NEAR(times[static_cast<size_t>(r)], batch.Time(produced), 1e-12);
            // Latency: an output is emitted by the first input at or after it.
            EXPECT_LE(times[static_cast<size_t>(r)], t[static_cast<size_t>(i)]);
            if (i > 0) {
              EXPECT_GT(times[static_cast<size_t>(r)], t[static_cast<size_t>(i - 1)]);
            }
          }
          EXPECT_EQ(stream.num_emitted(), produced);
        }
        EXPECT_EQ(stream.Finish().rows(), 0);
        EXPECT_EQ(produced, batch.num_frames());
        ExpectIdentical(out, batch.frames(), "stream vs batch");
      }
    }
  }
}

TEST(StreamingResampler, RejectsInvalidInput) {
  APPRENTICE_EXPECT_THROW_WITH(StreamingResampler({.rate_hz = 0}, 2), InvalidArgument,
                               "expected a positive finite rate in Hz, found 0");
  APPRENTICE_EXPECT_THROW_WITH(StreamingResampler({.rate_hz = 5}, 0), InvalidArgument,
                               "expected at least 1 channel, found 0");
  StreamingResampler s({.rate_hz = 5}, 2);
  const std::vector<double> frame{1, 2}, wrong{1, 2, 3};
  APPRENTICE_EXPECT_THROW_WITH(s.Push(0.0, wrong), InvalidArgument,
                               "expected a frame of 2 channels, found 3");
  APPRENTICE_EXPECT_THROW_WITH(s.Push(kNaN, frame), InvalidArgument,
                               "expected a finite time, found nan");
  s.Push(1.0, frame);
  APPRENTICE_EXPECT_THROW_WITH(s.Push(1.0, frame), InvalidArgument,
                               "expected a time greater than the previous 1, found 1");
  APPRENTICE_EXPECT_THROW_WITH(s.Push(0.5, frame), InvalidArgument,
                               "expected a time greater than the previous 1, found 0.5");
  s.Reset();
  EXPECT_EQ(s.Push(0.5, frame).rows(), 1);  // A new grid from 0.5 s.
  EXPECT_EQ(s.times()[0], 0.5);
}

// ---------------------------------------------------------------------------
// NormalizeLength

TEST(NormalizeLength, MatchesNumpyInterpOnLinspaceByIndex) {
  const FrameMatrix x = Fixture("normalize_input.csv");
  for (Eigen::Index n : {50, 7, 2}) {
    EXPECT_TRUE(Matches(NormalizeLength(x, n), Fixture(fmt::format("normalize_index_{}.csv", n))))
        << n;
  }
}

TEST(NormalizeLength, MatchesNumpyInterpOnLinspaceByTime) {
  const TimeSeries in = Timestamped(Fixture("irregular_input.csv"));
  for (Eigen::Index n : {50, 7}) {
    const FrameMatrix expected = Fixture(fmt::format("normalize_time_{}.csv", n));
    const TimeSeries out = NormalizeLength(in, n);
    EXPECT_TRUE(Matches(out.frames(), Values(expected))) << n;
    ExpectTimes(out, expected, 1e-12);
    EXPECT_EQ(out.start_time(), in.start_time());
    ASSERT_TRUE(out.rate_hz().has_value());
    EXPECT_NEAR(*out.rate_hz(),
                static_cast<double>(n - 1) / (in.Time(in.num_frames() - 1) - in.start_time()),
                1e-12);
  }
}

TEST(NormalizeLength, CubicMatchesScipyByIndexAndByTime) {
  const FrameMatrix x = Fixture("normalize_input.csv");
  for (Eigen::Index n : {50, 7, 2}) {
    EXPECT_TRUE(Matches(NormalizeLength(x, n, Interpolation::kCubic),
                        SplineFixture(fmt::format("normalize_cubic_index_{}.csv", n)), 1e-12))
        << n;
  }
  const TimeSeries in = Timestamped(Fixture("irregular_input.csv"));
  for (Eigen::Index n : {50, 7}) {
    const FrameMatrix expected = SplineFixture(fmt::format("normalize_cubic_time_{}.csv", n));
    const TimeSeries out = NormalizeLength(in, n, Interpolation::kCubic);
    EXPECT_TRUE(Matches(out.frames(), Values(expected), 1e-12)) << n;
    ExpectTimes(out, expected, 1e-12);
  }
  // Same length: the identity, bit for bit, on finite data.
  const FrameMatrix y = RandomFrames(17, 3, 9);
  ExpectIdentical(NormalizeLength(y, 17, Interpolation::kCubic), y, "T frames to T, cubic");
  APPRENTICE_EXPECT_THROW_WITH(NormalizeLength(y, 5, Interpolation::kNearest), InvalidArgument,
                               "expected the method \"linear\" or \"cubic\", found \"nearest\"");
}

TEST(NormalizeLength, SameLengthIsTheIdentityAndRateSeriesMatchTheIndexForm) {
  const FrameMatrix x = RandomFrames(17, 3, 9, 0.1);
  ExpectIdentical(NormalizeLength(x, 17), x, "T frames to T");
  // Doubling minus one (2T - 1) keeps every input frame at even positions.
  const FrameMatrix twice = NormalizeLength(x, 33);
  for (Eigen::Index i = 0; i < 17; ++i) {
    EXPECT_TRUE(Matches(twice.row(2 * i), x.row(i), 0.0)) << i;
  }
  const auto series = TimeSeries::WithRate(x, Names(3), 30.0, 2.0);
  for (Eigen::Index n : {5, 40, 100}) {
    EXPECT_TRUE(Matches(NormalizeLength(series, n).frames(), NormalizeLength(x, n), 1e-12)) << n;
  }
}

TEST(NormalizeLength, RejectsShortInput) {
  const FrameMatrix one = RandomFrames(1, 2, 1);
  APPRENTICE_EXPECT_THROW_WITH(NormalizeLength(one, 10), InvalidArgument,
                               "expected a sequence of at least 2 frames, found 1");
  APPRENTICE_EXPECT_THROW_WITH(NormalizeLength(RandomFrames(5, 2, 1), 1), InvalidArgument,
                               "expected at least 2 output frames, found 1");
  APPRENTICE_EXPECT_THROW_WITH(NormalizeLength(TimeSeries::WithRate(one, Names(2), 10.0), 10),
                               InvalidArgument,
                               "expected a sequence of at least 2 frames, found 1");
  APPRENTICE_EXPECT_THROW_WITH(
      NormalizeLength(TimeSeries::WithRate(RandomFrames(4, 2, 1), Names(2), 10.0), 0),
      InvalidArgument, "expected at least 2 output frames, found 0");
}

// ---------------------------------------------------------------------------
// Downsample

TEST(Downsample, ByRateMatchesTheBruteForceReference) {
  // seed 000 section 9.1's rates on a 30 Hz series and on irregular timestamps.
  const auto rate30 = TimeSeries::WithRate(Fixture("rate30_input.csv"), Names(2), 30.0, 0.1);
  const TimeSeries irregular = Timestamped(Fixture("irregular_input.csv"));
  for (const char* rate : {"0.5", "1", "3", "5", "7"}) {
    for (auto method : {DownsampleMethod::kPick, DownsampleMethod::kMean}) {
      for (const auto& [name, series] :
           {std::pair<const char*, const TimeSeries&>{"rate30", rate30},
            {"irregular", irregular}}) {
        SCOPED_TRACE(fmt::format("{} {} Hz {}", name, rate, ToString(method)));
        const FrameMatrix expected =
            Fixture(fmt::format("{}_{}_{}.csv", name, ToString(method), rate));
        const TimeSeries out = Downsample(series, {.rate_hz = std::stod(rate), .method = method});
        ASSERT_TRUE(out.rate_hz().has_value());
        EXPECT_EQ(*out.rate_hz(), std::stod(rate));
        ExpectTimes(out, expected);
        EXPECT_TRUE(Matches(out.frames(), Values(expected)));
      }
    }
  }
}

TEST(Downsample, ByFactorKeepsEveryFthFrameOrAveragesBlocks) {
  FrameMatrix x(7, 2);
  x << 0, 10, 1, kNaN, 2, 12, 3, 13, 4, kNaN, 5, kNaN, 6, 16;
  const auto series = TimeSeries::WithRate(x, Names(2), 30.0, 1.0);
  const TimeSeries pick = Downsample(series, {.factor = 3});
  FrameMatrix expected(3, 2);
  expected << 0, 10, 3, 13, 6, 16;
  EXPECT_TRUE(Matches(pick.frames(), expected, 0.0));
  EXPECT_EQ(*pick.rate_hz(), 10.0);
  EXPECT_EQ(pick.start_time(), 1.0);
  // Means of {0,1,2}, {3,4,5}, {6} with NaN skipped per channel: (1, 11), (4, 13), (6, 16).
  const TimeSeries mean = Downsample(series, {.factor = 3, .method = DownsampleMethod::kMean});
  expected << 1, 11, 4, 13, 6, 16;
  EXPECT_TRUE(Matches(mean.frames(), expected, 0.0));
  // An all-NaN block is NaN.
  const TimeSeries pairs = Downsample(series, {.factor = 2, .method = DownsampleMethod::kMean});
  EXPECT_TRUE(std::isnan(pairs.frames()(2, 1)));
  EXPECT_EQ(pairs.frames()(2, 0), 4.5);
  // Factor 1 is the identity.
  ExpectIdentical(Downsample(series, {.factor = 1}).frames(), x, "factor 1");
}

TEST(Downsample, ByFactorOnTimestampsKeepsTheBlocksFirstTimes) {
  const std::vector<double> t{0.0, 0.1, 0.25, 0.3, 0.7};
  const FrameMatrix x = RandomFrames(5, 1, 4);
  const TimeSeries out = Downsample(TimeSeries::WithTimestamps(x, Names(1), t), {.factor = 2});
  EXPECT_TRUE(out.has_timestamps());
  EXPECT_EQ(out.timestamps(), (std::vector<double>{0.0, 0.25, 0.7}));
  EXPECT_EQ(out.frames()(1, 0), x(2, 0));
}

TEST(Downsample, RateThatDividesTheInputRateEqualsTheFactor) {
  const FrameMatrix x = RandomFrames(100, 3, 8, 0.1);
  for (double in_rate : {30.0, 29.97, 100.0}) {
    const auto series = TimeSeries::WithRate(x, Names(3), in_rate, 0.37);
    for (int f : {2, 3, 5, 10}) {
      for (auto method : {DownsampleMethod::kPick, DownsampleMethod::kMean}) {
        ExpectIdentical(Downsample(series, {.rate_hz = in_rate / f, .method = method}).frames(),
                        Downsample(series, {.factor = f, .method = method}).frames(),
                        fmt::format("{} Hz / {} {}", in_rate, f, ToString(method)));
      }
    }
  }
}

TEST(Downsample, AGapRepeatsThePickedFrameAndLeavesEmptyMeanBlocksMissing) {
  // Frames at 0, 0.5, 2.2 s; 2 Hz grid u = 0, 0.5, 1, 1.5, 2: frames at or after are
  // 0, 1, 2, 2, 2; blocks {0}, {1}, {}, {}, {2}.
  FrameMatrix x(3, 1);
  x << 1, 2, 3;
  const auto series = TimeSeries::WithTimestamps(x, Names(1), {0.0, 0.5, 2.2});
  FrameMatrix pick(5, 1), mean(5, 1);
  pick << 1, 2, 3, 3, 3;
  mean << 1, 2, kNaN, kNaN, 3;
  EXPECT_TRUE(Matches(Downsample(series, {.rate_hz = 2.0}).frames(), pick, 0.0));
  EXPECT_TRUE(Matches(
      Downsample(series, {.rate_hz = 2.0, .method = DownsampleMethod::kMean}).frames(), mean, 0.0));
}

TEST(Downsample, RejectsInvalidOptions) {
  const auto series = TimeSeries::WithRate(RandomFrames(10, 1, 1), Names(1), 10.0);
  APPRENTICE_EXPECT_THROW_WITH(Downsample(series, {}), InvalidArgument,
                               "expected exactly one of factor and rate_hz, found neither");
  APPRENTICE_EXPECT_THROW_WITH(Downsample(series, {.factor = 2, .rate_hz = 5}), InvalidArgument,
                               "expected exactly one of factor and rate_hz, found both");
  APPRENTICE_EXPECT_THROW_WITH(Downsample(series, {.factor = -1}), InvalidArgument,
                               "factor: expected an integer ≥ 1, found -1");
  for (double bad : {-1.0, kNaN, kInf}) {
    APPRENTICE_EXPECT_THROW_WITH(Downsample(series, {.rate_hz = bad}), InvalidArgument,
                                 "expected a positive finite rate in Hz, found");
  }
  APPRENTICE_EXPECT_THROW_WITH(Downsample(series, {.rate_hz = 20}), InvalidArgument,
                               "expected at most the series' rate 10 Hz, found 20");
  APPRENTICE_EXPECT_THROW_WITH(
      Downsample(TimeSeries::WithRate(FrameMatrix(0, 1), Names(1), 10.0), {.factor = 2}),
      InvalidArgument, "expected at least 1 frame, found 0");
  APPRENTICE_EXPECT_THROW_WITH(ParseDownsampleMethod("median"), InvalidArgument,
                               "expected \"pick\" or \"mean\", found \"median\"");
  for (auto m : {DownsampleMethod::kPick, DownsampleMethod::kMean}) {
    EXPECT_EQ(ParseDownsampleMethod(ToString(m)), m);
  }
  APPRENTICE_EXPECT_THROW_WITH(StreamingDownsampler({.factor = 0}, 1), InvalidArgument,
                               "found neither");
  APPRENTICE_EXPECT_THROW_WITH(StreamingDownsampler({.factor = 2}, 0), InvalidArgument,
                               "expected at least 1 channel, found 0");
}

// ---------------------------------------------------------------------------
// StreamingDownsampler

TEST(StreamingDownsampler, EqualsBatchWithTheDocumentedLatency) {
  for (unsigned seed = 0; seed < 10; ++seed) {
    const Eigen::Index n = 30 + 11 * seed;
    const auto t = RandomTimes(n, 300 + seed, 0.1);
    const FrameMatrix x = RandomFrames(n, 2, 400 + seed, 0.2);
    const auto timestamped = TimeSeries::WithTimestamps(x, Names(2), t);
    const auto rate = TimeSeries::WithRate(x, Names(2), 30.0, t[0]);
    for (const DownsampleOptions& base :
         {DownsampleOptions{.factor = 1 + static_cast<int>(seed % 4)},
          DownsampleOptions{.rate_hz = 0.5 + seed}}) {
      for (auto method : {DownsampleMethod::kPick, DownsampleMethod::kMean}) {
        for (const TimeSeries* series : {&timestamped, &rate}) {
          DownsampleOptions options = base;
          options.method = method;
          SCOPED_TRACE(fmt::format("seed {} factor {} rate {} {} {}", seed, options.factor,
                                   options.rate_hz, ToString(method),
                                   series->has_timestamps() ? "timestamps" : "rate"));
          const TimeSeries batch = Downsample(*series, options);
          StreamingDownsampler stream(options, 2);
          FrameMatrix out(batch.num_frames(), 2);
          std::vector<double> times;
          Eigen::Index produced = 0;
          auto take = [&](const ConstFramesView& frames) {
            ASSERT_EQ(static_cast<Eigen::Index>(stream.times().size()), frames.rows());
            for (Eigen::Index r = 0; r < frames.rows(); ++r) {
              ASSERT_LT(produced, out.rows());
              times.push_back(stream.times()[static_cast<size_t>(r)]);
              out.row(produced++) = frames.row(r);
            }
          };
          for (Eigen::Index i = 0; i < n; ++i) {
            const Eigen::Index before = produced;
            take(stream.Push(series->Time(i), Row(x, i)));
            if (options.method == DownsampleMethod::kPick && options.factor != 0) {
              // No delay: frame k*f is emitted by its own Push.
              EXPECT_EQ(produced - before, i % options.factor == 0 ? 1 : 0);
            }
          }
          take(stream.Finish());
          EXPECT_EQ(stream.num_emitted(), 0);  // Finish resets.
          ASSERT_EQ(produced, batch.num_frames());
          ExpectIdentical(out, batch.frames(), "stream vs batch");
          for (Eigen::Index k = 0; k < produced; ++k) {
            EXPECT_NEAR(times[static_cast<size_t>(k)], batch.Time(k), 1e-9) << k;
          }
        }
      }
    }
  }
}

TEST(StreamingDownsampler, RejectsBadFramesAndTimes) {
  StreamingDownsampler s({.rate_hz = 2}, 2);
  const std::vector<double> frame{1, 2}, wrong{1};
  APPRENTICE_EXPECT_THROW_WITH(s.Push(0.0, wrong), InvalidArgument,
                               "expected a frame of 2 channels, found 1");
  APPRENTICE_EXPECT_THROW_WITH(s.Push(kInf, frame), InvalidArgument,
                               "expected a finite time, found inf");
  s.Push(2.0, frame);
  APPRENTICE_EXPECT_THROW_WITH(s.Push(1.0, frame), InvalidArgument,
                               "expected a time greater than the previous 2, found 1");
}

}  // namespace
}  // namespace apprentice::signal
