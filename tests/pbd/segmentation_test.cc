// SPDX-License-Identifier: Apache-2.0
// Tests of seed 003 Algorithm 1 (segmentation.h): the maxima rule, Segment on
// hand-made timelines with hand-computed windows and scores, a brute-force
// re-implementation of lines 31-38 on random timelines, the Compare step's
// normalisation and interpolation computed by hand from Markov counts, the
// location rules, and the errors.

#include "apprentice/pbd/segmentation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::pbd {
namespace {

using Index = Eigen::Index;

std::vector<Index> Maxima(const std::vector<double>& v) {
  std::vector<Index> out;
  const Eigen::RowVectorXd row =
      Eigen::Map<const Eigen::RowVectorXd>(v.data(), static_cast<Index>(v.size()));
  FindCurveMaxima(row, out);
  return out;
}

// Reference for the maxima rule, formulated differently from the library:
// collapse runs of equal values to (value, first index), then take the
// strict local maxima of the collapsed sequence (an end compared with its one
// neighbour; a sequence of one run has none).
std::vector<Index> ReferenceMaxima(const Eigen::RowVectorXd& v) {
  std::vector<std::pair<double, Index>> runs;
  for (Index i = 0; i < v.size(); ++i) {
    if (runs.empty() || runs.back().first != v(i)) runs.emplace_back(v(i), i);
  }
  std::vector<Index> out;
  if (runs.size() < 2) return out;
  for (size_t r = 0; r < runs.size(); ++r) {
    const bool left = r == 0 || runs[r - 1].first < runs[r].first;
    const bool right = r + 1 == runs.size() || runs[r + 1].first < runs[r].first;
    if (left && right) out.push_back(runs[r].second);
  }
  return out;
}

TEST(FindCurveMaxima, FollowsTheDocumentedRule) {
  EXPECT_EQ(Maxima({1, 3, 2}), (std::vector<Index>{1}));
  EXPECT_EQ(Maxima({3, 1, 2}), (std::vector<Index>{0, 2}));        // ends above their neighbour
  EXPECT_EQ(Maxima({1, 2, 2, 2, 1}), (std::vector<Index>{1}));     // a plateau, once, first point
  EXPECT_EQ(Maxima({2, 2, 1, 3, 3}), (std::vector<Index>{0, 3}));  // plateaus at both ends
  EXPECT_EQ(Maxima({1, 2, 2, 3}), (std::vector<Index>{3}));        // a shoulder is no maximum
  EXPECT_EQ(Maxima({1, 2, 3}), (std::vector<Index>{2}));
  EXPECT_TRUE(Maxima({2, 2, 2}).empty());  // a constant has none
  EXPECT_TRUE(Maxima({5}).empty());
  EXPECT_TRUE(Maxima({}).empty());
}

TEST(FindCurveMaxima, MatchesTheCollapsedRunReference) {
  // Small integer values make plateaus frequent.
  std::mt19937_64 rng(21);
  std::uniform_int_distribution<int> value(0, 3), length(0, 12);
  std::vector<Index> found;
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::RowVectorXd v(length(rng));
    for (auto& x : v) x = value(rng);
    FindCurveMaxima(v, found);
    EXPECT_EQ(found, ReferenceMaxima(v)) << v;
  }
}

// Two operations on t = 0 ... 20 (x = (t - 10)/10): exact quadratics and lines,
// so every fit of order >= 2 reproduces them and GCV chooses 2.
Timelines TwoBumps(bool swapped = false) {
  Timelines t;
  for (int i = 0; i <= 20; ++i) t.times.push_back(i);
  t.initial.resize(2, 21);
  t.transition.resize(2, 21);
  for (int i = 0; i <= 20; ++i) {
    const double x = (i - 10) / 10.0;
    const double s = swapped ? -1 : 1;
    t.initial(0, i) = 0.5 - (x + s * 0.5) * (x + s * 0.5);  // peak at t = 5 (15 swapped)
    t.initial(1, i) = 0.5 - (x - s * 0.5) * (x - s * 0.5);  // peak at t = 15 (5 swapped)
    t.transition(0, i) = 0.5 - s * 0.3 * x;
    t.transition(1, i) = 0.5 + s * 0.3 * x;
  }
  return t;
}

