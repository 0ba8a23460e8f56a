// SPDX-License-Identifier: Apache-2.0
// Tests of the segmentation and classification metrics: MS-TCN's eval.py
// values on hand-made sequences (tests/eval/ms_tcn_reference.py, a literal
// transcription run under /usr/bin/python3; its output is pasted below), a
// naive recursive Levenshtein, properties (range, perfect prediction, trial
// order, confusion sums), edge cases and hand-counted classification scores.

#include "apprentice/eval/segmentation_metrics.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/core/error.h"

namespace apprentice::eval {
namespace {

LabelTrack Track(std::vector<int32_t> labels) { return LabelTrack(std::move(labels)); }

std::vector<int32_t> Repeat(std::initializer_list<std::pair<int32_t, int>> runs) {
  std::vector<int32_t> v;
  for (const auto& [label, n] : runs) v.insert(v.end(), static_cast<size_t>(n), label);
  return v;
}

// The cases of tests/eval/ms_tcn_reference.py with the values it printed:
//   name: frames N correct C edit E counts [(tp, fp, fn) at 0.1, 0.25, 0.5]
struct ReferenceCase {
  std::string name;
  std::vector<int32_t> truth;
  std::vector<int32_t> predicted;
  int64_t frames;
  int64_t correct;
  double edit;
  std::array<OverlapCounts, 3> counts;
};

std::vector<ReferenceCase> ReferenceCases() {
  return {
      {"mixed",
       {0, 0, 0, 1, 1, 1, 2, 2, 2, 2},
       {0, 0, 1, 1, 1, 1, 2, 2, 0, 2},
       10,
       8,
       0.6,
       {{{3, 2, 0}, {3, 2, 0}, {3, 2, 0}}}},
      {"oversegmented",
       Repeat({{0, 10}, {1, 10}}),
       {0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 0, 1, 1, 1, 1, 1},
       20,
       18,
       0.33333333333333337,
       {{{2, 4, 0}, {2, 4, 0}, {2, 4, 0}}}},
      {"unlabelled",
       {-1, -1, 0, 0, 0, -1, 1, 1, 1, 1, -1},
       {0, 1, 0, 0, -1, 1, 1, 1, 0, 1, 1},
       7,
       5,
       0.5,
       {{{2, 2, 0}, {2, 2, 0}, {2, 2, 0}}}},
      {"no_decision",
       {0, 0, 1, 1},
       {-1, -1, -1, -1},
       4,
       0,
       0.0,
       {{{0, 0, 2}, {0, 0, 2}, {0, 0, 2}}}},
      {"double_match",
       Repeat({{0, 8}, {1, 2}}),
       {0, 0, 0, 1, 0, 0, 0, 0, 1, 1},
       10,
       9,
       0.5,
       {{{2, 2, 0}, {2, 2, 0}, {2, 2, 0}}}},
      {"tie",
       {0, 0, 1, 0, 0},
       {0, 0, 0, 0, 0},
       5,
       4,
       0.33333333333333337,
       {{{1, 0, 2}, {1, 0, 2}, {0, 1, 3}}}},
      // A tie between a used and an unused true segment: MS-TCN's argmax takes
      // the first (used) one, so the prediction is a false positive.
      {"tie_used",
       {0, 0, 0, 0, 1, 1, 0, 0, 0, 0},
       {0, 0, 2, 0, 0, 0, 0, 2, 2, 2},
       10,
       4,
       0.5,
       {{{1, 3, 2}, {1, 3, 2}, {1, 3, 2}}}},
      {"used_best",
       Repeat({{0, 10}, {1, 2}, {0, 2}}),
       Repeat({{0, 5}, {1, 1}, {0, 8}}),
       14,
       11,
       1.0,
       {{{1, 2, 2}, {1, 2, 2}, {1, 2, 2}}}},
      {"shifted",
       Repeat({{0, 10}, {1, 10}}),
       Repeat({{0, 4}, {1, 16}}),
       20,
       14,
       1.0,
       {{{2, 0, 0}, {2, 0, 0}, {1, 1, 1}}}},
      {"perfect",
       {2, 2, 0, 0, 0, 1},
       {2, 2, 0, 0, 0, 1},
       6,
       6,
       1.0,
       {{{3, 0, 0}, {3, 0, 0}, {3, 0, 0}}}},
  };
}

const LabelVocabulary& Abc() {
  static const LabelVocabulary v({"a", "b", "c"});
  return v;
}

std::vector<TrialPrediction> Trials(const std::vector<ReferenceCase>& cases) {
  std::vector<TrialPrediction> trials;
  for (const auto& c : cases) trials.push_back({c.name, Track(c.truth), Track(c.predicted)});
  return trials;
}

TEST(SegmentationMetrics, MatchMsTcnOnEachCase) {
  for (const ReferenceCase& c : ReferenceCases()) {
    SCOPED_TRACE(c.name);
    const LabelTrack truth = Track(c.truth), predicted = Track(c.predicted);
    EXPECT_EQ(EditScore(truth, predicted), c.edit);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(CountOverlaps(truth, predicted, kOverlapThresholds[i]), c.counts[i])
          << "threshold " << kOverlapThresholds[i];
    }
    const TrialPrediction trial{c.name, truth, predicted};
    const SegmentationScores s = ScoreSegmentation(std::span(&trial, 1), Abc());
    EXPECT_EQ(s.labelled_frames, c.frames);
    EXPECT_EQ(s.correct_frames, c.correct);
    EXPECT_EQ(s.edit_score, c.edit);
  }
}

TEST(SegmentationMetrics, PoolLikeMsTcnMain) {
  // ms_tcn_reference.py main():
  //   all: accuracy 0.7452830188679245 (79/106) edit 0.5766666666666667
  //   F1@0.1: 0.5964912280701754 (tp 17 fp 15 fn 8)
  //   F1@0.25: 0.5964912280701754 (tp 17 fp 15 fn 8)
  //   F1@0.5: 0.5263157894736842 (tp 15 fp 17 fn 10)
  const std::vector<TrialPrediction> trials = Trials(ReferenceCases());
  const SegmentationScores s = ScoreSegmentation(trials, Abc());
  EXPECT_EQ(s.trials, 10);
  EXPECT_EQ(s.unlabelled_trials, 0);
  EXPECT_EQ(s.labelled_frames, 106);
  EXPECT_EQ(s.correct_frames, 79);
  EXPECT_EQ(s.frames, 110);  // "unlabelled" has 4 frames without a true label
  EXPECT_DOUBLE_EQ(s.frame_accuracy, 0.7452830188679245);
  EXPECT_NEAR(s.edit_score, 0.5766666666666667, 1e-15);
  EXPECT_EQ(s.overlaps[0], (OverlapCounts{17, 15, 8}));
  EXPECT_EQ(s.overlaps[1], (OverlapCounts{17, 15, 8}));
  EXPECT_EQ(s.overlaps[2], (OverlapCounts{15, 17, 10}));
  // MS-TCN computes 2PR/(P+R), we 2tp/(2tp+fp+fn): equal up to rounding.
  EXPECT_NEAR(s.f1_10, 0.5964912280701754, 1e-15);
  EXPECT_NEAR(s.f1_25, 0.5964912280701754, 1e-15);
  EXPECT_NEAR(s.f1_50, 0.5263157894736842, 1e-15);
}

TEST(SegmentationMetrics, MajorityLabelAccuracyCountsWholeTrials) {
  const LabelVocabulary v({"a", "b", "c"});
  const std::vector<TrialPrediction> trials = {
      // Majority a vs a (right), though only 3 of 5 frames are right.
      {"t1", LabelTrack({0, 0, 0, 0, 0}), LabelTrack({0, 1, 0, 2, 0})},
      // Truth b; predicted a and b tie 2:2 -> the lowest id (a): wrong.
      {"t2", LabelTrack({1, 1, 1, 1}), LabelTrack({0, 0, 1, 1})},
      // Unlabelled truth frames are not counted: the labelled ones are c.
      {"t3", LabelTrack({-1, -1, 2, 2}), LabelTrack({0, 0, 2, 2})},
      // No labelled frame: not scored.
      {"t4", LabelTrack({-1, -1}), LabelTrack({1, 1})},
      // Predictions of kUnlabelled never win: b.
      {"t5", LabelTrack({1, 1, 1}), LabelTrack({-1, -1, 1})},
  };
  ASSERT_TRUE(MajorityLabelAccuracy(trials, v).has_value());
  EXPECT_DOUBLE_EQ(*MajorityLabelAccuracy(trials, v), 3.0 / 4.0);
  EXPECT_EQ(MajorityLabelAccuracy({}, v), 0.0);
  const std::vector<TrialPrediction> bad = {{"x", LabelTrack({0, 5}), LabelTrack({0, 0})}};
  EXPECT_THROW(MajorityLabelAccuracy(bad, v), InvalidArgument);
}

TEST(SegmentationMetrics, MajorityLabelAccuracyIsNotReportedWhenATrialHoldsSeveralLabels) {
  const LabelVocabulary v({"APPRH", "POUR", "RETRT"});
  // One true label per trial once the unlabelled frames are left out: reported.
  std::vector<TrialPrediction> trials = {
      {"r1", LabelTrack({-1, 1, 1, 1, -1}), LabelTrack({0, 1, 1, 2, 2})},
      {"r2", LabelTrack({1, 1, 1}), LabelTrack({1, 1, 1})},
  };
  EXPECT_EQ(MajorityLabelAccuracy(trials, v), 1.0);
  // A repetition of seed 000: APPRH, POUR, RETRT in one trial. Its majority
  // (POUR, predicted right) would count as right, which says nothing.
  trials.push_back({"r3", LabelTrack({0, 1, 1, 1, 2}), LabelTrack({0, 1, 1, 1, 2})});
  EXPECT_EQ(MajorityLabelAccuracy(trials, v), std::nullopt);
  // Every trial is still checked after the first of several labels.
  trials.push_back({"bad", LabelTrack({0, 7}), LabelTrack({0, 0})});
  EXPECT_THROW(MajorityLabelAccuracy(trials, v), InvalidArgument);
  EXPECT_EQ(NoTrialAccuracyReason("activity"),
            "not reported (trials hold several activity labels)");
}

TEST(SegmentationMetrics, SegmentLabelsSkipBackground) {
  EXPECT_EQ(SegmentLabels(std::vector<int32_t>{0, 0, -1, 0, 1, 1, -1, -1}),
            (std::vector<int32_t>{0, 0, 1}));
  EXPECT_TRUE(SegmentLabels(std::vector<int32_t>{}).empty());
  EXPECT_TRUE(SegmentLabels(std::vector<int32_t>{-1, -1}).empty());
}

TEST(SegmentationMetrics, KeepLabelledJoinsAcrossUnlabelledTruth) {
  // A prediction that differs only where the truth has no label is perfect,
  // and two true runs of one label around an unlabelled gap become one.
  const LabelTrack truth = Track({0, 0, -1, -1, 0, 1});
  const LabelTrack predicted = Track({0, 0, 1, 2, 0, 1});
  const LabelledFrames f = KeepLabelled(truth, predicted);
  EXPECT_EQ(f.truth, (std::vector<int32_t>{0, 0, 0, 1}));
  EXPECT_EQ(f.predicted, (std::vector<int32_t>{0, 0, 0, 1}));
  EXPECT_EQ(EditScore(truth, predicted), 1.0);
  EXPECT_EQ(CountOverlaps(truth, predicted, 0.5), (OverlapCounts{2, 0, 0}));
}

// ------------------------------------------------------------ brute force

// The textbook recursion, exponential but obviously right.
int64_t NaiveLevenshtein(const std::vector<int32_t>& a, size_t i, const std::vector<int32_t>& b,
                         size_t j) {
  if (i == 0) return static_cast<int64_t>(j);
  if (j == 0) return static_cast<int64_t>(i);
  if (a[i - 1] == b[j - 1]) return NaiveLevenshtein(a, i - 1, b, j - 1);
  return 1 + std::min({NaiveLevenshtein(a, i - 1, b, j), NaiveLevenshtein(a, i, b, j - 1),
                       NaiveLevenshtein(a, i - 1, b, j - 1)});
}

// SplitMix64 (Steele, Lea & Flood 2014): the same stream on every platform.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  int32_t Below(int32_t n) { return static_cast<int32_t>(Next() % static_cast<uint64_t>(n)); }

