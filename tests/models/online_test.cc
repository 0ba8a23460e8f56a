// SPDX-License-Identifier: Apache-2.0
// Streaming equals batch: the online filter against the batch forward pass,
// fixed-lag smoothing against forward-backward on the same prefix.
#include "apprentice/models/online.h"

#include <cmath>
#include <random>
#include <type_traits>
#include <utility>

#include "test_util.h"

namespace apprentice::models {
namespace {

StateChain RandomChain(std::mt19937_64& rng, Eigen::Index n) {
  std::uniform_real_distribution<double> u(0.05, 1.0);
  Eigen::VectorXd pi(n);
  Eigen::MatrixXd a(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    pi(i) = u(rng);
    for (Eigen::Index j = 0; j < n; ++j) a(i, j) = u(rng);
    a.row(i) /= a.row(i).sum();
  }
  return StateChain(pi / pi.sum(), a);
}

LogLikelihoodMatrix RandomLoglik(std::mt19937_64& rng, Eigen::Index frames, Eigen::Index n) {
  std::normal_distribution<double> normal(-20.0, 5.0);
  LogLikelihoodMatrix l(frames, n);
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index i = 0; i < n; ++i) l(t, i) = normal(rng);
  }
  return l;
}

TEST(ForwardFilterTest, EqualsTheBatchForwardPass) {
  std::mt19937_64 rng(3);
  const StateChain chain = RandomChain(rng, 4);
  const LogLikelihoodMatrix l = RandomLoglik(rng, 300, 4);
  ForwardFilter filter(chain);
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    filter.Push(l.row(t).transpose());
    if (t % 50 == 0) {
      // P(state at t | x_0..t) is the last gamma row of forward-backward on the prefix.
      const Posteriors p = ForwardBackward(chain, l.topRows(t + 1));
      for (Eigen::Index i = 0; i < 4; ++i)
        EXPECT_NEAR(filter.state_probabilities()(i), p.gamma(t, i), 1e-12);
    }
  }
  // Same steps in the same order: bit-identical.
  EXPECT_EQ(filter.log_likelihood(), ForwardLogLikelihood(chain, l));
  EXPECT_EQ(filter.frames(), 300);
  EXPECT_THAT(
      apprentice::testing::InvalidArgumentMessage([&] { filter.Push(Eigen::VectorXd::Zero(3)); }),
      ::testing::HasSubstr("frame has 3 log-likelihoods, expected 4"));
}

TEST(FixedLagSmootherTest, EqualsForwardBackwardOnThePrefixAndAtTheEnd) {
  std::mt19937_64 rng(5);
  const StateChain chain = RandomChain(rng, 3);
  const LogLikelihoodMatrix l = RandomLoglik(rng, 40, 3);
  const int64_t lag = 4;
  FixedLagSmoother smoother(chain, lag);
  std::vector<Eigen::VectorXd> outputs;
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    auto out = smoother.Push(l.row(t).transpose());
    EXPECT_EQ(out.has_value(), t >= lag);
    if (!out) continue;
    // P(state at t - lag | x_0..t) = gamma(t - lag) of forward-backward on x_0..t.
    const Posteriors p = ForwardBackward(chain, l.topRows(t + 1));
    for (Eigen::Index i = 0; i < 3; ++i) EXPECT_NEAR((*out)(i), p.gamma(t - lag, i), 1e-12);
    outputs.push_back(*out);
  }
  const std::vector<Eigen::VectorXd> tail = smoother.Flush();
  ASSERT_EQ(tail.size(), static_cast<size_t>(lag));
  const Posteriors full = ForwardBackward(chain, l);
  for (int64_t k = 0; k < lag; ++k) {
    for (Eigen::Index i = 0; i < 3; ++i)
      EXPECT_NEAR(tail[k](i), full.gamma(l.rows() - lag + k, i), 1e-12);
  }
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { FixedLagSmoother(chain, -1); }),
              ::testing::HasSubstr("lag -1, expected ≥ 0"));
}

