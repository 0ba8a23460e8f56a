// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/baum_welch.h"

#include <omp.h>

#include <condition_variable>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include "test_util.h"
#include "thread_communicator.h"

namespace apprentice::train {
namespace {

using models::CategoricalEmission;
using models::GaussianDiagEmission;
using models::Hmm;
using models::StateChain;

// Samples `count` sequences from a Gaussian-diagonal HMM (seeded, own sampler
// so the test does not depend on the library's sampling).
std::vector<FrameMatrix> Sample(const Hmm<GaussianDiagEmission>& hmm, int count, int frames,
                                uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto draw = [&](const Eigen::VectorXd& p) {
    double r = u(rng), c = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      c += p(i);
      if (r < c) return i;
    }
    return p.size() - 1;
  };
  std::vector<FrameMatrix> out;
  const auto& e = hmm.emission();
  for (int s = 0; s < count; ++s) {
    FrameMatrix x(frames, e.num_dimensions());
    Eigen::Index state = draw(hmm.chain().initial());
    for (int t = 0; t < frames; ++t) {
      if (t > 0) state = draw(hmm.chain().transitions().row(state).transpose());
      for (Eigen::Index d = 0; d < x.cols(); ++d) {
        x(t, d) = e.means()(state, d) + std::sqrt(e.variances()(state, d)) * normal(rng);
      }
    }
    out.push_back(std::move(x));
  }
  return out;
}

std::vector<ConstFramesView> Views(const std::vector<FrameMatrix>& xs) {
  std::vector<ConstFramesView> v;
  for (const auto& x : xs) v.emplace_back(x.data(), x.rows(), x.cols());
  return v;
}

Hmm<GaussianDiagEmission> Truth() {
  return Hmm<GaussianDiagEmission>(
      StateChain(Eigen::Vector3d(0.6, 0.3, 0.1),
                 (Eigen::Matrix3d() << 0.9, 0.08, 0.02, 0.05, 0.9, 0.05, 0.1, 0.1, 0.8).finished()),
      GaussianDiagEmission((Eigen::MatrixXd(3, 2) << -3, 0, 0, 3, 3, -1).finished(),
                           (Eigen::MatrixXd(3, 2) << 1, 0.5, 0.8, 1, 1.5, 0.3).finished()));
}

Hmm<GaussianDiagEmission> Perturbed() {
  return Hmm<GaussianDiagEmission>(
      StateChain(Eigen::Vector3d(1 / 3.0, 1 / 3.0, 1 / 3.0), Eigen::Matrix3d::Constant(1 / 3.0)),
      GaussianDiagEmission((Eigen::MatrixXd(3, 2) << -2, 1, 1, 2, 2, 0).finished(),
                           Eigen::MatrixXd::Constant(3, 2, 2.0)));
}

TEST(BaumWelchTest, RecoversTheGeneratingModel) {
  // 40 sequences x 300 frames from Truth(); EM from a perturbed start (same
  // state order, so no permutation). Tolerances: the sampling error of ~12 000
  // frames is ~0.01-0.03 on means and transition probabilities.
  const auto data = Sample(Truth(), 40, 300, 7);
  const auto views = Views(data);
  BaumWelchResult<GaussianDiagEmission> r =
      BaumWelch(Perturbed(), std::span<const ConstFramesView>(views),
                {.max_iterations = 200, .tolerance = 1e-10});
  EXPECT_TRUE(r.converged);
  const auto& m = r.model;
  EXPECT_LT((m.emission().means() - Truth().emission().means()).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_LT((m.emission().variances() - Truth().emission().variances()).cwiseAbs().maxCoeff(),
            0.08);
  EXPECT_LT((m.chain().transitions() - Truth().chain().transitions()).cwiseAbs().maxCoeff(), 0.03);
  // EM never lowers the likelihood (Dempster et al. 1977), up to rounding.
  for (size_t k = 1; k < r.log_likelihoods.size(); ++k) {
    EXPECT_GE(r.log_likelihoods[k],
              r.log_likelihoods[k - 1] - 1e-9 * std::abs(r.log_likelihoods[k]));
  }
}

TEST(BaumWelchTest, ResultsDoNotDependOnTheThreadCount) {
  const auto data = Sample(Truth(), 100, 50, 11);
  const auto views = Views(data);
  std::vector<Hmm<GaussianDiagEmission>> models;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    models.push_back(
        BaumWelch(Perturbed(), std::span<const ConstFramesView>(views), {.max_iterations = 5})
            .model);
  }
  omp_set_num_threads(2);
  for (size_t k = 1; k < models.size(); ++k) {
    // Bit-identical, not merely close.
    EXPECT_TRUE(models[k].emission().means() == models[0].emission().means());
    EXPECT_TRUE(models[k].emission().variances() == models[0].emission().variances());
    EXPECT_TRUE(models[k].chain().transitions() == models[0].chain().transitions());
    EXPECT_TRUE(models[k].chain().initial() == models[0].chain().initial());
  }
}

// A banded 3-state-wide left-to-right start over n states (stay, +1, +2) with
// exits from the last two states, on either kernel.
Hmm<GaussianDiagEmission> Banded(Eigen::Index n, models::TransitionKernel kernel) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd exit = Eigen::VectorXd::Zero(n), pi = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    a(i, i) = 0.6;
    if (i + 2 < n) {
      a(i, i + 1) = 0.3;
      a(i, i + 2) = 0.1;
    } else if (i + 1 < n) {
      a(i, i + 1) = 0.3;
      exit(i) = 0.1;
    } else {
      exit(i) = 0.4;
    }
  }
  pi(0) = 1.0;
  Eigen::MatrixXd means(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) means.row(i) << static_cast<double>(i), -0.5 * i;
  return Hmm<GaussianDiagEmission>(StateChain(pi, a, exit, kernel),
                                   GaussianDiagEmission(means, Eigen::MatrixXd::Ones(n, 2)));
}

