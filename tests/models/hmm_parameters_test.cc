// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/hmm_parameters.h"
#include "test_util.h"

#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "models/hmm_parameters_fixtures.h"

namespace apprentice::models {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using namespace fixtures;

using ::testing::HasSubstr;

// ---------------------------------------------------------------------------
// Validate.

TEST(HmmValidateTest, AcceptsGoodModels) {
  // Validate returns normally, and the models keep their shapes.
  HmmParameters cat = GoodCategorical();
  Validate(cat);
  EXPECT_EQ(cat.num_states(), 3);

  HmmParameters gauss = GoodGaussianWithExit();
  Validate(gauss);
  EXPECT_EQ(gauss.num_states(), 3);

  // The same Gaussian model without exits: each transition row then has to
  // sum to 1 alone, so fold the exit mass into the self-transition.
  HmmParameters no_exit = GoodGaussianWithExit();
  no_exit.transitions.diagonal() += *no_exit.exit;
  no_exit.exit.reset();
  EXPECT_EQ(no_exit.transitions(2, 2), 1.0);  // 0.5 + 0.5
  Validate(no_exit);

  // A categorical model with exits.
  HmmParameters cat_exit = GoodCategorical();
  cat_exit.transitions(0, 0) = 0.25;  // row 0: 0.25 + 0.25 + 0.25 + exit 0.25
  cat_exit.exit = Vec({0.25, 0.0, 0.0});
  Validate(cat_exit);

  // Tolerance 1e-9: 1 - 1e-10 passes.
  HmmParameters nearly = GoodCategorical();
  nearly.initial(0) -= 1e-10;
  Validate(nearly);

  Validate(AwkwardGaussian());
}

TEST(HmmValidateTest, RejectsNoStates) {
  HmmParameters h;
  h.emission = CategoricalEmissionParameters{};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("HMM has no states, expected at least one"));
}

TEST(HmmValidateTest, RejectsBadInitialProbabilities) {
  HmmParameters h = GoodCategorical();
  h.initial = Vec({0.5, 0.25, 0.125});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("initial row 0 sums to 0.875, expected 1"));
  h.initial = Vec({1.25, -0.25, 0.0});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("initial(0, 0) is 1.25, expected a probability in [0, 1]"));
  h.initial = Vec({0.5, kNaN, 0.5});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }), HasSubstr("initial(0, 1) is nan"));
}

TEST(HmmValidateTest, RejectsBadTransitions) {
  HmmParameters h = GoodCategorical();
  h.transitions = Mat({{0.5, 0.5, 0.0}, {0.5, 0.5, 0.0}});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("transitions are 2×3, expected 3×3"));
  h = GoodCategorical();
  h.transitions(1, 1) = 0.5;  // row 1: 0.125 + 0.5 + 0.125
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("transitions row 1 sums to 0.75, expected 1"));
  h = GoodCategorical();
  h.transitions(2, 0) = -0.5;
  h.transitions(2, 2) = 1.5;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("transitions(2, 0) is -0.5, expected a probability in [0, 1]"));
  h = GoodCategorical();
  h.transitions(0, 1) = kInf;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }), HasSubstr("transitions(0, 1) is inf"));
}

TEST(HmmValidateTest, RejectsBadExitProbabilities) {
  HmmParameters h = GoodGaussianWithExit();
  h.exit = Vec({0.125, 0.25});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("exit has 2 entries, expected 3"));
  h = GoodGaussianWithExit();
  (*h.exit)(2) = 1.5;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("exit(0, 2) is 1.5, expected a probability in [0, 1]"));
  // Row 1 of [transitions | exit] with exit 0.125 instead of 0.25: 0.875.
  h = GoodGaussianWithExit();
  (*h.exit)(1) = 0.125;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("transitions row 1 sums to 0.875, expected 1"));
  // Dropping the exits leaves rows that sum to 1 - exit.
  h = GoodGaussianWithExit();
  h.exit.reset();
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("transitions row 0 sums to 0.875, expected 1"));
}

