// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/any_hmm.h"
#include "test_util.h"

#include <string>
#include <type_traits>
#include <variant>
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

std::vector<HmmParameters> EveryKind() {
  std::vector<HmmParameters> all = {GoodCategorical(), GoodGaussianWithExit()};
  for (HmmParameters& p : NewKinds()) all.push_back(std::move(p));
  return all;
}

TEST(AnyHmmTest, AlternativesFollowTheParameterKinds) {
  // Index k of AnyHmm and of EmissionParameters is the same kind.
  for (const HmmParameters& p : EveryKind()) {
    const AnyHmm hmm = MakeHmm(p);
    EXPECT_EQ(hmm.index(), p.emission.index());
    EXPECT_EQ(EmissionTypeName(hmm), EmissionTypeName(p.emission));
  }
  EXPECT_EQ(EveryKind().size(), std::variant_size_v<AnyHmm>);
}

TEST(AnyHmmTest, EngineModelsRoundTripBitIdentically) {
  for (const HmmParameters& p : EveryKind()) {
    SCOPED_TRACE(EmissionTypeName(p.emission));
    const AnyHmm hmm = MakeHmm(p);
    ExpectBitIdentical(ToParameters(hmm, p.state_names), p);
  }
}

TEST(AnyHmmTest, TypedModelsConvertImplicitly) {
  const HmmParameters p = GoodGaussianFull();
  const auto typed = std::get<Hmm<GaussianFullEmission>>(MakeHmm(p));
  EXPECT_EQ(typed.emission().covariances()[1](0, 1), -0.125);
  ExpectBitIdentical(ToParameters(typed, p.state_names), p);
  const auto mixture = std::get<Hmm<GaussianMixtureDiagEmission>>(MakeHmm(GoodGmmDiag()));
  EXPECT_EQ(mixture.emission().num_components(), 2);
  const auto product = std::get<Hmm<ProductCategoricalEmission>>(MakeHmm(GoodProductCategorical()));
  EXPECT_EQ(product.emission().num_symbols(1), 3);
  const auto classifier =
      std::get<Hmm<ClassifierPosteriorEmission>>(MakeHmm(GoodClassifierPosterior()));
  EXPECT_TRUE(classifier.emission().trainable());
  const auto scaled = std::get<Hmm<ScaledPosteriorEmission>>(MakeHmm(GoodScaledPosterior()));
  EXPECT_EQ(scaled.emission().state_classes(), (std::vector<int32_t>{2, 0}));
  EXPECT_EQ(scaled.emission().num_classes(), 3);
  EXPECT_EQ(scaled.emission().weight(), 0.75);
  EXPECT_EQ(scaled.emission().floor(), 0.0625);
  ExpectBitIdentical(ToParameters(scaled, {"grasp", "lift"}), GoodScaledPosterior());
}

TEST(AnyHmmTest, ToParametersValidates) {
  const AnyHmm hmm = MakeHmm(GoodCategorical());
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ToParameters(hmm, {"a", "a", "b"});
              }),
              HasSubstr("state name \"a\" is empty or repeated, expected unique names"));
  EXPECT_THAT(InvalidArgumentMessage([&] { ToParameters(hmm, {"a"}); }),
              HasSubstr("1 state names for 3 states"));
}

TEST(AnyHmmTest, MakeHmmRefusesWhatTheEmissionRefuses) {
  HmmParameters p = GoodGaussianFull();
  std::get<GaussianFullEmissionParameters>(p.emission).covariances[0](0, 1) = 5.0;
  EXPECT_THROW(MakeHmm(p), InvalidArgument);
}

TEST(AnyHmmTest, FrameWidthNamesWhatAFrameHolds) {
  const auto width = [](const HmmParameters& p) {
    const FrameWidth w = FrameWidthOf(MakeHmm(p));
    return std::to_string(w.count) + " " + w.unit;
  };
  EXPECT_EQ(width(GoodCategorical()), "4 symbols");
  EXPECT_EQ(width(GoodGaussianWithExit()), "2 dimensions");
  EXPECT_EQ(width(GoodGaussianFull()), "2 dimensions");
  EXPECT_EQ(width(GoodGmmDiag()), "2 dimensions");
  EXPECT_EQ(width(GoodGmmFull()), "2 dimensions");
  EXPECT_EQ(width(GoodProductCategorical()), "2 channels");
  EXPECT_EQ(width(GoodClassifierPosterior()), "2 classes");
  // Scaled posteriors: one column per class of the classifier (3), not per state (2).
  EXPECT_EQ(width(GoodScaledPosterior()), "3 classes");
}

TEST(AnyHmmTest, KindNamesAndIndices) {
  const std::vector<std::string> names = {
      "categorical", "gaussian-diag",       "gaussian-full",        "gmm-diag",
      "gmm-full",    "product-categorical", "classifier-posterior", "scaled-posterior"};
  ASSERT_EQ(names.size(), std::variant_size_v<AnyHmm>);
  for (size_t k = 0; k < names.size(); ++k) {
    EXPECT_EQ(EmissionKindName(k), names[k]);
    EXPECT_EQ(EmissionKindIndex(names[k]), k);
  }
  EXPECT_EQ(EmissionKindIndex("gmm"), std::nullopt);
  EXPECT_EQ(EmissionKindIndex(""), std::nullopt);
  EXPECT_EQ(EmissionKindIndexOf<GaussianMixtureFullEmission>(), 4u);
  EXPECT_EQ(EmissionKindIndexOf<CategoricalEmission>(), 0u);
  EXPECT_EQ(EmissionKindIndexOf<ScaledPosteriorEmission>(), 7u);
}

TEST(AnyHmmTest, WithEmissionTypeReachesTheTypeOfEveryIndex) {
  for (size_t k = 0; k < std::variant_size_v<AnyHmm>; ++k) {
    const size_t back = WithEmissionType(
        k, []<class E>(std::type_identity<E>) { return EmissionKindIndexOf<E>(); });
    EXPECT_EQ(back, k);
  }
  const bool mixture =
      WithEmissionType(*EmissionKindIndex("gmm-diag"), []<class E>(std::type_identity<E>) {
        return std::is_same_v<E, GaussianMixtureDiagEmission>;
      });
  EXPECT_TRUE(mixture);
}

}  // namespace
}  // namespace apprentice::models
