// SPDX-License-Identifier: Apache-2.0
// Tests of eval/roc: a hand-computed curve, ties, one-class truths (AUROC
// undefined), the operating and Youden points, the open-set scores, and
// agreement with scikit-learn's roc_curve / roc_auc_score on the fixtures of
// tests/reference/make_roc_fixtures.py.

#include "apprentice/eval/roc.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "../test_util.h"
#include "apprentice/core/error.h"

namespace apprentice::eval {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using ::testing::HasSubstr;

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(RocTest, MatchesAHandComputedCurve) {
  // Scores 0.9 0.8 0.8 0.6 0.5 0.3 with truth + + - + - -: 3 positives, 3 negatives.
  // Thresholds (accept score >= t) and counts (tp, fp):
  //   +inf: (0, 0); 0.9: (1, 0); 0.8: (2, 1), the tie is one diagonal step;
  //   0.6: (3, 1); 0.5: (3, 2); 0.3: (3, 3).
  // Twice the trapezoid area on the counts, sum of (fp_k - fp_{k-1})(tp_k + tp_{k-1}):
  //   0 + 1*(2 + 1) + 0 + 1*(3 + 3) + 1*(3 + 3) = 15, so AUROC = 15 / (2*3*3) = 5/6.
  // Mann-Whitney: 0.9 beats the 3 negatives (3); 0.8 ties 0.8 (1/2) and beats
  // 0.5, 0.3 (2); 0.6 beats 0.5, 0.3 (2): 7.5 of 9 pairs = 5/6 again.
  const std::vector<double> scores = {0.9, 0.8, 0.8, 0.6, 0.5, 0.3};
  const std::vector<bool> positive = {true, true, false, true, false, false};
  const RocCurve roc = ComputeRoc(scores, positive);
  EXPECT_EQ(roc.positives, 3);
  EXPECT_EQ(roc.negatives, 3);
  const std::vector<double> thresholds = {kInf, 0.9, 0.8, 0.6, 0.5, 0.3};
  const std::vector<int64_t> tp = {0, 1, 2, 3, 3, 3}, fp = {0, 0, 1, 1, 2, 3};
  ASSERT_EQ(roc.points.size(), thresholds.size());
  for (size_t k = 0; k < thresholds.size(); ++k) {
    EXPECT_EQ(roc.points[k].threshold, thresholds[k]) << k;
    EXPECT_EQ(roc.points[k].true_positives, tp[k]) << k;
    EXPECT_EQ(roc.points[k].false_positives, fp[k]) << k;
    EXPECT_DOUBLE_EQ(roc.points[k].tpr, static_cast<double>(tp[k]) / 3.0) << k;
    EXPECT_DOUBLE_EQ(roc.points[k].fpr, static_cast<double>(fp[k]) / 3.0) << k;
  }
  ASSERT_TRUE(roc.auroc.has_value());
  EXPECT_DOUBLE_EQ(*roc.auroc, 5.0 / 6.0);

  // Youden's J = tpr - fpr per point: 0, 1/3, 1/3, 2/3, 1/3, 0: best at 0.6.
  const auto youden = YoudenPoint(roc);
  ASSERT_TRUE(youden.has_value());
  EXPECT_EQ(youden->threshold, 0.6);

  // A threshold between scores takes the point of the next score above it:
  // t = 0.7 accepts 0.9, 0.8, 0.8 (tp 2, fp 1), as the curve's 0.8 point.
  const RocPoint at = PointAtThreshold(scores, positive, 0.7);
  EXPECT_EQ(at.threshold, 0.7);
  EXPECT_EQ(at.true_positives, 2);
  EXPECT_EQ(at.false_positives, 1);
  EXPECT_DOUBLE_EQ(at.tpr, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(at.fpr, 1.0 / 3.0);
  // Above every score nothing is accepted; at the lowest, everything.
  EXPECT_EQ(PointAtThreshold(scores, positive, 1.0).true_positives, 0);
  EXPECT_EQ(PointAtThreshold(scores, positive, 0.3).false_positives, 3);
}

TEST(RocTest, AllTiedScoresGiveTheDiagonal) {
  // One distinct score: the only step goes from (0, 0) to (1, 1): AUROC 1/2
  // (every pair tied counts 1/2), and Youden's J is 0 everywhere, so the
  // first point (+inf) wins the tie.
  const std::vector<double> scores = {2.0, 2.0, 2.0, 2.0};
  const std::vector<bool> positive = {true, false, false, true};
  const RocCurve roc = ComputeRoc(scores, positive);
  ASSERT_EQ(roc.points.size(), 2u);
  EXPECT_EQ(roc.points[1].tpr, 1.0);
  EXPECT_EQ(roc.points[1].fpr, 1.0);
  EXPECT_EQ(*roc.auroc, 0.5);
  EXPECT_EQ(YoudenPoint(roc)->threshold, kInf);
}

TEST(RocTest, PerfectAndReversedScores) {
  const std::vector<double> scores = {4, 3, 2, 1};
  EXPECT_EQ(*ComputeRoc(scores, {true, true, false, false}).auroc, 1.0);
  EXPECT_EQ(*ComputeRoc(scores, {false, false, true, true}).auroc, 0.0);
}

TEST(RocTest, OneClassLeavesTheCurveUndefined) {
  // No negative (or no positive): a rate is 0/0, so no curve and no AUROC
  // (scikit-learn returns NaN with a warning; the result file writes null).
  const std::vector<double> scores = {0.1, 0.5, 0.9};
  for (const bool value : {true, false}) {
    const std::vector<bool> positive(3, value);
    const RocCurve roc = ComputeRoc(scores, positive);
    EXPECT_TRUE(roc.points.empty());
    EXPECT_FALSE(roc.auroc.has_value());
    EXPECT_FALSE(YoudenPoint(roc).has_value());
    EXPECT_EQ(roc.positives + roc.negatives, 3);
    // The point at a threshold still counts; the empty side's rate is 0.
    const RocPoint p = PointAtThreshold(scores, positive, 0.5);
    EXPECT_EQ(p.true_positives + p.false_positives, 2);
    EXPECT_EQ(value ? p.fpr : p.tpr, 0.0);
  }
  EXPECT_FALSE(ComputeRoc({}, {}).auroc.has_value());
}

TEST(RocTest, RejectsBadInput) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                ComputeRoc(std::vector<double>{1, 2}, {true});
              }),
              HasSubstr("expected as many truths as scores (2), found 1"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                ComputeRoc(std::vector<double>{1, std::nan("")}, {true, false});
              }),
              HasSubstr("expected finite scores, found nan at index 1"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                PointAtThreshold(std::vector<double>{1, 2}, {true, false}, std::nan(""));
              }),
              HasSubstr("threshold"));
}

