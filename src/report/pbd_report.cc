// SPDX-License-Identifier: Apache-2.0
#include "apprentice/report/pbd_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "apprentice/report/svg.h"

namespace apprentice::report {

namespace {

namespace fs = std::filesystem;
// The page shows pbd's evaluation types throughout.
using namespace apprentice::pbd;  // NOLINT(google-build-using-namespace)

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string ProtocolTitle(const std::string& protocol) {
  return protocol == "seed" ? "seed protocol" : "held-out subjects";
}

std::string ProtocolText(const std::string& protocol) {
  return protocol == "seed"
             ? "Seed protocol (as seed 003 §4 reports): models from every demonstration, "
               "single operations by leave-one-out, processes segmented and classified with the "
               "weights and orders optimised on the same processes."
             : "Held-out subjects: for each of the subjects, the models, the confusion matrix and "
               "the weights are trained on the other subjects' demonstrations and processes and "
               "evaluated on that subject's, which none of them saw; results pooled over the "
               "folds.";
}

struct MetricDef {
  const char* key;
  const char* label;
  bool higher_is_better;
  const char* published_text;  // "" = not published
};

// Seed 003 section 4: the metrics in the seed's order, with how the paper states
// its figure.
const std::vector<MetricDef>& Metrics() {
  static const std::vector<MetricDef> kDefs = {
      {"operation_accuracy", "single-operation recognition", true, "≈ 76.4%"},
      {"op_perfect", "op_perfect", true, "≈ 40%"},
      {"op_100", "op_100", true, "≈ 70%"},
      {"op_50", "op_50", true, "> 95%"},
      {"wrong_op", "wrong_op", false, ""},
      {"loc_perfect", "loc_perfect", true, "≈ 35%"},
      {"loc_100", "loc_100", true, ""},
      {"proc_classification", "proc_classification", true, "> 70%"},
      {"proc_perfect", "proc_perfect", true, "≈ 50%"},
      {"proc_classification5", "proc_classification5", true, "≈ 90%"},
      {"proc_perfect5", "proc_perfect5", true, "≈ 75%"},
      {"performance", "performance P", true, ""},
  };
  return kDefs;
}

// What the page writes for a metric without cases (no process, nothing
// segmented, no group of five): never 0, which would read as a measured failure.
constexpr const char* kUndefined = "–";

// The metric `key`; std::nullopt where it has no cases.
std::optional<double> MetricValue(const ProcessMetrics& m, double accuracy, std::string_view key) {
  if (key == "operation_accuracy") {
    if (std::isnan(accuracy)) return std::nullopt;  // no object to average
    return accuracy;
  }
  if (key == "op_perfect") return m.op_perfect;
  if (key == "op_100") return m.op_100;
  if (key == "op_50") return m.op_50;
  if (key == "wrong_op") return m.wrong_op;
  if (key == "loc_perfect") return m.loc_perfect;
  if (key == "loc_100") return m.loc_100;
  if (key == "proc_classification") return m.proc_classification;
  if (key == "proc_perfect") return m.proc_perfect;
  if (key == "proc_classification5") return m.proc_classification5;
  if (key == "proc_perfect5") return m.proc_perfect5;
  return m.performance;
}

std::string Fixed3(const std::optional<double>& v) {
  return v ? fmt::format("{:.3f}", *v) : std::string(kUndefined);
}

// Mean single-operation accuracy over the objects other than `excluded`.
double Accuracy(const Evaluation& ev, std::string_view excluded = "") {
  double sum = 0;
  int n = 0;
  for (const auto& o : ev.objects) {
    if (o.object == excluded || o.operations.counts.sum() == 0) continue;
    sum += o.operations.Accuracy();
    ++n;
  }
  return n > 0 ? sum / n : kNaN;
}

std::string Join(const std::vector<std::string>& parts, std::string_view sep) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : std::string(sep)) + p;
  return out;
}