TEST(Segment, AcceptsByTheWindowRuleWithHandComputedScores) {
  const Segmentation s = Segment(TwoBumps(), 21.5);
  EXPECT_EQ(s.order, 2);
  EXPECT_LT((s.initial_fit - TwoBumps().initial).cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_EQ(s.operations.size(), 2u);
  // op 0: maximum at t = 5; window t = 6 ... 9, x = -0.4 ... -0.1, mean x = -0.25:
  // own mean 0.5 + 0.3*0.25 = 0.575 > op 1's 0.425 and > 0.3.
  EXPECT_EQ(s.operations[0].operation, 0);
  EXPECT_EQ(s.operations[0].start_s, 5);
  EXPECT_EQ(s.operations[0].end_s, 15);
  EXPECT_NEAR(s.operations[0].score, 0.575, 1e-12);
  // op 1: maximum at t = 15; window t = 16 ... 19, mean x = 0.75: 0.725.
  EXPECT_EQ(s.operations[1].operation, 1);
  EXPECT_EQ(s.operations[1].start_s, 15);
  EXPECT_EQ(s.operations[1].end_s, 21.5);
  EXPECT_NEAR(s.operations[1].score, 0.725, 1e-12);
  EXPECT_EQ(s.operations[1].location, "");
}

TEST(Segment, WindowLengthAndThresholdDecide) {
  // Window 10 at t = 5: t = 6 ... 15, mean x = 0.05: own 0.485 < op 1's 0.515,
  // rejected. At t = 15 the window is clipped to t = 16 ... 20 (mean x = 0.8):
  // 0.74.
  const Segmentation wide = Segment(TwoBumps(), 20, {.window = 10});
  ASSERT_EQ(wide.operations.size(), 1u);
  EXPECT_EQ(wide.operations[0].operation, 1);
  EXPECT_NEAR(wide.operations[0].score, 0.74, 1e-12);
  // Window 1 at t = 5: t = 6 only, x = -0.4: 0.62.
  const Segmentation one = Segment(TwoBumps(), 20, {.window = 1});
  ASSERT_EQ(one.operations.size(), 2u);
  EXPECT_NEAR(one.operations[0].score, 0.62, 1e-12);
  // Threshold 0.6 rejects op 0's 0.575 and keeps op 1's 0.725; 0.8 both.
  const Segmentation high = Segment(TwoBumps(), 20, {.threshold = 0.6});
  ASSERT_EQ(high.operations.size(), 1u);
  EXPECT_EQ(high.operations[0].operation, 1);
  EXPECT_TRUE(Segment(TwoBumps(), 20, {.threshold = 0.8}).operations.empty());
}

TEST(Segment, SortsByTimeAndChainsTheEnds) {
  // Swapped: op 0 peaks at t = 15, op 1 at t = 5; line 38 sorts by time.
  const Segmentation s = Segment(TwoBumps(true), 30);
  ASSERT_EQ(s.operations.size(), 2u);
  EXPECT_EQ(s.operations[0].operation, 1);
  EXPECT_EQ(s.operations[0].start_s, 5);
  EXPECT_EQ(s.operations[0].end_s, 15);
  EXPECT_EQ(s.operations[1].operation, 0);
  EXPECT_EQ(s.operations[1].end_s, 30);
}

TEST(Segment, DropsAMaximumAtTheLastPoint) {
  // op 0's initial curve rises to the end: its only maximum has no window.
  // op 1's falls from the start: its maximum at t = 0 has the window 1 ... 4.
  Timelines t;
  for (int i = 0; i < 10; ++i) t.times.push_back(0.5 * i);
  t.initial.resize(2, 10);
  t.transition.resize(2, 10);
  for (int i = 0; i < 10; ++i) {
    t.initial(0, i) = 0.1 * i;
    t.initial(1, i) = 1 - 0.1 * i;
    t.transition(0, i) = 0.2;
    t.transition(1, i) = 0.8;
  }
  const Segmentation s = Segment(t, 4.5);
  EXPECT_EQ(s.order, 1);
  ASSERT_EQ(s.operations.size(), 1u);
  EXPECT_EQ(s.operations[0].operation, 1);
  EXPECT_EQ(s.operations[0].start_s, 0);
  EXPECT_EQ(s.operations[0].end_s, 4.5);
  EXPECT_NEAR(s.operations[0].score, 0.8, 1e-12);
}

TEST(Segment, ConstantTimelinesHaveNoOperation) {
  Timelines t;
  t.times = {0, 1, 2, 3, 4, 5, 6};
  t.initial = Eigen::MatrixXd::Constant(3, 7, 1.0 / 3);
  t.transition = Eigen::MatrixXd::Constant(3, 7, 1.0 / 3);
  const Segmentation s = Segment(t, 6);
  EXPECT_EQ(s.order, 0);
  EXPECT_TRUE(s.operations.empty());
  // A single point: order 0, no neighbour, no maximum.
  Timelines one;
  one.times = {2};
  one.initial = Eigen::MatrixXd::Constant(2, 1, 0.5);
  one.transition = Eigen::MatrixXd::Constant(2, 1, 0.5);
  EXPECT_TRUE(Segment(one, 2).operations.empty());
}

TEST(Segment, FixedOrderIsUsedAndCapped) {
  EXPECT_EQ(Segment(TwoBumps(), 20, {.order = 1}).order, 1);
  EXPECT_EQ(Segment(TwoBumps(), 20, {.order = 7}).order, 7);
  // (21 - 1)/2 = 10 caps both the fixed order and the GCV scan.
  EXPECT_EQ(Segment(TwoBumps(), 20, {.order = 15}).order, 10);
  EXPECT_EQ(MakeSegmentFit(TwoBumps().times).max_order(), 10);
  EXPECT_EQ(MakeSegmentFit(TwoBumps().times, {.max_order = 3}).max_order(), 3);
  EXPECT_EQ(MakeSegmentFit(TwoBumps().times, {.max_order = 3, .order = 6}).max_order(), 6);
}

// Random timelines: each operation's curves are a few Gaussian bumps plus
// noise, shares normalised over the operations as ComputeTimelines makes them.
Timelines RandomTimelines(std::mt19937_64& rng, Index ops, Index n) {
  std::uniform_real_distribution<double> u(0, 1);
  Timelines t;
  double time = 0;
  for (Index i = 0; i < n; ++i) t.times.push_back(time += 0.05 + 0.2 * u(rng));
  for (Eigen::MatrixXd* m : {&t.initial, &t.transition}) {
    m->resize(ops, n);
    for (Index op = 0; op < ops; ++op) {
      const double c1 = u(rng) * time, c2 = u(rng) * time, w = 0.05 * time + u(rng);
      for (Index i = 0; i < n; ++i) {
        const double x = t.times[static_cast<size_t>(i)];
        (*m)(op, i) = 0.05 + std::exp(-(x - c1) * (x - c1) / (w * w)) +
                      0.7 * std::exp(-(x - c2) * (x - c2) / (w * w)) + 0.1 * u(rng);
      }
    }
    for (Index i = 0; i < n; ++i) m->col(i) /= m->col(i).sum();
  }
  return t;
}

TEST(Segment, MatchesABruteForceReadingOfLines27To38) {
  std::mt19937_64 rng(33);
  for (int trial = 0; trial < 30; ++trial) {
    const Index ops = 2 + trial % 4, n = 20 + 13 * trial;
    const Timelines t = RandomTimelines(rng, ops, n);
    const SegmentOptions options{.window = 1 + trial % 5, .threshold = 0.2 + 0.01 * trial};
    const double end = t.times.back() + 1;
    const Segmentation s = Segment(t, end, options);
    // Line 27: GCV over the stacked curves, order <= (n - 1)/2.
    Eigen::MatrixXd curves(2 * ops, n);
    curves << t.initial, t.transition;
    const PolynomialFit fit(t.times, std::min<int>(40, static_cast<int>((n - 1) / 2)));
    const PolynomialFitResult r = fit.Fit(curves);
    ASSERT_EQ(s.order, r.order);
    EXPECT_EQ(s.initial_fit, r.fitted.topRows(ops));
    EXPECT_EQ(s.transition_fit, r.fitted.bottomRows(ops));
    // Lines 31-37 written out directly, then line 38.
    std::vector<SegmentedOperation> expected;
    for (Index op = 0; op < ops; ++op) {
      for (Index i : ReferenceMaxima(s.initial_fit.row(op))) {
        std::vector<double> mean(static_cast<size_t>(ops), 0);
        int count = 0;
        for (Index k = i + 1; k <= i + options.window && k < n; ++k, ++count) {
          for (Index o = 0; o < ops; ++o) mean[static_cast<size_t>(o)] += s.transition_fit(o, k);
        }
        if (count == 0) continue;
        for (double& m : mean) m /= count;
        const double own = mean[static_cast<size_t>(op)];
        if (own >= *std::max_element(mean.begin(), mean.end()) && own > options.threshold) {
          expected.push_back({.operation = static_cast<int32_t>(op),
                              .start_s = t.times[static_cast<size_t>(i)],
                              .score = own});
        }
      }
    }
    std::stable_sort(expected.begin(), expected.end(),
                     [](const auto& a, const auto& b) { return a.start_s < b.start_s; });
    ASSERT_EQ(s.operations.size(), expected.size()) << "trial " << trial;
    for (size_t k = 0; k < expected.size(); ++k) {
      EXPECT_EQ(s.operations[k].operation, expected[k].operation);
      EXPECT_EQ(s.operations[k].start_s, expected[k].start_s);
      EXPECT_NEAR(s.operations[k].score, expected[k].score, 1e-12);
      EXPECT_EQ(s.operations[k].end_s, k + 1 < expected.size() ? expected[k + 1].start_s : end);
    }
  }
}

TEST(Segment, PreparedFitGivesTheSameBytes) {
  std::mt19937_64 rng(41);
  const Timelines t = RandomTimelines(rng, 5, 400);
  const Segmentation a = Segment(t, 100);
  const PolynomialFit fit = MakeSegmentFit(t.times);
  const Segmentation b = Segment(t, fit, 100);
  const Segmentation c = Segment(t, 100);
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.initial_fit, b.initial_fit);
  EXPECT_EQ(a.transition_fit, c.transition_fit);
  ASSERT_EQ(a.operations.size(), b.operations.size());
  for (size_t k = 0; k < a.operations.size(); ++k) {
    EXPECT_EQ(a.operations[k].start_s, b.operations[k].start_s);
    EXPECT_EQ(a.operations[k].score, b.operations[k].score);
  }
  const std::vector<double> other(t.times.begin(), t.times.end() - 1);
  APPRENTICE_EXPECT_THROW_WITH(Segment(t, MakeSegmentFit(other), 100), InvalidArgument,
                               "expected a polynomial fit of the timelines' axis (400 times");
}

