// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/gaussian.h"
#include "signal_test_util.h"
#include "test_util.h"

#include <cmath>
#include <limits>
#include <numeric>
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

std::string Sigma(double sigma) {
  std::string s = std::to_string(sigma);  // "2.000000"
  s.erase(s.find_last_not_of('0') + 1);
  if (s.back() == '.') s += '0';
  return s;
}

TEST(SignalGaussian, MatchesScipyForSigmasAndModes) {
  const FrameMatrix x = ReadFixture("input.csv");
  for (double sigma : {0.7, 2.0, 3.5}) {
    for (EdgeMode mode : kAllModes) {
      // scipy.ndimage.gaussian_filter1d(x, sigma, axis=0, mode=mode, cval=0.25)
      EXPECT_TRUE(Matches(
          GaussianFilter(x, {.sigma = sigma, .mode = mode, .cval = 0.25}),
          ReadFixture("gaussian_s" + Sigma(sigma) + "_" + std::string(ToString(mode)) + ".csv")))
          << "sigma " << sigma << " mode " << ToString(mode);
    }
  }
}

TEST(SignalGaussian, TruncateAndRadiusMatchScipy) {
  const FrameMatrix x = ReadFixture("input.csv");
  // scipy.ndimage.gaussian_filter1d(x, 2.0, axis=0, truncate=2.5)
  EXPECT_TRUE(Matches(GaussianFilter(x, {.sigma = 2.0, .truncate = 2.5}),
                      ReadFixture("gaussian_s2.0_t2.5_reflect.csv")));
  // scipy.ndimage.gaussian_filter1d(x, 1.5, axis=0, radius=2)
  EXPECT_TRUE(Matches(GaussianFilter(x, {.sigma = 1.5, .radius = 2}),
                      ReadFixture("gaussian_s1.5_r2_reflect.csv")));
}

TEST(SignalGaussian, KernelLongerThanTheSeriesMatchesScipy) {
  const FrameMatrix shortx = ReadFixture("short.csv");  // 5 frames, radius 12
  for (EdgeMode mode : kAllModes) {
    // scipy.ndimage.gaussian_filter1d(short, 3.0, axis=0, mode=mode, cval=0.75)
    EXPECT_TRUE(Matches(GaussianFilter(shortx, {.sigma = 3.0, .mode = mode, .cval = 0.75}),
                        ReadFixture("short_gaussian_s3.0_" + std::string(ToString(mode)) + ".csv")))
        << ToString(mode);
  }
}

TEST(SignalGaussian, NanPolicies) {
  const FrameMatrix x = ReadFixture("nan_input.csv");
  // Normalised convolution over the non-NaN values of reflect windows (sigma 1.5,
  // truncate 4), NaN where the input is NaN (numpy, see the fixture script).
  EXPECT_TRUE(
      Matches(GaussianFilter(x, {.sigma = 1.5}), ReadFixture("nan_gaussian_s1.5_ignore.csv")));
  // scipy.ndimage.gaussian_filter1d(nan_input, 1.5, axis=0)
  EXPECT_TRUE(Matches(GaussianFilter(x, {.sigma = 1.5, .nan = NanPolicy::kPropagate}),
                      ReadFixture("nan_gaussian_s1.5_propagate.csv")));
}

TEST(SignalGaussian, WeightsFollowScipy) {
  // radius = int(truncate * sigma + 0.5)
  EXPECT_EQ(GaussianRadius({.sigma = 2.0}), 8);
  EXPECT_EQ(GaussianRadius({.sigma = 0.1}), 0);
  EXPECT_EQ(GaussianRadius({.sigma = 1.3, .truncate = 3.0}), 4);
  EXPECT_EQ(GaussianRadius({.sigma = 1.0, .radius = 11}), 11);
  std::vector<double> w = GaussianWeights({.sigma = 2.0});
  ASSERT_EQ(w.size(), 17u);
  EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 1.0, 1e-15);
  for (size_t i = 0; i < w.size(); ++i) EXPECT_EQ(w[i], w[w.size() - 1 - i]);
  EXPECT_NEAR(w[9] / w[8], std::exp(-1.0 / 8.0), 1e-15);
  // Radius 0 is the identity.
  const FrameMatrix x = RandomFrames(20, 2, 4);
  EXPECT_EQ(GaussianFilter(x, {.sigma = 0.1}), x);
}

