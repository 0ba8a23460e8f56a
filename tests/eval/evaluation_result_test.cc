// SPDX-License-Identifier: Apache-2.0
// Tests of the evaluation result file: the JSON holds the scores (exactly, as
// read back), every score is a fraction, same result -> same bytes, atomic
// writes leave no temporary file, and bad results are refused (the HTML
// report is tested in tests/report/evaluation_report_test.cc).

#include "apprentice/eval/evaluation_result.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/eval/protocol.h"
#include "apprentice/io/file.h"
#include "result_samples.h"

namespace apprentice::eval {
namespace {

using io::Json;
using samples::MakeClassificationResult;
using samples::MakeEmptySegmentationResult;
using samples::MakeSegmentationResult;

// Every member named like a score (or precision/recall/F1) is in [0, 1].
void ExpectFractions(const Json& j, const std::string& where, int* seen) {
  static const std::set<std::string> kScores = {
      "frame_accuracy", "edit_score", "f1_10",  "f1_25", "f1_50",
      "accuracy",       "precision",  "recall", "f1",    "balanced_accuracy"};
  if (j.is_object()) {
    for (const auto& [key, value] : j.items()) {
      if (kScores.contains(key) && value.is_number()) {
        ++*seen;
        EXPECT_GE(value.get<double>(), 0.0) << where << "/" << key;
        EXPECT_LE(value.get<double>(), 1.0) << where << "/" << key;
      }
      ExpectFractions(value, where + "/" + key, seen);
    }
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i)
      ExpectFractions(j[i], where + "/" + std::to_string(i), seen);
  }
}

std::vector<std::string> FilesIn(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(EvaluationResult, SegmentationJsonHoldsTheScores) {
  const SegmentationResult r = MakeSegmentationResult();
  const std::string text = io::DumpJson(ToJson(r));
  const Json j = Json::parse(text);
  EXPECT_EQ(j["format"], "apprentice-evaluation");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["kind"], "segmentation");
  EXPECT_EQ(j["method"], "svm-hmm");
  EXPECT_EQ(j["protocol"], "louo");
  EXPECT_EQ(j["level"], "gesture");
  EXPECT_EQ(j["labels"], Json::array({"G1", "G11", "G12"}));
  // Read back from the text: the very same doubles (shortest round-trip output).
  const Json& o = j["overall"];
  EXPECT_EQ(o["frame_accuracy"].get<double>(), r.overall.frame_accuracy);
  EXPECT_EQ(o["edit_score"].get<double>(), r.overall.edit_score);
  EXPECT_EQ(o["f1_10"].get<double>(), r.overall.f1_10);
  EXPECT_EQ(o["f1_25"].get<double>(), r.overall.f1_25);
  EXPECT_EQ(o["f1_50"].get<double>(), r.overall.f1_50);
  // Hand count: labelled frames 8 + 6 + 6 + 0 = 20, correct 7 + 4 + 5 = 16.
  EXPECT_EQ(o["labelled_frames"], 20);
  EXPECT_EQ(o["correct_frames"], 16);
  EXPECT_EQ(o["frame_accuracy"].get<double>(), 0.8);
  EXPECT_EQ(o["trials"], 4);
  EXPECT_EQ(o["unlabelled_trials"], 1);
  EXPECT_EQ(o["confusion"].size(), 3u);
  EXPECT_EQ(o["confusion"][0].size(), 4u);  // + the "no label" column
  EXPECT_EQ(o["confusion"][2][3], 1);       // C001's last frame
  EXPECT_EQ(o["overlaps"][2]["threshold"].get<double>(), 0.5);
  ASSERT_EQ(j["folds"].size(), 2u);
  EXPECT_EQ(j["folds"][1]["name"], "subject C");
  EXPECT_EQ(j["folds"][1]["test_ids"], Json::array({"C001", "C002"}));
  EXPECT_EQ(j["folds"][0]["details"]["gamma"].get<double>(), 0.0625);
  EXPECT_EQ(j["folds"][1]["seconds"]["svm"].get<double>(), 1.25);
  EXPECT_EQ(j["folds"][0]["scores"]["frame_accuracy"].get<double>(),
            r.folds[0].scores.frame_accuracy);
  // Fold summary: mean of the two folds' accuracies, 11/14 and 5/6.
  const double a = 11.0 / 14.0, b = 5.0 / 6.0;
  EXPECT_DOUBLE_EQ(j["fold_summary"]["frame_accuracy"]["mean"].get<double>(), (a + b) / 2);
  EXPECT_DOUBLE_EQ(j["fold_summary"]["frame_accuracy"]["std"].get<double>(),
                   std::abs(a - b) / std::sqrt(2.0));
  ASSERT_EQ(j["trials"].size(), 4u);
  EXPECT_EQ(j["trials"][2]["id"], "C001");
  EXPECT_EQ(j["trials"][2]["fold"], "subject C");
  EXPECT_EQ(j["trials"][2]["labelled_frames"], 6);
  EXPECT_EQ(j["seconds"]["total"].get<double>(), 3.5);
  EXPECT_EQ(j["provenance"]["seed"], 7);
  EXPECT_EQ(j["provenance"]["command_line"], r.provenance.command_line);
  int seen = 0;
  ExpectFractions(j, "", &seen);
  EXPECT_GT(seen, 50);
}

TEST(EvaluationResult, TwoLevelResultHoldsTheTopLevel) {
  const SegmentationResult r = samples::MakeTwoLevelResult();
  const Json j = Json::parse(io::DumpJson(ToJson(r)));
  ASSERT_TRUE(j.contains("top_level"));
  const Json& top = j["top_level"];
  EXPECT_EQ(top["level"], "task");
  EXPECT_EQ(top["labels"], Json::array({"Knot_Tying", "Suturing"}));
  // Hand count: labelled frames 10 + 6 + 6 = 22, correct 3 + 6 + 5 = 14.
  EXPECT_EQ(top["overall"]["labelled_frames"], 22);
  EXPECT_EQ(top["overall"]["correct_frames"], 14);
  // B002 and C001 right, B001 wrong, C002 not scored: 2 of 3.
  EXPECT_DOUBLE_EQ(top["trial_accuracy"].get<double>(), 2.0 / 3.0);
  ASSERT_EQ(top["folds"].size(), 2u);
  EXPECT_EQ(top["folds"][0]["name"], "subject B");
  EXPECT_EQ(top["folds"][0]["scores"]["correct_frames"], 9);
  EXPECT_EQ(top["fold_summary"]["folds"], 2);
  // Fold accuracies 9/16 and 5/6.
  EXPECT_DOUBLE_EQ(top["fold_summary"]["frame_accuracy"]["mean"].get<double>(),
                   (9.0 / 16.0 + 5.0 / 6.0) / 2);
  ASSERT_EQ(top["trials"].size(), 4u);
  EXPECT_EQ(top["trials"][0]["fold"], "subject B");
  EXPECT_DOUBLE_EQ(top["trials"][0]["frame_accuracy"].get<double>(), 0.3);
  int seen = 0;
  ExpectFractions(top, "/top_level", &seen);
  EXPECT_GT(seen, 20);
  // The one-level result has no top level.
  EXPECT_FALSE(ToJson(MakeSegmentationResult()).contains("top_level"));
}

TEST(EvaluationResult, TopLevelOfSeveralLabelsPerTrialHasNoTrialAccuracy) {
  const SegmentationResult r = samples::MakeMultiActivityResult();
  const Json j = Json::parse(io::DumpJson(ToJson(r)));
  const Json& top = j["top_level"];
  EXPECT_EQ(top["level"], "activity");
  EXPECT_FALSE(top.contains("trial_accuracy"));
  // The frame scores are there as ever: 9 + 6 + 5 = 20 of 22 labelled frames.
  EXPECT_EQ(top["overall"]["labelled_frames"], 22);
  EXPECT_EQ(top["overall"]["correct_frames"], 20);
  EXPECT_EQ(top["trials"].size(), 4u);
  // The single-label sample keeps its trial accuracy (the test above).
  EXPECT_TRUE(ToJson(samples::MakeTwoLevelResult())["top_level"].contains("trial_accuracy"));
}

TEST(EvaluationResult, RefusesATopLevelThatDoesNotMatch) {
  {
    SegmentationResult r = samples::MakeTwoLevelResult();
    r.top_level->fold_scores.pop_back();
    APPRENTICE_EXPECT_THROW_WITH(ToJson(r), InvalidArgument,
                                 "top level \"task\": expected scores for the 2 folds, found 1");
  }
  {
    SegmentationResult r = samples::MakeTwoLevelResult();
    std::swap(r.top_level->trials[0], r.top_level->trials[1]);
    APPRENTICE_EXPECT_THROW_WITH(ToJson(r), InvalidArgument,
                                 "top level \"task\": trial 0 is \"B002\", expected \"B001\"");
  }
  {
    SegmentationResult r = samples::MakeTwoLevelResult();
    r.top_level->trials.pop_back();
    APPRENTICE_EXPECT_THROW_WITH(ToJson(r), InvalidArgument,
                                 "expected the 4 held-out trials, found 3");
  }
}

TEST(EvaluationResult, ClassificationJsonHoldsTheScores) {
  const ClassificationResult r = MakeClassificationResult();
  const Json j = Json::parse(io::DumpJson(ToJson(r)));
  EXPECT_EQ(j["kind"], "classification");
  EXPECT_EQ(j["label_key"], "class");
  // 3 of 5 right; recalls walking 1/2, running 1, standing 1/2 -> balanced 2/3.
  EXPECT_EQ(j["overall"]["accuracy"].get<double>(), 0.6);
  EXPECT_EQ(j["overall"]["balanced_accuracy"].get<double>(), r.overall.balanced_accuracy);
  EXPECT_DOUBLE_EQ(r.overall.balanced_accuracy, 2.0 / 3.0);
  const Json& p = j["folds"][0]["predictions"];
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p[1]["id"], "s2");
  EXPECT_EQ(p[1]["truth"], "walking");
  EXPECT_EQ(p[1]["predicted"], "running");
  EXPECT_TRUE(p[4]["predicted"].is_null());
  EXPECT_EQ(j["fold_summary"]["accuracy"]["std"].get<double>(), 0.0);
  int seen = 0;
  ExpectFractions(j, "", &seen);
  EXPECT_GT(seen, 10);
}