TEST(ForwardFilterTest, SparseKernelsStreamAsTheirBatchPass) {
  // A banded 36-state chain forced onto each kernel: the filter runs the same
  // step as the batch pass of its own kernel (bit-identical), the smoother
  // equals that kernel's forward-backward, and the two kernels agree to 1e-12.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  const Eigen::Index n = 36;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index d = 0; d < 3; ++d) a(i, (i + d) % n) = u(rng);
    a.row(i) /= a.row(i).sum();
  }
  const Eigen::VectorXd pi = Eigen::VectorXd::Constant(n, 1.0 / n);
  const StateChain sparse(pi, a, std::nullopt, TransitionKernel::kSparse);
  const StateChain dense(pi, a, std::nullopt, TransitionKernel::kDense);
  ASSERT_TRUE(sparse.uses_sparse_kernels());
  const LogLikelihoodMatrix l = RandomLoglik(rng, 80, n);
  ForwardFilter fs(sparse), fd(dense);
  FixedLagSmoother smoother(sparse, 5);
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    fs.Push(l.row(t).transpose());
    fd.Push(l.row(t).transpose());
    smoother.Push(l.row(t).transpose());
    EXPECT_LE((fs.state_probabilities() - fd.state_probabilities()).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_EQ(fs.log_likelihood(), ForwardLogLikelihood(sparse, l));
  EXPECT_NEAR(fs.log_likelihood(), fd.log_likelihood(), 1e-12 * std::abs(fd.log_likelihood()));
  const std::vector<Eigen::VectorXd> tail = smoother.Flush();
  const Posteriors full = ForwardBackward(dense, l);
  for (size_t k = 0; k < tail.size(); ++k) {
    const auto t = l.rows() - static_cast<Eigen::Index>(tail.size() - k);
    EXPECT_LE((tail[k].transpose() - full.gamma.row(t)).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(PosteriorDecodeTest, ArgmaxWithTiesToTheLowestState) {
  Posteriors p;
  p.gamma.resize(3, 3);
  p.gamma << 0.2, 0.5, 0.3, 0.4, 0.4, 0.2, 0.1, 0.1, 0.8;
  EXPECT_EQ(PosteriorDecode(p), (std::vector<int32_t>{1, 0, 2}));
}

TEST(SampleTest, DeterministicAndFaithfulToTheModel) {
  Hmm<GaussianDiagEmission> hmm(
      StateChain(Eigen::Vector2d(1.0, 0.0),
                 (Eigen::Matrix2d() << 0.99, 0.01, 0.02, 0.98).finished()),
      GaussianDiagEmission((Eigen::MatrixXd(2, 1) << -5.0, 5.0).finished(),
                           (Eigen::MatrixXd(2, 1) << 1.0, 4.0).finished()));
  const SampledSequence a = Sample(hmm, 20000, 9), b = Sample(hmm, 20000, 9),
                        c = Sample(hmm, 20000, 10);
  EXPECT_EQ(a.states, b.states);
  EXPECT_TRUE(a.frames == b.frames);
  EXPECT_NE(a.states, c.states);
  EXPECT_EQ(a.states[0], 0);
  // Per-state sample moments: standard errors ~0.01-0.03 for ~7 000-13 000 frames each.
  double sum[2] = {0, 0}, sq[2] = {0, 0}, count[2] = {0, 0};
  for (size_t t = 0; t < a.states.size(); ++t) {
    const int s = a.states[t];
    sum[s] += a.frames(static_cast<Eigen::Index>(t), 0);
    sq[s] += a.frames(static_cast<Eigen::Index>(t), 0) * a.frames(static_cast<Eigen::Index>(t), 0);
    count[s] += 1;
  }
  EXPECT_NEAR(sum[0] / count[0], -5.0, 0.06);
  EXPECT_NEAR(sum[1] / count[1], 5.0, 0.12);
  EXPECT_NEAR(sq[1] / count[1] - (sum[1] / count[1]) * (sum[1] / count[1]), 4.0,
              0.3);  // Sample variance.
  // Stationary share of state 1: 0.01 / (0.01 + 0.02) = 1/3.
  EXPECT_NEAR(count[1] / 20000.0, 1.0 / 3.0, 0.08);
  // With exit probabilities the chain may end the sequence early.
  Hmm<GaussianDiagEmission> ending(
      StateChain(Eigen::VectorXd::Ones(1), (Eigen::MatrixXd(1, 1) << 0.9).finished(),
                 Eigen::VectorXd::Constant(1, 0.1)),
      GaussianDiagEmission(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1)));
  const SampledSequence e = Sample(ending, 100000, 1);
  EXPECT_LT(e.states.size(), 1000u);  // Geometric length, mean 10.
  EXPECT_EQ(e.frames.rows(), static_cast<Eigen::Index>(e.states.size()));
}

TEST(SampleTest, GaussianDiagDrawsAreUnchanged) {
  // Pinned from the gaussian-diag sampler before every emission shared its
  // state-path helper: the same seed must keep giving the same sequence.
  Hmm<GaussianDiagEmission> hmm(
      StateChain(Eigen::Vector2d(0.5, 0.5), (Eigen::Matrix2d() << 0.7, 0.3, 0.4, 0.6).finished()),
      GaussianDiagEmission((Eigen::MatrixXd(2, 2) << -1.0, 2.0, 3.0, 0.5).finished(),
                           (Eigen::MatrixXd(2, 2) << 1.0, 0.25, 4.0, 2.0).finished()));
  const SampledSequence s = Sample(hmm, 6, 42);
  // Exact in the states; the frames within 4 ulp (std::log and std::cos may
  // round differently in another libm).
  EXPECT_EQ(s.states, (std::vector<int32_t>{1, 0, 0, 1, 1, 0}));
  const double frames[6][2] = {
      {0x1.84ecfb86c333p+1, 0x1.20dfc20818f4fp+0},   {-0x1.e98108c159ba1p+0, 0x1.b0fc0a3c871edp+0},
      {-0x1.7b57a540b6c7fp+0, 0x1.2a2bfe59e532ep+1}, {-0x1.6626a89171c5p-3, 0x1.cdfac51633263p-1},
      {0x1.fc581fa94db55p+0, 0x1.cd8eddc0e89bbp-1},  {-0x1.146c34acefeaep+1, 0x1.4f242011a32cp+1}};
  ASSERT_EQ(s.frames.rows(), 6);
  for (Eigen::Index t = 0; t < 6; ++t) {
    for (Eigen::Index d = 0; d < 2; ++d) EXPECT_DOUBLE_EQ(s.frames(t, d), frames[t][d]) << t;
  }
}

// --- every samplable emission: the shared state path ------------------------------

// A 3-state chain; with exit probability 0.05 from every state when `exits`.
StateChain ThreeStateChain(bool exits) {
  const Eigen::Vector3d pi(0.2, 0.3, 0.5);
  Eigen::Matrix3d a;
  a << 0.8, 0.15, 0.05, 0.1, 0.7, 0.2, 0.3, 0.1, 0.6;
  if (!exits) return StateChain(pi, a);
  return StateChain(pi, a * 0.95, Eigen::VectorXd::Constant(3, 0.05));
}

// 3-state emissions whose frames tell their state: Gaussians with state i's
// mean at 20 i in dimension 0 (sigma <= 1.5, so a frame is always closest to its
// own state's mean), symbols that are the state with probability 0.9.
template <class E>
E StateRevealingEmission();

template <>
GaussianDiagEmission StateRevealingEmission() {
  return GaussianDiagEmission((Eigen::MatrixXd(3, 2) << 0, 1, 20, 2, 40, 3).finished(),
                              (Eigen::MatrixXd(3, 2) << 1, 2, 1, 2, 1, 2).finished());
}
template <>
GaussianMixtureDiagEmission StateRevealingEmission() {
  using M = GaussianMixtureDiagEmission::ComponentMatrix;
  std::vector<M> means, variances;
  for (int i = 0; i < 3; ++i) {
    means.push_back((M(2, 2) << 20.0 * i - 1, 0, 20.0 * i + 1, 5).finished());
    variances.push_back((M(2, 2) << 0.5, 1, 0.5, 2).finished());
  }
  return GaussianMixtureDiagEmission(
      (Eigen::MatrixXd(3, 2) << 0.5, 0.5, 0.2, 0.8, 0.9, 0.1).finished(), means, variances);
}
template <>
GaussianFullEmission StateRevealingEmission() {
  std::vector<Eigen::MatrixXd> cov(3, (Eigen::MatrixXd(2, 2) << 1.0, 0.6, 0.6, 2.0).finished());
  return GaussianFullEmission((Eigen::MatrixXd(3, 2) << 0, 1, 20, 2, 40, 3).finished(), cov);
}
template <>
GaussianMixtureFullEmission StateRevealingEmission() {
  using M = GaussianMixtureFullEmission::ComponentMatrix;
  std::vector<M> means;
  std::vector<std::vector<Eigen::MatrixXd>> cov;
  for (int i = 0; i < 3; ++i) {
    means.push_back((M(2, 2) << 20.0 * i - 1, 0, 20.0 * i + 1, 5).finished());
    cov.push_back({(Eigen::MatrixXd(2, 2) << 0.5, 0.2, 0.2, 1.0).finished(),
                   (Eigen::MatrixXd(2, 2) << 0.5, -0.3, -0.3, 1.0).finished()});
  }
  return GaussianMixtureFullEmission(
      (Eigen::MatrixXd(3, 2) << 0.5, 0.5, 0.2, 0.8, 0.9, 0.1).finished(), means, cov);
}
Eigen::MatrixXd NinetyPercentDiagonal() {
  Eigen::MatrixXd p = Eigen::MatrixXd::Constant(3, 4, 0.1 / 3.0);
  for (int i = 0; i < 3; ++i) p(i, i) = 0.9;
  p(0, 3) = p(1, 3) = p(2, 3) = 0.0;  // Symbol 3 is impossible.
  for (int i = 0; i < 3; ++i) p.row(i) /= p.row(i).sum();
  return p;
}
template <>
CategoricalEmission StateRevealingEmission() {
  return CategoricalEmission(NinetyPercentDiagonal());
}
template <>
ProductCategoricalEmission StateRevealingEmission() {
  return ProductCategoricalEmission(
      {NinetyPercentDiagonal(),
       (Eigen::MatrixXd(3, 2) << 0.5, 0.5, 0.5, 0.5, 0.5, 0.5).finished()});
}

// The state a frame points to: the nearest mean in dimension 0 (Gaussians), the
// symbol of channel 0 (categorical kinds).
template <class E>
int FrameState(const FrameMatrix& x, Eigen::Index t) {
  if constexpr (std::is_same_v<E, CategoricalEmission> ||
                std::is_same_v<E, ProductCategoricalEmission>) {
    return static_cast<int>(x(t, 0));
  } else {
    return static_cast<int>(std::lround(x(t, 0) / 20.0));
  }
}

template <class E>
class SampleEveryEmissionTest : public ::testing::Test {};
using SampledEmissions =
    ::testing::Types<GaussianDiagEmission, GaussianMixtureDiagEmission, GaussianFullEmission,
                     GaussianMixtureFullEmission, CategoricalEmission, ProductCategoricalEmission>;
TYPED_TEST_SUITE(SampleEveryEmissionTest, SampledEmissions);

TYPED_TEST(SampleEveryEmissionTest, StatesFollowTheChainAndFramesTheirState) {
  using E = TypeParam;
  const StateChain chain = ThreeStateChain(false);
  const Hmm<E> hmm(chain, StateRevealingEmission<E>());
  const int64_t n = 20000;
  const SampledSequence s = Sample(hmm, n, 17);
  ASSERT_EQ(static_cast<int64_t>(s.states.size()), n);
  ASSERT_EQ(s.frames.rows(), n);
  ASSERT_EQ(s.frames.cols(), (std::is_same_v<E, CategoricalEmission> ? 1 : 2));
  // Transition counts: n_ij / n_i within 5 binomial sigma of A_ij.
  Eigen::Matrix3d counts = Eigen::Matrix3d::Zero();
  for (int64_t t = 0; t + 1 < n; ++t) counts(s.states[t], s.states[t + 1]) += 1;
  for (int i = 0; i < 3; ++i) {
    const double from = counts.row(i).sum();
    ASSERT_GT(from, 1000);
    for (int j = 0; j < 3; ++j) {
      const double p = chain.transitions()(i, j);
      EXPECT_NEAR(counts(i, j) / from, p, 5.0 * std::sqrt(p * (1 - p) / from)) << i << " → " << j;
    }
  }
  // Each frame is drawn from its own state's emission.
  double agree = 0;
  for (int64_t t = 0; t < n; ++t) agree += FrameState<E>(s.frames, t) == s.states[t];
  if constexpr (std::is_same_v<typename E::Sequence, ConstFramesView>) {
    EXPECT_EQ(agree, n);
  } else {
    const double p = NinetyPercentDiagonal()(0, 0);
    EXPECT_NEAR(agree / n, p, 5.0 * std::sqrt(p * (1 - p) / n));
    for (int64_t t = 0; t < n; ++t) ASSERT_NE(s.frames(t, 0), 3.0) << "impossible symbol at " << t;
  }
}

TYPED_TEST(SampleEveryEmissionTest, InitialStatesFollowTheStartDistribution) {
  using E = TypeParam;
  const Hmm<E> hmm(ThreeStateChain(false), StateRevealingEmission<E>());
  const int runs = 4000;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  for (int r = 0; r < runs; ++r)
    first(Sample(hmm, 1, 1000 + static_cast<uint64_t>(r)).states[0]) += 1;
  for (int i = 0; i < 3; ++i) {
    const double p = hmm.chain().initial()(i);
    EXPECT_NEAR(first(i) / runs, p, 5.0 * std::sqrt(p * (1 - p) / runs)) << i;
  }
}

TYPED_TEST(SampleEveryEmissionTest, DeterministicForASeed) {
  using E = TypeParam;
  const Hmm<E> hmm(ThreeStateChain(false), StateRevealingEmission<E>());
  const SampledSequence a = Sample(hmm, 500, 3), b = Sample(hmm, 500, 3), c = Sample(hmm, 500, 4);
  EXPECT_EQ(a.states, b.states);
  EXPECT_TRUE(a.frames == b.frames);
  EXPECT_FALSE(a.states == c.states && a.frames == c.frames);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { Sample(hmm, 0, 1); }),
              ::testing::HasSubstr("0 frames, expected at least 1"));
}

