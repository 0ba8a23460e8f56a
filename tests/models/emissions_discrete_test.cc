// SPDX-License-Identifier: Apache-2.0
// Discrete emissions: the product of categorical channels (against one
// categorical emission over the product alphabet), the classifier-output
// emission of seed 001 section 3.2 (fixed and trainable confusion matrix), and the
// hybrid scaled-posterior emission (posterior / prior, and the invariance of
// state posteriors and Viterbi path under a per-frame constant). EM is
// monotone with each and recovers sampled models.

#include "apprentice/models/emissions_discrete.h"
#include "apprentice/train/baum_welch.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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

Eigen::MatrixXd Mat(std::initializer_list<std::initializer_list<double>> rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& row : rows) {
    Eigen::Index j = 0;
    for (double x : row) m(i, j++) = x;
    ++i;
  }
  return m;
}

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
      if (a == e) continue;  // also -inf = -inf
      if (!(std::abs(a - e) <= tolerance * std::max(1.0, std::abs(e)))) {
        return ::testing::AssertionFailure()
               << "(" << r << ", " << c << "): " << a << ", expected " << e;
      }
    }
  }
  return ::testing::AssertionSuccess();
}

int Draw(const Eigen::Ref<const Eigen::RowVectorXd>& p, std::mt19937_64& rng) {
  double r = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  for (Eigen::Index i = 0; i + 1 < p.size(); ++i) {
    if ((r -= p(i)) < 0.0) return static_cast<int>(i);
  }
  return static_cast<int>(p.size() - 1);
}

std::vector<int> SamplePath(const StateChain& chain, Eigen::Index frames, std::mt19937_64& rng) {
  std::vector<int> path = {Draw(chain.initial().transpose(), rng)};
  for (Eigen::Index t = 1; t < frames; ++t)
    path.push_back(Draw(chain.transitions().row(path.back()), rng));
  return path;
}

ConstSymbolsView View(const SymbolMatrix& m) {
  return ConstSymbolsView(m.data(), m.rows(), m.cols());
}

// ---------------------------------------------------------------------------
// ProductCategoricalEmission.

ProductCategoricalEmission TwoChannels() {
  return ProductCategoricalEmission(
      {Mat({{0.5, 0.25, 0.25}, {0.1, 0.2, 0.7}}), Mat({{0.9, 0.1}, {0.375, 0.625}})});
}

TEST(ProductCategoricalEmissionTest, EqualsOneCategoricalOverTheProductAlphabet) {
  // Independent channels: P(s0, s1 | i) = P0(s0 | i) P1(s1 | i), a categorical
  // emission over the 3 * 2 pairs (symbol s0 * 2 + s1).
  const ProductCategoricalEmission e = TwoChannels();
  EXPECT_EQ(e.num_states(), 2);
  EXPECT_EQ(e.num_channels(), 2);
  EXPECT_EQ(e.num_symbols(0), 3);
  Eigen::MatrixXd joint(2, 6);
  for (Eigen::Index i = 0; i < 2; ++i) {
    for (Eigen::Index a = 0; a < 3; ++a) {
      for (Eigen::Index b = 0; b < 2; ++b)
        joint(i, a * 2 + b) = e.probabilities()[0](i, a) * e.probabilities()[1](i, b);
    }
  }
  const CategoricalEmission product(joint);
  SymbolMatrix x(6, 2);
  x << 0, 0, 0, 1, 1, 0, 1, 1, 2, 0, 2, 1;
  LogLikelihoodMatrix l, expected;
  e.LogLikelihood(View(x), l);
  std::vector<int32_t> pairs;
  for (Eigen::Index t = 0; t < x.rows(); ++t) pairs.push_back(x(t, 0) * 2 + x(t, 1));
  product.LogLikelihood(pairs, expected);
  EXPECT_TRUE(Near(l, expected, 1e-15));
  // A missing channel contributes 1: the marginal of the other channel.
  SymbolMatrix missing(3, 2);
  missing << -1, 1, 2, -1, -1, -1;
  e.LogLikelihood(View(missing), l);
  EXPECT_DOUBLE_EQ(l(0, 1), std::log(0.625));
  EXPECT_DOUBLE_EQ(l(1, 0), std::log(0.25));
  EXPECT_EQ(l.row(2), Eigen::RowVector2d::Zero());
}

