// SPDX-License-Identifier: Apache-2.0
// Tests of the imitation report (report/imitation_report.h): the same model
// and dataset give the same bytes, names are escaped, the page holds one BIC
// chart per gesture and the J_tot matrix gestures x models cells, the
// reproduction is cross-modal when only some modalities are observed, the
// ROC comes from gestures the model lacks or from an eval result file, and
// a result file without an open-set part is refused at its pointer.

#include "apprentice/report/imitation_report.h"

#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../eval/result_samples.h"
#include "../imitation/synthetic.h"
#include "../test_util.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/io/file.h"
#include "html_check.h"

namespace apprentice::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

Provenance TestProvenance() {
  return {.apprentice_version = "0.1.0", .git_commit = "abc", .command_line = "test"};
}

// Two gestures known to the model; the dataset may add "wave", which it lacks.
const imitation::ImitationModel& Model() {
  static const imitation::ImitationModel model = [] {
    const Dataset d = testing::SyntheticDataset({"circle", "line"}, 2, 2);
    return imitation::Fit(d, imitation::ParseModalities("hand=hand_*,joints=joint_*"),
                          {.frames = 30, .max_states = 3})
        .model;
  }();
  return model;
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t i = text.find(what); i != std::string::npos; i = text.find(what, i + 1)) ++n;
  return n;
}

// The chart whose aria-label is `label`, up to the end of its figure (a line
// chart nests an <svg> for its plot area).
std::string Chart(const std::string& html, const std::string& label) {
  const size_t at = html.find("aria-label=\"" + label + "\"");
  if (at == std::string::npos) return "";
  const size_t start = html.rfind("<svg", at);
  return html.substr(start, html.find("</figure>", at) - start);
}

std::string Html(const Dataset& d, const ImitationReportOptions& o = {}) {
  return ImitationReport(Model(), d, o, TestProvenance()).ToHtml();
}

TEST(ImitationReport, SameInputSameBytesWrittenAtomically) {
  const Dataset d = testing::SyntheticDataset({"circle", "line", "wave"}, 2, 1, 7);
  testing::TempDir dir;
  WriteImitationReport(dir / "a.html", Model(), d, {}, TestProvenance());
  WriteImitationReport(dir / "b.html", Model(), d, {}, TestProvenance());
  const std::string a = io::ReadInputFile(dir / "a.html");
  EXPECT_EQ(a, io::ReadInputFile(dir / "b.html"));
  EXPECT_EQ(a, Html(d));
  EXPECT_EQ(html_check::BalanceError(a), "");
  EXPECT_THAT(a, Not(HasSubstr("<script")));
  EXPECT_THAT(a, Not(HasSubstr("http://")));
  EXPECT_THAT(a, Not(HasSubstr("nan")));
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 2u);
}

TEST(ImitationReport, OneBicChartPerGestureFromTheStoredRows) {
  const std::string html = Html(testing::SyntheticDataset({"circle", "line"}, 1, 1, 3));
  EXPECT_EQ(Count(html, ": state selection\""), Model().gestures.size());
  for (const auto& g : Model().gestures) {
    const std::string bic = Chart(html, g.name + ": state selection");
    ASSERT_FALSE(bic.empty()) << g.name;
    EXPECT_THAT(bic, HasSubstr(std::to_string(g.hmm.num_states()) + " chosen"));
    ASSERT_EQ(g.selection.size(), 3u);  // states 1..3
  }
  // Per gesture and modality: the demonstrations and the reproduction.
  EXPECT_EQ(Count(html, " demonstrations\" font-family"), 4u);
  EXPECT_EQ(Count(html, " reproduced\" font-family"), 4u);
  // A model without the BIC rows is not a valid model.
  imitation::ImitationModel m = Model();
  m.gestures[0].selection.clear();
  EXPECT_THROW(ImitationReport(m, testing::SyntheticDataset({"line"}, 1, 1), {}, TestProvenance()),
               InvalidArgument);
}

TEST(ImitationReport, CostMatrixHasGesturesTimesModelsCells) {
  const std::string html = Html(testing::SyntheticDataset({"circle", "line", "wave"}, 1, 2, 5));
  const std::string matrix = Chart(html, "J_tot: test gestures x models");
  ASSERT_FALSE(matrix.empty());
  EXPECT_EQ(Count(matrix, "class=\"cell\""), 3u * Model().gestures.size());
  EXPECT_THAT(matrix, HasSubstr("wave (2)"));
  // Fig. 11's form: white cells holding squares sized by the value.
  EXPECT_EQ(Count(matrix, "class=\"cell\" x="), 6u);
  EXPECT_THAT(matrix, HasSubstr("fill=\"#ffffff\" stroke=\"#d0d0d0\""));
}

