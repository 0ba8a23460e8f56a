// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The ROC curve of a scalar score against a binary truth, its area (AUROC)
/// and operating points: the measures of recognition with rejection
/// (issue 17; seed 002 section 3.3 accepts a gesture when its likelihood passes a
/// model-dependent threshold). Positive = a series of a known class; the
/// score is a "knownness" (higher = more likely known); a series is accepted
/// at threshold t when score >= t. Conventions of
/// sklearn.metrics.roc_curve(drop_intermediate=False) and roc_auc_score:
///
/// - one point per distinct score, in decreasing order, plus a first point
///   at threshold +infinity (nothing accepted: (0, 0)); tied scores are one
///   step (they are accepted together, whatever their truth);
/// - AUROC by the trapezoid rule over those points, which equals the
///   Mann-Whitney probability that a random positive scores above a random
///   negative, a tie counting 1/2;
/// - with no positive or no negative the rates of the missing side are
///   undefined: RocCurve::points is empty and the AUROC is std::nullopt
///   (scikit-learn warns and returns NaN; the result file writes null).
///
/// The operating point that a method is judged at is the threshold its rule
/// learned on the training data (PointAtThreshold); the Youden-J-optimal
/// point (YoudenPoint) is chosen on the test scores themselves, so it is an
/// optimistic reference only, never the reported accuracy (docs/metrics.md).
///
/// @code
///   const eval::RocCurve roc = eval::ComputeRoc(scores, known);
///   if (roc.auroc) fmt::print("AUROC {:.3f}\n", *roc.auroc);
///   const eval::RocPoint op = eval::PointAtThreshold(scores, known, 0.0);
/// @endcode

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace apprentice::eval {

/// One point of a ROC curve: accepting every series with score >= threshold.
struct RocPoint {
  double threshold = 0.0;       ///< +infinity for the first point (nothing accepted).
  int64_t true_positives = 0;   ///< Positives accepted.
  int64_t false_positives = 0;  ///< Negatives accepted.
  double tpr = 0.0;             ///< true_positives / positives.
  double fpr = 0.0;             ///< false_positives / negatives.
};

/// A ROC curve with its class counts and area.
struct RocCurve {
  int64_t positives = 0;
  int64_t negatives = 0;
  /// Thresholds decreasing: +infinity, then every distinct score; the last
  /// point is (1, 1). Empty when positives or negatives is 0.
  std::vector<RocPoint> points;
  std::optional<double> auroc;  ///< Trapezoid area; nullopt when points is empty.
};

/// The ROC curve of `scores` against `positive` (same length).
/// @throws InvalidArgument for different lengths or a non-finite score.
RocCurve ComputeRoc(std::span<const double> scores, const std::vector<bool>& positive);

/// The counts and rates of accepting score >= threshold (the point of the
/// curve whose threshold is the smallest score >= `threshold`, or the first
/// point when no score reaches it). A rate whose class is empty is 0.
/// @throws InvalidArgument as ComputeRoc, or for a NaN threshold.
RocPoint PointAtThreshold(std::span<const double> scores, const std::vector<bool>& positive,
                          double threshold);

/// The point of `roc` maximising Youden's J = tpr - fpr, ties to the higher
/// threshold (the earlier point); nullopt for an empty curve.
std::optional<RocPoint> YoudenPoint(const RocCurve& roc);

/// One test series of an open-set evaluation, as any method with rejection
/// answers it: the known class it resembles most, its knownness score
/// (higher = more likely a known class) and the method's decision, taken by
/// a rule learned on the training series only.
struct OpenSetAnswer {
  int32_t best_class = 0;  ///< Class id (of the evaluation's vocabulary) before rejection.
  /// Knownness, finite, relative to the rule's threshold: the rule's own
  /// operating threshold is 0 on it (so folds pool; a rule that is not one
  /// threshold on one score still puts its decisions in `accepted`).
  double score = 0.0;
  bool accepted = false;  ///< False = "unknown".
};

/// The open-set measures of a set of test series (docs/metrics.md section 3b).
struct OpenSetScores {
  int64_t known = 0;    ///< Test series of a class the method trained on (positives).
  int64_t unknown = 0;  ///< Test series of a held-out class (negatives).
  RocCurve roc;         ///< Of the knownness score, known = positive.
  /// Youden-J-optimal point of `roc`: chosen on the test scores, reference only.
  std::optional<RocPoint> youden;
  /// The method's own decisions: tpr = accepted known / known, fpr = accepted
  /// unknown / unknown; threshold = the one the rule put on the score.
  RocPoint operating_point;
  /// At the operating point: (known accepted with the right class + unknown
  /// rejected) / all series; 0 without series.
  double accuracy = 0.0;
  /// Known series whose best class is right, rejection ignored; nullopt
  /// without known series (as the two rates for their empty side).
  std::optional<double> known_accuracy;
  std::optional<double> known_rejection_rate;
  std::optional<double> unknown_rejection_rate;
};

/// Scores the answers to series of classes `truth` (ids), `known[i]` telling
/// whether truth[i] was trained on; `threshold` is the rule's threshold on the
/// score (0 when the score is already relative to it), recorded in the
/// operating point (whose counts come from the answers' decisions).
/// @throws InvalidArgument for different lengths or a non-finite score.
OpenSetScores ScoreOpenSet(std::span<const int32_t> truth, const std::vector<bool>& known,
                           std::span<const OpenSetAnswer> answers, double threshold);

}  // namespace apprentice::eval