TEST(BaumWelchTest, SparseChainsTrainAsDenseOnesWithStatisticsOnTheNonZeros) {
  // 40 banded states on the (forced) sparse kernels: they store Sigmaxi on the 117 non-zeros only;
  // the trained model equals the dense kernels' to rounding, keeps its zeros
  // and kernel, and is bit-identical for 1, 2 and 3 threads.
  const Hmm<GaussianDiagEmission> sparse = Banded(40, models::TransitionKernel::kSparse);
  ASSERT_TRUE(sparse.chain().uses_sparse_kernels());
  ASSERT_EQ(sparse.chain().num_nonzero_transitions(), 117);
  std::vector<FrameMatrix> data;
  std::mt19937_64 rng(21);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < 8; ++k) {
    FrameMatrix x(60, 2);
    for (Eigen::Index t = 0; t < 60; ++t) {
      const double s = 40.0 * static_cast<double>(t) / 60.0;  // A left-to-right sweep.
      x.row(t) << s + 0.3 * normal(rng), -0.5 * s + 0.3 * normal(rng);
    }
    data.push_back(std::move(x));
  }
  const auto views = Views(data);
  const std::span<const ConstFramesView> seqs(views);
  const Statistics<GaussianDiagEmission> stats = Expectation(sparse, seqs);
  EXPECT_EQ(stats.transitions.size(), 0);
  EXPECT_EQ(stats.transition_values.size(), 117);
  const auto rs = BaumWelch(sparse, seqs, {.max_iterations = 8, .tolerance = -1});
  const auto rd = BaumWelch(Banded(40, models::TransitionKernel::kDense), seqs,
                            {.max_iterations = 8, .tolerance = -1});
  EXPECT_TRUE(rs.model.chain().uses_sparse_kernels());
  EXPECT_FALSE(rd.model.chain().uses_sparse_kernels());
  EXPECT_LE((rs.model.chain().transitions() - rd.model.chain().transitions()).cwiseAbs().maxCoeff(),
            1e-10);
  EXPECT_LE((*rs.model.chain().exit() - *rd.model.chain().exit()).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LE((rs.model.emission().means() - rd.model.emission().means()).cwiseAbs().maxCoeff(),
            1e-10);
  for (size_t k = 0; k < rs.log_likelihoods.size(); ++k) {
    EXPECT_NEAR(rs.log_likelihoods[k], rd.log_likelihoods[k],
                1e-10 * std::abs(rd.log_likelihoods[k]));
    if (k > 0) {
      EXPECT_GE(rs.log_likelihoods[k],
                rs.log_likelihoods[k - 1] - 1e-9 * std::abs(rs.log_likelihoods[k]));
    }
  }
  const Eigen::MatrixXd& a0 = sparse.chain().transitions();
  for (Eigen::Index i = 0; i < 40; ++i) {
    for (Eigen::Index j = 0; j < 40; ++j) {
      if (a0(i, j) == 0.0) {
        EXPECT_EQ(rs.model.chain().transitions()(i, j), 0.0);
      }
    }
  }
  std::vector<Hmm<GaussianDiagEmission>> models;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    models.push_back(BaumWelch(sparse, seqs, {.max_iterations = 3}).model);
  }
  omp_set_num_threads(2);
  for (size_t k = 1; k < models.size(); ++k) {
    EXPECT_TRUE(models[k].chain().transitions() == models[0].chain().transitions());
    EXPECT_TRUE(*models[k].chain().exit() == *models[0].chain().exit());
    EXPECT_TRUE(models[k].emission().means() == models[0].emission().means());
  }
  // Dense Sigmaxi given to sparse statistics (SupervisedEstimate's one-hot counts)
  // is kept as a matrix and summed with the non-zero values in the M-step.
  Statistics<GaussianDiagEmission> mixed = stats;
  models::Posteriors onehot;
  onehot.gamma = models::LogLikelihoodMatrix::Zero(2, 40);
  onehot.gamma(0, 0) = onehot.gamma(1, 1) = 1.0;
  onehot.expected_transitions = Eigen::MatrixXd::Zero(40, 40);
  onehot.expected_transitions(0, 1) = 1.0;
  mixed.Add(ConstFramesView(data[0].data(), 2, 2), onehot);
  EXPECT_EQ(mixed.transitions.rows(), 40);
  const Hmm<GaussianDiagEmission> m = Maximization(sparse, mixed, {});
  const double row0 = stats.transition_values.segment(0, 3).sum() + 1.0;
  EXPECT_NEAR(m.chain().transitions()(0, 1), (stats.transition_values(1) + 1.0) / row0, 1e-14);
}