 private:
  uint64_t state_;
};

// Frame labels in runs of 1-4 frames; ids -1..k-1 when `unlabelled`.
std::vector<int32_t> RandomTrack(SplitMix64& rng, int64_t frames, int32_t k, bool unlabelled) {
  std::vector<int32_t> v;
  while (static_cast<int64_t>(v.size()) < frames) {
    const int32_t label = unlabelled ? rng.Below(k + 1) - 1 : rng.Below(k);
    const int run = 1 + rng.Below(4);
    for (int r = 0; r < run && static_cast<int64_t>(v.size()) < frames; ++r) v.push_back(label);
  }
  return v;
}

TEST(SegmentationMetrics, LevenshteinEqualsNaiveRecursion) {
  SplitMix64 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<int32_t> a(static_cast<size_t>(rng.Below(7))), b(static_cast<size_t>(rng.Below(7)));
    for (auto& x : a) x = rng.Below(3);
    for (auto& x : b) x = rng.Below(3);
    EXPECT_EQ(Levenshtein(a, b), NaiveLevenshtein(a, a.size(), b, b.size()));
    EXPECT_EQ(Levenshtein(a, b), Levenshtein(b, a));
  }
  // Hand-computed: kitten -> sitting is 3 (k->s, e->i, +g).
  EXPECT_EQ(Levenshtein(std::vector<int32_t>{'k', 'i', 't', 't', 'e', 'n'},
                        std::vector<int32_t>{'s', 'i', 't', 't', 'i', 'n', 'g'}),
            3);
}

