// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The result of an evaluation run (`apprentice eval`): method, protocol,
/// per-fold and overall scores, timings and provenance; written as a JSON
/// result file (schema in docs/schemas/evaluation-result.schema.json and
/// docs/metrics.md), atomically (temporary file + rename). The HTML report of a
/// result is report/evaluation_report.h's.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "apprentice/core/labels.h"
#include "apprentice/core/provenance.h"
#include "apprentice/eval/roc.h"
#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/io/json.h"

namespace apprentice::eval {

/// One fold of a segmentation (per-frame recognition) evaluation.
struct SegmentationFold {
  std::string name;                   ///< "subject B", "trial 2", "fold 3".
  std::vector<std::string> test_ids;  ///< Held-out demonstrations.
  SegmentationScores scores;          ///< Over this fold's held-out trials.
  /// Method-specific choices made on the training folds (e.g. {"c": 10, "gamma": 0.02}).
  io::Json details = io::Json::object();
  std::map<std::string, double>
      seconds;  ///< Where the time went ("grid_search", "svm", "hmm", "decode").
};

/// The scores of a second label level decoded together with the first: the
/// top level of a hierarchical model (seed 000: the activities above the
/// primitives; a JIGSAWS trial's task above its gestures).
struct SegmentationLevelResult {
  std::string level;  ///< E.g. "task".
  LabelVocabulary vocabulary;
  /// One per fold of the result, in the same order.
  std::vector<SegmentationScores> fold_scores;
  SegmentationScores overall;  ///< Pooled over all held-out trials of all folds.
  /// Every held-out trial, in the order of SegmentationResult::trials.
  std::vector<TrialPrediction> trials;
};

/// A whole segmentation evaluation.
struct SegmentationResult {
  std::string dataset;                          ///< Dataset name.
  std::string method;                           ///< "svm-hmm", "svm", "hmm-network", ...
  io::Json configuration = io::Json::object();  ///< Every option that decided the result.
  std::string protocol;                         ///< "louo", "loso", "kfold:5".
  std::string level;                            ///< Label level, e.g. "gesture".
  LabelVocabulary vocabulary;
  std::vector<SegmentationFold> folds;
  SegmentationScores overall;           ///< Pooled over all held-out trials of all folds.
  std::vector<TrialPrediction> trials;  ///< Every held-out trial, in dataset order.
  /// The top level's scores, for methods that decode two levels (hhmm).
  std::optional<SegmentationLevelResult> top_level;
  std::map<std::string, double> seconds;  ///< Totals (wall clock), "total" included.
  Provenance provenance;
};

/// The open-set part of one classification fold (`eval --open-set K`):
/// classes held out of its training set, and per test series (in the order
/// of ClassificationFold::truth) the method's answer.
struct OpenSetFold {
  std::vector<int32_t> unknown_classes;  ///< Held out of training, ascending ids.
  std::vector<OpenSetAnswer> answers;
  OpenSetScores scores;  ///< Of this fold's answers (CombineFolds fills it).
};

/// One fold of an isolated (one label per series) classification evaluation.
struct ClassificationFold {
  std::string name;
  std::vector<std::string> test_ids;
  std::vector<int32_t> truth;
  /// The answers; in an open-set run a rejected series is kUnlabelled (the
  /// confusion's last column), an accepted one its best class.
  std::vector<int32_t> predicted;
  ClassificationScores scores;
  io::Json details = io::Json::object();
  std::map<std::string, double> seconds;
  std::optional<OpenSetFold> open_set;  ///< Set in open-set runs only.
};

/// The open-set summary of a classification evaluation.
struct OpenSetResult {
  int32_t held_out = 0;  ///< K: classes held out of each fold's training.
  /// The rejection rule's name (result file "rejection_threshold_rule"),
  /// e.g. "per-model-quantile:0.05".
  std::string rule;
  /// Pooled over the folds' answers (knownness scores are relative to each
  /// fold's own threshold, so they are comparable across folds).
  OpenSetScores overall;
};

/// A whole isolated-classification evaluation ("split" protocol = the
/// archive's train/test split; "kfold:5" stratified).
struct ClassificationResult {
  std::string dataset;
  std::string method;
  io::Json configuration = io::Json::object();
  std::string protocol;
  std::string label_key;  ///< Metadata key or level holding the class, e.g. "class".
  LabelVocabulary vocabulary;
  std::vector<ClassificationFold> folds;
  ClassificationScores overall;  ///< Pooled over folds.
  std::map<std::string, double> seconds;
  Provenance provenance;
  std::optional<OpenSetResult> open_set;  ///< Set in open-set runs only.
};

/// A headline score of segmentation scores: its key in the result file, its
/// title in a table, and the member holding it.
struct SegmentationMetric {
  const char* key;
  const char* title;
  double SegmentationScores::*member;
};

/// The headline segmentation scores, in the order of the result file.
inline constexpr SegmentationMetric kSegmentationMetrics[] = {
    {"frame_accuracy", "frame accuracy", &SegmentationScores::frame_accuracy},
    {"edit_score", "edit score", &SegmentationScores::edit_score},
    {"f1_10", "F1@10", &SegmentationScores::f1_10},
    {"f1_25", "F1@25", &SegmentationScores::f1_25},
    {"f1_50", "F1@50", &SegmentationScores::f1_50},
};

/// JSON of a result: {"format": "apprentice-evaluation", "version": 1,
/// "kind": "segmentation"|"classification", "dataset", "method", "protocol",
/// "configuration", "folds": [...], "overall": {"frame_accuracy", "edit_score",
/// "f1_10", "f1_25", "f1_50", ...}, "seconds", "provenance"}. All scores are
/// fractions in [0, 1]. Deterministic: same result -> same bytes. Also
/// "labels", "fold_summary" (mean and sample std over the folds with scored
/// frames or series) and, for segmentation, "trials" (per-trial scores, no
/// frame labels). Numbers are written as io::DumpJson writes them (shortest
/// text that reads back to the same double). With a top level, "top_level":
/// {"level", "labels", "overall", "trial_accuracy", "fold_summary", "folds":
/// [{"name", "scores"}], "trials": [...]} with the same metrics for it;
/// "trial_accuracy" only when every scored trial holds one top label
/// (MajorityLabelAccuracy).
/// @throws InvalidArgument for a non-finite score or time, a fold whose
///   test_ids and predictions differ in count, scores whose confusion matrix
///   is not K x (K + 1) for the vocabulary (never scored), or label ids outside the
///   vocabulary; or a top level whose folds or trials do not match the result's.
io::Json ToJson(const SegmentationResult& result);
io::Json ToJson(const ClassificationResult& result);

/// The value of "format" in result files.
inline constexpr char kEvaluationFormat[] = "apprentice-evaluation";
inline constexpr int kEvaluationVersion = 1;

/// The header check of every reader of result files (`results table`,
/// `results select`): "format" must be kEvaluationFormat and "version" at
/// most kEvaluationVersion (io::CheckFormatHeader); returns the version.
/// @throws InputError at /format or /version.
int64_t CheckEvaluationHeader(const io::JsonValue& root);

/// Writes the JSON result file atomically.
void WriteResultJson(const std::string& path, const SegmentationResult& result);
void WriteResultJson(const std::string& path, const ClassificationResult& result);

/// The "fold_summary" of a result file: {"folds": number of folds that scored
/// something (labelled frames, or series), and per headline metric {"mean",
/// "std"} over those folds (sample standard deviation; the metric is absent
/// when no fold scored).
/// @throws InvalidArgument for a non-finite score.
io::Json FoldSummary(const std::vector<SegmentationFold>& folds);
io::Json FoldSummary(const std::vector<ClassificationFold>& folds);

/// The JSON of one set of scores, as in the result file's "overall" and
/// "folds[i].scores" (the confusion's columns are the vocabulary's labels,
/// then predictions of kUnlabelled).
/// @throws InvalidArgument for a non-finite score.
io::Json ScoresToJson(const SegmentationScores& scores);
io::Json ScoresToJson(const ClassificationScores& scores);

}  // namespace apprentice::eval
