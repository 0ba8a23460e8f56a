// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/segmentation.cc: the run-length posterior of Bayesian
// online change-point detection against a brute-force sum over every
// segmentation with the closed-form Normal-Gamma marginal likelihood, the
// detection of known change points in a noisy piecewise-constant 12-D
// signal (delay, tolerance, no spurious ones, scale invariance), a long
// constant stream, batch versus streaming, Reset, and the validation.
#include "apprentice/assist/segmentation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <string>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// log p(x_1..n) of one dimension under the Normal-Gamma prior (Murphy 2007
// eq. 95), from the segment's mean and scatter, independent of the
// recursion's one-frame updates.
double LogMarginal(const std::vector<double>& x, double mu0, double k0, double a0, double b0) {
  const auto n = static_cast<double>(x.size());
  double mean = 0;
  for (const double v : x) mean += v / n;
  double scatter = 0;
  for (const double v : x) scatter += (v - mean) * (v - mean);
  const double kn = k0 + n, an = a0 + n / 2;
  const double bn = b0 + scatter / 2 + k0 * n * (mean - mu0) * (mean - mu0) / (2 * kn);
  return std::lgamma(an) - std::lgamma(a0) + a0 * std::log(b0) - an * std::log(bn) +
         0.5 * std::log(k0 / kn) - n / 2 * std::log(2 * std::numbers::pi);
}

// P(r_T = r | x_1..T) by enumerating the 2^(T-1) segmentations of frames
// 0..T-1: each boundary costs H, each non-boundary 1 - H, each segment its
// marginal likelihood in every dimension.
Eigen::VectorXd BruteForcePosterior(const FrameMatrix& x, Eigen::Index T,
                                    const ChangePointOptions& o) {
  const double h = 1.0 / o.expected_run_length;
  Eigen::VectorXd log_terms =
      Eigen::VectorXd::Constant(T, -std::numeric_limits<double>::infinity());
  for (uint32_t mask = 0; mask < (1u << (T - 1)); ++mask) {
    double log_joint = 0;
    Eigen::Index start = 0;
    for (Eigen::Index t = 1; t <= T; ++t) {
      const bool boundary = t == T || ((mask >> (t - 1)) & 1u) != 0;
      if (t < T) log_joint += boundary ? std::log(h) : std::log1p(-h);
      if (!boundary) continue;
      for (Eigen::Index d = 0; d < x.cols(); ++d) {
        std::vector<double> segment;
        for (Eigen::Index s = start; s < t; ++s) segment.push_back(x(s, d) / o.scale(d));
        log_joint += LogMarginal(segment, x(0, d) / o.scale(d), o.kappa0, o.alpha0, o.beta0);
      }
      if (t < T) start = t;
    }
    const Eigen::Index r = T - 1 - start;
    const double top = std::max(log_terms(r), log_joint);
    log_terms(r) = top + std::log(std::exp(log_terms(r) - top) + std::exp(log_joint - top));
  }
  const double top = log_terms.maxCoeff();
  Eigen::VectorXd p = (log_terms.array() - top).exp();
  return p / p.sum();
}

TEST(Segmentation, RunLengthPosteriorMatchesBruteForce) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  FrameMatrix x(8, 3);
  for (Eigen::Index t = 0; t < 8; ++t) {
    for (Eigen::Index d = 0; d < 3; ++d) x(t, d) = (t >= 4 ? 2.0 : 0.0) * (d + 1) + noise(rng);
  }
  ChangePointOptions o{.expected_run_length = 3.0,
                       .scale = Eigen::Vector3d(1.0, 0.5, 4.0),
                       .kappa0 = 0.5,
                       .alpha0 = 1.5,
                       .beta0 = 0.3,
                       .prune_below = 0.0};
  OnlineChangePointDetector detector(3, o);
  for (Eigen::Index T = 1; T <= 8; ++T) {
    detector.Push(x.row(T - 1).transpose());
    const Eigen::VectorXd online = detector.RunLengthPosterior();
    const Eigen::VectorXd exact = BruteForcePosterior(x, T, o);
    ASSERT_EQ(online.size(), T);
    for (Eigen::Index r = 0; r < T; ++r) EXPECT_NEAR(online(r), exact(r), 1e-10) << T << " " << r;
  }
  // The default prior as well, on the same frames.
  ChangePointOptions defaults{.scale = Eigen::Vector3d::Ones(), .prune_below = 0.0};
  OnlineChangePointDetector plain(3, defaults);
  for (Eigen::Index t = 0; t < 8; ++t) plain.Push(x.row(t).transpose());
  const Eigen::VectorXd exact = BruteForcePosterior(x, 8, defaults);
  EXPECT_LE((plain.RunLengthPosterior() - exact).cwiseAbs().maxCoeff(), 1e-10);
}