TEST(Segment, RejectsBadInput) {
  const Timelines good = TwoBumps();
  APPRENTICE_EXPECT_THROW_WITH(Segment(good, 20, {.window = 0}), InvalidArgument,
                               "segment window: expected an integer >= 1, found 0");
  APPRENTICE_EXPECT_THROW_WITH(Segment(good, 20, {.threshold = std::nan("")}), InvalidArgument,
                               "segment threshold: expected a finite number");
  APPRENTICE_EXPECT_THROW_WITH(Segment(good, 20, {.max_order = -1}), InvalidArgument,
                               "segment max_order: expected an integer >= 0, found -1");
  APPRENTICE_EXPECT_THROW_WITH(Segment(good, 20, {.order = -2}), InvalidArgument,
                               "segment order: expected an integer >= 0");
  APPRENTICE_EXPECT_THROW_WITH(
      Segment(good, 19.5), InvalidArgument,
      "segment end: expected a finite time >= the last time 20, found 19.5");
  Timelines t = good;
  t.transition.conservativeResize(3, Eigen::NoChange);
  APPRENTICE_EXPECT_THROW_WITH(Segment(t, 20), InvalidArgument,
                               "expected the same number (>= 1) of initial and transition curves");
  t = good;
  t.times.pop_back();
  APPRENTICE_EXPECT_THROW_WITH(Segment(t, 20), InvalidArgument,
                               "timelines: expected 20 columns (one per time), found 21");
  t = good;
  t.initial(1, 3) = std::nan("");
  APPRENTICE_EXPECT_THROW_WITH(Segment(t, 20), InvalidArgument, "expected finite probabilities");
  t = good;
  t.times[4] = t.times[3];
  APPRENTICE_EXPECT_THROW_WITH(Segment(t, 20), InvalidArgument,
                               "expected strictly increasing times");
  t = Timelines();
  APPRENTICE_EXPECT_THROW_WITH(Segment(t, 20), InvalidArgument, "expected at least one time");
}

