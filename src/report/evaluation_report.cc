// SPDX-License-Identifier: Apache-2.0
#include "apprentice/report/evaluation_report.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <span>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/model_file.h"
#include "apprentice/report/report.h"
#include "apprentice/report/svg.h"

namespace apprentice::report {

namespace {

using eval::ClassificationFold;
using eval::ClassificationResult;
using eval::ClassScores;
using eval::kOverlapThresholds;
using eval::MajorityLabelAccuracy;
using eval::OverlapCounts;
using eval::ScoreSegmentation;
using eval::SegmentationFold;
using eval::SegmentationLevelResult;
using eval::SegmentationMetric;
using eval::SegmentationResult;
using eval::SegmentationScores;
using eval::TrialPrediction;
using io::Json;
using CountMatrix = Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic>;

// Header of the predictions-of-kUnlabelled column of a confusion matrix.
constexpr const char* kNoLabel = "(none)";

std::string Join(const std::vector<std::string>& parts, std::string_view separator) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) out += separator;
    out += parts[i];
  }
  return out;
}

// The held-out ids of a fold, their common prefix (up to a '_') written once:
// "Knot_Tying_: B001, B002, B003" keeps the per-fold table narrow.
std::string HeldOutText(const std::vector<std::string>& ids) {
  if (ids.size() < 2) return Join(ids, ", ");
  std::string_view prefix = ids.front();
  for (const std::string& id : ids) {
    size_t n = 0;
    while (n < prefix.size() && n < id.size() && prefix[n] == id[n]) ++n;
    prefix = prefix.substr(0, n);
  }
  const size_t cut = prefix.rfind('_');
  if (cut == std::string_view::npos) return Join(ids, ", ");
  prefix = prefix.substr(0, cut + 1);
  std::vector<std::string> rest;
  for (const std::string& id : ids) rest.push_back(id.substr(prefix.size()));
  return fmt::format("{}: {}", prefix, Join(rest, ", "));
}

// The choices a reader looks for first, from a fold's details, as one short
// cell: the SVM's (C, gamma), the decoder a bare svm-hmm selected on the
// training subjects, and the HMM sizes a network chose by BIC. The rest of
// the details (tens of KB of JSON for JIGSAWS) goes to a collapsed
// <details> under the table (AddFoldDetails).
std::string ChoicesText(const Json& details) {
  if (!details.is_object()) return "";
  std::vector<std::string> parts;
  auto number = [](const Json& v) {
    return v.is_number() ? fmt::format("{:.4g}", v.get<double>()) : v.dump();
  };
  if (details.contains("c") && details.contains("gamma")) {
    // U+00A0 between a name and its value, U+2011 in "pseudo-count": the cell
    // wraps between choices only.
    parts.push_back(
        fmt::format("C\u00a0{}, γ\u00a0{}", number(details["c"]), number(details["gamma"])));
  }
  if (details.contains("hmm_selection") && details["hmm_selection"].contains("chosen")) {
    const Json& c = details["hmm_selection"]["chosen"];
    if (c.contains("decode") && c.contains("emission_weight") &&
        c.contains("transition_pseudo_count")) {
      parts.push_back(fmt::format("decoder\u00a0{}, weight\u00a0{}, pseudo\u2011count\u00a0{}",
                                  c["decode"].is_string() ? c["decode"].get<std::string>() : "?",
                                  number(c["emission_weight"]),
                                  number(c["transition_pseudo_count"])));
    }
  }
  if (details.contains("network") && details["network"].is_object()) {
    const Json& n = details["network"];
    std::vector<std::string> states;
    if (n.contains("actions") && n["actions"].is_array()) {
      for (const Json& a : n["actions"]) {
        if (a.is_object() && a.contains("states")) states.push_back(number(a["states"]));
      }
    }
    if (!states.empty()) parts.push_back("states " + Join(states, " "));  // may wrap
    if (n.contains("emission") && n["emission"] == "mixture_diagonal" &&
        n.contains("mixture_components")) {
      parts.push_back("mixtures\u00a0" + number(n["mixture_components"]));
    }
  }
  return Join(parts, "; ");
}