TEST(ProductCategoricalEmissionTest, RejectsInvalidParametersAndSymbols) {
  EXPECT_THAT(InvalidArgumentMessage([] { ProductCategoricalEmission({}); }),
              HasSubstr("has no channels"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                ProductCategoricalEmission({Mat({{1.0}, {1.0}}), Mat({{0.5, 0.5}})});
              }),
              HasSubstr("channel 1 of the product-categorical emission is 1×2, expected 2×M"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                ProductCategoricalEmission({Mat({{0.5, 0.25}})});
              }),
              HasSubstr("channel 0 probability row 0 sums to 0.75, expected 1"));
  const ProductCategoricalEmission e = TwoChannels();
  LogLikelihoodMatrix l;
  SymbolMatrix bad(2, 2);
  bad << 0, 0, 1, 2;
  EXPECT_THAT(InvalidArgumentMessage([&] { e.LogLikelihood(View(bad), l); }),
              HasSubstr("frame 1 channel 1 has symbol 2, expected a symbol in [0, 2)"));
  SymbolMatrix three = SymbolMatrix::Zero(1, 3);
  EXPECT_THAT(InvalidArgumentMessage([&] { e.LogLikelihood(View(three), l); }),
              HasSubstr("frames have 3 channels, expected 2"));
}

TEST(ProductCategoricalEmissionTest, MaximizeNormalisesCountsPerChannelWithPseudoCounts) {
  const ProductCategoricalEmission e = TwoChannels();
  SymbolMatrix x(3, 2);
  x << 0, 1, 2, -1, 2, 1;
  LogLikelihoodMatrix gamma(3, 2);
  gamma << 1.0, 0.0, 0.5, 0.5, 0.25, 0.0;
  ProductCategoricalEmission::Accumulator acc = e.MakeAccumulator();
  acc.Add(View(x), gamma);
  // State 0, channel 0: counts (1, 0, 0.75); channel 1: (0, 1.25).
  // State 1, channel 0: (0, 0, 0.5); channel 1: no data -> row kept.
  const ProductCategoricalEmission m = e.Maximize(acc, {.pseudo_count = 0.25});
  EXPECT_TRUE(Near(
      m.probabilities()[0],
      Mat({{1.25 / 2.5, 0.25 / 2.5, 1.0 / 2.5}, {0.25 / 1.25, 0.25 / 1.25, 0.75 / 1.25}}), 1e-15));
  EXPECT_TRUE(
      Near(m.probabilities()[1].row(0), Eigen::RowVector2d(0.25 / 1.75, 1.5 / 1.75), 1e-15));
  EXPECT_EQ(m.probabilities()[1].row(1), e.probabilities()[1].row(1));
  EXPECT_TRUE(Near(acc.state_weights(), Eigen::Vector2d(1.75, 0.5), 1e-15));
}

