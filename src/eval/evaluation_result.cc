// SPDX-License-Identifier: Apache-2.0
#include "apprentice/eval/evaluation_result.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/model_file.h"

namespace apprentice::eval {

namespace {

using io::FiniteNumber;
using io::Json;
using CountMatrix = Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic>;

Json Fraction(double value, std::string_view what) { return FiniteNumber(value, what); }

Json CountsToJson(const CountMatrix& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

Json PerClassToJson(const std::vector<ClassScores>& classes) {
  Json a = Json::array();
  for (const ClassScores& c : classes) {
    Json j;
    j["label"] = c.label;
    j["support"] = c.support;
    j["predicted"] = c.predicted;
    j["precision"] = Fraction(c.precision, "precision");
    j["recall"] = Fraction(c.recall, "recall");
    j["f1"] = Fraction(c.f1, "F1");
    a.push_back(std::move(j));
  }
  return a;
}

Json SecondsToJson(const std::map<std::string, double>& seconds) {
  Json j = Json::object();
  for (const auto& [name, value] : seconds) j[name] = FiniteNumber(value, "seconds of " + name);
  return j;
}

Json MeanAndSpreadToJson(const MeanAndSpread& m, std::string_view what) {
  Json j;
  j["mean"] = FiniteNumber(m.mean, what);
  j["std"] = FiniteNumber(m.std, what);
  return j;
}

// The score `get` of every fold that scored something (a fold without a
// labelled frame has no accuracy to average).
template <typename Fold, typename Get, typename Scored>
std::vector<double> FoldValues(const std::vector<Fold>& folds, Get get, Scored scored) {
  std::vector<double> v;
  for (const Fold& f : folds) {
    if (scored(f)) v.push_back(get(f.scores));
  }
  return v;
}

bool SegmentationFoldScored(const SegmentationFold& f) { return f.scores.labelled_frames > 0; }
bool ClassificationFoldScored(const ClassificationFold& f) { return f.scores.series > 0; }

// Scores made by ScoreSegmentation / ScoreClassification with this
// vocabulary: a K x (K + 1) confusion matrix (the report indexes it).
void CheckConfusion(const CountMatrix& confusion, const LabelVocabulary& vocabulary,
                    std::string_view where) {
  const Eigen::Index k = vocabulary.size();
  if (confusion.rows() != k || confusion.cols() != k + 1) {
    throw InvalidArgument(
        fmt::format("{}: expected a {} × {} confusion matrix (scores of the {}-label vocabulary), "
                    "found {} × {}",
                    where, k, k + 1, k, confusion.rows(), confusion.cols()));
  }
}

Json Envelope(std::string_view kind, const std::string& dataset, const std::string& method,
              const std::string& protocol) {
  Json j;
  j["format"] = kEvaluationFormat;
  j["version"] = kEvaluationVersion;
  j["kind"] = kind;
  j["dataset"] = dataset;
  j["method"] = method;
  j["protocol"] = protocol;
  return j;
}

// The fold holding each held-out trial id ("" when none names it).
std::map<std::string, std::string> FoldOfTrial(const std::vector<SegmentationFold>& folds) {
  std::map<std::string, std::string> m;
  for (const SegmentationFold& f : folds) {
    for (const std::string& id : f.test_ids) m.emplace(id, f.name);
  }
  return m;
}

Json OptionalFraction(const std::optional<double>& value, std::string_view what) {
  return value ? Fraction(*value, what) : Json(nullptr);
}

// The first point's threshold is +infinity, which JSON cannot hold: null.
Json RocPointToJson(const RocPoint& p) {
  Json j;
  j["threshold"] = std::isinf(p.threshold) ? Json(nullptr) : FiniteNumber(p.threshold, "threshold");
  j["tpr"] = Fraction(p.tpr, "tpr");
  j["fpr"] = Fraction(p.fpr, "fpr");
  j["true_positives"] = p.true_positives;
  j["false_positives"] = p.false_positives;
  return j;
}

Json OpenSetScoresToJson(const OpenSetScores& s) {
  Json j;
  j["known"] = s.known;
  j["unknown"] = s.unknown;
  j["auroc"] = OptionalFraction(s.roc.auroc, "AUROC");
  j["accuracy"] = Fraction(s.accuracy, "open-set accuracy");
  j["known_accuracy"] = OptionalFraction(s.known_accuracy, "known accuracy");
  j["known_rejection_rate"] = OptionalFraction(s.known_rejection_rate, "known rejection rate");
  j["unknown_rejection_rate"] =
      OptionalFraction(s.unknown_rejection_rate, "unknown rejection rate");
  j["operating_point"] = RocPointToJson(s.operating_point);
  j["youden"] = s.youden ? RocPointToJson(*s.youden) : Json(nullptr);
  Json roc = Json::array();
  for (const RocPoint& p : s.roc.points) roc.push_back(RocPointToJson(p));
  j["roc"] = std::move(roc);
  return j;
}

void CheckClassificationFold(const ClassificationFold& f) {
  if (f.truth.size() != f.predicted.size() ||
      (!f.test_ids.empty() && f.test_ids.size() != f.truth.size())) {
    throw InvalidArgument(fmt::format(
        "fold {}: expected as many predictions and test ids as true labels ({}), found {} "
        "predictions and {} test ids",
        QuoteFound(f.name), f.truth.size(), f.predicted.size(), f.test_ids.size()));
  }
  if (f.open_set && f.open_set->answers.size() != f.truth.size()) {
    throw InvalidArgument(
        fmt::format("fold {}: expected as many open-set answers as true labels ({}), found {}",
                    QuoteFound(f.name), f.truth.size(), f.open_set->answers.size()));
  }
}

}  // namespace

Json FoldSummary(const std::vector<SegmentationFold>& folds) {
  Json j = Json::object();
  j["folds"] = std::count_if(folds.begin(), folds.end(), SegmentationFoldScored);
  for (const SegmentationMetric& m : kSegmentationMetrics) {
    const std::vector<double> v = FoldValues(
        folds, [&](const SegmentationScores& s) { return s.*m.member; }, SegmentationFoldScored);
    if (!v.empty()) j[m.key] = MeanAndSpreadToJson(MeanOverFolds(v), m.key);
  }
  return j;
}

Json FoldSummary(const std::vector<ClassificationFold>& folds) {
  Json j = Json::object();
  j["folds"] = std::count_if(folds.begin(), folds.end(), ClassificationFoldScored);
  const std::vector<double> acc = FoldValues(
      folds, [](const ClassificationScores& s) { return s.accuracy; }, ClassificationFoldScored);
  const std::vector<double> bal = FoldValues(
      folds, [](const ClassificationScores& s) { return s.balanced_accuracy; },
      ClassificationFoldScored);
  if (!acc.empty()) {
    j["accuracy"] = MeanAndSpreadToJson(MeanOverFolds(acc), "accuracy");
    j["balanced_accuracy"] = MeanAndSpreadToJson(MeanOverFolds(bal), "balanced accuracy");
  }
  // Open-set runs: the AUROC over the folds where it is defined (both known
  // and unknown test series), beside their count.
  std::vector<double> auroc;
  bool open_set = false;
  for (const ClassificationFold& f : folds) {
    if (!f.open_set) continue;
    open_set = true;
    if (f.open_set->scores.roc.auroc) auroc.push_back(*f.open_set->scores.roc.auroc);
  }
  if (open_set) {
    j["auroc_folds"] = auroc.size();
    if (!auroc.empty()) j["auroc"] = MeanAndSpreadToJson(MeanOverFolds(auroc), "AUROC");
  }
  return j;
}

Json ScoresToJson(const SegmentationScores& s) {
  Json j;
  j["trials"] = s.trials;
  j["unlabelled_trials"] = s.unlabelled_trials;
  j["frames"] = s.frames;
  j["labelled_frames"] = s.labelled_frames;
  j["correct_frames"] = s.correct_frames;
  for (const SegmentationMetric& m : kSegmentationMetrics) j[m.key] = Fraction(s.*m.member, m.key);
  j["true_segments"] = s.true_segments;
  j["predicted_segments"] = s.predicted_segments;
  Json overlaps = Json::array();
  for (size_t i = 0; i < kOverlapThresholds.size(); ++i) {
    Json o;
    o["threshold"] = kOverlapThresholds[i];
    o["true_positives"] = s.overlaps[i].true_positives;
    o["false_positives"] = s.overlaps[i].false_positives;
    o["false_negatives"] = s.overlaps[i].false_negatives;
    overlaps.push_back(std::move(o));
  }
  j["overlaps"] = std::move(overlaps);
  j["per_class"] = PerClassToJson(s.per_class);
  j["confusion"] = CountsToJson(s.confusion);
  return j;
}

Json ScoresToJson(const ClassificationScores& s) {
  Json j;
  j["series"] = s.series;
  j["correct"] = s.correct;
  j["accuracy"] = Fraction(s.accuracy, "accuracy");
  j["balanced_accuracy"] = Fraction(s.balanced_accuracy, "balanced accuracy");
  j["per_class"] = PerClassToJson(s.per_class);
  j["confusion"] = CountsToJson(s.confusion);
  return j;
}

namespace {

// The "trials" array: per-trial scores, so a reader can find the trials that
// pull a fold down.
Json TrialsToJson(const std::vector<TrialPrediction>& trials, const LabelVocabulary& vocabulary,
                  const std::map<std::string, std::string>& fold_of) {
  Json out = Json::array();
  for (const TrialPrediction& t : trials) {
    const SegmentationScores s = ScoreSegmentation(std::span(&t, 1), vocabulary);
    Json tj;
    tj["id"] = t.id;
    auto it = fold_of.find(t.id);
    tj["fold"] = it == fold_of.end() ? Json(nullptr) : Json(it->second);
    tj["frames"] = s.frames;
    tj["labelled_frames"] = s.labelled_frames;
    for (const SegmentationMetric& m : kSegmentationMetrics) {
      tj[m.key] = Fraction(s.*m.member, m.key);
    }
    tj["true_segments"] = s.true_segments;
    tj["predicted_segments"] = s.predicted_segments;
    out.push_back(std::move(tj));
  }
  return out;
}

// The "top_level" object: the same metrics for the second level.
Json TopLevelToJson(const SegmentationResult& r,
                    const std::map<std::string, std::string>& fold_of) {
  const SegmentationLevelResult& top = *r.top_level;
  const std::string what = fmt::format("top level {}", QuoteFound(top.level));
  if (top.fold_scores.size() != r.folds.size()) {
    throw InvalidArgument(fmt::format("{}: expected scores for the {} folds, found {}", what,
                                      r.folds.size(), top.fold_scores.size()));
  }
  if (top.trials.size() != r.trials.size()) {
    throw InvalidArgument(fmt::format("{}: expected the {} held-out trials, found {}", what,
                                      r.trials.size(), top.trials.size()));
  }
  for (size_t i = 0; i < top.trials.size(); ++i) {
    if (top.trials[i].id != r.trials[i].id) {
      throw InvalidArgument(fmt::format("{}: trial {} is {}, expected {}", what, i,
                                        QuoteFound(top.trials[i].id), QuoteFound(r.trials[i].id)));
    }
  }
  CheckConfusion(top.overall.confusion, top.vocabulary, what + " overall scores");
  // The folds of the top level: the result's names and held-out trials with
  // the top level's scores, so FoldSummary is the same computation.
  std::vector<SegmentationFold> folds;
  Json folds_json = Json::array();
  for (size_t i = 0; i < r.folds.size(); ++i) {
    CheckConfusion(top.fold_scores[i].confusion, top.vocabulary,
                   fmt::format("{} fold {}", what, QuoteFound(r.folds[i].name)));
    folds.push_back(
        {.name = r.folds[i].name, .test_ids = r.folds[i].test_ids, .scores = top.fold_scores[i]});
    folds_json.push_back({{"name", r.folds[i].name}, {"scores", ScoresToJson(top.fold_scores[i])}});
  }
  Json j;
  j["level"] = top.level;
  j["labels"] = top.vocabulary.names();
  j["overall"] = ScoresToJson(top.overall);
  // Only when every scored trial holds one top label (JIGSAWS' task): for
  // sequences of activities (seed 000) a trial's label is not defined, and
  // the member is left out (docs/metrics.md).
  if (const auto trial_accuracy = MajorityLabelAccuracy(top.trials, top.vocabulary)) {
    j["trial_accuracy"] = Fraction(*trial_accuracy, "trial_accuracy");
  }
  j["fold_summary"] = FoldSummary(folds);
  j["folds"] = std::move(folds_json);
  j["trials"] = TrialsToJson(top.trials, top.vocabulary, fold_of);
  return j;
}

}  // namespace

Json ToJson(const SegmentationResult& r) {
  CheckConfusion(r.overall.confusion, r.vocabulary, "overall scores");
  for (const SegmentationFold& f : r.folds) {
    CheckConfusion(f.scores.confusion, r.vocabulary, fmt::format("fold {}", QuoteFound(f.name)));
  }
  Json j = Envelope("segmentation", r.dataset, r.method, r.protocol);
  j["level"] = r.level;
  j["configuration"] = r.configuration;
  j["labels"] = r.vocabulary.names();
  j["overall"] = ScoresToJson(r.overall);
  j["fold_summary"] = FoldSummary(r.folds);
  Json folds = Json::array();
  for (const SegmentationFold& f : r.folds) {
    Json fj;
    fj["name"] = f.name;
    fj["test_ids"] = f.test_ids;
    fj["scores"] = ScoresToJson(f.scores);
    fj["details"] = f.details;
    fj["seconds"] = SecondsToJson(f.seconds);
    folds.push_back(std::move(fj));
  }
  j["folds"] = std::move(folds);
  const std::map<std::string, std::string> fold_of = FoldOfTrial(r.folds);
  j["trials"] = TrialsToJson(r.trials, r.vocabulary, fold_of);
  if (r.top_level) j["top_level"] = TopLevelToJson(r, fold_of);
  j["seconds"] = SecondsToJson(r.seconds);
  j["provenance"] = io::ProvenanceToJson(r.provenance);
  return j;
}

Json ToJson(const ClassificationResult& r) {
  CheckConfusion(r.overall.confusion, r.vocabulary, "overall scores");
  for (const ClassificationFold& f : r.folds) {
    CheckConfusion(f.scores.confusion, r.vocabulary, fmt::format("fold {}", QuoteFound(f.name)));
  }
  Json j = Envelope("classification", r.dataset, r.method, r.protocol);
  j["label_key"] = r.label_key;
  j["configuration"] = r.configuration;
  j["labels"] = r.vocabulary.names();
  j["overall"] = ScoresToJson(r.overall);
  if (r.open_set) {
    // The headline of recognition with rejection beside the closed-set
    // scores (whose "accuracy" counts every unknown series as wrong).
    const OpenSetScores& o = r.open_set->overall;
    j["overall"]["auroc"] = OptionalFraction(o.roc.auroc, "AUROC");
    j["overall"]["rejection_threshold_rule"] = r.open_set->rule;
    j["overall"]["operating_point_accuracy"] = Fraction(o.accuracy, "open-set accuracy");
    j["overall"]["open_set"] = OpenSetScoresToJson(o);
    j["overall"]["open_set"]["held_out"] = r.open_set->held_out;
  }
  j["fold_summary"] = FoldSummary(r.folds);
  Json folds = Json::array();
  for (const ClassificationFold& f : r.folds) {
    CheckClassificationFold(f);
    Json fj;
    fj["name"] = f.name;
    fj["test_ids"] = f.test_ids;
    fj["scores"] = ScoresToJson(f.scores);
    Json predictions = Json::array();
    for (size_t i = 0; i < f.truth.size(); ++i) {
      Json p;
      p["id"] = f.test_ids.empty() ? Json(nullptr) : Json(f.test_ids[i]);
      p["truth"] = r.vocabulary.Name(f.truth[i]);
      p["predicted"] =
          f.predicted[i] == kUnlabelled ? Json(nullptr) : Json(r.vocabulary.Name(f.predicted[i]));
      if (f.open_set) {
        const OpenSetAnswer& a = f.open_set->answers[i];
        p["best_class"] = r.vocabulary.Name(a.best_class);
        p["score"] = FiniteNumber(a.score, "knownness score");
        p["accepted"] = a.accepted;
      }
      predictions.push_back(std::move(p));
    }
    fj["predictions"] = std::move(predictions);
    if (f.open_set) {
      Json names = Json::array();
      for (int32_t c : f.open_set->unknown_classes) names.push_back(r.vocabulary.Name(c));
      fj["open_set"] = OpenSetScoresToJson(f.open_set->scores);
      fj["open_set"]["unknown_classes"] = std::move(names);
    }
    fj["details"] = f.details;
    fj["seconds"] = SecondsToJson(f.seconds);
    folds.push_back(std::move(fj));
  }
  j["folds"] = std::move(folds);
  j["seconds"] = SecondsToJson(r.seconds);
  j["provenance"] = io::ProvenanceToJson(r.provenance);
  return j;
}

void WriteResultJson(const std::string& path, const SegmentationResult& result) {
  io::WriteFileAtomically(path, io::DumpJson(ToJson(result)));
}

void WriteResultJson(const std::string& path, const ClassificationResult& result) {
  io::WriteFileAtomically(path, io::DumpJson(ToJson(result)));
}

int64_t CheckEvaluationHeader(const io::JsonValue& root) {
  return io::CheckFormatHeader(root, kEvaluationFormat, kEvaluationVersion, "evaluation");
}

}  // namespace apprentice::eval