// ---------------------------------------------------------------------------
// Compare (ComputeTimelines)

using Sym = std::vector<int32_t>;

SymbolSequence Seq(Sym symbols, std::vector<double> times) {
  SymbolSequence s;
  s.symbols = std::move(symbols);
  s.times = std::move(times);
  return s;
}

PrimitiveRecording Rec(std::map<std::string, SymbolSequence> variables) {
  PrimitiveRecording r;
  r.id = "r1";
  r.variables = std::move(variables);
  return r;
}

// G trained on hand_gesture [1, 2], P on [2, 1]; demo_short [0] for both;
// order 1, alpha = 0.1, V = 3 for both variables.
ObjectModel TwoOperationModel() {
  const std::vector<std::vector<PrimitiveRecording>> demos = {
      {Rec({{"hand_gesture", Seq({1, 2}, {0, 1})}, {"demo_short", Seq({0}, {0})}})},
      {Rec({{"hand_gesture", Seq({2, 1}, {0, 1})}, {"demo_short", Seq({0}, {0})}})}};
  return ObjectModel::Train("bottle", {"G", "P"}, demos,
                            {.variables = {"hand_gesture", "demo_short"}, .initial_order = 1});
}

// Hand-computed shares of hand_gesture [1, 2] (order 1, Lidstone alpha = 0.1):
// at 0, P(1 | B) = 1.1/1.3 under G and 0.1/1.3 under P: shares 11/12, 1/12
// (start and transition alike at order 1). At 1, start P(2 | B): 1/12, 11/12;
// transition P(2 | 1) = 1.1/1.3 under G and (0 + 0.1)/(0 + 0.3) under P:
// shares 33/46, 13/46. demo_short's shares are 1/2 (equal models).
constexpr double kG0 = 11.0 / 12, kStartG1 = 1.0 / 12, kTransG1 = 33.0 / 46;

