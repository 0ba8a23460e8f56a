// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/savgol.h"
#include "signal_test_util.h"
#include "test_util.h"

#include <cmath>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace apprentice::signal {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using testing::ExpectIdentical;
using ::testing::HasSubstr;
using testing::Matches;
using testing::RandomFrames;
using testing::ReadFixture;
using testing::StreamAll;

struct Case {
  SavgolOptions options;
  const char* fixture;
};

TEST(SignalSavgol, MatchesScipySavgolFilter) {
  const FrameMatrix x = ReadFixture("input.csv");
  const Case cases[] = {
      // scipy.signal.savgol_filter(x, window, polyorder, deriv, delta, axis=0, mode, cval)
      {{.window = 5, .polyorder = 2}, "savgol_w5_p2_d0_interp.csv"},
      {{.window = 7, .polyorder = 3}, "savgol_w7_p3_d0_interp.csv"},
      {{.window = 11, .polyorder = 4}, "savgol_w11_p4_d0_interp.csv"},
      {{.window = 7, .polyorder = 2, .deriv = 1, .delta = 0.01}, "savgol_w7_p2_d1_interp.csv"},
      {{.window = 9, .polyorder = 3, .deriv = 2, .delta = 0.5}, "savgol_w9_p3_d2_interp.csv"},
      {{.window = 21, .polyorder = 6}, "savgol_w21_p6_d0_interp.csv"},
      {{.window = 3, .polyorder = 0}, "savgol_w3_p0_d0_interp.csv"},
      {{.window = 7, .polyorder = 2, .mode = EdgeMode::kMirror}, "savgol_w7_p2_d0_mirror.csv"},
      {{.window = 7, .polyorder = 2, .mode = EdgeMode::kNearest}, "savgol_w7_p2_d0_nearest.csv"},
      {{.window = 7, .polyorder = 2, .mode = EdgeMode::kConstant, .cval = 0.5},
       "savgol_w7_p2_d0_constant.csv"},
      {{.window = 7, .polyorder = 2, .mode = EdgeMode::kWrap}, "savgol_w7_p2_d0_wrap.csv"},
      {{.window = 9, .polyorder = 3, .deriv = 1, .delta = 0.1, .mode = EdgeMode::kMirror},
       "savgol_w9_p3_d1_mirror.csv"},
      // scipy.ndimage.convolve1d(x, scipy.signal.savgol_coeffs(7, 2), axis=0, mode='reflect')
      {{.window = 7, .polyorder = 2, .mode = EdgeMode::kReflect}, "savgol_w7_p2_d0_reflect.csv"},
  };
  for (const Case& c : cases) {
    EXPECT_TRUE(Matches(SavgolFilter(x, c.options), ReadFixture(c.fixture))) << c.fixture;
  }
  const FrameMatrix shortx = ReadFixture("short.csv");
  // scipy.signal.savgol_filter(short, 5, 2, axis=0): interp on exactly one window
  EXPECT_TRUE(Matches(SavgolFilter(shortx, {.window = 5, .polyorder = 2}),
                      ReadFixture("short_savgol_w5_p2_d0_interp.csv")));
  for (EdgeMode mode :
       {EdgeMode::kMirror, EdgeMode::kNearest, EdgeMode::kConstant, EdgeMode::kWrap}) {
    // scipy.signal.savgol_filter(short, 9, 3, axis=0, mode=mode, cval=0.75)
    EXPECT_TRUE(
        Matches(SavgolFilter(shortx, {.window = 9, .polyorder = 3, .mode = mode, .cval = 0.75}),
                ReadFixture("short_savgol_w9_p3_d0_" + std::string(ToString(mode)) + ".csv")))
        << ToString(mode);
  }
}