// One collapsed <details> per fold with its whole details object, so that the
// per-fold table stays one line per fold.
template <typename Fold>
void AddFoldDetails(Report& report, const std::vector<Fold>& folds) {
  bool any = false;
  for (const Fold& f : folds) any = any || !(f.details.is_object() && f.details.empty());
  if (!any) return;
  report.AddParagraph(
      "Everything each fold recorded about the choices made on its training folds (the "
      "result file's \"details\"); closed until opened:");
  for (const Fold& f : folds) {
    if (f.details.is_object() && f.details.empty()) continue;
    const std::string json = io::DumpJson(f.details);
    report.AddDetails(fmt::format("{}: details ({:.1f} KB of JSON)", f.name, json.size() / 1024.0),
                      json);
  }
}

void AddProvenance(Report& report, const Provenance& p) {
  if (!p.command_line.empty()) report.AddMetadata("command", p.command_line);
  report.AddMetadata("apprentice",
                     p.git_commit.empty()
                         ? p.apprentice_version
                         : fmt::format("{} ({})", p.apprentice_version, p.git_commit));
  report.AddMetadata("machine", fmt::format("{}, {} threads", p.cpu, p.threads));
}

void AddProvenanceSection(Report& report, const Provenance& p, const Json& configuration) {
  report.AddSection("Configuration and provenance");
  report.AddParagraph(
      "Every option that decided the result, as recorded in the result file's "
      "\"configuration\":");
  report.AddCode(io::DumpJson(configuration));
  const std::vector<std::string> items = {
      "apprentice version: " + p.apprentice_version,
      "git commit: " + (p.git_commit.empty() ? std::string("unknown") : p.git_commit),
      "command: " + (p.command_line.empty() ? std::string("(library call)") : p.command_line),
      "seed: " + (p.seed ? std::to_string(*p.seed) : std::string("none")),
      fmt::format("threads: {} (results do not depend on it)", p.threads),
      "CPU: " + p.cpu,
      "build flags: " + p.build_flags,
  };
  report.AddList(items);
}

// Wall clock on the calling thread, CPU time by stage summed over the folds,
// then one row per fold with a column per stage named anywhere.
template <typename Fold>
void AddTimings(Report& report, const std::map<std::string, double>& totals,
                const std::vector<Fold>& folds) {
  report.AddSection("Timings");
  if (totals.empty()) {
    report.AddParagraph("No timings were recorded.");
  } else {
    Table t({"stage", "seconds"},
            "Wall-clock time of the evaluation, measured on the calling thread (folds = all "
            "folds, run in parallel; total = the whole evaluation).");
    for (const auto& [name, value] : totals) {
      t.AddRow({Cell::Text(name), Cell::Number(value, {.decimals = 2})});
    }
    report.AddTable(t);
  }
  std::map<std::string, double> summed;
  for (const Fold& f : folds) {
    for (const auto& [name, value] : f.seconds) summed[name] += value;
  }
  if (summed.empty()) return;
  {
    // Each fold runs its stages one after another on one thread, and folds
    // run in parallel: the sum is thread time, and exceeds the wall clock
    // when more than one thread worked.
    Table t({"stage", "seconds"},
            "CPU time by stage: each fold's time in the stage summed over the folds (folds run "
            "in parallel, one thread each, so the sum can exceed the wall-clock total).");
    double all = 0.0;
    for (const auto& [name, value] : summed) {
      t.AddRow({Cell::Text(name), Cell::Number(value, {.decimals = 2})});
      all += value;
    }
    t.AddRow({Cell::Text("all stages", Emphasis::kStrong),
              Cell::Number(all, {.decimals = 2}, Emphasis::kStrong)});
    report.AddTable(t);
  }
  std::vector<std::string> header = {"fold"};
  for (const auto& [name, value] : summed) header.push_back(name);
  header.emplace_back("all stages");
  Table t(header, "Seconds per fold and stage (each fold on one thread).");
  for (const Fold& f : folds) {
    std::vector<Cell> row = {Cell::Text(f.name)};
    double all = 0.0;
    for (const auto& [name, value] : summed) {
      auto it = f.seconds.find(name);
      row.push_back(it == f.seconds.end() ? Cell::Number(std::numeric_limits<double>::quiet_NaN())
                                          : Cell::Number(it->second, {.decimals = 2}));
      if (it != f.seconds.end()) all += it->second;
    }
    row.push_back(Cell::Number(all, {.decimals = 2}, Emphasis::kStrong));
    t.AddRow(std::move(row));
  }
  report.AddTable(t);
}