void AddSummary(Report& report, const std::vector<Evaluation>& evaluations) {
  report.AddSection("Summary");
  report.AddParagraph(
      "Seed 003 states its process figures as averages over the objects without the "
      "screwdriver (§4.2) and its single-operation figure over all objects (§4.1); the tables "
      "below compare like with like: single-operation recognition over every object, the "
      "process metrics without the screwdriver. The next section has every object.");
  const auto& published = PublishedFigures();
  for (const auto& ev : evaluations) {
    report.AddSubsection(ProtocolTitle(ev.protocol));
    report.AddParagraph(ProtocolText(ev.protocol));
    const ProcessMetrics m = PooledMetrics(ev, "screwdriver");
    std::vector<ComparisonRow> rows;
    for (const auto& d : Metrics()) {
      ComparisonRow r;
      r.metric = d.label;
      r.value = MetricValue(m, ev.operation_accuracy, d.key).value_or(kNaN);
      if (auto it = published.find(d.key); it != published.end()) {
        r.published = it->second;
        r.published_text = d.published_text;
      }
      r.higher_is_better = d.higher_is_better;
      if (std::string_view(d.key) == "performance") continue;  // not a percentage
      rows.push_back(r);
    }
    ComparisonOptions options;
    options.caption = fmt::format(
        "{}: apprentice on the built-in demonstrator against the figures seed 003 publishes "
        "for its own recordings (percent; process metrics without the screwdriver, {} "
        "processes, {} groups of five; {} where a metric has no cases). P = {}.",
        ProtocolTitle(ev.protocol), m.processes, m.groups, kUndefined, Fixed3(m.performance));
    options.tolerance = 0.02;
    options.missing_text = kUndefined;
    report.AddTable(ComparisonTable(rows, options));
  }
  // One bar chart with every protocol beside the published figures.
  std::vector<std::string> categories;
  std::vector<BarSeries> series;
  for (const auto& d : Metrics()) {
    if (published.count(d.key) != 0) categories.push_back(d.label);
  }
  for (const auto& ev : evaluations) {
    BarSeries s{.name = "apprentice, " + ProtocolTitle(ev.protocol)};
    const ProcessMetrics m = PooledMetrics(ev, "screwdriver");
    for (const auto& d : Metrics()) {
      if (published.count(d.key) != 0)
        s.values.push_back(MetricValue(m, ev.operation_accuracy, d.key).value_or(kNaN));
    }
    series.push_back(std::move(s));
  }
  BarSeries pub{.name = "seed 003 published"};
  for (const auto& d : Metrics()) {
    if (auto it = published.find(d.key); it != published.end()) pub.values.push_back(it->second);
  }
  series.push_back(std::move(pub));
  report.AddFigure(BarChart(categories, series,
                            {.y_title = "percent", .percent = true, .missing_text = kUndefined}),
                   "The metrics of seed 003 §4 (process metrics without the screwdriver) beside "
                   "the seed's published figures.");
}

// Held-out subjects: the operations a fold trained without (no other subject
// demonstrated them) and the held-out recordings that were not evaluated.
void AddLeftOut(Report& report, const Evaluation& ev) {
  Table table({"object", "held-out subject", "operation", "demonstrations", "processes"},
              fmt::format("{}: operations left out of a fold because no other subject "
                          "demonstrated them; the held-out subject's demonstrations of them and "
                          "processes needing them were not evaluated (docs/pbd.md section 6.1).",
                          ProtocolTitle(ev.protocol)));
  bool any = false;
  for (const auto& o : ev.objects) {
    for (const auto& f : o.folds) {
      for (const auto& l : f.left_out) {
        table.AddRow({Cell::Text(o.object), Cell::Text(f.subject), Cell::Text(l.operation),
                      Cell::Integer(l.demonstrations), Cell::Integer(l.processes)});
        any = true;
      }
    }
  }
  if (any) report.AddTable(table);
}

