// SPDX-License-Identifier: Apache-2.0
#include "apprentice/report/svg.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <map>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::report {

namespace {

// Geometry, in viewBox units (= pixels when the chart is shown 1000 px wide).
constexpr double kWidth = 1000;
constexpr double kFont = 14;       // titles of axes, legend
constexpr double kTickFont = 12;   // tick labels, marker labels
constexpr double kTitleFont = 16;  // chart title
constexpr double kPad = 12;        // outer margin
constexpr std::string_view kFontFamily = "'Liberation Sans', Arial, Helvetica, sans-serif";
constexpr std::string_view kText = "#222222";
constexpr std::string_view kMutedText = "#666666";
constexpr std::string_view kAxis = "#444444";
constexpr std::string_view kGrid = "#e2e2e2";
constexpr std::string_view kMissingFill = "#e6e6e6";
constexpr std::string_view kNeutral = "#777777";

// The categorical palette, 16 colours (JIGSAWS has 15 gestures):
// - 0-7: Okabe & Ito (2008), "Color Universal Design" (jfly.uni-koeln.de/color),
//   ordered so that the first colours are the most distinct on white (yellow,
//   the faintest, comes late);
// - 8-15: from Paul Tol (2021), "Colour schemes", technical note SRON/EPS/TN/
//   09-002 issue 3.2: dark green, dark blue, dark cyan of his "dark" scheme,
//   pink and pale cyan of "light", green, purple and red of "bright". Each
//   was picked in turn as the colour of Tol's schemes whose smallest CIEDE2000
//   distance to those before it, in normal vision and under a simulated
//   deuteranopia (Machado et al. 2009), is largest; then ordered so that the
//   dark ones alternate with lighter ones after black. Any two of the 16 then
//   differ by CIEDE2000 >= 11 both ways (the tints of Okabe-Ito used before
//   came to 5.5: sky blue beside the tint of blue, G6 beside G10 in a JIGSAWS
//   timeline); tests/report/svg_test.cc checks >= 10.
constexpr std::array<uint32_t, 16> kCategorical = {
    0x0072b2, 0xe69f00, 0x009e73, 0xd55e00, 0xcc79a7, 0x56b4e9, 0xf0e442, 0x000000,
    0xaa3377, 0x225522, 0x99ddff, 0x222255, 0xee6677, 0x228833, 0xffaabb, 0x225555};
static_assert(kCategorical.size() == kNumCategoricalColours);
// ColorBrewer 2.0 "Blues", 9 classes.
constexpr std::array<uint32_t, 9> kBlues = {0xf7fbff, 0xdeebf7, 0xc6dbef, 0x9ecae1, 0x6baed6,
                                            0x4292c6, 0x2171b5, 0x08519c, 0x08306b};
// viridisLite::viridis(10), the matplotlib map sampled at 10 equally spaced points.
constexpr std::array<uint32_t, 10> kViridis = {0x440154, 0x482878, 0x3e4a89, 0x31688e, 0x26828e,
                                               0x1f9e89, 0x35b779, 0x6dcd59, 0xb4de2c, 0xfde725};

// Advance widths of Helvetica (= Arial = Liberation Sans, metric-compatible)
// for ASCII 32-126, in 1/1000 em, from the Adobe Core 14 AFM files. Used to
// lay out legends and decide whether a label fits; other code points count
// as 0.6 em.
constexpr std::array<uint16_t, 95> kHelveticaWidths = {
    278,  278, 355, 556, 556, 889, 667, 191, 333, 333, 389, 584, 278, 333, 278, 278,  // ' '-'/'
    556,  556, 556, 556, 556, 556, 556, 556, 556, 556, 278, 278, 584, 584, 584, 556,  // '0'-'?'
    1015, 667, 667, 722, 722, 667, 611, 778, 722, 278, 500, 667, 556, 833, 722, 778,  // '@'-'O'
    667,  778, 722, 667, 611, 722, 667, 944, 667, 667, 611, 278, 278, 278, 469, 556,  // 'P'-'_'
    333,  556, 556, 500, 556, 556, 278, 556, 556, 222, 222, 500, 222, 833, 556, 556,  // '`'-'o'
    556,  556, 333, 500, 278, 556, 500, 722, 500, 500, 500, 334, 260, 334, 584};      // 'p'-'~'

double TextWidth(std::string_view text, double size, bool bold = false) {
  double em = 0;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 32 && c <= 126) {
      em += kHelveticaWidths[c - 32];
    } else if ((c & 0xC0) != 0x80) {  // a lead byte: one more code point
      em += 600;
    }
  }
  return em / 1000 * size * (bold ? 1.06 : 1.0);
}