TEST(BaumWelchTest, MasksStayZeroAndFrozenGroupsStayFixed) {
  const auto data = Sample(Truth(), 20, 100, 3);
  const auto views = Views(data);
  // Left-to-right start: the zeros below the diagonal and the skip must stay zero.
  Hmm<GaussianDiagEmission> ltr(
      StateChain(Eigen::Vector3d(1, 0, 0),
                 (Eigen::Matrix3d() << 0.5, 0.5, 0, 0, 0.5, 0.5, 0, 0, 1).finished()),
      Perturbed().emission());
  auto r = BaumWelch(ltr, std::span<const ConstFramesView>(views), {.max_iterations = 10});
  const Eigen::Matrix3d a = r.model.chain().transitions();
  EXPECT_EQ(a(1, 0), 0.0);
  EXPECT_EQ(a(2, 0), 0.0);
  EXPECT_EQ(a(2, 1), 0.0);
  EXPECT_EQ(a(0, 2), 0.0);
  EXPECT_EQ(r.model.chain().initial()(1), 0.0);

  auto frozen = BaumWelch(Perturbed(), std::span<const ConstFramesView>(views),
                          {.max_iterations = 5, .update_initial = false, .update_emission = false});
  EXPECT_TRUE(frozen.model.emission().means() == Perturbed().emission().means());
  EXPECT_TRUE(frozen.model.emission().variances() == Perturbed().emission().variances());
  EXPECT_TRUE(frozen.model.chain().initial() == Perturbed().chain().initial());
  EXPECT_FALSE(frozen.model.chain().transitions() == Perturbed().chain().transitions());
  for (size_t k = 1; k < frozen.log_likelihoods.size(); ++k) {
    EXPECT_GE(frozen.log_likelihoods[k],
              frozen.log_likelihoods[k - 1] - 1e-9 * std::abs(frozen.log_likelihoods[k]));
  }
}

