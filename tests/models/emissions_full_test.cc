// SPDX-License-Identifier: Apache-2.0
// Full-covariance Gaussian and Gaussian-mixture emissions: log-likelihoods
// against scipy.stats.multivariate_normal (marginals for missing dimensions)
// and a brute-force numpy log-sum-exp (fixtures written once by
// tests/reference/make_emission_fixtures.py), the diagonal special case
// against GaussianDiagEmission, the M-step against hand-computed exact EM for
// missing data, EM monotonicity and recovery of a sampled model, and
// degenerate data.

#include "apprentice/models/emissions_full.h"
#include "apprentice/train/baum_welch.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "apprentice/core/error.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "em_test_util.h"
#include "test_util.h"

namespace apprentice::models {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using testing::EmRun;
using testing::ExpectMonotone;
using ::testing::HasSubstr;
using testing::RunEm;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A fixture of tests/data/reference/emissions/: a header row, then rows of
// numbers ("nan" = NaN).
FrameMatrix ReadFixture(const std::string& name) {
  return apprentice::testing::ReadReferenceFixture("emissions", name);
}

// Square blocks of a stacked (n*d) x d fixture.
std::vector<Eigen::MatrixXd> Blocks(const FrameMatrix& stacked) {
  const Eigen::Index d = stacked.cols();
  std::vector<Eigen::MatrixXd> out;
  for (Eigen::Index r = 0; r < stacked.rows(); r += d) out.push_back(stacked.middleRows(r, d));
  return out;
}

ConstFramesView View(const FrameMatrix& m) { return ConstFramesView(m.data(), m.rows(), m.cols()); }

// Frames [start, start + count) of m.
ConstFramesView Rows(const FrameMatrix& m, Eigen::Index start, Eigen::Index count) {
  return ConstFramesView(m.row(start).data(), count, m.cols());
}

// Within `tolerance`, absolute for |expected| <= 1 and relative above.
::testing::AssertionResult Near(const Eigen::Ref<const Eigen::MatrixXd>& actual,
                                const Eigen::Ref<const Eigen::MatrixXd>& expected,
                                double tolerance) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure()
           << "shape " << actual.rows() << "x" << actual.cols() << ", expected " << expected.rows()
           << "x" << expected.cols();
  }
  for (Eigen::Index r = 0; r < actual.rows(); ++r) {
    for (Eigen::Index c = 0; c < actual.cols(); ++c) {
      const double a = actual(r, c), e = expected(r, c);
      if (!(std::abs(a - e) <= tolerance * std::max(1.0, std::abs(e)))) {
        return ::testing::AssertionFailure()
               << "(" << r << ", " << c << "): " << a << ", expected " << e;
      }
    }
  }
  return ::testing::AssertionSuccess();
}

Eigen::MatrixXd Mat2(double a, double b, double c, double d) {
  Eigen::MatrixXd m(2, 2);
  m << a, b, c, d;
  return m;
}

// Sampled state path of a chain (no exits), seeded.
std::vector<int> SamplePath(const StateChain& chain, Eigen::Index frames, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto draw = [&](const Eigen::VectorXd& p) {
    double r = u(rng);
    for (Eigen::Index i = 0; i + 1 < p.size(); ++i) {
      if ((r -= p(i)) < 0.0) return static_cast<int>(i);
    }
    return static_cast<int>(p.size() - 1);
  };
  std::vector<int> path;
  path.push_back(draw(chain.initial()));
  for (Eigen::Index t = 1; t < frames; ++t) {
    path.push_back(draw(chain.transitions().row(path.back()).transpose()));
  }
  return path;
}

// mu + L z for z ~ N(0, I).
void SampleGaussian(const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov, std::mt19937_64& rng,
                    double* frame) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd z(mean.size());
  for (Eigen::Index d = 0; d < z.size(); ++d) z(d) = normal(rng);
  const Eigen::VectorXd x = mean + Eigen::LLT<Eigen::MatrixXd>(cov).matrixL() * z;
  for (Eigen::Index d = 0; d < x.size(); ++d) frame[d] = x(d);
}