TEST(SignalSavgol, CoefficientsMatchScipy) {
  const Case cases[] = {
      // scipy.signal.savgol_coeffs(window, polyorder, deriv, delta, use='dot')
      {{.window = 5, .polyorder = 2}, "savgol_coeffs_w5_p2_d0.csv"},
      {{.window = 7, .polyorder = 3, .deriv = 1, .delta = 0.5}, "savgol_coeffs_w7_p3_d1.csv"},
      {{.window = 11, .polyorder = 4, .deriv = 2}, "savgol_coeffs_w11_p4_d2.csv"},
      {{.window = 21, .polyorder = 6}, "savgol_coeffs_w21_p6_d0.csv"},
  };
  for (const Case& c : cases) {
    const FrameMatrix got(SavgolCoefficients(c.options));
    EXPECT_TRUE(Matches(got, ReadFixture(c.fixture))) << c.fixture;
    // Exact rational least-squares coefficients (fixture script): scipy itself is
    // 1.4e-12 off for window 21 / polyorder 6; the scaled basis here is not.
    const std::string exact = "savgol_coeffs_exact" + std::string(c.fixture).substr(13);
    EXPECT_TRUE(Matches(got, ReadFixture(exact), 1e-14)) << exact;
  }
  // The classic 5-point quadratic smoother: (-3, 12, 17, 12, -3) / 35.
  const Eigen::VectorXd c = SavgolCoefficients({.window = 5, .polyorder = 2});
  const double expected[] = {-3, 12, 17, 12, -3};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(c(i), expected[i] / 35.0, 1e-15);
}

TEST(SignalSavgol, NanPropagates) {
  // scipy.signal.savgol_filter(nan_input, 7, 2, axis=0, mode='mirror')
  EXPECT_TRUE(Matches(SavgolFilter(ReadFixture("nan_input.csv"),
                                   {.window = 7, .polyorder = 2, .mode = EdgeMode::kMirror}),
                      ReadFixture("nan_savgol_w7_p2_mirror.csv")));
}

TEST(SignalSavgol, PolynomialsUpToTheOrderPassUnchanged) {
  FrameMatrix x(30, 2);
  for (Eigen::Index t = 0; t < 30; ++t) {
    const double s = static_cast<double>(t) * 0.1;
    x(t, 0) = 1.0 - 2.0 * s + 0.5 * s * s * s;
    x(t, 1) = 3.0 * s * s;
  }
  // With interp the edges are exact too.
  EXPECT_TRUE(Matches(SavgolFilter(x, {.window = 9, .polyorder = 3}), x, 1e-12));
  // The derivative with delta = 0.1 s per frame.
  FrameMatrix dx(30, 2);
  for (Eigen::Index t = 0; t < 30; ++t) {
    const double s = static_cast<double>(t) * 0.1;
    dx(t, 0) = -2.0 + 1.5 * s * s;
    dx(t, 1) = 6.0 * s;
  }
  EXPECT_TRUE(
      Matches(SavgolFilter(x, {.window = 9, .polyorder = 3, .deriv = 1, .delta = 0.1}), dx, 1e-10));
}

TEST(SignalSavgol, StreamingEqualsBatchExactly) {
  const SavgolOptions shapes[] = {
      {.window = 1, .polyorder = 0},
      {.window = 3, .polyorder = 1},
      {.window = 5, .polyorder = 2},
      {.window = 7, .polyorder = 3, .deriv = 1, .delta = 0.02},
      {.window = 11, .polyorder = 4, .deriv = 2},
      {.window = 21, .polyorder = 5},
  };
  for (double nan_fraction : {0.0, 0.05}) {
    for (Eigen::Index frames : {0, 1, 2, 5, 7, 11, 12, 21, 22, 90}) {
      const FrameMatrix x =
          RandomFrames(frames, 3, static_cast<unsigned>(frames + 7), nan_fraction);
      for (SavgolOptions o : shapes) {
        for (EdgeMode mode : {EdgeMode::kInterp, EdgeMode::kReflect, EdgeMode::kNearest,
                              EdgeMode::kMirror, EdgeMode::kConstant}) {
          o.mode = mode;
          o.cval = 0.3;
          const std::string what = "frames " + std::to_string(frames) + " window " +
                                   std::to_string(o.window) + " mode " +
                                   std::string(ToString(mode));
          StreamingSavgol stream(3, o);
          EXPECT_EQ(stream.latency(), o.window / 2);
          if (mode == EdgeMode::kInterp && frames > 0 && frames < o.window) {
            // scipy refuses a series shorter than the window with interp; so do both forms.
            EXPECT_THAT(InvalidArgumentMessage([&] { SavgolFilter(x, o); }),
                        HasSubstr("expected at least"));
            for (Eigen::Index t = 0; t < frames; ++t) {
              EXPECT_EQ(stream.Push({x.row(t).data(), 3}).rows(), 0);
            }
            EXPECT_THAT(InvalidArgumentMessage([&] { stream.Flush(); }),
                        HasSubstr("expected at least"));
            continue;
          }
          ExpectIdentical(StreamAll(stream, x, mode != EdgeMode::kInterp), SavgolFilter(x, o),
                          what);
        }
      }
    }
  }
}

