// SPDX-License-Identifier: Apache-2.0
// Tests of the evaluation result file and report: the JSON holds the scores
// (exactly, as read back), every score is a fraction, same result → same
// bytes, atomic writes leave no temporary file, the HTML report has its
// sections, is balanced and self-contained, and bad results are refused.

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
#include "apprentice/io/file.h"
#include "html_check.h"

namespace apprentice::eval {
namespace {

using html_check::BalanceError;
using io::Json;

LabelTrack Track(std::vector<int32_t> labels) { return LabelTrack(std::move(labels)); }

// Two folds of two trials over gestures G1–G3.
SegmentationResult MakeSegmentationResult() {
  SegmentationResult r;
  r.dataset = "jigsaws-knot_tying";
  r.method = "svm-hmm";
  r.configuration = {{"subsample", 6}, {"c", Json::array({1, 10, 100})}};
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

ClassificationResult MakeClassificationResult() {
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

TEST(EvaluationResult, ClassificationJsonHoldsTheScores) {
  const ClassificationResult r = MakeClassificationResult();
  const Json j = Json::parse(io::DumpJson(ToJson(r)));
  EXPECT_EQ(j["kind"], "classification");
  EXPECT_EQ(j["label_key"], "class");
  // 3 of 5 right; recalls walking 1/2, running 1, standing 1/2 → balanced 2/3.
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
  WriteReport(dir / "a.html", r);
  WriteReport(dir / "b.html", MakeSegmentationResult());
  EXPECT_EQ(io::ReadInputFile(dir / "a.html"), io::ReadInputFile(dir / "b.html"));
  WriteResultJson(dir / "c.json", MakeClassificationResult());
  WriteResultJson(dir / "d.json", MakeClassificationResult());
  EXPECT_EQ(io::ReadInputFile(dir / "c.json"), io::ReadInputFile(dir / "d.json"));
  WriteReport(dir / "c.html", MakeClassificationResult());
  // Atomic writes: nothing but the results is left in the folder.
  EXPECT_EQ(FilesIn(dir.path()), (std::vector<std::string>{"a.html", "a.json", "b.html", "b.json",
                                                           "c.html", "c.json", "d.json"}));
  // Overwriting keeps one file.
  WriteResultJson(dir / "a.json", r);
  EXPECT_EQ(FilesIn(dir.path()).size(), 7u);
  EXPECT_THROW(WriteResultJson((dir / "missing") + "/x.json", r), IoError);
}

TEST(EvaluationResult, SegmentationReportHasItsSections) {
  SegmentationResult r = MakeSegmentationResult();
  r.folds[1].details["hmm_selection"] = {
      {"chosen",
       {{"emission_weight", 0.05}, {"decode", "posterior"}, {"transition_pseudo_count", 0}}}};
  const std::string html = ReportHtml(r, "B002");
  // The per-fold "chosen" column: the SVM's (C, γ) and a selected decoder.
  EXPECT_NE(html.find("C 10, γ 0.0625"), std::string::npos);
  EXPECT_NE(html.find("C 10, γ 0.0625; decoder posterior, weight 0.05, pseudo-count 0"),
            std::string::npos);
  EXPECT_EQ(BalanceError(html), "");
  EXPECT_NE(html.find("<title>svm-hmm on jigsaws-knot_tying, louo</title>"), std::string::npos);
  for (const char* heading :
       {">Overall</h2>", ">Per fold</h2>", ">Per class</h2>", ">Confusion matrix</h2>",
        ">Timeline of one trial</h2>", ">Timings</h2>", ">Configuration and provenance</h2>"}) {
    EXPECT_NE(html.find(heading), std::string::npos) << heading;
  }
  EXPECT_NE(html.find("class=\"cell\""), std::string::npos);  // the heat map
  EXPECT_NE(html.find("Trial B002"), std::string::npos);      // the chosen timeline
  EXPECT_NE(html.find("subject C"), std::string::npos);
  EXPECT_NE(html.find("F1@25"), std::string::npos);
  EXPECT_NE(html.find("80.0%"), std::string::npos);   // overall accuracy
  EXPECT_NE(html.find("(none)"), std::string::npos);  // C001 predicts no label once
  EXPECT_NE(html.find("grid_search"), std::string::npos);
  EXPECT_NE(html.find(r.provenance.command_line), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // By default the first trial with labelled frames.
  EXPECT_NE(ReportHtml(r).find("Trial B001"), std::string::npos);
  APPRENTICE_EXPECT_THROW_WITH(ReportHtml(r, "Z009"), InvalidArgument,
                               "expected the id of a held-out trial, found \"Z009\"");
}

TEST(EvaluationResult, ClassificationReportHasItsSections) {
  const std::string html = ReportHtml(MakeClassificationResult());
  EXPECT_EQ(BalanceError(html), "");
  for (const char* heading : {">Overall</h2>", ">Per fold</h2>", ">Per class</h2>",
                              ">Confusion matrix</h2>", ">Timings</h2>"}) {
    EXPECT_NE(html.find(heading), std::string::npos) << heading;
  }
  EXPECT_NE(html.find("balanced accuracy"), std::string::npos);
  EXPECT_NE(html.find("60.0%"), std::string::npos);
  EXPECT_NE(html.find("66.7%"), std::string::npos);
  EXPECT_EQ(html.find("Timeline"), std::string::npos);
}

TEST(EvaluationResult, EmptyEvaluationStillRenders) {
  SegmentationResult r;
  r.dataset = "d";
  r.method = "svm";
  r.protocol = "louo";
  r.vocabulary = LabelVocabulary({"a"});
  r.overall = ScoreSegmentation({}, r.vocabulary);
  const std::string html = ReportHtml(r);
  EXPECT_EQ(BalanceError(html), "");
  EXPECT_NE(html.find("No held-out trial to show."), std::string::npos);
  EXPECT_FALSE(ToJson(r)["fold_summary"].contains("frame_accuracy"));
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
  APPRENTICE_EXPECT_THROW_WITH(ReportHtml(r), InvalidArgument, "overall scores: expected a 2 × 3");
  c = MakeClassificationResult();
  c.folds[0].truth[0] = 7;
  EXPECT_THROW(ToJson(c), InvalidArgument);
  testing::TempDir dir;
  EXPECT_THROW(WriteReport(dir / "r.html", c), InvalidArgument);
  EXPECT_TRUE(FilesIn(dir.path()).empty());
}

}  // namespace
}  // namespace apprentice::eval