TYPED_TEST(SampleEveryEmissionTest, ExitsEndSequences) {
  // Exit probability 0.05 from every state: geometric lengths of mean 20
  // (variance 380), never reaching the 5000-frame maximum (P = 0.95^5000).
  using E = TypeParam;
  const Hmm<E> hmm(ThreeStateChain(true), StateRevealingEmission<E>());
  const int runs = 2000;
  double total = 0;
  for (int r = 0; r < runs; ++r) {
    const SampledSequence s = Sample(hmm, 5000, 77 + static_cast<uint64_t>(r));
    ASSERT_LT(s.states.size(), 1000u);
    ASSERT_EQ(s.frames.rows(), static_cast<Eigen::Index>(s.states.size()));
    total += static_cast<double>(s.states.size());
  }
  EXPECT_NEAR(total / runs, 20.0, 5.0 * std::sqrt(380.0 / runs));
}

// --- the emissions' distributions, one state, 20 000 frames ----------------------------

// Checks the sample mean and covariance of the rows of x against the truth,
// each entry within 5 standard errors estimated from the sample itself.
void ExpectMoments(const FrameMatrix& x, const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov) {
  const double n = static_cast<double>(x.rows());
  const Eigen::RowVectorXd m = x.colwise().mean();
  const Eigen::MatrixXd c = x.rowwise() - m;
  for (Eigen::Index a = 0; a < x.cols(); ++a) {
    const double se = std::sqrt(c.col(a).squaredNorm() / (n - 1) / n);
    EXPECT_NEAR(m(a), mean(a), 5.0 * se) << "mean " << a;
    for (Eigen::Index b = 0; b <= a; ++b) {
      const Eigen::ArrayXd products = c.col(a).array() * c.col(b).array();
      const double estimate = products.sum() / (n - 1);
      const double se_cov = std::sqrt((products - products.mean()).square().sum() / (n - 1) / n);
      EXPECT_NEAR(estimate, cov(a, b), 5.0 * se_cov) << "covariance " << a << ", " << b;
    }
  }
}