TEST(SegmentationMetrics, EditScoreIsOneMinusNormalisedNaiveDistance) {
  SplitMix64 rng(2);
  for (int trial = 0; trial < 100; ++trial) {
    const LabelTrack truth = Track(RandomTrack(rng, 1 + rng.Below(14), 3, false));
    const LabelTrack predicted = Track(RandomTrack(rng, truth.num_frames(), 3, true));
    const std::vector<int32_t> y = SegmentLabels(truth.labels());
    const std::vector<int32_t> p = SegmentLabels(predicted.labels());
    const double expected = 1.0 - static_cast<double>(NaiveLevenshtein(p, p.size(), y, y.size())) /
                                      static_cast<double>(std::max(p.size(), y.size()));
    EXPECT_EQ(EditScore(truth, predicted), expected);
  }
}

// -------------------------------------------------------------- properties

TEST(SegmentationMetrics, ScoresInUnitIntervalAndConfusionSumsToLabelledFrames) {
  SplitMix64 rng(3);
  for (int round = 0; round < 20; ++round) {
    std::vector<TrialPrediction> trials;
    int64_t labelled = 0;
    for (int t = 0; t < 4; ++t) {
      const auto truth = RandomTrack(rng, 5 + rng.Below(40), 3, true);
      labelled += std::count_if(truth.begin(), truth.end(), [](int32_t l) { return l >= 0; });
      trials.push_back({"t" + std::to_string(t), Track(truth),
                        Track(RandomTrack(rng, static_cast<int64_t>(truth.size()), 3, true))});
    }
    const SegmentationScores s = ScoreSegmentation(trials, Abc());
    for (double v : {s.frame_accuracy, s.edit_score, s.f1_10, s.f1_25, s.f1_50}) {
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
    }
    for (const ClassScores& c : s.per_class) {
      for (double v : {c.precision, c.recall, c.f1}) {
        EXPECT_GE(v, 0.0);
        EXPECT_LE(v, 1.0);
      }
    }
    EXPECT_EQ(s.labelled_frames, labelled);
    EXPECT_EQ(s.confusion.rows(), 3);
    EXPECT_EQ(s.confusion.cols(), 4);
    EXPECT_EQ(s.confusion.sum(), labelled);
    EXPECT_EQ(s.confusion.trace(), s.correct_frames);
    // Higher thresholds never find more true positives.
    EXPECT_GE(s.overlaps[0].true_positives, s.overlaps[1].true_positives);
    EXPECT_GE(s.overlaps[1].true_positives, s.overlaps[2].true_positives);
    // tp + fp = predicted segments, tp + fn = true segments, at every threshold.
    for (const OverlapCounts& o : s.overlaps) {
      EXPECT_EQ(o.true_positives + o.false_positives, s.predicted_segments);
      EXPECT_EQ(o.true_positives + o.false_negatives, s.true_segments);
    }
  }
}