void AddPerClass(Report& report, const std::vector<ClassScores>& classes, std::string_view unit,
                 const std::string& title = "Per class") {
  report.AddSection(title);
  Table t({"label", "support", "predicted", "precision", "recall", "F1"},
          fmt::format("Per-class precision, recall and F1 over the pooled {} of every held-out "
                      "fold; precision is 0 for a class never predicted, recall 0 for a class "
                      "without true {}.",
                      unit, unit));
  for (const ClassScores& c : classes) {
    t.AddRow({Cell::Text(c.label), Cell::Integer(c.support), Cell::Integer(c.predicted),
              Cell::Percent(c.precision), Cell::Percent(c.recall), Cell::Percent(c.f1)});
  }
  report.AddTable(t);
}

// Row-normalised heat map (counts in the row labels) and the count table.
void AddConfusion(Report& report, const CountMatrix& confusion, const LabelVocabulary& vocabulary,
                  std::string_view unit, const std::string& title = "Confusion matrix") {
  report.AddSection(title);
  const Eigen::Index k = vocabulary.size();
  // The kUnlabelled column only when some prediction was kUnlabelled.
  const bool none_column = confusion.cols() > k && confusion.col(k).sum() > 0;
  const Eigen::Index cols = none_column ? k + 1 : k;
  std::vector<std::string> rows, columns = vocabulary.names();
  if (none_column) columns.push_back(kNoLabel);
  for (Eigen::Index r = 0; r < k; ++r) {
    rows.push_back(
        fmt::format("{} ({})", vocabulary.names()[static_cast<size_t>(r)], confusion.row(r).sum()));
  }
  const Eigen::MatrixXd values = confusion.leftCols(cols).cast<double>();
  report.AddFigure(HeatMap(values, rows, columns,
                           {.x_title = "predicted",
                            .y_title = "true",
                            .format = CellFormat::kPercent,
                            .normalise_rows = true}),
                   fmt::format("Confusion matrix over the pooled {} of every held-out fold, as "
                               "fractions of each true label (its count in brackets){}.",
                               unit, none_column ? "; (none) = no label predicted" : ""));
  std::vector<std::string> header = {"true \\ predicted"};
  header.insert(header.end(), columns.begin(), columns.end());
  Table t(header, fmt::format("Confusion matrix in {}.", unit));
  for (Eigen::Index r = 0; r < k; ++r) {
    std::vector<Cell> row = {Cell::Text(vocabulary.names()[static_cast<size_t>(r)])};
    for (Eigen::Index c = 0; c < cols; ++c) {
      row.push_back(Cell::Integer(confusion(r, c), c == r ? Emphasis::kStrong : Emphasis::kNone));
    }
    t.AddRow(std::move(row));
  }
  report.AddTable(t);
}

std::vector<TimelineSegment> TimelineOf(const LabelTrack& track,
                                        const LabelVocabulary& vocabulary) {
  std::vector<TimelineSegment> out;
  for (const Segment& s : Segments::FromTrack(track)) {
    out.push_back({.start = static_cast<double>(s.start),
                   .end = static_cast<double>(s.end),
                   .label = vocabulary.Name(s.label)});
  }
  return out;
}

const TrialPrediction* ChooseTrial(const SegmentationResult& result, const std::string& id) {
  for (const TrialPrediction& t : result.trials) {
    if (!id.empty() && t.id == id) return &t;
    if (id.empty() && std::any_of(t.truth.labels().begin(), t.truth.labels().end(),
                                  [](int32_t l) { return l != kUnlabelled; })) {
      return &t;
    }
  }
  if (!id.empty()) {
    throw InvalidArgument(fmt::format(
        "timeline trial: expected the id of a held-out trial, found {}", QuoteFound(id)));
  }
  return result.trials.empty() ? nullptr : &result.trials.front();
}

