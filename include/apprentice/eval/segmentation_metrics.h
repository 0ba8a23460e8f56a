// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Metrics of action segmentation and of isolated classification, computed as
/// the action-segmentation literature computes them (MS-TCN's eval.py, after
/// Lea et al. 2016 for the edit score and Lea et al. 2017 for F1@k);
/// definitions, sources and our choices in docs/metrics.md.
///
/// Conventions: a trial is scored on its labelled frames only -- frames whose
/// true label is kUnlabelled are removed from both the truth and the
/// prediction before anything is counted (decoding ran on the whole trial).
/// Predictions may be kUnlabelled (no decision): such a frame counts as wrong
/// for accuracy and as background (not a segment) for edit and F1. MS-TCN
/// also drops "background" classes from the segments; our vocabularies have
/// none, so every label forms segments.
///
/// @code
///   eval::TrialPrediction t{.id = "Knot_Tying_B001", .truth = truth, .predicted = decoded};
///   eval::SegmentationScores s = eval::ScoreSegmentation(std::span(&t, 1), vocabulary);
///   // s.frame_accuracy, s.edit_score, s.f1_10, s.f1_25, s.f1_50 in [0, 1]
/// @endcode

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/edit_distance.h"
#include "apprentice/core/labels.h"

namespace apprentice::eval {

/// One held-out trial: its truth and the method's per-frame prediction (same length).
struct TrialPrediction {
  std::string id;
  LabelTrack truth;
  LabelTrack predicted;
};

/// The labelled frames of a trial: the frames whose true label is not
/// kUnlabelled, in order, from `truth` and from `predicted`.
/// @throws InvalidArgument if the lengths differ.
struct LabelledFrames {
  std::vector<int32_t> truth;
  std::vector<int32_t> predicted;
};
LabelledFrames KeepLabelled(const LabelTrack& truth, const LabelTrack& predicted);

/// The segment label sequence of frame labels: one entry per maximal run of a
/// label, kUnlabelled runs skipped (MS-TCN's `get_labels_start_end_time` with
/// kUnlabelled as its only background class).
std::vector<int32_t> SegmentLabels(std::span<const int32_t> labels);

// Levenshtein distance between two label sequences: apprentice::Levenshtein
// (core/edit_distance.h).

/// Segmental edit score of one trial, in [0, 1]: 1 - Levenshtein(segment
/// label sequences) / max(lengths) (MS-TCN's `edit_score`, normalised to 1),
/// over the labelled frames. Both without segments -> 1.
/// @throws InvalidArgument if the lengths differ.
double EditScore(const LabelTrack& truth, const LabelTrack& predicted);

/// True/false positives and false negatives at an IoU threshold, over the
/// labelled frames (MS-TCN's `f_score`: each predicted segment, in order,
/// takes the true segment with the highest IoU among those of its label --
/// the first on ties, used or not; a true positive when that IoU >= threshold
/// and the true segment is not yet used, else a false positive; unused true
/// segments are false negatives).
struct OverlapCounts {
  int64_t true_positives = 0;
  int64_t false_positives = 0;
  int64_t false_negatives = 0;