TEST(SegmentationMetrics, PerfectPredictionScoresOne) {
  SplitMix64 rng(4);
  std::vector<TrialPrediction> trials;
  for (int t = 0; t < 5; ++t) {
    const auto truth = RandomTrack(rng, 10 + rng.Below(30), 3, true);
    // Where the truth has no label the prediction may say anything.
    auto predicted = truth;
    for (auto& p : predicted) {
      if (p == kUnlabelled) p = rng.Below(3);
    }
    trials.push_back({"t", Track(truth), Track(predicted)});
  }
  const SegmentationScores s = ScoreSegmentation(trials, Abc());
  EXPECT_EQ(s.frame_accuracy, 1.0);
  EXPECT_EQ(s.edit_score, 1.0);
  EXPECT_EQ(s.f1_10, 1.0);
  EXPECT_EQ(s.f1_25, 1.0);
  EXPECT_EQ(s.f1_50, 1.0);
  for (const ClassScores& c : s.per_class) {
    if (c.support > 0) {
      EXPECT_EQ(c.f1, 1.0) << c.label;
    }
  }
}

TEST(SegmentationMetrics, InvariantToTrialOrder) {
  std::vector<TrialPrediction> trials = Trials(ReferenceCases());
  const SegmentationScores a = ScoreSegmentation(trials, Abc());
  std::reverse(trials.begin(), trials.end());
  const SegmentationScores b = ScoreSegmentation(trials, Abc());
  EXPECT_EQ(a.frame_accuracy, b.frame_accuracy);
  EXPECT_EQ(a.f1_10, b.f1_10);
  EXPECT_EQ(a.f1_25, b.f1_25);
  EXPECT_EQ(a.f1_50, b.f1_50);
  EXPECT_NEAR(a.edit_score, b.edit_score, 1e-15);  // a sum of doubles in another order
  EXPECT_EQ(a.confusion, b.confusion);
}