// The frames whose dimension 0 is below (first) and above (second) `cut`.
std::pair<FrameMatrix, FrameMatrix> SplitAt(const FrameMatrix& x, double cut) {
  std::vector<Eigen::Index> low, high;
  for (Eigen::Index t = 0; t < x.rows(); ++t) (x(t, 0) < cut ? low : high).push_back(t);
  auto rows = [&x](const std::vector<Eigen::Index>& idx) {
    FrameMatrix out(static_cast<Eigen::Index>(idx.size()), x.cols());
    for (size_t k = 0; k < idx.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = x.row(idx[k]);
    return out;
  };
  return {rows(low), rows(high)};
}

StateChain OneState() { return StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1)); }

void ExpectShare(double count, double n, double p, const char* what) {
  EXPECT_NEAR(count / n, p, 5.0 * std::sqrt(p * (1 - p) / n)) << what;
}

TEST(SampleTest, GaussianMixtureDiagComponentsByWeight) {
  using M = GaussianMixtureDiagEmission::ComponentMatrix;
  // Components 20 apart in dimension 0 (sigma <= 1.5): the side of 0 tells the component.
  const Hmm<GaussianMixtureDiagEmission> hmm(
      OneState(), GaussianMixtureDiagEmission((Eigen::MatrixXd(1, 2) << 0.3, 0.7).finished(),
                                              {(M(2, 2) << -10, 1, 10, -4).finished()},
                                              {(M(2, 2) << 1.0, 4.0, 2.25, 0.25).finished()}));
  const SampledSequence s = Sample(hmm, 20000, 5);
  const auto [first, second] = SplitAt(s.frames, 0.0);
  ExpectShare(static_cast<double>(first.rows()), 20000, 0.3, "component 0");
  ExpectMoments(first, Eigen::Vector2d(-10, 1), Eigen::Vector2d(1.0, 4.0).asDiagonal());
  ExpectMoments(second, Eigen::Vector2d(10, -4), Eigen::Vector2d(2.25, 0.25).asDiagonal());
}