TEST(ComputeTimelines, NormalisesInterpolatesAndWeighsByHand) {
  const ObjectModel model = TwoOperationModel();
  const PrimitiveRecording r =
      Rec({{"hand_gesture", Seq({1, 2}, {0, 1})}, {"demo_short", Seq({0}, {0.5})}});
  const Timelines t = ComputeTimelines(model, r);
  ASSERT_EQ(t.times, (std::vector<double>{0, 0.5, 1}));
  // Equal weights 1/2: value = (hand_gesture + demo_short)/2, hand_gesture
  // interpolated linearly at 0.5, demo_short constant.
  EXPECT_NEAR(t.initial(0, 0), (kG0 + 0.5) / 2, 1e-15);
  EXPECT_NEAR(t.initial(0, 1), ((kG0 + kStartG1) / 2 + 0.5) / 2, 1e-15);
  EXPECT_NEAR(t.initial(0, 2), (kStartG1 + 0.5) / 2, 1e-15);
  EXPECT_NEAR(t.transition(0, 0), (kG0 + 0.5) / 2, 1e-15);
  EXPECT_NEAR(t.transition(0, 1), ((kG0 + kTransG1) / 2 + 0.5) / 2, 1e-15);
  EXPECT_NEAR(t.transition(0, 2), (kTransG1 + 0.5) / 2, 1e-15);
  // Shares over the operations sum to 1 at every time.
  for (Index i = 0; i < 3; ++i) {
    EXPECT_NEAR(t.initial.col(i).sum(), 1, 1e-15);
    EXPECT_NEAR(t.transition.col(i).sum(), 1, 1e-15);
  }
}

TEST(ComputeTimelines, WeightsAndEmptyVariables) {
  const ObjectModel model = TwoOperationModel();
  const PrimitiveRecording r =
      Rec({{"hand_gesture", Seq({1, 2}, {0, 1})}, {"demo_short", Seq({0}, {0.5})}});
  // Weight 0 on demo_short: its time stays on the axis, its shares do not count.
  const ObjectModel hg_only =
      model.WithSettings({{.variable = "hand_gesture", .order = 1, .weight = 2},
                          {.variable = "demo_short", .order = 1, .weight = 0}});
  const Timelines w = ComputeTimelines(hg_only, r);
  ASSERT_EQ(w.times, (std::vector<double>{0, 0.5, 1}));
  EXPECT_NEAR(w.initial(0, 0), kG0, 1e-15);
  EXPECT_NEAR(w.initial(0, 1), (kG0 + kStartG1) / 2, 1e-15);
  EXPECT_NEAR(w.transition(1, 2), 1 - kTransG1, 1e-15);
  // demo_short without symbols: skipped, hand_gesture's weight renormalised.
  const Timelines e = ComputeTimelines(
      model, Rec({{"hand_gesture", Seq({1, 2}, {0, 1})}, {"demo_short", Seq({}, {})}}));
  ASSERT_EQ(e.times, (std::vector<double>{0, 1}));
  EXPECT_NEAR(e.initial(0, 0), kG0, 1e-15);
  EXPECT_NEAR(e.transition(0, 1), kTransG1, 1e-15);
}

TEST(ComputeTimelines, AveragesSymbolsSharingATime) {
  const ObjectModel model = TwoOperationModel();
  const Timelines t = ComputeTimelines(
      model, Rec({{"hand_gesture", Seq({1, 2}, {0, 0})}, {"demo_short", Seq({0}, {0})}}));
  ASSERT_EQ(t.times, (std::vector<double>{0}));
  EXPECT_NEAR(t.initial(0, 0), ((kG0 + kStartG1) / 2 + 0.5) / 2, 1e-15);
  EXPECT_NEAR(t.transition(0, 0), ((kG0 + kTransG1) / 2 + 0.5) / 2, 1e-15);
}

