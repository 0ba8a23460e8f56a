// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/selection.h"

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
  // Initial: both start in 0. Transitions: 0→0 once, 0→1 twice, 1→1 twice.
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
  // Ergodic: 2 initial + 3·2 transitions + 3·2·2 Gaussian = 20.
  EXPECT_EQ(FreeParameters(Hmm<GaussianDiagEmission>(ErgodicChain(3), e)), 20);
  // Left-to-right, jump 1: initial fixed (0), rows [s, 1−s, 0], [0, s, 1−s], [0, 0, 1] → 1 + 1 + 0;
  // + 12.
  EXPECT_EQ(FreeParameters(Hmm<GaussianDiagEmission>(LeftToRightChain(3, 1), e)), 14);
  EXPECT_DOUBLE_EQ(Bic(-100.0, 5, 1000), 200.0 + 5.0 * std::log(1000.0));
  EXPECT_DOUBLE_EQ(Aic(-100.0, 5), 210.0);
}

TEST(SelectionTest, BicPicksTheGeneratingStateCount) {
  Hmm<GaussianDiagEmission> truth(
      StateChain(
          Eigen::Vector3d(0.4, 0.3, 0.3),
          (Eigen::Matrix3d() << 0.9, 0.05, 0.05, 0.05, 0.9, 0.05, 0.05, 0.05, 0.9).finished()),
      GaussianDiagEmission((Eigen::MatrixXd(3, 2) << -4, 0, 0, 4, 4, -4).finished(),
                           Eigen::MatrixXd::Ones(3, 2)));
  std::vector<FrameMatrix> data;
  for (uint64_t s = 0; s < 10; ++s) data.push_back(models::Sample(truth, 200, 100 + s).frames);
  std::vector<ConstFramesView> views;
  for (const auto& x : data) views.emplace_back(x.data(), x.rows(), x.cols());
  SelectionOptions options;
  options.training.max_iterations = 50;
  options.init.seed = 1;
  const auto rows = SelectStates(std::span<const ConstFramesView>(views), 1, 5, options);
  ASSERT_EQ(rows.size(), 5u);
  size_t best = 0;
  for (size_t k = 1; k < rows.size(); ++k) {
    if (rows[k].bic < rows[best].bic) best = k;
  }
  EXPECT_EQ(rows[best].states, 3);
  // More states never fit worse by much (nested models, up to local optima).
  EXPECT_GT(rows[2].log_likelihood, rows[0].log_likelihood);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { SelectStates(std::span<const ConstFramesView>(views), 3, 2); }),
              ::testing::HasSubstr("state range [3, 2]"));
}

}  // namespace
}  // namespace apprentice::train
