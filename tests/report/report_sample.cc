// SPDX-License-Identifier: Apache-2.0
// report_sample OUT.html: writes a sample report that uses every element
// of report.h and svg.h, for the screenshot test (report_screenshot_test.sh)
// and for people to look at. The numbers are illustrative: the heat maps
// reuse the seed 003 Fig. 13(b) percentages, the rest is made up. Prints
// "figures=N table_rows=M" (M counts header rows) for the test to compare
// with what the browser parsed.

#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>

#include "apprentice/report/report.h"
#include "apprentice/report/svg.h"

namespace {

using namespace apprentice::report;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A smooth bump of height h centred at c with width w: a made-up seed 003 Algorithm 1
// initial-state probability around the start of an operation.
double Bump(double t, double c, double w, double h) {
  return h * std::exp(-0.5 * (t - c) * (t - c) / (w * w));
}

Report MakeReport(size_t& table_rows) {
  Report report("apprentice evaluation — sample report");
  report.set_subtitle("Every element of the report module, on illustrative numbers");
  report.AddMetadata("command", "report_sample sample.html");
  report.AddMetadata("version", "0.1.0 (sample)");
  report.AddMetadata("date", "2024-01-01");
  report.AddMetadata("dataset", "synthetic <bench> & \"demo\" set");

  const std::vector<std::string> metrics = {
      "operation accuracy", "op_perfect",          "op_100",      "op_50", "wrong_op",
      "loc_perfect",        "proc_classification", "proc_perfect"};
  const std::vector<double> ours = {0.792, 0.433, 0.681, 0.971, 0.112, 0.337, 0.745, 0.468};
  const std::vector<double> published = {0.764, 0.40, 0.70, 0.95, kNaN, 0.35, 0.70, 0.50};

  const std::string summary = report.AddSection("Summary");
  report.AddParagraph(RichText("Produced by ")
                          .Code("apprentice pbd evaluate")
                          .Plain(" (seed 003 §4). The comparison is in ")
                          .Ref("table-1", "Table 1")
                          .Plain(" and ")
                          .Ref("figure-1", "Figure 1")
                          .Plain("; ")
                          .Bold("bold")
                          .Plain(" and ")
                          .Italic("italic")
                          .Plain(" runs are supported."));
  report.AddParagraph("Escaping check: <b>not bold</b> & \"quotes\" 'apostrophes' stay text.");

  std::vector<ComparisonRow> rows;
  for (size_t i = 0; i < metrics.size(); ++i) {
    ComparisonRow r{.metric = metrics[i], .value = ours[i]};
    if (!std::isnan(published[i])) r.published = published[i];
    if (metrics[i] == "op_50") r.published_text = "> 95.0%";
    if (metrics[i] == "wrong_op") r.higher_is_better = false;
    rows.push_back(r);
  }
  const Table comparison = ComparisonTable(
      rows, {.tolerance = 0.005,
             .caption = "Process metrics against the figures seed 003 §4 publishes."});
  table_rows += comparison.num_rows() + 1;
  report.AddTable(comparison);

  std::vector<double> published_bars = published;
  report.AddFigure(
      BarChart(metrics,
               std::vector<BarSeries>{{.name = "apprentice", .values = ours},
                                      {.name = "seed 003 published", .values = published_bars}},
               {.y_title = "share of processes", .y_max = 1.0}),
      "Our metrics beside the published ones (wrong_op has no published value).");

  report.AddSection("Operation recognition");
  report.AddParagraph(
      "Single operations by leave-one-out (seed 003 §3.2.2). The matrix is row = performed, "
      "column = recognised; the diagonal (outlined) is correct.");
  const std::vector<std::string> bottle = {"GT", "G", "PT", "P", "PW"};
  Eigen::MatrixXd fig13b(5, 5);
  fig13b << 0.800, 0.000, 0.025, 0.000, 0.175,  //
      0.125, 0.675, 0.000, 0.025, 0.175,        //
      0.350, 0.000, 0.525, 0.125, 0.000,        //
      0.000, 0.050, 0.000, 0.800, 0.150,        //
      0.050, 0.000, 0.000, 0.000, 0.950;
  report.AddFigure(
      HeatMap(fig13b, bottle, bottle, {.x_title = "recognised as", .y_title = "performed"}),
      "Bottle, 2nd-order models (the percentages of seed 003 Fig. 13(b)).");

  const std::vector<std::string> screwdriver = {"Grasp", "Place", "Screw strong", "Screw light"};
  Eigen::MatrixXd counts(4, 4);
  counts << 25, 3, 0, 12,  //
      4, 21, 1, 14,        //
      0, 0, 0, 0,          //
      2, 5, 1, kNaN;
  report.AddFigure(HeatMap(counts, screwdriver, screwdriver,
                           {.x_title = "recognised as",
                            .y_title = "performed",
                            .format = CellFormat::kCount,
                            .palette = SequentialPalette::kViridis}),
                   "Counts with a viridis scale: an operation without demonstrations (a row of "
                   "zeros) and a missing cell (n/a).");

  Table per_object({"object", "operations", "demonstrations", "accuracy", "seconds"},
                   "Per object (made-up numbers).");
  per_object.AddRow({Cell::Text("bottle"), Cell::Integer(5), Cell::Integer(200),
                     Cell::Percent(0.75, 1), Cell::Number(12.25, {.decimals = 2, .unit = "s"})});
  per_object.AddRow({Cell::Text("hammer"), Cell::Integer(3), Cell::Integer(120),
                     Cell::Percent(0.861, 1, Emphasis::kStrong),
                     Cell::Number(7.5, {.decimals = 2, .unit = "s"})});
  per_object.AddRow({Cell::Text("screwdriver"), Cell::Integer(4), Cell::Integer(160),
                     Cell::Percent(0.512, 1), Cell::Number(kNaN, {.decimals = 2})});
  per_object.AddRow({Cell::Text("taping gun"), Cell::Integer(3), Cell::Integer(0),
                     Cell::Percent(kNaN),
                     Cell::Number(4.2e-3, {.style = NumberStyle::kScientific, .decimals = 2})});
  table_rows += per_object.num_rows() + 1;
  report.AddTable(per_object);

  report.AddSection("Process segmentation");
  report.AddSubsection("Algorithm 1 timeline");
  report.AddParagraph(
      "Initial-state probabilities of the hammer's operations along a Grasp–Hammer–Place "
      "process (seed 003 Fig. 16), with the 30 % acceptance level, the starts Algorithm 1 "
      "segmented (markers) and the true segments (shaded). The Hammer curve has a gap of "
      "missing samples.");
  std::vector<Series> series = {{.name = "G"}, {.name = "H"}, {.name = "P"}};
  for (int k = 0; k <= 200; ++k) {
    const double t = k * 0.075;
    for (auto& s : series) s.x.push_back(t);
    series[0].y.push_back(0.05 + Bump(t, 1.2, 0.8, 0.8));
    series[1].y.push_back(k >= 95 && k < 105 ? kNaN : 0.05 + Bump(t, 6.5, 1.6, 0.7));
    series[2].y.push_back(0.05 + Bump(t, 12.8, 0.9, 0.85) + Bump(t, 4, 0.5, 0.2));
  }
  report.AddFigure(
      LineChart(series, {.x_title = "time (s)",
                         .y_title = "initial-state probability",
                         .y_min = 0.0,
                         .y_max = 1.0,
                         .y_percent = true,
                         .threshold = 0.3,
                         .threshold_label = "30 % (Algorithm 1 line 34)",
                         .markers = {{1.2, "G"}, {6.3, "H"}, {12.7, "P"}, {12.9, "P (late)"}},
                         .spans = {{0.0, 3.0, "G"}, {3.0, 11.1, "H"}, {11.1, 15.0, "P"}}}),
      "Algorithm 1 probability timeline of one process.");

  const std::vector<TimelineRow> timeline = {
      {"truth", {{0.0, 3.0, "G"}, {3.0, 11.1, "H"}, {11.1, 15.0, "P"}}},
      {"predicted", {{1.2, 6.3, "G"}, {6.3, 12.7, "H"}, {12.7, 15.0, "P"}}},
      {"predicted, one operation short", {{0.4, 9.5, "G"}, {9.5, 9.8, "P"}}},
      {"no prediction", {}}};
  report.AddFigure(SegmentTimeline(timeline, {.labels = {"G", "H", "P"}}),
                   "True and predicted segments; segments too short for their label keep it in "
                   "the tooltip.");

  report.AddSection("Weight optimisation");
  report.AddParagraph(
      "The per-variable weight search of seed 003 §3.2.2 maximises P = (3·op_perfect + "
      "2·op_100 + op_50 − 2·wrong_op) / 6; each point is one iteration.");
  Series trace{.name = "performance P"};
  Series best{.name = "best so far", .dashed = true};
  const std::vector<double> p = {0.21, 0.25, 0.24, 0.31, 0.33, 0.30, 0.36, 0.36,
                                 0.41, 0.40, 0.43, 0.42, 0.44, 0.44, 0.45};
  double running = -1;
  for (size_t i = 0; i < p.size(); ++i) {
    trace.x.push_back(static_cast<double>(i));
    trace.y.push_back(p[i]);
    running = std::max(running, p[i]);
    best.x.push_back(static_cast<double>(i));
    best.y.push_back(running);
  }
  report.AddFigure(LineChart(std::vector<Series>{trace, best}, {.x_title = "iteration",
                                                                .y_title = "P",
                                                                .step = true,
                                                                .show_points = true,
                                                                .plot_height = 240}),
                   "Optimisation trace as a step chart.");
  report.AddCode("apprentice pbd evaluate --objects bottle,hammer \\\n    --out report.html");
  const std::vector<std::string> notes = {"Weights move by ±0.1 per step.",
                                          "The search stops after 3 rounds without improvement."};
  report.AddList(notes);

  report.AddSection("Taping gun");
  report.AddFigure(LineChart({}, {.title = "taping gun: no processes recorded"}),
                   "A chart without data is a placeholder, not an error.");
  report.AddParagraph(RichText("Back to the ").Ref(summary, "summary").Plain("."));
  return report;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: report_sample OUT.html\n");
    return 2;
  }
  try {
    size_t table_rows = 0;
    const Report report = MakeReport(table_rows);
    report.Write(argv[1]);
    fmt::print("figures={} table_rows={}\n", report.num_figures(), table_rows);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "report_sample: %s\n", e.what());
    return 1;
  }
  return 0;
}
