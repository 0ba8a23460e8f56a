// SPDX-License-Identifier: Apache-2.0
#include "apprentice/eval/segmentation_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::eval {

namespace {

// A maximal run of one label over the labelled frames, [start, end).
struct Run {
  int32_t label;
  int64_t start;
  int64_t end;
};

// MS-TCN eval.py `get_labels_start_end_time` with kUnlabelled as the only
// background class: runs of kUnlabelled separate segments and are not one.
std::vector<Run> Runs(std::span<const int32_t> labels) {
  std::vector<Run> runs;
  const auto n = static_cast<int64_t>(labels.size());
  for (int64_t t = 0; t < n;) {
    const int32_t label = labels[static_cast<size_t>(t)];
    int64_t end = t + 1;
    while (end < n && labels[static_cast<size_t>(end)] == label) ++end;
    if (label != kUnlabelled) runs.push_back({label, t, end});
    t = end;
  }
  return runs;
}

void CheckLengths(const LabelTrack& truth, const LabelTrack& predicted, std::string_view what) {
  if (truth.num_frames() != predicted.num_frames()) {
    throw InvalidArgument(
        fmt::format("{}: expected a prediction of {} frames like the truth, found "
                    "{} frames",
                    what, truth.num_frames(), predicted.num_frames()));
  }
}

// MS-TCN eval.py `f_score` over the runs of the labelled frames.
OverlapCounts Overlaps(const std::vector<Run>& truth, const std::vector<Run>& predicted,
                       double threshold) {
  OverlapCounts counts;
  std::vector<bool> hit(truth.size(), false);
  for (const Run& p : predicted) {
    // IoU of every true segment, 0 for another label (MS-TCN multiplies by the
    // label match); argmax takes the first maximum, used or not.
    size_t best = 0;
    double best_iou = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < truth.size(); ++i) {
      const Run& y = truth[i];
      const auto intersection =
          static_cast<double>(std::min(p.end, y.end) - std::max(p.start, y.start));
      const auto union_ = static_cast<double>(std::max(p.end, y.end) - std::min(p.start, y.start));
      const double iou = y.label == p.label ? intersection / union_ : 0.0;
      if (iou > best_iou) {
        best_iou = iou;
        best = i;
      }
    }
    if (!truth.empty() && best_iou >= threshold && !hit[best]) {
      ++counts.true_positives;
      hit[best] = true;
    } else {
      ++counts.false_positives;
    }
  }
  counts.false_negatives = static_cast<int64_t>(std::count(hit.begin(), hit.end(), false));
  return counts;
}

std::vector<int32_t> LabelsOf(const std::vector<Run>& runs) {
  std::vector<int32_t> labels;
  labels.reserve(runs.size());
  for (const Run& r : runs) labels.push_back(r.label);
  return labels;
}

double NormalisedEdit(const std::vector<int32_t>& truth, const std::vector<int32_t>& predicted) {
  const size_t longest = std::max(truth.size(), predicted.size());
  if (longest == 0) return 1.0;  // nothing to segment and nothing segmented
  return 1.0 - static_cast<double>(Levenshtein(predicted, truth)) / static_cast<double>(longest);
}

void CheckThreshold(double threshold) {
  // MS-TCN uses 0.1, 0.25, 0.5; a threshold <= 0 would let a segment of another
  // label (IoU written 0) count as a hit.
  if (!(threshold > 0.0 && threshold <= 1.0)) {
    throw InvalidArgument(
        fmt::format("IoU threshold: expected a number in (0, 1], found {}", threshold));
  }
}

double Ratio(int64_t numerator, int64_t denominator) {
  return denominator > 0 ? static_cast<double>(numerator) / static_cast<double>(denominator) : 0.0;
}

