// SPDX-License-Identifier: Apache-2.0
// The imitation module (src/imitation/imitation.cc): modality parsing and
// resolution with their errors, pre-processing, the fit on a synthetic
// two-modality dataset, recognition from either modality, the marginal HMM
// against an HMM built on the subset's dimensions, the weight function and
// the cost J against a hand computation, and determinism across threads.

#include "apprentice/imitation/imitation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/core/quantile.h"
#include "synthetic.h"
#include "test_util.h"

namespace apprentice::imitation {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using ::testing::HasSubstr;

const std::vector<std::string> kGestures = {"circle", "line", "wave"};

// One fit shared by the tests (3 gestures x 4 demonstrations).
const FitResult& SharedFit() {
  static const FitResult fit = [] {
    const Dataset d = apprentice::testing::SyntheticDataset(kGestures, 2, 2);
    const auto specs = ParseModalities("hand='hand_*',joints=joint_*");
    return Fit(d, specs, {.frames = 50, .min_states = 1, .max_states = 6});
  }();
  return fit;
}

TEST(ParseModalities, NamesPatternsAndQuotes) {
  const auto s = ParseModalities(" hand='hand_*', joints=\"joint_*\",arm=joint_1|joint_2");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].name, "hand");
  EXPECT_EQ(s[0].pattern, "hand_*");
  EXPECT_EQ(s[1].pattern, "joint_*");
  EXPECT_EQ(s[2].pattern, "joint_1|joint_2");
  EXPECT_TRUE(ParseModalities("").empty());
}

TEST(ParseModalities, Errors) {
  EXPECT_THAT(InvalidArgumentMessage([] { ParseModalities("hand"); }), HasSubstr("NAME=GLOB"));
  EXPECT_THAT(InvalidArgumentMessage([] { ParseModalities("a=x*,a=y*"); }),
              HasSubstr("named twice"));
  EXPECT_THAT(InvalidArgumentMessage([] { ParseModalities("a="); }), HasSubstr("non-empty glob"));
  EXPECT_THAT(InvalidArgumentMessage([] { ParseModalities("a b=x"); }), HasSubstr("modality name"));
  EXPECT_THAT(InvalidArgumentMessage([] { ParseModalities("a=x|"); }), HasSubstr("non-empty glob"));
}

TEST(ResolveModalities, DefaultIsThePrimaryStream) {
  const auto streams = apprentice::testing::SyntheticStreams();
  const auto m = ResolveModalities(streams, {});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].name, "hand");
  EXPECT_EQ(m[0].stream, "hand");
  EXPECT_EQ(m[0].channels, (std::vector<std::string>{"hand_x", "hand_y", "hand_z"}));
}

TEST(ResolveModalities, GlobsOverAllStreams) {
  const auto streams = apprentice::testing::SyntheticStreams();
  const auto m = ResolveModalities(streams, ParseModalities("j=joint_?,h=hand_x|hand_y"));
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].stream, "joints");
  EXPECT_EQ(m[0].channels.size(), 3u);
  EXPECT_EQ(m[1].channels, (std::vector<std::string>{"hand_x", "hand_y"}));
}

TEST(ResolveModalities, Errors) {
  const auto streams = apprentice::testing::SyntheticStreams();
  EXPECT_THAT(
      InvalidArgumentMessage([&] { ResolveModalities(streams, ParseModalities("hand=foot_*")); }),
      HasSubstr("modality hand: 'foot_*' matches no channel"));
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { ResolveModalities(streams, ParseModalities("all=*_1|hand_*")); }),
              HasSubstr("matches channels of two streams"));
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { ResolveModalities(streams, ParseModalities("a=hand_*,b=hand_x")); }),
              HasSubstr("channel hand_x of stream hand is matched by modalities a and b"));
  // Each '|' alternative must match: a misspelt channel is not dropped silently.
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { ResolveModalities(streams, ParseModalities("h=hand_x|hand_w")); }),
              HasSubstr("modality h: 'hand_w' matches no channel"));
}

