// SPDX-License-Identifier: Apache-2.0
#pragma once

// Helpers of the signal tests: the scipy/numpy reference fixtures written by
// tests/reference/make_signal_fixtures.py, comparisons, random inputs and a
// driver that runs a streaming filter over a whole input.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "apprentice/core/time_series.h"
#include "test_util.h"

namespace apprentice::signal::testing {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A fixture of tests/data/reference/signal/: a header row, then one frame per
/// row ("nan" = NaN).
inline FrameMatrix ReadFixture(const std::string& name) {
  return apprentice::testing::ReadReferenceFixture("signal", name);
}

/// Every entry within 1e-10 of the reference, absolute for |expected| <= 1 and
/// relative above; NaN must match NaN.
inline ::testing::AssertionResult Matches(const FrameMatrix& actual, const FrameMatrix& expected,
                                          double tolerance = 1e-10) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure()
           << "shape " << actual.rows() << "x" << actual.cols() << ", expected " << expected.rows()
           << "x" << expected.cols();
  }
  for (Eigen::Index t = 0; t < actual.rows(); ++t) {
    for (Eigen::Index c = 0; c < actual.cols(); ++c) {
      const double a = actual(t, c), e = expected(t, c);
      if (std::isnan(a) || std::isnan(e)) {
        if (std::isnan(a) != std::isnan(e)) {
          return ::testing::AssertionFailure()
                 << "frame " << t << " channel " << c << ": " << a << ", expected " << e;
        }
        continue;
      }
      if (!(std::abs(a - e) <= tolerance * std::max(1.0, std::abs(e)))) {
        return ::testing::AssertionFailure()
               << "frame " << t << " channel " << c << ": " << a << ", expected " << e
               << " (difference " << a - e << ")";
      }
    }
  }
  return ::testing::AssertionSuccess();
}

/// Bit-identical frames (EXPECT_EQ on each double; NaN equals NaN).
inline void ExpectIdentical(const FrameMatrix& actual, const FrameMatrix& expected,
                            const std::string& what) {
  ASSERT_EQ(actual.rows(), expected.rows()) << what;
  ASSERT_EQ(actual.cols(), expected.cols()) << what;
  int reported = 0;
  for (Eigen::Index t = 0; t < actual.rows(); ++t) {
    for (Eigen::Index c = 0; c < actual.cols(); ++c) {
      const double a = actual(t, c), e = expected(t, c);
      if (std::isnan(a) && std::isnan(e)) continue;
      if (a != e && reported++ < 5) {
        ADD_FAILURE() << what << ": frame " << t << " channel " << c;
      }
      EXPECT_EQ(a, e);
      if (reported >= 5) return;
    }
  }
}

/// TxD uniform values in [-1, 1) with a fraction of NaN, from a fixed seed.
inline FrameMatrix RandomFrames(Eigen::Index frames, Eigen::Index channels, unsigned seed,
                                double nan_fraction = 0.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> p(0.0, 1.0);
  FrameMatrix m(frames, channels);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    m.data()[i] = p(rng) < nan_fraction ? kNaN : u(rng);
  }
  return m;
}

/// Pushes every frame of `x` into `filter`, then flushes, and returns all
/// outputs in order. Checks the documented latency: after frame n,
/// max(0, n + 1 - latency) outputs (unless `check_latency` is false).
template <class Streaming>
FrameMatrix StreamAll(Streaming& filter, const FrameMatrix& x, bool check_latency = true) {
  FrameMatrix out(x.rows(), x.cols());
  Eigen::Index produced = 0;
  auto take = [&](const ConstFramesView& frames) {
    for (Eigen::Index i = 0; i < frames.rows(); ++i) {
      if (produced >= out.rows()) {
        ADD_FAILURE() << "more outputs than inputs";
        return;
      }
      out.row(produced++) = frames.row(i);
    }
  };
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    take(filter.Push(std::span<const double>(x.row(t).data(), static_cast<size_t>(x.cols()))));
    if (check_latency) {
      EXPECT_EQ(produced, std::max<Eigen::Index>(0, t + 1 - filter.latency()))
          << "after frame " << t;
    }
  }
  take(filter.Flush());
  EXPECT_EQ(produced, x.rows());
  return out;
}

}  // namespace apprentice::signal::testing