// One column per object (and the pooled ones), one row per metric: thirteen
// metrics side by side would be twice the page width, nine objects fit.
void AddPerObject(Report& report, const std::vector<Evaluation>& evaluations) {
  report.AddSection("Per object");
  for (const auto& ev : evaluations) {
    struct Column {
      std::string name;
      ProcessMetrics metrics;
      double accuracy;
    };
    std::vector<Column> columns;
    for (const auto& o : ev.objects) {
      // NaN: held-out subjects recognised none of its demonstrations.
      columns.push_back(
          {o.object, o.metrics, o.operations.counts.sum() > 0 ? o.operations.Accuracy() : kNaN});
    }
    columns.push_back({"all objects", ev.overall, ev.operation_accuracy});
    columns.push_back(
        {"without screwdriver", PooledMetrics(ev, "screwdriver"), Accuracy(ev, "screwdriver")});
    std::vector<std::string> header = {"metric"};
    for (const Column& c : columns) header.push_back(c.name);
    Table table(header, fmt::format("{}: every metric of every object (percent; P as a "
                                    "number; {} where a metric has no cases: no process, "
                                    "nothing segmented or no group of five).",
                                    ProtocolTitle(ev.protocol), kUndefined));
    const size_t pooled = ev.objects.size();  // the first pooled column
    for (const auto& d : Metrics()) {
      std::vector<Cell> cells = {Cell::Text(d.label)};
      for (size_t k = 0; k < columns.size(); ++k) {
        const std::optional<double> v = MetricValue(columns[k].metrics, columns[k].accuracy, d.key);
        const Emphasis emphasis = k >= pooled ? Emphasis::kStrong : Emphasis::kNone;
        if (!v) {
          cells.push_back(
              {.text = kUndefined, .numeric = true, .missing = true, .emphasis = emphasis});
        } else if (std::string_view(d.key) == "performance") {
          cells.push_back(
              Cell::Number(*v, {.style = NumberStyle::kFixed, .decimals = 3}, emphasis));
        } else {
          cells.push_back(Cell::Percent(*v, 1, emphasis));
        }
      }
      table.AddRow(std::move(cells));
    }
    // The counts say why a metric has no cases.
    const auto count_row = [&](const char* label, int64_t ProcessMetrics::*count) {
      std::vector<Cell> row = {Cell::Text(label)};
      for (size_t k = 0; k < columns.size(); ++k) {
        row.push_back(Cell::Integer(columns[k].metrics.*count,
                                    k >= pooled ? Emphasis::kStrong : Emphasis::kNone));
      }
      table.AddRow(std::move(row));
    };
    count_row("processes", &ProcessMetrics::processes);
    count_row("segmented operations", &ProcessMetrics::segmented);
    count_row("groups of five", &ProcessMetrics::groups);
    report.AddTable(table);
    AddLeftOut(report, ev);
  }
}

void AddConfusions(Report& report, const std::vector<Evaluation>& evaluations) {
  report.AddSection("Single-operation recognition");
  report.AddParagraph(
      "Rows: the operation performed; columns: the operation recognised (§3.2.3), as "
      "fractions of the row. Under the seed protocol every demonstration is recognised by "
      "the models trained without it (leave-one-out, §3.2.2); with held-out subjects by "
      "models that never saw the subject. Seed 003 Fig. 13–14 show the same matrices for "
      "its recordings.");
  for (const auto& ev : evaluations) {
    report.AddSubsection(ProtocolTitle(ev.protocol));
    for (const auto& o : ev.objects) {
      const auto& ops = o.operations.operations;
      const bool cases = o.operations.counts.sum() > 0;  // held-out subjects may leave none
      report.AddFigure(
          HeatMap(o.operations.counts, ops, ops,
                  {.title = o.object,
                   .x_title = "recognised as",
                   .y_title = "performed",
                   .format = CellFormat::kPercent,
                   .normalise_rows = true}),
          fmt::format("{}, {}: single-operation confusion matrix; accuracy {} over {} "
                      "demonstrations.",
                      o.object, ProtocolTitle(ev.protocol),
                      cases ? fmt::format("{:.1f} %", 100 * o.operations.Accuracy()) : kUndefined,
                      static_cast<int64_t>(o.operations.counts.sum())));
    }
  }
}