TEST(ProductCategoricalEmissionTest, EmNeverLowersTheLikelihoodAndRecoversTheModel) {
  const Hmm<ProductCategoricalEmission> truth(
      StateChain(Eigen::Vector2d(0.5, 0.5), Mat({{0.9, 0.1}, {0.15, 0.85}})),
      ProductCategoricalEmission(
          {Mat({{0.7, 0.2, 0.1}, {0.1, 0.3, 0.6}}), Mat({{0.8, 0.2}, {0.25, 0.75}})}));
  std::mt19937_64 rng(21);
  std::vector<SymbolMatrix> data;
  for (int s = 0; s < 30; ++s) {
    const std::vector<int> path = SamplePath(truth.chain(), 100, rng);
    SymbolMatrix x(100, 2);
    for (Eigen::Index t = 0; t < 100; ++t) {
      for (Eigen::Index c = 0; c < 2; ++c) {
        x(t, c) = Draw(truth.emission().probabilities()[static_cast<size_t>(c)].row(
                           path[static_cast<size_t>(t)]),
                       rng);
        if (std::uniform_real_distribution<double>(0.0, 1.0)(rng) < 0.1) x(t, c) = -1;
      }
    }
    data.push_back(std::move(x));
  }
  std::vector<ConstSymbolsView> views;
  for (const auto& x : data) views.push_back(View(x));
  const Hmm<ProductCategoricalEmission> start(
      StateChain(Eigen::Vector2d(0.5, 0.5), Mat({{0.6, 0.4}, {0.4, 0.6}})),
      ProductCategoricalEmission(
          {Mat({{0.4, 0.3, 0.3}, {0.3, 0.3, 0.4}}), Mat({{0.6, 0.4}, {0.4, 0.6}})}));
  const EmRun<ProductCategoricalEmission> run = RunEm(start, views, 60);
  ExpectMonotone(run.log_likelihoods);
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_TRUE(
        Near(run.model.emission().probabilities()[c], truth.emission().probabilities()[c], 0.06))
        << "channel " << c;
  }
  EXPECT_TRUE(Near(run.model.chain().transitions(), truth.chain().transitions(), 0.05));
}

// ---------------------------------------------------------------------------
// ClassifierPosteriorEmission.

// Rows: states (approach, grasp, remove); columns: the class the classifier
// outputs. A confusion matrix like seed 001 Table 3 (mostly diagonal).
Eigen::MatrixXd Confusion() {
  return Mat({{0.8, 0.15, 0.05}, {0.1, 0.75, 0.15}, {0.05, 0.15, 0.8}});
}

TEST(ClassifierPosteriorEmissionTest, LogLikelihoodIsTheConfusionEntry) {
  const ClassifierPosteriorEmission e(Confusion());
  EXPECT_FALSE(e.trainable());
  EXPECT_EQ(e.num_classes(), 3);
  const std::vector<int32_t> x = {0, 2, -1, 1};
  LogLikelihoodMatrix l;
  e.LogLikelihood(x, l);
  for (Eigen::Index i = 0; i < 3; ++i) {
    EXPECT_EQ(l(0, i), std::log(Confusion()(i, 0)));
    EXPECT_EQ(l(1, i), std::log(Confusion()(i, 2)));
    EXPECT_EQ(l(2, i), 0.0);
    EXPECT_EQ(l(3, i), std::log(Confusion()(i, 1)));
  }
  const std::vector<int32_t> bad = {0, 3};
  EXPECT_THAT(InvalidArgumentMessage([&] { e.LogLikelihood(bad, l); }),
              HasSubstr("frame 1 has class 3, expected a class in [0, 3) or -1 (missing)"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                ClassifierPosteriorEmission(Mat({{0.5, 0.6}}));
              }),
              HasSubstr("confusion row 0 sums to 1.1, expected 1"));
  EXPECT_THAT(InvalidArgumentMessage([] { ClassifierPosteriorEmission(Eigen::MatrixXd(0, 2)); }),
              HasSubstr("confusion matrix is 0×2"));
}