TEST(BaumWelchTest, CategoricalEmIsMonotoneAndExitProbabilitiesAreLearned) {
  // Sequences of a 2-state model that always ends in state 1: "aaab", "aab", "ab".
  std::vector<std::vector<int32_t>> raw = {{0, 0, 0, 1}, {0, 0, 1}, {0, 1}, {0, 0, 0, 0, 1}};
  std::vector<std::span<const int32_t>> seqs(raw.begin(), raw.end());
  Hmm<CategoricalEmission> start(
      StateChain(Eigen::Vector2d(0.5, 0.5), (Eigen::Matrix2d() << 0.4, 0.4, 0.4, 0.4).finished(),
                 Eigen::Vector2d(0.2, 0.2)),
      CategoricalEmission((Eigen::MatrixXd(2, 2) << 0.6, 0.4, 0.4, 0.6).finished()));
  auto r = BaumWelch(start, std::span<const std::span<const int32_t>>(seqs),
                     {.max_iterations = 300, .tolerance = 1e-12});
  for (size_t k = 1; k < r.log_likelihoods.size(); ++k) {
    EXPECT_GE(r.log_likelihoods[k], r.log_likelihoods[k - 1] - 1e-12);
  }
  // The maximum-likelihood model is deterministic: state 0 emits a and stays
  // with p, state 1 emits b and exits. The data a^k b with k = 3, 2, 1, 4 has
  // likelihood Pi p^(k-1) (1 - p): 6 stays and 4 leaves, so p = 0.6 and
  // log-likelihood 6 log 0.6 + 4 log 0.4 (closed form).
  const double ll = ForwardLogLikelihood(r.model.chain(), r.model.LogLikelihoods(seqs[0])) +
                    ForwardLogLikelihood(r.model.chain(), r.model.LogLikelihoods(seqs[1])) +
                    ForwardLogLikelihood(r.model.chain(), r.model.LogLikelihoods(seqs[2])) +
                    ForwardLogLikelihood(r.model.chain(), r.model.LogLikelihoods(seqs[3]));
  const double closed_form = 6 * std::log(0.6) + 4 * std::log(0.4);
  EXPECT_NEAR(ll, closed_form, 1e-6);
  ASSERT_TRUE(r.model.chain().exit().has_value());
  EXPECT_NEAR((*r.model.chain().exit())(1), 1.0, 1e-6);
}

TEST(BaumWelchTest, StateWithoutDataKeepsItsParametersWithoutNaN) {
  // State 2 is unreachable (initial 0, no transitions into it): no responsibility.
  const auto data = Sample(Truth(), 5, 50, 5);
  const auto views = Views(data);
  Hmm<GaussianDiagEmission> start(
      StateChain(Eigen::Vector3d(0.5, 0.5, 0),
                 (Eigen::Matrix3d() << 0.5, 0.5, 0, 0.5, 0.5, 0, 0.3, 0.3, 0.4).finished()),
      Perturbed().emission());
  auto r = BaumWelch(start, std::span<const ConstFramesView>(views), {.max_iterations = 3});
  EXPECT_EQ(r.states_without_data, std::vector<Eigen::Index>{2});
  EXPECT_TRUE(r.model.emission().means().row(2) == start.emission().means().row(2));
  EXPECT_FALSE(r.model.emission().means().hasNaN());
}