// Per-class precision, recall and F1 from a truth x predicted count matrix
// (last column = kUnlabelled predictions, never a class's prediction).
std::vector<ClassScores> PerClass(const Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic>& c,
                                  const LabelVocabulary& vocabulary) {
  std::vector<ClassScores> out;
  for (int32_t k = 0; k < vocabulary.size(); ++k) {
    ClassScores s;
    s.label = vocabulary.Name(k);
    s.support = c.row(k).sum();
    s.predicted = c.col(k).sum();
    s.precision = Ratio(c(k, k), s.predicted);
    s.recall = Ratio(c(k, k), s.support);
    // scikit-learn's zero_division = 0: a never-predicted or absent class
    // scores 0 rather than NaN, which JSON cannot hold.
    s.f1 = s.precision + s.recall > 0.0 ? 2.0 * s.precision * s.recall / (s.precision + s.recall)
                                        : 0.0;
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

LabelledFrames KeepLabelled(const LabelTrack& truth, const LabelTrack& predicted) {
  CheckLengths(truth, predicted, "labelled frames");
  LabelledFrames out;
  for (int64_t t = 0; t < truth.num_frames(); ++t) {
    if (truth[t] == kUnlabelled) continue;
    out.truth.push_back(truth[t]);
    out.predicted.push_back(predicted[t]);
  }
  return out;
}

std::vector<int32_t> SegmentLabels(std::span<const int32_t> labels) {
  return LabelsOf(Runs(labels));
}

double EditScore(const LabelTrack& truth, const LabelTrack& predicted) {
  const LabelledFrames f = KeepLabelled(truth, predicted);
  return NormalisedEdit(SegmentLabels(f.truth), SegmentLabels(f.predicted));
}

OverlapCounts CountOverlaps(const LabelTrack& truth, const LabelTrack& predicted,
                            double threshold) {
  CheckThreshold(threshold);
  const LabelledFrames f = KeepLabelled(truth, predicted);
  return Overlaps(Runs(f.truth), Runs(f.predicted), threshold);
}

double F1(const OverlapCounts& counts) {
  const int64_t denominator =
      2 * counts.true_positives + counts.false_positives + counts.false_negatives;
  return Ratio(2 * counts.true_positives, denominator);
}

namespace {

// The labelled frames of one trial after checking its lengths and ids.
LabelledFrames CheckedLabelledFrames(const TrialPrediction& trial, int32_t k) {
  CheckLengths(trial.truth, trial.predicted, fmt::format("trial {}", QuoteFound(trial.id)));
  try {
    trial.truth.CheckIds(k);
    trial.predicted.CheckIds(k);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("trial {}: {}", QuoteFound(trial.id), e.what()));
  }
  return KeepLabelled(trial.truth, trial.predicted);
}

// The most frequent id of `labels` (ids in [0, k) or kUnlabelled, which
// never wins), ties to the lowest id; kUnlabelled if there is none.
int32_t MostFrequent(const std::vector<int32_t>& labels, int32_t k) {
  std::vector<int64_t> counts(static_cast<size_t>(k), 0);
  for (int32_t l : labels) {
    if (l != kUnlabelled) ++counts[static_cast<size_t>(l)];
  }
  int32_t best = kUnlabelled;
  for (int32_t c = 0; c < k; ++c) {
    if (counts[static_cast<size_t>(c)] > 0 &&
        (best == kUnlabelled ||
         counts[static_cast<size_t>(c)] > counts[static_cast<size_t>(best)])) {
      best = c;
    }
  }
  return best;
}

}  // namespace

std::optional<double> MajorityLabelAccuracy(std::span<const TrialPrediction> trials,
                                            const LabelVocabulary& vocabulary) {
  const int32_t k = vocabulary.size();
  int64_t scored = 0, correct = 0;
  bool one_label_each = true;
  // Every trial is checked (ids, lengths) even once the answer is known.
  for (const TrialPrediction& trial : trials) {
    const LabelledFrames f = CheckedLabelledFrames(trial, k);
    if (f.truth.empty()) continue;
    ++scored;
    const int32_t truth = f.truth.front();
    one_label_each = one_label_each && std::all_of(f.truth.begin(), f.truth.end(),
                                                   [truth](int32_t l) { return l == truth; });
    if (MostFrequent(f.predicted, k) == truth) ++correct;
  }
  if (!one_label_each) return std::nullopt;
  return Ratio(correct, scored);
}

std::string NoTrialAccuracyReason(std::string_view level) {
  return fmt::format("not reported (trials hold several {} labels)", level);
}

SegmentationScores ScoreSegmentation(std::span<const TrialPrediction> trials,
                                     const LabelVocabulary& vocabulary) {
  const int32_t k = vocabulary.size();
  SegmentationScores s;
  s.confusion = Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic>::Zero(k, k + 1);
  double edit_sum = 0.0;
  for (const TrialPrediction& trial : trials) {
    const LabelledFrames f = CheckedLabelledFrames(trial, k);
    ++s.trials;
    s.frames += trial.truth.num_frames();
    if (f.truth.empty()) {
      ++s.unlabelled_trials;
      continue;
    }
    for (size_t t = 0; t < f.truth.size(); ++t) {
      const int32_t p = f.predicted[t];
      ++s.confusion(f.truth[t], p == kUnlabelled ? k : p);
      if (p == f.truth[t]) ++s.correct_frames;
    }
    s.labelled_frames += static_cast<int64_t>(f.truth.size());
    const std::vector<Run> true_runs = Runs(f.truth);
    const std::vector<Run> predicted_runs = Runs(f.predicted);
    s.true_segments += static_cast<int64_t>(true_runs.size());
    s.predicted_segments += static_cast<int64_t>(predicted_runs.size());
    // In trial order, so the sum (and the score) is the same for every run.
    edit_sum += NormalisedEdit(LabelsOf(true_runs), LabelsOf(predicted_runs));
    for (size_t i = 0; i < kOverlapThresholds.size(); ++i) {
      s.overlaps[i] += Overlaps(true_runs, predicted_runs, kOverlapThresholds[i]);
    }
  }
  const int64_t scored = s.trials - s.unlabelled_trials;
  s.frame_accuracy = Ratio(s.correct_frames, s.labelled_frames);
  s.edit_score = scored > 0 ? edit_sum / static_cast<double>(scored) : 0.0;
  s.f1_10 = F1(s.overlaps[0]);
  s.f1_25 = F1(s.overlaps[1]);
  s.f1_50 = F1(s.overlaps[2]);
  s.per_class = PerClass(s.confusion, vocabulary);
  return s;
}

MeanAndSpread MeanOverFolds(std::span<const double> values) {
  if (values.empty()) throw InvalidArgument("mean over folds: expected at least one fold, found 0");
  double sum = 0.0;
  for (double v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  if (values.size() == 1) return {.mean = mean, .std = 0.0};
  double squares = 0.0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {.mean = mean, .std = std::sqrt(squares / static_cast<double>(values.size() - 1))};
}

ClassificationScores ScoreClassification(std::span<const int32_t> truth,
                                         std::span<const int32_t> predicted,
                                         const LabelVocabulary& vocabulary) {
  if (truth.size() != predicted.size()) {
    throw InvalidArgument(
        fmt::format("classification: expected one prediction per series ({}), found {} predictions",
                    truth.size(), predicted.size()));
  }
  const int32_t k = vocabulary.size();
  ClassificationScores s;
  s.confusion = Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic>::Zero(k, k + 1);
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] < 0 || truth[i] >= k) {
      throw InvalidArgument(
          fmt::format("classification: series {}: expected a true label id in [0, {}), found {}", i,
                      k, truth[i]));
    }
    if (predicted[i] < kUnlabelled || predicted[i] >= k) {
      throw InvalidArgument(fmt::format(
          "classification: series {}: expected a predicted label id in [-1, {}), found {}", i, k,
          predicted[i]));
    }
    ++s.confusion(truth[i], predicted[i] == kUnlabelled ? k : predicted[i]);
    if (predicted[i] == truth[i]) ++s.correct;
  }
  s.series = static_cast<int64_t>(truth.size());
  s.accuracy = Ratio(s.correct, s.series);
  s.per_class = PerClass(s.confusion, vocabulary);
  double recall_sum = 0.0;
  int64_t present = 0;
  for (const ClassScores& c : s.per_class) {
    if (c.support == 0) continue;
    recall_sum += c.recall;
    ++present;
  }
  s.balanced_accuracy = present > 0 ? recall_sum / static_cast<double>(present) : 0.0;
  return s;
}

}  // namespace apprentice::eval