TEST(ClassifierPosteriorEmissionTest, FixedConfusionStaysAndTransitionsAreLearned) {
  // Seed 001 section 3.3: with the observation probabilities known, Baum-Welch
  // learns only the transitions. Left-to-right approach -> grasp -> remove.
  const Hmm<ClassifierPosteriorEmission> truth(
      StateChain(Eigen::Vector3d(1.0, 0.0, 0.0),
                 Mat({{0.9, 0.1, 0.0}, {0.0, 0.8, 0.2}, {0.0, 0.0, 1.0}})),
      ClassifierPosteriorEmission(Confusion()));
  std::mt19937_64 rng(8);
  std::vector<std::vector<int32_t>> data;
  for (int s = 0; s < 40; ++s) {
    std::vector<int32_t> x;
    for (int state : SamplePath(truth.chain(), 60, rng))
      x.push_back(Draw(Confusion().row(state), rng));
    data.push_back(std::move(x));
  }
  std::vector<std::span<const int32_t>> views(data.begin(), data.end());
  const Hmm<ClassifierPosteriorEmission> start(
      StateChain(Eigen::Vector3d(1.0, 0.0, 0.0),
                 Mat({{0.5, 0.5, 0.0}, {0.0, 0.5, 0.5}, {0.0, 0.0, 1.0}})),
      ClassifierPosteriorEmission(Confusion()));
  const EmRun<ClassifierPosteriorEmission> run = RunEm(start, views, 30);
  ExpectMonotone(run.log_likelihoods);
  EXPECT_EQ(run.model.emission().confusion(), Confusion());  // bit for bit
  EXPECT_TRUE(Near(run.model.chain().transitions(), truth.chain().transitions(), 0.03));
  EXPECT_EQ(run.model.chain().transitions()(0, 2), 0.0);  // structural zeros stay

  // Trainable: the same M-step as a categorical emission over the classes.
  const ClassifierPosteriorEmission trainable(Confusion(), true);
  const CategoricalEmission categorical(Confusion());
  ClassifierPosteriorEmission::Accumulator a = trainable.MakeAccumulator();
  CategoricalEmission::Accumulator b = categorical.MakeAccumulator();
  const Posteriors p = run.model.Posterior(views[0]);
  a.Add(views[0], p.gamma);
  b.Add(views[0], p.gamma);
  const ClassifierPosteriorEmission ta = trainable.Maximize(a, {.pseudo_count = 0.5});
  EXPECT_TRUE(ta.trainable());
  EXPECT_EQ(ta.confusion(), categorical.Maximize(b, {.pseudo_count = 0.5}).probabilities());
  EXPECT_NE(ta.confusion(), Confusion());
}

// ---------------------------------------------------------------------------
// ScaledPosteriorEmission.

TEST(ScaledPosteriorEmissionTest, PosteriorOverPriorWithPerFrameConstantInvariance) {
  // Four states (two share class 1), three classes with priors 0.5/0.25/0.25.
  const ScaledPosteriorEmission e({0, 1, 1, 2}, Eigen::Vector3d(0.5, 0.25, 0.25));
  FrameMatrix q(5, 3);
  q << 0.7, 0.2, 0.1,  //
      0.1, 0.8, 0.1,   //
      0.2, kNaN, 0.3,  //
      0.0, 0.5, 0.5,   //
      0.3, 0.3, 0.4;
  const ConstFramesView x(q.data(), q.rows(), q.cols());
  LogLikelihoodMatrix l;
  e.LogLikelihood(x, l);
  EXPECT_DOUBLE_EQ(l(0, 0), std::log(0.7 / 0.5));
  EXPECT_DOUBLE_EQ(l(1, 1), std::log(0.8 / 0.25));
  EXPECT_EQ(l(1, 1), l(1, 2));                      // states of one class
  EXPECT_EQ(l.row(2), Eigen::RowVector4d::Zero());  // NaN: missing frame
  EXPECT_EQ(l(3, 0), -std::numeric_limits<double>::infinity());
  EXPECT_DOUBLE_EQ(l(4, 3), std::log(0.4 / 0.25));

  // p(x_t | i) = q_t(c) p(x_t) / P(c): adding any per-frame log p(x_t) leaves
  // the state posteriors and the Viterbi path unchanged and shifts log p(x)
  // by Sigma_t log p(x_t).
  const StateChain chain(Eigen::Vector4d(0.4, 0.3, 0.2, 0.1), Mat({{0.7, 0.1, 0.1, 0.1},
                                                                   {0.1, 0.6, 0.2, 0.1},
                                                                   {0.2, 0.2, 0.5, 0.1},
                                                                   {0.1, 0.1, 0.1, 0.7}}));
  LogLikelihoodMatrix shifted = l;
  Eigen::VectorXd offsets(5);
  std::mt19937_64 rng(4);
  for (Eigen::Index t = 0; t < 5; ++t)
    offsets(t) = std::uniform_real_distribution<double>(-20, 20)(rng);
  shifted.colwise() += offsets;
  const Posteriors a = ForwardBackward(chain, l);
  const Posteriors b = ForwardBackward(chain, shifted);
  EXPECT_TRUE(Near(a.gamma, b.gamma, 1e-12));
  EXPECT_TRUE(Near(a.expected_transitions, b.expected_transitions, 1e-12));
  EXPECT_NEAR(b.log_likelihood - a.log_likelihood, offsets.sum(), 1e-9);
  EXPECT_EQ(Viterbi(chain, l).states, Viterbi(chain, shifted).states);

  // Nothing to train.
  ScaledPosteriorEmission::Accumulator acc = e.MakeAccumulator();
  acc.Add(x, a.gamma);
  EXPECT_NEAR(acc.state_weights().sum(), 5.0, 1e-12);
  const ScaledPosteriorEmission m = e.Maximize(acc, {});
  EXPECT_EQ(m.state_classes(), e.state_classes());
  EXPECT_EQ(m.priors(), e.priors());
}