  OverlapCounts& operator+=(const OverlapCounts& o) {
    true_positives += o.true_positives;
    false_positives += o.false_positives;
    false_negatives += o.false_negatives;
    return *this;
  }
  friend bool operator==(const OverlapCounts&, const OverlapCounts&) = default;
};
/// @throws InvalidArgument if the lengths differ or threshold  not in  (0, 1].
OverlapCounts CountOverlaps(const LabelTrack& truth, const LabelTrack& predicted, double threshold);
/// F1 = 2*tp / (2*tp + fp + fn) (= 2PR / (P + R)); 0 when the denominator is
/// 0 (no true and no predicted segment), as MS-TCN's `np.nan_to_num` gives.
double F1(const OverlapCounts& counts);

/// The IoU thresholds of F1@{10, 25, 50}.
inline constexpr std::array<double, 3> kOverlapThresholds = {0.10, 0.25, 0.50};

/// Per-class precision, recall and F1 over pooled labelled frames.
struct ClassScores {
  std::string label;
  int64_t support = 0;     ///< True frames of the class.
  int64_t predicted = 0;   ///< Frames predicted as the class.
  double precision = 0.0;  ///< 0 when nothing was predicted as the class.
  double recall = 0.0;     ///< 0 when the class has no true frame.
  double f1 = 0.0;         ///< 2PR / (P + R); 0 when P + R = 0.
};

/// The metrics of a set of held-out trials (all fractions in [0, 1]). With no
/// labelled frame at all every score is 0 (labelled_frames = 0 tells it).
struct SegmentationScores {
  int64_t trials = 0;  ///< Trials given, with or without labelled frames.
  /// Trials without a labelled frame: not scored, not in the edit mean.
  int64_t unlabelled_trials = 0;
  int64_t frames = 0;  ///< All frames of the trials (decoded).
  int64_t labelled_frames = 0;
  int64_t correct_frames = 0;   ///< Labelled frames predicted right.
  double frame_accuracy = 0.0;  ///< Pooled over all labelled frames.
  double edit_score = 0.0;      ///< Mean over the trials with labelled frames.
  double f1_10 = 0.0;           ///< From tp/fp/fn summed over trials.
  double f1_25 = 0.0;
  double f1_50 = 0.0;
  /// The summed tp/fp/fn at IoU 0.10, 0.25, 0.50 (kOverlapThresholds).
  std::array<OverlapCounts, 3> overlaps;
  int64_t true_segments = 0;           ///< Summed over the scored trials.
  int64_t predicted_segments = 0;      ///< Summed over the scored trials.
  std::vector<ClassScores> per_class;  ///< In vocabulary order.
  /// Frames, rows = true label, columns = predicted label (vocabulary order;
  /// a last column counts predictions of kUnlabelled).
  Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic> confusion;
};

/// Scores held-out trials: accuracy pooled over their labelled frames, edit
/// averaged over trials, F1 from tp/fp/fn summed over trials (as MS-TCN).
/// @throws InvalidArgument if a trial's tracks differ in length or hold ids
///   outside the vocabulary.
SegmentationScores ScoreSegmentation(std::span<const TrialPrediction> trials,
                                     const LabelVocabulary& vocabulary);

/// Whole-trial recognition: the fraction of the trials with a labelled frame
/// whose most frequent predicted label over their labelled frames is their
/// true label (ties to the lowest id) -- "which task is this trial" for a
/// top level that holds one label per trial (JIGSAWS: one task per trial).
/// std::nullopt when a trial's labelled frames hold more than one true label
/// (seed 000's recordings are sequences of activities, APPRH and RETRT among
/// them): "which label is this trial" has no answer there, and a majority
/// would only say which activity lasts longest. 0 with no labelled trial.
/// @throws InvalidArgument as ScoreSegmentation.
std::optional<double> MajorityLabelAccuracy(std::span<const TrialPrediction> trials,
                                            const LabelVocabulary& vocabulary);

/// Why MajorityLabelAccuracy gave no value, for reports and tables: "not
/// reported (trials hold several <level> labels)".
std::string NoTrialAccuracyReason(std::string_view level);

/// Mean of a fold-level score and its sample standard deviation (n - 1; 0
/// for one fold), as JIGSAWS papers report "mean +/- std over the LOUO folds".
struct MeanAndSpread {
  double mean = 0.0;
  double std = 0.0;
};
/// @throws InvalidArgument if `values` is empty.
MeanAndSpread MeanOverFolds(std::span<const double> values);

/// Isolated classification: one true and one predicted class per series.
/// A prediction may be kUnlabelled (rejected): wrong, counted in the last
/// confusion column. With no series every score is 0.
struct ClassificationScores {
  int64_t series = 0;
  int64_t correct = 0;
  double accuracy = 0.0;
  /// Mean recall over the classes with at least one true series
  /// (scikit-learn's balanced_accuracy_score).
  double balanced_accuracy = 0.0;
  std::vector<ClassScores> per_class;
  /// truth x predicted, vocabulary order, plus a last column for kUnlabelled.
  Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic> confusion;
};
/// @throws InvalidArgument if the sizes differ, a true id is outside the
///   vocabulary or a predicted one outside it and not kUnlabelled.
ClassificationScores ScoreClassification(std::span<const int32_t> truth,
                                         std::span<const int32_t> predicted,
                                         const LabelVocabulary& vocabulary);

}  // namespace apprentice::eval
