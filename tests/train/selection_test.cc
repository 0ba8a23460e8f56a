// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/selection.h"

#include <omp.h>

#include <cmath>

#include "apprentice/models/online.h"
#include "test_util.h"

namespace apprentice::train {
namespace {

using models::GaussianDiagEmission;
using models::Hmm;
using models::StateChain;

TEST(SupervisedTest, CountsAndClosedFormMoments) {
  // Two sequences with known states; expected values counted by hand.
  FrameMatrix a(4, 1), b(3, 1);
  a << 1.0, 3.0, 10.0, 12.0;
  b << 2.0, 11.0, 13.0;
  std::vector<ConstFramesView> seqs = {ConstFramesView(a.data(), 4, 1),
                                       ConstFramesView(b.data(), 3, 1)};
  std::vector<int32_t> sa = {0, 0, 1, 1}, sb = {0, 1, 1};
  std::vector<std::span<const int32_t>> paths = {sa, sb};
  Hmm<GaussianDiagEmission> shape(
      ErgodicChain(2),
      GaussianDiagEmission(Eigen::MatrixXd::Zero(2, 1), Eigen::MatrixXd::Ones(2, 1)));
  Hmm<GaussianDiagEmission> m =
      SupervisedEstimate(shape, std::span<const ConstFramesView>(seqs),
                         std::span<const std::span<const int32_t>>(paths));
  // Initial: both start in 0. Transitions: 0->0 once, 0->1 twice, 1->1 twice.
  EXPECT_EQ(m.chain().initial(), Eigen::Vector2d(1.0, 0.0));
  EXPECT_DOUBLE_EQ(m.chain().transitions()(0, 0), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.chain().transitions()(0, 1), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.chain().transitions()(1, 1), 1.0);
  // State 0 frames {1, 3, 2}: mean 2, variance 2/3; state 1 {10, 12, 11, 13}: mean 11.5,
  // variance 1.25.
  EXPECT_DOUBLE_EQ(m.emission().means()(0, 0), 2.0);
  EXPECT_NEAR(m.emission().variances()(0, 0), 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.emission().means()(1, 0), 11.5);
  EXPECT_NEAR(m.emission().variances()(1, 0), 1.25, 1e-12);
  // Pseudo-counts: transitions (1+1, 2+1) / 5 and (0+1, 2+1) / 4.
  Hmm<GaussianDiagEmission> smoothed = SupervisedEstimate(
      shape, std::span<const ConstFramesView>(seqs),
      std::span<const std::span<const int32_t>>(paths), {.transition_pseudo_count = 1.0});
  EXPECT_DOUBLE_EQ(smoothed.chain().transitions()(0, 0), 0.4);
  EXPECT_DOUBLE_EQ(smoothed.chain().transitions()(1, 0), 0.25);
  std::vector<int32_t> bad = {0, 2, 1};
  std::vector<std::span<const int32_t>> bad_paths = {sa, bad};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                SupervisedEstimate(shape, std::span<const ConstFramesView>(seqs),
                                   std::span<const std::span<const int32_t>>(bad_paths));
              }),
              ::testing::HasSubstr("sequence 1 frame 1 has state 2, expected [0, 2)"));
}