TEST(RocTest, AgreesWithScikitLearn) {
  for (const std::string name : {"continuous", "ties", "unbalanced", "uninformative"}) {
    SCOPED_TRACE(name);
    const FrameMatrix input = apprentice::testing::ReadReferenceFixture("roc", name + "_input.csv");
    const FrameMatrix expected =
        apprentice::testing::ReadReferenceFixture("roc", name + "_roc.csv");
    const FrameMatrix auc = apprentice::testing::ReadReferenceFixture("roc", name + "_auc.csv");
    ASSERT_GT(input.rows(), 0);
    std::vector<double> scores;
    std::vector<bool> positive;
    for (Eigen::Index i = 0; i < input.rows(); ++i) {
      scores.push_back(input(i, 0));
      positive.push_back(input(i, 1) == 1.0);
    }
    const RocCurve roc = ComputeRoc(scores, positive);
    ASSERT_EQ(static_cast<Eigen::Index>(roc.points.size()), expected.rows());
    for (Eigen::Index k = 0; k < expected.rows(); ++k) {
      const RocPoint& p = roc.points[static_cast<size_t>(k)];
      // scikit-learn 1.2's first threshold is max + 1, ours +inf: same point.
      if (k > 0) {
        EXPECT_EQ(p.threshold, expected(k, 0)) << k;
      }
      EXPECT_NEAR(p.fpr, expected(k, 1), 1e-15) << k;
      EXPECT_NEAR(p.tpr, expected(k, 2), 1e-15) << k;
    }
    EXPECT_NEAR(*roc.auroc, auc(0, 0), 1e-12);
  }
}

TEST(OpenSetScoresTest, MatchHandCountedAnswers) {
  // Classes 0, 1 known, 2 unknown. Five series:
  //   truth 0, best 0, accepted    -> known, right class, accepted: correct
  //   truth 1, best 0, accepted    -> known, wrong class: wrong
  //   truth 1, best 1, rejected    -> known, right class, rejected: wrong
  //   truth 2, best 1, rejected    -> unknown, rejected: correct
  //   truth 2, best 0, accepted    -> unknown, accepted: wrong
  // accuracy 2/5; known accuracy without rejection 2/3; known rejection 1/3;
  // unknown rejection 1/2. Scores 2, 1, -1 (known) against -2, 0.5 (unknown):
  // of the 6 pairs known-above-unknown: 2 > both, 1 > both, -1 > -2 only: 5/6.
  const std::vector<int32_t> truth = {0, 1, 1, 2, 2};
  const std::vector<bool> known = {true, true, true, false, false};
  const std::vector<OpenSetAnswer> answers = {
      {0, 2.0, true}, {0, 1.0, true}, {1, -1.0, false}, {1, -2.0, false}, {0, 0.5, true}};
  const OpenSetScores s = ScoreOpenSet(truth, known, answers, 0.0);
  EXPECT_EQ(s.known, 3);
  EXPECT_EQ(s.unknown, 2);
  EXPECT_DOUBLE_EQ(s.accuracy, 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(*s.known_accuracy, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*s.known_rejection_rate, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(*s.unknown_rejection_rate, 0.5);
  EXPECT_EQ(s.operating_point.true_positives, 2);
  EXPECT_EQ(s.operating_point.false_positives, 1);
  EXPECT_DOUBLE_EQ(*s.roc.auroc, 5.0 / 6.0);
  ASSERT_TRUE(s.youden.has_value());

  // Only known series: the unknown side is undefined, not 0.
  const OpenSetScores k =
      ScoreOpenSet(std::vector<int32_t>{0, 1}, {true, true},
                   std::vector<OpenSetAnswer>{{0, 1.0, true}, {0, 1.0, true}}, 0.0);
  EXPECT_FALSE(k.roc.auroc.has_value());
  EXPECT_FALSE(k.unknown_rejection_rate.has_value());
  EXPECT_DOUBLE_EQ(k.accuracy, 0.5);
  EXPECT_THAT(InvalidArgumentMessage([] {
                ScoreOpenSet(std::vector<int32_t>{0}, {true, false}, {}, 0.0);
              }),
              HasSubstr("expected as many knowns and answers as true classes (1)"));
}

}  // namespace
}  // namespace apprentice::eval
