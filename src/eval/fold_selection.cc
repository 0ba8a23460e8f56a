// SPDX-License-Identifier: Apache-2.0
#include "apprentice/eval/fold_selection.h"

#include <algorithm>
#include <initializer_list>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/eval/evaluation_result.h"

namespace apprentice::eval {

namespace {

// Bound on every count read, so the sums over folds cannot overflow.
constexpr int64_t kMaxCount = int64_t{1} << 50;

std::string Quoted(const std::string& s) { return fmt::format("\"{}\"", s); }

// Fails at `value` unless it is the string `expected`.
void ExpectString(const io::JsonValue& value, const std::string& expected, const char* what) {
  const std::string found = value.String();
  if (found != expected) {
    value.Fail(fmt::format("expected the {} {} of the first evaluation, found {}", what,
                           Quoted(expected), Quoted(found)));
  }
}

// The header checks of a result file compared with the first one: a
// segmentation evaluation with the same value for each of `keys`.
void CheckSameEvaluation(const io::JsonValue& e, const io::JsonValue& first,
                         std::initializer_list<const char*> keys) {
  CheckEvaluationHeader(e);
  if (e.At("kind").String() != "segmentation") {
    e.At("kind").Fail(fmt::format("expected a \"segmentation\" evaluation, found {}",
                                  Quoted(e.At("kind").String())));
  }
  for (const char* key : keys) ExpectString(e.At(key), first.At(key).String(), key);
}

// A score read from a result file: a fraction in [0, 1].
double Fraction(const io::JsonValue& v) {
  const double x = v.Number();
  if (!(x >= 0.0 && x <= 1.0)) v.Fail(fmt::format("expected a fraction in [0, 1], found {}", x));
  return x;
}

// The largest inner score of a fold's decoder selection.
double InnerScore(const io::JsonValue& fold) {
  const auto selection = fold.At("details").Find("hmm_selection");
  if (!selection) {
    fold.At("details").Fail(
        "expected an \"hmm_selection\" table (a bare svm-hmm evaluation, whose decoder is chosen "
        "on the training subjects), found none");
  }
  const io::JsonValue candidates = selection->At("candidates");
  const size_t n = candidates.ArraySize();
  if (n == 0) candidates.Fail("expected at least one candidate, found none");
  double best = candidates.At(0).At("score").Number();
  for (size_t i = 1; i < n; ++i) best = std::max(best, candidates.At(i).At("score").Number());
  return best;
}

}  // namespace

FoldSelection SelectPerFold(std::span<const io::JsonValue> evaluations) {
  if (evaluations.empty()) {
    throw InvalidArgument("fold selection: expected at least one evaluation, found none");
  }
  const io::JsonValue& first = evaluations.front();
  for (const io::JsonValue& e : evaluations) {
    CheckSameEvaluation(e, first, {"dataset", "protocol", "level"});
    const io::JsonValue folds = e.At("folds");
    const size_t n = first.At("folds").ArraySize();
    folds.ArraySize(n);  // throws unless the same number of folds
    for (size_t i = 0; i < n; ++i) {
      ExpectString(folds.At(i).At("name"), first.At("folds").At(i).At("name").String(),
                   "fold name");
      const std::vector<std::string> ids = folds.At(i).At("test_ids").Strings();
      if (ids != first.At("folds").At(i).At("test_ids").Strings()) {
        folds.At(i)
            .At("test_ids")
            .Fail("expected the held-out trials of the first evaluation's fold, found others");
      }
    }
  }

  FoldSelection out;
  PooledScores& p = out.overall;
  double edit_sum = 0.0;
  const io::JsonValue first_folds = first.At("folds");
  for (size_t i = 0; i < first_folds.ArraySize(); ++i) {
    FoldChoice c;
    c.fold = first_folds.At(i).At("name").String();
    for (size_t e = 0; e < evaluations.size(); ++e) {
      c.inner_scores.push_back(InnerScore(evaluations[e].At("folds").At(i)));
      if (c.inner_scores.back() > c.inner_scores[c.chosen]) c.chosen = e;  // ties: earlier
    }
    const io::JsonValue& chosen = evaluations[c.chosen];
    const io::JsonValue scores = chosen.At("folds").At(i).At("scores");
    const int64_t labelled = scores.At("labelled_frames").Int(0, kMaxCount);
    const int64_t correct = scores.At("correct_frames").Int(0, labelled);
    p.labelled_frames += labelled;
    p.correct_frames += correct;
    const io::JsonValue overlaps = scores.At("overlaps");
    overlaps.ArraySize(kOverlapThresholds.size());
    for (size_t k = 0; k < kOverlapThresholds.size(); ++k) {
      p.overlaps[k] +=
          OverlapCounts{.true_positives = overlaps.At(k).At("true_positives").Int(0, kMaxCount),
                        .false_positives = overlaps.At(k).At("false_positives").Int(0, kMaxCount),
                        .false_negatives = overlaps.At(k).At("false_negatives").Int(0, kMaxCount)};
    }
    // The edit score is a mean over trials (as ScoreSegmentation): the chosen
    // evaluation's per-trial records of this fold.
    const io::JsonValue trials = chosen.At("trials");
    for (size_t t = 0; t < trials.ArraySize(); ++t) {
      const io::JsonValue trial = trials.At(t);
      const auto fold = trial.Find("fold");
      if (!fold || fold->String() != c.fold || trial.At("labelled_frames").Int(0) == 0) continue;
      edit_sum += Fraction(trial.At("edit_score"));
      ++p.trials;
    }
    out.folds.push_back(std::move(c));
  }
  if (p.labelled_frames > 0) {
    p.frame_accuracy =
        static_cast<double>(p.correct_frames) / static_cast<double>(p.labelled_frames);
  }
  if (p.trials > 0) p.edit_score = edit_sum / static_cast<double>(p.trials);
  p.f1_10 = F1(p.overlaps[0]);
  p.f1_25 = F1(p.overlaps[1]);
  p.f1_50 = F1(p.overlaps[2]);
  return out;
}

namespace {

void AddSpread(RunSpread& out, const std::string& level, const std::string& metric,
               const std::vector<double>& values) {
  ScoreSpread s{.level = level, .metric = metric, .spread = MeanOverFolds(values)};
  s.min = *std::min_element(values.begin(), values.end());
  s.max = *std::max_element(values.begin(), values.end());
  out.scores.push_back(std::move(s));
}

}  // namespace

RunSpread SpreadOverRuns(std::span<const io::JsonValue> evaluations) {
  if (evaluations.empty()) {
    throw InvalidArgument("spread over runs: expected at least one evaluation, found none");
  }
  const io::JsonValue& first = evaluations.front();
  const auto first_top = first.Find("top_level");
  for (const io::JsonValue& e : evaluations) {
    CheckSameEvaluation(e, first, {"dataset", "method", "protocol", "level"});
    const auto top = e.Find("top_level");
    if (top.has_value() != first_top.has_value()) {
      e.Fail(fmt::format("expected {} \"top_level\" as the first evaluation, found {}",
                         first_top ? "a" : "no", top ? "one" : "none"));
    }
    if (top) ExpectString(top->At("level"), first_top->At("level").String(), "top level");
  }
  RunSpread out;
  out.runs = evaluations.size();
  const std::string level = first.At("level").String();
  for (const SegmentationMetric& m : kSegmentationMetrics) {
    std::vector<double> values;
    for (const io::JsonValue& e : evaluations)
      values.push_back(Fraction(e.At("overall").At(m.key)));
    AddSpread(out, level, m.key, values);
  }
  if (first_top) {
    const std::string top_level = first_top->At("level").String();
    // trial_accuracy is absent when trials hold several top labels
    // (MajorityLabelAccuracy): spread only when every run has it.
    std::vector<double> trial;
    for (const io::JsonValue& e : evaluations) {
      if (const auto v = e.At("top_level").Find("trial_accuracy")) trial.push_back(Fraction(*v));
    }
    if (trial.size() == evaluations.size()) AddSpread(out, top_level, "trial_accuracy", trial);
    for (const SegmentationMetric& m : kSegmentationMetrics) {
      std::vector<double> values;
      for (const io::JsonValue& e : evaluations) {
        values.push_back(Fraction(e.At("top_level").At("overall").At(m.key)));
      }
      AddSpread(out, top_level, m.key, values);
    }
  }
  return out;
}

}  // namespace apprentice::eval