TEST(Prepare, NormalisesAndShifts) {
  const ImitationModel& model = SharedFit().model;
  const Demonstration d = apprentice::testing::SyntheticDemo("line", 0, 0, 99);
  const Observation x = Prepare(model, d);
  ASSERT_EQ(x.modalities.size(), 2u);
  for (const auto& m : x.modalities) {
    EXPECT_EQ(m.rows(), 50);
    EXPECT_EQ(m.row(0).norm(), 0.0);  // the first frames coincide
  }
  // The last frame is the last input frame minus the first.
  const FrameMatrix& hand = d.stream("hand").frames();
  EXPECT_NEAR(x.modalities[0](49, 0), hand(hand.rows() - 1, 0) - hand(0, 0), 1e-12);
}

TEST(Fit, OneModelPerGestureWithBicAndComponents) {
  const FitResult& fit = SharedFit();
  ASSERT_EQ(fit.model.gestures.size(), 3u);
  ASSERT_EQ(fit.gestures.size(), 3u);
  for (size_t g = 0; g < 3; ++g) {
    const GestureModel& gm = fit.model.gestures[g];
    EXPECT_EQ(gm.name, kGestures[g]);
    EXPECT_EQ(gm.demonstrations, 4);
    EXPECT_EQ(fit.gestures[g].rows.size(), 6u);
    EXPECT_EQ(static_cast<Eigen::Index>(fit.gestures[g].rows[fit.gestures[g].best].states),
              gm.hmm.num_states());
    // A planar path: at most 2 components in each modality.
    for (const auto& p : gm.pca) EXPECT_LE(p.num_components(), 2);
    EXPECT_EQ(gm.thresholds.size(), 3u);
  }
  // The line is one-dimensional: one component suffices for 80 %.
  EXPECT_EQ(fit.model.gestures[1].pca[0].num_components(), 1);
  EXPECT_GT(fit.model.modalities[0].sigma_max, fit.model.modalities[0].sigma_min);
  EXPECT_NO_THROW(Validate(fit.model));
}

TEST(Fit, MissingLabelKeyNamesTheDemonstration) {
  const Dataset d = apprentice::testing::SyntheticDataset({"line"}, 1, 2);
  EXPECT_THAT(
      InvalidArgumentMessage([&] { Fit(d, {}, {.label_key = "gesture", .max_states = 2}); }),
      HasSubstr("demonstration line_s0_t0 has no metadata 'gesture'"));
}

TEST(Fit, UnknownSigmaModality) {
  const Dataset d = apprentice::testing::SyntheticDataset({"line"}, 1, 2);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                Fit(d, {}, {.max_states = 2, .sigma_min = {{"foot", 1.0}}});
              }),
              HasSubstr("sigma of modality 'foot': no such modality"));
}

TEST(Fit, SameModelForAnyThreadCount) {
  const Dataset d = apprentice::testing::SyntheticDataset({"circle", "wave"}, 2, 1);
  const auto specs = ParseModalities("hand=hand_*,joints=joint_*");
  const FitResult a = Fit(d, specs, {.frames = 30, .max_states = 4, .threads = 1});
  const FitResult b = Fit(d, specs, {.frames = 30, .max_states = 4, .threads = 2});
  for (size_t g = 0; g < 2; ++g) {
    const auto& ea =
        std::get<models::GaussianDiagEmissionParameters>(a.model.gestures[g].hmm.emission);
    const auto& eb =
        std::get<models::GaussianDiagEmissionParameters>(b.model.gestures[g].hmm.emission);
    EXPECT_EQ(ea.means, eb.means);
    EXPECT_EQ(a.model.gestures[g].thresholds[2].log_likelihood,
              b.model.gestures[g].thresholds[2].log_likelihood);
  }
}