// Seed 003 Fig. 16: the probability timelines of one segmented process.
void AddTimelines(Report& report, const InformationSystem& system, const Evaluation& ev) {
  // The hammer's G-H-P as in the seed's figure when present, else the first object's example.
  const ObjectEvaluation* chosen = nullptr;
  for (const auto& o : ev.objects) {
    if (!o.example) continue;
    if (chosen == nullptr) chosen = &o;
    if (o.object == "hammer_big") {
      chosen = &o;
      break;
    }
  }
  if (chosen == nullptr) return;
  report.AddSection("Segmentation of one process");
  const ProcessResult& r = *chosen->example;
  const ObjectEntry& entry = system.object(chosen->object);
  const std::vector<std::string> ops = [&] {
    std::vector<std::string> v;
    for (const auto& op : entry.spec.operations) v.push_back(op.code);
    return v;
  }();
  // Times of the fitted curves: the timeline axis is not stored in the
  // segmentation, so it is recomputed from the recording.
  const ProcessEntry* process = nullptr;
  for (const auto& p : entry.processes) {
    if (p.folder_name == chosen->example_id) process = &p;
  }
  if (process == nullptr) return;
  const ObjectSystem trained = LoadObjectSystem(system, entry);
  const ObjectModel& model = trained.model;
  const PrimitiveRecording rec = system.ReadRecording(process->recording, model.variables());
  const Timelines timelines = ComputeTimelines(model, rec);
  report.AddParagraph(RichText("Process ")
                          .Code(chosen->example_id)
                          .Plain(fmt::format(" of object {} (truth {}; {} protocol). Algorithm 1 "
                                             "fits one polynomial of order {} to every curve; "
                                             "an operation starts at a maximum of its starting "
                                             "curve when its transition curve leads the next {} "
                                             "points above 30 %.",
                                             chosen->object, Join(chosen->example_truth, " - "),
                                             ev.protocol, r.segmentation.order, 4)));
  std::vector<TruthSegment> truth;
  const fs::path truth_file = fs::path(process->recording.folder) / "truth.json";
  std::error_code ec;
  if (fs::exists(truth_file, ec)) truth = ReadTruthFile(truth_file.string());
  std::vector<Span> spans;
  for (const auto& t : truth)
    spans.push_back({.start = t.start_s, .end = t.end_s, .label = t.operation});
  std::vector<Marker> markers;
  for (const auto& s : r.segmentation.operations) {
    markers.push_back({.x = s.start_s, .label = ops[static_cast<size_t>(s.operation)]});
  }
  auto chart = [&](const Eigen::MatrixXd& raw, const Eigen::MatrixXd& fit, const std::string& what,
                   bool threshold) {
    std::vector<Series> series;
    for (size_t k = 0; k < ops.size(); ++k) {
      Series s{.name = ops[k], .colour = k};
      Series d{.name = ops[k] + " (raw)", .dashed = true, .colour = k};
      for (size_t t = 0; t < timelines.times.size(); ++t) {
        const auto K = static_cast<Eigen::Index>(k);
        const auto T = static_cast<Eigen::Index>(t);
        s.x.push_back(timelines.times[t]);
        d.x.push_back(timelines.times[t]);
        s.y.push_back(T < fit.cols() ? fit(K, T) : kNaN);
        d.y.push_back(raw(K, T));
      }
      series.push_back(std::move(s));
      series.push_back(std::move(d));
    }
    LineChartOptions options{.title = what,
                             .x_title = "time (s)",
                             .y_title = "probability share",
                             .y_percent = true,
                             .markers = markers,
                             .spans = spans};
    if (threshold) {
      options.threshold = 0.3;
      options.threshold_label = "30 %";
    }
    return LineChart(series, options);
  };
  report.AddFigure(chart(timelines.initial, r.segmentation.initial_fit,
                         "starting probability per operation", false),
                   "Starting probabilities (Algorithm 1 line 14, dashed) and their polynomial fit "
                   "(solid); vertical markers: the segmented operation starts; shaded: the true "
                   "operations.");
  report.AddFigure(chart(timelines.transition, r.segmentation.transition_fit,
                         "transition probability per operation", true),
                   "Transition probabilities (line 15, dashed) and their fit (solid) with the 30 % "
                   "acceptance level of line 34.");
  std::vector<TimelineRow> rows(2);
  rows[0].name = "truth";
  for (const auto& t : truth) rows[0].segments.push_back({t.start_s, t.end_s, t.operation});
  rows[1].name = "segmented";
  for (const auto& s : r.segmentation.operations) {
    rows[1].segments.push_back({s.start_s, s.end_s, ops[static_cast<size_t>(s.operation)]});
  }
  report.AddFigure(SegmentTimeline(rows, {.labels = ops}),
                   "The true operations and the segmentation on one time axis.");
}