TEST(SignalGaussian, KeepsTheTimeAxisAndChannelsOfASeries) {
  auto ts = TimeSeries::WithRate(RandomFrames(30, 2, 5), {{"a", "m"}, {"b", "N"}}, 100.0, 1.5);
  TimeSeries y = GaussianFilter(ts, {.sigma = 2.0});
  EXPECT_EQ(y.channels(), ts.channels());
  EXPECT_EQ(y.rate_hz(), 100.0);
  EXPECT_EQ(y.start_time(), 1.5);
  EXPECT_EQ(y.frames(), GaussianFilter(ts.frames(), {.sigma = 2.0}));
}

TEST(SignalGaussian, StreamingEqualsBatchExactly) {
  int cases = 0;
  for (double nan_fraction : {0.0, 0.1}) {
    for (Eigen::Index frames : {0, 1, 2, 5, 9, 60, 151}) {
      const FrameMatrix x =
          RandomFrames(frames, 4, static_cast<unsigned>(frames * 3 + 11), nan_fraction);
      for (double sigma : {0.3, 1.0, 2.0, 2.5, 6.0}) {
        for (EdgeMode mode :
             {EdgeMode::kReflect, EdgeMode::kNearest, EdgeMode::kMirror, EdgeMode::kConstant}) {
          for (NanPolicy nan : {NanPolicy::kIgnore, NanPolicy::kPropagate}) {
            const GaussianOptions o{.sigma = sigma, .mode = mode, .cval = -0.4, .nan = nan};
            StreamingGaussian stream(4, o);
            EXPECT_EQ(stream.latency(), GaussianRadius(o));
            ExpectIdentical(StreamAll(stream, x), GaussianFilter(x, o),
                            "frames " + std::to_string(frames) + " sigma " + Sigma(sigma) +
                                " mode " + std::string(ToString(mode)) + " nan " +
                                std::string(ToString(nan)));
            ++cases;
          }
        }
      }
    }
  }
  EXPECT_EQ(cases, 2 * 7 * 5 * 4 * 2);
}

TEST(SignalGaussian, InvalidOptionsSayWhatWasExpected) {
  const FrameMatrix x = RandomFrames(10, 2, 1);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(InvalidArgumentMessage([&] { GaussianFilter(x, {.sigma = 0}); }),
            "Gaussian sigma: expected a positive finite number of frames, found 0");
  EXPECT_EQ(InvalidArgumentMessage([&] { GaussianFilter(x, {.sigma = -1}); }),
            "Gaussian sigma: expected a positive finite number of frames, found -1");
  EXPECT_EQ(InvalidArgumentMessage([&] { GaussianFilter(x, {.sigma = kNaN}); }),
            "Gaussian sigma: expected a positive finite number of frames, found nan");
  EXPECT_EQ(InvalidArgumentMessage([&] { GaussianFilter(x, {.sigma = inf}); }),
            "Gaussian sigma: expected a positive finite number of frames, found inf");
  EXPECT_EQ(InvalidArgumentMessage([&] { GaussianFilter(x, {.truncate = 0}); }),
            "Gaussian truncate: expected a positive finite number, found 0");
  EXPECT_EQ(InvalidArgumentMessage([&] { GaussianFilter(x, {.radius = -1}); }),
            "Gaussian radius: expected an integer ≥ 0, found -1");
  EXPECT_THAT(InvalidArgumentMessage([&] { GaussianFilter(x, {.sigma = 1e12}); }),
              HasSubstr("expected less than 2^31 frames"));
  EXPECT_THAT(InvalidArgumentMessage([&] { GaussianFilter(x, {.mode = EdgeMode::kInterp}); }),
              HasSubstr("Gaussian edge mode: \"interp\" is only for Savitzky-Golay"));
  EXPECT_THAT(InvalidArgumentMessage([&] { StreamingGaussian(2, {.mode = EdgeMode::kWrap}); }),
              HasSubstr("streaming Gaussian: edge mode \"wrap\""));
  StreamingGaussian stream(2);
  EXPECT_EQ(InvalidArgumentMessage([&] { stream.Push(std::vector<double>{1.0}); }),
            "streaming Gaussian: expected a frame of 2 values, found 1");
}

}  // namespace
}  // namespace apprentice::signal