// ------------------------------------------------------------- edge cases

TEST(SegmentationMetrics, EmptyAndUnlabelledTrials) {
  // No frame at all: both without segments, edit 1 by our convention (MS-TCN
  // would index an empty list), no tp/fp/fn, F1 0 (MS-TCN's nan_to_num).
  EXPECT_EQ(EditScore(LabelTrack(), LabelTrack()), 1.0);
  EXPECT_EQ(CountOverlaps(LabelTrack(), LabelTrack(), 0.5), OverlapCounts{});
  EXPECT_EQ(F1(OverlapCounts{}), 0.0);
  // Trials without a labelled frame are counted but not scored: they do not
  // pull the edit mean up.
  const std::vector<TrialPrediction> trials = {
      {"empty", LabelTrack(), LabelTrack()},
      {"unlabelled", Track({-1, -1, -1}), Track({0, 1, 2})},
      {"scored", Track({0, 0, 1, 1}), Track({0, 1, 0, 1})},
  };
  const SegmentationScores s = ScoreSegmentation(trials, Abc());
  EXPECT_EQ(s.trials, 3);
  EXPECT_EQ(s.unlabelled_trials, 2);
  EXPECT_EQ(s.frames, 7);
  EXPECT_EQ(s.labelled_frames, 4);
  EXPECT_EQ(s.frame_accuracy, 0.5);
  // Segments a b vs a b a b: distance 2 of 4 -> 0.5.
  EXPECT_EQ(s.edit_score, 0.5);
  // Nothing to score at all: every score 0.
  const SegmentationScores none = ScoreSegmentation(std::span(trials.data(), 2), Abc());
  EXPECT_EQ(none.labelled_frames, 0);
  EXPECT_EQ(none.frame_accuracy, 0.0);
  EXPECT_EQ(none.edit_score, 0.0);
  EXPECT_EQ(none.f1_50, 0.0);
  EXPECT_EQ(ScoreSegmentation({}, Abc()).trials, 0);
}