TEST(BaumWelchTest, HundredsOfNatsBetweenStatesGiveFiniteParameters) {
  // Seed 000's failure in miniature (tests/models/two_branches.h): two
  // states that never switch, variance 1/1000, means 0 and 1; 3 frames at
  // 0.253 favour state 0 by 247 nats each, then 10 frames at 1.1 state 1 by
  // 600 each. The path is state 1 throughout, carried by the scaled forward
  // pass as a denormal: before, beta^ overflowed, gamma was NaN and the M-step
  // refused "mean (1, 0) is -nan".
  std::vector<FrameMatrix> data;
  for (int s = 0; s < 3; ++s) {
    FrameMatrix x(13 + s, 1);
    for (Eigen::Index t = 0; t < x.rows(); ++t) x(t, 0) = t < 3 ? 0.253 : 1.1 + 0.01 * s;
    data.push_back(std::move(x));
  }
  const auto views = Views(data);
  const Hmm<GaussianDiagEmission> start(
      StateChain(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Identity()),
      GaussianDiagEmission((Eigen::MatrixXd(2, 1) << 0, 1).finished(),
                           Eigen::MatrixXd::Constant(2, 1, 1e-3)));
  const auto r = BaumWelch(start, std::span<const ConstFramesView>(views),
                           {.max_iterations = 4, .tolerance = -1.0});
  EXPECT_EQ(r.updates, 4);
  EXPECT_TRUE(r.model.emission().means().allFinite());
  EXPECT_TRUE(r.model.emission().variances().allFinite());
  EXPECT_TRUE(r.model.chain().initial().allFinite());
  for (size_t k = 0; k < r.log_likelihoods.size(); ++k) {
    EXPECT_TRUE(std::isfinite(r.log_likelihoods[k])) << k;
    if (k > 0) {
      EXPECT_GE(r.log_likelihoods[k],
                r.log_likelihoods[k - 1] - 1e-9 * std::abs(r.log_likelihoods[k - 1]))
          << k;
    }
  }
  // Every frame belongs to state 1: its mean is the frames' mean, and state 0,
  // left without data, keeps its parameters.
  double sum = 0.0, frames = 0.0;
  for (const auto& x : data) {
    sum += x.sum();
    frames += static_cast<double>(x.rows());
  }
  EXPECT_NEAR(r.model.emission().means()(1, 0), sum / frames, 1e-12);
  EXPECT_EQ(r.states_without_data, std::vector<Eigen::Index>{0});
  EXPECT_EQ(r.model.emission().means()(0, 0), 0.0);
}

TEST(BaumWelchTest, NonFinitePosteriorsAreRefusedNamingSequenceAndFrame) {
  const Hmm<GaussianDiagEmission> hmm = Perturbed();
  FrameMatrix x = FrameMatrix::Zero(4, 2);
  const ConstFramesView view(x.data(), 4, 2);
  models::Posteriors p = hmm.Posterior(view);
  Statistics<GaussianDiagEmission> stats(hmm);
  p.gamma(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { stats.Add(view, p); }),
              ::testing::HasSubstr("frame 2: the posterior of state 1 is nan"));
  EXPECT_EQ(stats.sequences, 0);  // Nothing was added.
  p.log_likelihood = INFINITY;
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { stats.Add(view, p); }),
              ::testing::HasSubstr("log-likelihood is inf"));
  // Through the E-step, the error names the sequence: the second one has a
  // frame no state explains (a categorical symbol of probability 0).
  const Hmm<CategoricalEmission> categorical(
      StateChain(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Constant(0.5)),
      CategoricalEmission((Eigen::MatrixXd(2, 3) << 0.5, 0.5, 0, 0.5, 0.5, 0).finished()));
  const std::vector<int32_t> fine = {0, 1, 0}, impossible = {0, 2, 1};
  const std::vector<CategoricalEmission::Sequence> sequences = {fine, impossible};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                Expectation(categorical, std::span<const CategoricalEmission::Sequence>(sequences));
              }),
              ::testing::HasSubstr("sequence 1: the sequence has probability 0 under the model "
                                   "(frame 1 cannot be reached)"));
}

TEST(BaumWelchTest, InvalidInput) {
  std::vector<ConstFramesView> none;
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { BaumWelch(Perturbed(), std::span<const ConstFramesView>(none)); }),
              ::testing::HasSubstr("no training sequences"));
  FrameMatrix empty(0, 2);
  std::vector<ConstFramesView> one = {ConstFramesView(empty.data(), 0, 2)};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { BaumWelch(Perturbed(), std::span<const ConstFramesView>(one)); }),
              ::testing::HasSubstr("sequence 0: empty sequence"));
  FrameMatrix x = FrameMatrix::Zero(3, 2);
  std::vector<ConstFramesView> ok = {ConstFramesView(x.data(), 3, 2)};
  models::EmissionTrainingOptions bad;
  bad.variance_floor = 0.0;
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                BaumWelch(Perturbed(), std::span<const ConstFramesView>(ok), {.emission = bad});
              }),
              ::testing::HasSubstr("variance floor 0, expected a positive number"));
}

}  // namespace
}  // namespace apprentice::train