TEST(SelectionTest, ParameterCountsAndCriteria) {
  GaussianDiagEmission e(Eigen::MatrixXd::Zero(3, 2), Eigen::MatrixXd::Ones(3, 2));
  // Ergodic: 2 initial + 3*2 transitions + 3*2*2 Gaussian = 20.
  EXPECT_EQ(FreeParameters(Hmm<GaussianDiagEmission>(ErgodicChain(3), e)), 20);
  // Left-to-right, jump 1: initial fixed (0), rows [s, 1-s, 0], [0, s, 1-s], [0, 0, 1] -> 1 + 1 +
  // 0;
  // + 12.
  EXPECT_EQ(FreeParameters(Hmm<GaussianDiagEmission>(LeftToRightChain(3, 1), e)), 14);
  // Jump 2 over 4 states: rows have 3, 3, 2, 1 non-zeros -> 2 + 2 + 1 + 0 = 5 = Sigma min(2, 3 -
  // i).
  EXPECT_EQ(ChainFreeParameters(LeftToRightChain(4, 2)), 5);
  // Exit probabilities are one more entry per row: [0.5, 0.3 | 0.2], [0, 0.6 | 0.4] -> 2 + 1,
  // initial [1, 0] -> 0.
  EXPECT_EQ(ChainFreeParameters(StateChain(Eigen::Vector2d(1, 0),
                                           (Eigen::Matrix2d() << 0.5, 0.3, 0, 0.6).finished(),
                                           Eigen::VectorXd(Eigen::Vector2d(0.2, 0.4)))),
            3);
  // Categorical, 3 states x 4 symbols: 3*3 = 9 (+ 8 for the ergodic chain).
  models::CategoricalEmission c(Eigen::MatrixXd::Constant(3, 4, 0.25));
  EXPECT_EQ(EmissionFreeParameters(c), 9);
  EXPECT_EQ(FreeParameters(Hmm<models::CategoricalEmission>(ErgodicChain(3), c)), 17);
  // Mixture of K = 2 diagonal Gaussians in D = 3, N = 2: 2*(1 + 2*2*3) = 26.
  using Mixture = models::GaussianMixtureDiagEmission;
  std::vector<Mixture::ComponentMatrix> means(2, Mixture::ComponentMatrix::Zero(2, 3));
  std::vector<Mixture::ComponentMatrix> vars(2, Mixture::ComponentMatrix::Ones(2, 3));
  EXPECT_EQ(EmissionFreeParameters(Mixture(Eigen::MatrixXd::Constant(2, 2, 0.5), means, vars)), 26);
  EXPECT_DOUBLE_EQ(Bic(-100.0, 5, 1000), 200.0 + 5.0 * std::log(1000.0));
  EXPECT_DOUBLE_EQ(Aic(-100.0, 5), 210.0);
}

TEST(SelectionTest, ParameterCountsOfTheOtherEmissions) {
  // Full Gaussian, N = 2, D = 3: 2*(3 means + 6 covariance entries) = 18.
  const std::vector<Eigen::MatrixXd> eye(2, Eigen::MatrixXd::Identity(3, 3));
  EXPECT_EQ(EmissionFreeParameters(models::GaussianFullEmission(Eigen::MatrixXd::Zero(2, 3), eye)),
            18);
  // Mixture of K = 2 full Gaussians, N = 2, D = 3: 2*(1 + 2*9) = 38.
  using FullMixture = models::GaussianMixtureFullEmission;
  const std::vector<FullMixture::ComponentMatrix> means(2,
                                                        FullMixture::ComponentMatrix::Zero(2, 3));
  const std::vector<std::vector<Eigen::MatrixXd>> covs(2, eye);
  EXPECT_EQ(EmissionFreeParameters(FullMixture(Eigen::MatrixXd::Constant(2, 2, 0.5), means, covs)),
            38);
  // Product of channels with 3 and 5 symbols, N = 2: 2*(2 + 4) = 12.
  EXPECT_EQ(EmissionFreeParameters(models::ProductCategoricalEmission(
                {Eigen::MatrixXd::Constant(2, 3, 1.0 / 3), Eigen::MatrixXd::Constant(2, 5, 0.2)})),
            12);
  // A fixed classifier confusion adds nothing; a trainable one N(C - 1) = 2*3.
  const Eigen::MatrixXd confusion = Eigen::MatrixXd::Constant(2, 4, 0.25);
  EXPECT_EQ(EmissionFreeParameters(models::ClassifierPosteriorEmission(confusion)), 0);
  EXPECT_EQ(EmissionFreeParameters(models::ClassifierPosteriorEmission(confusion, true)), 6);
  EXPECT_EQ(EmissionFreeParameters(models::ScaledPosteriorEmission(
                {0, 1}, Eigen::VectorXd(Eigen::Vector2d(0.5, 0.5)))),
            0);
}

TEST(SelectionTest, BestRowTiesToFewerStates) {
  std::vector<SelectionRow> rows(3);
  rows[0].bic = 5, rows[1].bic = 3, rows[2].bic = 3;
  rows[0].aic = 1, rows[1].aic = 2, rows[2].aic = 0.5;
  EXPECT_EQ(BestRow(rows, Criterion::kBic), 1u);
  EXPECT_EQ(BestRow(rows, Criterion::kAic), 2u);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [] { BestRow(std::span<const SelectionRow>(), Criterion::kBic); }),
              ::testing::HasSubstr("no selection rows"));
}

struct Sampled {
  std::vector<FrameMatrix> data;
  std::vector<ConstFramesView> views;
};