void AddTimeline(Report& report, const SegmentationResult& result, const std::string& id) {
  report.AddSection("Timeline of one trial");
  const TrialPrediction* trial = ChooseTrial(result, id);
  if (trial == nullptr) {
    report.AddParagraph("No held-out trial to show.");
    return;
  }
  const SegmentationScores s = ScoreSegmentation(std::span(trial, 1), result.vocabulary);
  const std::string level = result.level.empty() ? std::string("labels") : result.level;
  std::vector<TimelineRow> rows = {
      {.name = "truth", .segments = TimelineOf(trial->truth, result.vocabulary)},
      {.name = "predicted", .segments = TimelineOf(trial->predicted, result.vocabulary)},
  };
  std::vector<std::string> labels = result.vocabulary.names();
  std::string top_text;
  if (result.top_level) {
    // The same trial's top level above its rows (ToJson checked the order).
    const SegmentationLevelResult& top = *result.top_level;
    const TrialPrediction& t = top.trials[static_cast<size_t>(trial - result.trials.data())];
    rows.insert(
        rows.begin(),
        {{.name = top.level + " truth", .segments = TimelineOf(t.truth, top.vocabulary)},
         {.name = top.level + " predicted", .segments = TimelineOf(t.predicted, top.vocabulary)}});
    rows[2].name = level + " truth";
    rows[3].name = level + " predicted";
    for (const std::string& name : top.vocabulary.names()) {
      if (std::find(labels.begin(), labels.end(), name) == labels.end()) labels.push_back(name);
    }
    const SegmentationScores ts = ScoreSegmentation(std::span(&t, 1), top.vocabulary);
    top_text = fmt::format("; {} frame accuracy {:.1f} %", top.level, 100 * ts.frame_accuracy);
  }
  SegmentTimelineOptions options{.x_title = "frame", .labels = labels};
  if (trial->truth.num_frames() > 0) {
    options.x_min = 0.0;
    options.x_max = static_cast<double>(trial->truth.num_frames());
  }
  report.AddFigure(
      SegmentTimeline(rows, options),
      fmt::format("Trial {}: true and predicted {} over its {} frames (gaps = no label); frame "
                  "accuracy {:.1f} %, edit {:.1f} %, F1@25 {:.1f} %, {} true and {} predicted "
                  "segments{}.",
                  trial->id, level, trial->truth.num_frames(), 100 * s.frame_accuracy,
                  100 * s.edit_score, 100 * s.f1_25, s.true_segments, s.predicted_segments,
                  top_text));
}

// The top level of a two-level method: its scores, per class and confusion.
void AddTopLevel(Report& report, const SegmentationResult& r) {
  const SegmentationLevelResult& top = *r.top_level;
  report.AddSection(fmt::format("Top level: {}", top.level));
  const std::optional<double> trial_accuracy = MajorityLabelAccuracy(top.trials, top.vocabulary);
  report.AddParagraph(RichText(fmt::format(
      "The method decoded two label levels at once; these are the scores of the top level "
      "\"{}\" (the tables above are those of \"{}\"). {}",
      top.level, r.level,
      trial_accuracy
          ? fmt::format("Trial accuracy: the fraction of held-out trials whose most frequent "
                        "predicted {} label is their true one.",
                        top.level)
          : fmt::format("No trial accuracy: held-out trials hold several {} labels each (a "
                        "sequence of them), so a trial has no single {} to recognise; the frame "
                        "scores below are the measure.",
                        top.level, top.level))));
  Table t({"metric", "pooled"}, fmt::format("{} on {} ({}): scores of the level \"{}\" (percent).",
                                            r.method, r.dataset, r.protocol, top.level));
  t.AddRow({Cell::Text("trial accuracy"),
            trial_accuracy ? Cell::Percent(*trial_accuracy, 1, Emphasis::kStrong)
                           : Cell::Text(eval::NoTrialAccuracyReason(top.level))});
  for (const SegmentationMetric& m : eval::kSegmentationMetrics) {
    t.AddRow({Cell::Text(m.title), Cell::Percent(top.overall.*m.member, 1, Emphasis::kStrong)});
  }
  report.AddTable(t);
  AddPerClass(report, top.overall.per_class, "frames", fmt::format("Per class ({})", top.level));
  AddConfusion(report, top.overall.confusion, top.vocabulary, "frames",
               fmt::format("Confusion matrix ({})", top.level));
}

}  // namespace