// Uniform values in [-scale, scale), seeded.
FrameMatrix Uniform(Eigen::Index rows, Eigen::Index cols, double scale, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  FrameMatrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

void PunchHoles(FrameMatrix& x, double fraction, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (u(rng) < fraction) x.data()[i] = kNaN;
  }
}

std::vector<ConstFramesView> Views(const std::vector<FrameMatrix>& data) {
  std::vector<ConstFramesView> views;
  for (const auto& x : data) views.push_back(View(x));
  return views;
}

void ExpectFiniteAndPositiveDefinite(const GaussianFullEmission& e) {
  EXPECT_TRUE(e.means().allFinite());
  for (const auto& c : e.covariances()) {
    EXPECT_TRUE(c.allFinite());
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(c).info(), Eigen::Success);
  }
}

// ---------------------------------------------------------------------------
// Log-likelihoods against the reference values.

TEST(GaussianFullEmissionTest, MatchesScipyIncludingMarginalsOfMissingDimensions) {
  const FrameMatrix frames = ReadFixture("frames.csv");
  ASSERT_EQ(frames.rows(), 40);
  const GaussianFullEmission e(ReadFixture("full_means.csv"),
                               Blocks(ReadFixture("full_covariances.csv")));
  EXPECT_EQ(e.num_states(), 3);
  EXPECT_EQ(e.num_dimensions(), 4);
  LogLikelihoodMatrix l;
  e.LogLikelihood(View(frames), l);
  // scipy.stats.multivariate_normal.logpdf of x_o under (mu_o, Sigma_oo).
  EXPECT_TRUE(Near(l, ReadFixture("full_loglik.csv"), 1e-10));
  // Frames 17 and 30 have every value missing: likelihood exactly 1.
  EXPECT_EQ(l.row(17), Eigen::RowVector3d::Zero());
  EXPECT_EQ(l.row(30), Eigen::RowVector3d::Zero());
  // The Cholesky factor reproduces the covariance.
  EXPECT_TRUE(Near(e.cholesky(1) * e.cholesky(1).transpose(), e.covariances()[1], 1e-13));
}

GaussianMixtureFullEmission FixtureMixture() {
  const FrameMatrix weights = ReadFixture("gmm_weights.csv");
  const FrameMatrix means = ReadFixture("gmm_means.csv");
  const std::vector<Eigen::MatrixXd> covs = Blocks(ReadFixture("gmm_covariances.csv"));
  const Eigen::Index n = weights.rows(), k = weights.cols();
  std::vector<GaussianMixtureFullEmission::ComponentMatrix> m;
  std::vector<std::vector<Eigen::MatrixXd>> c;
  for (Eigen::Index i = 0; i < n; ++i) {
    m.push_back(means.middleRows(i * k, k));
    c.emplace_back(covs.begin() + i * k, covs.begin() + (i + 1) * k);
  }
  return GaussianMixtureFullEmission(weights, std::move(m), std::move(c));
}

TEST(GaussianMixtureFullEmissionTest, MatchesBruteForceLogSumExp) {
  const FrameMatrix frames = ReadFixture("frames.csv");
  const GaussianMixtureFullEmission e = FixtureMixture();
  EXPECT_EQ(e.num_states(), 3);
  EXPECT_EQ(e.num_components(), 2);
  EXPECT_EQ(e.num_dimensions(), 4);
  LogLikelihoodMatrix components, l;
  e.ComponentLogLikelihoods(View(frames), components);
  // log w_ik + scipy multivariate_normal.logpdf (marginal where values are missing).
  EXPECT_TRUE(Near(components, ReadFixture("gmm_components.csv"), 1e-10));
  e.LogLikelihood(View(frames), l);
  // numpy max-shifted log-sum-exp over each state's components.
  EXPECT_TRUE(Near(l, ReadFixture("gmm_loglik.csv"), 1e-10));
  // All-missing frames: Sigma_k w_ik * 1 = 1.
  EXPECT_NEAR(l(17, 0), 0.0, 1e-15);
  EXPECT_NEAR(l(30, 2), 0.0, 1e-15);
}

