// SPDX-License-Identifier: Apache-2.0
#include "apprentice/eval/roc.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::eval {

namespace {

void CheckInputs(std::span<const double> scores, const std::vector<bool>& positive) {
  if (scores.size() != positive.size()) {
    throw InvalidArgument(fmt::format("ROC: expected as many truths as scores ({}), found {}",
                                      scores.size(), positive.size()));
  }
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!std::isfinite(scores[i])) {
      throw InvalidArgument(
          fmt::format("ROC: expected finite scores, found {} at index {}", scores[i], i));
    }
  }
}

double Rate(int64_t count, int64_t total) {
  return total > 0 ? static_cast<double>(count) / static_cast<double>(total) : 0.0;
}

}  // namespace

RocCurve ComputeRoc(std::span<const double> scores, const std::vector<bool>& positive) {
  CheckInputs(scores, positive);
  RocCurve roc;
  for (bool p : positive) ++(p ? roc.positives : roc.negatives);
  if (roc.positives == 0 || roc.negatives == 0) return roc;
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), size_t{0});
  // Decreasing score; the index breaks ties only to make the sort total (a
  // run of equal scores is consumed whole below, so its order is irrelevant).
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return scores[a] != scores[b] ? scores[a] > scores[b] : a < b;
  });
  roc.points.push_back({.threshold = std::numeric_limits<double>::infinity()});
  int64_t tp = 0, fp = 0;
  for (size_t k = 0; k < order.size();) {
    const double s = scores[order[k]];
    // Every series tied at s is accepted together: one step, possibly diagonal.
    for (; k < order.size() && scores[order[k]] == s; ++k) ++(positive[order[k]] ? tp : fp);
    roc.points.push_back({.threshold = s,
                          .true_positives = tp,
                          .false_positives = fp,
                          .tpr = Rate(tp, roc.positives),
                          .fpr = Rate(fp, roc.negatives)});
  }
  // Trapezoids on the counts, divided once: sum (fp_k - fp_{k-1}) (tp_k + tp_{k-1}) / 2
  // is the Mann-Whitney count (pairs ordered right + half the tied pairs), exact in
  // integers up to 2^53.
  double twice_area = 0.0;
  for (size_t k = 1; k < roc.points.size(); ++k) {
    const RocPoint& a = roc.points[k - 1];
    const RocPoint& b = roc.points[k];
    twice_area += static_cast<double>(b.false_positives - a.false_positives) *
                  static_cast<double>(b.true_positives + a.true_positives);
  }
  roc.auroc =
      twice_area / (2.0 * static_cast<double>(roc.positives) * static_cast<double>(roc.negatives));
  return roc;
}

RocPoint PointAtThreshold(std::span<const double> scores, const std::vector<bool>& positive,
                          double threshold) {
  CheckInputs(scores, positive);
  if (std::isnan(threshold)) throw InvalidArgument("ROC: expected a threshold, found NaN");
  RocPoint p{.threshold = threshold};
  int64_t positives = 0, negatives = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    ++(positive[i] ? positives : negatives);
    if (scores[i] >= threshold) ++(positive[i] ? p.true_positives : p.false_positives);
  }
  p.tpr = Rate(p.true_positives, positives);
  p.fpr = Rate(p.false_positives, negatives);
  return p;
}

std::optional<RocPoint> YoudenPoint(const RocCurve& roc) {
  if (roc.points.empty()) return std::nullopt;
  const RocPoint* best = &roc.points.front();
  for (const RocPoint& p : roc.points) {
    if (p.tpr - p.fpr > best->tpr - best->fpr) best = &p;
  }
  return *best;
}

OpenSetScores ScoreOpenSet(std::span<const int32_t> truth, const std::vector<bool>& known,
                           std::span<const OpenSetAnswer> answers, double threshold) {
  if (truth.size() != known.size() || truth.size() != answers.size()) {
    throw InvalidArgument(fmt::format(
        "open-set scores: expected as many knowns and answers as true classes ({}), found {} "
        "and {}",
        truth.size(), known.size(), answers.size()));
  }
  std::vector<double> scores;
  for (const OpenSetAnswer& a : answers) scores.push_back(a.score);
  OpenSetScores s;
  s.roc = ComputeRoc(scores, known);
  s.known = s.roc.positives;
  s.unknown = s.roc.negatives;
  s.youden = YoudenPoint(s.roc);
  s.operating_point.threshold = threshold;
  int64_t correct = 0, known_right = 0;
  for (size_t i = 0; i < answers.size(); ++i) {
    const OpenSetAnswer& a = answers[i];
    if (known[i]) {
      if (a.best_class == truth[i]) ++known_right;
      if (a.accepted) ++s.operating_point.true_positives;
      if (a.accepted && a.best_class == truth[i]) ++correct;
    } else {
      if (a.accepted) ++s.operating_point.false_positives;
      if (!a.accepted) ++correct;
    }
  }
  s.operating_point.tpr = Rate(s.operating_point.true_positives, s.known);
  s.operating_point.fpr = Rate(s.operating_point.false_positives, s.unknown);
  s.accuracy = Rate(correct, s.known + s.unknown);
  if (s.known > 0) {
    s.known_accuracy = Rate(known_right, s.known);
    s.known_rejection_rate = Rate(s.known - s.operating_point.true_positives, s.known);
  }
  if (s.unknown > 0) {
    s.unknown_rejection_rate = Rate(s.unknown - s.operating_point.false_positives, s.unknown);
  }
  return s;
}

}  // namespace apprentice::eval