TEST(Fit, ThresholdsAreTheDocumentedLeaveOneOutQuantiles) {
  // docs/imitation.md section 5, recomputed from separate fits: gesture g's
  // model without demonstration i (the state count BIC chose), its per-frame
  // log-likelihood of i, and i's margin over the other full models.
  const Dataset d = apprentice::testing::SyntheticDataset({"circle", "wave"}, 2, 2);
  const auto specs = ParseModalities("hand=hand_*,joints=joint_*");
  const FitOptions o{.frames = 30, .max_states = 4, .reject_quantile = 0.25};
  const FitResult fit = Fit(d, specs, o);
  const size_t g = 1;  // wave: demonstrations 4 to 7
  const Subset s = 1;  // the hand path
  const Eigen::Index states = fit.model.gestures[g].hmm.num_states();
  std::vector<double> ll, margins;
  for (size_t i = 4; i < 8; ++i) {
    std::vector<size_t> rest;
    for (size_t k = 4; k < 8; ++k) {
      if (k != i) rest.push_back(k);
    }
    FitOptions one = o;
    one.min_states = one.max_states = states;
    const FitResult loo = Fit(d.Subset(rest), specs, one);
    const double mine = LogLikelihood(loo.model, 0, Prepare(loo.model, d[i]), s) / 30.0;
    const double other = LogLikelihood(fit.model, 0, Prepare(fit.model, d[i]), s) / 30.0;
    ll.push_back(mine);
    margins.push_back(mine - other);
  }
  std::sort(ll.begin(), ll.end());
  std::sort(margins.begin(), margins.end());
  const Threshold& t = fit.model.gestures[g].thresholds[s - 1];
  EXPECT_DOUBLE_EQ(t.log_likelihood, Quantile(ll, 0.25));
  EXPECT_DOUBLE_EQ(t.margin, std::max(0.0, std::min(Quantile(ll, 0.75) - Quantile(ll, 0.25),
                                                    Quantile(margins, 0.25))));
}

TEST(Recognize, FromEitherModalityOrBoth) {
  const ImitationModel& model = SharedFit().model;
  // New demonstrations by a subject not in training.
  for (size_t g = 0; g < kGestures.size(); ++g) {
    const Observation x =
        Prepare(model, apprentice::testing::SyntheticDemo(kGestures[g], 2, 0, 1000 + g));
    for (Subset s = 1; s <= 3; ++s) {
      const Recognition r = Recognize(model, x, s);
      EXPECT_EQ(r.best, g) << kGestures[g] << " from " << SubsetName(model, s);
      EXPECT_EQ(r.log_likelihoods.size(), 3u);
      EXPECT_NEAR(r.per_frame[g], r.log_likelihoods[g] / 50.0, 1e-12);
      EXPECT_GT(r.margin, 0);
      EXPECT_EQ(r.accepted, r.score >= 0);
    }
  }
  EXPECT_THAT(InvalidArgumentMessage([&] {
                const std::vector<std::string> names = {"foot"};
                SubsetOf(model, names);
              }),
              HasSubstr("modality 'foot' is not in the model, expected one of: hand, joints"));
}

TEST(Recognize, RejectsAGestureNoModelKnows) {
  // Trained on circle and line only: the wave is far from both.
  const Dataset d = apprentice::testing::SyntheticDataset({"circle", "line"}, 2, 2);
  const FitResult fit = Fit(d, ParseModalities("hand=hand_*"), {.frames = 50, .max_states = 5});
  const Recognition known =
      Recognize(fit.model, apprentice::testing::SyntheticDemo("circle", 2, 0, 77), 1);
  const Recognition unknown =
      Recognize(fit.model, apprentice::testing::SyntheticDemo("wave", 2, 0, 78), 1);
  EXPECT_GT(known.score, unknown.score);
  EXPECT_FALSE(unknown.accepted);
}

TEST(Recognize, RuleScores) {
  ImitationModel model = SharedFit().model;
  const Observation x = Prepare(model, apprentice::testing::SyntheticDemo("circle", 3, 1, 5));
  model.rule = RejectionRule::kLikelihood;
  const Recognition l = Recognize(model, x, 1);
  const Threshold& t = model.gestures[l.best].thresholds[0];
  EXPECT_DOUBLE_EQ(l.score, l.per_frame[l.best] - t.log_likelihood);
  model.rule = RejectionRule::kMargin;
  const Recognition m = Recognize(model, x, 1);
  EXPECT_DOUBLE_EQ(m.score, std::min(l.score, m.margin - t.margin));
  EXPECT_EQ(ParseRejectionRule("likelihood"), RejectionRule::kLikelihood);
  EXPECT_THAT(InvalidArgumentMessage([] { ParseRejectionRule("vote"); }),
              HasSubstr("expected margin or likelihood"));
}