std::string Fixed(double value, int decimals) {
  std::string s = fmt::format("{:.{}f}", value, decimals);
  // A value that rounds to zero from below prints "-0.0"; write "0.0".
  if (!s.empty() && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

// A coordinate. Callers keep coordinates finite; values far outside the
// chart (clipped data) are pulled in so that no number grows unbounded.
std::string C(double v) {
  APPRENTICE_DEMAND(std::isfinite(v));
  return Fixed(std::clamp(v, -1e5, 1e5), 1);
}

std::string Hex(uint32_t rgb) { return fmt::format("#{:06x}", rgb); }

uint32_t ParseHex(std::string_view colour) {
  const auto bad = [&] {
    return InvalidArgument(
        fmt::format("colour: expected \"#rrggbb\" (6 hex digits), found {}", QuoteFound(colour)));
  };
  if (colour.size() != 7 || colour[0] != '#') throw bad();
  uint32_t rgb = 0;
  for (size_t i = 1; i < 7; ++i) {
    const char c = colour[i];
    uint32_t d = 0;
    if (c >= '0' && c <= '9') {
      d = static_cast<uint32_t>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      d = static_cast<uint32_t>(c - 'a' + 10);
    } else if (c >= 'A' && c <= 'F') {
      d = static_cast<uint32_t>(c - 'A' + 10);
    } else {
      throw bad();
    }
    rgb = rgb * 16 + d;
  }
  return rgb;
}

bool Finite(double v) { return std::isfinite(v); }

// WCAG 2.x relative luminance of "#rrggbb".
double Luminance(uint32_t rgb) {
  double luminance = 0;
  const std::array<double, 3> weights = {0.2126, 0.7152, 0.0722};
  for (size_t k = 0; k < 3; ++k) {
    const double s = static_cast<double>((rgb >> (16 - 8 * k)) & 0xFF) / 255;
    const double linear = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
    luminance += weights[k] * linear;
  }
  return luminance;
}

// A colour for text on white: `colour` itself, or darkened (mixed with black
// in 10 % steps) until its contrast with white reaches 3 : 1 (WCAG AA for
// large text), so that labels in a series' colour stay legible (yellow,
// orange and sky blue do not reach it as they are).
std::string TextShade(std::string_view colour) {
  uint32_t rgb = ParseHex(colour);
  for (int step = 0; step < 10 && 1.05 / (Luminance(rgb) + 0.05) < 3; ++step) {
    uint32_t darker = 0;
    for (int shift = 16; shift >= 0; shift -= 8) {
      darker |= static_cast<uint32_t>(std::lround(((rgb >> shift) & 0xFF) * 0.9)) << shift;
    }
    rgb = darker;
  }
  return Hex(rgb);
}

// ------------------------------------------------------------ SVG writing

using Out = std::back_insert_iterator<std::string>;

struct TextStyle {
  double size = kFont;
  std::string_view anchor = "start";  // start, middle or end
  std::string_view fill = kText;
  bool bold = false;
  double rotate = 0;    // degrees, about (x, y)
  bool centre = false;  // centre vertically on y instead of sitting on it
  bool halo = false;    // a white outline, for text drawn over data
  std::string tooltip;  // a <title> child, shown on hover
};

void AddText(std::string& out, double x, double y, std::string_view text, const TextStyle& s) {
  fmt::format_to(Out(out), "<text x=\"{}\" y=\"{}\"", C(x), C(y));
  // 0.35 em is the usual half x-height offset that centres Latin text on y;
  // dominant-baseline would do the same but is not honoured everywhere.
  if (s.centre) out += " dy=\"0.35em\"";
  if (s.size != kFont) fmt::format_to(Out(out), " font-size=\"{}\"", Fixed(s.size, 1));
  if (s.anchor != "start") fmt::format_to(Out(out), " text-anchor=\"{}\"", s.anchor);
  if (s.bold) out += " font-weight=\"bold\"";
  if (s.halo) {
    out +=
        " stroke=\"#ffffff\" stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\"";
  }
  if (s.rotate != 0) {
    fmt::format_to(Out(out), " transform=\"rotate({} {} {})\"", Fixed(s.rotate, 1), C(x), C(y));
  }
  fmt::format_to(Out(out), " fill=\"{}\">", s.fill);
  if (!s.tooltip.empty()) fmt::format_to(Out(out), "<title>{}</title>", EscapeXml(s.tooltip));
  out += EscapeXml(text);
  out += "</text>\n";
}

void AddLine(std::string& out, double x1, double y1, double x2, double y2, std::string_view stroke,
             double width = 1, std::string_view dash = "") {
  fmt::format_to(Out(out), "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\"", C(x1),
                 C(y1), C(x2), C(y2), stroke);
  if (width != 1) fmt::format_to(Out(out), " stroke-width=\"{}\"", Fixed(width, 1));
  if (!dash.empty()) fmt::format_to(Out(out), " stroke-dasharray=\"{}\"", dash);
  out += "/>\n";
}

struct RectStyle {
  std::string_view fill = "none";
  std::string_view stroke = "";
  double stroke_width = 1;
  double opacity = 1;  // fill-opacity
  std::string_view dash = "";
  std::string_view css_class = "";
  std::string tooltip;
};

void AddRect(std::string& out, double x, double y, double w, double h, const RectStyle& s) {
  out += "<rect";
  if (!s.css_class.empty()) fmt::format_to(Out(out), " class=\"{}\"", s.css_class);
  fmt::format_to(Out(out), " x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"", C(x), C(y),
                 C(std::max(w, 0.0)), C(std::max(h, 0.0)), s.fill);
  if (s.opacity != 1) fmt::format_to(Out(out), " fill-opacity=\"{}\"", Fixed(s.opacity, 2));
  if (!s.stroke.empty()) {
    fmt::format_to(Out(out), " stroke=\"{}\"", s.stroke);
    if (s.stroke_width != 1)
      fmt::format_to(Out(out), " stroke-width=\"{}\"", Fixed(s.stroke_width, 1));
    if (!s.dash.empty()) fmt::format_to(Out(out), " stroke-dasharray=\"{}\"", s.dash);
  }
  if (s.tooltip.empty()) {
    out += "/>\n";
  } else {
    fmt::format_to(Out(out), "><title>{}</title></rect>\n", EscapeXml(s.tooltip));
  }
}

// The root element around a chart's body, now that its height is known.
std::string Wrap(double height, std::string_view label, const std::string& body) {
  std::string out = fmt::format(
      "<svg class=\"chart\" viewBox=\"0 0 {} {}\" width=\"100%\" role=\"img\" aria-label=\"{}\" "
      "font-family=\"{}\" font-size=\"{}\">\n",
      C(kWidth), C(std::ceil(height)), EscapeXml(label), kFontFamily, Fixed(kFont, 0));
  out += body;
  out += "</svg>\n";
  return out;
}

// The chart title at the top left; returns the y where the chart may start.
double AddTitle(std::string& out, std::string_view title) {
  if (title.empty()) return kPad;
  AddText(out, kPad, 22, title, {.size = kTitleFont, .bold = true});
  return 38;
}

// ------------------------------------------------------------------- axes

void CheckLimits(std::string_view axis, const std::optional<double>& lo,
                 const std::optional<double>& hi) {
  for (const auto& [name, v] : {std::pair{"min", lo}, std::pair{"max", hi}}) {
    if (v && !Finite(*v)) {
      throw InvalidArgument(fmt::format("{}_{}: expected a finite number, found {}", axis, name,
                                        QuoteFound(fmt::format("{}", *v))));
    }
  }
  if (lo && hi && !(*lo < *hi)) {
    throw InvalidArgument(
        fmt::format("{} limits: expected min < max, found min {} and max {}", axis, *lo, *hi));
  }
}

void CheckPlotHeight(double h) {
  if (!(h >= 100 && h <= 2000)) {
    throw InvalidArgument(fmt::format("plot_height: expected 100 to 2000, found {}", h));
  }
}

void CheckDecimals(int d) {
  if (d < 0 || d > 6) throw InvalidArgument(fmt::format("decimals: expected 0 to 6, found {}", d));
}

// A linear axis from lo (at px0) to hi (at px1). Ticks are computed in label
// units (value x scale), so a percent axis steps by 10 %, 20 %, ... .
struct Axis {
  double lo = 0, hi = 1;
  double px0 = 0, px1 = 1;
  Ticks ticks;
  double scale = 1;
  std::string suffix;

  double Px(double v) const { return px0 + (v - lo) / (hi - lo) * (px1 - px0); }
  // Tick values (data units) inside [lo, hi].
  std::vector<double> Visible() const {
    std::vector<double> out;
    const double eps = 1e-9 * (hi - lo);
    for (double t : ticks.values) {
      const double v = t / scale;
      if (v >= lo - eps && v <= hi + eps) out.push_back(v);
    }
    return out;
  }
  std::string Label(double v) const { return ticks.Label(v * scale) + suffix; }
  double MaxLabelWidth(double size) const {
    double w = 0;
    for (double v : Visible()) w = std::max(w, TextWidth(Label(v), size));
    return w;
  }
};

// How an axis without caller limits ends.
enum class Extent {
  kLoose,  // on the ticks around the data: value axes, which then end on a label
  kTight,  // at the data: time axes, where an empty stretch after the end misleads
};

// The caller's limits, or the data extent (widened to the outer ticks when loose).
Axis MakeAxis(double data_lo, double data_hi, const std::optional<double>& min,
              const std::optional<double>& max, double scale, std::string suffix, int max_ticks,
              Extent extent = Extent::kLoose) {
  double lo = min.value_or(data_lo);
  double hi = max.value_or(data_hi);
  // One limit given and the data entirely beyond it: the axis starts there.
  if (min && !max) hi = std::max(hi, lo);
  if (max && !min) lo = std::min(lo, hi);
  Axis a;
  a.scale = scale;
  a.suffix = std::move(suffix);
  a.ticks = NiceTicks(lo * scale, hi * scale, max_ticks);
  // A tight axis over a single value would have no length: it goes loose.
  const bool tight = extent == Extent::kTight && lo < hi;
  a.lo = min ? *min : tight ? lo : a.ticks.values.front() / scale;
  a.hi = max ? *max : tight ? hi : a.ticks.values.back() / scale;
  APPRENTICE_DEMAND(a.lo < a.hi);
  return a;
}

// ----------------------------------------------------------------- legend

enum class Swatch { kLine, kDashedLine, kBox };

struct LegendItem {
  std::string label;
  std::string colour;
  Swatch swatch = Swatch::kBox;
};

// Items left to right, wrapping at the chart width; returns the height used.
double AddLegend(std::string& out, const std::vector<LegendItem>& items, double x0, double y0) {
  if (items.empty()) return 0;
  constexpr double kRow = 22, kSwatchW = 26, kGap = 22;
  double x = x0, y = y0;
  for (const LegendItem& item : items) {
    const double w = kSwatchW + 6 + TextWidth(item.label, kFont);
    if (x > x0 && x + w > kWidth - kPad) {
      x = x0;
      y += kRow;
    }
    const double mid = y + kRow / 2;
    if (item.swatch == Swatch::kBox) {
      AddRect(out, x + 4, mid - 7, kSwatchW - 8, 14, {.fill = item.colour});
    } else {
      AddLine(out, x, mid, x + kSwatchW, mid, item.colour, 2.5,
              item.swatch == Swatch::kDashedLine ? "6 4" : "");
    }
    AddText(out, x + kSwatchW + 6, mid, item.label, {.centre = true});
    x += w + kGap;
  }
  return y + kRow - y0;
}

// Horizontal grid lines and labels of a y axis, and the axis line.
void AddYAxis(std::string& out, const Axis& y, double left, double right, std::string_view title,
              double title_x) {
  for (double v : y.Visible()) {
    const double py = y.Px(v);
    AddLine(out, left, py, right, py, kGrid);
    AddText(out, left - 6, py, y.Label(v),
            {.size = kTickFont, .anchor = "end", .fill = kMutedText, .centre = true});
  }
  AddLine(out, left, y.px0, left, y.px1, kAxis);
  if (!title.empty()) {
    AddText(out, title_x, (y.px0 + y.px1) / 2, title,
            {.anchor = "middle", .rotate = -90, .centre = true});
  }
}

// Vertical grid lines (between top and bottom) and labels of an x axis.
void AddXAxis(std::string& out, const Axis& x, double top, double bottom, bool grid) {
  for (double v : x.Visible()) {
    const double px = x.Px(v);
    if (grid) AddLine(out, px, top, px, bottom, kGrid);
    AddLine(out, px, bottom, px, bottom + 4, kAxis);
    AddText(out, px, bottom + 18, x.Label(v),
            {.size = kTickFont, .anchor = "middle", .fill = kMutedText});
  }
  AddLine(out, x.px0, bottom, x.px1, bottom, kAxis);
}

// Left edge of a plot whose y axis has these labels (and maybe a title).
double PlotLeft(const Axis& y, bool has_title) {
  return kPad + (has_title ? 24 : 0) + y.MaxLabelWidth(kTickFont) + 8;
}

// Right edge leaving room for the last x label, centred on the axis end.
double PlotRight(const Axis* x) {
  double margin = 24;
  if (x != nullptr) {
    const auto v = x->Visible();
    if (!v.empty()) margin = std::max(margin, TextWidth(x->Label(v.back()), kTickFont) / 2 + 4);
  }
  return kWidth - margin;
}

std::string ValueText(double v, bool percent, int decimals) {
  return percent ? Fixed(v * 100, decimals) + "%" : Fixed(v, decimals);
}

}  // namespace

// ---------------------------------------------------------------- public

std::string EscapeXml(std::string_view text) {
  static constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD
  std::string out;
  out.reserve(text.size());
  size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      switch (c) {
        case '&':
          out += "&amp;";
          break;
        case '<':
          out += "&lt;";
          break;
        case '>':
          out += "&gt;";
          break;
        case '"':
          out += "&quot;";
          break;
        case '\'':
          out += "&#39;";
          break;
        case '\t':
        case '\n':
        case '\r':
          out += static_cast<char>(c);
          break;
        default:
          if (c < 0x20 || c == 0x7F) {
            out += kReplacement;
          } else {
            out += static_cast<char>(c);
          }
      }
      ++i;
      continue;
    }
    // A multi-byte sequence, checked as RFC 3629 (no overlong forms, no
    // surrogates, nothing above U+10FFFF).
    size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    }
    bool valid = len > 0 && i + len <= text.size();
    for (size_t k = 1; valid && k < len; ++k) {
      const auto b = static_cast<unsigned char>(text[i + k]);
      valid = k == 1 ? (b >= lo && b <= hi) : (b >= 0x80 && b <= 0xBF);
    }
    // C1 controls (U+0080-U+009F, encoded C2 80-C2 9F) are not allowed in HTML either.
    if (valid && c == 0xC2 && static_cast<unsigned char>(text[i + 1]) < 0xA0) valid = false;
    if (valid) {
      out.append(text.substr(i, len));
      i += len;
    } else {
      out += kReplacement;
      ++i;
    }
  }
  return out;
}