TEST(GaussianFullEmissionTest, DiagonalCovarianceEqualsTheDiagonalEmission) {
  // A diagonal Sigma factorises the density over dimensions: the full emission
  // must agree with GaussianDiagEmission, missing values included.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.2, 3.0);
  const Eigen::MatrixXd means = Uniform(4, 3, 5.0, 12);
  Eigen::MatrixXd variances(4, 3);
  for (Eigen::Index i = 0; i < variances.size(); ++i) variances.data()[i] = u(rng);
  std::vector<Eigen::MatrixXd> covs;
  for (Eigen::Index i = 0; i < 4; ++i) covs.push_back(variances.row(i).asDiagonal());
  FrameMatrix x = Uniform(50, 3, 6.0, 13);
  PunchHoles(x, 0.3, rng);
  LogLikelihoodMatrix full, diag;
  GaussianFullEmission(means, covs).LogLikelihood(View(x), full);
  GaussianDiagEmission(means, variances).LogLikelihood(View(x), diag);
  EXPECT_TRUE(Near(full, diag, 1e-12));
}

TEST(GaussianFullEmissionTest, RejectsInvalidParametersAndFrames) {
  const Eigen::MatrixXd means = Eigen::MatrixXd::Zero(2, 2);
  const Eigen::MatrixXd good = Mat2(1.0, 0.5, 0.5, 1.0);
  // Symmetric but indefinite (eigenvalues 3 and -1): named by its state.
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianFullEmission(means, {good, Mat2(1.0, 2.0, 2.0, 1.0)});
              }),
              HasSubstr("covariance of state 1 is not positive definite"));
  // Positive semi-definite only.
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianFullEmission(means, {Mat2(1.0, 1.0, 1.0, 1.0), good});
              }),
              HasSubstr("covariance of state 0 is not positive definite"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianFullEmission(means, {good, Mat2(1.0, 0.5, 0.25, 1.0)});
              }),
              HasSubstr("covariance of state 1 is not symmetric: (1, 0) = 0.25 but (0, 1) = 0.5"));
  EXPECT_THAT(InvalidArgumentMessage([&] { GaussianFullEmission(means, {good}); }),
              HasSubstr("means 2×2 and 1 covariances"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianFullEmission(means, {good, Eigen::MatrixXd::Identity(3, 3)});
              }),
              HasSubstr("covariance of state 1 is 3×3, expected 2×2"));
  Eigen::MatrixXd bad_mean = means;
  bad_mean(1, 0) = kNaN;
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianFullEmission(bad_mean, {good, good});
              }),
              HasSubstr("mean (1, 0) is nan"));
  Eigen::MatrixXd inf_cov = good;
  inf_cov(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianFullEmission(means, {good, inf_cov});
              }),
              HasSubstr("covariance of state 1 has entry (0, 0) = inf"));
  const GaussianFullEmission e(means, {good, good});
  FrameMatrix three = FrameMatrix::Zero(2, 3);
  LogLikelihoodMatrix l;
  EXPECT_THAT(InvalidArgumentMessage([&] { e.LogLikelihood(View(three), l); }),
              HasSubstr("frames have 3 dimensions, expected 2"));
  EXPECT_THAT(
      InvalidArgumentMessage([&] { e.Maximize(e.MakeAccumulator(), {.variance_floor = 0.0}); }),
      HasSubstr("variance floor 0, expected a positive number"));
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { e.Maximize(e.MakeAccumulator(), {.covariance_regularization = -1.0}); }),
              HasSubstr("covariance regularization -1, expected a number ≥ 0"));
}

