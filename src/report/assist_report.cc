// SPDX-License-Identifier: Apache-2.0
#include "apprentice/report/assist_report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/report/svg.h"

namespace apprentice::report {
namespace {

using assist::ExperimentResult;
using assist::RunMetrics;
using assist::TrialRecord;

io::Json RunToJson(const RunMetrics& run, bool assisted, int queries) {
  io::Json j = {{"effort", run.metrics.effort_n_s},
                {"peak_force", run.metrics.peak_force_n},
                {"furcation_effort", run.furcation_effort_n_s}};
  if (assisted) {
    j["prediction_error"] = run.metrics.prediction_error_m;
    j["queries"] = queries;
  }
  return j;
}

// The provoked wrong prediction: the first switch trial, if any.
const TrialRecord* SwitchTrial(const ExperimentResult& r) {
  for (const TrialRecord& t : r.trials) {
    if (t.script.switch_path >= 0) return &t;
  }
  return nullptr;
}

// Integral of |F| over [from, to) of a 20 Hz trace (N s).
double TraceEffort(const TrialRecord& t, const std::vector<double>& force, double from, double to) {
  double sum = 0.0;
  for (size_t k = 0; k < force.size() && k < t.time_s.size(); ++k) {
    if (t.time_s[k] >= from && t.time_s[k] < to) sum += force[k] / assist::kUpdateRateHz;
  }
  return sum;
}

io::Json SwitchToJson(const TrialRecord& t) {
  const double s = t.script.switch_time_s;
  io::Json j = {{"trial", t.script.trial}, {"switch_time", s}};
  for (const auto& [name, force] :
       {std::pair{"unassisted", &t.force_unassisted_n}, std::pair{"assisted", &t.force_assisted_n},
        std::pair{"oracle", &t.force_oracle_n}}) {
    j[name] = {{"effort_first_second", TraceEffort(t, *force, s, s + 1.0)},
               {"effort_after", TraceEffort(t, *force, s, 1e9)}};
  }
  return j;
}

std::vector<std::string> TrialNames(const ExperimentResult& r) {
  std::vector<std::string> names;
  for (const TrialRecord& t : r.trials) names.push_back(fmt::format("{}", t.script.trial));
  return names;
}

// The tree as boxes: top-level nodes in one row, children under their
// parent; parent-child lines grey, graph edges as labelled arcs above.
std::string TreeDiagram(const assist::TreeSummary& tree) {
  if (tree.nodes.empty()) return NoData("primitive tree");
  std::map<int32_t, int> depth;
  std::map<int, int> per_depth;
  std::map<int32_t, std::pair<double, double>> at;
  for (const auto& n : tree.nodes) {
    const int d = n.parent < 0 ? 0 : depth[n.parent] + 1;
    depth[n.id] = d;
    at[n.id] = {0.0, 0.0};
    ++per_depth[d];
  }
  const double width = 1000.0, box_w = 150.0, box_h = 44.0, top = 110.0, row = 90.0;
  std::map<int, int> placed;
  for (const auto& n : tree.nodes) {
    const int d = depth[n.id];
    const double slot = width / per_depth[d];
    at[n.id] = {slot * (placed[d]++ + 0.5), top + row * d};
  }
  const int depths = static_cast<int>(per_depth.size());
  const double height = top + row * depths + 20.0;
  std::string svg = fmt::format(
      "<svg class=\"chart\" viewBox=\"0 0 {:.0f} {:.0f}\" width=\"100%\" font-size=\"13\">", width,
      height);
  for (const auto& n : tree.nodes) {
    if (n.parent < 0) continue;
    const auto [x0, y0] = at[n.parent];
    const auto [x1, y1] = at[n.id];
    svg += fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#999999\"/>", x0,
        y0 + box_h / 2, x1, y1 - box_h / 2);
  }
  for (const auto& e : tree.edges) {
    if (!at.contains(e.from) || !at.contains(e.to)) continue;
    const auto [x0, y0] = at[e.from];
    const auto [x1, y1] = at[e.to];
    const double lift = 30.0 + 0.08 * std::abs(x1 - x0);
    const double cx = (x0 + x1) / 2, cy = std::min(y0, y1) - box_h / 2 - lift;
    svg += fmt::format(
        "<path d=\"M {:.1f} {:.1f} Q {:.1f} {:.1f} {:.1f} {:.1f}\" fill=\"none\" "
        "stroke=\"#0072b2\" stroke-width=\"1.5\"/>",
        x0 + 10, y0 - box_h / 2, cx, cy, x1 - 10, y1 - box_h / 2);
    // Arrow head: a dot at the target end.
    svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3.5\" fill=\"#0072b2\"/>", x1 - 10,
                       y1 - box_h / 2);
    svg += fmt::format(
        "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" fill=\"#0072b2\">{:.2f} "
        "({})</text>",
        cx, (std::min(y0, y1) - box_h / 2 + cy) / 2 - 2, e.probability, e.count);
  }
  for (const auto& n : tree.nodes) {
    const auto [x, y] = at[n.id];
    svg += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" rx=\"6\" "
        "fill=\"#f0f4f8\" stroke=\"#333333\"/>",
        x - box_w / 2, y - box_h / 2, box_w, box_h);
    svg += fmt::format(
        "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">node {} ({} seg.)</text>", x, y - 4,
        n.id, n.members);
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>", x,
                       y + 13, EscapeXml(n.label.empty() ? "(no label)" : n.label));
  }
  return svg + "</svg>";
}

}  // namespace

