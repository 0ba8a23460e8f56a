// SPDX-License-Identifier: Apache-2.0
// Tests of the two-level methods of the segmentation evaluation (eval --method
// hhmm|hhmm-svm, seed 000) and of the downsampling of seed 000 section 9.1, on
// a small seed-000 scenario of the built-in demonstrator: one subject, two
// repetitions of every (activity, object) pair (split: repetition 1 trains,
// repetition 2 tests).

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/core/error.h"
#include "apprentice/demonstrator/seed000.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/recognition/evaluation.h"

namespace apprentice::recognition {
namespace {

const Dataset& Scenario() {
  static const Dataset d =
      demonstrator::GenerateSeed000({.subjects = 1, .repetitions = 2, .seed = 5});
  return d;
}

SegmentationEvalOptions HhmmOptions(const std::string& method) {
  SegmentationEvalOptions o;
  o.method = method;
  o.protocol = "split";
  o.level = "primitive";
  o.top_level = "activity";
  o.features = {.set = "all", .scaling = "z-score", .median_window = 0, .gaussian_sigma = 0};
  o.hhmm.emission = ParseHhmmEmission("gaussian-full");
  o.hhmm.layout.primitive_states = 3;
  o.subsample = 3;
  o.grid.c_values = {10.0};
  o.grid.gamma_factors = {1.0};
  o.threads = 1;
  return o;
}

TEST(TwoLevelEvaluation, HhmmScoresBothLevelsOfTheSameTrials) {
  const eval::SegmentationResult r = EvaluateSegmentation(Scenario(), HhmmOptions("hhmm"));
  ASSERT_EQ(r.folds.size(), 1u);
  ASSERT_TRUE(r.top_level.has_value());
  const eval::SegmentationLevelResult& top = *r.top_level;
  EXPECT_EQ(top.level, "activity");
  EXPECT_EQ(top.vocabulary, Scenario().vocabulary("activity"));
  ASSERT_EQ(top.trials.size(), r.trials.size());
  ASSERT_EQ(top.fold_scores.size(), 1u);
  for (size_t i = 0; i < r.trials.size(); ++i) {
    EXPECT_EQ(top.trials[i].id, r.trials[i].id);
    EXPECT_EQ(top.trials[i].predicted.num_frames(), r.trials[i].predicted.num_frames());
  }
  // Far above chance at both levels (19 primitives, 8 activity labels).
  EXPECT_GT(r.overall.frame_accuracy, 0.5);
  EXPECT_GT(top.overall.frame_accuracy, 0.6);
  const io::Json j = eval::ToJson(r);
  EXPECT_EQ(j["top_level"]["level"], "activity");
  EXPECT_EQ(j["configuration"]["top_level"], "activity");
  EXPECT_EQ(j["configuration"]["hhmm"]["emission"], "gaussian-full");
  EXPECT_EQ(j["configuration"]["hhmm"]["primitive_states"], 3);
  // Deterministic: the same options give the same scores and predictions.
  const eval::SegmentationResult again = EvaluateSegmentation(Scenario(), HhmmOptions("hhmm"));
  EXPECT_EQ(io::DumpJson(eval::ToJson(again)["top_level"]), io::DumpJson(j["top_level"]));
}

TEST(TwoLevelEvaluation, HybridTrainsItsSvmWithRepetitionsAsInnerGroups) {
  // One subject: the SVM's inner groups are the trials (repetitions).
  SegmentationEvalOptions o = HhmmOptions("hhmm-svm");
  o.protocol = "loso";
  const eval::SegmentationResult r = EvaluateSegmentation(Scenario(), o);
  ASSERT_TRUE(r.top_level.has_value());
  ASSERT_EQ(r.folds.size(), 2u);
  // With the other repetition alone for training, a single inner group:
  // the demonstrations are the groups then.
  EXPECT_EQ(r.folds[0].details["inner_groups"], "demonstrations");
  EXPECT_EQ(eval::ToJson(r)["configuration"]["hhmm"]["emission"], "scaled-posterior");
  EXPECT_TRUE(r.folds[0].details.contains("hhmm_selection"));
  EXPECT_GT(r.overall.frame_accuracy, 0.4);
  EXPECT_GT(r.top_level->overall.frame_accuracy, 0.5);
}

TEST(TwoLevelEvaluation, DownsamplingKeepsEveryKthTestFrameAndRandomTrainingFrames) {
  SegmentationEvalOptions o = HhmmOptions("hhmm");
  o.downsampling.test_rate_hz = 10.0;  // 30 Hz -> every 3rd frame
  const eval::SegmentationResult r = EvaluateSegmentation(Scenario(), o);
  const eval::SegmentationResult full = EvaluateSegmentation(Scenario(), HhmmOptions("hhmm"));
  ASSERT_EQ(r.trials.size(), full.trials.size());
  for (size_t i = 0; i < r.trials.size(); ++i) {
    const int64_t n = full.trials[i].truth.num_frames();
    ASSERT_EQ(r.trials[i].truth.num_frames(), (n + 2) / 3) << r.trials[i].id;
    for (int64_t t = 0; t < r.trials[i].truth.num_frames(); ++t) {
      ASSERT_EQ(r.trials[i].truth[t], full.trials[i].truth[3 * t]);
    }
  }
  // Random training frames at about 3 Hz: the seed decides them, the scores
  // follow; the same seed gives the same result. (One production state per
  // primitive: a run may keep a single frame.)
  o.hhmm.layout.primitive_states = 1;
  o.downsampling.train_rate_hz = 3.0;
  o.downsampling.test_rate_hz = 7.0;
  const eval::SegmentationResult a = EvaluateSegmentation(Scenario(), o);
  const eval::SegmentationResult b = EvaluateSegmentation(Scenario(), o);
  EXPECT_EQ(io::DumpJson(eval::ToJson(a)["overall"]), io::DumpJson(eval::ToJson(b)["overall"]));
  EXPECT_EQ(eval::ToJson(a)["configuration"]["downsampling"]["train_rate_hz"], 3.0);
  EXPECT_GT(a.overall.frame_accuracy, 0.3);
  // The dwells are stretched from the training frames' 3 Hz to the test
  // frames' 30 / round(30 / 7) = 7.5 Hz; without downsampling nothing is.
  EXPECT_DOUBLE_EQ(a.folds[0].details["hhmm"]["duration_scale"].get<double>(), 7.5 / 3.0);
  EXPECT_FALSE(full.folds[0].details["hhmm"].contains("duration_scale"));
  // About 3 of every 30 training frames, and at least one per labelled run.
  const auto kept = a.folds[0].details["training_frames"].get<int64_t>();
  const auto all = full.folds[0].details["training_frames"].get<int64_t>();
  EXPECT_GT(kept, all / 10 - all / 40);
  EXPECT_LT(kept, all / 10 + all / 20);
  o.seed = 1;
  const eval::SegmentationResult c = EvaluateSegmentation(Scenario(), o);
  EXPECT_NE(c.folds[0].details["training_frames"], a.folds[0].details["training_frames"]);
  // At 0.5 Hz a run keeps about one frame: a 5-state primitive chain still
  // starts (every state from the primitive's pooled frames) and decodes
  // above chance, from one repetition of training data.
  o.hhmm.layout.primitive_states = 5;
  o.downsampling.train_rate_hz = 0.5;
  const eval::SegmentationResult sparse = EvaluateSegmentation(Scenario(), o);
  EXPECT_GT(sparse.overall.frame_accuracy, 0.15);  // 19 primitives: chance about 0.05
  EXPECT_GT(sparse.top_level->overall.frame_accuracy, 0.15);
}

TEST(TwoLevelEvaluation, RefusesMissingOrEqualLevelsAndBadRates) {
  SegmentationEvalOptions o = HhmmOptions("hhmm");
  o.top_level = "";
  APPRENTICE_EXPECT_THROW_WITH(EvaluateSegmentation(Scenario(), o), InvalidArgument,
                               "method hhmm: expected a top level");
  o.top_level = "primitive";
  APPRENTICE_EXPECT_THROW_WITH(EvaluateSegmentation(Scenario(), o), InvalidArgument,
                               "top level: expected a level other than \"primitive\"");
  o.top_level = "nope";
  EXPECT_THROW(EvaluateSegmentation(Scenario(), o), Error);
  o = HhmmOptions("hhmm");
  o.downsampling.train_rate_hz = -1.0;
  APPRENTICE_EXPECT_THROW_WITH(EvaluateSegmentation(Scenario(), o), InvalidArgument,
                               "downsampling train rate: expected a rate in [0, 1e6] Hz");
  o.downsampling.train_rate_hz = std::nan("");
  EXPECT_THROW(EvaluateSegmentation(Scenario(), o), InvalidArgument);
}

}  // namespace
}  // namespace apprentice::recognition
