// SPDX-License-Identifier: Apache-2.0
#pragma once

// The steps of the seed-001 recogniser on one set of training trials
// (evaluation.h steps 2-3), private to src/recognition: the evaluation
// runner's svm-hmm folds (evaluation.cc) and FitSvmHmmRecognizer
// (svm_hmm_recognizer.cc) both run them, so a fold and a fit on the same
// training trials give the same SVM, decoder and labels. Training trials are
// addressed by their position p in the caller's list.

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "apprentice/classify/svm.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/time_series.h"
#include "apprentice/io/json.h"
#include "apprentice/recognition/segmentation_methods.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"

namespace apprentice::recognition::internal {

// The inner cross-validation groups of the training trials: the first
// candidate naming (subjects, then trials -- the repetitions, seed 000's one
// user -- then each demonstration alone) that gives at least two groups;
// names sorted, rank[p] = trial p's group, inner fold = rank mod folds,
// folds = min(grid folds, groups). Shared by the SVM's inner fits and the
// decoder selection, so both hold out the same trials.
struct InnerGroups {
  std::string by;                  // "subjects", "trials" or "demonstrations"
  std::vector<std::string> names;  // The group names, sorted.
  std::vector<int32_t> rank;       // Per training trial.
  int folds = 0;
  int32_t Fold(size_t p) const { return rank[p] % folds; }
};

// `candidates[c][p]`: trial p's group name under naming c (c = 0 subjects,
// 1 trials, 2 demonstrations; fewer namings are allowed).
// @throws InvalidArgument "WHAT: expected at least 2 training demonstrations ..."
InnerGroups MakeInnerGroups(const std::vector<std::vector<std::string>>& candidates, int grid_folds,
                            const std::string& what);

// The SVM's training set: every subsample-th frame of each training trial
// that is labelled, in trial order, its group the trial's rank (seed 001
// section 5: the SVM trains on a subsample; the baseline every 6th).
classify::SvmTrainingSet SvmTrainingSetOf(std::span<const FrameMatrix* const> x,
                                          std::span<const LabelTrack* const> truth,
                                          const InnerGroups& groups, int subsample,
                                          int32_t num_classes);

// The grid of a fold: `grid` with folds = the inner folds and the seed, no reporter.
classify::GridOptions FoldGridOptions(const classify::GridOptions& grid, const InnerGroups& groups,
                                      uint64_t seed);
// The final SVM's options: the grid's, with Platt probabilities.
classify::SvmOptions FinalSvmOptions(const classify::GridOptions& fold_grid);

// An SVM with Platt sigmoids on min(3, groups of `set`) grouped folds of its
// own frames (with a single group, alternate frames become the folds): the
// inner SVMs, and the final SVM of a fixed (C, gamma).
classify::Svm TrainSvmWithOwnPlatt(classify::SvmTrainingSet set,
                                   const classify::SvmParameters& parameters,
                                   const classify::SvmOptions& svm_options);

// The grid's table as result files record it.
io::Json GridTable(const classify::GridSearchResult& grid);

// The SVM's outputs on one trial.
FrameClassifierOutput Classify(const classify::Svm& svm, const FrameMatrix& x);

// Inner SVMs (evaluation.h step 3): for each inner fold k an SVM with `best`
// trained on the other folds' frames of `set` labels every frame of fold k's
// trials, so the HMM learns from outputs of SVMs that did not see them.
// Returns the outputs per training trial; `support_vectors` gets each SVM's count.
std::vector<FrameClassifierOutput> InnerSvmOutputs(const InnerGroups& groups,
                                                   const classify::SvmTrainingSet& set,
                                                   const classify::SvmParameters& best,
                                                   const classify::SvmOptions& svm_options,
                                                   std::span<const FrameMatrix* const> x,
                                                   io::Json& support_vectors);

// The decoder (evaluation.h step 3, seed 001 section 3.2): the fixed options
// or, unset, the choice of SelectClassifierHmm over the inner folds; then
// ClassifierHmm::Fit on the training trials' truth and inner outputs.
struct FittedDecoder {
  ClassifierHmm hmm;
  std::optional<io::Json> selection;      // SelectClassifierHmm's table when it chose.
  std::map<std::string, double> seconds;  // "hmm_selection" (when it chose), "hmm".
};
FittedDecoder FitDecoder(std::span<const LabelTrack> truth,
                         std::span<const FrameClassifierOutput> outputs, const InnerGroups& groups,
                         int32_t num_actions, const LabelVocabulary& vocabulary,
                         const std::optional<ClassifierHmmOptions>& fixed,
                         const DecoderSelectionOptions& selection);

}  // namespace apprentice::recognition::internal