TEST(ComputeTimelines, RejectsBadRecordings) {
  const ObjectModel model = TwoOperationModel();
  APPRENTICE_EXPECT_THROW_WITH(
      ComputeTimelines(model, Rec({{"hand_gesture", Seq({}, {})}, {"demo_short", Seq({}, {})}})),
      InvalidArgument,
      "recording \"r1\": expected symbols in at least one modelled variable with a non-zero "
      "weight (hand_gesture, demo_short), found none");
  const ObjectModel hg_only =
      model.WithSettings({{.variable = "hand_gesture", .order = 1, .weight = 1},
                          {.variable = "demo_short", .order = 1, .weight = 0}});
  APPRENTICE_EXPECT_THROW_WITH(ComputeTimelines(hg_only, Rec({{"hand_gesture", Seq({}, {})},
                                                              {"demo_short", Seq({0}, {0})}})),
                               InvalidArgument, "non-zero weight");
  APPRENTICE_EXPECT_THROW_WITH(ComputeTimelines(model, Rec({{"hand_gesture", Seq({1}, {0})}})),
                               InvalidArgument, "demo_short");
  APPRENTICE_EXPECT_THROW_WITH(
      ComputeTimelines(model,
                       Rec({{"hand_gesture", Seq({1, 3}, {0, 1})}, {"demo_short", Seq({0}, {0})}})),
      InvalidArgument,
      "variable hand_gesture: expected symbol ids in [0, 3) (the model's vocabulary), found 3 at "
      "index 1");
  APPRENTICE_EXPECT_THROW_WITH(
      ComputeTimelines(model,
                       Rec({{"hand_gesture", Seq({1, 2}, {1, 0})}, {"demo_short", Seq({0}, {0})}})),
      InvalidArgument,
      "variable hand_gesture: expected finite non-decreasing times, found 0 at index 1");
  APPRENTICE_EXPECT_THROW_WITH(ComputeTimelines(model, Rec({{"hand_gesture", Seq({1, 2}, {0})},
                                                            {"demo_short", Seq({0}, {0})}})),
                               InvalidArgument, "expected as many times as symbols (2), found 1");
}

// ---------------------------------------------------------------------------
// Locations

ObjectSpec TwoOperationObject() {
  ObjectSpec o;
  o.name = "bottle";
  o.length_m = 0.2;
  o.operations = {{.code = "G", .name = "grasp", .calibration = Eigen::Vector3d(0, 0, -0.5)},
                  {.code = "P", .name = "place", .calibration = Eigen::Vector3d(1, 0, 0)}};
  o.processes = {{"G", "P"}};
  return o;
}

Workbench TwoAreas() {
  Workbench w;
  w.areas = {{.name = "L1", .centre = Eigen::Vector2d(0.2, 0.3), .radius_m = 0.12},
             {.name = "L2", .centre = Eigen::Vector2d(0.8, 0.3), .radius_m = 0.12}};
  return w;
}

// Hand steps at t = 0 ... 9 s: still in L1 until 1 s, across at 0.3 m/s, still
// in L2 from 3 s.
PrimitiveRecording HandRecording() {
  PrimitiveRecording r;
  r.id = "h";
  const double x[] = {0.2, 0.2, 0.5, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8};
  for (int i = 0; i < 10; ++i) {
    r.hand_times.push_back(i);
    r.hand_positions.emplace_back(x[i], 0.3, 0.1);
  }
  r.end_s = 10;
  return r;
}

Segmentation Manual(std::vector<std::tuple<int32_t, double, double>> ops) {
  Segmentation s;
  for (const auto& [op, start, end] : ops) {
    s.operations.push_back({.operation = op, .start_s = start, .end_s = end});
  }
  return s;
}

TEST(AssignLocations, StartRuleAndDwellRuleDiffer) {
  const ObjectModel model = TwoOperationModel();
  const ObjectSpec object = TwoOperationObject();
  // G over [1, 8): at its start the hand is in L1 (kStart); it then stays
  // slow in L2 for 4 steps (4 ... 7) against 1 slow step in L1 (kDwell).
  // P over [8, 10): its calibration (1, 0, 0)*0.2 m puts the actuation point
  // at x = 1.0, outside both areas.
  Segmentation start = Manual({{0, 1, 8}, {1, 8, 10}});
  AssignLocations(start, HandRecording(), model, object, TwoAreas(),
                  SegmentOptions::LocationRule::kStart);
  EXPECT_EQ(start.operations[0].location, "L1");
  EXPECT_EQ(start.operations[1].location, "");
  Segmentation dwell = Manual({{0, 1, 8}, {1, 8, 10}});
  AssignLocations(dwell, HandRecording(), model, object, TwoAreas());
  EXPECT_EQ(dwell.operations[0].location, "L2");
  EXPECT_EQ(dwell.operations[1].location, "");
}