std::string StandaloneSvg(std::string_view svg) {
  if (!svg.starts_with("<svg")) {
    throw InvalidArgument(
        fmt::format("StandaloneSvg: expected an <svg> element, found {}", QuoteFound(svg)));
  }
  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"";
  out += svg.substr(4);
  return out;
}

std::string CategoricalColour(size_t index) {
  return Hex(kCategorical[index % kNumCategoricalColours]);
}

std::string SequentialColour(double t, SequentialPalette palette) {
  if (std::isnan(t)) {
    throw InvalidArgument("SequentialColour: expected a position in [0, 1], found NaN");
  }
  const std::span<const uint32_t> stops = palette == SequentialPalette::kBlues
                                              ? std::span<const uint32_t>(kBlues)
                                              : std::span<const uint32_t>(kViridis);
  const double p = std::clamp(t, 0.0, 1.0) * static_cast<double>(stops.size() - 1);
  const auto i = std::min(static_cast<size_t>(p), stops.size() - 2);
  const double f = p - static_cast<double>(i);
  uint32_t rgb = 0;
  for (int shift = 16; shift >= 0; shift -= 8) {
    const double a = (stops[i] >> shift) & 0xFF, b = (stops[i + 1] >> shift) & 0xFF;
    rgb |= static_cast<uint32_t>(std::lround(a + (b - a) * f)) << shift;
  }
  return Hex(rgb);
}