TEST(ImitationReport, RocFromGesturesTheModelLacks) {
  const std::string open = Html(testing::SyntheticDataset({"circle", "line", "wave"}, 2, 1, 9));
  EXPECT_THAT(open, HasSubstr("ROC of the dataset&#39;s demonstrations"));
  EXPECT_THAT(open, HasSubstr("ROC of 4 known and 2 unknown demonstrations; AUROC"));
  const std::string closed = Html(testing::SyntheticDataset({"circle", "line"}, 2, 1, 9));
  EXPECT_THAT(closed, Not(HasSubstr("ROC of the dataset&#39;s")));
  EXPECT_THAT(closed, HasSubstr("No ROC"));
}

TEST(ImitationReport, ReproducesAcrossModalities) {
  const Dataset d = testing::SyntheticDataset({"circle", "line"}, 1, 1, 11);
  const std::string html = Html(d, {.observed = 1});  // the hand path only
  EXPECT_THAT(html, HasSubstr("across modalities (observed: hand)"));
  EXPECT_THAT(html, HasSubstr("from its own observation"));  // the hand itself
  EXPECT_THAT(html, HasSubstr("<dd>hand</dd>"));
  // Without a demonstration of a gesture only its GMR envelope is drawn.
  const std::string none = Html(testing::SyntheticDataset({"line"}, 1, 1, 11));
  EXPECT_THAT(none, HasSubstr("no reproduction (the dataset has no demonstration"));
  EXPECT_EQ(Count(none, " reproduced\" font-family"), 4u);
  EXPECT_EQ(Count(none, " demonstrations\" font-family"), 2u);
  EXPECT_THROW(Html(d, {.observed = 4}), InvalidArgument);
  EXPECT_THROW(Html(d, {.max_channels = 0}), InvalidArgument);
}

TEST(ImitationReport, EscapesNames) {
  Dataset d = testing::SyntheticDataset({"circle", "line"}, 2, 1, 13);
  std::vector<Demonstration> demos = d.demonstrations();
  for (auto& demo : demos) {
    if (demo.metadata["class"] == "line") demo.metadata["class"] = "<b>&\"x'";
  }
  const Dataset odd(d.name(), d.streams(), {}, demos);
  const imitation::ImitationModel m =
      imitation::Fit(odd, imitation::ParseModalities("hand=hand_*,joints=joint_*"),
                     {.frames = 20, .max_states = 2})
          .model;
  const std::string html = ImitationReport(m, odd, {}, TestProvenance()).ToHtml();
  EXPECT_THAT(html, Not(HasSubstr("<b>&")));
  EXPECT_THAT(html, HasSubstr("&lt;b&gt;&amp;&quot;x&#39;: state selection"));
  EXPECT_EQ(html_check::BalanceError(html), "");
}

TEST(ImitationReport, ReadsTheOpenSetPartOfAnEvalResult) {
  eval::ClassificationResult r = eval::samples::MakeClassificationResult();
  const std::vector<int32_t> truth = {0, 0, 1, 1};
  const std::vector<bool> known = {true, true, false, false};
  const std::vector<eval::OpenSetAnswer> answers = {
      {0, 2.0, true}, {0, -0.5, false}, {0, 0.5, true}, {0, -1.0, false}};
  r.open_set = eval::OpenSetResult{.held_out = 1,
                                   .rule = "per-model-quantile:0.1",
                                   .overall = eval::ScoreOpenSet(truth, known, answers, 0.0)};
  testing::TempDir dir;
  io::WriteFileAtomically(dir / "eval.json", eval::ToJson(r).dump(2));
  const OpenSetRoc roc = ReadOpenSetRoc(dir / "eval.json");
  EXPECT_EQ(roc.held_out, 1);
  EXPECT_EQ(roc.rule, "per-model-quantile:0.1");
  EXPECT_EQ(roc.roc.positives, 2);
  EXPECT_EQ(roc.roc.negatives, 2);
  ASSERT_EQ(roc.roc.points.size(), 5u);  // +inf and four distinct scores
  EXPECT_EQ(roc.roc.auroc, 0.75);
  EXPECT_EQ(roc.operating_point.tpr, 0.5);
  EXPECT_EQ(roc.operating_point.fpr, 0.5);
  const std::string html = Html(testing::SyntheticDataset({"circle"}, 1, 1, 15), {.open_set = roc});
  EXPECT_THAT(html, HasSubstr("ROC of the open-set evaluation"));
  EXPECT_THAT(html, HasSubstr("AUROC 0.750"));

  r.open_set.reset();
  io::WriteFileAtomically(dir / "closed.json", eval::ToJson(r).dump(2));
  try {
    ReadOpenSetRoc(dir / "closed.json");
    ADD_FAILURE() << "a result without an open-set part was read";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("closed.json:/overall"));
    EXPECT_THAT(e.what(), HasSubstr("--open-set K"));
  }
}

}  // namespace
}  // namespace apprentice::report