namespace apprentice::train {
namespace {

TEST(BaumWelchTest, GaussianMixtureEmIsMonotoneAndThreadInvariant) {
  using models::GaussianMixtureDiagEmission;
  using CM = GaussianMixtureDiagEmission::ComponentMatrix;
  const auto data = Sample(Truth(), 20, 100, 21);
  const auto views = Views(data);
  Hmm<GaussianMixtureDiagEmission> start(
      StateChain(Eigen::Vector2d(0.5, 0.5), (Eigen::Matrix2d() << 0.9, 0.1, 0.1, 0.9).finished()),
      GaussianMixtureDiagEmission(
          Eigen::MatrixXd::Constant(2, 2, 0.5),
          {(CM(2, 2) << -3, 0, 0, 2).finished(), (CM(2, 2) << 2, 1, 3, -2).finished()},
          {CM::Constant(2, 2, 2.0), CM::Constant(2, 2, 2.0)}));
  omp_set_num_threads(1);
  auto one = BaumWelch(start, std::span<const ConstFramesView>(views),
                       {.max_iterations = 15, .tolerance = -1});
  omp_set_num_threads(2);
  auto two = BaumWelch(start, std::span<const ConstFramesView>(views),
                       {.max_iterations = 15, .tolerance = -1});
  for (size_t k = 1; k < one.log_likelihoods.size(); ++k) {
    EXPECT_GE(one.log_likelihoods[k],
              one.log_likelihoods[k - 1] - 1e-9 * std::abs(one.log_likelihoods[k]));
  }
  EXPECT_EQ(one.log_likelihoods, two.log_likelihoods);
  EXPECT_TRUE(one.model.emission().weights() == two.model.emission().weights());
  EXPECT_GT(one.log_likelihoods.back(), one.log_likelihoods.front());
}

TEST(BaumWelchTest, MixtureStatisticsFromTheKeptSoftmaxTermsEqualRecomputedOnes) {
  // Statistics::Add with Hmm::Posterior's workspace reuses the softmax terms
  // the mixture's LogLikelihood kept (GaussianMixtureDiagEmission, N*K = 6
  // and 10: one and two blocks of lanes); the sums must be Add's without
  // them bit for bit, for complete sequences, one with a missing value, a
  // component of weight 0 (terms exp(-inf) = 0) and frames hundreds of nats
  // from a state (terms below exp's range). Mismatched terms are refused.
  using models::GaussianMixtureDiagEmission;
  using CM = GaussianMixtureDiagEmission::ComponentMatrix;
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0.0, 3.0);
  for (Eigen::Index k : {3, 5}) {
    Eigen::MatrixXd weights = Eigen::MatrixXd::Constant(2, k, 1.0 / static_cast<double>(k));
    weights(1, 0) = 0.0;
    weights.row(1) /= weights.row(1).sum();
    std::vector<CM> means, variances;
    for (int i = 0; i < 2; ++i) {
      CM m(k, 3);
      for (Eigen::Index c = 0; c < m.size(); ++c) m.data()[c] = normal(rng);
      means.push_back(m);
      variances.push_back(CM::Constant(k, 3, i == 0 ? 0.01 : 2.0));
    }
    const Hmm<GaussianMixtureDiagEmission> hmm(
        StateChain(Eigen::Vector2d(0.6, 0.4), (Eigen::Matrix2d() << 0.8, 0.2, 0.3, 0.7).finished()),
        GaussianMixtureDiagEmission(weights, means, variances));
    std::vector<FrameMatrix> data;
    for (int q = 0; q < 3; ++q) {
      data.emplace_back(37 + q * 11, 3);
      for (Eigen::Index c = 0; c < data.back().size(); ++c) data.back().data()[c] = normal(rng);
    }
    data[1](5, 2) = std::nan("");
    data[2](9, 0) = 40.0;  // far from every component of the narrow state
    Statistics<GaussianMixtureDiagEmission> kept(hmm), recomputed(hmm);
    Hmm<GaussianMixtureDiagEmission>::Workspace workspace;
    models::Posteriors posteriors;
    for (const FrameMatrix& x : data) {
      const ConstFramesView view(x.data(), x.rows(), x.cols());
      hmm.Posterior(view, posteriors, workspace);
      EXPECT_EQ(workspace.frame_terms.rows(), x.rows());
      kept.Add(view, posteriors, workspace);
      recomputed.Add(view, posteriors);
    }
    EXPECT_EQ(kept.Pack(), recomputed.Pack()) << "K " << k;
    auto acc = hmm.emission().MakeAccumulator();
    const ConstFramesView first(data[0].data(), data[0].rows(), 3);
    EXPECT_THROW(acc.Add(first, posteriors.gamma, workspace.frame_terms), InvalidArgument);
  }
}

// --- distributed E-steps (core/distributed.h) ----------------------------------------

TEST(DistributedBaumWelchTest, ModelsAreBitIdenticalForAnyNumberOfProcesses) {
  // 70 sequences: 64 chunks of one or two sequences, spread unevenly.
  const auto data = Sample(Truth(), 70, 40, 13);
  const auto views = Views(data);
  const std::span<const ConstFramesView> span(views);
  const auto alone = BaumWelch(Perturbed(), span, {.max_iterations = 4}).model;
  for (int ranks : {2, 3, 5}) {
    const auto models =
        OnRanks<std::optional<Hmm<GaussianDiagEmission>>>(ranks, [&](Communicator& c) {
          return std::optional(
              BaumWelch(Perturbed(), span, {.max_iterations = 4, .communicator = &c}).model);
        });
    for (const auto& m : models) {
      EXPECT_TRUE(m->emission().means() == alone.emission().means()) << ranks << " ranks";
      EXPECT_TRUE(m->emission().variances() == alone.emission().variances()) << ranks;
      EXPECT_TRUE(m->chain().transitions() == alone.chain().transitions()) << ranks;
      EXPECT_TRUE(m->chain().initial() == alone.chain().initial()) << ranks;
    }
  }
}

TEST(DistributedBaumWelchTest, EveryRankThrowsTheErrorOfTheLowestFailingChunk) {
  // Sequences 5 and 9 are empty: chunk 5 (rank 1 of 3 with 12 chunks) fails
  // first, and every rank -- also rank 0, whose chunks are fine -- throws
  // the message the one-process E-step gives.
  auto data = Sample(Truth(), 12, 20, 3);
  data[5].resize(0, 2);
  data[9].resize(0, 2);
  const auto views = Views(data);
  const std::span<const ConstFramesView> span(views);
  std::string alone;
  try {
    Expectation(Perturbed(), span);
  } catch (const InvalidArgument& e) {
    alone = e.what();
  }
  EXPECT_EQ(alone, "sequence 5: empty sequence");
  const auto messages = OnRanks<std::string>(3, [&](Communicator& c) -> std::string {
    try {
      Expectation(Perturbed(), span, &c);
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "no error";
  });
  for (const auto& m : messages) EXPECT_EQ(m, alone);
}

TEST(DistributedBaumWelchTest, ErrorsKeepTheirTypeAndDiagnosticsAcrossRanks) {
  const Diagnostic d{.where = {.file = "a.csv", .line = 4, .column = 2}, .message = "bad"};
  try {
    std::rethrow_exception(DecodeError(EncodeError(std::make_exception_ptr(InputError(d)))));
  } catch (const InputError& e) {
    ASSERT_EQ(e.diagnostics().size(), 1u);
    EXPECT_EQ(e.diagnostics()[0].ToString(), "a.csv:4:2: bad");
  }
  EXPECT_THROW(std::rethrow_exception(
                   DecodeError(EncodeError(std::make_exception_ptr(IoError("disk full"))))),
               IoError);
  EXPECT_THROW(std::rethrow_exception(
                   DecodeError(EncodeError(std::make_exception_ptr(std::runtime_error("other"))))),
               std::runtime_error);
  // Statistics of another model shape are refused, not misread.
  Statistics<GaussianDiagEmission> s(Perturbed());
  const std::string bytes = s.Pack();
  Statistics<GaussianDiagEmission> t(s);
  t.Unpack(bytes);
  EXPECT_THROW(t.Unpack(std::string_view(bytes).substr(0, bytes.size() - 1)), Error);
}

}  // namespace
}  // namespace apprentice::train