// ---------------------------------------------------------------------------
// The M-step.

// One state, mu = 0, Sigma = [[1, 1/2], [1/2, 1]]; frames (1, 2), (3, NaN), (NaN, NaN).
// Exact EM fills x_2 of the second frame with E[x_2 | x_1 = 3] = 1/2*3 = 1.5 and
// adds Var[x_2 | x_1] = 1 - 1/4 = 0.75 to its square; the all-missing frame is
// skipped. By hand: Sigmagamma = 2, Sigmax = (4, 3.5), Sigmaxx^T = [[10, 6.5], [6.5, 7]], so
// mu' = (2, 1.75) and Sigma' = Sigmaxx^T/2 - mu'mu'^T = [[1, -0.25], [-0.25, 0.4375]].
TEST(GaussianFullEmissionTest, MissingValuesGetExactEmConditionalExpectations) {
  const GaussianFullEmission e(Eigen::MatrixXd::Zero(1, 2), {Mat2(1.0, 0.5, 0.5, 1.0)});
  FrameMatrix x(3, 2);
  x << 1.0, 2.0, 3.0, kNaN, kNaN, kNaN;
  const LogLikelihoodMatrix gamma = LogLikelihoodMatrix::Ones(3, 1);
  GaussianFullEmission::Accumulator acc = e.MakeAccumulator();
  acc.Add(View(x), gamma);
  EXPECT_EQ(acc.state_weights()(0), 2.0);
  const GaussianFullEmission m = e.Maximize(acc, {});
  EXPECT_TRUE(Near(m.means(), Eigen::RowVector2d(2.0, 1.75), 1e-14));
  EXPECT_TRUE(Near(m.covariances()[0], Mat2(1.0, -0.25, -0.25, 0.4375), 1e-14));
  // covariance_regularization is added to the diagonal.
  const GaussianFullEmission r = e.Maximize(acc, {.covariance_regularization = 0.5});
  EXPECT_TRUE(Near(r.covariances()[0], Mat2(1.5, -0.25, -0.25, 0.9375), 1e-14));
  // Merging two halves gives the statistics of the whole (up to rounding).
  GaussianFullEmission::Accumulator a = e.MakeAccumulator(), b = e.MakeAccumulator();
  a.Add(Rows(x, 0, 1), gamma.topRows(1));
  b.Add(Rows(x, 1, 2), gamma.bottomRows(2));
  a.Merge(b);
  EXPECT_TRUE(Near(e.Maximize(a, {}).covariances()[0], m.covariances()[0], 1e-14));
}

TEST(GaussianFullEmissionTest, StatisticsFarFromTheOriginKeepTheirPrecision) {
  // Data at 1e8 with unit spread: E[xx^T] - mumu^T in raw sums would lose all
  // digits (1e16 - 1e16); the accumulator centres on the current mean.
  const double offset = 1e8;
  const GaussianFullEmission e(Eigen::RowVector2d(offset, -offset),
                               {Eigen::MatrixXd::Identity(2, 2)});
  FrameMatrix x(4, 2);
  x << 1, 0, -1, 0, 0, 2, 0, -2;
  x.col(0).array() += offset;
  x.col(1).array() -= offset;
  GaussianFullEmission::Accumulator acc = e.MakeAccumulator();
  acc.Add(View(x), LogLikelihoodMatrix::Ones(4, 1));
  const GaussianFullEmission m = e.Maximize(acc, {});
  // Population covariance: diag(2/4, 8/4).
  EXPECT_TRUE(Near(m.covariances()[0], Mat2(0.5, 0.0, 0.0, 2.0), 1e-12));
  EXPECT_EQ(m.means()(0, 0), offset);
}

