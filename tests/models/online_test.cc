// SPDX-License-Identifier: Apache-2.0
// Streaming equals batch: the online filter against the batch forward pass,
// fixed-lag smoothing against forward–backward on the same prefix.
#include "apprentice/models/online.h"

#include <random>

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
      // P(state at t | x_0..t) is the last γ row of forward–backward on the prefix.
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
    // P(state at t − lag | x_0..t) = γ(t − lag) of forward–backward on x_0..t.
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
  // equals that kernel's forward–backward, and the two kernels agree to 1e-12.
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
  // Per-state sample moments: standard errors ~0.01–0.03 for ~7 000–13 000 frames each.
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

}  // namespace
}  // namespace apprentice::models
