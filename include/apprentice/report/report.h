// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A self-contained HTML evaluation report: one UTF-8 HTML5 file with its CSS
/// inline and its charts as inline SVG (svg.h), which opens without network --
/// no scripts, no fonts, no images, no `http://` reference. It holds a title,
/// metadata lines (command, version, date: all passed in by the caller, so
/// the same content gives the same bytes), a table of contents, sections with
/// anchors, paragraphs, code blocks, tables (numbers formatted, better/worse
/// emphasis, a published-figures column) and numbered figures.
///
/// @code
///   report::Report report("Seed 003 evaluation");
///   report.AddMetadata("command", "apprentice pbd evaluate bench/");
///   report.AddSection("Operation recognition");
///   report.AddParagraph(report::RichText("Leave-one-out over ").Code("40").Plain(" demos."));
///   report.AddFigure(report::HeatMap(confusion, ops, ops), "Confusion matrix, bottle.");
///   report.AddTable(report::ComparisonTable(rows, {.caption = "Metrics of seed 003 section 4."}));
///   report.Write("report.html");
/// @endcode

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace apprentice::report {

/// How a number is written in a table.
enum class NumberStyle {
  kFixed,       ///< "0.764" (decimals).
  kPercent,     ///< A fraction as a percentage: 0.764 -> "76.4%".
  kInteger,     ///< Rounded to the nearest integer: "40".
  kScientific,  ///< "7.640e-01".
};

struct NumberFormat {
  NumberStyle style = NumberStyle::kFixed;
  int decimals = 3;  ///< 0-12; ignored by kInteger.
  std::string unit;  ///< Appended after a space when non-empty ("12.5 s").
};

/// `value` written as `format` says. NaN is "n/a", +/-inf is "inf" / "-inf", and a
/// value that rounds to zero is never written "-0".
/// @throws InvalidArgument for decimals outside 0-12.
std::string FormatNumber(double value, const NumberFormat& format);

/// How a table cell stands out.
enum class Emphasis {
  kNone,
  kStrong,  ///< Bold, e.g. the best value of a column.
  kBetter,  ///< Green with "^": better than the reference it is compared with.
  kWorse,   ///< Red with "v": worse than the reference.
};

/// One table cell: text (left-aligned) or a formatted number (right-aligned,
/// tabular figures).
struct Cell {
  std::string text;  ///< As written (escaped when the table is rendered).
  bool numeric = false;
  bool missing = false;  ///< A NaN number: "n/a", greyed.
  Emphasis emphasis = Emphasis::kNone;

  static Cell Text(std::string text, Emphasis emphasis = Emphasis::kNone);
  /// @throws InvalidArgument as FormatNumber.
  static Cell Number(double value, const NumberFormat& format = {},
                     Emphasis emphasis = Emphasis::kNone);
  /// A fraction as a percentage with `decimals` decimals.
  static Cell Percent(double fraction, int decimals = 1, Emphasis emphasis = Emphasis::kNone);
  static Cell Integer(int64_t value, Emphasis emphasis = Emphasis::kNone);
};

/// A table: one header row, then rows of cells, with an optional caption.
/// Columns marked published (MarkPublished) are shaded as reference values
/// that were not measured by us.
class Table {
 public:
  /// @throws InvalidArgument for an empty header.
  explicit Table(std::vector<std::string> header, std::string caption = "");

  /// @throws InvalidArgument unless there is one cell per column.
  void AddRow(std::vector<Cell> cells);
  /// @throws InvalidArgument for a column outside the header.
  void MarkPublished(size_t column);

  size_t num_columns() const { return header_.size(); }
  size_t num_rows() const { return rows_.size(); }
  const std::string& caption() const { return caption_; }
  void set_caption(std::string caption) { caption_ = std::move(caption); }

  /// The `<table>` element; `id` (may be empty) becomes its id attribute and
  /// `caption_prefix` ("Table 2. ") precedes the caption.
  std::string ToHtml(std::string_view id = "", std::string_view caption_prefix = "") const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<Cell>> rows_;
  std::vector<bool> published_;
  std::string caption_;
};

/// One metric of a comparison with published figures.
struct ComparisonRow {
  std::string metric;
  double value = std::numeric_limits<double>::quiet_NaN();  ///< Ours; NaN = not measured.
  std::optional<double> published;  ///< The reference figure, if there is one.
  /// How the reference states it when it is not exact ("> 95%", "~ 40%");
  /// shown instead of the formatted number, which is still compared.
  std::string published_text;
  bool higher_is_better = true;
};

struct ComparisonOptions {
  std::string metric_header = "metric";
  std::string value_header = "apprentice";
  std::string published_header = "seed 003 published";
  NumberFormat format = {.style = NumberStyle::kPercent, .decimals = 1};
  /// |ours - published| <= tolerance is "on a par": no better/worse emphasis.
  double tolerance = 0;
  /// A difference column (percentage points, "+3.2 pp", for percentages).
  bool difference = true;
  std::string caption;
  std::string missing_text = "n/a";  ///< Our value when it is NaN (not measured).
};

/// A table metric | ours | published | difference, the published column
/// marked, and our value and the difference emphasised better or worse when
/// both numbers exist and differ by more than the tolerance.
/// @throws InvalidArgument for a negative or non-finite tolerance, or as
///   FormatNumber.
Table ComparisonTable(std::span<const ComparisonRow> rows, const ComparisonOptions& options = {});

/// Inline text with a small safe subset of markup: plain runs (escaped),
/// `<code>`, `<strong>`, `<em>` and links to anchors of the same page. No raw
/// HTML can be inserted.
class RichText {
 public:
  RichText() = default;
  explicit RichText(std::string_view plain) { Plain(plain); }

  RichText& Plain(std::string_view text);
  RichText& Code(std::string_view text);
  RichText& Bold(std::string_view text);
  RichText& Italic(std::string_view text);
  /// A link to `#anchor` (a section, figure or table id returned by Report).
  /// Report::ToHtml checks that the anchor exists.
  /// @throws InvalidArgument unless anchor is 1+ characters of [A-Za-z0-9_-].
  RichText& Ref(std::string_view anchor, std::string_view text);

  const std::string& html() const { return html_; }
  const std::vector<std::string>& anchors() const { return anchors_; }

 private:
  std::string html_;
  std::vector<std::string> anchors_;
};

/// The report. Elements appear in the order they are added; sections and
/// subsections are listed in the table of contents.
class Report {
 public:
  /// @throws InvalidArgument for an empty title.
  explicit Report(std::string title);

  void set_subtitle(std::string subtitle) { subtitle_ = std::move(subtitle); }
  /// A "name: value" line under the title, e.g. ("command", "apprentice pbd
  /// evaluate ..."), ("version", "0.1.0 (abc123)"), ("date", "2024-05-01").
  void AddMetadata(std::string name, std::string value);

  /// A level-2 heading; returns its anchor ("sec-" + a slug of the heading,
  /// "-2", "-3" ... when repeated).
  /// @throws InvalidArgument for an empty heading.
  std::string AddSection(std::string_view heading);
  /// A level-3 heading under the latest section; returns its anchor.
  /// @throws InvalidArgument for an empty heading or when no section exists.
  std::string AddSubsection(std::string_view heading);

  void AddParagraph(std::string_view text);
  void AddParagraph(const RichText& text);
  /// A preformatted block (a command line, a configuration excerpt).
  void AddCode(std::string_view text);
  /// A collapsed disclosure (`<details>` without `open`): `summary` is the one
  /// line shown, `text` a preformatted block shown only when the reader opens
  /// it (the raw JSON of a fold's choices, which would swamp a table cell).
  /// @throws InvalidArgument for an empty summary.
  void AddDetails(std::string_view summary, std::string_view text);
  void AddList(std::span<const std::string> items);

  /// Adds a numbered table ("Table N." before its caption); returns its
  /// anchor "table-N".
  std::string AddTable(const Table& table);
  /// Adds a numbered figure: a chart of svg.h and its caption ("Figure N."
  /// before it); returns its anchor "figure-N".
  /// @throws InvalidArgument unless `svg` is one `<svg ...>...</svg>` element
  ///   whose markup (not its text) has no script, style, foreignObject, image,
  ///   use, a, iframe or feImage element, no on... event attribute, no href and
  ///   no URL ("://", "url("), so that the page stays self-contained and
  ///   script-free.
  std::string AddFigure(std::string svg, std::string_view caption);

  size_t num_figures() const { return num_figures_; }
  size_t num_tables() const { return num_tables_; }

  /// The whole document.
  /// @throws InvalidArgument naming a RichText::Ref anchor that no section,
  ///   figure or table has.
  std::string ToHtml() const;
  /// ToHtml() written atomically (io::WriteFileAtomically).
  /// @throws IoError when writing fails, or as ToHtml.
  void Write(const std::string& path) const;

 private:
  struct Heading {
    int level;
    std::string text;
    std::string anchor;
  };
  std::string NewAnchor(std::string_view heading);

  std::string title_;
  std::string subtitle_;
  std::vector<std::pair<std::string, std::string>> metadata_;
  std::vector<Heading> headings_;
  std::vector<std::string> blocks_;  // HTML of each element, in order
  std::vector<std::string> anchors_;
  std::vector<std::string> refs_;
  size_t num_figures_ = 0;
  size_t num_tables_ = 0;
};

}  // namespace apprentice::report