std::string ReportHtml(const SegmentationResult& r, const std::string& timeline_trial) {
  eval::ToJson(r);  // the same validation as the result file
  Report report(fmt::format("{} on {}, {}", r.method, r.dataset, r.protocol));
  report.set_subtitle(fmt::format(
      "Action segmentation at label level \"{}\": {} held-out trials in {} folds, {} labelled "
      "frames.",
      r.level, r.overall.trials, r.folds.size(), r.overall.labelled_frames));
  AddProvenance(report, r.provenance);

  report.AddSection("Overall");
  report.AddParagraph(RichText(
      "Decoding ran on whole trials; scores count labelled frames only. Frame accuracy is pooled "
      "over all labelled frames of the held-out trials, the segmental edit score averaged over "
      "trials, F1@k computed from true/false positives and false negatives summed over trials "
      "(MS-TCN's evaluation; definitions in docs/metrics.md). The mean and standard deviation "
      "over folds are what JIGSAWS papers usually report for LOUO."));
  {
    const Json summary = eval::FoldSummary(r.folds);
    Table t(
        {"metric", "pooled", "mean over folds", "std over folds"},
        fmt::format("{} on {} ({}): overall scores (percent).", r.method, r.dataset, r.protocol));
    for (const SegmentationMetric& m : eval::kSegmentationMetrics) {
      const bool has = summary.contains(m.key);
      const double nan = std::numeric_limits<double>::quiet_NaN();
      t.AddRow({Cell::Text(m.title), Cell::Percent(r.overall.*m.member, 1, Emphasis::kStrong),
                Cell::Percent(has ? summary[m.key]["mean"].get<double>() : nan),
                Cell::Percent(has ? summary[m.key]["std"].get<double>() : nan)});
    }
    report.AddTable(t);
    Table c({"count", "value"}, "What the scores are computed over.");
    c.AddRow({Cell::Text("held-out trials"), Cell::Integer(r.overall.trials)});
    c.AddRow({Cell::Text("trials without a labelled frame (not scored)"),
              Cell::Integer(r.overall.unlabelled_trials)});
    c.AddRow({Cell::Text("frames decoded"), Cell::Integer(r.overall.frames)});
    c.AddRow({Cell::Text("labelled frames scored"), Cell::Integer(r.overall.labelled_frames)});
    c.AddRow({Cell::Text("true segments"), Cell::Integer(r.overall.true_segments)});
    c.AddRow({Cell::Text("predicted segments"), Cell::Integer(r.overall.predicted_segments)});
    for (size_t i = 0; i < kOverlapThresholds.size(); ++i) {
      const OverlapCounts& o = r.overall.overlaps[i];
      c.AddRow({Cell::Text(fmt::format("tp / fp / fn at IoU {}", kOverlapThresholds[i])),
                Cell::Text(fmt::format("{} / {} / {}", o.true_positives, o.false_positives,
                                       o.false_negatives))});
    }
    report.AddTable(c);
  }

  report.AddSection("Per fold");
  {
    Table t({"fold", "trials", "labelled frames", "accuracy", "edit", "F1@10", "F1@25", "F1@50",
             "segments true / predicted", "chosen", "held out"},
            "Scores of each fold over its held-out trials (percent); chosen = the choices made "
            "on the training folds (all of them in the details below).");
    for (const SegmentationFold& f : r.folds) {
      const SegmentationScores& s = f.scores;
      t.AddRow({Cell::Text(f.name), Cell::Integer(s.trials), Cell::Integer(s.labelled_frames),
                Cell::Percent(s.frame_accuracy), Cell::Percent(s.edit_score),
                Cell::Percent(s.f1_10), Cell::Percent(s.f1_25), Cell::Percent(s.f1_50),
                Cell::Text(fmt::format("{} / {}", s.true_segments, s.predicted_segments)),
                Cell::Text(ChoicesText(f.details)), Cell::Text(HeldOutText(f.test_ids))});
    }
    report.AddTable(t);
    AddFoldDetails(report, r.folds);
  }
  const std::string suffix = r.top_level ? fmt::format(" ({})", r.level) : std::string();
  AddPerClass(report, r.overall.per_class, "frames", "Per class" + suffix);
  AddConfusion(report, r.overall.confusion, r.vocabulary, "frames", "Confusion matrix" + suffix);
  if (r.top_level) AddTopLevel(report, r);
  AddTimeline(report, r, timeline_trial);
  AddTimings(report, r.seconds, r.folds);
  AddProvenanceSection(report, r.provenance, r.configuration);
  return report.ToHtml();
}