std::string ContrastingTextColour(std::string_view background) {
  // WCAG 2.x contrast ratio (L1 + 0.05) / (L2 + 0.05) with black and with white.
  const double luminance = Luminance(ParseHex(background));
  const double with_black = (luminance + 0.05) / 0.05;
  const double with_white = 1.05 / (luminance + 0.05);
  return with_black >= with_white ? "#000000" : "#ffffff";
}

std::string Ticks::Label(double value) const { return Fixed(value, decimals); }

Ticks NiceTicks(double lo, double hi, int max_ticks) {
  if (!Finite(lo) || !Finite(hi)) {
    throw InvalidArgument(fmt::format("NiceTicks: expected finite bounds, found [{}, {}]", lo, hi));
  }
  if (lo > hi) {
    throw InvalidArgument(fmt::format("NiceTicks: expected lo <= hi, found [{}, {}]", lo, hi));
  }
  // Loose ticks of a range around 0 are at least -step, 0, step: 3.
  if (max_ticks < 3) {
    throw InvalidArgument(fmt::format("NiceTicks: expected max_ticks >= 3, found {}", max_ticks));
  }
  if (lo == hi) {
    const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= d;
    hi += d;
  }
  const double span = hi - lo;
  if (!Finite(span)) {
    throw InvalidArgument(fmt::format("NiceTicks: range [{}, {}] is too wide", lo, hi));
  }
  const auto pow10 = [](int n) {
    double p = 1;
    for (int k = 0; k < std::abs(n); ++k) p *= 10;
    return p;
  };
  // Steps m*10^e are tried from below the smallest candidate upwards; the
  // tick k*m*10^e is computed as an integer times 10^e or divided by 10^-e,
  // which gives the double nearest the decimal it stands for (0.6, not
  // 0.6000000000000001). Once the step exceeds |lo| and |hi| there are at
  // most 3 ticks, so the loop ends.
  for (int e = static_cast<int>(std::floor(std::log10(span / max_ticks))) - 1;; ++e) {
    for (const int m : {1, 2, 5}) {
      const double unit = pow10(e);
      const double step = e >= 0 ? m * unit : m / unit;
      if (!(step > 0)) continue;  // 10^-e overflowed: a denormal span
      APPRENTICE_DEMAND(Finite(step));
      // Tolerance for bounds that are already multiples of the step, as
      // 0.6 / 0.2 = 2.9999999999999996.
      constexpr double kEps = 1e-9;
      const double k_lo = std::floor(lo / step + kEps);
      const double k_hi = std::ceil(hi / step - kEps);
      if (k_hi - k_lo + 1 > max_ticks) continue;
      // k*m must be an exact integer for the ticks to be exact decimals.
      if (std::max(std::abs(k_lo), std::abs(k_hi)) * m > 1e15) {
        throw InvalidArgument(fmt::format(
            "NiceTicks: range [{}, {}] is too narrow for its magnitude to label", lo, hi));
      }
      Ticks t;
      t.step = step;
      t.decimals = std::max(0, -e);
      for (double k = k_lo; k <= k_hi; ++k) {
        t.values.push_back(e >= 0 ? k * m * unit : k * m / unit);
      }
      return t;
    }
  }
}

std::string NoData(std::string_view title) {
  std::string body;
  const double top = AddTitle(body, title);
  AddRect(body, kPad, top, kWidth - 2 * kPad, 90,
          {.fill = "#fafafa", .stroke = "#bbbbbb", .dash = "6 4"});
  AddText(body, kWidth / 2, top + 45, "no data",
          {.size = kTitleFont, .anchor = "middle", .fill = kMutedText, .centre = true});
  return Wrap(top + 90 + kPad, title.empty() ? "no data" : title, body);
}

// --------------------------------------------------------------- heat map

