// SPDX-License-Identifier: Apache-2.0
// Tests of generate/gmr: GMR against the closed-form conditional of a single
// Gaussian and against a brute-force conditional of a mixture (numerical
// integration of the joint density), the log-space weights far from every
// component, time statistics on hand-made posteriors, GMR over time on an
// HMM, the joint (t, x) mixture, and invalid input.

#include "apprentice/generate/gmr.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "apprentice/core/error.h"
#include "test_util.h"

namespace apprentice::generate {
namespace {

Eigen::MatrixXd RandomSpd(Eigen::Index d, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd a(d, d);
  for (Eigen::Index i = 0; i < d; ++i)
    for (Eigen::Index j = 0; j < d; ++j) a(i, j) = n(rng);
  return a * a.transpose() + 0.5 * Eigen::MatrixXd::Identity(d, d);
}

GaussianMixture Single(const Eigen::VectorXd& mu, const Eigen::MatrixXd& s) {
  return {Eigen::VectorXd::Ones(1), {mu}, {s}};
}

TEST(GaussianMixtureRegression, SingleGaussianIsItsClosedFormConditional) {
  Eigen::VectorXd mu(4);
  mu << 0.5, -1, 2, 0.25;
  const Eigen::MatrixXd s = RandomSpd(4, 7);
  // Inputs {0, 2}, outputs {3, 1} (any order), dimension-by-dimension selection.
  const std::vector<Eigen::Index> in = {0, 2}, out = {3, 1};
  const GaussianMixtureRegression gmr(Single(mu, s), in, out);
  Eigen::Matrix2d sii, soi, soo;
  Eigen::Vector2d mi, mo;
  for (int r = 0; r < 2; ++r) {
    mi(r) = mu(in[r]);
    mo(r) = mu(out[r]);
    for (int c = 0; c < 2; ++c) {
      sii(r, c) = s(in[r], in[c]);
      soi(r, c) = s(out[r], in[c]);
      soo(r, c) = s(out[r], out[c]);
    }
  }
  const Eigen::Matrix2d gain = soi * sii.inverse();
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(3, -1), Eigen::Vector2d(-7, 4)}) {
    const GmrPrediction p = gmr.Predict(x);
    const Eigen::Vector2d mean = mo + gain * (x - mi);
    const Eigen::Matrix2d cov = soo - gain * soi.transpose();
    EXPECT_LE((p.mean - mean).cwiseAbs().maxCoeff(),
              1e-12 * std::max(1.0, mean.cwiseAbs().maxCoeff()));
    EXPECT_LE((p.covariance - cov).cwiseAbs().maxCoeff(), 1e-12 * cov.cwiseAbs().maxCoeff());
    EXPECT_EQ(p.responsibilities.size(), 1);
    EXPECT_EQ(p.responsibilities(0), 1.0);
  }
}

TEST(GaussianMixtureRegression, MatchesTheBruteForceConditionalOfAMixture) {
  // Three components over (x, y): the conditional density p(y | x) is
  // proportional to the joint mixture density along the line x = x0,
  // integrated on a fine grid (the Riemann sum of a smooth, Gaussian-tailed
  // density on a uniform grid converges faster than any power of the step).
  GaussianMixture m;
  m.priors = Eigen::Vector3d(0.2, 0.5, 0.3);
  m.means = {Eigen::Vector2d(-1, 2), Eigen::Vector2d(0.5, -1), Eigen::Vector2d(2, 0.5)};
  Eigen::Matrix2d a, b, c;
  a << 0.5, 0.3, 0.3, 0.8;
  b << 1.0, -0.6, -0.6, 0.9;
  c << 0.3, 0.0, 0.0, 0.2;
  m.covariances = {a, b, c};
  const GaussianMixtureRegression gmr(m, {0}, {1});
  auto density = [&](double x, double y) {
    double sum = 0;
    for (size_t k = 0; k < 3; ++k) {
      const Eigen::Vector2d d = Eigen::Vector2d(x, y) - m.means[k];
      const Eigen::Matrix2d& s = m.covariances[k];
      sum += m.priors(static_cast<Eigen::Index>(k)) * std::exp(-0.5 * d.dot(s.inverse() * d)) /
             (2 * std::numbers::pi * std::sqrt(s.determinant()));
    }
    return sum;
  };
  for (double x0 : {-2.0, -0.3, 0.9, 2.5}) {
    double z = 0, first = 0, second = 0;
    const double step = 1e-3;
    for (double y = -15; y <= 15; y += step) {
      const double p = density(x0, y);
      z += p;
      first += p * y;
      second += p * y * y;
    }
    const double mean = first / z, var = second / z - mean * mean;
    const GmrPrediction p = gmr.Predict(Eigen::VectorXd::Constant(1, x0));
    EXPECT_NEAR(p.mean(0), mean, 1e-9) << x0;
    EXPECT_NEAR(p.covariance(0, 0), var, 1e-9) << x0;
    EXPECT_NEAR(p.responsibilities.sum(), 1.0, 1e-15);
  }
}

