// SPDX-License-Identifier: Apache-2.0
// Tests of the HTML report: number formats, tables and the published
// comparison, rich text, anchors and the table of contents, escaping,
// self-containment (no URL, no script), deterministic bytes, atomic writing.

#include "apprentice/report/report.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/io/file.h"
#include "apprentice/report/svg.h"
#include "html_check.h"

namespace apprentice::report {
namespace {

using html_check::BalanceError;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

size_t Count(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t p = haystack.find(needle); p != std::string::npos; p = haystack.find(needle, p + 1)) {
    ++n;
  }
  return n;
}

// ---------------------------------------------------------------- numbers

TEST(FormatNumber, Styles) {
  EXPECT_EQ(FormatNumber(0.7636, {}), "0.764");
  EXPECT_EQ(FormatNumber(0.7636, {.decimals = 1}), "0.8");
  EXPECT_EQ(FormatNumber(0.764, {.style = NumberStyle::kPercent, .decimals = 1}), "76.4%");
  EXPECT_EQ(FormatNumber(1, {.style = NumberStyle::kPercent, .decimals = 0}), "100%");
  EXPECT_EQ(FormatNumber(39.6, {.style = NumberStyle::kInteger}), "40");
  EXPECT_EQ(FormatNumber(-2.5, {.style = NumberStyle::kInteger}), "-3");  // half away from 0
  EXPECT_EQ(FormatNumber(0.000764, {.style = NumberStyle::kScientific, .decimals = 2}), "7.64e-04");
  EXPECT_EQ(FormatNumber(12.5, {.decimals = 2, .unit = "s"}), "12.50 s");
}

TEST(FormatNumber, SpecialValues) {
  EXPECT_EQ(FormatNumber(kNaN, {.unit = "s"}), "n/a");
  EXPECT_EQ(FormatNumber(kInf, {}), "∞");
  EXPECT_EQ(FormatNumber(-kInf, {}), "−∞");
  EXPECT_EQ(FormatNumber(-0.00001, {.decimals = 2}), "0.00");
  EXPECT_EQ(FormatNumber(-0.0, {.style = NumberStyle::kScientific, .decimals = 1}), "0.0e+00");
  EXPECT_EQ(FormatNumber(-0.2, {.style = NumberStyle::kInteger}), "0");
  APPRENTICE_EXPECT_THROW_WITH(FormatNumber(1, {.decimals = 13}), InvalidArgument,
                               "expected 0 to 12 decimals, found 13");
  APPRENTICE_EXPECT_THROW_WITH(FormatNumber(1, {.decimals = -1}), InvalidArgument, "found -1");
}

TEST(Cell, Factories) {
  const Cell t = Cell::Text("bottle", Emphasis::kStrong);
  EXPECT_EQ(t.text, "bottle");
  EXPECT_FALSE(t.numeric);
  EXPECT_EQ(t.emphasis, Emphasis::kStrong);
  EXPECT_EQ(Cell::Percent(0.875).text, "87.5%");
  EXPECT_TRUE(Cell::Percent(0.875).numeric);
  EXPECT_TRUE(Cell::Percent(kNaN).missing);
  EXPECT_EQ(Cell::Integer(-40).text, "-40");
  EXPECT_EQ(Cell::Number(3.14159, {.decimals = 2}, Emphasis::kWorse).text, "3.14");
}

// ----------------------------------------------------------------- tables

TEST(Table, RowsHeaderAndClasses) {
  Table t({"object", "accuracy", "published"}, "Per object <a&b>.");
  t.AddRow({Cell::Text("bottle"), Cell::Percent(0.75), Cell::Percent(0.7)});
  t.AddRow(
      {Cell::Text("<hammer>"), Cell::Percent(0.86, 1, Emphasis::kBetter), Cell::Percent(kNaN)});
  t.MarkPublished(2);
  EXPECT_EQ(t.num_rows(), 2u);
  EXPECT_EQ(t.num_columns(), 3u);
  const std::string html = t.ToHtml("table-7", "Table 7. ");
  EXPECT_EQ(Count(html, "<tr>"), 3u);  // header + 2 rows
  EXPECT_EQ(Count(html, "<td"), 6u);
  EXPECT_EQ(Count(html, "<th scope=\"col\""), 3u);
  EXPECT_EQ(BalanceError(html), "");
  EXPECT_NE(html.find("<table id=\"table-7\">"), std::string::npos);
  EXPECT_NE(html.find("<caption><span class=\"label\">Table 7. </span>Per object &lt;a&amp;b&gt;."
                      "</caption>"),
            std::string::npos);
  // Numbers right-aligned, with their header; text columns left alone.
  EXPECT_NE(html.find("<th scope=\"col\">object</th>"), std::string::npos);
  EXPECT_NE(html.find("<th scope=\"col\" class=\"num\">accuracy</th>"), std::string::npos);
  EXPECT_NE(html.find("<th scope=\"col\" class=\"num published\">published</th>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"num better\">86.0%</td>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"num missing published\">n/a</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>&lt;hammer&gt;</td>"), std::string::npos);
  EXPECT_EQ(html.find("<hammer>"), std::string::npos);
}

TEST(Table, SnakeCaseMayWrapAfterUnderscores) {
  // A <wbr> after each '_' (not copied with the text), escaping and UTF-8 intact.
  Table t({"proc_classification5", "größe_<x>"});
  t.AddRow({Cell::Text("hammer_medium"), Cell::Text("_é_")});
  t.AddRow({Cell::Text("Knot_Tying_B001, Knot_Tying_B002"), Cell::Text("a_b c")});
  const std::string html = t.ToHtml();
  EXPECT_NE(html.find(">proc_<wbr>classification5</th>"), std::string::npos);
  EXPECT_NE(html.find(">größe_<wbr>&lt;x&gt;</th>"), std::string::npos);
  EXPECT_NE(html.find("<td>hammer_<wbr>medium</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>_<wbr>é_<wbr></td>"), std::string::npos);
  // Cells with spaces wrap at them only: ids stay whole.
  EXPECT_NE(html.find("<td>Knot_Tying_B001, Knot_Tying_B002</td><td>a_b c</td>"),
            std::string::npos);
}

TEST(Table, InvalidInput) {
  APPRENTICE_EXPECT_THROW_WITH(Table({}), InvalidArgument, "expected at least one column");
  Table t({"a", "b"});
  APPRENTICE_EXPECT_THROW_WITH(t.AddRow({Cell::Text("x")}), InvalidArgument,
                               "Table row 1: expected 2 cells (one per column), found 1");
  APPRENTICE_EXPECT_THROW_WITH(t.MarkPublished(2), InvalidArgument,
                               "expected a column below 2, found 2");
  EXPECT_EQ(t.num_rows(), 0u);
  // An empty table still renders its header.
  EXPECT_EQ(Count(t.ToHtml(), "<tr>"), 1u);
}

TEST(ComparisonTable, EmphasisAndDifferences) {
  const std::vector<ComparisonRow> rows = {
      {.metric = "operation accuracy", .value = 0.792, .published = 0.764},
      {.metric = "op_100", .value = 0.681, .published = 0.70},
      {.metric = "wrong_op", .value = 0.10, .published = 0.12, .higher_is_better = false},
      {.metric = "op_50", .value = 0.971, .published = 0.95, .published_text = "> 95%"},
      {.metric = "on a par", .value = 0.402, .published = 0.40},
      {.metric = "not published", .value = 0.3},
      {.metric = "not measured", .published = 0.5}};
  const Table t = ComparisonTable(rows, {.tolerance = 0.005, .caption = "Seed 003 §4."});
  EXPECT_EQ(t.num_rows(), rows.size());
  EXPECT_EQ(t.num_columns(), 4u);
  const std::string html = t.ToHtml();
  EXPECT_EQ(BalanceError(html), "");
  // 0.792 - 0.764 = +2.8 pp: better; 0.681 - 0.70 = -1.9 pp: worse.
  EXPECT_NE(
      html.find("<td>operation accuracy</td><td class=\"num better\">79.2%</td>"
                "<td class=\"num published\">76.4%</td><td class=\"num better\">+2.8 pp</td>"),
      std::string::npos);
  EXPECT_NE(html.find("<td class=\"num worse\">68.1%</td><td class=\"num published\">70.0%</td>"
                      "<td class=\"num worse\">-1.9 pp</td>"),
            std::string::npos);
  // Lower is better for wrong_op: -2.0 pp is better.
  EXPECT_NE(html.find("<td class=\"num better\">10.0%</td><td class=\"num published\">12.0%</td>"
                      "<td class=\"num better\">-2.0 pp</td>"),
            std::string::npos);
  // The published text is shown; the number is still compared.
  EXPECT_NE(html.find("<td class=\"num published\">&gt; 95%</td>"
                      "<td class=\"num better\">+2.1 pp</td>"),
            std::string::npos);
  // Within the tolerance: no emphasis.
  EXPECT_NE(html.find("<td class=\"num\">40.2%</td><td class=\"num published\">40.0%</td>"
                      "<td class=\"num\">+0.2 pp</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"num\">30.0%</td><td class=\"num missing published\">—</td>"
                      "<td class=\"num missing\">—</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"num missing\">n/a</td><td class=\"num published\">50.0%</td>"
                      "<td class=\"num missing\">—</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<th scope=\"col\" class=\"num published\">seed 003 published</th>"),
            std::string::npos);
}

TEST(ComparisonTable, MissingTextIsTheCallers) {
  const std::vector<ComparisonRow> rows = {{.metric = "proc_perfect5", .published = 0.75}};
  const std::string html = ComparisonTable(rows, {.missing_text = "–"}).ToHtml();
  EXPECT_NE(html.find("<td class=\"num missing\">–</td><td class=\"num published\">75.0%</td>"),
            std::string::npos);
  EXPECT_EQ(html.find("n/a"), std::string::npos);
}

TEST(ComparisonTable, OtherFormatsAndOptions) {
  const std::vector<ComparisonRow> rows = {{.metric = "P", .value = 0.25, .published = 0.3}};
  const std::string fixed =
      ComparisonTable(rows, {.format = {.decimals = 2, .unit = "s"}, .difference = true}).ToHtml();
  EXPECT_NE(fixed.find("<td class=\"num worse\">-0.05 s</td>"), std::string::npos);
  const Table no_diff = ComparisonTable(rows, {.value_header = "ours", .difference = false});
  EXPECT_EQ(no_diff.num_columns(), 3u);
  EXPECT_NE(no_diff.ToHtml().find(">ours</th>"), std::string::npos);
  // A zero difference is "+0.0 pp", never "-0.0 pp".
  const std::vector<ComparisonRow> same = {{.metric = "x", .value = 0.3, .published = 0.3}};
  EXPECT_NE(ComparisonTable(same).ToHtml().find(">+0.0 pp<"), std::string::npos);
  APPRENTICE_EXPECT_THROW_WITH(ComparisonTable(rows, {.tolerance = -1}), InvalidArgument,
                               "tolerance: expected a finite number >= 0");
  APPRENTICE_EXPECT_THROW_WITH(ComparisonTable({}, {.format = {.decimals = 20}}), InvalidArgument,
                               "decimals");
}

// -------------------------------------------------------------- rich text

TEST(RichText, EscapesEveryRun) {
  RichText r("a<b");
  r.Code("x && y").Bold("<b>").Italic("'i'").Ref("figure-1", "Fig. <1>");
  EXPECT_EQ(r.html(),
            "a&lt;b<code>x &amp;&amp; y</code><strong>&lt;b&gt;</strong><em>&#39;i&#39;</em>"
            "<a href=\"#figure-1\">Fig. &lt;1&gt;</a>");
  EXPECT_EQ(r.anchors(), (std::vector<std::string>{"figure-1"}));
  APPRENTICE_EXPECT_THROW_WITH(r.Ref("a b", "x"), InvalidArgument,
                               "expected an anchor of letters, digits, '-' and '_', found \"a b\"");
  APPRENTICE_EXPECT_THROW_WITH(r.Ref("", "x"), InvalidArgument, "found \"\"");
  APPRENTICE_EXPECT_THROW_WITH(r.Ref("http://x", "x"), InvalidArgument, "expected an anchor");
}

// ----------------------------------------------------------------- report

// A report with every kind of element.
Report FullReport() {
  Report r("Seed 003 <evaluation> & more");
  r.set_subtitle("Programming by demonstration, \"§4\"");
  r.AddMetadata("command", "apprentice pbd evaluate --out 'r.html'");
  r.AddMetadata("version", "0.1.0");
  r.AddMetadata("date", "2024-01-01");
  const std::string summary = r.AddSection("Summary");
  r.AddParagraph(RichText("See ").Ref("figure-1", "Figure 1").Plain(" and ").Ref(summary, "here"));
  Table t({"metric", "value"}, "Metrics.");
  t.AddRow({Cell::Text("op_perfect"), Cell::Percent(0.43)});
  t.AddRow({Cell::Text("op_100"), Cell::Percent(0.68)});
  r.AddTable(t);
  r.AddSection("Operations");
  r.AddSubsection("Bottle");
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(2, 2);
  const std::vector<std::string> ops = {"G", "P"};
  r.AddFigure(HeatMap(m, ops, ops), "Confusion <bottle>.");
  r.AddSubsection("Hammer");
  const std::vector<Series> s = {{.name = "G", .x = {0, 1}, .y = {0.2, 0.8}}};
  r.AddFigure(LineChart(s, {.threshold = 0.3}), "Timeline.");
  r.AddSection("Notes");
  r.AddParagraph("Plain <text> & 'quotes'.");
  r.AddCode("apprentice pbd evaluate \\\n  --seed 7");
  const std::vector<std::string> items = {"one <1>", "two"};
  r.AddList(items);
  r.AddList({});
  r.AddDetails("fold <A>: details", "{\"c\": 10}");
  return r;
}

TEST(Report, DocumentStructure) {
  const Report r = FullReport();
  const std::string html = r.ToHtml();
  EXPECT_TRUE(
      html.starts_with("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">"));
  EXPECT_TRUE(html.ends_with("</html>\n"));
  EXPECT_EQ(BalanceError(html), "");
  EXPECT_NE(html.find("<title>Seed 003 &lt;evaluation&gt; &amp; more</title>"), std::string::npos);
  EXPECT_NE(html.find("<h1>Seed 003 &lt;evaluation&gt; &amp; more</h1>"), std::string::npos);
  EXPECT_NE(html.find("<p class=\"subtitle\">Programming by demonstration, &quot;§4&quot;</p>"),
            std::string::npos);
  EXPECT_NE(html.find("<dt>command</dt><dd>apprentice pbd evaluate --out &#39;r.html&#39;</dd>"),
            std::string::npos);
  EXPECT_NE(html.find("<p>Plain &lt;text&gt; &amp; &#39;quotes&#39;.</p>"), std::string::npos);
  EXPECT_NE(html.find("<pre><code>apprentice pbd evaluate \\\n  --seed 7</code></pre>"),
            std::string::npos);
  EXPECT_NE(html.find("<ul>\n<li>one &lt;1&gt;</li>\n<li>two</li>\n</ul>"), std::string::npos);
  EXPECT_EQ(Count(html, "<ul>"), 1u);  // the empty list adds nothing
  // A closed disclosure: summary shown, the block behind it.
  EXPECT_NE(
      html.find("<details><summary>fold &lt;A&gt;: details</summary><pre><code>{&quot;c&quot;: "
                "10}</code></pre></details>"),
      std::string::npos);
  APPRENTICE_EXPECT_THROW_WITH(Report("t").AddDetails("", "x"), InvalidArgument,
                               "expected a summary");
  // Numbered figures and tables with their anchors.
  EXPECT_EQ(r.num_figures(), 2u);
  EXPECT_EQ(r.num_tables(), 1u);
  EXPECT_EQ(Count(html, "<svg class=\"chart\""), 2u);
  EXPECT_EQ(Count(html, "<tr>"), 3u);
  EXPECT_NE(html.find("<figure id=\"figure-2\">"), std::string::npos);
  EXPECT_NE(html.find("<figcaption><span class=\"label\">Figure 1.</span> Confusion &lt;bottle&gt;."
                      "</figcaption>"),
            std::string::npos);
  EXPECT_NE(html.find("<table id=\"table-1\">"), std::string::npos);
  EXPECT_NE(html.find("<a href=\"#figure-1\">Figure 1</a>"), std::string::npos);
}

TEST(Report, TableOfContentsNestsSubsections) {
  const std::string html = FullReport().ToHtml();
  const std::string toc = html.substr(html.find("<nav"), html.find("</nav>") - html.find("<nav"));
  EXPECT_EQ(toc,
            "<nav class=\"toc\" aria-label=\"Contents\">\n<p class=\"toc-title\">Contents</p>\n"
            "<ol>\n"
            "<li><a href=\"#sec-summary\">Summary</a></li>\n"
            "<li><a href=\"#sec-operations\">Operations</a>\n"
            "<ol>\n"
            "<li><a href=\"#sec-bottle\">Bottle</a></li>\n"
            "<li><a href=\"#sec-hammer\">Hammer</a></li>\n"
            "</ol></li>\n"
            "<li><a href=\"#sec-notes\">Notes</a></li>\n"
            "</ol>\n");
  EXPECT_NE(html.find("<h2 id=\"sec-operations\">Operations</h2>"), std::string::npos);
  EXPECT_NE(html.find("<h3 id=\"sec-bottle\">Bottle</h3>"), std::string::npos);
  // No sections: no table of contents.
  EXPECT_EQ(Report("t").ToHtml().find("<nav"), std::string::npos);
}

TEST(Report, AnchorsAreSlugsAndUnique) {
  Report r("t");
  EXPECT_EQ(r.AddSection("4.1 Recognition of individual operations"),
            "sec-4-1-recognition-of-individual-operations");
  EXPECT_EQ(r.AddSection("Summary"), "sec-summary");
  EXPECT_EQ(r.AddSection("Summary"), "sec-summary-2");
  EXPECT_EQ(r.AddSubsection("summary!"), "sec-summary-3");
  EXPECT_EQ(r.AddSection("Über §4"), "sec-ber-4");
  EXPECT_EQ(r.AddSection("§§"), "sec-section");
  EXPECT_EQ(r.AddSection(std::string(80, 'a')), "sec-" + std::string(48, 'a'));
  EXPECT_EQ(r.AddTable(Table({"a"})), "table-1");
  EXPECT_EQ(r.AddFigure(NoData(), "x"), "figure-1");
}

TEST(Report, SelfContainedAndScriptFree) {
  const std::string html = FullReport().ToHtml();
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_EQ(html.find("@font-face"), std::string::npos);
  EXPECT_NE(html.find("\"Liberation Sans\""), std::string::npos);
  EXPECT_NE(html.find("@media print"), std::string::npos);
  // Every href is a link inside the page.
  static const std::regex kHref("href=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), kHref);
       it != std::sregex_iterator(); ++it) {
    EXPECT_EQ((*it)[1].str()[0], '#') << (*it)[1];
  }
}

TEST(Report, SameContentSameBytes) {
  EXPECT_EQ(FullReport().ToHtml(), FullReport().ToHtml());
  Report a("t"), b("t");
  a.AddMetadata("date", "2024-01-01");
  b.AddMetadata("date", "2024-01-02");
  EXPECT_NE(a.ToHtml(), b.ToHtml());
}

TEST(Report, RejectsUnknownAnchorsAndBadFigures) {
  Report r("t");
  r.AddParagraph(RichText().Ref("figure-3", "Figure 3"));
  APPRENTICE_EXPECT_THROW_WITH(r.ToHtml(), InvalidArgument,
                               "report link #figure-3: expected the anchor of a section, figure "
                               "or table");
  r.AddFigure(NoData(), "1");
  r.AddFigure(NoData(), "2");
  APPRENTICE_EXPECT_THROW_WITH(r.ToHtml(), InvalidArgument, "#figure-3");
  r.AddFigure(NoData(), "3");
  EXPECT_NO_THROW(r.ToHtml());

  APPRENTICE_EXPECT_THROW_WITH(r.AddFigure("<div></div>", "x"), InvalidArgument,
                               "expected one <svg>…</svg> element");
  APPRENTICE_EXPECT_THROW_WITH(r.AddFigure("<svg><script>alert(1)</script></svg>", "x"),
                               InvalidArgument, "found a <script> element");
  APPRENTICE_EXPECT_THROW_WITH(r.AddFigure("<svg onload=\"alert(1)\"></svg>", "x"), InvalidArgument,
                               "found attribute onload");
  APPRENTICE_EXPECT_THROW_WITH(r.AddFigure("<svg><image href=\"x.png\"/></svg>", "x"),
                               InvalidArgument, "<image>");
  APPRENTICE_EXPECT_THROW_WITH(r.AddFigure("<svg><use xlink:href=\"#a\"/></svg>", "x"),
                               InvalidArgument, "<use>");
  APPRENTICE_EXPECT_THROW_WITH(r.AddFigure("<svg><rect fill=\"url(#g)\"/></svg>", "x"),
                               InvalidArgument, "found a URL");
  APPRENTICE_EXPECT_THROW_WITH(r.AddFigure(StandaloneSvg(NoData()), "x"), InvalidArgument,
                               "expected one <svg>");
  EXPECT_EQ(r.num_figures(), 3u);
  // Text is not markup: a chart may mention a URL or an event name in its labels.
  const std::vector<Series> s = {{.name = "http://x onload=1 <script>", .x = {0}, .y = {1}}};
  EXPECT_NO_THROW(r.AddFigure(LineChart(s, {.title = "one operation"}), "ok"));
  EXPECT_NO_THROW(r.AddFigure(NoData("on <use> href"), "ok"));
}

TEST(Report, InvalidHeadings) {
  APPRENTICE_EXPECT_THROW_WITH(Report(""), InvalidArgument, "expected a title");
  Report r("t");
  APPRENTICE_EXPECT_THROW_WITH(r.AddSubsection("Bottle"), InvalidArgument,
                               "expected a section before it, found none");
  APPRENTICE_EXPECT_THROW_WITH(r.AddSection(""), InvalidArgument, "expected a heading");
  r.AddSection("A");
  APPRENTICE_EXPECT_THROW_WITH(r.AddSubsection(""), InvalidArgument, "expected a heading");
}

TEST(Report, WritesAtomically) {
  testing::TempDir dir;
  const Report r = FullReport();
  const std::string path = dir / "report.html";
  r.Write(path);
  EXPECT_EQ(io::ReadInputFile(path), r.ToHtml());
  // Rewriting replaces the file and leaves no temporary behind.
  Report other("other");
  other.Write(path);
  EXPECT_EQ(io::ReadInputFile(path), other.ToHtml());
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
  EXPECT_THROW(r.Write(dir / "missing/folder/report.html"), IoError);
}

}  // namespace
}  // namespace apprentice::report