TEST(SegmentationMetrics, NoPredictedSegment) {
  // All "no decision": accuracy 0, edit 0, every true segment a false negative.
  const std::vector<TrialPrediction> trials = {{"x", Track({0, 0, 2}), Track({-1, -1, -1})}};
  const SegmentationScores s = ScoreSegmentation(trials, Abc());
  EXPECT_EQ(s.frame_accuracy, 0.0);
  EXPECT_EQ(s.edit_score, 0.0);
  EXPECT_EQ(s.overlaps[1], (OverlapCounts{0, 0, 2}));
  EXPECT_EQ(s.f1_25, 0.0);
  EXPECT_EQ(s.confusion(0, 3), 2);  // the kUnlabelled column
  EXPECT_EQ(s.confusion(2, 3), 1);
  EXPECT_EQ(s.per_class[0].predicted, 0);
  EXPECT_EQ(s.per_class[0].precision, 0.0);  // never predicted
  EXPECT_EQ(s.per_class[1].support, 0);
  EXPECT_EQ(s.per_class[1].recall, 0.0);  // never true
}

TEST(SegmentationMetrics, PerClassByHand) {
  // truth    a a a b b c
  // predict  a b a b c c   -> a: tp 2, predicted 2, support 3; b: tp 1,
  // predicted 2, support 2; c: tp 1, predicted 2, support 1.
  const std::vector<TrialPrediction> trials = {
      {"x", Track({0, 0, 0, 1, 1, 2}), Track({0, 1, 0, 1, 2, 2})}};
  const SegmentationScores s = ScoreSegmentation(trials, Abc());
  ASSERT_EQ(s.per_class.size(), 3u);
  EXPECT_EQ(s.per_class[0].label, "a");
  EXPECT_EQ(s.per_class[0].support, 3);
  EXPECT_EQ(s.per_class[0].predicted, 2);
  EXPECT_EQ(s.per_class[0].precision, 1.0);
  EXPECT_DOUBLE_EQ(s.per_class[0].recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.per_class[0].f1, 0.8);  // 2 * 1 * 2/3 / (1 + 2/3)
  EXPECT_EQ(s.per_class[1].precision, 0.5);
  EXPECT_EQ(s.per_class[1].recall, 0.5);
  EXPECT_EQ(s.per_class[2].precision, 0.5);
  EXPECT_EQ(s.per_class[2].recall, 1.0);
  EXPECT_DOUBLE_EQ(s.per_class[2].f1, 2.0 / 3.0);
  EXPECT_EQ(s.confusion(0, 1), 1);
  EXPECT_EQ(s.confusion(1, 2), 1);
}

TEST(SegmentationMetrics, RejectsBadInput) {
  APPRENTICE_EXPECT_THROW_WITH(EditScore(Track({0, 1}), Track({0})), InvalidArgument,
                               "expected a prediction of 2 frames like the truth, found 1");
  APPRENTICE_EXPECT_THROW_WITH(CountOverlaps(Track({0}), Track({0}), 0.0), InvalidArgument,
                               "expected a number in (0, 1], found 0");
  APPRENTICE_EXPECT_THROW_WITH(CountOverlaps(Track({0}), Track({0}), 1.5), InvalidArgument,
                               "found 1.5");
  const std::vector<TrialPrediction> bad = {{"B001", Track({0, 3}), Track({0, 0})}};
  APPRENTICE_EXPECT_THROW_WITH(ScoreSegmentation(bad, Abc()), InvalidArgument,
                               "trial \"B001\": frame 1 has label id 3, expected < 3");
  const std::vector<TrialPrediction> ragged = {{"B002", Track({0, 1}), Track({0})}};
  APPRENTICE_EXPECT_THROW_WITH(ScoreSegmentation(ragged, Abc()), InvalidArgument,
                               "trial \"B002\": expected a prediction of 2 frames");
}