TEST(AssignLocations, DwellFallsBackToEveryStepThenToTheStart) {
  const ObjectModel model = TwoOperationModel();
  const ObjectSpec object = TwoOperationObject();
  // The hand moves at 0.1 m/s all the time (never slow): x = 0.1*t. Steps in
  // L1 (|x - 0.2| <= 0.12): t = 1, 2, 3; in L2: t = 7, 8, 9.
  PrimitiveRecording r;
  for (int i = 0; i < 10; ++i) {
    r.hand_times.push_back(i);
    r.hand_positions.emplace_back(0.1 * i, 0.3, 0);
  }
  // [0, 10): 3 steps each; the tie goes to L1, reached first. [5, 10): L2.
  // [2.2, 2.5) holds no step: the start rule reads step 2 (x = 0.2, L1).
  Segmentation s = Manual({{0, 0, 10}, {0, 5, 10}, {0, 2.2, 2.5}});
  AssignLocations(s, r, model, object, TwoAreas());
  EXPECT_EQ(s.operations[0].location, "L1");
  EXPECT_EQ(s.operations[1].location, "L2");
  EXPECT_EQ(s.operations[2].location, "L1");
  // No hand steps: no location, under either rule.
  PrimitiveRecording none;
  Segmentation n = Manual({{0, 0, 10}});
  n.operations[0].location = "stale";
  AssignLocations(n, none, model, object, TwoAreas());
  EXPECT_EQ(n.operations[0].location, "");
}

TEST(AssignLocations, ActuationPointAndErrors) {
  const ObjectSpec object = TwoOperationObject();
  const PrimitiveRecording r = HandRecording();
  // Step at or before 2.5 s is step 2 (x = 0.5); G adds (0, 0, -0.5)*0.2.
  const auto p = ActuationPointAt(r, 2.5, object.operations[0], object.length_m);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR((*p - Eigen::Vector3d(0.5, 0.3, 0.0)).norm(), 0, 1e-15);
  // Before the first step: the first step.
  EXPECT_NEAR(ActuationPointAt(r, -3, object.operations[1], 0.2)->x(), 0.4, 1e-15);
  EXPECT_FALSE(ActuationPointAt(PrimitiveRecording(), 1, object.operations[0], 0.2).has_value());
  PrimitiveRecording bad = r;
  bad.hand_times.pop_back();
  APPRENTICE_EXPECT_THROW_WITH(ActuationPointAt(bad, 1, object.operations[0], 0.2), InvalidArgument,
                               "expected as many hand times as hand positions (10), found 9");
  const ObjectModel model = TwoOperationModel();
  Segmentation s = Manual({{2, 0, 1}});
  APPRENTICE_EXPECT_THROW_WITH(AssignLocations(s, r, model, object, TwoAreas()), InvalidArgument,
                               "expected an index in [0, 2) (the model's operations), found 2");
  ObjectSpec other = object;
  other.operations[1].code = "PT";
  Segmentation s2 = Manual({{1, 0, 1}});
  EXPECT_THROW(AssignLocations(s2, r, model, other, TwoAreas()), InvalidArgument);
}

// ---------------------------------------------------------------------------
// SegmentProcess

// A random walk of `length` changes over the symbols [lo, hi].
Sym Walk(std::mt19937_64& rng, int lo, int hi, int length) {
  std::uniform_int_distribution<int> u(lo, hi);
  Sym out;
  while (static_cast<int>(out.size()) < length) {
    const int s = u(rng);
    if (out.empty() || s != out.back()) out.push_back(s);
  }
  return out;
}

// An operation demonstration over finger_bending (V = 21): an approach of
// 5-6 symbols from its own set, then 6 symbols from another set of its own
// (G: approach 1-3, body 4-9; P: approach 10-12, body 13-18).
Sym Demo(std::mt19937_64& rng, int op) {
  Sym s = Walk(rng, op == 0 ? 1 : 10, op == 0 ? 3 : 12, 5 + static_cast<int>(rng() % 2));
  const Sym body = Walk(rng, op == 0 ? 4 : 13, op == 0 ? 9 : 18, 6);
  s.insert(s.end(), body.begin(), body.end());
  return s;
}

