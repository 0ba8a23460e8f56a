// SPDX-License-Identifier: Apache-2.0
#include "apprentice/report/report.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <iterator>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/report/svg.h"

namespace apprentice::report {

namespace {

// A table is at least 40em wide (or the column): its caption, which cannot
// be wider than the table, would otherwise wrap every few words above a
// two-column table.
// Print-friendly and self-contained: system fonts only (Liberation Sans is
// the metric-compatible fallback the SVG text widths are measured for), no
// url(), no @import. Colours of emphasis are doubled by ^/v marks, so they do
// not rely on colour vision or colour printing.
constexpr std::string_view kCss = R"css(
*{box-sizing:border-box}
html{-webkit-text-size-adjust:100%}
body{margin:0;background:#fff;color:#222;font-size:16px;line-height:1.5;
 font-family:system-ui,-apple-system,"Segoe UI",Roboto,"Liberation Sans","DejaVu Sans",Arial,
 sans-serif}
.page{max-width:1040px;margin:0 auto;padding:24px 32px 48px}
header h1{font-size:1.8em;line-height:1.2;margin:0 0 .25em}
.subtitle{color:#555;font-size:1.1em;margin:0 0 .8em}
dl.meta{display:grid;grid-template-columns:max-content 1fr;gap:2px 16px;margin:0 0 1em;
 font-size:.9em;color:#444}
dl.meta dt{font-weight:600}
dl.meta dd{margin:0;overflow-wrap:anywhere}
nav.toc{border:1px solid #ddd;background:#fafafa;padding:8px 20px;margin:16px 0 24px}
nav.toc .toc-title{font-weight:600;margin:4px 0}
nav.toc ol{margin:0 0 4px;padding-left:1.4em}
h2{font-size:1.4em;line-height:1.25;border-bottom:1px solid #ddd;padding-bottom:4px;
 margin:1.6em 0 .6em}
h3{font-size:1.15em;line-height:1.3;margin:1.3em 0 .5em}
p{margin:.6em 0}
a{color:#0b5cad}
code,pre{font-size:.88em;
 font-family:ui-monospace,"DejaVu Sans Mono","Liberation Mono",Menlo,Consolas,monospace}
code{background:#f2f2f2;padding:0 .25em;border-radius:3px}
pre{background:#f6f6f6;border:1px solid #e2e2e2;padding:8px 12px;white-space:pre-wrap;
 overflow-wrap:anywhere}
pre code{background:none;padding:0}
details{margin:.3em 0}
details>summary{cursor:pointer;color:#0b5cad}
details>pre{margin:.3em 0 .8em}
figure{margin:1.2em 0}
figure svg{display:block;width:100%;height:auto}
figcaption{font-size:.92em;color:#444;margin:.4em 0 0}
.label{font-weight:600}
.table-wrap{overflow-x:auto;margin:1em 0}
table{border-collapse:collapse;font-size:.95em;min-width:min(100%,40em)}
caption{caption-side:top;text-align:left;font-size:.92em;color:#444;padding-bottom:.4em}
th,td{padding:4px 8px;border-bottom:1px solid #e2e2e2;text-align:left;vertical-align:top}
thead th{border-bottom:2px solid #888;background:#f6f6f6}
.num{text-align:right;font-variant-numeric:tabular-nums}
td.num{white-space:nowrap}
td.strong{font-weight:700}
td.better{color:#1a6b36;background:#e8f5ec;font-weight:600}
td.better::after{content:" \25B2";font-size:.75em}
td.worse{color:#a4261d;background:#fbeae8}
td.worse::after{content:" \25BC";font-size:.75em}
td.missing{color:#888}
.published{background:#f3f3f8;font-style:italic}
@page{margin:15mm}
@media print{
body{font-size:10.5pt}
.page{max-width:none;padding:0}
a{color:inherit;text-decoration:none}
h2,h3{break-after:avoid}
figure,table,pre{break-inside:avoid}
td.better,td.worse,.published,thead th{-webkit-print-color-adjust:exact;print-color-adjust:exact}
}
)css";

std::string Fixed(double value, int decimals) {
  std::string s = fmt::format("{:.{}f}", value, decimals);
  if (!s.empty() && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

bool IsAnchor(std::string_view a) {
  return !a.empty() && std::all_of(a.begin(), a.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Table text as HTML that may wrap after each '_' (<wbr>, which a copy
// leaves out), so that snake_case names (proc_classification5, hammer_medium)
// do not force a column as wide as the whole name. Only a header or a cell of
// one word: text with spaces wraps at them, and a list of ids
// ("Knot_Tying_B001, Knot_Tying_B002") broken inside its ids reads badly.
std::string BreakableText(std::string_view text, bool header) {
  if (!header && text.find(' ') != std::string_view::npos) return EscapeXml(text);
  std::string out;
  size_t start = 0;
  for (size_t i = text.find('_'); i != std::string_view::npos; i = text.find('_', start)) {
    out += EscapeXml(text.substr(start, i + 1 - start)) + "<wbr>";
    start = i + 1;
  }
  return out + EscapeXml(text.substr(start));
}

std::string_view EmphasisClass(Emphasis e) {
  switch (e) {
    case Emphasis::kNone:
      return "";
    case Emphasis::kStrong:
      return "strong";
    case Emphasis::kBetter:
      return "better";
    case Emphasis::kWorse:
      return "worse";
  }
  return "";
}

std::string ClassAttribute(const std::vector<std::string_view>& classes) {
  std::string joined;
  for (std::string_view c : classes) {
    if (c.empty()) continue;
    if (!joined.empty()) joined += ' ';
    joined += c;
  }
  return joined.empty() ? "" : fmt::format(" class=\"{}\"", joined);
}

// Throws unless the markup of `svg` (its tags: text is escaped, so every '<'
// starts one) can neither run a script nor fetch anything.
void CheckSelfContained(std::string_view svg) {
  static constexpr std::array<std::string_view, 8> kBannedElements = {
      "script", "style", "foreignobject", "image", "use", "a", "iframe", "feimage"};
  const auto reject = [](std::string_view what, std::string_view tag) {
    throw InvalidArgument(fmt::format(
        "Report::AddFigure: expected a self-contained chart without scripts or links, found {} "
        "in {}",
        what, QuoteFound(tag)));
  };
  size_t pos = 0;
  while ((pos = svg.find('<', pos)) != std::string_view::npos) {
    const size_t end = svg.find('>', pos);
    const std::string tag =
        Lower(svg.substr(pos, end == std::string_view::npos ? end : end - pos + 1));
    pos = end == std::string_view::npos ? svg.size() : end + 1;
    size_t name_begin = tag.starts_with("</") ? 2 : 1;
    size_t name_end = name_begin;
    while (name_end < tag.size() && (std::isalnum(static_cast<unsigned char>(tag[name_end])) ||
                                     tag[name_end] == ':' || tag[name_end] == '-')) {
      ++name_end;
    }
    const std::string_view name = std::string_view(tag).substr(name_begin, name_end - name_begin);
    if (std::find(kBannedElements.begin(), kBannedElements.end(), name) != kBannedElements.end()) {
      reject(fmt::format("a <{}> element", name), tag);
    }
    if (tag.find("://") != std::string::npos || tag.find("url(") != std::string::npos) {
      reject("a URL", tag);
    }
    // Attribute names (values skipped, quoted or not): an event handler
    // (on...) runs script, an href fetches.
    const auto is_name = [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == ':' || c == '-' || c == '_';
    };
    size_t i = name_end;
    while (i < tag.size()) {
      if (!is_name(tag[i])) {
        ++i;
        continue;
      }
      const size_t a = i;
      while (i < tag.size() && is_name(tag[i])) ++i;
      const std::string_view attribute = std::string_view(tag).substr(a, i - a);
      if (attribute.starts_with("on") || attribute.find("href") != std::string_view::npos) {
        reject(fmt::format("attribute {}", attribute), tag);
      }
      while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
      if (i >= tag.size() || tag[i] != '=') continue;
      ++i;
      while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
      if (i < tag.size() && (tag[i] == '"' || tag[i] == '\'')) {
        const size_t close = tag.find(tag[i], i + 1);
        i = close == std::string::npos ? tag.size() : close + 1;
      } else {
        while (i < tag.size() && !std::isspace(static_cast<unsigned char>(tag[i])) &&
               tag[i] != '>') {
          ++i;
        }
      }
    }
  }
}

}  // namespace

std::string FormatNumber(double value, const NumberFormat& f) {
  if (f.decimals < 0 || f.decimals > 12) {
    throw InvalidArgument(
        fmt::format("number format: expected 0 to 12 decimals, found {}", f.decimals));
  }
  std::string s;
  if (std::isnan(value)) return "n/a";
  if (std::isinf(value)) {
    s = value > 0 ? "∞" : "−∞";
  } else {
    switch (f.style) {
      case NumberStyle::kFixed:
        s = Fixed(value, f.decimals);
        break;
      case NumberStyle::kPercent:
        s = Fixed(value * 100, f.decimals) + "%";
        break;
      case NumberStyle::kInteger:
        s = Fixed(std::round(value), 0);
        break;
      case NumberStyle::kScientific:
        s = fmt::format("{:.{}e}", value == 0 ? 0.0 : value, f.decimals);
        break;
    }
  }
  if (!f.unit.empty()) s += " " + f.unit;
  return s;
}

Cell Cell::Text(std::string text, Emphasis emphasis) {
  return Cell{.text = std::move(text), .emphasis = emphasis};
}

Cell Cell::Number(double value, const NumberFormat& format, Emphasis emphasis) {
  return Cell{.text = FormatNumber(value, format),
              .numeric = true,
              .missing = std::isnan(value),
              .emphasis = emphasis};
}

Cell Cell::Percent(double fraction, int decimals, Emphasis emphasis) {
  return Number(fraction, {.style = NumberStyle::kPercent, .decimals = decimals}, emphasis);
}

Cell Cell::Integer(int64_t value, Emphasis emphasis) {
  return Cell{.text = std::to_string(value), .numeric = true, .emphasis = emphasis};
}

// ------------------------------------------------------------------ Table

Table::Table(std::vector<std::string> header, std::string caption)
    : header_(std::move(header)), published_(header_.size(), false), caption_(std::move(caption)) {
  if (header_.empty()) throw InvalidArgument("Table: expected at least one column, found none");
}

void Table::AddRow(std::vector<Cell> cells) {
  if (cells.size() != header_.size()) {
    throw InvalidArgument(fmt::format("Table row {}: expected {} cells (one per column), found {}",
                                      rows_.size() + 1, header_.size(), cells.size()));
  }
  rows_.push_back(std::move(cells));
}

void Table::MarkPublished(size_t column) {
  if (column >= header_.size()) {
    throw InvalidArgument(fmt::format("Table::MarkPublished: expected a column below {}, found {}",
                                      header_.size(), column));
  }
  published_[column] = true;
}

std::string Table::ToHtml(std::string_view id, std::string_view caption_prefix) const {
  std::string out = "<div class=\"table-wrap\"><table";
  if (!id.empty()) fmt::format_to(std::back_inserter(out), " id=\"{}\"", EscapeXml(id));
  out += ">\n";
  if (!caption_.empty() || !caption_prefix.empty()) {
    out += "<caption>";
    if (!caption_prefix.empty()) {
      fmt::format_to(std::back_inserter(out), "<span class=\"label\">{}</span>",
                     EscapeXml(caption_prefix));
    }
    out += EscapeXml(caption_) + "</caption>\n";
  }
  // A column whose cells are all numbers has its header right-aligned too.
  std::vector<bool> numeric(header_.size(), !rows_.empty());
  for (const auto& row : rows_) {
    for (size_t j = 0; j < row.size(); ++j) numeric[j] = numeric[j] && row[j].numeric;
  }
  out += "<thead><tr>";
  for (size_t j = 0; j < header_.size(); ++j) {
    fmt::format_to(std::back_inserter(out), "<th scope=\"col\"{}>{}</th>",
                   ClassAttribute({numeric[j] ? "num" : "", published_[j] ? "published" : ""}),
                   BreakableText(header_[j], true));
  }
  out += "</tr></thead>\n<tbody>\n";
  for (const auto& row : rows_) {
    out += "<tr>";
    for (size_t j = 0; j < row.size(); ++j) {
      const Cell& c = row[j];
      fmt::format_to(std::back_inserter(out), "<td{}>{}</td>",
                     ClassAttribute({c.numeric ? "num" : "", EmphasisClass(c.emphasis),
                                     c.missing ? "missing" : "", published_[j] ? "published" : ""}),
                     BreakableText(c.text, false));
    }
    out += "</tr>\n";
  }
  out += "</tbody>\n</table></div>";
  return out;
}

Table ComparisonTable(std::span<const ComparisonRow> rows, const ComparisonOptions& o) {
  if (!std::isfinite(o.tolerance) || o.tolerance < 0) {
    throw InvalidArgument(
        fmt::format("comparison tolerance: expected a finite number >= 0, found {}", o.tolerance));
  }
  FormatNumber(0, o.format);  // validates the format even for an empty table
  std::vector<std::string> header = {o.metric_header, o.value_header, o.published_header};
  if (o.difference) header.emplace_back("difference");
  Table table(std::move(header), o.caption);
  table.MarkPublished(2);
  const bool percent = o.format.style == NumberStyle::kPercent;
  for (const ComparisonRow& r : rows) {
    std::vector<Cell> cells;
    cells.push_back(Cell::Text(r.metric));
    Emphasis emphasis = Emphasis::kNone;
    const bool comparable = std::isfinite(r.value) && r.published && std::isfinite(*r.published);
    const double d = comparable ? r.value - *r.published : 0;
    if (comparable && std::abs(d) > o.tolerance) {
      emphasis = (d > 0) == r.higher_is_better ? Emphasis::kBetter : Emphasis::kWorse;
    }
    if (std::isnan(r.value)) {
      cells.push_back({.text = o.missing_text, .numeric = true, .missing = true});
    } else {
      cells.push_back(Cell::Number(r.value, o.format, emphasis));
    }
    if (!r.published) {
      cells.push_back({.text = "—", .numeric = true, .missing = true});
    } else if (!r.published_text.empty()) {
      cells.push_back({.text = r.published_text, .numeric = true});
    } else {
      cells.push_back(Cell::Number(*r.published, o.format));
    }
    if (o.difference) {
      if (!comparable) {
        cells.push_back({.text = "—", .numeric = true, .missing = true});
      } else {
        // Percentages differ by percentage points; other styles in their own unit.
        const double shown = percent ? d * 100 : d;
        const int decimals = o.format.style == NumberStyle::kInteger ? 0 : o.format.decimals;
        std::string text = fmt::format("{:+.{}f}", shown, decimals);
        if (text[0] == '-' && text.find_first_not_of("-0.") == std::string::npos) text[0] = '+';
        if (percent) {
          text += " pp";
        } else if (!o.format.unit.empty()) {
          text += " " + o.format.unit;
        }
        cells.push_back({.text = std::move(text), .numeric = true, .emphasis = emphasis});
      }
    }
    table.AddRow(std::move(cells));
  }
  return table;
}

// --------------------------------------------------------------- RichText

RichText& RichText::Plain(std::string_view text) {
  html_ += EscapeXml(text);
  return *this;
}

RichText& RichText::Code(std::string_view text) {
  html_ += "<code>" + EscapeXml(text) + "</code>";
  return *this;
}

RichText& RichText::Bold(std::string_view text) {
  html_ += "<strong>" + EscapeXml(text) + "</strong>";
  return *this;
}

RichText& RichText::Italic(std::string_view text) {
  html_ += "<em>" + EscapeXml(text) + "</em>";
  return *this;
}

RichText& RichText::Ref(std::string_view anchor, std::string_view text) {
  if (!IsAnchor(anchor)) {
    throw InvalidArgument(
        fmt::format("RichText::Ref: expected an anchor of letters, digits, '-' and '_', found {}",
                    QuoteFound(anchor)));
  }
  html_ += fmt::format("<a href=\"#{}\">{}</a>", anchor, EscapeXml(text));
  anchors_.emplace_back(anchor);
  return *this;
}

// ----------------------------------------------------------------- Report

Report::Report(std::string title) : title_(std::move(title)) {
  if (title_.empty()) throw InvalidArgument("Report: expected a title, found an empty one");
}

void Report::AddMetadata(std::string name, std::string value) {
  metadata_.emplace_back(std::move(name), std::move(value));
}

std::string Report::NewAnchor(std::string_view heading) {
  // "sec-" + lower-case ASCII letters and digits, every other run of bytes
  // one '-', at most 48 characters: readable in a URL and a valid id.
  std::string slug;
  for (const char ch : heading) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) && c < 0x80) {
      slug += static_cast<char>(std::tolower(c));
    } else if (!slug.empty() && slug.back() != '-') {
      slug += '-';
    }
    if (slug.size() >= 48) break;
  }
  while (!slug.empty() && slug.back() == '-') slug.pop_back();
  const std::string base = "sec-" + (slug.empty() ? std::string("section") : slug);
  std::string anchor = base;
  for (int n = 2; std::find(anchors_.begin(), anchors_.end(), anchor) != anchors_.end(); ++n) {
    anchor = fmt::format("{}-{}", base, n);
  }
  anchors_.push_back(anchor);
  return anchor;
}

std::string Report::AddSection(std::string_view heading) {
  if (heading.empty()) throw InvalidArgument("Report::AddSection: expected a heading, found \"\"");
  std::string anchor = NewAnchor(heading);
  headings_.push_back({2, std::string(heading), anchor});
  blocks_.push_back(fmt::format("<h2 id=\"{}\">{}</h2>", anchor, EscapeXml(heading)));
  return anchor;
}

std::string Report::AddSubsection(std::string_view heading) {
  if (heading.empty()) {
    throw InvalidArgument("Report::AddSubsection: expected a heading, found \"\"");
  }
  if (headings_.empty()) {
    throw InvalidArgument(fmt::format(
        "Report::AddSubsection {}: expected a section before it, found none", QuoteFound(heading)));
  }
  std::string anchor = NewAnchor(heading);
  headings_.push_back({3, std::string(heading), anchor});
  blocks_.push_back(fmt::format("<h3 id=\"{}\">{}</h3>", anchor, EscapeXml(heading)));
  return anchor;
}

void Report::AddParagraph(std::string_view text) {
  blocks_.push_back("<p>" + EscapeXml(text) + "</p>");
}

void Report::AddParagraph(const RichText& text) {
  blocks_.push_back("<p>" + text.html() + "</p>");
  refs_.insert(refs_.end(), text.anchors().begin(), text.anchors().end());
}

void Report::AddCode(std::string_view text) {
  blocks_.push_back("<pre><code>" + EscapeXml(text) + "</code></pre>");
}

void Report::AddDetails(std::string_view summary, std::string_view text) {
  if (summary.empty()) throw InvalidArgument("Report::AddDetails: expected a summary, found \"\"");
  blocks_.push_back("<details><summary>" + EscapeXml(summary) + "</summary><pre><code>" +
                    EscapeXml(text) + "</code></pre></details>");
}

void Report::AddList(std::span<const std::string> items) {
  if (items.empty()) return;  // an empty <ul> would show nothing either
  std::string out = "<ul>\n";
  for (const auto& item : items) out += "<li>" + EscapeXml(item) + "</li>\n";
  out += "</ul>";
  blocks_.push_back(std::move(out));
}

std::string Report::AddTable(const Table& table) {
  ++num_tables_;
  std::string anchor = fmt::format("table-{}", num_tables_);
  anchors_.push_back(anchor);
  blocks_.push_back(table.ToHtml(anchor, fmt::format("Table {}. ", num_tables_)));
  return anchor;
}

std::string Report::AddFigure(std::string svg, std::string_view caption) {
  while (!svg.empty() && std::isspace(static_cast<unsigned char>(svg.back()))) svg.pop_back();
  if (!svg.starts_with("<svg") || !svg.ends_with("</svg>")) {
    throw InvalidArgument(fmt::format(
        "Report::AddFigure: expected one <svg>…</svg> element, found {}", QuoteFound(svg)));
  }
  CheckSelfContained(svg);
  ++num_figures_;
  std::string anchor = fmt::format("figure-{}", num_figures_);
  anchors_.push_back(anchor);
  blocks_.push_back(fmt::format(
      "<figure id=\"{}\">\n{}\n<figcaption><span class=\"label\">Figure {}.</span> {}</figcaption>"
      "\n</figure>",
      anchor, svg, num_figures_, EscapeXml(caption)));
  return anchor;
}

std::string Report::ToHtml() const {
  for (const std::string& ref : refs_) {
    if (std::find(anchors_.begin(), anchors_.end(), ref) == anchors_.end()) {
      throw InvalidArgument(fmt::format(
          "report link #{}: expected the anchor of a section, figure or table, found none named {}",
          ref, QuoteFound(ref)));
    }
  }
  std::string out;
  auto it = std::back_inserter(out);
  fmt::format_to(it,
                 "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                 "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
                 "<title>{}</title>\n<style>{}</style>\n</head>\n<body>\n<div class=\"page\">\n"
                 "<header>\n<h1>{}</h1>\n",
                 EscapeXml(title_), kCss, EscapeXml(title_));
  if (!subtitle_.empty())
    fmt::format_to(it, "<p class=\"subtitle\">{}</p>\n", EscapeXml(subtitle_));
  if (!metadata_.empty()) {
    out += "<dl class=\"meta\">\n";
    for (const auto& [name, value] : metadata_) {
      fmt::format_to(it, "<dt>{}</dt><dd>{}</dd>\n", EscapeXml(name), EscapeXml(value));
    }
    out += "</dl>\n";
  }
  out += "</header>\n";
  if (!headings_.empty()) {
    out +=
        "<nav class=\"toc\" aria-label=\"Contents\">\n<p class=\"toc-title\">Contents</p>\n<ol>\n";
    for (size_t i = 0; i < headings_.size(); ++i) {
      const Heading& h = headings_[i];
      const bool first_sub = h.level == 3 && (i == 0 || headings_[i - 1].level == 2);
      if (first_sub) out += "<ol>\n";
      fmt::format_to(it, "<li><a href=\"#{}\">{}</a>", h.anchor, EscapeXml(h.text));
      const bool next_sub = i + 1 < headings_.size() && headings_[i + 1].level == 3;
      if (h.level == 2 && next_sub) {
        out += "\n";  // the <li> stays open for its subsections
        continue;
      }
      out += "</li>\n";
      if (h.level == 3 && !next_sub) out += "</ol></li>\n";
    }
    out += "</ol>\n</nav>\n";
  }
  out += "<main>\n";
  for (const std::string& block : blocks_) {
    out += block;
    out += "\n";
  }
  out += "</main>\n</div>\n</body>\n</html>\n";
  return out;
}

void Report::Write(const std::string& path) const { io::WriteFileAtomically(path, ToHtml()); }

}  // namespace apprentice::report
