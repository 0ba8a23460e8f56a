// SPDX-License-Identifier: Apache-2.0
// `eval --method imitation` (src/recognition/isolated.cc): every fold is
// imitation::Fit on its training series and imitation::Recognize of its test
// series from the observed modalities, closed and open set, the same for any
// thread count, and its usage errors before any fold runs.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/io/json.h"
#include "apprentice/recognition/isolated.h"
#include "imitation/synthetic.h"
#include "test_util.h"

namespace apprentice::recognition {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using ::testing::HasSubstr;

const std::vector<std::string> kGestures = {"circle", "line", "wave"};

ClassificationEvalOptions Imitation(std::string protocol, std::vector<std::string> from = {}) {
  ClassificationEvalOptions o;
  o.method = "imitation";
  o.protocol = std::move(protocol);
  o.imitation.modalities = imitation::ParseModalities("hand=hand_*,joints=joint_*");
  o.imitation.from = std::move(from);
  o.imitation.fit.frames = 40;
  o.imitation.fit.max_states = 6;
  return o;
}

// Subjects 0 and 1 train, 2 and 3 test (seed 002 section 4's split by subject).
Dataset SplitBySubject(const Dataset& d) {
  std::vector<Demonstration> demos = d.demonstrations();
  for (Demonstration& demo : demos) {
    demo.metadata["split"] = demo.subject == "s0" || demo.subject == "s1" ? "train" : "test";
  }
  return Dataset(d.name(), d.streams(), {}, std::move(demos));
}

TEST(EvaluateImitationTest, RecognisesSyntheticGesturesFromEitherModality) {
  const Dataset d = testing::SyntheticDataset(kGestures, 3, 2, 40);
  for (const std::vector<std::string>& from : {std::vector<std::string>{}, {"hand"}, {"joints"}}) {
    const eval::ClassificationResult r = EvaluateClassification(d, Imitation("louo", from));
    ASSERT_EQ(r.folds.size(), 3u);
    EXPECT_EQ(r.overall.series, 18);
    EXPECT_DOUBLE_EQ(r.overall.accuracy, 1.0) << (from.empty() ? "both" : from[0]);
    EXPECT_FALSE(r.open_set.has_value());
    for (const auto& f : r.folds) {
      for (const std::string& g : kGestures) {
        const int states = f.details["states"][g];
        EXPECT_GE(states, 1);
        EXPECT_LE(states, 6);
        EXPECT_GE(f.details["components"][g]["hand"].get<int>(), 1);
        EXPECT_GE(f.details["components"][g]["joints"].get<int>(), 1);
      }
      EXPECT_FALSE(f.details.contains("rejection_thresholds"));
    }
    EXPECT_EQ(r.configuration["from"], from);
    EXPECT_EQ(r.configuration["modalities"][1]["pattern"], "joint_*");
  }
}

// The evaluation's answers are the library's own on the fold's training set.
TEST(EvaluateImitationTest, MatchesFitAndRecognizeOnTheTrainingSeries) {
  const Dataset d = SplitBySubject(testing::SyntheticDataset(kGestures, 4, 1, 41));
  ClassificationEvalOptions o = Imitation("split", {"hand"});
  o.seed = 5;
  o.open_set = 1;
  const eval::ClassificationResult r = EvaluateClassification(d, o);
  ASSERT_EQ(r.folds.size(), 1u);
  const eval::ClassificationFold& fold = r.folds[0];
  ASSERT_TRUE(fold.open_set.has_value());
  ASSERT_EQ(fold.open_set->unknown_classes.size(), 1u);
  const std::string unknown = r.vocabulary.Name(fold.open_set->unknown_classes[0]);

  std::vector<size_t> train, test;
  for (size_t i = 0; i < d.size(); ++i) {
    const bool is_train = d[i].metadata.at("split") == "train";
    if (is_train && d[i].metadata.at("class") != unknown) train.push_back(i);
    if (!is_train) test.push_back(i);
  }
  imitation::FitOptions fit = o.imitation.fit;
  fit.seed = o.seed;
  const imitation::FitResult model = imitation::Fit(d.Subset(train), o.imitation.modalities, fit);
  const std::vector<std::string> hand = {"hand"};
  const imitation::Subset subset = imitation::SubsetOf(model.model, hand);
  ASSERT_EQ(fold.predicted.size(), test.size());
  int rejected = 0;
  for (size_t k = 0; k < test.size(); ++k) {
    const imitation::Recognition want = imitation::Recognize(model.model, d[test[k]], subset);
    const eval::OpenSetAnswer& got = fold.open_set->answers[k];
    const int32_t best = r.vocabulary.Id(model.model.gestures[want.best].name);
    EXPECT_EQ(got.best_class, best) << d[test[k]].id;
    EXPECT_EQ(got.score, want.score) << d[test[k]].id;
    EXPECT_EQ(got.accepted, want.accepted) << d[test[k]].id;
    EXPECT_EQ(got.accepted, got.score >= 0) << d[test[k]].id;
    EXPECT_EQ(fold.predicted[k], want.accepted ? best : kUnlabelled) << d[test[k]].id;
    rejected += !want.accepted;
  }
  EXPECT_GT(rejected, 0);  // The unknown gesture's series at least, or the test proves little.
  for (const imitation::GestureModel& g : model.model.gestures) {
    EXPECT_EQ(fold.details["states"][g.name], g.hmm.num_states());
    EXPECT_EQ(fold.details["rejection_thresholds"][g.name]["log_likelihood"],
              g.thresholds[subset - 1].log_likelihood);
    EXPECT_EQ(fold.details["rejection_thresholds"][g.name]["margin"],
              g.thresholds[subset - 1].margin);
  }
  EXPECT_FALSE(fold.details["states"].contains(unknown));
  EXPECT_EQ(r.open_set->rule, "margin");
  EXPECT_EQ(r.configuration["rule"], "margin");
  EXPECT_EQ(r.open_set->overall.unknown, 2);
  EXPECT_EQ(r.open_set->overall.known, 4);
  EXPECT_EQ(r.overall.series, 6);
}

TEST(EvaluateImitationTest, OpenSetRejectsTheHeldOutGestureAndNamesTheRule) {
  const Dataset d = testing::SyntheticDataset(kGestures, 3, 2, 42);
  ClassificationEvalOptions o = Imitation("louo", {"hand"});
  o.open_set = 1;
  o.imitation.fit.rule = imitation::RejectionRule::kLikelihood;
  const eval::ClassificationResult r = EvaluateClassification(d, o);
  ASSERT_TRUE(r.open_set.has_value());
  EXPECT_EQ(r.open_set->rule, "likelihood");
  const eval::OpenSetScores& s = r.open_set->overall;
  EXPECT_EQ(s.known + s.unknown, 18);
  EXPECT_EQ(s.unknown, 6);  // Three folds, one gesture of two series each.
  // The three shapes differ far beyond the noise: an unknown one scores
  // below nearly every known series.
  ASSERT_TRUE(s.roc.auroc.has_value());
  EXPECT_GT(*s.roc.auroc, 0.95);
  EXPECT_EQ(s.unknown_rejection_rate, std::optional<double>(1.0));
  const io::Json j = eval::ToJson(r);
  EXPECT_EQ(j["overall"]["rejection_threshold_rule"], "likelihood");
  EXPECT_EQ(j["overall"]["auroc"], *s.roc.auroc);
}

TEST(EvaluateImitationTest, IsIdenticalForOneAndThreeThreads) {
  const Dataset d = testing::SyntheticDataset(kGestures, 3, 2, 43);
  ClassificationEvalOptions o = Imitation("kfold:3", {"hand"});
  o.open_set = 1;
  o.imitation.fit.max_states = 4;
  o.threads = 1;
  eval::ClassificationResult one = EvaluateClassification(d, o);
  o.threads = 3;
  eval::ClassificationResult three = EvaluateClassification(d, o);
  for (auto* r : {&one, &three}) {
    r->seconds.clear();
    for (auto& f : r->folds) f.seconds.clear();
    r->provenance = {};
  }
  EXPECT_EQ(io::DumpJson(eval::ToJson(one)), io::DumpJson(eval::ToJson(three)));
}

TEST(EvaluateImitationTest, RefusesBadOptionsBeforeAnyFold) {
  const Dataset d = testing::SyntheticDataset(kGestures, 2, 1, 44);
  EXPECT_THAT(
      InvalidArgumentMessage([&] { EvaluateClassification(d, Imitation("kfold:2", {"gaze"})); }),
      HasSubstr("gaze"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ClassificationEvalOptions o = Imitation("kfold:2");
                o.imitation.modalities = imitation::ParseModalities("hand=nothing_*");
                EvaluateClassification(d, o);
              }),
              HasSubstr("nothing_*"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ClassificationEvalOptions o = Imitation("kfold:2");
                o.imitation.fit.reject_quantile = 1.0;
                EvaluateClassification(d, o);
              }),
              HasSubstr("1"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ClassificationEvalOptions o = Imitation("kfold:2");
                o.open_set = 3;  // Three gestures: at most two may be unknown.
                EvaluateClassification(d, o);
              }),
              HasSubstr("the dataset has 3 classes"));
}

}  // namespace
}  // namespace apprentice::recognition