TEST(HmmValidateTest, RejectsBadCategoricalEmission) {
  HmmParameters h = GoodCategorical();
  h.emission = CategoricalEmissionParameters{Mat({{0.5, 0.5}, {0.5, 0.5}})};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("categorical emission is 2×2, expected 3×M with M ≥ 1"));
  h.emission = CategoricalEmissionParameters{Eigen::MatrixXd(3, 0)};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("categorical emission is 3×0"));
  h.emission = CategoricalEmissionParameters{Mat({{0.5, 0.5}, {0.5, 0.5}, {0.25, 0.25}})};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("emission probabilities row 2 sums to 0.5, expected 1"));
  h.emission = CategoricalEmissionParameters{Mat({{1.5, -0.5}, {0.5, 0.5}, {0.5, 0.5}})};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("emission probabilities(0, 0) is 1.5, expected a probability in [0, 1]"));
}

TEST(HmmValidateTest, RejectsBadGaussianEmission) {
  HmmParameters h = GoodGaussianWithExit();
  auto& g = std::get<GaussianDiagEmissionParameters>(h.emission);
  g.variances = Mat({{1.0}, {1.0}, {1.0}});
  EXPECT_THAT(
      InvalidArgumentMessage([&] { Validate(h); }),
      HasSubstr("gaussian-diag emission has means 3×2 and variances 3×1, expected 3×D each"));
  h = GoodGaussianWithExit();
  std::get<GaussianDiagEmissionParameters>(h.emission).means = Mat({{0.0, 0.0}, {0.0, 0.0}});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("gaussian-diag emission has means 2×2 and variances 3×2"));

  const struct {
    double value;
    const char* message;
  } bad_variances[] = {
      {0.0, "variance(0, 1) is 0, expected a positive finite variance"},
      {-1.0, "variance(0, 1) is -1, expected a positive finite variance"},
      {kInf, "variance(0, 1) is inf, expected a positive finite variance"},
      {kNaN, "variance(0, 1) is nan, expected a positive finite variance"},
  };
  for (const auto& bad : bad_variances) {
    h = GoodGaussianWithExit();
    std::get<GaussianDiagEmissionParameters>(h.emission).variances(0, 1) = bad.value;
    EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }), HasSubstr(bad.message));
  }
  for (double bad_mean : {kInf, -kInf, kNaN}) {
    h = GoodGaussianWithExit();
    std::get<GaussianDiagEmissionParameters>(h.emission).means(1, 0) = bad_mean;
    EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
                HasSubstr("mean(1, 0) is not finite"));
  }
}

TEST(HmmValidateTest, RejectsBadStateNames) {
  HmmParameters h = GoodCategorical();
  h.state_names = {"a", "b"};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("2 state names for 3 states"));
  h.state_names = {"a", "b", "a"};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("state name \"a\" is empty or repeated"));
  h.state_names = {"a", "", "c"};
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("state name \"\" is empty or repeated"));
}

// ---------------------------------------------------------------------------
// The emission kinds added in version 1 after the first release (backward
// compatible: the existing kinds and files read exactly as before).

TEST(HmmNewKindsTest, ValidateAcceptsAndNamesTheKinds) {
  const std::vector<std::string> names = {
      "gaussian-full",        "gmm-diag",        "gmm-full", "product-categorical",
      "classifier-posterior", "scaled-posterior"};
  ASSERT_EQ(NewKinds().size(), names.size());
  const std::vector<HmmParameters> kinds = NewKinds();
  for (size_t k = 0; k < kinds.size(); ++k) {
    Validate(kinds[k]);
    EXPECT_EQ(EmissionTypeName(kinds[k].emission), names[k]);
  }
  EXPECT_EQ(EmissionTypeName(GoodCategorical().emission), "categorical");
  EXPECT_EQ(EmissionTypeName(GoodGaussianWithExit().emission), "gaussian-diag");
}

