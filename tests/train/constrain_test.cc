// SPDX-License-Identifier: Apache-2.0
// ConstrainChain (train/initialize.h): a user's transition mask and allowed
// initial states, applied to a start chain and kept through Baum-Welch.
#include <random>

#include "apprentice/models/emissions.h"
#include "apprentice/models/online.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/initialize.h"
#include "test_util.h"

namespace apprentice::train {
namespace {

using apprentice::testing::InvalidArgumentMessage;

TEST(ConstrainChainTest, MaskAndInitialStatesRenormalise) {
  const models::StateChain ergodic = ErgodicChain(3);  // stay 0.5, 0.25 to each other state
  Eigen::MatrixXd mask(3, 3);
  mask << 1, 1, 0,  //
      0, 1, 1,      //
      1, 0, 0;      // state 2 may only go back to state 0
  const std::vector<Eigen::Index> starts = {0, 2};
  const models::StateChain c = ConstrainChain(ergodic, mask, starts);
  Eigen::MatrixXd want(3, 3);
  want << 0.5 / 0.75, 0.25 / 0.75, 0,  //
      0, 0.5 / 0.75, 0.25 / 0.75,      //
      1, 0, 0;
  EXPECT_LE((c.transitions() - want).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_DOUBLE_EQ(c.initial()(0), 0.5);
  EXPECT_EQ(c.initial()(1), 0.0);
  EXPECT_DOUBLE_EQ(c.initial()(2), 0.5);
  // No mask, no initial constraint: the chain as it was.
  const models::StateChain same = ConstrainChain(ergodic, Eigen::MatrixXd());
  EXPECT_TRUE(same.transitions() == ergodic.transitions());
  EXPECT_TRUE(same.initial() == ergodic.initial());
}

TEST(ConstrainChainTest, RowsAndStartsWithNothingLeftAreSpreadOverTheAllowed) {
  // Left-to-right starts in state 0 only and has no 2 -> 0; the mask allows
  // 2 -> 0 only and starts in 1 only: both are spread evenly over the allowed.
  const models::StateChain lr = LeftToRightChain(3, 1);
  Eigen::MatrixXd mask = Eigen::MatrixXd::Ones(3, 3);
  mask.row(2) << 1, 0, 0;
  const std::vector<Eigen::Index> starts = {1};
  const models::StateChain c = ConstrainChain(lr, mask, starts);
  EXPECT_EQ(c.transitions()(2, 0), 1.0);
  EXPECT_EQ(c.initial()(1), 1.0);
}

TEST(ConstrainChainTest, ZerosStayZeroThroughTraining) {
  std::mt19937_64 rng(4);
  const models::StateChain truth =
      ConstrainChain(ErgodicChain(3, 0.8), Eigen::MatrixXd(), std::vector<Eigen::Index>{0});
  const models::Hmm<models::GaussianDiagEmission> sampler(
      truth, models::GaussianDiagEmission((Eigen::MatrixXd(3, 1) << -3, 0, 3).finished(),
                                          Eigen::MatrixXd::Ones(3, 1)));
  std::vector<FrameMatrix> data;
  std::vector<ConstFramesView> views;
  for (uint64_t k = 0; k < 20; ++k) data.push_back(models::Sample(sampler, 200, 10 + k).frames);
  for (const auto& x : data) views.emplace_back(x.data(), x.rows(), x.cols());
  Eigen::MatrixXd mask = Eigen::MatrixXd::Ones(3, 3);
  mask(0, 2) = 0.0;
  mask(2, 1) = 0.0;
  const std::vector<Eigen::Index> starts = {0, 1};
  const models::StateChain start = ConstrainChain(ErgodicChain(3), mask, starts);
  const models::Hmm<models::GaussianDiagEmission> initial(
      start, models::GaussianDiagEmission((Eigen::MatrixXd(3, 1) << -2, 0.5, 2).finished(),
                                          Eigen::MatrixXd::Ones(3, 1)));
  BaumWelchOptions options;
  options.max_iterations = 15;
  const auto fit = BaumWelch(initial, std::span<const ConstFramesView>(views), options);
  EXPECT_EQ(fit.model.chain().transitions()(0, 2), 0.0);
  EXPECT_EQ(fit.model.chain().transitions()(2, 1), 0.0);
  EXPECT_EQ(fit.model.chain().initial()(2), 0.0);
  EXPECT_GT(fit.model.chain().transitions()(0, 1), 0.0);
  for (size_t k = 1; k < fit.log_likelihoods.size(); ++k) {
    EXPECT_GE(fit.log_likelihoods[k], fit.log_likelihoods[k - 1] - 1e-9);
  }
}

TEST(ConstrainChainTest, RejectsBadMasksAndStates) {
  const models::StateChain c = ErgodicChain(3);
  EXPECT_THAT(InvalidArgumentMessage([&] { ConstrainChain(c, Eigen::MatrixXd::Ones(2, 3)); }),
              ::testing::HasSubstr("transition mask is 2×3, expected 3×3 (the states)"));
  Eigen::MatrixXd half = Eigen::MatrixXd::Ones(3, 3);
  half(1, 1) = 0.5;
  EXPECT_THAT(InvalidArgumentMessage([&] { ConstrainChain(c, half); }),
              ::testing::HasSubstr("transition mask (1, 1) is 0.5, expected 0 or 1"));
  Eigen::MatrixXd none = Eigen::MatrixXd::Ones(3, 3);
  none.row(2).setZero();
  EXPECT_THAT(InvalidArgumentMessage([&] { ConstrainChain(c, none); }),
              ::testing::HasSubstr("leaves state 2 no successor, expected at least one"));
  const std::vector<Eigen::Index> bad = {3};
  EXPECT_THAT(InvalidArgumentMessage([&] { ConstrainChain(c, Eigen::MatrixXd(), bad); }),
              ::testing::HasSubstr("initial state 3, expected a state in [0, 3)"));
}

}  // namespace
}  // namespace apprentice::train