io::Json AssistSimulationToJson(const ExperimentResult& r) {
  const assist::ExperimentOptions& o = r.options;
  io::Json trials = io::Json::array();
  for (const TrialRecord& t : r.trials) {
    io::Json j = {{"trial", t.script.trial},
                  {"path", t.script.path},
                  {"path_name", assist::PathName(t.script.path)},
                  {"assisted", RunToJson(t.assisted, true, t.dialogue.queries)},
                  {"unassisted", RunToJson(t.unassisted, false, 0)},
                  {"oracle", RunToJson(t.oracle, false, 0)},
                  {"active_updates", t.active_updates},
                  {"updates", static_cast<int64_t>(t.predictions.size())},
                  {"answers", t.dialogue.answers},
                  {"label_requests", t.dialogue.label_requests}};
    if (t.script.switch_path >= 0) {
      j["switch_path"] = t.script.switch_path;
      j["switch_time"] = t.script.switch_time_s;
    }
    trials.push_back(std::move(j));
  }
  io::Json nodes = io::Json::array(), edges = io::Json::array();
  for (const auto& n : r.tree.nodes) {
    nodes.push_back(
        {{"id", n.id}, {"parent", n.parent}, {"members", n.members}, {"label", n.label}});
  }
  for (const auto& e : r.tree.edges) {
    edges.push_back(
        {{"from", e.from}, {"to", e.to}, {"count", e.count}, {"probability", e.probability}});
  }
  const assist::AssistiveLaw& law = o.simulation.law;
  io::Json j = {
      {"format", "apprentice-assist-simulation"},
      {"version", 1},
      {"seed", o.seed},
      {"paths", o.paths},
      {"gains",
       {{"kp", {law.kp(0, 0), law.kp(1, 1), law.kp(2, 2)}},
        {"kd", {law.kd(0, 0), law.kd(1, 1), law.kd(2, 2)}}}},
      {"furcation_window", {o.furcation_from_m, o.furcation_to_m}},
      {"anchor", std::string(assist::PredictionAnchorName(o.assistant.learner.predict.anchor))},
      {"trials", std::move(trials)},
      {"tree",
       {{"segments", r.tree.segments}, {"nodes", std::move(nodes)}, {"edges", std::move(edges)}}},
      {"criterion",
       {{"trials", r.criterion.trials},
        {"assisted_effort", r.criterion.assisted_effort_n_s},
        {"unassisted_effort", r.criterion.unassisted_effort_n_s},
        {"oracle_effort", r.criterion.oracle_effort_n_s},
        {"holds", r.criterion.holds}}}};
  if (const TrialRecord* s = SwitchTrial(r)) j["wrong_prediction"] = SwitchToJson(*s);
  return j;
}