TEST(HmmNewKindsTest, ValidateRejectsBadEmissions) {
  HmmParameters h = GoodGaussianFull();
  std::get<GaussianFullEmissionParameters>(h.emission).covariances[1] =
      Mat({{1.0, 2.0}, {2.0, 1.0}});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("covariance of state 1 is not positive definite"));
  h = GoodGaussianFull();
  std::get<GaussianFullEmissionParameters>(h.emission).means = Mat({{0.0, 0.0}});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("gaussian-full emission has 1 states, expected 2"));
  h = GoodGaussianFull();
  std::get<GaussianFullEmissionParameters>(h.emission).covariances[0](0, 1) = 0.25;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("covariance of state 0 is not symmetric"));

  h = GoodGmmDiag();
  std::get<GaussianMixtureDiagEmissionParameters>(h.emission).variances[1](0, 1) = 0.0;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("variance (1, 0, 1) is 0, expected a positive finite number"));
  h = GoodGmmDiag();
  std::get<GaussianMixtureDiagEmissionParameters>(h.emission).weights(1, 0) = 0.25;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("weights of state 1 sum to 0.75, expected 1"));

  h = GoodGmmFull();
  std::get<GaussianMixtureFullEmissionParameters>(h.emission).covariances[0][1] =
      Mat({{1.0, 0.0}, {0.0, -1.0}});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("covariance of state 0 component 1 is not positive definite"));

  h = GoodProductCategorical();
  std::get<ProductCategoricalEmissionParameters>(h.emission).probabilities[1](1, 2) = 0.25;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("channel 1 probability row 1 sums to 0.75, expected 1"));
  h = GoodProductCategorical();
  std::get<ProductCategoricalEmissionParameters>(h.emission).probabilities[0] = Mat({{1.0}});
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("product-categorical channel 0 emission has 1 states, expected 2"));

  h = GoodClassifierPosterior();
  std::get<ClassifierPosteriorEmissionParameters>(h.emission).confusion(0, 0) = 1.25;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(h); }),
              HasSubstr("confusion (0, 0) is 1.25, expected a value in [0, 1]"));

  const auto scaled = [](auto edit) {
    HmmParameters p = GoodScaledPosterior();
    edit(std::get<ScaledPosteriorEmissionParameters>(p.emission));
    return InvalidArgumentMessage([&] { Validate(p); });
  };
  using S = ScaledPosteriorEmissionParameters;
  EXPECT_THAT(scaled([](S& e) { e.state_classes[1] = 3; }),
              HasSubstr("state 1 has class 3, expected a class in [0, 3)"));
  EXPECT_THAT(scaled([](S& e) { e.state_classes[0] = -1; }),
              HasSubstr("state 0 has class -1, expected a class in [0, 3)"));
  EXPECT_THAT(scaled([](S& e) { e.priors(2) = 0.125; }),
              HasSubstr("class priors sum to 0.875, expected 1"));
  EXPECT_THAT(scaled([](S& e) {
                e.priors = Vec({0.75, 0.5, -0.25});
              }),
              HasSubstr("prior of class 2 is -0.25, expected a value in (0, 1]"));
  EXPECT_THAT(scaled([](S& e) { e.weight = 0.0; }),
              HasSubstr("scaled-posterior weight 0, expected a number in (0, 1e9]"));
  EXPECT_THAT(scaled([](S& e) { e.weight = -0.5; }),
              HasSubstr("scaled-posterior weight -0.5, expected a number in (0, 1e9]"));
  EXPECT_THAT(scaled([](S& e) { e.floor = 1.0; }),
              HasSubstr("scaled-posterior floor 1, expected a number in [0, 1)"));
  EXPECT_THAT(scaled([](S& e) { e.state_classes = {0}; }),
              HasSubstr("scaled-posterior emission has 1 states, expected 2"));
}

}  // namespace
}  // namespace apprentice::models