void AddSettings(Report& report, const std::vector<Evaluation>& evaluations) {
  if (evaluations.empty()) return;
  report.AddSection("Variable weights and orders");
  report.AddParagraph(
      "§3.2.2's coordinate search: for each variable in turn, its model order (1–3) and then "
      "its weight are changed while the performance P of the process segmentation improves. "
      "Weights are shown normalised to sum 1, with the order in brackets (as seed 003 Fig. 15).");
  const Evaluation& ev = evaluations.front();
  std::vector<std::string> variables;
  for (const auto& o : ev.objects) {
    for (const auto& s : o.optimisation.settings) {
      if (std::find(variables.begin(), variables.end(), s.variable) == variables.end()) {
        variables.push_back(s.variable);
      }
    }
  }
  std::vector<std::string> header = {"object"};
  header.insert(header.end(), variables.begin(), variables.end());
  header.push_back("P");
  Table table(header, fmt::format("Optimised weight (order) of every variable, {}.",
                                  ProtocolTitle(ev.protocol)));
  for (const auto& o : ev.objects) {
    double total = 0;
    for (const auto& s : o.optimisation.settings) total += s.weight;
    std::vector<Cell> cells = {Cell::Text(o.object)};
    for (const auto& v : variables) {
      auto it = std::find_if(o.optimisation.settings.begin(), o.optimisation.settings.end(),
                             [&](const VariableSetting& s) { return s.variable == v; });
      if (it == o.optimisation.settings.end()) {
        cells.push_back(Cell::Text("-"));
      } else {
        // Numeric: right-aligned and unbroken, so "0.12 (2)" never wraps.
        cells.push_back(
            {.text = fmt::format("{:.2f} ({})", total > 0 ? it->weight / total : 0.0, it->order),
             .numeric = true});
      }
    }
    // Without processes there was nothing to search over: P has no cases.
    if (o.metrics.processes == 0) {
      cells.push_back({.text = kUndefined, .numeric = true, .missing = true});
    } else {
      cells.push_back(Cell::Number(o.optimisation.performance, {.decimals = 3}));
    }
    table.AddRow(std::move(cells));
  }
  report.AddTable(table);
  std::vector<Series> series;
  for (size_t k = 0; k < ev.objects.size(); ++k) {
    const auto& o = ev.objects[k];
    if (o.metrics.processes == 0) continue;  // no search: no trace to draw
    Series s{.name = o.object, .colour = k};
    double best = -std::numeric_limits<double>::infinity();
    for (const auto& t : o.optimisation.trace) {
      if (t.accepted) best = t.performance;
      s.x.push_back(t.iteration);
      s.y.push_back(best);
    }
    series.push_back(std::move(s));
  }
  if (series.empty()) return;
  report.AddFigure(LineChart(series, {.title = "weight and order search",
                                      .x_title = "evaluation",
                                      .y_title = "performance P (best so far)",
                                      .step = true}),
                   "The best performance P found after each evaluation of the coordinate "
                   "search, per object.");
}

}  // namespace

Report EvaluationReport(const InformationSystem& system, const std::vector<Evaluation>& evaluations,
                        const Provenance& provenance) {
  Report report("apprentice — programming by demonstration (seed 003): evaluation");
  report.set_subtitle(
      "Operations, processes and locations recognised from data-glove and wrist-tracker "
      "recordings, with the metrics of seed 003 §4.");
  report.AddMetadata("command",
                     provenance.command_line.empty() ? "(library call)" : provenance.command_line);
  report.AddMetadata("apprentice",
                     fmt::format("{} ({})", provenance.apprentice_version, provenance.git_commit));
  report.AddMetadata("machine", fmt::format("{}, {} threads", provenance.cpu, provenance.threads));
  report.AddMetadata("information system", system.root);
  if (system.generator && system.generator->is_object()) {
    const io::Json& g = *system.generator;
    auto get = [&](const char* key) {
      return g.contains(key) ? g.at(key).dump() : std::string("?");
    };
    std::string version = "?";
    if (g.contains("config") && g.at("config").contains("version")) {
      version = g.at("config").at("version").dump();
    }
    report.AddMetadata(
        "data", fmt::format("built-in demonstrator version {}, seed {}, {} subjects, {} "
                            "demonstrations per operation, {} processes per object",
                            version, get("seed"), get("subjects"), get("demos_per_operation"),
                            get("processes_per_object")));
    report.AddParagraph(
        "These recordings come from apprentice's built-in demonstrator (docs/demonstrator.md): "
        "simulated people and sensors whose numbers follow published specifications and were "
        "never tuned to the recogniser. Results on them show that the pipeline works end to "
        "end; they are not a measure of accuracy on real recordings, and the seed's figures "
        "(measured on its own recordings) are shown for orientation only.");
  }
  AddSummary(report, evaluations);
  AddPerObject(report, evaluations);
  AddConfusions(report, evaluations);
  for (const auto& ev : evaluations) {
    if (ev.protocol == "seed") AddTimelines(report, system, ev);
  }
  AddSettings(report, evaluations);
  report.AddSection("Reproduce");
  report.AddCode(
      "make demo\n# or, step by step:\napprentice pbd generate --out pbd-data --seed 1\napprentice "
      "pbd train pbd-data\napprentice pbd evaluate pbd-data --report report.html --json "
      "metrics.json");
  return report;
}

void WriteEvaluationReport(const std::string& path, const InformationSystem& system,
                           const std::vector<Evaluation>& evaluations,
                           const Provenance& provenance) {
  EvaluationReport(system, evaluations, provenance).Write(path);
}

}  // namespace apprentice::report
