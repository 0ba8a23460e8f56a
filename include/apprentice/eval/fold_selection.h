// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Nested choice among several evaluations of the same folds: for every fold,
/// the evaluation whose decoder scored best on that fold's *training* subjects
/// (its inner cross-validation, `folds[].details.hmm_selection` of a bare
/// `svm-hmm` result) is taken, and the chosen folds' held-out scores are
/// pooled as EvaluateSegmentation pools them. So a choice among feature
/// configurations can be reported without looking at the test folds
/// (`apprentice results select`, docs/results.md section 1). SpreadOverRuns
/// summarises repeated runs of one evaluation (`apprentice results spread`).
///
/// @code
///   const io::JsonDocument a = io::ReadJsonFile("np-default.json"), b = ...;
///   const std::vector<io::JsonValue> inputs = {a.root(), b.root()};
///   const eval::FoldSelection s = eval::SelectPerFold(inputs);
///   // s.folds[i].chosen: index into inputs; s.overall: pooled scores.
/// @endcode

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/io/json.h"

namespace apprentice::eval {

/// One fold's choice.
struct FoldChoice {
  std::string fold;                  ///< The fold's name ("subject B").
  size_t chosen = 0;                 ///< Index of the chosen evaluation.
  std::vector<double> inner_scores;  ///< Per evaluation: its best inner candidate's score.
};

/// The pooled scores of the chosen folds (fractions in [0, 1]); per-class
/// scores and confusion matrices are not in the result files' trial records,
/// so they are not pooled.
struct PooledScores {
  int64_t trials = 0;  ///< Held-out trials with labelled frames.
  int64_t labelled_frames = 0;
  int64_t correct_frames = 0;
  double frame_accuracy = 0.0;            ///< Sigma correct / Sigma labelled over the chosen folds.
  double edit_score = 0.0;                ///< Mean over the chosen folds' labelled trials.
  std::array<OverlapCounts, 3> overlaps;  ///< Summed at kOverlapThresholds.
  double f1_10 = 0.0, f1_25 = 0.0, f1_50 = 0.0;
};

struct FoldSelection {
  std::vector<FoldChoice> folds;  ///< In the evaluations' fold order.
  PooledScores overall;
};

/// Chooses per fold the evaluation of largest inner score (the maximum of its
/// `hmm_selection.candidates[].score`; a tie keeps the earlier evaluation).
/// @throws InputError (at the offending file and JSON pointer) unless every
///   input is a segmentation result ("apprentice-evaluation", kind
///   "segmentation") of the same dataset, protocol and level with the same
///   folds (names and held-out ids, in order), and every fold carries an
///   `hmm_selection` table (a bare `svm-hmm` run). InvalidArgument for fewer
///   than one input.
FoldSelection SelectPerFold(std::span<const io::JsonValue> evaluations);

/// One score over several runs of the same evaluation (e.g. seed 000 section
/// 9.1: ten random training sets per rate): its mean, sample std, min, max.
struct ScoreSpread {
  std::string level;   ///< The result's level or its top level.
  std::string metric;  ///< "frame_accuracy", ..., "trial_accuracy" (top level).
  MeanAndSpread spread;
  double min = 0.0, max = 0.0;
};
struct RunSpread {
  size_t runs = 0;
  std::vector<ScoreSpread> scores;  ///< The level's headline scores, then the top level's.
};
/// The spread of the overall scores of `evaluations` (`apprentice results
/// spread`). @throws InputError (at the file and JSON pointer) unless every
///   input is a segmentation result of the same dataset, method, protocol and
///   level, and either all or none has a top level (of the same name).
///   InvalidArgument for no input.
RunSpread SpreadOverRuns(std::span<const io::JsonValue> evaluations);

}  // namespace apprentice::eval