TEST(EvaluationResult, SameResultSameBytes) {
  testing::TempDir dir;
  const SegmentationResult r = MakeSegmentationResult();
  WriteResultJson(dir / "a.json", r);
  WriteResultJson(dir / "b.json", MakeSegmentationResult());
  EXPECT_EQ(io::ReadInputFile(dir / "a.json"), io::ReadInputFile(dir / "b.json"));
  WriteResultJson(dir / "c.json", MakeClassificationResult());
  WriteResultJson(dir / "d.json", MakeClassificationResult());
  EXPECT_EQ(io::ReadInputFile(dir / "c.json"), io::ReadInputFile(dir / "d.json"));
  // Atomic writes: nothing but the results is left in the folder.
  EXPECT_EQ(FilesIn(dir.path()),
            (std::vector<std::string>{"a.json", "b.json", "c.json", "d.json"}));
  // Overwriting keeps one file.
  WriteResultJson(dir / "a.json", r);
  EXPECT_EQ(FilesIn(dir.path()).size(), 4u);
  EXPECT_THROW(WriteResultJson((dir / "missing") + "/x.json", r), IoError);
}

TEST(EvaluationResult, EmptyEvaluationHasNoFoldMeans) {
  const SegmentationResult r = MakeEmptySegmentationResult();
  EXPECT_FALSE(ToJson(r)["fold_summary"].contains("frame_accuracy"));
  EXPECT_EQ(FoldSummary(r.folds)["folds"], 0);
}