std::string HeatMap(const Eigen::MatrixXd& values, std::span<const std::string> row_labels,
                    std::span<const std::string> column_labels, const HeatMapOptions& o) {
  if (static_cast<Eigen::Index>(row_labels.size()) != values.rows() ||
      static_cast<Eigen::Index>(column_labels.size()) != values.cols()) {
    throw InvalidArgument(fmt::format(
        "HeatMap: expected {} row labels and {} column labels (the matrix is {} x {}), found {} "
        "and {}",
        values.rows(), values.cols(), values.rows(), values.cols(), row_labels.size(),
        column_labels.size()));
  }
  CheckDecimals(o.decimals);
  CheckLimits("colour scale", o.min, o.max);
  if (values.rows() == 0 || values.cols() == 0) return NoData(o.title);

  Eigen::MatrixXd v = values;
  if (o.normalise_rows) {
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      double sum = 0;
      for (Eigen::Index j = 0; j < v.cols(); ++j) {
        if (Finite(v(i, j))) sum += v(i, j);
      }
      for (Eigen::Index j = 0; j < v.cols(); ++j) {
        v(i, j) =
            sum != 0 && Finite(v(i, j)) ? v(i, j) / sum : std::numeric_limits<double>::quiet_NaN();
      }
    }
  }
  const bool percent = o.format == CellFormat::kPercent;
  double largest = 0;
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    if (Finite(v.data()[k])) largest = std::max(largest, v.data()[k]);
  }
  const double lo = o.min.value_or(0);
  const double hi = o.max.value_or(percent ? 1.0 : (largest > 0 ? largest : 1.0));
  if (!(lo < hi)) {
    throw InvalidArgument(
        fmt::format("HeatMap colour scale: expected min < max, found min {} and max {}", lo, hi));
  }
  const auto text_of = [&](double x) -> std::string {
    if (!Finite(x)) return "n/a";
    switch (o.format) {
      case CellFormat::kPercent:
        return Fixed(x * 100, o.decimals) + "%";
      case CellFormat::kCount:
        return Fixed(std::round(x), 0);
      case CellFormat::kNumber:
        return Fixed(x, o.decimals);
    }
    return "";
  };

  // Legend ticks, in the cells' units; counts are labelled at integers only.
  const double scale = percent ? 100 : 1;
  Axis legend;
  legend.lo = lo;
  legend.hi = hi;
  legend.scale = scale;
  legend.suffix = percent ? "%" : "";
  legend.ticks = NiceTicks(lo * scale, hi * scale, 6);
  std::vector<double> legend_ticks = legend.Visible();
  if (o.format == CellFormat::kCount) {
    std::erase_if(legend_ticks, [](double t) { return std::abs(t - std::round(t)) > 1e-9; });
    if (legend_ticks.size() < 2) legend_ticks = {lo, hi};
    if (legend.ticks.decimals > 0) legend.ticks.decimals = 0;
  }
  double legend_label_w = 0;
  for (double t : legend_ticks)
    legend_label_w = std::max(legend_label_w, TextWidth(legend.Label(t), kTickFont));

  const auto rows = static_cast<size_t>(v.rows()), cols = static_cast<size_t>(v.cols());
  constexpr double kLabelFont = 13;
  double row_label_w = 0, col_label_w = 0;
  for (const auto& l : row_labels) row_label_w = std::max(row_label_w, TextWidth(l, kLabelFont));
  for (const auto& l : column_labels) col_label_w = std::max(col_label_w, TextWidth(l, kLabelFont));
  const double y_title_w = o.y_title.empty() ? 0 : 24;
  const double legend_w = 24 + 16 + 6 + legend_label_w;
  const double avail = kWidth - 2 * kPad - y_title_w - (row_label_w + 10) - legend_w;
  const double cw = std::min(avail / static_cast<double>(cols), 120.0);
  const double ch = std::clamp(cw * 0.62, 26.0, 56.0);

  // One font size for every cell, the largest (<= 13) at which the widest
  // value fits; below 7 the values are left to the tooltips.
  double widest = 0;
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    widest = std::max(widest, TextWidth(text_of(v.data()[k]), 13));
  }
  const double cell_font = std::min({13.0, 13 * (cw - 6) / std::max(widest, 1.0), ch * 0.5});

  const bool slant = col_label_w > cw - 4;
  constexpr double kSlant = 40;  // degrees
  const double col_labels_h =
      slant ? col_label_w * std::sin(kSlant * std::numbers::pi / 180) + 20 : 22;

  const double content_w = y_title_w + row_label_w + 10 + static_cast<double>(cols) * cw + legend_w;
  double x0 = std::max(kPad, (kWidth - content_w) / 2);
  // A slanted first column label reaches left of its column.
  if (slant) {
    x0 = std::max(x0, kPad + col_label_w * std::cos(kSlant * std::numbers::pi / 180) -
                          (y_title_w + row_label_w + 10) - cw / 2);
  }
  std::string body;
  const double top = AddTitle(body, o.title);
  const double mx = x0 + y_title_w + row_label_w + 10;  // matrix left
  const double my = top + 4;                            // matrix top
  const double mh = static_cast<double>(rows) * ch;
  const double mw = static_cast<double>(cols) * cw;

  const std::string row_name = o.y_title.empty() ? "row" : o.y_title;
  const std::string col_name = o.x_title.empty() ? "column" : o.x_title;
  for (size_t i = 0; i < rows; ++i) {
    const double cy = my + (static_cast<double>(i) + 0.5) * ch;
    AddText(body, mx - 8, cy, row_labels[i], {.size = kLabelFont, .anchor = "end", .centre = true});
    for (size_t j = 0; j < cols; ++j) {
      const double x = v(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      const std::string text = text_of(x);
      const std::string fill =
          Finite(x) ? SequentialColour((x - lo) / (hi - lo), o.palette) : std::string(kMissingFill);
      const double cx = mx + static_cast<double>(j) * cw;
      const bool sized = o.sized_cells && Finite(x);
      AddRect(body, cx, my + static_cast<double>(i) * ch, cw, ch,
              {.fill = sized ? "#ffffff" : fill,
               .stroke = sized ? "#d0d0d0" : "#ffffff",
               .css_class = "cell",
               .tooltip = fmt::format("{} {} → {} {}: {}", row_name, row_labels[i], col_name,
                                      column_labels[j], text)});
      if (sized) {
        const double side = (std::min(cw, ch) - 4) * std::clamp((x - lo) / (hi - lo), 0.0, 1.0);
        // Darker than the cell colour scale starts (white at 0 in Blues), so
        // that a small square stays visible: its size carries the value.
        const double t = std::clamp((x - lo) / (hi - lo), 0.0, 1.0);
        AddRect(body, cx + (cw - side) / 2, cy - side / 2, side, side,
                {.fill = SequentialColour(0.4 + 0.6 * t, o.palette)});
      }
      if (cell_font >= 7) {
        // Over a sized square the text is dark with a white halo: the square
        // may be smaller than the text.
        AddText(body, cx + cw / 2, cy, text,
                {.size = cell_font,
                 .anchor = "middle",
                 .fill = sized       ? std::string(kText)
                         : Finite(x) ? ContrastingTextColour(fill)
                                     : std::string(kMutedText),
                 .centre = true,
                 .halo = sized});
      }
    }
  }
  if (o.highlight_diagonal) {
    // A dark frame with a white line inside it: one of the two shows on
    // light and on dark cells alike.
    for (size_t i = 0; i < std::min(rows, cols); ++i) {
      const double x = mx + static_cast<double>(i) * cw, y = my + static_cast<double>(i) * ch;
      AddRect(body, x + 1, y + 1, cw - 2, ch - 2, {.stroke = kText, .stroke_width = 2});
      AddRect(body, x + 2.5, y + 2.5, cw - 5, ch - 5, {.stroke = "#ffffff"});
    }
  }
  for (size_t j = 0; j < cols; ++j) {
    const double cx = mx + (static_cast<double>(j) + 0.5) * cw;
    if (slant) {
      AddText(body, cx + 4, my + mh + 12, column_labels[j],
              {.size = kLabelFont, .anchor = "end", .rotate = -kSlant});
    } else {
      AddText(body, cx, my + mh + 18, column_labels[j], {.size = kLabelFont, .anchor = "middle"});
    }
  }
  double bottom = my + mh + col_labels_h;
  if (!o.x_title.empty()) {
    AddText(body, mx + mw / 2, bottom + 12, o.x_title, {.anchor = "middle"});
    bottom += 24;
  }
  if (!o.y_title.empty()) {
    AddText(body, x0 + 12, my + mh / 2, o.y_title,
            {.anchor = "middle", .rotate = -90, .centre = true});
  }

  // Colour legend: a vertical bar of 48 flat steps (a gradient would need an
  // id, which several charts on one page could not share), high at the top.
  const double lx = mx + mw + 24;
  const double lh = std::clamp(mh, 120.0, 240.0);
  constexpr int kSteps = 48;
  for (int k = 0; k < kSteps; ++k) {
    const double t = 1 - (k + 0.5) / kSteps;
    AddRect(body, lx, my + lh * k / kSteps, 16, lh / kSteps + 0.3,
            {.fill = SequentialColour(t, o.palette)});
  }
  AddRect(body, lx, my, 16, lh, {.stroke = "#999999"});
  for (double t : legend_ticks) {
    const double py = my + lh * (1 - (t - lo) / (hi - lo));
    AddLine(body, lx + 16, py, lx + 20, py, kAxis);
    AddText(body, lx + 22, py, legend.Label(t),
            {.size = kTickFont, .fill = kMutedText, .centre = true});
  }
  bottom = std::max(bottom, my + lh + 8);
  const std::string label = o.title.empty() ? "heat map" : o.title;
  return Wrap(bottom + kPad, label, body);
}