std::string ReportHtml(const ClassificationResult& r) {
  eval::ToJson(r);  // the same validation as the result file
  Report report(fmt::format("{} on {}, {}", r.method, r.dataset, r.protocol));
  report.set_subtitle(fmt::format("Isolated classification of \"{}\": {} series in {} folds.",
                                  r.label_key, r.overall.series, r.folds.size()));
  AddProvenance(report, r.provenance);

  report.AddSection("Overall");
  report.AddParagraph(
      "One label per series. Accuracy is pooled over the held-out series of every fold; "
      "balanced accuracy is the mean recall over the classes with a true series (definitions "
      "in docs/metrics.md).");
  {
    const Json summary = eval::FoldSummary(r.folds);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool has = summary.contains("accuracy");
    Table t({"metric", "pooled", "mean over folds", "std over folds"},
            fmt::format("{} on {} ({}): overall scores (percent) over {} series, {} correct.",
                        r.method, r.dataset, r.protocol, r.overall.series, r.overall.correct));
    t.AddRow({Cell::Text("accuracy"), Cell::Percent(r.overall.accuracy, 1, Emphasis::kStrong),
              Cell::Percent(has ? summary["accuracy"]["mean"].get<double>() : nan),
              Cell::Percent(has ? summary["accuracy"]["std"].get<double>() : nan)});
    t.AddRow({Cell::Text("balanced accuracy"),
              Cell::Percent(r.overall.balanced_accuracy, 1, Emphasis::kStrong),
              Cell::Percent(has ? summary["balanced_accuracy"]["mean"].get<double>() : nan),
              Cell::Percent(has ? summary["balanced_accuracy"]["std"].get<double>() : nan)});
    report.AddTable(t);
  }
  report.AddSection("Per fold");
  {
    Table t({"fold", "series", "correct", "accuracy", "balanced accuracy", "chosen"},
            "Scores of each fold over its held-out series (percent); chosen = the choices made "
            "on the training folds (all of them in the details below).");
    for (const ClassificationFold& f : r.folds) {
      t.AddRow({Cell::Text(f.name), Cell::Integer(f.scores.series), Cell::Integer(f.scores.correct),
                Cell::Percent(f.scores.accuracy), Cell::Percent(f.scores.balanced_accuracy),
                Cell::Text(ChoicesText(f.details))});
    }
    report.AddTable(t);
    AddFoldDetails(report, r.folds);
  }
  AddPerClass(report, r.overall.per_class, "series");
  AddConfusion(report, r.overall.confusion, r.vocabulary, "series");
  AddTimings(report, r.seconds, r.folds);
  AddProvenanceSection(report, r.provenance, r.configuration);
  return report.ToHtml();
}

void WriteReport(const std::string& path, const SegmentationResult& result,
                 const std::string& timeline_trial) {
  io::WriteFileAtomically(path, ReportHtml(result, timeline_trial));
}

void WriteReport(const std::string& path, const ClassificationResult& result) {
  io::WriteFileAtomically(path, ReportHtml(result));
}

}  // namespace apprentice::report