TEST(EvaluationResult, RefusesBadResults) {
  SegmentationResult r = MakeSegmentationResult();
  r.overall.edit_score = std::numeric_limits<double>::quiet_NaN();
  APPRENTICE_EXPECT_THROW_WITH(ToJson(r), InvalidArgument, "edit_score is nan");
  r = MakeSegmentationResult();
  r.seconds["svm"] = std::numeric_limits<double>::infinity();
  APPRENTICE_EXPECT_THROW_WITH(ToJson(r), InvalidArgument, "seconds of svm is inf");
  ClassificationResult c = MakeClassificationResult();
  c.folds[0].predicted.pop_back();
  APPRENTICE_EXPECT_THROW_WITH(ToJson(c), InvalidArgument,
                               "fold \"test split\": expected as many predictions and test ids "
                               "as true labels (5), found 4 predictions and 5 test ids");
  r = MakeSegmentationResult();
  r.folds[1].scores = SegmentationScores{};  // never scored
  APPRENTICE_EXPECT_THROW_WITH(ToJson(r), InvalidArgument,
                               "fold \"subject C\": expected a 3 × 4 confusion matrix");
  r = MakeSegmentationResult();
  r.vocabulary = LabelVocabulary({"G1", "G11"});
  APPRENTICE_EXPECT_THROW_WITH(ToJson(r), InvalidArgument, "overall scores: expected a 2 × 3");
  c = MakeClassificationResult();
  c.folds[0].truth[0] = 7;
  EXPECT_THROW(ToJson(c), InvalidArgument);
  testing::TempDir dir;
  EXPECT_THROW(WriteResultJson(dir / "r.json", c), InvalidArgument);
  EXPECT_TRUE(FilesIn(dir.path()).empty());
}