// ------------------------------------------------------------- line chart

std::string LineChart(std::span<const Series> series, const LineChartOptions& o) {
  CheckLimits("x", o.x_min, o.x_max);
  CheckLimits("y", o.y_min, o.y_max);
  CheckPlotHeight(o.plot_height);
  if (o.threshold && !Finite(*o.threshold)) {
    throw InvalidArgument(fmt::format("threshold: expected a finite number, found {}",
                                      QuoteFound(fmt::format("{}", *o.threshold))));
  }
  for (const Series& s : series) {
    if (s.x.size() != s.y.size()) {
      throw InvalidArgument(
          fmt::format("series {}: expected as many y values as x values ({}), found {}",
                      QuoteFound(s.name), s.x.size(), s.y.size()));
    }
  }
  for (const Marker& m : o.markers) {
    if (!Finite(m.x)) {
      throw InvalidArgument(fmt::format("marker {}: expected a finite x, found {}",
                                        QuoteFound(m.label), QuoteFound(fmt::format("{}", m.x))));
    }
  }
  for (const Span& s : o.spans) {
    if (!Finite(s.start) || !Finite(s.end) || !(s.start < s.end)) {
      throw InvalidArgument(fmt::format("span {}: expected finite start < end, found [{}, {}]",
                                        QuoteFound(s.label), s.start, s.end));
    }
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double xlo = kInf, xhi = -kInf, ylo = kInf, yhi = -kInf;
  for (const Series& s : series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!Finite(s.x[i]) || !Finite(s.y[i])) continue;
      xlo = std::min(xlo, s.x[i]);
      xhi = std::max(xhi, s.x[i]);
      ylo = std::min(ylo, s.y[i]);
      yhi = std::max(yhi, s.y[i]);
    }
  }
  if (xlo > xhi) return NoData(o.title);
  for (const Marker& m : o.markers) {
    xlo = std::min(xlo, m.x);
    xhi = std::max(xhi, m.x);
  }
  for (const Span& s : o.spans) {
    xlo = std::min(xlo, s.start);
    xhi = std::max(xhi, s.end);
  }
  if (o.threshold) {
    ylo = std::min(ylo, *o.threshold);
    yhi = std::max(yhi, *o.threshold);
  }
  Axis y = MakeAxis(ylo, yhi, o.y_min, o.y_max, o.y_percent ? 100 : 1, o.y_percent ? "%" : "", 8);
  const double left = PlotLeft(y, !o.y_title.empty());
  Axis x = MakeAxis(xlo, xhi, o.x_min, o.x_max, 1, "", 11, Extent::kTight);
  x.px0 = left;
  x.px1 = PlotRight(&x);

  const auto colour_of = [&](size_t i) { return CategoricalColour(series[i].colour.value_or(i)); };
  // Markers and spans take the colour of the series they are named after.
  const auto named_colour = [&](std::string_view name, std::string_view fallback) {
    for (size_t i = 0; i < series.size(); ++i) {
      if (series[i].name == name) return colour_of(i);
    }
    return std::string(fallback);
  };

  std::string body;
  double top = AddTitle(body, o.title);
  // Marker labels above the plot, in up to 4 rows: each goes to the first row
  // where it does not overlap the previous label (greedy, left to right).
  struct Placed {
    double x;
    size_t row;
    size_t index;
  };
  std::vector<size_t> order(o.markers.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return o.markers[a].x < o.markers[b].x; });
  std::vector<double> row_right;
  std::vector<Placed> placed;
  for (size_t i : order) {
    const Marker& m = o.markers[i];
    if (m.x < x.lo || m.x > x.hi) continue;
    const double w = TextWidth(m.label, kTickFont);
    const double cx = std::clamp(x.Px(m.x), w / 2 + 2, kWidth - w / 2 - 2);
    size_t row = row_right.size();
    for (size_t r = 0; r < row_right.size(); ++r) {
      if (cx - w / 2 >= row_right[r] + 6) {
        row = r;
        break;
      }
    }
    if (row == row_right.size()) {
      if (row_right.size() < 4) {
        row_right.push_back(-kInf);
      } else {
        row = static_cast<size_t>(std::min_element(row_right.begin(), row_right.end()) -
                                  row_right.begin());
      }
    }
    row_right[row] = cx + w / 2;
    placed.push_back({cx, row, i});
  }
  const double label_top = top;
  if (!row_right.empty()) top += static_cast<double>(row_right.size()) * 16 + 4;
  const double bottom = top + o.plot_height;
  y.px0 = bottom;
  y.px1 = top;

  // Spans behind everything.
  for (const Span& s : o.spans) {
    const double a = x.Px(std::max(s.start, x.lo)), b = x.Px(std::min(s.end, x.hi));
    if (b <= a) continue;
    const std::string colour = named_colour(s.label, "#999999");
    AddRect(body, a, top, b - a, bottom - top,
            {.fill = colour,
             .opacity = 0.13,
             .tooltip = fmt::format("{}: [{}, {}]", s.label, s.start, s.end)});
    if (TextWidth(s.label, kTickFont) + 6 <= b - a) {
      AddText(body, (a + b) / 2, top + 15, s.label,
              {.size = kTickFont, .anchor = "middle", .halo = true});
    }
  }
  AddYAxis(body, y, left, x.px1, o.y_title, kPad + 10);
  AddXAxis(body, x, top, bottom, true);
  if (o.threshold && *o.threshold >= y.lo && *o.threshold <= y.hi) {
    const double py = y.Px(*o.threshold);
    AddLine(body, left, py, x.px1, py, "#555555", 1.5, "6 4");
    if (!o.threshold_label.empty()) {
      AddText(body, x.px1 - 4, py - 5, o.threshold_label,
              {.size = kTickFont, .anchor = "end", .fill = "#555555", .halo = true});
    }
  }

  // The data, clipped to the plot by a nested <svg> (clipPath would need an id).
  const double cl = left - 3, ct = top - 3, cw = x.px1 - left + 6, ch = bottom - top + 6;
  fmt::format_to(
      Out(body),
      "<svg x=\"{0}\" y=\"{1}\" width=\"{2}\" height=\"{3}\" viewBox=\"{0} {1} {2} {3}\" "
      "preserveAspectRatio=\"none\" overflow=\"hidden\">\n",
      C(cl), C(ct), C(cw), C(ch));
  for (size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    const std::string colour = colour_of(k);
    std::string d;
    std::vector<size_t> dots;  // points drawn as dots: all, or the lone ones between gaps
    size_t run = 0;
    double prev_y = 0;
    for (size_t i = 0; i <= s.x.size(); ++i) {
      const bool ok = i < s.x.size() && Finite(s.x[i]) && Finite(s.y[i]);
      if (!ok) {
        if (run == 1 && !o.show_points) dots.push_back(i - 1);
        run = 0;
        continue;
      }
      const double px = x.Px(s.x[i]), py = y.Px(s.y[i]);
      if (run == 0) {
        fmt::format_to(Out(d), "{}M{} {}", d.empty() ? "" : " ", C(px), C(py));
      } else if (o.step) {
        fmt::format_to(Out(d), " L{} {} L{} {}", C(px), C(prev_y), C(px), C(py));
      } else {
        fmt::format_to(Out(d), " L{} {}", C(px), C(py));
      }
      if (o.show_points) dots.push_back(i);
      prev_y = py;
      ++run;
    }
    if (!d.empty()) {
      fmt::format_to(Out(body),
                     "<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\" "
                     "stroke-linejoin=\"round\"{}><title>{}</title></path>\n",
                     d, colour, s.dashed ? " stroke-dasharray=\"7 4\"" : "", EscapeXml(s.name));
    }
    for (size_t i : dots) {
      fmt::format_to(Out(body), "<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"{}\"/>\n",
                     C(x.Px(s.x[i])), C(y.Px(s.y[i])), colour);
    }
  }
  body += "</svg>\n";

  for (const Placed& p : placed) {
    const Marker& m = o.markers[p.index];
    const std::string colour = named_colour(m.label, kNeutral);
    const double px = x.Px(m.x);
    AddLine(body, px, top, px, bottom, colour, 1.5, "3 3");
    AddText(body, p.x, label_top + 12 + static_cast<double>(p.row) * 16, m.label,
            {.size = kTickFont,
             .anchor = "middle",
             .fill = TextShade(colour),
             .tooltip = fmt::format("{} at {}", m.label, m.x)});
  }

  double below = bottom + 24;
  if (!o.x_title.empty()) {
    AddText(body, (left + x.px1) / 2, bottom + 40, o.x_title, {.anchor = "middle"});
    below = bottom + 48;
  }
  std::vector<LegendItem> items;
  for (size_t k = 0; k < series.size(); ++k) {
    items.push_back(
        {series[k].name, colour_of(k), series[k].dashed ? Swatch::kDashedLine : Swatch::kLine});
  }
  below += AddLegend(body, items, left, below);
  return Wrap(below + kPad, o.title.empty() ? "line chart" : o.title, body);
}