TEST(ScaledPosteriorEmissionTest, WeightAndFloorFollowTheFormula) {
  // log p(x_t | i) = w (log max(q_t(class(i)), floor) - log prior(class(i))),
  // term by term in closed form: w = 0.5 and floor 0.125 against w = 1, no floor.
  const Eigen::Vector3d priors(0.5, 0.25, 0.25);
  const std::vector<int32_t> classes = {0, 1, 1, 2};
  const ScaledPosteriorEmission plain(classes, priors);
  const ScaledPosteriorEmission weighted(classes, priors, 0.5, 0.125);
  EXPECT_EQ(plain.weight(), 1.0);
  EXPECT_EQ(plain.floor(), 0.0);
  EXPECT_EQ(weighted.weight(), 0.5);
  EXPECT_EQ(weighted.floor(), 0.125);
  FrameMatrix q(3, 3);
  q << 0.7, 0.2, 0.1,  //
      0.0, 1.0, 0.0,   //
      0.125, 0.5, 0.375;
  const ConstFramesView x(q.data(), q.rows(), q.cols());
  LogLikelihoodMatrix a, b;
  plain.LogLikelihood(x, a);
  weighted.LogLikelihood(x, b);
  ASSERT_EQ(b.rows(), 3);
  ASSERT_EQ(b.cols(), 4);
  for (Eigen::Index t = 0; t < 3; ++t) {
    for (Eigen::Index i = 0; i < 4; ++i) {
      const int32_t c = classes[static_cast<size_t>(i)];
      const double qi = q(t, c);
      EXPECT_EQ(a(t, i), std::log(qi) - std::log(priors(c))) << t << "," << i;
      EXPECT_EQ(b(t, i), 0.5 * (std::log(std::max(qi, 0.125)) - std::log(priors(c))))
          << t << "," << i;
    }
  }
  // A posterior of 0 with a floor is finite: w (log floor - log prior).
  EXPECT_EQ(a(1, 0), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isfinite(b(1, 0)));
  EXPECT_DOUBLE_EQ(b(1, 0), 0.5 * std::log(0.125 / 0.5));
  EXPECT_DOUBLE_EQ(b(1, 3), 0.5 * std::log(0.125 / 0.25));
  // At or above the floor the weight only scales: b = w a.
  EXPECT_DOUBLE_EQ(b(0, 0), 0.5 * a(0, 0));
  EXPECT_DOUBLE_EQ(b(2, 1), 0.5 * std::log(0.5 / 0.25));
  // A weight above 1 sharpens the same way.
  const ScaledPosteriorEmission sharp(classes, priors, 2.0);
  LogLikelihoodMatrix c;
  sharp.LogLikelihood(x, c);
  EXPECT_DOUBLE_EQ(c(0, 0), 2.0 * std::log(0.7 / 0.5));
  // A missing frame stays likelihood 1 whatever the weight and floor.
  q(2, 1) = kNaN;
  weighted.LogLikelihood(x, b);
  EXPECT_EQ(b.row(2), Eigen::RowVector4d::Zero());
  // Maximize keeps them (the classifier is fixed).
  const ScaledPosteriorEmission m = weighted.Maximize(weighted.MakeAccumulator(), {});
  EXPECT_EQ(m.weight(), 0.5);
  EXPECT_EQ(m.floor(), 0.125);
}