TEST(GaussianMixtureRegression, FarFromEveryComponentTheNearestTakesTheWeight) {
  GaussianMixture m;
  m.priors = Eigen::Vector2d(0.5, 0.5);
  m.means = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 10)};
  m.covariances = {Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity()};
  const GaussianMixtureRegression gmr(m, {0}, {1});
  // At x = 1e4 both densities underflow to 0 in linear space (exp(-5e7)).
  const GmrPrediction p = gmr.Predict(Eigen::VectorXd::Constant(1, 1e4));
  EXPECT_TRUE(p.mean.allFinite());
  EXPECT_EQ(p.responsibilities(1), 1.0);
  EXPECT_EQ(p.mean(0), 10.0);
  const GmrTrajectory t = gmr.PredictEach(std::vector<double>{-1e4, 0.5, 1e4});
  ASSERT_EQ(t.mean.rows(), 3);
  EXPECT_EQ(t.responsibilities(0, 0), 1.0);
  EXPECT_NEAR(t.responsibilities.row(1).sum(), 1.0, 1e-15);
}

TEST(GaussianMixtureRegression, RejectsInvalidInput) {
  const Eigen::Vector2d mu(0, 0);
  Eigen::Matrix2d indefinite;
  indefinite << 1, 2, 2, 1;
  APPRENTICE_EXPECT_THROW_WITH(GaussianMixtureRegression(Single(mu, indefinite), {0}, {1}),
                               InvalidArgument, "component 0: expected a positive definite");
  Eigen::Matrix2d asymmetric;
  asymmetric << 1, 0.5, 0.2, 1;
  APPRENTICE_EXPECT_THROW_WITH(GaussianMixtureRegression(Single(mu, asymmetric), {0}, {1}),
                               InvalidArgument, "component 0: expected a symmetric covariance");
  APPRENTICE_EXPECT_THROW_WITH(
      GaussianMixtureRegression(Single(Eigen::Vector3d(0, 0, 0), Eigen::Matrix2d::Identity()), {0},
                                {1}),
      InvalidArgument, "expected a mean of 3 and a 3 x 3 covariance, found 3 and 2 x 2");
  const GaussianMixture ok = Single(mu, Eigen::Matrix2d::Identity());
  APPRENTICE_EXPECT_THROW_WITH(GaussianMixtureRegression(ok, {0}, {0}), InvalidArgument,
                               "found 0 twice");
  APPRENTICE_EXPECT_THROW_WITH(GaussianMixtureRegression(ok, {0}, {2}), InvalidArgument,
                               "expected output dimensions in [0, 2), found 2");
  APPRENTICE_EXPECT_THROW_WITH(GaussianMixtureRegression(ok, {}, {1}), InvalidArgument,
                               "expected at least 1 input dimension, found 0");
  GaussianMixture negative = ok;
  negative.priors(0) = -1;
  APPRENTICE_EXPECT_THROW_WITH(GaussianMixtureRegression(negative, {0}, {1}), InvalidArgument,
                               "expected finite priors >= 0 with a positive sum");
  GaussianMixture missing = ok;
  missing.covariances.clear();
  APPRENTICE_EXPECT_THROW_WITH(GaussianMixtureRegression(missing, {0}, {1}), InvalidArgument,
                               "expected 1 means and covariances (one per prior), found 1 and 0");
  const GaussianMixtureRegression gmr(ok, {0}, {1});
  APPRENTICE_EXPECT_THROW_WITH(gmr.Predict(Eigen::VectorXd::Zero(2)), InvalidArgument,
                               "expected an input of 1 values, found 2");
  APPRENTICE_EXPECT_THROW_WITH(
      gmr.Predict(Eigen::VectorXd::Constant(1, std::numeric_limits<double>::quiet_NaN())),
      InvalidArgument, "expected a finite input");
}

