// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Charts as inline SVG for the self-contained evaluation reports of report.h:
/// heat maps (confusion matrices), line and step charts (seed 003 Algorithm 1
/// probability timelines of seed 003 section 3.2.3, optimisation traces of section 3.2.2),
/// grouped bar charts (our metrics beside the published ones of section 4) and
/// segment timelines (true versus predicted operations or gestures).
///
/// Every builder returns one `<svg class="chart">` element with a viewBox
/// 1000 units wide and `width="100%"`: at 1000 px on screen the text is 12-14
/// px. The output is meant to be inlined in HTML, so it carries no `xmlns`
/// (the HTML parser supplies the SVG namespace, and the page then holds no
/// `http://` reference at all); StandaloneSvg() adds it for a separate .svg
/// file. The charts use no ids, scripts, images, fonts or CSS of their own, so
/// any number of them can share one page.
///
/// Determinism: coordinates are written with one decimal, values with the
/// decimals their format asks for, and nothing depends on the clock or the
/// locale, so equal inputs give equal bytes.
///
/// Data conventions, the same for every chart:
/// - a *value* that is NaN or +/-inf is *missing*: a gap in a line, "n/a" in a bar
///   chart or a heat-map cell; "nan" or "inf" never reaches the SVG;
/// - a *coordinate* given by the caller (a marker, a span, a segment
///   boundary, an axis limit) must be finite, or InvalidArgument is thrown;
/// - sizes that disagree (x and y of a series, labels and matrix, values and
///   categories) throw InvalidArgument;
/// - empty data (no series, no category, a 0 x 0 matrix, no segment) gives the
///   NoData() placeholder, so that a report of a partial evaluation still
///   renders and says so where the chart would be.
///
/// @code
///   Eigen::MatrixXd confusion(2, 2);
///   confusion << 0.9, 0.1, 0.25, 0.75;
///   std::vector<std::string> ops = {"G", "P"};
///   std::string svg = report::HeatMap(confusion, ops, ops, {.x_title = "recognised as"});
/// @endcode

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace apprentice::report {

/// `text` made safe as XML/HTML character data or attribute value: `&`, `<`,
/// `>`, `"` and `'` become entities; control characters other than tab, line
/// feed and carriage return, and bytes that are not valid UTF-8, become
/// U+FFFD (they are not allowed in HTML or XML).
std::string EscapeXml(std::string_view text);

/// Adds the SVG namespace (and an XML declaration) to an inline chart, for
/// writing it as a separate .svg file.
/// @throws InvalidArgument unless `svg` starts with "<svg".
std::string StandaloneSvg(std::string_view svg);

// ---------------------------------------------------------------- colours

/// Number of distinct categorical colours before CategoricalColour() cycles.
inline constexpr size_t kNumCategoricalColours = 16;

/// Categorical colour `index` as "#rrggbb". Indices 0-7 are the Okabe-Ito
/// palette, which stays distinguishable under the common colour-vision
/// deficiencies: blue #0072b2, orange #e69f00, bluish green #009e73,
/// vermillion #d55e00, reddish purple #cc79a7, sky blue #56b4e9, yellow
/// #f0e442, black #000000. Indices 8-15 are colours of Paul Tol's schemes:
/// purple #aa3377, dark green #225522, pale cyan #99ddff, dark blue #222255,
/// red #ee6677, green #228833, pink #ffaabb, dark cyan #225555. Any two of
/// the 16 differ by a CIEDE2000 distance of at least 11, in normal vision and
/// under a simulated deuteranopia. Then the sequence repeats.
std::string CategoricalColour(size_t index);

/// Sequential colour scales, sampled stops interpolated linearly in sRGB.
enum class SequentialPalette {
  /// ColorBrewer "Blues", 9 stops from #f7fbff (0) to #08306b (1): white at
  /// 0, so a confusion matrix's many zero cells stay quiet, and it prints
  /// well in greyscale. The default of heat maps.
  kBlues,
  /// viridis (viridisLite::viridis(10): #440154 ... #fde725): perceptually
  /// uniform and colour-blind safe, for dense data without a natural zero.
  kViridis,
};

/// The colour at `t`  in  [0, 1] (clamped) of `palette`, "#rrggbb".
/// @throws InvalidArgument if `t` is NaN.
std::string SequentialColour(double t, SequentialPalette palette = SequentialPalette::kBlues);

/// "#000000" or "#ffffff", whichever has the higher WCAG 2 contrast ratio
/// with `background` ("#rrggbb").
/// @throws InvalidArgument for a malformed colour.
std::string ContrastingTextColour(std::string_view background);

// ------------------------------------------------------------------ ticks

/// Axis ticks: every multiple of `step` from the first at or below the range
/// to the first at or above it ("loose" labelling, so the axis ends on a
/// labelled tick).
struct Ticks {
  std::vector<double> values;  ///< Ascending, equally spaced by step.
  double step = 0;             ///< 1, 2 or 5 times a power of ten.
  int decimals = 0;            ///< Decimals that write every tick exactly.

  /// `value` with `decimals` decimals ("-0" written "0").
  std::string Label(double value) const;
};

/// Ticks for [lo, hi] by the 1-2-5 rule: the smallest step of the form
/// {1, 2, 5} x 10^k whose loose ticks number at most `max_ticks`. For example
/// [0, 1] -> 0, 0.2, ..., 1; [0.013, 0.97] -> the same; [-3, 1200] -> -200, 0, ...,
/// 1200 (8 ticks). A degenerate range lo = hi is widened to lo +/- 10 % of |lo|
/// (+/- 1 for lo = 0) first.
/// @throws InvalidArgument for non-finite bounds, lo > hi, max_ticks < 3 (a
///   range around 0 needs -step, 0 and step), or a range too narrow for its
///   magnitude to label exactly (more than 10^15 steps from zero).
Ticks NiceTicks(double lo, double hi, int max_ticks = 8);

// ----------------------------------------------------------------- charts

/// A dashed box saying "no data", with `title` above it when non-empty: what
/// every builder returns for empty data.
std::string NoData(std::string_view title = "");

/// How a heat map writes the value of a cell.
enum class CellFormat {
  kPercent,  ///< A fraction as a percentage, "87.5%".
  kCount,    ///< Rounded to an integer, "35".
  kNumber,   ///< With HeatMapOptions::decimals decimals.
};

struct HeatMapOptions {
  std::string title;    ///< Drawn above the chart when non-empty.
  std::string x_title;  ///< Under the column labels, e.g. "recognised as".
  std::string y_title;  ///< Beside the row labels, e.g. "performed".
  CellFormat format = CellFormat::kPercent;
  int decimals = 1;  ///< For kPercent and kNumber; 0-6.
  /// Divide every row by the sum of its non-missing values first (counts ->
  /// row fractions); a row summing to 0 becomes missing.
  bool normalise_rows = false;
  /// Colour scale limits; by default [0, 1] for kPercent, else [0, the largest
  /// value] ([0, 1] when that is not positive). Values outside are clamped.
  std::optional<double> min;
  std::optional<double> max;
  SequentialPalette palette = SequentialPalette::kBlues;
  bool highlight_diagonal = true;  ///< Outline cells (i, i): the correct answers.
  /// Seed 002 Fig. 11's form: each cell white with a centred square whose
  /// side is proportional to the value's place on the colour scale (coloured
  /// by it, a minimum of 0 giving no square), the value written over it.
  bool sized_cells = false;
};

/// A matrix as coloured cells with their values written in, row labels at
/// the left, column labels below (slanted when they do not fit), and a colour
/// legend on the right. Text in a cell is black or white for contrast;
/// missing cells are grey with "n/a". Every cell is a `<rect class="cell">`.
/// @throws InvalidArgument if the label counts differ from the matrix's rows
///   or columns, decimals is outside 0-6, or min/max are non-finite or
///   min >= max.
std::string HeatMap(const Eigen::MatrixXd& values, std::span<const std::string> row_labels,
                    std::span<const std::string> column_labels, const HeatMapOptions& options = {});

/// One line of a line chart: points (x[i], y[i]) joined in the given order;
/// a missing x or y breaks the line.
struct Series {
  std::string name;  ///< In the legend.
  std::vector<double> x;
  std::vector<double> y;
  bool dashed = false;
  /// Index into CategoricalColour(); by default the series' position, so
  /// charts that list the same names in the same order share colours.
  std::optional<size_t> colour;
};

/// A vertical line across the plot with its label above it (e.g. where
/// seed 003 Algorithm 1 starts an operation).
struct Marker {
  double x = 0;
  std::string label;
};

/// A shaded interval [start, end] of x with its label inside at the top (e.g.
/// a true operation segment).
struct Span {
  double start = 0;
  double end = 0;
  std::string label;
};

struct LineChartOptions {
  std::string title;
  std::string x_title;
  std::string y_title;
  /// Axis limits; by default the data's extent (with markers, spans and the
  /// threshold): exactly for x (a time axis ends where the data ends), widened
  /// to the enclosing nice ticks for y. Data outside the limits is clipped.
  std::optional<double> x_min, x_max, y_min, y_max;
  bool y_percent = false;  ///< Label the y axis as percentages of fractions.
  /// A horizontal dashed line (e.g. seed 003 Algorithm 1's 30 % acceptance level).
  std::optional<double> threshold;
  std::string threshold_label;
  /// Marker and span colours follow the series of the same name (the
  /// operation a segment or a start belongs to), else grey.
  std::vector<Marker> markers;
  std::vector<Span> spans;
  /// Draw each series as a step function (value held until the next x), for
  /// optimisation traces whose value changes only at iterations.
  bool step = false;
  bool show_points = false;  ///< A dot at every point.
  double plot_height = 320;  ///< Height of the plotting area, 100-2000.
};

/// Lines over a shared x axis with nice ticks, axis titles, a legend under
/// the plot, an optional threshold line, vertical markers and shaded spans.
/// No series with a finite point gives NoData().
/// @throws InvalidArgument if a series' x and y differ in size, a marker or
///   span bound or axis limit is non-finite, a span ends before it starts, a
///   limit pair is not increasing, or plot_height is outside 100-2000.
std::string LineChart(std::span<const Series> series, const LineChartOptions& options = {});

/// One group member of a bar chart: a value per category (missing allowed).
struct BarSeries {
  std::string name;
  std::vector<double> values;
  std::optional<size_t> colour;  ///< As Series::colour.
};

struct BarChartOptions {
  std::string title;
  std::string x_title;
  std::string y_title;
  bool percent = true;  ///< Values are fractions, written as percentages.
  int decimals = 1;     ///< Of the value written above each bar; 0-6.
  /// Axis limits; by default from 0 (or the lowest negative value) to the
  /// highest value, widened to nice ticks.
  std::optional<double> y_min, y_max;
  double plot_height = 280;          ///< 100-2000.
  std::string missing_text = "n/a";  ///< Written in place of a missing bar.
};

/// Grouped bars: one group per category, one bar per series, the value above
/// each bar when it fits, missing_text for a missing value; legend under the plot.
/// No category or no series gives NoData().
/// @throws InvalidArgument if a series has not one value per category, or for
///   invalid limits, decimals or plot_height.
std::string BarChart(std::span<const std::string> categories, std::span<const BarSeries> series,
                     const BarChartOptions& options = {});

/// A labelled interval [start, end) of a timeline row.
struct TimelineSegment {
  double start = 0;
  double end = 0;
  std::string label;
};

/// One row of a segment timeline, e.g. "truth" or "predicted".
struct TimelineRow {
  std::string name;
  std::vector<TimelineSegment> segments;
};

struct SegmentTimelineOptions {
  std::string title;
  std::string x_title = "time (s)";
  /// Label order for colours and the legend (e.g. the object's operations);
  /// labels not listed follow in order of first appearance. A label has the
  /// same colour in every row, and label i has CategoricalColour(i), as
  /// series i of a line chart.
  std::vector<std::string> labels;
  /// Time axis limits; by default the segments' extent exactly.
  std::optional<double> x_min, x_max;
};

/// Rows of coloured segments on a common time axis, the label written inside
/// a segment when it fits, with a legend of the labels. Rows without segments
/// are drawn empty; no segment in any row (and no x limits) gives NoData().
/// @throws InvalidArgument for a non-finite segment bound, end <= start, an
///   empty segment label, a repeated or empty name in options.labels, or
///   invalid limits.
std::string SegmentTimeline(std::span<const TimelineRow> rows,
                            const SegmentTimelineOptions& options = {});

}  // namespace apprentice::report