TEST(GaussianFullEmissionTest, DegenerateDataGivesPositiveDefiniteCovariances) {
  const GaussianFullEmission e(Eigen::MatrixXd::Zero(1, 2), {Eigen::MatrixXd::Identity(2, 2)});
  const LogLikelihoodMatrix gamma = LogLikelihoodMatrix::Ones(3, 1);
  // Collinear frames (x_2 = 2 x_1): the sample covariance [[2/3, 4/3], [4/3, 8/3]]
  // is singular; its zero eigenvalue is raised to the floor, the other (10/3) kept.
  FrameMatrix collinear(3, 2);
  collinear << 1, 2, 2, 4, 3, 6;
  GaussianFullEmission::Accumulator acc = e.MakeAccumulator();
  acc.Add(View(collinear), gamma);
  const GaussianFullEmission m = e.Maximize(acc, {.variance_floor = 1e-3});
  ExpectFiniteAndPositiveDefinite(m);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m.covariances()[0]);
  EXPECT_NEAR(eig.eigenvalues()(0), 1e-3, 1e-12);
  EXPECT_NEAR(eig.eigenvalues()(1), 10.0 / 3.0, 1e-12);
  LogLikelihoodMatrix l;
  m.LogLikelihood(View(collinear), l);
  EXPECT_TRUE(l.allFinite());
  // A constant dimension: its variance is the floor.
  FrameMatrix constant(3, 2);
  constant << 1, 5, 2, 5, 3, 5;
  GaussianFullEmission::Accumulator c = e.MakeAccumulator();
  c.Add(View(constant), gamma);
  const GaussianFullEmission k = e.Maximize(c, {.variance_floor = 1e-4});
  ExpectFiniteAndPositiveDefinite(k);
  EXPECT_NEAR(k.covariances()[0](1, 1), 1e-4, 1e-15);
  EXPECT_NEAR(k.covariances()[0](0, 0), 2.0 / 3.0, 1e-12);
  // One frame (fewer frames than dimensions): the covariance is floor * I.
  GaussianFullEmission::Accumulator one = e.MakeAccumulator();
  one.Add(Rows(constant, 0, 1), gamma.topRows(1));
  EXPECT_TRUE(Near(e.Maximize(one, {.variance_floor = 1e-2}).covariances()[0],
                   Mat2(1e-2, 0.0, 0.0, 1e-2), 1e-15));
  // A state without responsibility keeps its parameters.
  const GaussianFullEmission two(Eigen::MatrixXd::Zero(2, 2),
                                 {Eigen::MatrixXd::Identity(2, 2), Mat2(2.0, 0.5, 0.5, 1.0)});
  GaussianFullEmission::Accumulator none = two.MakeAccumulator();
  LogLikelihoodMatrix only_first(3, 2);
  only_first << 1, 0, 1, 0, 1, 0;
  none.Add(View(collinear), only_first);
  const GaussianFullEmission kept = two.Maximize(none, {});
  EXPECT_EQ(kept.means().row(1), two.means().row(1));
  EXPECT_EQ(kept.covariances()[1], two.covariances()[1]);
  EXPECT_EQ(none.state_weights()(1), 0.0);
}

// ---------------------------------------------------------------------------
// Training.

struct SampledData {
  std::vector<FrameMatrix> sequences;
};

// Two states in 2-D with opposite correlations.
Hmm<GaussianFullEmission> TrueFullModel() {
  Eigen::MatrixXd means(2, 2);
  means << -2.0, 1.0, 2.0, -1.0;
  return Hmm<GaussianFullEmission>(
      StateChain(Eigen::Vector2d(0.6, 0.4), Mat2(0.9, 0.1, 0.2, 0.8)),
      GaussianFullEmission(means, {Mat2(1.0, 0.6, 0.6, 0.8), Mat2(0.5, -0.3, -0.3, 1.2)}));
}