TEST(MarginalHmm, EqualsAnHmmOnTheSubsetsDimensions) {
  const ImitationModel& model = SharedFit().model;
  const GestureModel& g = model.gestures[0];
  const auto& e = std::get<models::GaussianDiagEmissionParameters>(g.hmm.emission);
  const Eigen::Index k0 = g.pca[0].num_components(), k1 = g.pca[1].num_components();
  // The joints only: the columns after the hand's, with the same chain.
  const models::Hmm<models::GaussianDiagEmission> direct(
      models::StateChain(g.hmm.initial, g.hmm.transitions, g.hmm.exit),
      models::GaussianDiagEmission(e.means.rightCols(k1), e.variances.rightCols(k1)));
  const auto marginal = MarginalHmm(g, 2);
  const Observation x = Prepare(model, apprentice::testing::SyntheticDemo("circle", 1, 1, 3));
  const FrameMatrix joints = Scores(model, 0, x, 2);
  const ConstFramesView v(joints.data(), joints.rows(), joints.cols());
  EXPECT_DOUBLE_EQ(marginal.LogLikelihood(v), direct.LogLikelihood(v));
  EXPECT_EQ(marginal.Decode(v).states, direct.Decode(v).states);
  // And the full model with the hand's dimensions missing (NaN, which the
  // diagonal Gaussian marginalises) gives the same value.
  FrameMatrix all = Scores(model, 0, x, 3);
  all.leftCols(k0).setConstant(std::numeric_limits<double>::quiet_NaN());
  const ConstFramesView va(all.data(), all.rows(), all.cols());
  EXPECT_NEAR(MarginalHmm(g, 3).LogLikelihood(va), direct.LogLikelihood(v), 1e-9);
}

TEST(ResidualLogLikelihood, ProbabilisticPcaOfTheDiscardedDirections) {
  signal::Pca p;
  p.mean = Eigen::Vector2d(1, 0);
  p.components = Eigen::RowVector2d(1, 0);
  p.explained_variance = Eigen::VectorXd::Constant(1, 4.0);
  p.explained_variance_ratio = Eigen::VectorXd::Constant(1, 0.8);  // total 5: sigma^2 = 1
  FrameMatrix x(2, 2);
  x << 2, 2, 4, -1;  // residuals 2 and -1
  EXPECT_NEAR(ResidualLogLikelihood(p, x), -std::log(2 * std::numbers::pi) - 2.5, 1e-12);
  // Every component kept: nothing discarded.
  p.components = Eigen::Matrix2d::Identity();
  p.explained_variance = Eigen::Vector2d(4, 1);
  p.explained_variance_ratio = Eigen::Vector2d(0.8, 0.2);
  EXPECT_EQ(ResidualLogLikelihood(p, x), 0.0);
}

TEST(LogLikelihood, TheMarginalHmmPlusTheResiduals) {
  const ImitationModel& model = SharedFit().model;
  const Observation x = Prepare(model, apprentice::testing::SyntheticDemo("line", 1, 0, 21));
  const FrameMatrix s = Scores(model, 1, x, 1);
  const ConstFramesView v(s.data(), s.rows(), s.cols());
  EXPECT_NEAR(LogLikelihood(model, 1, x, 1),
              MarginalHmm(model.gestures[1], 1).LogLikelihood(v) +
                  ResidualLogLikelihood(model.gestures[1].pca[0], x.modalities[0]),
              1e-9);
  EXPECT_NEAR(Recognize(model, x, 1).log_likelihoods[1], LogLikelihood(model, 1, x, 1), 1e-12);
}

TEST(Weight, Fig7Shape) {
  EXPECT_EQ(Weight(0.5, 1, 3), 1.0);
  EXPECT_EQ(Weight(1, 1, 3), 1.0);
  EXPECT_EQ(Weight(3, 1, 3), 0.0);
  EXPECT_EQ(Weight(9, 1, 3), 0.0);
  EXPECT_NEAR(Weight(2, 1, 3), 0.5, 1e-15);
  double previous = 1.0;
  for (double s = 1; s <= 3; s += 0.01) {
    EXPECT_LE(Weight(s, 1, 3), previous);
    previous = Weight(s, 1, 3);
  }
}