TEST(TimeStatistics, WeightedByHandMadePosteriors) {
  // Sequence 1 (T = 3, normalised times 0, 0.5, 1): gamma rows (1, 0),
  // (0.5, 0.5), (0, 1). Sequence 2 (T = 2, times 0, 1): (1, 0), (0.25, 0.75).
  models::LogLikelihoodMatrix g1(3, 2), g2(2, 2);
  g1 << 1, 0, 0.5, 0.5, 0, 1;
  g2 << 1, 0, 0.25, 0.75;
  const std::vector<models::LogLikelihoodMatrix> gammas = {g1, g2};
  const TimeStatistics s = EstimateTimeStatistics(gammas);
  // State 0: weights 1, 0.5, 1, 0.25 at times 0, 0.5, 0, 1: occupancy 2.75,
  // mean 0.5/2.75; state 1: weights 0.5, 1, 0.75 at 0.5, 1, 1: mean 2/2.25.
  EXPECT_DOUBLE_EQ(s.occupancy(0), 2.75);
  EXPECT_DOUBLE_EQ(s.occupancy(1), 2.25);
  const double m0 = 0.5 / 2.75, m1 = 2.0 / 2.25;
  EXPECT_DOUBLE_EQ(s.means(0), m0);
  EXPECT_DOUBLE_EQ(s.means(1), m1);
  const double v0 =
      (2 * m0 * m0 + 0.5 * (0.5 - m0) * (0.5 - m0) + 0.25 * (1 - m0) * (1 - m0)) / 2.75;
  const double v1 = (0.5 * (0.5 - m1) * (0.5 - m1) + 1.75 * (1 - m1) * (1 - m1)) / 2.25;
  EXPECT_NEAR(s.variances(0), v0, 1e-15);
  EXPECT_NEAR(s.variances(1), v1, 1e-15);
  // In frames: the same weights at frames 0, 1, 2 and 0, 1.
  const TimeStatistics f = EstimateTimeStatistics(gammas, {.axis = TimeAxis::kFrames});
  EXPECT_DOUBLE_EQ(f.means(0), (0.5 * 1 + 0.25 * 1) / 2.75);
  // A state that is never occupied: floored variance, no weight.
  models::LogLikelihoodMatrix g3(2, 3);
  g3 << 1, 0, 0, 0, 1, 0;
  const std::vector<models::LogLikelihoodMatrix> unused = {g3};
  const TimeStatistics u = EstimateTimeStatistics(unused, {.variance_floor = 1e-4});
  EXPECT_EQ(u.occupancy(2), 0.0);
  EXPECT_EQ(u.variances(0), 1e-4);  // A single instant: the floor.
  const FrameMatrix h = TimeResponsibilities(u, std::vector<double>{0.0, 0.5, 1.0});
  EXPECT_EQ(h(1, 2), 0.0);
  EXPECT_NEAR(h(1, 0), 0.5, 1e-15);
}

TEST(TimeResponsibilities, SumToOneAndStayFiniteFarFromEveryState) {
  TimeStatistics s;
  s.means = Eigen::Vector3d(0.1, 0.5, 0.9);
  s.variances = Eigen::Vector3d(0.01, 0.02, 0.0025);
  s.occupancy = Eigen::Vector3d(1, 1, 1);
  const std::vector<double> times = {-1e6, -3, 0, 0.3, 0.5, 0.77, 1, 40, 1e6};
  const FrameMatrix h = TimeResponsibilities(s, times);
  for (Eigen::Index j = 0; j < h.rows(); ++j) {
    EXPECT_TRUE(h.row(j).allFinite()) << j;
    EXPECT_NEAR(h.row(j).sum(), 1.0, 1e-15) << j;
  }
  // Far from every state the log densities -(t - mu)^2 / (2 var) are
  // dominated by 1/var: the state with the largest variance takes the whole
  // weight on both sides.
  EXPECT_EQ(h(0, 1), 1.0);
  EXPECT_EQ(h(8, 1), 1.0);
  // Seed 004 eq. 1 by hand at t = 0.3.
  double sum = 0;
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    p(i) = std::exp(-0.5 * std::pow(0.3 - s.means(i), 2) / s.variances(i)) /
           std::sqrt(2 * std::numbers::pi * s.variances(i));
    sum += p(i);
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(h(3, i), p(i) / sum, 1e-14) << i;
  APPRENTICE_EXPECT_THROW_WITH(
      TimeResponsibilities(s, std::vector<double>{std::numeric_limits<double>::infinity()}),
      InvalidArgument, "expected finite times, found inf at 0");
}