SampledData SampleFull(const Hmm<GaussianFullEmission>& hmm, int sequences, Eigen::Index frames,
                       double missing, uint64_t seed) {
  std::mt19937_64 rng(seed);
  SampledData data;
  for (int s = 0; s < sequences; ++s) {
    const std::vector<int> path = SamplePath(hmm.chain(), frames, rng);
    FrameMatrix x(frames, hmm.emission().num_dimensions());
    for (Eigen::Index t = 0; t < frames; ++t) {
      const auto i = static_cast<size_t>(path[static_cast<size_t>(t)]);
      SampleGaussian(hmm.emission().means().row(static_cast<Eigen::Index>(i)).transpose(),
                     hmm.emission().covariances()[i], rng, x.row(t).data());
    }
    PunchHoles(x, missing, rng);
    data.sequences.push_back(std::move(x));
  }
  return data;
}

TEST(GaussianFullEmissionTest, EmNeverLowersTheLikelihoodAndRecoversTheModel) {
  const Hmm<GaussianFullEmission> truth = TrueFullModel();
  // 10% of the values missing: training goes through the conditional expectations.
  const SampledData data = SampleFull(truth, 20, 100, 0.1, 7);
  Eigen::MatrixXd start_means(2, 2);
  start_means << -1.0, 0.0, 1.0, 0.0;
  const Hmm<GaussianFullEmission> start(
      StateChain(Eigen::Vector2d(0.5, 0.5), Mat2(0.5, 0.5, 0.5, 0.5)),
      GaussianFullEmission(start_means,
                           {Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(2, 2)}));
  const EmRun<GaussianFullEmission> run = RunEm(start, Views(data.sequences), 40);
  ExpectMonotone(run.log_likelihoods);
  const GaussianFullEmission& e = run.model.emission();
  // 2000 frames, about 1000 per state: estimates within a few standard errors.
  EXPECT_TRUE(Near(e.means(), truth.emission().means(), 0.15));
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(Near(e.covariances()[i], truth.emission().covariances()[i], 0.15)) << i;
  }
  EXPECT_TRUE(Near(run.model.chain().transitions(), truth.chain().transitions(), 0.05));
  // Maximum likelihood: the trained model explains the sample better than the
  // model that generated it.
  double truth_ll = 0.0;
  for (const auto& x : data.sequences) truth_ll += truth.LogLikelihood(View(x));
  EXPECT_GT(run.log_likelihoods.back(), truth_ll);
}

TEST(GaussianFullEmissionTest, TrainsOnDegenerateSequencesWithoutNaN) {
  // State 1 is never entered (initial 0, no transition into it), dimension 1
  // is constant and dimension 2 is a multiple of dimension 0.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  std::vector<FrameMatrix> data;
  for (int s = 0; s < 3; ++s) {
    FrameMatrix x(30, 3);
    for (Eigen::Index t = 0; t < 30; ++t) {
      const double v = normal(rng);
      x.row(t) << v, 4.0, -3.0 * v;
    }
    data.push_back(std::move(x));
  }
  const Hmm<GaussianFullEmission> start(
      StateChain(Eigen::Vector2d(1.0, 0.0), Mat2(1.0, 0.0, 0.5, 0.5)),
      GaussianFullEmission(Eigen::MatrixXd::Zero(2, 3),
                           {Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Identity(3, 3)}));
  const EmRun<GaussianFullEmission> run = RunEm(start, Views(data), 5, {.variance_floor = 1e-3});
  ExpectMonotone(run.log_likelihoods);
  for (double ll : run.log_likelihoods) EXPECT_TRUE(std::isfinite(ll));
  const GaussianFullEmission& e = run.model.emission();
  ExpectFiniteAndPositiveDefinite(e);
  EXPECT_EQ(e.means().row(1), start.emission().means().row(1));  // no data: kept
  EXPECT_EQ(e.covariances()[1], start.emission().covariances()[1]);
  EXPECT_NEAR(e.means()(0, 1), 4.0, 1e-12);
  EXPECT_NEAR(e.covariances()[0](1, 1), 1e-3, 1e-9);
}

