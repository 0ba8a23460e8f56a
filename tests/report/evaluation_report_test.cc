// SPDX-License-Identifier: Apache-2.0
// Tests of the HTML report of an evaluation result: it has its sections, is
// balanced and self-contained, same result -> same bytes, atomic writes leave
// no temporary file, and a result the result file refuses is refused too.

#include "apprentice/report/evaluation_report.h"

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../eval/result_samples.h"
#include "../test_util.h"
#include "apprentice/io/file.h"
#include "html_check.h"

namespace apprentice::report {
namespace {

using eval::ClassificationResult;
using eval::SegmentationResult;
using eval::samples::MakeClassificationResult;
using eval::samples::MakeEmptySegmentationResult;
using eval::samples::MakeSegmentationResult;
using html_check::BalanceError;

TEST(EvaluationReport, SameResultSameBytes) {
  testing::TempDir dir;
  WriteReport(dir / "a.html", MakeSegmentationResult());
  WriteReport(dir / "b.html", MakeSegmentationResult());
  EXPECT_EQ(io::ReadInputFile(dir / "a.html"), io::ReadInputFile(dir / "b.html"));
  WriteReport(dir / "c.html", MakeClassificationResult());
  WriteReport(dir / "d.html", MakeClassificationResult());
  EXPECT_EQ(io::ReadInputFile(dir / "c.html"), io::ReadInputFile(dir / "d.html"));
  EXPECT_EQ(io::ReadInputFile(dir / "a.html"), ReportHtml(MakeSegmentationResult()));
  // Atomic writes: nothing but the reports is left in the folder.
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a.html", "b.html", "c.html", "d.html"}));
}

TEST(EvaluationReport, SegmentationReportHasItsSections) {
  SegmentationResult r = MakeSegmentationResult();
  r.folds[1].details["hmm_selection"] = {
      {"chosen",
       {{"emission_weight", 0.05}, {"decode", "posterior"}, {"transition_pseudo_count", 0}}}};
  const std::string html = ReportHtml(r, "B002");
  // The per-fold "chosen" column: the SVM's (C, gamma) and a selected decoder.
  EXPECT_NE(html.find("C\u00a010, γ\u00a00.0625"), std::string::npos);
  EXPECT_NE(html.find("C\u00a010, γ\u00a00.0625; decoder\u00a0posterior, weight\u00a00.05, "
                      "pseudo\u2011count\u00a00"),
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
  EXPECT_NE(html.find("grid_<wbr>search"), std::string::npos);
  EXPECT_NE(html.find(r.provenance.command_line), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // By default the first trial with labelled frames.
  EXPECT_NE(ReportHtml(r).find("Trial B001"), std::string::npos);
  APPRENTICE_EXPECT_THROW_WITH(ReportHtml(r, "Z009"), InvalidArgument,
                               "expected the id of a held-out trial, found \"Z009\"");
}

TEST(EvaluationReport, TwoLevelReportHasBothConfusionMatrices) {
  const SegmentationResult r = eval::samples::MakeTwoLevelResult();
  const std::string html = ReportHtml(r, "B001");
  EXPECT_EQ(BalanceError(html), "");
  for (const char* heading :
       {">Per class (gesture)</h2>", ">Confusion matrix (gesture)</h2>", ">Top level: task</h2>",
        ">Per class (task)</h2>", ">Confusion matrix (task)</h2>"}) {
    EXPECT_NE(html.find(heading), std::string::npos) << heading;
  }
  EXPECT_EQ(html.find(">Confusion matrix</h2>"), std::string::npos);
  EXPECT_NE(html.find("66.7%"), std::string::npos);  // trial accuracy 2 of 3
  EXPECT_NE(html.find("63.6%"), std::string::npos);  // task frame accuracy 14 of 22
  // The timeline of B001 has the task rows and the task accuracy (3 of 10).
  EXPECT_NE(html.find("task truth"), std::string::npos);
  EXPECT_NE(html.find("gesture predicted"), std::string::npos);
  EXPECT_NE(html.find("task frame accuracy 30.0 %"), std::string::npos);
  // Same result, same bytes.
  EXPECT_EQ(html, ReportHtml(eval::samples::MakeTwoLevelResult(), "B001"));
}

TEST(EvaluationReport, TwoLevelReportSaysWhyTrialAccuracyIsMissing) {
  const std::string html = ReportHtml(eval::samples::MakeMultiActivityResult(), "B001");
  EXPECT_EQ(BalanceError(html), "");
  EXPECT_NE(html.find(">Top level: activity</h2>"), std::string::npos);
  EXPECT_NE(html.find("not reported (trials hold several activity labels)"), std::string::npos);
  EXPECT_NE(html.find("No trial accuracy: held-out trials hold several activity labels"),
            std::string::npos);
  EXPECT_NE(html.find("90.9%"), std::string::npos);  // activity frame accuracy 20 of 22
  EXPECT_EQ(html.find("Trial accuracy: the fraction"), std::string::npos);
  EXPECT_NE(
      ReportHtml(eval::samples::MakeTwoLevelResult(), "B001").find("Trial accuracy: the fraction"),
      std::string::npos);
}

TEST(EvaluationReport, FoldDetailsAreCollapsedAndTheChoiceIsOneCell) {
  SegmentationResult r = MakeSegmentationResult();
  // A network's choices: BIC sizes per label and the mixture size, among
  // kilobytes of BIC tables that must not land in the table.
  r.folds[0].details = {{"network",
                         {{"emission", "mixture_diagonal"},
                          {"mixture_components", 3},
                          {"actions",
                           {{{"id", 0}, {"states", 5}, {"bic", io::Json::array({1.5, 2.5})}},
                            {{"id", 1}, {"states", 2}},
                            {{"id", 2}, {"states", 4}}}}}}};
  r.folds[1].test_ids = {"Knot_Tying_C001", "Knot_Tying_C002"};
  const std::string html = ReportHtml(r);
  EXPECT_EQ(BalanceError(html), "");
  // Held-out ids with their common prefix written once.
  EXPECT_NE(html.find("<td>Knot_Tying_: C001, C002</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>B001, B002</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>states 5 2 4; mixtures\u00a03</td>"), std::string::npos);
  // The whole details object: in a closed <details> after the table, one per fold.
  const size_t table_end = html.find("</table>", html.find(">Per fold</h2>"));
  const size_t first = html.find("<details><summary>subject B: details (");
  ASSERT_NE(first, std::string::npos);
  EXPECT_GT(first, table_end);
  EXPECT_NE(html.find("<details><summary>subject C: details ("), std::string::npos);
  EXPECT_EQ(html.find("<details open"), std::string::npos);
  EXPECT_NE(html.find("&quot;mixture_components&quot;: 3"), std::string::npos);
  // No table cell holds JSON.
  EXPECT_EQ(html.find("<td>{"), std::string::npos);
}

TEST(EvaluationReport, WallClockAndCpuTimeAreSeparateTables) {
  SegmentationResult r = MakeSegmentationResult();
  r.seconds = {{"folds", 2.0}, {"total", 2.5}};
  const std::string html = ReportHtml(r);
  const size_t wall = html.find("Wall-clock time of the evaluation, measured on the calling");
  const size_t cpu = html.find("CPU time by stage");
  ASSERT_NE(wall, std::string::npos);
  ASSERT_NE(cpu, std::string::npos);
  // Wall clock: folds and total only, as measured.
  const std::string wall_table = html.substr(wall, cpu - wall);
  EXPECT_NE(wall_table.find("<td>total</td><td class=\"num\">2.50</td>"), std::string::npos);
  EXPECT_EQ(wall_table.find("grid_<wbr>search"), std::string::npos);
  // CPU time: the folds' stages summed (1.5 + 1.5, 0.25 + 1.25), and their total.
  const std::string cpu_table = html.substr(cpu, html.find("</table>", cpu) - cpu);
  EXPECT_NE(cpu_table.find("<td>grid_<wbr>search</td><td class=\"num\">3.00</td>"),
            std::string::npos);
  EXPECT_NE(cpu_table.find("<td>svm</td><td class=\"num\">1.50</td>"), std::string::npos);
  EXPECT_NE(cpu_table.find("4.50</td>"), std::string::npos);
}

TEST(EvaluationReport, ClassificationReportHasItsSections) {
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

TEST(EvaluationReport, EmptyEvaluationStillRenders) {
  const SegmentationResult r = MakeEmptySegmentationResult();
  const std::string html = ReportHtml(r);
  EXPECT_EQ(BalanceError(html), "");
  EXPECT_NE(html.find("No held-out trial to show."), std::string::npos);
}

TEST(EvaluationReport, RefusesWhatTheResultFileRefuses) {
  SegmentationResult r = MakeSegmentationResult();
  r.vocabulary = LabelVocabulary({"G1", "G11"});
  APPRENTICE_EXPECT_THROW_WITH(ReportHtml(r), InvalidArgument, "overall scores: expected a 2 × 3");
  ClassificationResult c = MakeClassificationResult();
  c.folds[0].truth[0] = 7;
  testing::TempDir dir;
  EXPECT_THROW(WriteReport(dir / "r.html", c), InvalidArgument);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace apprentice::report