TEST(ScaledPosteriorEmissionTest, RejectsInvalidWeightAndFloor) {
  const Eigen::Vector2d priors(0.5, 0.5);
  for (const double w : {0.0, -1.0, kNaN, std::numeric_limits<double>::infinity(), 1.5e9}) {
    EXPECT_THAT(InvalidArgumentMessage([&] {
                  ScaledPosteriorEmission({0, 1}, priors, w);
                }),
                HasSubstr("expected a number in (0, 1e9]"))
        << w;
  }
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ScaledPosteriorEmission({0, 1}, priors, 0.0);
              }),
              HasSubstr("scaled-posterior weight 0, expected a number in (0, 1e9]"));
  for (const double f : {1.0, -0.25, 1.5, kNaN}) {
    EXPECT_THAT(InvalidArgumentMessage([&] {
                  ScaledPosteriorEmission({0, 1}, priors, 1.0, f);
                }),
                HasSubstr("expected a number in [0, 1)"))
        << f;
  }
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ScaledPosteriorEmission({0, 1}, priors, 1.0, 1.0);
              }),
              HasSubstr("scaled-posterior floor 1, expected a number in [0, 1)"));
  // The edges that are allowed.
  EXPECT_EQ(ScaledPosteriorEmission({0, 1}, priors, 1e-300, 0.0).weight(), 1e-300);
  EXPECT_EQ(ScaledPosteriorEmission({0, 1}, priors, 1.0, std::nextafter(1.0, 0.0)).floor(),
            std::nextafter(1.0, 0.0));
}

TEST(ScaledPosteriorEmissionTest, RejectsInvalidParametersAndPosteriors) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                ScaledPosteriorEmission({0, 3}, Eigen::Vector3d(0.5, 0.25, 0.25));
              }),
              HasSubstr("state 1 has class 3, expected a class in [0, 3)"));
  EXPECT_THAT(
      InvalidArgumentMessage([] { ScaledPosteriorEmission({0}, Eigen::Vector2d(0.0, 1.0)); }),
      HasSubstr("prior of class 0 is 0, expected a value in (0, 1]"));
  EXPECT_THAT(
      InvalidArgumentMessage([] { ScaledPosteriorEmission({0}, Eigen::Vector2d(0.5, 0.25)); }),
      HasSubstr("class priors sum to 0.75, expected 1"));
  EXPECT_THAT(
      InvalidArgumentMessage([] { ScaledPosteriorEmission({}, Eigen::Vector2d(0.5, 0.5)); }),
      HasSubstr("has 0 states"));
  const ScaledPosteriorEmission e({0, 1}, Eigen::Vector2d(0.5, 0.5));
  FrameMatrix q(2, 2);
  q << 0.5, 0.5, 1.5, -0.5;
  LogLikelihoodMatrix l;
  EXPECT_THAT(InvalidArgumentMessage([&] { e.LogLikelihood(ConstFramesView(q.data(), 2, 2), l); }),
              HasSubstr("frame 1 has posterior 1.5 for class 0, expected a value in [0, 1]"));
  EXPECT_THAT(InvalidArgumentMessage([&] { e.LogLikelihood(ConstFramesView(q.data(), 1, 1), l); }),
              HasSubstr("frames have 1 class posteriors, expected 2"));
}

// ---------------------------------------------------------------------------
// Concatenate.