struct TwoOperationProcess {
  ObjectModel model;
  PrimitiveRecording recording;
  double p_start = 0;  // the first P symbol's time
};

// Models trained on 12 demonstrations per operation, and a process made of a
// new G demonstration and a new P one, a symbol every 0.15 s; the hand rests
// in L1 during G and in L2 during P.
TwoOperationProcess MakeProcess(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<PrimitiveRecording>> demos(2);
  for (int op = 0; op < 2; ++op) {
    for (int k = 0; k < 12; ++k) {
      const Sym d = Demo(rng, op);
      std::vector<double> times;
      for (size_t i = 0; i < d.size(); ++i) times.push_back(0.15 * static_cast<double>(i));
      demos[static_cast<size_t>(op)].push_back(Rec({{"finger_bending", Seq(d, times)}}));
    }
  }
  TwoOperationProcess out{
      .model = ObjectModel::Train("bottle", {"G", "P"}, demos, {.variables = {"finger_bending"}})};
  const Sym g = Demo(rng, 0), p = Demo(rng, 1);
  Sym symbols = g;
  symbols.insert(symbols.end(), p.begin(), p.end());
  std::vector<double> times;
  PrimitiveRecording& r = out.recording;
  for (size_t i = 0; i < symbols.size(); ++i) {
    times.push_back(0.15 * static_cast<double>(i));
    r.hand_times.push_back(times.back());
    r.hand_positions.emplace_back(i < g.size() ? 0.2 : 0.8, 0.3, 0.05);
  }
  r.variables["finger_bending"] = Seq(symbols, times);
  r.end_s = times.back() + 0.15;
  out.p_start = 0.15 * static_cast<double>(g.size());
  return out;
}

ObjectSpec UncalibratedObject() {
  ObjectSpec object = TwoOperationObject();
  for (auto& op : object.operations) op.calibration.setZero();
  return object;
}

TEST(SegmentProcess, FindsAGraspThenAPlace) {
  // At order 2 every one of these processes segments exactly: G at its
  // approach, P within 3 symbols of its first one, each at its area.
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE(seed);
    const TwoOperationProcess p = MakeProcess(seed);
    const Segmentation s =
        SegmentProcess(p.model, p.recording, UncalibratedObject(), TwoAreas(), {.order = 2});
    ASSERT_EQ(s.operations.size(), 2u);
    EXPECT_EQ(s.operations[0].operation, 0);
    EXPECT_EQ(s.operations[1].operation, 1);
    EXPECT_LE(s.operations[0].start_s, 0.15 * 3 + 1e-9);
    EXPECT_NEAR(s.operations[1].start_s, p.p_start, 0.15 * 3 + 1e-9);
    EXPECT_EQ(s.operations[0].end_s, s.operations[1].start_s);
    EXPECT_EQ(s.operations[1].end_s, p.recording.end_s);
    EXPECT_EQ(s.operations[0].location, "L1");
    EXPECT_EQ(s.operations[1].location, "L2");
  }
}

TEST(SegmentProcess, IsTheCompositionOfItsSteps) {
  const TwoOperationProcess p = MakeProcess(3);
  const ObjectSpec object = UncalibratedObject();
  const Segmentation s = SegmentProcess(p.model, p.recording, object, TwoAreas());
  Segmentation manual = Segment(ComputeTimelines(p.model, p.recording), p.recording.end_s);
  AssignLocations(manual, p.recording, p.model, object, TwoAreas());
  EXPECT_EQ(manual.order, s.order);
  EXPECT_EQ(manual.initial_fit, s.initial_fit);
  EXPECT_EQ(manual.transition_fit, s.transition_fit);
  ASSERT_EQ(manual.operations.size(), s.operations.size());
  for (size_t k = 0; k < s.operations.size(); ++k) {
    EXPECT_EQ(manual.operations[k].operation, s.operations[k].operation);
    EXPECT_EQ(manual.operations[k].start_s, s.operations[k].start_s);
    EXPECT_EQ(manual.operations[k].end_s, s.operations[k].end_s);
    EXPECT_EQ(manual.operations[k].score, s.operations[k].score);
    EXPECT_EQ(manual.operations[k].location, s.operations[k].location);
  }
  // The recording's end before the last symbol is replaced by that symbol's time.
  PrimitiveRecording early = p.recording;
  early.end_s = 0;
  const Segmentation e = SegmentProcess(p.model, early, object, TwoAreas());
  ASSERT_FALSE(e.operations.empty());
  EXPECT_EQ(e.operations.back().end_s, early.variables.at("finger_bending").times.back());
}

}  // namespace
}  // namespace apprentice::pbd