Sampled ThreeStates(int sequences, int64_t frames) {
  Hmm<GaussianDiagEmission> truth(
      StateChain(
          Eigen::Vector3d(0.4, 0.3, 0.3),
          (Eigen::Matrix3d() << 0.9, 0.05, 0.05, 0.05, 0.9, 0.05, 0.05, 0.05, 0.9).finished()),
      GaussianDiagEmission((Eigen::MatrixXd(3, 2) << -4, 0, 0, 4, 4, -4).finished(),
                           Eigen::MatrixXd::Ones(3, 2)));
  Sampled s;
  for (int k = 0; k < sequences; ++k) {
    s.data.push_back(models::Sample(truth, frames, 100 + static_cast<uint64_t>(k)).frames);
  }
  for (const auto& x : s.data) s.views.emplace_back(x.data(), x.rows(), x.cols());
  return s;
}

TEST(SelectionTest, BicPicksTheGeneratingStateCount) {
  // Seed 002 section 3.2: the minimum BIC over the state counts is the generating 3.
  const Sampled s = ThreeStates(10, 200);
  SelectionOptions options;
  options.fit.training.max_iterations = 50;
  options.fit.start.init.seed = 1;
  options.fit.restarts = 2;
  const auto result =
      SelectStates<GaussianDiagEmission>(std::span<const ConstFramesView>(s.views), 1, 5, options);
  const auto& rows = result.rows;
  ASSERT_EQ(rows.size(), 5u);
  ASSERT_EQ(result.models.size(), 5u);
  EXPECT_EQ(rows[result.best].states, 3);
  EXPECT_EQ(result.best, BestRow(rows, Criterion::kBic));
  int64_t frames = 0;
  for (const auto& x : s.views) frames += x.rows();
  for (size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k].states, static_cast<Eigen::Index>(k + 1));
    EXPECT_EQ(result.models[k].num_states(), rows[k].states);
    EXPECT_EQ(rows[k].parameters, FreeParameters(result.models[k]));
    EXPECT_DOUBLE_EQ(rows[k].bic, Bic(rows[k].log_likelihood, rows[k].parameters, frames));
    EXPECT_DOUBLE_EQ(rows[k].aic, Aic(rows[k].log_likelihood, rows[k].parameters));
    EXPECT_EQ(rows[k].restart_log_likelihoods.size(), 2u);
  }
  // More states never fit worse by much (nested models, up to local optima).
  EXPECT_GT(rows[2].log_likelihood, rows[0].log_likelihood);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                SelectStates<GaussianDiagEmission>(std::span<const ConstFramesView>(s.views), 3, 2);
              }),
              ::testing::HasSubstr("state range [3, 2]"));
}

TEST(SelectionTest, ParallelCountsAreBitIdenticalToSerialFits) {
  // 70 sequences: more than the E-step's 64 chunks, so each count's nested
  // E-steps really split; the parallel selection must equal one
  // FitWithRestarts per count run alone, for 1 and 2 threads.
  const Sampled s = ThreeStates(70, 25);
  const std::span<const ConstFramesView> x(s.views);
  SelectionOptions options;
  options.fit.training.max_iterations = 6;
  options.fit.restarts = 2;
  options.fit.start.topology = Topology::kLeftToRight;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(2);
  const auto parallel = SelectStates<GaussianDiagEmission>(x, 1, 4, options);
  omp_set_num_threads(1);
  const auto serial = SelectStates<GaussianDiagEmission>(x, 1, 4, options);
  for (Eigen::Index n = 1; n <= 4; ++n) {
    omp_set_num_threads(static_cast<int>(n % 2) + 1);
    const auto alone = FitWithRestarts<GaussianDiagEmission>(x, n, options.fit);
    for (const auto* r : {&parallel, &serial}) {
      const auto& m = r->models[static_cast<size_t>(n - 1)];
      EXPECT_EQ(m.emission().means(), alone.best.model.emission().means()) << n;
      EXPECT_EQ(m.emission().variances(), alone.best.model.emission().variances()) << n;
      EXPECT_EQ(m.chain().transitions(), alone.best.model.chain().transitions()) << n;
      EXPECT_EQ(r->rows[static_cast<size_t>(n - 1)].log_likelihood, alone.log_likelihood) << n;
    }
  }
  omp_set_num_threads(saved);
  // An error in one count is reported after all counts ran: 30 frames cannot
  // feed 31 left-to-right states.
  FrameMatrix few = FrameMatrix::Zero(30, 1);
  const ConstFramesView f(few.data(), 30, 1);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                SelectStates<GaussianDiagEmission>(std::span<const ConstFramesView>(&f, 1), 29, 32,
                                                   options);
              }),
              ::testing::HasSubstr("state 30 receives no observed value"));
}