TEST(ConcatenateDiscreteTest, StacksStatesInOrder) {
  const ProductCategoricalEmission a = TwoChannels();
  const ProductCategoricalEmission b({Mat({{0.2, 0.2, 0.6}}), Mat({{0.5, 0.5}})});
  const std::vector<ProductCategoricalEmission> parts = {a, b};
  const ProductCategoricalEmission ab =
      Concatenate(std::span<const ProductCategoricalEmission>(parts));
  ASSERT_EQ(ab.num_states(), 3);
  SymbolMatrix x(3, 2);
  x << 0, 1, 2, -1, 1, 0;
  LogLikelihoodMatrix l, la, lb;
  ab.LogLikelihood(View(x), l);
  a.LogLikelihood(View(x), la);
  b.LogLikelihood(View(x), lb);
  EXPECT_EQ(l.leftCols(2), la);
  EXPECT_EQ(l.col(2), lb.col(0));
  const std::vector<ProductCategoricalEmission> bad = {a,
                                                       ProductCategoricalEmission({Mat({{1.0}})})};
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { Concatenate(std::span<const ProductCategoricalEmission>(bad)); }),
              HasSubstr("product-categorical emission 1 has 1 channels"));
  EXPECT_THAT(
      InvalidArgumentMessage([] { Concatenate(std::span<const ProductCategoricalEmission>()); }),
      HasSubstr("no emissions to concatenate"));

  const ClassifierPosteriorEmission c(Confusion());
  const ClassifierPosteriorEmission d(Mat({{0.2, 0.3, 0.5}}));
  const std::vector<ClassifierPosteriorEmission> cd = {c, d};
  const ClassifierPosteriorEmission joined =
      Concatenate(std::span<const ClassifierPosteriorEmission>(cd));
  ASSERT_EQ(joined.num_states(), 4);
  EXPECT_EQ(joined.confusion().topRows(3), Confusion());
  EXPECT_EQ(joined.confusion().row(3), d.confusion().row(0));
  EXPECT_FALSE(joined.trainable());
  const std::vector<ClassifierPosteriorEmission> mixed = {
      c, ClassifierPosteriorEmission(Confusion(), true)};
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { Concatenate(std::span<const ClassifierPosteriorEmission>(mixed)); }),
              HasSubstr("classifier-posterior emission 1 has 3 classes (trainable), expected 3 "
                        "classes (fixed)"));

  const ScaledPosteriorEmission s({0, 1}, Eigen::Vector2d(0.25, 0.75));
  const ScaledPosteriorEmission t({1}, Eigen::Vector2d(0.25, 0.75));
  const std::vector<ScaledPosteriorEmission> st = {s, t};
  EXPECT_EQ(Concatenate(std::span<const ScaledPosteriorEmission>(st)).state_classes(),
            (std::vector<int32_t>{0, 1, 1}));
  const std::vector<ScaledPosteriorEmission> other = {
      s, ScaledPosteriorEmission({0}, Eigen::Vector2d(0.5, 0.5))};
  EXPECT_THAT(
      InvalidArgumentMessage([&] { Concatenate(std::span<const ScaledPosteriorEmission>(other)); }),
      HasSubstr("scaled-posterior emission 1 has other class priors"));
  // Parts of one classifier must also share the weight and the floor.
  const ScaledPosteriorEmission heavy({1}, Eigen::Vector2d(0.25, 0.75), 0.5);
  const ScaledPosteriorEmission floored({1}, Eigen::Vector2d(0.25, 0.75), 1.0, 0.01);
  for (const auto& part : {heavy, floored}) {
    const std::vector<ScaledPosteriorEmission> pair = {s, part};
    EXPECT_THAT(InvalidArgumentMessage(
                    [&] { Concatenate(std::span<const ScaledPosteriorEmission>(pair)); }),
                HasSubstr("scaled-posterior emission 1 has other class priors, weight or floor "
                          "than emission 0, expected the same classifier"));
  }
  const ScaledPosteriorEmission u({0, 1}, Eigen::Vector2d(0.25, 0.75), 0.5, 0.01);
  const ScaledPosteriorEmission v({1}, Eigen::Vector2d(0.25, 0.75), 0.5, 0.01);
  const std::vector<ScaledPosteriorEmission> uv = {u, v};
  const ScaledPosteriorEmission joined_uv =
      Concatenate(std::span<const ScaledPosteriorEmission>(uv));
  EXPECT_EQ(joined_uv.state_classes(), (std::vector<int32_t>{0, 1, 1}));
  EXPECT_EQ(joined_uv.weight(), 0.5);
  EXPECT_EQ(joined_uv.floor(), 0.01);
}

}  // namespace
}  // namespace apprentice::models