TEST(SampleTest, GaussianFullMeanAndCovariance) {
  Eigen::Matrix3d cov;
  cov << 4.0, 1.8, -1.0, 1.8, 1.0, -0.3, -1.0, -0.3, 2.0;
  const Eigen::Vector3d mean(5.0, -2.0, 100.0);
  const Hmm<GaussianFullEmission> hmm(
      OneState(), GaussianFullEmission(mean.transpose(), {Eigen::MatrixXd(cov)}));
  ExpectMoments(Sample(hmm, 20000, 8).frames, mean, cov);
}

TEST(SampleTest, GaussianMixtureFullComponentsByWeight) {
  using M = GaussianMixtureFullEmission::ComponentMatrix;
  Eigen::Matrix2d c0, c1;
  c0 << 1.0, 0.8, 0.8, 1.0;
  c1 << 2.0, -1.2, -1.2, 1.0;
  const Hmm<GaussianMixtureFullEmission> hmm(
      OneState(), GaussianMixtureFullEmission((Eigen::MatrixXd(1, 2) << 0.6, 0.4).finished(),
                                              {(M(2, 2) << -10, 0, 10, 3).finished()},
                                              {{Eigen::MatrixXd(c0), Eigen::MatrixXd(c1)}}));
  const SampledSequence s = Sample(hmm, 20000, 6);
  const auto [first, second] = SplitAt(s.frames, 0.0);
  ExpectShare(static_cast<double>(first.rows()), 20000, 0.6, "component 0");
  ExpectMoments(first, Eigen::Vector2d(-10, 0), c0);
  ExpectMoments(second, Eigen::Vector2d(10, 3), c1);
}