Hmm<GaussianMixtureFullEmission> OneStateMixture(const Eigen::MatrixXd& weights,
                                                 const Eigen::MatrixXd& means,
                                                 std::vector<Eigen::MatrixXd> covs) {
  return Hmm<GaussianMixtureFullEmission>(
      StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1)),
      GaussianMixtureFullEmission(weights, {means}, {std::move(covs)}));
}

TEST(GaussianMixtureFullEmissionTest, EmNeverLowersTheLikelihoodAndRecoversTheComponents) {
  // One state, two well-separated correlated components, weights 0.3 / 0.7.
  Eigen::MatrixXd true_means(2, 2);
  true_means << -3.0, 0.0, 3.0, 1.0;
  const std::vector<Eigen::MatrixXd> true_covs = {Mat2(1.0, 0.7, 0.7, 1.0),
                                                  Mat2(0.6, -0.2, -0.2, 0.4)};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<FrameMatrix> data;
  for (int s = 0; s < 10; ++s) {
    FrameMatrix x(150, 2);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      const Eigen::Index k = u(rng) < 0.3 ? 0 : 1;
      SampleGaussian(true_means.row(k).transpose(), true_covs[static_cast<size_t>(k)], rng,
                     x.row(t).data());
    }
    PunchHoles(x, 0.05, rng);
    data.push_back(std::move(x));
  }
  Eigen::MatrixXd start_means(2, 2);
  start_means << -1.0, 0.5, 1.0, 0.5;
  const auto start = OneStateMixture(
      Eigen::RowVector2d(0.5, 0.5), start_means,
      {Eigen::MatrixXd::Identity(2, 2) * 4.0, Eigen::MatrixXd::Identity(2, 2) * 4.0});
  const EmRun<GaussianMixtureFullEmission> run = RunEm(start, Views(data), 40);
  ExpectMonotone(run.log_likelihoods);
  const GaussianMixtureFullEmission& e = run.model.emission();
  EXPECT_TRUE(Near(e.weights(), Eigen::RowVector2d(0.3, 0.7), 0.03));
  EXPECT_TRUE(Near(e.means()[0], true_means, 0.12));
  EXPECT_TRUE(Near(e.covariances()[0][0], true_covs[0], 0.15));
  EXPECT_TRUE(Near(e.covariances()[0][1], true_covs[1], 0.1));
}

TEST(GaussianMixtureFullEmissionTest, ComponentWithoutResponsibilityKeepsItsParameters) {
  // Component 1 sits at 1e3 with weight 1e-300: its responsibilities
  // underflow to exactly 0, so the M-step keeps its mean and covariance and
  // its weight becomes 0 without NaN.
  Eigen::MatrixXd means(2, 2);
  means << 0.0, 0.0, 1e3, 1e3;
  const auto hmm = OneStateMixture(Eigen::RowVector2d(1.0 - 1e-300, 1e-300), means,
                                   {Eigen::MatrixXd::Identity(2, 2), Mat2(2.0, 1.0, 1.0, 2.0)});
  const FrameMatrix x = Uniform(20, 2, 1.0, 14);
  GaussianMixtureFullEmission::Accumulator acc = hmm.emission().MakeAccumulator();
  acc.Add(View(x), LogLikelihoodMatrix::Ones(20, 1));
  const GaussianMixtureFullEmission m = hmm.emission().Maximize(acc, {});
  EXPECT_EQ(m.weights()(0, 1), 0.0);
  EXPECT_EQ(m.weights()(0, 0), 1.0);
  EXPECT_EQ(m.means()[0].row(1), means.row(1));
  EXPECT_EQ(m.covariances()[0][1], Mat2(2.0, 1.0, 1.0, 2.0));
  ExpectFiniteAndPositiveDefinite(m.components());
  LogLikelihoodMatrix l;
  m.LogLikelihood(View(x), l);
  EXPECT_TRUE(l.allFinite());
}