Report AssistSimulationReport(const ExperimentResult& r, const Provenance& provenance) {
  Report report("Seed 004: simulated co-manipulation");
  report.set_subtitle(
      "A scripted partner and the simulated robot carry a 1.9 kg object (docs/assist.md); this "
      "stands in for the seed's user study.");
  report.AddMetadata("seed", fmt::format("{}", r.options.seed));
  report.AddMetadata("command",
                     provenance.command_line.empty() ? "(library call)" : provenance.command_line);
  report.AddMetadata("apprentice",
                     fmt::format("{} ({})", provenance.apprentice_version, provenance.git_commit));

  report.AddSection("Criterion");
  const assist::Criterion& c = r.criterion;
  report.AddParagraph(fmt::format(
      "Over the last {} trials the mean assisted effort is {:.1f} N s against {:.1f} N s "
      "unassisted (oracle: {:.1f} N s): the criterion {}.",
      c.trials, c.assisted_effort_n_s, c.unassisted_effort_n_s, c.oracle_effort_n_s,
      c.holds ? "holds" : "does not hold"));
  Table table({"trial", "path", "effort unassisted (N s)", "assisted", "oracle",
               "furcation |F_y| unassisted (N s)", "assisted", "oracle", "peak force assisted (N)",
               "prediction error (m)", "queries", "active updates"},
              "Per trial, as trials accumulate.");
  for (const TrialRecord& t : r.trials) {
    const std::string path = t.script.switch_path >= 0
                                 ? fmt::format("{}->{}", t.script.path, t.script.switch_path)
                                 : fmt::format("{}", t.script.path);
    const NumberFormat f1{.decimals = 1};
    table.AddRow({Cell::Integer(t.script.trial), Cell::Text(path),
                  Cell::Number(t.unassisted.metrics.effort_n_s, f1),
                  Cell::Number(t.assisted.metrics.effort_n_s, f1),
                  Cell::Number(t.oracle.metrics.effort_n_s, f1),
                  Cell::Number(t.unassisted.furcation_effort_n_s, f1),
                  Cell::Number(t.assisted.furcation_effort_n_s, f1),
                  Cell::Number(t.oracle.furcation_effort_n_s, f1),
                  Cell::Number(t.assisted.metrics.peak_force_n, f1),
                  Cell::Number(t.assisted.metrics.prediction_error_m, {.decimals = 3}),
                  Cell::Integer(t.dialogue.queries), Cell::Integer(t.active_updates)});
  }
  report.AddTable(table);

  const std::vector<std::string> names = TrialNames(r);
  std::vector<BarSeries> bars(3);
  bars[0].name = "unassisted";
  bars[1].name = "assisted (learner)";
  bars[2].name = "oracle";
  for (const TrialRecord& t : r.trials) {
    bars[0].values.push_back(t.unassisted.metrics.effort_n_s);
    bars[1].values.push_back(t.assisted.metrics.effort_n_s);
    bars[2].values.push_back(t.oracle.metrics.effort_n_s);
  }
  // The runs differ by a few percent: an axis from 0 would hide it.
  double lowest = 0.0;
  for (const BarSeries& b : bars) {
    for (double v : b.values) lowest = lowest == 0.0 ? v : std::min(lowest, v);
  }
  report.AddFigure(BarChart(names, bars,
                            {.x_title = "trial",
                             .y_title = "effort (N s)",
                             .percent = false,
                             .y_min = std::floor(0.9 * lowest / 10.0) * 10.0}),
                   "Effort per trial, with and without assistance (the axis does not start at 0).");

  report.AddSection("Paths and prediction");
  std::vector<Series> paths;
  for (const TrialRecord& t : r.trials) {
    paths.push_back(
        {.name = fmt::format("trial {} ({})", t.script.trial, assist::PathName(t.script.path)),
         .x = t.x_m,
         .y = t.y_m,
         .colour = static_cast<size_t>(t.script.path)});
  }
  report.AddFigure(LineChart(paths, {.x_title = "x (m)", .y_title = "y (m)"}),
                   "The assisted runs' paths (x-y).");
  if (!r.trials.empty()) {
    const TrialRecord& t = r.trials.back();
    Series actual{.name = "y (robot)", .x = t.time_s, .y = t.y_m};
    Series mean{.name = "predicted y (0.3 s ahead)"}, lo{.name = "- 2 std", .dashed = true},
        hi{.name = "+ 2 std", .dashed = true};
    for (const auto& s : t.predictions) {
      mean.x.push_back(s.time_s + r.options.simulation.prediction_horizon_s);
      mean.y.push_back(s.y_m);
      lo.x.push_back(mean.x.back());
      hi.x.push_back(mean.x.back());
      lo.y.push_back(s.y_m - 2 * s.std_y_m);
      hi.y.push_back(s.y_m + 2 * s.std_y_m);
    }
    lo.colour = hi.colour = 1;
    const std::vector<Series> series = {actual, mean, lo, hi};
    report.AddFigure(
        LineChart(series, {.x_title = "time (s)", .y_title = "y (m)"}),
        fmt::format("Trial {}: the learner's predicted lateral motion with its 2-sigma envelope, "
                    "plotted at the time it refers to.",
                    t.script.trial));
  }

  report.AddSection("The provoked wrong prediction");
  if (const TrialRecord* s = SwitchTrial(r)) {
    const std::vector<Series> force = {
        {.name = "unassisted", .x = s->time_s, .y = s->force_unassisted_n},
        {.name = "assisted (learner)", .x = s->time_s, .y = s->force_assisted_n},
        {.name = "oracle", .x = s->time_s, .y = s->force_oracle_n}};
    report.AddFigure(
        LineChart(force, {.x_title = "time (s)",
                          .y_title = "|F| of the partner (N)",
                          .markers = {{s->script.switch_time_s, "switch"}}}),
        fmt::format("Trial {}: the partner's force; it intends path {}, answers {} of the "
                    "learner's {} queries and switches to path {} at {:.2f} s.",
                    s->script.trial, s->script.path, s->dialogue.answers, s->dialogue.queries,
                    s->script.switch_path, s->script.switch_time_s));
  } else {
    report.AddParagraph("No trial switches path.");
  }

  report.AddSection("Primitive tree and graph");
  report.AddFigure(TreeDiagram(r.tree),
                   fmt::format("The learner's tree after the last trial ({} segments): nodes with "
                               "their labels, graph edges with P(to | from) and counts.",
                               r.tree.segments));
  return report;
}

void WriteAssistSimulationReport(const std::string& path, const ExperimentResult& result,
                                 const Provenance& provenance) {
  AssistSimulationReport(result, provenance).Write(path);
}

}  // namespace apprentice::report
