// SPDX-License-Identifier: Apache-2.0
// Sample evaluation results shared by the tests of the result file
// (tests/eval) and of its HTML report (tests/report).
#pragma once

#include <span>
#include <utility>
#include <vector>

#include "apprentice/eval/evaluation_result.h"

namespace apprentice::eval::samples {

inline LabelTrack Track(std::vector<int32_t> labels) { return LabelTrack(std::move(labels)); }

// Two folds of two trials over gestures G1-G3.
inline SegmentationResult MakeSegmentationResult() {
  SegmentationResult r;
  r.dataset = "jigsaws-knot_tying";
  r.method = "svm-hmm";
  r.configuration = {{"subsample", 6}, {"c", io::Json::array({1, 10, 100})}};
  r.protocol = "louo";
  r.level = "gesture";
  r.vocabulary = LabelVocabulary({"G1", "G11", "G12"});
  r.trials = {
      {"B001", Track({-1, 0, 0, 0, 1, 1, 1, 2, 2, -1}), Track({0, 0, 0, 1, 1, 1, 1, 2, 2, 2})},
      {"B002", Track({0, 0, 1, 1, 1, 2}), Track({0, 1, 1, 0, 1, 2})},
      {"C001", Track({0, 0, 0, 2, 2, 2}), Track({0, 0, 0, 2, 2, -1})},
      {"C002", Track({-1, -1, -1}), Track({0, 0, 0})},
  };
  for (int f = 0; f < 2; ++f) {
    SegmentationFold fold;
    fold.name = f == 0 ? "subject B" : "subject C";
    fold.test_ids = {r.trials[2 * f].id, r.trials[2 * f + 1].id};
    fold.scores = ScoreSegmentation(std::span(r.trials).subspan(2 * f, 2), r.vocabulary);
    fold.details = {{"c", 10}, {"gamma", 0.0625}};
    fold.seconds = {{"grid_search", 1.5}, {"svm", 0.25 + f}};
    r.folds.push_back(std::move(fold));
  }
  r.overall = ScoreSegmentation(r.trials, r.vocabulary);
  r.seconds = {{"total", 3.5}};
  r.provenance = {.apprentice_version = "0.1.0",
                  .git_commit = "abc123",
                  .command_line = "apprentice eval data --method svm-hmm --protocol louo",
                  .seed = 7,
                  .threads = 2,
                  .cpu = "test cpu",
                  .build_flags = "-O3"};
  return r;
}

// MakeSegmentationResult with a top level "task" (two tasks) decoded with
// the gestures, as a two-level method (hhmm) gives it.
inline SegmentationResult MakeTwoLevelResult() {
  SegmentationResult r = MakeSegmentationResult();
  r.method = "hhmm";
  SegmentationLevelResult top;
  top.level = "task";
  top.vocabulary = LabelVocabulary({"Knot_Tying", "Suturing"});
  // B001: all Knot_Tying, predicted mostly Suturing (trial wrong); B002 right;
  // C001: Suturing, right but for one frame; C002 has no labelled frame.
  top.trials = {
      {"B001", Track({0, 0, 0, 0, 0, 0, 0, 0, 0, 0}), Track({0, 0, 0, 1, 1, 1, 1, 1, 1, 1})},
      {"B002", Track({0, 0, 0, 0, 0, 0}), Track({0, 0, 0, 0, 0, 0})},
      {"C001", Track({1, 1, 1, 1, 1, 1}), Track({0, 1, 1, 1, 1, 1})},
      {"C002", Track({-1, -1, -1}), Track({1, 1, 1})},
  };
  for (int f = 0; f < 2; ++f) {
    top.fold_scores.push_back(
        ScoreSegmentation(std::span(top.trials).subspan(2 * f, 2), top.vocabulary));
  }
  top.overall = ScoreSegmentation(top.trials, top.vocabulary);
  r.top_level = std::move(top);
  return r;
}

// The two-level result with a top level like seed 000's: each trial a
// sequence of activities (APPRH, then POUR or DRINK, then RETRT), so no
// trial has one top label and trial accuracy is not reported.
inline SegmentationResult MakeMultiActivityResult() {
  SegmentationResult r = MakeTwoLevelResult();
  SegmentationLevelResult& top = *r.top_level;
  top.level = "activity";
  top.vocabulary = LabelVocabulary({"APPRH", "POUR", "DRINK", "RETRT"});
  top.trials = {
      {"B001", Track({0, 0, 1, 1, 1, 1, 1, 1, 3, 3}), Track({0, 0, 0, 1, 1, 1, 1, 1, 3, 3})},
      {"B002", Track({1, 1, 1, 1, 1, 1}), Track({1, 1, 1, 1, 1, 1})},
      {"C001", Track({0, 2, 2, 2, 2, 3}), Track({0, 2, 2, 2, 3, 3})},
      {"C002", Track({-1, -1, -1}), Track({1, 1, 1})},
  };
  top.fold_scores.clear();
  for (int f = 0; f < 2; ++f) {
    top.fold_scores.push_back(
        ScoreSegmentation(std::span(top.trials).subspan(2 * f, 2), top.vocabulary));
  }
  top.overall = ScoreSegmentation(top.trials, top.vocabulary);
  return r;
}

inline ClassificationResult MakeClassificationResult() {
  ClassificationResult r;
  r.dataset = "basic_motions";
  r.method = "svm";
  r.protocol = "split";
  r.label_key = "class";
  r.vocabulary = LabelVocabulary({"walking", "running", "standing"});
  ClassificationFold fold;
  fold.name = "test split";
  fold.test_ids = {"s1", "s2", "s3", "s4", "s5"};
  fold.truth = {0, 0, 1, 2, 2};
  fold.predicted = {0, 1, 1, 2, kUnlabelled};
  fold.scores = ScoreClassification(fold.truth, fold.predicted, r.vocabulary);
  r.overall = fold.scores;
  r.folds.push_back(fold);
  r.seconds = {{"total", 0.5}};
  r.provenance.apprentice_version = "0.1.0";
  return r;
}

// An evaluation without folds or trials.
inline SegmentationResult MakeEmptySegmentationResult() {
  SegmentationResult r;
  r.dataset = "d";
  r.method = "svm";
  r.protocol = "louo";
  r.vocabulary = LabelVocabulary({"a"});
  r.overall = ScoreSegmentation({}, r.vocabulary);
  return r;
}

}  // namespace apprentice::eval::samples