TEST(SignalSavgol, InterpStreamsTheFirstWindowAtOnce) {
  const FrameMatrix x = RandomFrames(20, 2, 9);
  StreamingSavgol stream(2, {.window = 7, .polyorder = 2});
  for (Eigen::Index t = 0; t < 6; ++t) EXPECT_EQ(stream.Push({x.row(t).data(), 2}).rows(), 0);
  EXPECT_EQ(stream.Push({x.row(6).data(), 2}).rows(), 4);  // outputs 0 ... 3
  EXPECT_EQ(stream.Push({x.row(7).data(), 2}).rows(), 1);
  // After a short sequence fails, the stream is reset and usable again.
  stream.Reset();
  stream.Push({x.row(0).data(), 2});
  EXPECT_THROW(stream.Flush(), InvalidArgument);
  ExpectIdentical(StreamAll(stream, x, false), SavgolFilter(x, {.window = 7, .polyorder = 2}),
                  "after the failed flush");
}

TEST(SignalSavgol, InvalidOptionsSayWhatWasExpected) {
  const FrameMatrix x = RandomFrames(30, 2, 1);
  EXPECT_EQ(InvalidArgumentMessage([&] { SavgolFilter(x, {.window = 6}); }),
            "Savitzky-Golay window: expected an odd integer ≥ 1, found 6");
  EXPECT_EQ(InvalidArgumentMessage([&] { SavgolFilter(x, {.window = 5, .polyorder = 5}); }),
            "Savitzky-Golay polyorder: expected an integer in [0, 4] (less than the window 5), "
            "found 5");
  EXPECT_EQ(InvalidArgumentMessage([&] { SavgolFilter(x, {.window = 5, .polyorder = -1}); }),
            "Savitzky-Golay polyorder: expected an integer in [0, 4] (less than the window 5), "
            "found -1");
  EXPECT_EQ(InvalidArgumentMessage([&] { SavgolFilter(x, {.polyorder = 2, .deriv = 3}); }),
            "Savitzky-Golay deriv: expected an integer in [0, 2] (at most the polyorder), found 3");
  EXPECT_EQ(InvalidArgumentMessage([&] { SavgolFilter(x, {.delta = 0}); }),
            "Savitzky-Golay delta: expected a positive finite spacing, found 0");
  EXPECT_EQ(InvalidArgumentMessage([&] { SavgolFilter(RandomFrames(4, 1, 2), {.window = 5}); }),
            "Savitzky-Golay mode interp: expected at least 5 frames (the window), found 4");
  EXPECT_EQ(SavgolFilter(FrameMatrix(0, 2), {.window = 5}).rows(), 0);
  EXPECT_THAT(InvalidArgumentMessage([&] { StreamingSavgol(2, {.mode = EdgeMode::kWrap}); }),
              HasSubstr("streaming Savitzky-Golay: edge mode \"wrap\""));
}

}  // namespace
}  // namespace apprentice::signal