TEST(SegmentationMetrics, MeanOverFolds) {
  const std::vector<double> v = {0.5, 0.7, 0.9};
  const MeanAndSpread m = MeanOverFolds(v);
  EXPECT_DOUBLE_EQ(m.mean, 0.7);
  EXPECT_DOUBLE_EQ(m.std, 0.2);  // sqrt((0.04 + 0 + 0.04) / 2)
  EXPECT_EQ(MeanOverFolds(std::vector<double>{0.25}).std, 0.0);
  APPRENTICE_EXPECT_THROW_WITH(MeanOverFolds({}), InvalidArgument, "at least one fold");
}

// --------------------------------------------------------- classification

TEST(ClassificationMetrics, HandCounts) {
  // truth     a a a a b b c
  // predicted a a b - b b a    (- = rejected)
  // correct 4 of 7; recall a 2/4, b 2/2, c 0/1 -> balanced (0.5 + 1 + 0) / 3.
  const std::vector<int32_t> truth = {0, 0, 0, 0, 1, 1, 2};
  const std::vector<int32_t> predicted = {0, 0, 1, kUnlabelled, 1, 1, 0};
  const ClassificationScores s = ScoreClassification(truth, predicted, Abc());
  EXPECT_EQ(s.series, 7);
  EXPECT_EQ(s.correct, 4);
  EXPECT_DOUBLE_EQ(s.accuracy, 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(s.balanced_accuracy, 0.5);
  EXPECT_EQ(s.per_class[0].precision, 2.0 / 3.0);  // a predicted 3 times, 2 right
  EXPECT_EQ(s.per_class[1].precision, 2.0 / 3.0);
  EXPECT_EQ(s.per_class[2].predicted, 0);
  EXPECT_EQ(s.per_class[2].precision, 0.0);
  EXPECT_EQ(s.per_class[2].f1, 0.0);
  Eigen::Matrix<int64_t, 3, 4> expected;
  expected << 2, 1, 0, 1,  //
      0, 2, 0, 0,          //
      1, 0, 0, 0;
  EXPECT_EQ(s.confusion, expected);
}

TEST(ClassificationMetrics, BalancedAccuracySkipsAbsentClasses) {
  // No true c: balanced accuracy averages a and b only (scikit-learn).
  const std::vector<int32_t> truth = {0, 0, 1, 1};
  const std::vector<int32_t> predicted = {0, 2, 1, 1};
  const ClassificationScores s = ScoreClassification(truth, predicted, Abc());
  EXPECT_DOUBLE_EQ(s.balanced_accuracy, 0.75);
  EXPECT_EQ(s.accuracy, 0.75);
  const ClassificationScores empty = ScoreClassification({}, {}, Abc());
  EXPECT_EQ(empty.series, 0);
  EXPECT_EQ(empty.accuracy, 0.0);
  EXPECT_EQ(empty.balanced_accuracy, 0.0);
}

TEST(ClassificationMetrics, RejectsBadInput) {
  const std::vector<int32_t> two = {0, 1}, one = {0}, bad_truth = {3}, bad_prediction = {-2};
  APPRENTICE_EXPECT_THROW_WITH(ScoreClassification(two, one, Abc()), InvalidArgument,
                               "expected one prediction per series (2), found 1");
  APPRENTICE_EXPECT_THROW_WITH(ScoreClassification(bad_truth, one, Abc()), InvalidArgument,
                               "expected a true label id in [0, 3), found 3");
  APPRENTICE_EXPECT_THROW_WITH(ScoreClassification(one, bad_prediction, Abc()), InvalidArgument,
                               "expected a predicted label id in [-1, 3), found -2");
}

}  // namespace
}  // namespace apprentice::eval