TEST(GaussianMixtureFullEmissionTest, RejectsInvalidParameters) {
  const Eigen::MatrixXd means = Eigen::MatrixXd::Zero(2, 2);
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianMixtureFullEmission(Eigen::RowVector2d(0.5, 0.5), {means},
                                            {{id, Mat2(1.0, 3.0, 3.0, 1.0)}});
              }),
              HasSubstr("covariance of state 0 component 1 is not positive definite"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianMixtureFullEmission(Eigen::RowVector2d(0.5, 0.25), {means}, {{id, id}});
              }),
              HasSubstr("weights of state 0 sum to 0.75, expected 1"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianMixtureFullEmission(Eigen::RowVector2d(0.5, 0.5), {means}, {{id}});
              }),
              HasSubstr("state 0 has means 2×2 and 1 covariances, expected 2×2 means"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                GaussianMixtureFullEmission(Eigen::RowVector2d(1.5, -0.5), {means}, {{id, id}});
              }),
              HasSubstr("weight (0, 0) is 1.5, expected [0, 1]"));
}

// ---------------------------------------------------------------------------
// Concatenate.

TEST(ConcatenateFullTest, StacksStatesInOrder) {
  const FrameMatrix frames = ReadFixture("frames.csv");
  const GaussianFullEmission all(ReadFixture("full_means.csv"),
                                 Blocks(ReadFixture("full_covariances.csv")));
  const GaussianFullEmission a(all.means().topRows(2),
                               {all.covariances()[0], all.covariances()[1]});
  const GaussianFullEmission b(all.means().bottomRows(1), {all.covariances()[2]});
  const std::vector<GaussianFullEmission> parts = {b, a};
  const GaussianFullEmission joined = Concatenate(std::span<const GaussianFullEmission>(parts));
  ASSERT_EQ(joined.num_states(), 3);
  LogLikelihoodMatrix l, la, lb;
  joined.LogLikelihood(View(frames), l);
  a.LogLikelihood(View(frames), la);
  b.LogLikelihood(View(frames), lb);
  // The same per-state computation: bit-identical columns.
  EXPECT_EQ(l.col(0), lb.col(0));
  EXPECT_EQ(l.rightCols(2), la);
  const GaussianFullEmission other(Eigen::MatrixXd::Zero(1, 2), {Eigen::MatrixXd::Identity(2, 2)});
  const std::vector<GaussianFullEmission> mixed = {a, other};
  EXPECT_THAT(
      InvalidArgumentMessage([&] { Concatenate(std::span<const GaussianFullEmission>(mixed)); }),
      HasSubstr("gaussian-full emission 1 has 2 dimensions, expected 4"));
  EXPECT_THAT(InvalidArgumentMessage([&] { Concatenate(std::span<const GaussianFullEmission>()); }),
              HasSubstr("no emissions to concatenate"));

  const GaussianMixtureFullEmission mixture = FixtureMixture();
  const std::vector<GaussianMixtureFullEmission> twice = {mixture, mixture};
  const GaussianMixtureFullEmission doubled =
      Concatenate(std::span<const GaussianMixtureFullEmission>(twice));
  ASSERT_EQ(doubled.num_states(), 6);
  LogLikelihoodMatrix lm, ld;
  mixture.LogLikelihood(View(frames), lm);
  doubled.LogLikelihood(View(frames), ld);
  EXPECT_EQ(ld.leftCols(3), lm);
  EXPECT_EQ(ld.rightCols(3), lm);
  const auto single =
      OneStateMixture(Eigen::RowVector2d(0.5, 0.5), Eigen::MatrixXd::Zero(2, 2),
                      {Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(2, 2)});
  const std::vector<GaussianMixtureFullEmission> bad = {mixture, single.emission()};
  EXPECT_THAT(
      InvalidArgumentMessage(
          [&] { Concatenate(std::span<const GaussianMixtureFullEmission>(bad)); }),
      HasSubstr("gmm-full emission 1 has 2 components over 2 dimensions, expected 2 over 4"));
}

}  // namespace
}  // namespace apprentice::models