struct Piecewise {
  FrameMatrix frames;
  std::vector<int64_t> changes;
  Eigen::VectorXd scale;  // per-dimension standard deviation of the stream
};

// 12 dimensions with noise standard deviations from 1e-3 to 1e2; at each
// change three distinct random dimensions jump by 3 to 6 of their noise deviations.
Piecewise MakePiecewise(uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_int_distribution<int> length(25, 90);
  std::vector<int> dims(12);
  std::iota(dims.begin(), dims.end(), 0);
  std::uniform_real_distribution<double> jump(3.0, 6.0);
  Eigen::VectorXd sigma(12), level = Eigen::VectorXd::Zero(12);
  for (int d = 0; d < 12; ++d) sigma(d) = std::pow(10.0, -3.0 + 5.0 * d / 11.0);
  Piecewise p;
  std::vector<Eigen::VectorXd> rows;
  for (int segment = 0; segment < 12; ++segment) {
    if (segment > 0) {
      p.changes.push_back(static_cast<int64_t>(rows.size()));
      std::shuffle(dims.begin(), dims.end(), rng);
      for (int k = 0; k < 3; ++k) {
        const int d = dims[static_cast<size_t>(k)];
        level(d) += (noise(rng) < 0 ? -1.0 : 1.0) * jump(rng) * sigma(d);
      }
    }
    const int n = length(rng);
    for (int t = 0; t < n; ++t) {
      Eigen::VectorXd row = level;
      for (int d = 0; d < 12; ++d) row(d) += sigma(d) * noise(rng);
      rows.push_back(row);
    }
  }
  p.frames.resize(static_cast<Eigen::Index>(rows.size()), 12);
  for (size_t t = 0; t < rows.size(); ++t) p.frames.row(static_cast<Eigen::Index>(t)) = rows[t];
  const Eigen::RowVectorXd mean = p.frames.colwise().mean();
  p.scale = ((p.frames.rowwise() - mean).array().square().colwise().sum() /
             static_cast<double>(rows.size() - 1))
                .sqrt()
                .transpose();
  return p;
}

ConstFramesView View(const FrameMatrix& m) { return {m.data(), m.rows(), m.cols()}; }

TEST(Segmentation, FindsKnownChangePointsWithinDelay) {
  for (const uint32_t seed : {1u, 2u, 3u, 4u, 5u}) {
    const Piecewise p = MakePiecewise(seed);
    OnlineChangePointDetector detector(12, {.scale = p.scale});
    std::vector<int64_t> found, confirmed_at;
    for (Eigen::Index t = 0; t < p.frames.rows(); ++t) {
      if (auto c = detector.Push(p.frames.row(t).transpose())) {
        found.push_back(*c);
        confirmed_at.push_back(t);
      }
    }
    ASSERT_EQ(found.size(), p.changes.size()) << "seed " << seed;
    for (size_t i = 0; i < found.size(); ++i) {
      EXPECT_LE(std::abs(found[i] - p.changes[i]), 2) << "seed " << seed << " change " << i;
      // docs/assist.md: confirm_frames - 1 = 2 frames at the least; at most
      // 9 over 200 such streams.
      EXPECT_GE(confirmed_at[i] - found[i], 2) << "seed " << seed << " change " << i;
      EXPECT_LE(confirmed_at[i] - p.changes[i], 10) << "seed " << seed << " change " << i;
    }
  }
}

TEST(Segmentation, ScaleInvariant) {
  const Piecewise p = MakePiecewise(11);
  FrameMatrix scaled = p.frames;
  scaled.col(4) *= 1000.0;
  Eigen::VectorXd scale = p.scale;
  scale(4) *= 1000.0;
  OnlineChangePointDetector a(12, {.scale = p.scale}), b(12, {.scale = scale});
  for (Eigen::Index t = 0; t < p.frames.rows(); ++t) {
    EXPECT_EQ(a.Push(p.frames.row(t).transpose()), b.Push(scaled.row(t).transpose())) << t;
    const Eigen::VectorXd pa = a.RunLengthPosterior(), pb = b.RunLengthPosterior();
    ASSERT_EQ(pa.size(), pb.size()) << t;
    EXPECT_LE((pa - pb).cwiseAbs().maxCoeff(), 1e-9) << t;
  }
}