// -------------------------------------------------------------- bar chart

std::string BarChart(std::span<const std::string> categories, std::span<const BarSeries> series,
                     const BarChartOptions& o) {
  CheckLimits("y", o.y_min, o.y_max);
  CheckPlotHeight(o.plot_height);
  CheckDecimals(o.decimals);
  for (const BarSeries& s : series) {
    if (s.values.size() != categories.size()) {
      throw InvalidArgument(
          fmt::format("bar series {}: expected one value per category ({}), found {}",
                      QuoteFound(s.name), categories.size(), s.values.size()));
    }
  }
  if (categories.empty() || series.empty()) return NoData(o.title);
  double lo = 0, hi = 0;
  for (const BarSeries& s : series) {
    for (double v : s.values) {
      if (!Finite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (lo == hi) hi = 1;  // all zero or all missing: an axis from 0 to 1 (100 %)
  Axis y = MakeAxis(lo, hi, o.y_min, o.y_max, o.percent ? 100 : 1, o.percent ? "%" : "", 8);
  double left = PlotLeft(y, !o.y_title.empty());
  const double right = kWidth - 16;
  const auto nc = static_cast<double>(categories.size());
  const auto ns = static_cast<double>(series.size());
  // Category labels are slanted when the longest is wider than a group; the
  // first one then reaches left of its group, and the plot moves right for it.
  constexpr double kLabelFont = 13, kSlant = 35;
  const double slant_rad = kSlant * std::numbers::pi / 180;
  double label_w = 0;
  for (const auto& c : categories) label_w = std::max(label_w, TextWidth(c, kLabelFont));
  const bool slant = label_w > (right - left) / nc - 4;
  if (slant) left = std::max(left, kPad + label_w * std::cos(slant_rad) - (right - left) / nc / 2);
  const double group_w = (right - left) / nc;
  const double bar_w = group_w * 0.8 / ns;

  std::string body;
  const double top = AddTitle(body, o.title) + 8;  // room for a value above the top bar
  const double bottom = top + o.plot_height;
  y.px0 = bottom;
  y.px1 = top;
  AddYAxis(body, y, left, right, o.y_title, kPad + 10);
  AddLine(body, left, bottom, right, bottom, kAxis);
  const double base = y.Px(std::clamp(0.0, y.lo, y.hi));
  if (y.lo < 0) AddLine(body, left, base, right, base, kAxis);

  for (size_t c = 0; c < categories.size(); ++c) {
    const double gx = left + static_cast<double>(c) * group_w + group_w * 0.1;
    for (size_t k = 0; k < series.size(); ++k) {
      const double v = series[k].values[c];
      const double bx = gx + static_cast<double>(k) * bar_w;
      const double cx = bx + bar_w / 2;
      if (!Finite(v)) {
        AddText(body, cx, base - 4, o.missing_text,
                {.size = 10,
                 .anchor = "middle",
                 .fill = kMutedText,
                 .tooltip = fmt::format("{}, {}: missing", series[k].name, categories[c])});
        continue;
      }
      const std::string text = ValueText(v, o.percent, o.decimals);
      const double py = y.Px(std::clamp(v, y.lo, y.hi));
      AddRect(body, bx + 1, std::min(py, base), bar_w - 2, std::abs(py - base),
              {.fill = CategoricalColour(series[k].colour.value_or(k)),
               .css_class = "bar",
               .tooltip = fmt::format("{}, {}: {}", series[k].name, categories[c], text)});
      // The value above the bar (below a negative one) when it fits its width.
      const double size = 11;
      if (TextWidth(text, size) <= bar_w + 2) {
        AddText(body, cx, v >= 0 ? py - 4 : py + size + 2, text,
                {.size = size, .anchor = "middle", .fill = kText});
      }
    }
  }
  for (size_t c = 0; c < categories.size(); ++c) {
    const double cx = left + (static_cast<double>(c) + 0.5) * group_w;
    if (slant) {
      AddText(body, cx + 4, bottom + 14, categories[c],
              {.size = kLabelFont, .anchor = "end", .rotate = -kSlant});
    } else {
      AddText(body, cx, bottom + 18, categories[c], {.size = kLabelFont, .anchor = "middle"});
    }
  }
  double below = bottom + (slant ? label_w * std::sin(slant_rad) + 22 : 26);
  if (!o.x_title.empty()) {
    AddText(body, (left + right) / 2, below + 14, o.x_title, {.anchor = "middle"});
    below += 24;
  }
  std::vector<LegendItem> items;
  for (size_t k = 0; k < series.size(); ++k) {
    items.push_back({series[k].name, CategoricalColour(series[k].colour.value_or(k))});
  }
  below += AddLegend(body, items, left, below);
  return Wrap(below + kPad, o.title.empty() ? "bar chart" : o.title, body);
}

// ------------------------------------------------------- segment timeline

std::string SegmentTimeline(std::span<const TimelineRow> rows, const SegmentTimelineOptions& o) {
  CheckLimits("x", o.x_min, o.x_max);
  std::map<std::string, size_t, std::less<>> colour_index;
  std::vector<std::string> labels;
  for (const std::string& l : o.labels) {
    if (l.empty())
      throw InvalidArgument("SegmentTimeline labels: expected non-empty names, found \"\"");
    if (!colour_index.emplace(l, labels.size()).second) {
      throw InvalidArgument(fmt::format(
          "SegmentTimeline labels: expected each label once, found {} twice", QuoteFound(l)));
    }
    labels.push_back(l);
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double xlo = kInf, xhi = -kInf;
  for (const TimelineRow& row : rows) {
    for (const TimelineSegment& s : row.segments) {
      if (!Finite(s.start) || !Finite(s.end) || !(s.start < s.end)) {
        throw InvalidArgument(
            fmt::format("timeline row {}, segment {}: expected finite start < end, found [{}, {})",
                        QuoteFound(row.name), QuoteFound(s.label), s.start, s.end));
      }
      if (s.label.empty()) {
        throw InvalidArgument(fmt::format(
            "timeline row {}: expected a label on every segment, found an empty one at [{}, {})",
            QuoteFound(row.name), s.start, s.end));
      }
      if (colour_index.emplace(s.label, labels.size()).second) labels.push_back(s.label);
      xlo = std::min(xlo, s.start);
      xhi = std::max(xhi, s.end);
    }
  }
  if (rows.empty() || (xlo > xhi && !(o.x_min && o.x_max))) return NoData(o.title);
  if (xlo > xhi) {
    xlo = *o.x_min;
    xhi = *o.x_max;
  }
  Axis x = MakeAxis(xlo, xhi, o.x_min, o.x_max, 1, "", 11, Extent::kTight);
  constexpr double kNameFont = 13, kRowH = 30, kRowGap = 10;
  double name_w = 0;
  for (const TimelineRow& row : rows)
    name_w = std::max(name_w, TextWidth(row.name, kNameFont, true));
  const double left = kPad + name_w + 12;
  x.px0 = left;
  x.px1 = kWidth - 24;
  x.px1 = PlotRight(&x);

  std::string body;
  const double top = AddTitle(body, o.title) + 4;
  const auto row_y = [&](size_t r) { return top + static_cast<double>(r) * (kRowH + kRowGap); };
  const double bottom = row_y(rows.size()) - kRowGap + 6;
  for (size_t r = 0; r < rows.size(); ++r) {
    AddRect(body, left, row_y(r), x.px1 - left, kRowH, {.fill = "#f3f3f3"});
    AddText(body, left - 10, row_y(r) + kRowH / 2, rows[r].name,
            {.size = kNameFont, .anchor = "end", .bold = true, .centre = true});
  }
  AddXAxis(body, x, top, bottom, true);
  for (size_t r = 0; r < rows.size(); ++r) {
    for (const TimelineSegment& s : rows[r].segments) {
      const double a = x.Px(std::max(s.start, x.lo)), b = x.Px(std::min(s.end, x.hi));
      if (b <= a) continue;
      const std::string fill = CategoricalColour(colour_index.find(s.label)->second);
      AddRect(body, a, row_y(r), b - a, kRowH,
              {.fill = fill,
               .stroke = "#ffffff",
               .css_class = "segment",
               .tooltip = fmt::format("{}: {} [{}, {})", rows[r].name, s.label, s.start, s.end)});
      if (TextWidth(s.label, kTickFont) + 6 <= b - a) {
        AddText(body, (a + b) / 2, row_y(r) + kRowH / 2, s.label,
                {.size = kTickFont,
                 .anchor = "middle",
                 .fill = ContrastingTextColour(fill),
                 .centre = true});
      }
    }
  }
  double below = bottom + 26;
  if (!o.x_title.empty()) {
    AddText(body, (left + x.px1) / 2, bottom + 40, o.x_title, {.anchor = "middle"});
    below = bottom + 48;
  }
  std::vector<LegendItem> items;
  for (size_t i = 0; i < labels.size(); ++i) items.push_back({labels[i], CategoricalColour(i)});
  below += AddLegend(body, items, left, below);
  return Wrap(below + kPad, o.title.empty() ? "segment timeline" : o.title, body);
}

}  // namespace apprentice::report
