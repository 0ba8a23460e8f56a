// SPDX-License-Identifier: Apache-2.0
// Tests of SelectPerFold (src/eval/fold_selection.cc): on result files written
// by the real writer (eval::ToJson), the fold of largest inner score is taken
// and the pooled scores equal ScoreSegmentation over the chosen folds' trials
// (the reference); mismatched or unsuitable inputs fail at their JSON pointer.

#include "apprentice/eval/fold_selection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "../test_util.h"
#include "apprentice/core/error.h"
#include "apprentice/eval/evaluation_result.h"
#include "result_samples.h"

namespace apprentice::eval {
namespace {

using io::Json;

LabelTrack Track(std::vector<int32_t> labels) { return LabelTrack(std::move(labels)); }

// Two folds of two trials; `predicted` per trial; each fold's inner selection
// table holds two candidates whose best score is `inner[f]`.
SegmentationResult MakeResult(const std::vector<std::vector<int32_t>>& predicted,
                              const std::vector<double>& inner, const std::string& dataset) {
  const std::vector<std::vector<int32_t>> truth = {
      {-1, 0, 0, 0, 1, 1, 1, 2, 2, -1}, {0, 0, 1, 1, 1, 2}, {0, 0, 0, 2, 2, 2}, {1, 1, 1, 0}};
  SegmentationResult r;
  r.dataset = dataset;
  r.method = "svm-hmm";
  r.protocol = "louo";
  r.level = "gesture";
  r.vocabulary = LabelVocabulary({"G1", "G2", "G3"});
  const std::vector<std::string> ids = {"B001", "B002", "C001", "C002"};
  for (size_t i = 0; i < ids.size(); ++i) {
    r.trials.push_back({ids[i], Track(truth[i]), Track(predicted[i])});
  }
  for (int f = 0; f < 2; ++f) {
    SegmentationFold fold;
    fold.name = f == 0 ? "subject B" : "subject C";
    fold.test_ids = {ids[2 * f], ids[2 * f + 1]};
    fold.scores = ScoreSegmentation(std::span(r.trials).subspan(2 * f, 2), r.vocabulary);
    fold.details = {
        {"hmm_selection",
         {{"candidates", Json::array({{{"score", inner[f] - 0.25}}, {{"score", inner[f]}}})}}}};
    r.folds.push_back(std::move(fold));
  }
  r.overall = ScoreSegmentation(r.trials, r.vocabulary);
  return r;
}

struct Parsed {
  std::vector<io::JsonDocument> docs;
  std::vector<io::JsonValue> roots;
};

Parsed Parse(const std::vector<Json>& jsons) {
  Parsed p;
  for (size_t i = 0; i < jsons.size(); ++i) {
    p.docs.push_back(io::ParseJson(jsons[i].dump(), "e" + std::to_string(i) + ".json"));
  }
  for (const auto& d : p.docs) p.roots.push_back(d.root());
  return p;
}

const std::vector<std::vector<int32_t>> kGood = {
    {0, 0, 0, 0, 1, 1, 1, 2, 2, 2}, {0, 0, 1, 1, 1, 2}, {0, 0, 0, 2, 2, 2}, {1, 1, 0, 0}};
const std::vector<std::vector<int32_t>> kNoisy = {
    {0, 1, 0, 1, 1, 0, 1, 2, 0, 2}, {0, 2, 1, 1, 0, 2}, {0, 0, 2, 2, 0, 2}, {1, 0, 1, 0}};

TEST(SelectPerFold, TakesTheFoldOfLargestInnerScoreAndPoolsItsTrials) {
  // Fold B: the noisy evaluation scored better inside (1.6 > 1.5); fold C: the good one.
  const SegmentationResult good = MakeResult(kGood, {1.5, 1.7}, "kt");
  const SegmentationResult noisy = MakeResult(kNoisy, {1.6, 1.2}, "kt");
  const Parsed p = Parse({ToJson(good), ToJson(noisy)});
  const FoldSelection s = SelectPerFold(p.roots);
  ASSERT_EQ(s.folds.size(), 2u);
  EXPECT_EQ(s.folds[0].fold, "subject B");
  EXPECT_EQ(s.folds[0].chosen, 1u);
  EXPECT_EQ(s.folds[1].chosen, 0u);
  EXPECT_EQ(s.folds[0].inner_scores, (std::vector<double>{1.5, 1.6}));
  // Reference: the metrics library on the chosen folds' trials directly.
  const std::vector<TrialPrediction> chosen = {noisy.trials[0], noisy.trials[1], good.trials[2],
                                               good.trials[3]};
  const SegmentationScores ref = ScoreSegmentation(chosen, good.vocabulary);
  EXPECT_EQ(s.overall.trials, 4);
  EXPECT_EQ(s.overall.labelled_frames, ref.labelled_frames);
  EXPECT_EQ(s.overall.correct_frames, ref.correct_frames);
  EXPECT_EQ(s.overall.frame_accuracy, ref.frame_accuracy);
  EXPECT_NEAR(s.overall.edit_score, ref.edit_score, 1e-12);
  EXPECT_EQ(s.overall.overlaps, ref.overlaps);
  EXPECT_EQ(s.overall.f1_10, ref.f1_10);
  EXPECT_EQ(s.overall.f1_25, ref.f1_25);
  EXPECT_EQ(s.overall.f1_50, ref.f1_50);
  EXPECT_NE(ref.frame_accuracy, good.overall.frame_accuracy);  // the choice mattered
}

TEST(SelectPerFold, OneEvaluationGivesItsOwnOverallAndTiesKeepTheFirst) {
  const SegmentationResult good = MakeResult(kGood, {1.5, 1.7}, "kt");
  const SegmentationResult noisy = MakeResult(kNoisy, {1.5, 1.7}, "kt");
  const Parsed one = Parse({ToJson(noisy)});
  const FoldSelection s = SelectPerFold(one.roots);
  EXPECT_EQ(s.overall.frame_accuracy, noisy.overall.frame_accuracy);
  EXPECT_NEAR(s.overall.edit_score, noisy.overall.edit_score, 1e-12);
  EXPECT_EQ(s.overall.f1_25, noisy.overall.f1_25);
  const Parsed tie = Parse({ToJson(good), ToJson(noisy)});
  for (const auto& f : SelectPerFold(tie.roots).folds) EXPECT_EQ(f.chosen, 0u);
}

TEST(SelectPerFold, RefusesEvaluationsThatDoNotMatchOrHaveNoInnerScore) {
  const Json a = ToJson(MakeResult(kGood, {1.5, 1.7}, "kt"));
  {
    const Parsed p = Parse({a, ToJson(MakeResult(kNoisy, {1.5, 1.7}, "np"))});
    APPRENTICE_EXPECT_THROW_WITH(SelectPerFold(p.roots), InputError,
                                 "e1.json:/dataset: expected the dataset \"kt\"");
  }
  {
    Json b = a;
    b["folds"][1]["test_ids"] = Json::array({"C001"});
    const Parsed p = Parse({a, b});
    APPRENTICE_EXPECT_THROW_WITH(SelectPerFold(p.roots), InputError,
                                 "e1.json:/folds/1/test_ids: expected the held-out trials");
  }
  {
    Json b = a;
    b["folds"].erase(1);
    const Parsed p = Parse({a, b});
    EXPECT_THROW(SelectPerFold(p.roots), InputError);
  }
  {
    Json b = a;
    b["folds"][0]["details"] = Json::object();
    const Parsed p = Parse({a, b});
    APPRENTICE_EXPECT_THROW_WITH(SelectPerFold(p.roots), InputError,
                                 "e1.json:/folds/0/details: expected an \"hmm_selection\" table");
  }
  {
    Json b = a;
    b["kind"] = "classification";
    const Parsed p = Parse({b});
    APPRENTICE_EXPECT_THROW_WITH(SelectPerFold(p.roots), InputError,
                                 "expected a \"segmentation\" evaluation");
  }
  {
    Json b = a;
    b["folds"][0]["scores"]["correct_frames"] = 1000;  // more than labelled
    const Parsed p = Parse({b});
    APPRENTICE_EXPECT_THROW_WITH(SelectPerFold(p.roots), InputError,
                                 "e0.json:/folds/0/scores/correct_frames");
  }
  {
    Json b = a;
    b["trials"][0]["edit_score"] = 1.5;
    const Parsed p = Parse({b});
    APPRENTICE_EXPECT_THROW_WITH(SelectPerFold(p.roots), InputError,
                                 "e0.json:/trials/0/edit_score: expected a fraction in [0, 1]");
  }
  APPRENTICE_EXPECT_THROW_WITH(SelectPerFold({}), InvalidArgument, "at least one evaluation");
}

TEST(SpreadOverRuns, SpreadsTrialAccuracyOnlyWhenEveryRunHasIt) {
  auto metrics = [](const RunSpread& s) {
    std::vector<std::string> out;
    for (const ScoreSpread& r : s.scores) out.push_back(r.level + " " + r.metric);
    return out;
  };
  const Json one = ToJson(samples::MakeTwoLevelResult());
  const Parsed single = Parse({one, one});
  const std::vector<std::string> with = metrics(SpreadOverRuns(single.roots));
  EXPECT_NE(std::find(with.begin(), with.end(), "task trial_accuracy"), with.end());
  // Trials of several activities: no trial_accuracy in the files, none spread;
  // the frame scores of the top level are.
  const Json several = ToJson(samples::MakeMultiActivityResult());
  const Parsed multi = Parse({several, several});
  const std::vector<std::string> without = metrics(SpreadOverRuns(multi.roots));
  EXPECT_EQ(std::find(without.begin(), without.end(), "activity trial_accuracy"), without.end());
  EXPECT_NE(std::find(without.begin(), without.end(), "activity frame_accuracy"), without.end());
}

}  // namespace
}  // namespace apprentice::eval