// The open-set members: CombineFolds scores each fold's answers and the
// pooled ones, the JSON writes them where metrics.md section 6 says, and a fold
// without answers (or with too few) is refused.
TEST(EvaluationResult, WritesOpenSetScores) {
  const ClassificationResult sample = MakeClassificationResult();
  ClassificationResult r = sample;
  r.folds.clear();
  r.open_set = OpenSetResult{.held_out = 1, .rule = "per-model-quantile:0.05"};
  ClassificationFold f = sample.folds[0];
  // "standing" (2) held out: s4 and s5 unknown. Answers: s1 right and
  // accepted, s2 wrong class, s3 right but rejected, s4 rejected, s5 accepted.
  f.open_set = OpenSetFold{
      .unknown_classes = {2},
      .answers = {
          {0, 1.5, true}, {1, 0.5, true}, {1, -0.5, false}, {0, -1.0, false}, {1, 0.25, true}}};
  f.predicted = {0, 1, kUnlabelled, kUnlabelled, 1};
  const ClassificationFold kept = f;
  CombineFolds({f}, r);
  const Json j = ToJson(r);
  const Json& o = j["overall"];
  // Known scores 1.5, 0.5, -0.5 against unknown -1.0, 0.25: 5 of 6 pairs ordered.
  EXPECT_DOUBLE_EQ(o["auroc"].get<double>(), 5.0 / 6.0);
  EXPECT_EQ(o["rejection_threshold_rule"], "per-model-quantile:0.05");
  EXPECT_DOUBLE_EQ(o["operating_point_accuracy"].get<double>(), 2.0 / 5.0);  // s1, s4
  EXPECT_EQ(o["open_set"]["held_out"], 1);
  EXPECT_EQ(o["open_set"]["known"], 3);
  EXPECT_TRUE(o["open_set"]["roc"][0]["threshold"].is_null());
  EXPECT_EQ(j["folds"][0]["open_set"]["unknown_classes"], Json::array({"standing"}));
  EXPECT_EQ(j["folds"][0]["predictions"][2]["best_class"], "running");
  EXPECT_EQ(j["folds"][0]["predictions"][2]["accepted"], false);
  EXPECT_TRUE(j["folds"][0]["predictions"][2]["predicted"].is_null());
  EXPECT_EQ(j["fold_summary"]["auroc_folds"], 1);
  // The closed-set file has none of it.
  EXPECT_FALSE(ToJson(sample)["overall"].contains("auroc"));

  ClassificationResult bad = r;
  bad.folds[0].open_set->answers.pop_back();
  APPRENTICE_EXPECT_THROW_WITH(
      ToJson(bad), InvalidArgument,
      "fold \"test split\": expected as many open-set answers as true labels (5), found 4");
  ClassificationResult missing = sample;
  missing.folds.clear();
  missing.open_set = OpenSetResult{.held_out = 1, .rule = "r"};
  ClassificationFold without = kept;
  without.open_set.reset();
  APPRENTICE_EXPECT_THROW_WITH(CombineFolds({without}, missing), InvalidArgument,
                               "expected open-set answers in an open-set run");
}

}  // namespace
}  // namespace apprentice::eval