TEST(ComputeCost, EquationsByHand) {
  const ImitationModel& model = SharedFit().model;
  const Observation x = Prepare(model, apprentice::testing::SyntheticDemo("wave", 3, 0, 11));
  const size_t g = 2;
  const Cost c = ComputeCost(model, x, g, 3);
  const auto hmm = MarginalHmm(model.gestures[g], 3);
  const FrameMatrix s = Scores(model, g, x, 3);
  const ConstFramesView v(s.data(), s.rows(), s.cols());
  const auto path = hmm.Decode(v).states;
  ASSERT_EQ(c.e.size(), static_cast<size_t>(s.cols()));
  double total = 0;
  for (Eigen::Index k = 0; k < s.cols(); ++k) {
    const Modality& mod = model.modalities[c.modality[static_cast<size_t>(k)]];
    double e = 0, sigma = 0, e2 = 0;
    for (Eigen::Index t = 0; t < s.rows(); ++t) {
      e += std::abs(s(t, k) - hmm.emission().means()(path[static_cast<size_t>(t)], k));
      sigma += std::sqrt(hmm.emission().variances()(path[static_cast<size_t>(t)], k));
      e2 += std::abs(s(t, k) - model.gestures[g].mean_scores(t, k));
    }
    e /= 50;
    sigma /= 50;
    e2 /= 50;
    EXPECT_NEAR(c.e[static_cast<size_t>(k)], e, 1e-12);
    EXPECT_NEAR(c.e_rescaled[static_cast<size_t>(k)], e2, 1e-12);
    const double w = Weight(sigma, mod.sigma_min, mod.sigma_max);
    EXPECT_NEAR(c.w[static_cast<size_t>(k)], w, 1e-12);
    const double j = 1 - Weight(e, mod.sigma_min, mod.sigma_max);
    EXPECT_NEAR(c.j[static_cast<size_t>(k)], j, 1e-12);
    total += w * j;
  }
  EXPECT_NEAR(c.j_tot, total / static_cast<double>(s.cols()), 1e-12);
  EXPECT_EQ(c.modality_j_tot.size(), 2u);
  // Its own model costs less than the others (Fig. 11's diagonal).
  for (size_t h = 0; h < 2; ++h) EXPECT_LT(c.j_tot, ComputeCost(model, x, h, 3).j_tot);
}

TEST(ComputeCost, FromOneModality) {
  const ImitationModel& model = SharedFit().model;
  const Observation x = Prepare(model, apprentice::testing::SyntheticDemo("line", 3, 0, 12));
  const Cost c = ComputeCost(model, x, 1, 1);
  EXPECT_EQ(c.modality_j_tot.size(), 1u);
  EXPECT_EQ(static_cast<Eigen::Index>(c.e.size()), model.gestures[1].pca[0].num_components());
  EXPECT_GE(c.j_tot, 0);
  EXPECT_LE(c.j_tot, 1);
}

TEST(Validate, RefusesBrokenModels) {
  ImitationModel m = SharedFit().model;
  m.gestures[0].thresholds.pop_back();
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(m); }), HasSubstr("expected 3 thresholds"));
  m = SharedFit().model;
  m.modalities[1].sigma_min = m.modalities[1].sigma_max;
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(m); }), HasSubstr("sigma_min < sigma_max"));
  m = SharedFit().model;
  m.gestures[1].mean_scores.resize(3, 1);
  EXPECT_THAT(InvalidArgumentMessage([&] { Validate(m); }), HasSubstr("mean_scores"));
}

TEST(FitOptions, Ranges) {
  EXPECT_THAT(InvalidArgumentMessage([] { Validate(FitOptions{.frames = 1}); }),
              HasSubstr("frames"));
  EXPECT_THAT(InvalidArgumentMessage([] { Validate(FitOptions{.pca_variance = 0}); }),
              HasSubstr("PCA variance"));
  EXPECT_THAT(
      InvalidArgumentMessage([] { Validate(FitOptions{.min_states = 3, .max_states = 2}); }),
      HasSubstr("states"));
  EXPECT_THAT(InvalidArgumentMessage([] { Validate(FitOptions{.reject_quantile = 1}); }),
              HasSubstr("rejection quantile"));
}

}  // namespace
}  // namespace apprentice::imitation