TEST(Segmentation, LongConstantStreamHasNoChangePoint) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::VectorXd level(12);
  for (int d = 0; d < 12; ++d) level(d) = 0.1 * d - 0.4;
  for (const double sigma : {0.0, 0.2}) {
    OnlineChangePointDetector detector(12, {});
    for (int t = 0; t < 100000; ++t) {
      Eigen::VectorXd frame = level;
      for (int d = 0; d < 12; ++d) frame(d) += sigma * noise(rng);
      ASSERT_FALSE(detector.Push(frame).has_value()) << "sigma " << sigma << " frame " << t;
    }
    const Eigen::VectorXd posterior = detector.RunLengthPosterior();
    ASSERT_TRUE(posterior.allFinite());
    EXPECT_NEAR(posterior.sum(), 1.0, 1e-12);
    // Saturated at the cap, where nearly all the mass sits.
    EXPECT_EQ(detector.MapRunLength(), 2000);
    EXPECT_GT(posterior(2000), 0.9);
    EXPECT_LT(detector.hypotheses(), 50);
  }
}

TEST(Segmentation, BatchEqualsStreamingAndResetEqualsFresh) {
  const Piecewise p = MakePiecewise(21);
  const ChangePointOptions options{.scale = p.scale};
  const std::vector<int64_t> batch = DetectChangePoints(View(p.frames), options);
  EXPECT_EQ(batch.size(), 11u);

  OnlineChangePointDetector reused(12, options);
  for (Eigen::Index t = 0; t < 300; ++t) reused.Push(p.frames.row(t).transpose());
  reused.Reset();
  EXPECT_EQ(reused.frames(), 0);
  EXPECT_EQ(reused.RunLengthPosterior().size(), 0);
  OnlineChangePointDetector fresh(12, options);
  std::vector<int64_t> streamed;
  for (Eigen::Index t = 0; t < p.frames.rows(); ++t) {
    const auto a = fresh.Push(p.frames.row(t).transpose());
    EXPECT_EQ(a, reused.Push(p.frames.row(t).transpose())) << t;
    if (a) streamed.push_back(*a);
  }
  EXPECT_EQ(streamed, batch);
  EXPECT_EQ(fresh.RunLengthPosterior(), reused.RunLengthPosterior());
  EXPECT_EQ(fresh.MapRunLength(), reused.MapRunLength());
  EXPECT_EQ(fresh.frames(), p.frames.rows());
  EXPECT_TRUE(DetectChangePoints(View(FrameMatrix(0, 12)), options).empty());
}

TEST(Segmentation, RejectsBadOptions) {
  const auto rejects = [](ChangePointOptions o, const std::string& member, Eigen::Index dims = 2) {
    try {
      OnlineChangePointDetector detector(dims, o);
      ADD_FAILURE() << member << " accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(member), std::string::npos) << e.what();
    }
  };
  rejects({}, "dimension", 0);
  rejects({.expected_run_length = 1.0}, "expected_run_length");
  rejects({.expected_run_length = kNaN}, "expected_run_length");
  rejects({.scale = Eigen::Vector3d::Ones()}, "scale");
  rejects({.scale = Eigen::Vector2d(1.0, 0.0)}, "scale(1)");
  rejects({.scale = Eigen::Vector2d(kNaN, 1.0)}, "scale(0)");
  rejects({.kappa0 = 0.0}, "kappa0");
  rejects({.alpha0 = -1.0}, "alpha0");
  rejects({.beta0 = kNaN}, "beta0");
  rejects({.prune_below = 0.5}, "prune_below");
  rejects({.prune_below = -1e-9}, "prune_below");
  rejects({.max_run_length = 0}, "max_run_length");
  rejects({.max_run_length = 2000000}, "max_run_length");
  rejects({.min_segment_frames = 0}, "min_segment_frames");
  rejects({.confirm_probability = 1.0}, "confirm_probability");
  rejects({.confirm_frames = 0}, "confirm_frames");
}

TEST(Segmentation, RejectsBadFramesAndStaysUnchanged) {
  OnlineChangePointDetector a(3, {}), b(3, {});
  for (int t = 0; t < 5; ++t) {
    a.Push(Eigen::Vector3d(t, 1, 2));
    b.Push(Eigen::Vector3d(t, 1, 2));
  }
  try {
    a.Push(Eigen::Vector3d(0, 1, kNaN));
    ADD_FAILURE() << "NaN accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("frame 5, dimension 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(a.Push(Eigen::Vector2d(0, 1)), InvalidArgument);
  EXPECT_THROW(a.Push(Eigen::Vector3d(0, 1e200, 0)), InvalidArgument);
  EXPECT_THROW(a.Push(Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0)),
               InvalidArgument);
  EXPECT_EQ(a.frames(), 5);
  a.Push(Eigen::Vector3d(5, 1, 2));
  b.Push(Eigen::Vector3d(5, 1, 2));
  EXPECT_EQ(a.RunLengthPosterior(), b.RunLengthPosterior());
}

}  // namespace
}  // namespace apprentice::assist