TEST(RegressOverTime, WeightsTheStatesOutputGaussiansByTheTimeResponsibilities) {
  TimeStatistics s;
  s.means = Eigen::Vector2d(0.25, 0.75);
  s.variances = Eigen::Vector2d(0.01, 0.01);
  s.occupancy = Eigen::Vector2d(3, 3);
  Eigen::MatrixXd means(2, 2), variances(2, 2);
  means << 0, 1, 4, -1;
  variances << 0.1, 0.2, 0.3, 0.4;
  const std::vector<double> times = UniformTimes(5);
  EXPECT_EQ(times, (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
  const GmrTrajectory g = RegressOverTime(s, means, variances, times);
  ASSERT_EQ(g.mean.rows(), 5);
  ASSERT_EQ(g.covariances.size(), 5u);
  // Midway both states weigh 1/2: mean (2, 0), covariance the average of the
  // diagonals plus the spread of the means, 1/2 (d d^T) with d = (2, -1) each.
  EXPECT_NEAR(g.mean(2, 0), 2.0, 1e-15);
  EXPECT_NEAR(g.mean(2, 1), 0.0, 1e-15);
  Eigen::Matrix2d expected;
  expected << 0.2 + 4, -2, -2, 0.3 + 1;
  EXPECT_LE((g.covariances[2] - expected).cwiseAbs().maxCoeff(), 1e-14);
  // At a state's own time the other weighs e^-12.5 relative: nearly that state.
  const double w = 1 / (1 + std::exp(-12.5));
  EXPECT_NEAR(g.mean(1, 0), 4 * (1 - w), 1e-15);
  APPRENTICE_EXPECT_THROW_WITH(RegressOverTime(s, means.topRows(1), variances, times),
                               InvalidArgument, "expected state means and variances of 2 states");
  Eigen::MatrixXd zero = variances;
  zero(1, 1) = 0;
  APPRENTICE_EXPECT_THROW_WITH(RegressOverTime(s, means, zero, times), InvalidArgument,
                               "expected finite means and variances > 0");
}

TEST(JointTimeMixture, CarriesTheTimeOutputCovarianceOfSeed004) {
  // One state and observations x = 2 - 3 t (t normalised): the joint mixture
  // is one Gaussian over (t, x) whose regression is the line itself, which
  // the time-independent RegressOverTime cannot give (its mean is constant).
  Eigen::MatrixXd mean(1, 1), var(1, 1);
  mean << 0.5;
  var << 1.0;
  const models::Hmm<models::GaussianDiagEmission> hmm(
      models::StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1)),
      models::GaussianDiagEmission(mean, var));
  std::vector<FrameMatrix> data;
  for (Eigen::Index frames : {11, 21}) {
    FrameMatrix x(frames, 1);
    for (Eigen::Index t = 0; t < frames; ++t) x(t, 0) = 2 - 3.0 * t / (frames - 1);
    data.push_back(x);
  }
  std::vector<ConstFramesView> views;
  for (const auto& x : data) views.emplace_back(x.data(), x.rows(), x.cols());
  const GaussianMixture m = JointTimeMixture(hmm, views);
  ASSERT_EQ(m.means.size(), 1u);
  EXPECT_NEAR(m.means[0](0), 0.5, 1e-12);
  EXPECT_NEAR(m.means[0](1), 0.5, 1e-12);
  const GaussianMixtureRegression gmr(m, {0}, {1});
  const GmrTrajectory g = gmr.PredictEach(UniformTimes(7));
  for (Eigen::Index j = 0; j < 7; ++j) {
    EXPECT_NEAR(g.mean(j, 0), 2 - 3.0 * j / 6.0, 1e-4) << j;
    EXPECT_LT(g.covariances[static_cast<size_t>(j)](0, 0), 1e-3) << j;
  }
  const TimeStatistics ts = EstimateTimeStatistics(hmm, views);
  EXPECT_NEAR(ts.means(0), 0.5, 1e-12);
  FrameMatrix with_nan = data[0];
  with_nan(3, 0) = std::numeric_limits<double>::quiet_NaN();
  const std::vector<ConstFramesView> bad = {ConstFramesView(with_nan.data(), 11, 1)};
  APPRENTICE_EXPECT_THROW_WITH(JointTimeMixture(hmm, bad), InvalidArgument,
                               "expected observations without missing values");
}

TEST(TimeStatistics, RejectsInvalidInput) {
  const std::vector<models::LogLikelihoodMatrix> none;
  APPRENTICE_EXPECT_THROW_WITH(EstimateTimeStatistics(none), InvalidArgument,
                               "expected at least 1 sequence of posteriors, found 0");
  models::LogLikelihoodMatrix a(2, 2), b(2, 3);
  a << 1, 0, 0, 1;
  b << 1, 0, 0, 0, 1, 0;
  const std::vector<models::LogLikelihoodMatrix> mixed = {a, b};
  APPRENTICE_EXPECT_THROW_WITH(EstimateTimeStatistics(mixed), InvalidArgument,
                               "expected posteriors of 2 states in every sequence, found 3 in "
                               "sequence 1");
  models::LogLikelihoodMatrix negative = a;
  negative(0, 1) = -0.1;
  const std::vector<models::LogLikelihoodMatrix> neg = {negative};
  APPRENTICE_EXPECT_THROW_WITH(EstimateTimeStatistics(neg), InvalidArgument,
                               "expected finite posteriors >= 0");
  const std::vector<models::LogLikelihoodMatrix> ok = {a};
  APPRENTICE_EXPECT_THROW_WITH(EstimateTimeStatistics(ok, {.variance_floor = 0}), InvalidArgument,
                               "expected a positive finite value, found 0");
  APPRENTICE_EXPECT_THROW_WITH(UniformTimes(0), InvalidArgument,
                               "expected at least 1 time, found 0");
}

}  // namespace
}  // namespace apprentice::generate