TEST(SampleTest, CategoricalSymbolFrequencies) {
  const Eigen::RowVectorXd p = (Eigen::RowVectorXd(5) << 0.1, 0.0, 0.2, 0.3, 0.4).finished();
  const Hmm<CategoricalEmission> hmm(OneState(), CategoricalEmission(p));
  const SampledSequence s = Sample(hmm, 20000, 12);
  ASSERT_EQ(s.frames.cols(), 1);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(5);
  for (Eigen::Index t = 0; t < s.frames.rows(); ++t) {
    const double v = s.frames(t, 0);
    ASSERT_TRUE(v == std::floor(v) && v >= 0 && v < 5) << v;
    count(static_cast<Eigen::Index>(v)) += 1;
  }
  EXPECT_EQ(count(1), 0);  // Probability 0 is never drawn.
  for (Eigen::Index m = 0; m < 5; ++m) ExpectShare(count(m), 20000, p(m), "symbol");
}

TEST(SampleTest, ProductCategoricalOneSymbolPerChannel) {
  const Eigen::MatrixXd p0 = (Eigen::MatrixXd(1, 3) << 0.2, 0.5, 0.3).finished();
  const Eigen::MatrixXd p1 = (Eigen::MatrixXd(1, 2) << 0.9, 0.1).finished();
  const Hmm<ProductCategoricalEmission> hmm(OneState(), ProductCategoricalEmission({p0, p1}));
  const SampledSequence s = Sample(hmm, 20000, 13);
  ASSERT_EQ(s.frames.cols(), 2);
  Eigen::MatrixXd joint = Eigen::MatrixXd::Zero(3, 2);
  for (Eigen::Index t = 0; t < s.frames.rows(); ++t)
    joint(static_cast<Eigen::Index>(s.frames(t, 0)), static_cast<Eigen::Index>(s.frames(t, 1))) +=
        1;
  // Channels are independent given the state: the joint is the product.
  for (Eigen::Index a = 0; a < 3; ++a) {
    for (Eigen::Index b = 0; b < 2; ++b)
      ExpectShare(joint(a, b), 20000, p0(0, a) * p1(0, b), "cell");
  }
}

}  // namespace
}  // namespace apprentice::models