TEST(SelectionTest, BicPicksTheStateCountOfProductAndClassifierData) {
  // Product-categorical: three sticky states seen through two channels (3 and
  // 2 symbols). BIC picks the generating 3, and n_p counts the channels.
  const Hmm<models::ProductCategoricalEmission> product(
      StateChain(
          Eigen::Vector3d(0.4, 0.3, 0.3),
          (Eigen::Matrix3d() << 0.9, 0.05, 0.05, 0.05, 0.9, 0.05, 0.05, 0.05, 0.9).finished()),
      models::ProductCategoricalEmission(
          {(Eigen::MatrixXd(3, 3) << 0.8, 0.1, 0.1, 0.1, 0.8, 0.1, 0.1, 0.1, 0.8).finished(),
           (Eigen::MatrixXd(3, 2) << 0.9, 0.1, 0.5, 0.5, 0.1, 0.9).finished()}));
  std::vector<models::SymbolMatrix> data;
  for (uint64_t k = 0; k < 15; ++k) {
    data.push_back(models::Sample(product, 200, 300 + k).frames.cast<int32_t>());
  }
  std::vector<models::ConstSymbolsView> views;
  for (const auto& x : data) views.emplace_back(x.data(), x.rows(), x.cols());
  SelectionOptions options;
  options.fit.restarts = 3;
  options.fit.start.init.seed = 2;
  options.fit.training.max_iterations = 200;
  const auto p = SelectStates<models::ProductCategoricalEmission>(
      std::span<const models::ConstSymbolsView>(views), 1, 5, options);
  ASSERT_EQ(p.rows.size(), 5u);
  EXPECT_EQ(p.rows[p.best].states, 3);
  for (size_t k = 0; k < p.rows.size(); ++k) {
    const int64_t n = static_cast<int64_t>(k + 1);
    // Ergodic chain (N - 1) + N(N - 1), emission N((3 - 1) + (2 - 1)).
    EXPECT_EQ(p.rows[k].parameters, (n - 1) + n * (n - 1) + 3 * n) << n;
    EXPECT_DOUBLE_EQ(p.rows[k].bic, Bic(p.rows[k].log_likelihood, p.rows[k].parameters, 3000));
  }

  // Classifier-posterior: the fitted confusion is trainable, so it counts
  // N(C - 1) parameters; a left-to-right 3-state action through a classifier
  // right 80 % of the time is selected as 3 states.
  Eigen::MatrixXd confusion(3, 4);
  confusion << 0.8, 0.1, 0.05, 0.05, 0.05, 0.85, 0.05, 0.05, 0.05, 0.05, 0.8, 0.1;
  const Hmm<models::CategoricalEmission> labels(
      StateChain(Eigen::Vector3d(1, 0, 0),
                 (Eigen::Matrix3d() << 0.95, 0.05, 0, 0, 0.95, 0.05, 0, 0, 1).finished()),
      models::CategoricalEmission(confusion));
  std::vector<std::vector<int32_t>> classes;
  for (uint64_t k = 0; k < 30; ++k) {
    const FrameMatrix f = models::Sample(labels, 90, 600 + k).frames;
    classes.emplace_back(f.rows());
    for (Eigen::Index t = 0; t < f.rows(); ++t) {
      classes.back()[static_cast<size_t>(t)] = static_cast<int32_t>(f(t, 0));
    }
  }
  std::vector<std::span<const int32_t>> class_views(classes.begin(), classes.end());
  options.fit.start.topology = Topology::kLeftToRight;
  const auto c = SelectStates<models::ClassifierPosteriorEmission>(
      std::span<const std::span<const int32_t>>(class_views), 1, 5, options);
  EXPECT_EQ(c.rows[c.best].states, 3);
  for (size_t k = 0; k < c.rows.size(); ++k) {
    const int64_t n = static_cast<int64_t>(k + 1);
    EXPECT_TRUE(c.models[k].emission().trainable());
    // Left-to-right (jumps <= 1) chain N - 1, confusion N(4 - 1).
    EXPECT_EQ(c.rows[k].parameters, (n - 1) + 3 * n) << n;
  }
}

}  // namespace
}  // namespace apprentice::train
