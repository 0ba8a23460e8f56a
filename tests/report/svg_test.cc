// SPDX-License-Identifier: Apache-2.0
// Tests of the SVG chart builders: escaping, palettes and contrast, 1-2-5
// ticks (hand-computed cases and properties against brute force), the heat
// map's cells and colours, missing values, empty data, invalid input, and
// well-formed, deterministic output for every chart.

#include "apprentice/report/svg.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

size_t Count(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t p = haystack.find(needle); p != std::string::npos; p = haystack.find(needle, p + 1)) {
    ++n;
  }
  return n;
}

// "" when `xml` is well-formed as far as our output goes: balanced tags,
// attribute values quoted, no raw '<', '>' or stray '&' in text. Otherwise
// what is wrong and where.
std::string WellFormedError(const std::string& xml) {
  std::vector<std::string> open;
  size_t i = 0;
  while (i < xml.size()) {
    if (xml[i] == '<') {
      if (xml.compare(i, 2, "<?") == 0) {
        i = xml.find("?>", i) + 2;
        continue;
      }
      const size_t end = xml.find('>', i);
      if (end == std::string::npos) return "unterminated tag at " + std::to_string(i);
      std::string tag = xml.substr(i, end - i + 1);
      for (size_t q = 0, quotes = 0; q < tag.size(); ++q) {
        if (tag[q] == '"') ++quotes;
        if (q + 1 == tag.size() && quotes % 2 != 0) return "unbalanced quotes in " + tag;
      }
      const bool closing = tag[1] == '/';
      const size_t name_start = closing ? 2 : 1;
      const size_t name_end = tag.find_first_of(" \n/>", name_start);
      const std::string name = tag.substr(name_start, name_end - name_start);
      if (closing) {
        if (open.empty() || open.back() != name) return "unexpected </" + name + ">";
        open.pop_back();
      } else if (tag[tag.size() - 2] != '/') {
        open.push_back(name);
      }
      i = end + 1;
      continue;
    }
    if (xml[i] == '>') return "raw '>' in text at " + std::to_string(i);
    if (xml[i] == '&') {
      static const std::regex kEntity("^&(amp|lt|gt|quot|#39);");
      if (!std::regex_search(xml.substr(i, 8), kEntity)) {
        return "stray '&' at " + std::to_string(i);
      }
    }
    ++i;
  }
  if (!open.empty()) return "unclosed <" + open.back() + ">";
  return "";
}

// A NaN or infinity written as a number.
bool HasNonFiniteNumber(const std::string& s) {
  static const std::regex kBad("(^|[^A-Za-z])(nan|inf)([^A-Za-z]|$)", std::regex::icase);
  return std::regex_search(s, kBad);
}

// The checks every chart must pass.
void ExpectValidChart(const std::string& svg) {
  EXPECT_TRUE(svg.starts_with("<svg class=\"chart\" viewBox=\"0 0 1000.0 ")) << svg.substr(0, 80);
  EXPECT_TRUE(svg.ends_with("</svg>\n"));
  EXPECT_EQ(WellFormedError(svg), "");
  EXPECT_FALSE(HasNonFiniteNumber(svg));
  EXPECT_EQ(svg.find("http"), std::string::npos);
  EXPECT_EQ(svg.find(" id="), std::string::npos);  // no ids: many charts share a page
}

std::vector<std::string> TextsOf(const std::string& svg) {
  static const std::regex kText("<text[^>]*>(?:<title>[^<]*</title>)?([^<]*)</text>");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kText); it != std::sregex_iterator();
       ++it) {
    out.push_back((*it)[1]);
  }
  return out;
}

bool HasText(const std::string& svg, const std::string& text) {
  const auto texts = TextsOf(svg);
  return std::find(texts.begin(), texts.end(), text) != texts.end();
}

// ---------------------------------------------------------------- escaping

TEST(EscapeXml, EscapesTheFiveSpecialCharacters) {
  EXPECT_EQ(EscapeXml(R"(a&b<c>d"e'f)"), "a&amp;b&lt;c&gt;d&quot;e&#39;f");
  EXPECT_EQ(EscapeXml("&amp;"), "&amp;amp;");  // already-escaped text is text
  EXPECT_EQ(EscapeXml(""), "");
}

TEST(EscapeXml, KeepsValidUtf8AndWhitespace) {
  const std::string text = "é € 😀 §3.2.4 − ≥\t\n\r";
  EXPECT_EQ(EscapeXml(text), text);
}

TEST(EscapeXml, ReplacesControlsAndInvalidUtf8) {
  const std::string r = "\xEF\xBF\xBD";  // U+FFFD
  EXPECT_EQ(EscapeXml(std::string("a\x01z", 3)), "a" + r + "z");
  EXPECT_EQ(EscapeXml(std::string("\0", 1)), r);
  EXPECT_EQ(EscapeXml("\x7F"), r);
  EXPECT_EQ(EscapeXml("\xFF"), r);
  EXPECT_EQ(EscapeXml("\xC0\xAF"), r + r);                  // overlong '/'
  EXPECT_EQ(EscapeXml("\xED\xA0\x80"), r + r + r);          // surrogate U+D800
  EXPECT_EQ(EscapeXml("\xE2\x82"), r + r);                  // truncated 'EUR'
  EXPECT_EQ(EscapeXml("\xC2\x85"), r + r);                  // C1 control NEL
  EXPECT_EQ(EscapeXml("\xF4\x90\x80\x80"), r + r + r + r);  // above U+10FFFF
}

TEST(StandaloneSvg, AddsTheNamespace) {
  const std::string s = StandaloneSvg(NoData());
  EXPECT_TRUE(
      s.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                    "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"chart\""));
  EXPECT_EQ(WellFormedError(s), "");
  APPRENTICE_EXPECT_THROW_WITH(StandaloneSvg("<div></div>"), InvalidArgument,
                               "expected an <svg> element");
}

// ----------------------------------------------------------------- colours

// CIE L*a*b* (D65) of an sRGB colour "#rrggbb", optionally seen with
// deuteranopia: Machado, Oliveira & Fernandes (2009), "A physiologically-based
// model for simulation of color vision deficiency", severity 1.0, applied to
// linear RGB.
struct Lab {
  double l, a, b;
};

Lab LabOf(const std::string& hex, bool deuteranopia = false) {
  const auto rgb = static_cast<uint32_t>(std::stoul(hex.substr(1), nullptr, 16));
  double c[3];
  for (int k = 0; k < 3; ++k) {
    const double v = ((rgb >> (16 - 8 * k)) & 0xFF) / 255.0;
    c[k] = v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
  }
  if (deuteranopia) {
    constexpr double kM[3][3] = {{0.367322, 0.860646, -0.227968},
                                 {0.280085, 0.672501, 0.047413},
                                 {-0.011820, 0.042940, 0.968881}};
    double d[3];
    for (int i = 0; i < 3; ++i) {
      d[i] = std::clamp(kM[i][0] * c[0] + kM[i][1] * c[1] + kM[i][2] * c[2], 0.0, 1.0);
    }
    std::copy(d, d + 3, c);
  }
  const double x = (0.4124564 * c[0] + 0.3575761 * c[1] + 0.1804375 * c[2]) / 0.95047;
  const double y = 0.2126729 * c[0] + 0.7151522 * c[1] + 0.0721750 * c[2];
  const double z = (0.0193339 * c[0] + 0.1191920 * c[1] + 0.9503041 * c[2]) / 1.08883;
  const auto f = [](double t) {
    return t > 216.0 / 24389 ? std::cbrt(t) : (24389.0 / 27 * t + 16) / 116;
  };
  return {116 * f(y) - 16, 500 * (f(x) - f(y)), 200 * (f(y) - f(z))};
}

// CIEDE2000 colour difference, as Sharma, Wu & Dalal (2005), "The CIEDE2000
// color-difference formula: implementation notes", equations 1-22.
double Ciede2000(const Lab& p, const Lab& q) {
  const double kPi = std::acos(-1.0);
  const auto rad = [&](double deg) { return deg * kPi / 180; };
  const auto pow7 = [](double v) { return std::pow(v, 7); };
  const double c_bar = (std::hypot(p.a, p.b) + std::hypot(q.a, q.b)) / 2;
  const double g = 0.5 * (1 - std::sqrt(pow7(c_bar) / (pow7(c_bar) + pow7(25))));
  const double a1 = (1 + g) * p.a, a2 = (1 + g) * q.a;
  const double c1 = std::hypot(a1, p.b), c2 = std::hypot(a2, q.b);
  const auto hue = [&](double b, double a) {
    if (a == 0 && b == 0) return 0.0;
    const double h = std::atan2(b, a) * 180 / kPi;
    return h < 0 ? h + 360 : h;
  };
  const double h1 = hue(p.b, a1), h2 = hue(q.b, a2);
  double dh = 0;
  if (c1 * c2 != 0) {
    dh = h2 - h1;
    if (dh > 180) dh -= 360;
    if (dh < -180) dh += 360;
  }
  const double dl = q.l - p.l, dc = c2 - c1;
  const double dhh = 2 * std::sqrt(c1 * c2) * std::sin(rad(dh / 2));
  const double l_bar = (p.l + q.l) / 2, cp_bar = (c1 + c2) / 2;
  double h_bar = h1 + h2;
  if (c1 * c2 != 0) {
    h_bar = std::abs(h1 - h2) <= 180 ? (h1 + h2) / 2
            : h1 + h2 < 360          ? (h1 + h2 + 360) / 2
                                     : (h1 + h2 - 360) / 2;
  }
  const double t = 1 - 0.17 * std::cos(rad(h_bar - 30)) + 0.24 * std::cos(rad(2 * h_bar)) +
                   0.32 * std::cos(rad(3 * h_bar + 6)) - 0.20 * std::cos(rad(4 * h_bar - 63));
  const double d_theta = 30 * std::exp(-std::pow((h_bar - 275) / 25, 2));
  const double rc = 2 * std::sqrt(pow7(cp_bar) / (pow7(cp_bar) + pow7(25)));
  const double sl = 1 + 0.015 * std::pow(l_bar - 50, 2) / std::sqrt(20 + std::pow(l_bar - 50, 2));
  const double sc = 1 + 0.045 * cp_bar, sh = 1 + 0.015 * cp_bar * t;
  const double rt = -std::sin(rad(2 * d_theta)) * rc;
  return std::sqrt(std::pow(dl / sl, 2) + std::pow(dc / sc, 2) + std::pow(dhh / sh, 2) +
                   rt * (dc / sc) * (dhh / sh));
}

TEST(Colours, Ciede2000MatchesSharmasTestData) {
  // Pairs 1, 3, 7, 17 and 25 of Sharma et al. (2005), Table 1.
  EXPECT_NEAR(Ciede2000({50, 2.6772, -79.7751}, {50, 0, -82.7485}), 2.0425, 1e-4);
  EXPECT_NEAR(Ciede2000({50, 2.49, -0.001}, {50, -2.49, 0.0009}), 7.1792, 1e-4);
  EXPECT_NEAR(Ciede2000({50, 0, 0}, {50, -1, 2}), 2.3669, 1e-4);
  EXPECT_NEAR(Ciede2000({50, 2.5, 0}, {73, 25, -18}), 27.1492, 1e-4);
  EXPECT_NEAR(Ciede2000({60.2574, -34.0099, 36.2677}, {60.4626, -34.1751, 39.4387}), 1.2644, 1e-4);
  const Lab white = LabOf("#ffffff");
  EXPECT_NEAR(white.l, 100, 1e-4);
  EXPECT_NEAR(white.a, 0, 1e-3);
  // Deuteranopia folds red and green together: #ff0000 and #00ff00 come much closer.
  EXPECT_LT(Ciede2000(LabOf("#d55e00", true), LabOf("#009e73", true)),
            Ciede2000(LabOf("#d55e00"), LabOf("#009e73")));
}

TEST(Colours, CategoricalIsOkabeItoThenTol) {
  EXPECT_EQ(CategoricalColour(0), "#0072b2");
  EXPECT_EQ(CategoricalColour(1), "#e69f00");
  EXPECT_EQ(CategoricalColour(7), "#000000");
  EXPECT_EQ(CategoricalColour(8), "#aa3377");
  EXPECT_EQ(CategoricalColour(15), "#225555");
  EXPECT_EQ(CategoricalColour(kNumCategoricalColours), CategoricalColour(0));
}

// Any two of the 16 colours stay apart, for readers with normal colour vision
// and with deuteranopia (the commonest deficiency), so that 15 JIGSAWS
// gestures get 15 colours a reader can tell apart. CIEDE2000 >= 10 is far
// beyond a just-noticeable difference (about 1) for solid areas.
TEST(Colours, AnyTwoCategoricalColoursAreDistinct) {
  constexpr double kMinDistance = 10;
  for (const bool deuteranopia : {false, true}) {
    for (size_t i = 0; i < kNumCategoricalColours; ++i) {
      for (size_t j = i + 1; j < kNumCategoricalColours; ++j) {
        const double d = Ciede2000(LabOf(CategoricalColour(i), deuteranopia),
                                   LabOf(CategoricalColour(j), deuteranopia));
        EXPECT_GE(d, kMinDistance) << CategoricalColour(i) << " vs " << CategoricalColour(j)
                                   << (deuteranopia ? " (deuteranopia)" : "");
      }
    }
  }
}

TEST(Colours, SequentialInterpolatesTheStops) {
  EXPECT_EQ(SequentialColour(0), "#f7fbff");
  EXPECT_EQ(SequentialColour(1), "#08306b");
  EXPECT_EQ(SequentialColour(0.5), "#6baed6");  // stop 4 of 0-8
  // 1/16 is half way between stops 0 and 1: (247+222)/2 = 234.5 -> 235 = eb,
  // (251+235)/2 = 243 = f3, (255+247)/2 = 251 = fb.
  EXPECT_EQ(SequentialColour(1.0 / 16), "#ebf3fb");
  EXPECT_EQ(SequentialColour(-3), "#f7fbff");
  EXPECT_EQ(SequentialColour(7), "#08306b");
  EXPECT_EQ(SequentialColour(0, SequentialPalette::kViridis), "#440154");
  EXPECT_EQ(SequentialColour(1, SequentialPalette::kViridis), "#fde725");
  EXPECT_EQ(SequentialColour(1.0 / 9, SequentialPalette::kViridis), "#482878");
  APPRENTICE_EXPECT_THROW_WITH(SequentialColour(kNaN), InvalidArgument, "found NaN");
}

// WCAG 2 contrast ratio, written independently of the library.
double Contrast(uint32_t a, uint32_t b) {
  const auto lum = [](uint32_t rgb) {
    double l = 0;
    const double w[3] = {0.2126, 0.7152, 0.0722};
    for (int k = 0; k < 3; ++k) {
      const double c = ((rgb >> (16 - 8 * k)) & 0xFF) / 255.0;
      l += w[k] * (c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return l;
  };
  const double la = lum(a), lb = lum(b);
  return (std::max(la, lb) + 0.05) / (std::min(la, lb) + 0.05);
}

TEST(Colours, ContrastingTextColour) {
  EXPECT_EQ(ContrastingTextColour("#ffffff"), "#000000");
  EXPECT_EQ(ContrastingTextColour("#000000"), "#ffffff");
  // #6baed6: L = 0.383, contrast 8.65 with black, 2.43 with white.
  EXPECT_EQ(ContrastingTextColour("#6baed6"), "#000000");
  // #2171b5: L = 0.155, contrast 4.09 with black, 5.13 with white.
  EXPECT_EQ(ContrastingTextColour("#2171B5"), "#ffffff");
  APPRENTICE_EXPECT_THROW_WITH(ContrastingTextColour("#12345"), InvalidArgument, "#rrggbb");
  APPRENTICE_EXPECT_THROW_WITH(ContrastingTextColour("red"), InvalidArgument, "\"red\"");
  APPRENTICE_EXPECT_THROW_WITH(ContrastingTextColour("#12345g"), InvalidArgument, "#rrggbb");
}

TEST(Colours, ChosenTextColourAlwaysReachesWcagAA) {
  // Property: on any background, the better of black and white reaches the
  // 4.5 : 1 of WCAG AA (the worst case is ~ 4.58). A 16-level grid per channel.
  for (uint32_t r = 0; r < 256; r += 17) {
    for (uint32_t g = 0; g < 256; g += 17) {
      for (uint32_t b = 0; b < 256; b += 17) {
        const uint32_t rgb = (r << 16) | (g << 8) | b;
        const std::string text = ContrastingTextColour(fmt::format("#{:06x}", rgb));
        const uint32_t t = text == "#000000" ? 0 : 0xFFFFFF;
        EXPECT_GE(Contrast(rgb, t), 4.5) << fmt::format("#{:06x}", rgb);
        EXPECT_GE(Contrast(rgb, t), Contrast(rgb, 0xFFFFFF - t) - 1e-12);
      }
    }
  }
}

// ------------------------------------------------------------------- ticks

TEST(NiceTicks, HandComputedRanges) {
  // [0, 1], at most 8: step 0.1 gives 11 ticks, 0.2 gives 6.
  Ticks t = NiceTicks(0, 1);
  EXPECT_EQ(t.values, (std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1}));
  EXPECT_EQ(t.step, 0.2);
  EXPECT_EQ(t.decimals, 1);
  // [0.013, 0.97]: 0.1 gives 0...1.0 = 11 ticks; 0.2 gives floor(0.065) = 0 to
  // ceil(4.85) = 5, 6 ticks.
  EXPECT_EQ(NiceTicks(0.013, 0.97).values, (std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1}));
  // [-3, 1200]: 100 gives -100...1200 = 14 ticks; 200 gives -200...1200 = 8.
  t = NiceTicks(-3, 1200);
  EXPECT_EQ(t.values, (std::vector<double>{-200, 0, 200, 400, 600, 800, 1000, 1200}));
  EXPECT_EQ(t.decimals, 0);
  // With at most 5 ticks: 200 gives 8, 500 gives -500...1500 = 5.
  EXPECT_EQ(NiceTicks(-3, 1200, 5).values, (std::vector<double>{-500, 0, 500, 1000, 1500}));
  // [0, 100] (a percent axis): 10 gives 11, 20 gives 6.
  EXPECT_EQ(NiceTicks(0, 100).values, (std::vector<double>{0, 20, 40, 60, 80, 100}));
  // [0, 14.85] with 11 (a time axis): 1 gives 16, 2 gives 0...16 = 9.
  EXPECT_EQ(NiceTicks(0, 14.85, 11).step, 2);
  // Small numbers: [0.0021, 0.0049]: 0.0005 gives 0.0020...0.0050 = 7.
  t = NiceTicks(0.0021, 0.0049);
  EXPECT_EQ(t.step, 0.0005);
  EXPECT_EQ(t.decimals, 4);
  EXPECT_EQ(t.values.front(), 0.002);
  EXPECT_EQ(t.values.back(), 0.005);
  EXPECT_EQ(t.Label(t.values[1]), "0.0025");
}

TEST(NiceTicks, DegenerateRangesAreWidened) {
  // 5 +/- 0.5 = [4.5, 5.5]: 0.1 gives 11 ticks, 0.2 gives 4.4...5.6 = 7.
  const Ticks t = NiceTicks(5, 5);
  EXPECT_EQ(t.values.front(), 4.4);
  EXPECT_EQ(t.values.back(), 5.6);
  EXPECT_EQ(t.values.size(), 7u);
  // 0 +/- 1: 0.2 gives 11, 0.5 gives 5.
  EXPECT_EQ(NiceTicks(0, 0).values, (std::vector<double>{-1, -0.5, 0, 0.5, 1}));
}

TEST(NiceTicks, LabelsNeverShowMinusZero) {
  const Ticks t = NiceTicks(-0.97, -0.013);
  EXPECT_EQ(t.values.back(), 0);
  EXPECT_EQ(t.Label(t.values.back()), "0.0");
  EXPECT_EQ(t.Label(-0.0), "0.0");
  EXPECT_EQ(t.Label(-0.01), "0.0");
  EXPECT_EQ(t.Label(-0.2), "-0.2");
}

TEST(NiceTicks, RejectsInvalidInput) {
  APPRENTICE_EXPECT_THROW_WITH(NiceTicks(kNaN, 1), InvalidArgument, "expected finite bounds");
  APPRENTICE_EXPECT_THROW_WITH(NiceTicks(0, kInf), InvalidArgument, "expected finite bounds");
  APPRENTICE_EXPECT_THROW_WITH(NiceTicks(2, 1), InvalidArgument, "expected lo <= hi");
  APPRENTICE_EXPECT_THROW_WITH(NiceTicks(0, 1, 2), InvalidArgument, "max_ticks >= 3, found 2");
  APPRENTICE_EXPECT_THROW_WITH(NiceTicks(-1.7e308, 1.7e308), InvalidArgument, "too wide");
  APPRENTICE_EXPECT_THROW_WITH(NiceTicks(1e20, 1e20 + 1e5), InvalidArgument, "too narrow");
}

TEST(NiceTicks, PropertiesAgainstBruteForce) {
  std::mt19937_64 rng(20240101);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::uniform_int_distribution<int> exponent(-8, 8), width_exp(-3, 1), ticks(3, 12);
  for (int trial = 0; trial < 3000; ++trial) {
    const int e = exponent(rng);
    const double lo = unit(rng) * std::pow(10, e);
    const double hi = lo + (unit(rng) + 1.0001) / 2 * std::pow(10, e + width_exp(rng));
    const int max_ticks = ticks(rng);
    const Ticks t = NiceTicks(lo, hi, max_ticks);
    SCOPED_TRACE(fmt::format("[{}, {}], max {}", lo, hi, max_ticks));
    ASSERT_GE(t.values.size(), 2u);
    EXPECT_LE(t.values.size(), static_cast<size_t>(max_ticks));
    const double tol = 1e-9 * t.step;
    EXPECT_LE(t.values.front(), lo + tol);
    EXPECT_GE(t.values.back(), hi - tol);
    // Loose but not too loose: the outer ticks are within one step of the data.
    EXPECT_GT(t.values.front(), lo - t.step + tol);
    EXPECT_LT(t.values.back(), hi + t.step - tol);
    for (size_t i = 1; i < t.values.size(); ++i) {
      EXPECT_NEAR(t.values[i] - t.values[i - 1], t.step, 1e-6 * t.step);
    }
    // The step is 1, 2 or 5 times a power of ten, and the next smaller such
    // step would need more than max_ticks ticks (brute-force count).
    const double decade = std::pow(10, std::floor(std::log10(t.step) + 1e-12));
    const double mantissa = t.step / decade;
    const bool nice = std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
                      std::abs(mantissa - 5) < 1e-9;
    EXPECT_TRUE(nice) << t.step;
    const double smaller = std::abs(mantissa - 1) < 1e-9   ? 0.5 * decade
                           : std::abs(mantissa - 2) < 1e-9 ? decade
                                                           : 2 * decade;
    const double n_smaller = std::ceil(hi / smaller - 1e-9) - std::floor(lo / smaller + 1e-9) + 1;
    EXPECT_GT(n_smaller, max_ticks) << "a smaller step " << smaller << " also fits";
    // Every label is the exact decimal of its tick.
    for (double v : t.values) {
      EXPECT_EQ(std::strtod(t.Label(v).c_str(), nullptr), v) << t.Label(v);
    }
  }
}

// ---------------------------------------------------------------- heat map

struct CellDrawn {
  std::string fill, tooltip, text_fill, text;
};

std::vector<CellDrawn> CellsOf(const std::string& svg) {
  static const std::regex kCell(
      "<rect class=\"cell\"[^>]* fill=\"(#[0-9a-f]{6})\"[^>]*><title>([^<]*)</title></rect>\n"
      "(?:<text[^>]* fill=\"(#[0-9a-f]{6})\">([^<]*)</text>)?");
  std::vector<CellDrawn> out;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kCell); it != std::sregex_iterator();
       ++it) {
    out.push_back({(*it)[1], (*it)[2], (*it)[3], (*it)[4]});
  }
  return out;
}

TEST(HeatMap, ThreeByThreeCellsColoursAndText) {
  Eigen::MatrixXd m(3, 3);
  m << 1, 0, 0,     //
      0.5, 0.5, 0,  //
      0, 0.25, 0.75;
  const std::vector<std::string> labels = {"G", "P", "PW"};
  const std::string svg = HeatMap(m, labels, labels, {.x_title = "recognised", .y_title = "true"});
  ExpectValidChart(svg);
  EXPECT_EQ(Count(svg, "<rect class=\"cell\""), 9u);
  const auto cells = CellsOf(svg);
  ASSERT_EQ(cells.size(), 9u);
  // Blues has 9 stops over [0, 1]: 0 -> stop 0, 0.25 -> stop 2, 0.5 -> stop 4,
  // 0.75 -> stop 6, 1 -> stop 8 (exact stops, no interpolation).
  const std::string s0 = "#f7fbff", s2 = "#c6dbef", s4 = "#6baed6", s6 = "#2171b5", s8 = "#08306b";
  const std::vector<std::string> fills = {s8, s0, s0, s4, s4, s0, s0, s2, s6};
  // Text colours by WCAG contrast (see ContrastingTextColour above).
  const std::vector<std::string> text_fills = {"#ffffff", "#000000", "#000000",
                                               "#000000", "#000000", "#000000",
                                               "#000000", "#000000", "#ffffff"};
  const std::vector<std::string> texts = {"100.0%", "0.0%", "0.0%",  "50.0%", "50.0%",
                                          "0.0%",   "0.0%", "25.0%", "75.0%"};
  for (size_t k = 0; k < 9; ++k) {
    EXPECT_EQ(cells[k].fill, fills[k]) << k;
    EXPECT_EQ(cells[k].text_fill, text_fills[k]) << k;
    EXPECT_EQ(cells[k].text, texts[k]) << k;
  }
  EXPECT_EQ(cells[7].tooltip, "true PW → recognised P: 25.0%");
  // The diagonal is outlined (3 frames of stroke width 2), the labels drawn.
  EXPECT_EQ(Count(svg, "fill=\"none\" stroke=\"#222222\" stroke-width=\"2.0\""), 3u);
  EXPECT_EQ(Count(svg, "fill=\"none\" stroke=\"#ffffff\""), 3u);
  EXPECT_TRUE(HasText(svg, "PW"));
  EXPECT_TRUE(HasText(svg, "recognised"));
  EXPECT_TRUE(HasText(svg, "100%"));  // the legend's top tick
  const std::string plain = HeatMap(m, labels, labels, {.highlight_diagonal = false});
  EXPECT_EQ(Count(plain, "stroke-width=\"2.0\""), 0u);
  EXPECT_EQ(Count(plain, "fill=\"none\" stroke=\"#ffffff\""), 0u);
}

TEST(HeatMap, MissingCellsAndNormalisedRows) {
  Eigen::MatrixXd counts(3, 2);
  counts << 3, 1,  //
      0, 0,        //
      kNaN, 2;
  const std::vector<std::string> rows = {"a", "b", "c"}, cols = {"x", "y"};
  const std::string svg = HeatMap(counts, rows, cols, {.normalise_rows = true});
  ExpectValidChart(svg);
  const auto cells = CellsOf(svg);
  ASSERT_EQ(cells.size(), 6u);
  // Row a: 3/4, 1/4; row b sums to 0: missing; row c: NaN stays missing, 2/2.
  EXPECT_EQ(cells[0].text, "75.0%");
  EXPECT_EQ(cells[1].text, "25.0%");
  EXPECT_EQ(cells[2].text, "n/a");
  EXPECT_EQ(cells[2].fill, "#e6e6e6");
  EXPECT_EQ(cells[3].text, "n/a");
  EXPECT_EQ(cells[4].text, "n/a");
  EXPECT_EQ(cells[5].text, "100.0%");

  const std::string raw = HeatMap(counts, rows, cols, {.format = CellFormat::kCount});
  ExpectValidChart(raw);
  const auto raw_cells = CellsOf(raw);
  EXPECT_EQ(raw_cells[0].text, "3");
  // Counts scale to [0, 3]: 3 is the darkest stop, 1 a third of the way.
  EXPECT_EQ(raw_cells[0].fill, "#08306b");
  EXPECT_EQ(raw_cells[1].fill, SequentialColour(1.0 / 3));
  EXPECT_EQ(raw_cells[4].text, "n/a");
  // Integer legend ticks only for counts.
  EXPECT_TRUE(HasText(raw, "3"));
  EXPECT_FALSE(HasText(raw, "0.5"));
  const std::string numbers =
      HeatMap(counts, rows, cols, {.format = CellFormat::kNumber, .decimals = 2, .max = 4.0});
  EXPECT_EQ(CellsOf(numbers)[0].text, "3.00");
  EXPECT_EQ(CellsOf(numbers)[0].fill, SequentialColour(0.75));
}

TEST(HeatMap, EscapesLabels) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(2, 2);
  const std::vector<std::string> labels = {"<G&P>", "\"q'\""};
  const std::string svg = HeatMap(m, labels, labels, {.title = "</svg><script>", .x_title = "a&b"});
  ExpectValidChart(svg);
  EXPECT_EQ(svg.find("<G&P>"), std::string::npos);
  EXPECT_EQ(svg.find("<script>"), std::string::npos);
  EXPECT_TRUE(HasText(svg, "&lt;G&amp;P&gt;"));
  EXPECT_TRUE(HasText(svg, "&quot;q&#39;&quot;"));
  EXPECT_NE(svg.find("aria-label=\"&lt;/svg&gt;&lt;script&gt;\""), std::string::npos);
}

TEST(HeatMap, ManyLongColumnsAreSlantedAndStayInside) {
  // 15 gestures (JIGSAWS) with long names: slanted labels, cells narrowed,
  // everything inside the 1000-unit width.
  const int n = 15;
  Eigen::MatrixXd m = Eigen::MatrixXd::Constant(n, n, 1.0 / n);
  std::vector<std::string> labels;
  for (int i = 0; i < n; ++i) labels.push_back(fmt::format("G{} reaching for needle", i + 1));
  const std::string svg = HeatMap(m, labels, labels);
  ExpectValidChart(svg);
  EXPECT_EQ(Count(svg, "<rect class=\"cell\""), static_cast<size_t>(n * n));
  EXPECT_NE(svg.find("rotate(-40.0"), std::string::npos);
  static const std::regex kX(" x=\"(-?[0-9.]+)\"");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kX); it != std::sregex_iterator();
       ++it) {
    const double x = std::stod((*it)[1]);
    EXPECT_GE(x, 0);
    EXPECT_LE(x, 1000);
  }
}

TEST(HeatMap, InvalidInputAndEmptyData) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(2, 3);
  const std::vector<std::string> two = {"a", "b"}, three = {"x", "y", "z"};
  APPRENTICE_EXPECT_THROW_WITH(HeatMap(m, three, three), InvalidArgument,
                               "expected 2 row labels and 3 column labels (the matrix is 2 x 3), "
                               "found 3 and 3");
  APPRENTICE_EXPECT_THROW_WITH(HeatMap(m, two, two), InvalidArgument, "found 2 and 2");
  APPRENTICE_EXPECT_THROW_WITH(HeatMap(m, two, three, {.decimals = 7}), InvalidArgument,
                               "decimals: expected 0 to 6, found 7");
  APPRENTICE_EXPECT_THROW_WITH(HeatMap(m, two, three, {.min = 1.0, .max = 1.0}), InvalidArgument,
                               "expected min < max");
  APPRENTICE_EXPECT_THROW_WITH(HeatMap(m, two, three, {.min = 2.0}), InvalidArgument,
                               "found min 2 and max 1");
  APPRENTICE_EXPECT_THROW_WITH(HeatMap(m, two, three, {.max = kNaN}), InvalidArgument,
                               "expected a finite number");
  const std::string empty = HeatMap(Eigen::MatrixXd(0, 0), {}, {}, {.title = "bottle"});
  ExpectValidChart(empty);
  EXPECT_TRUE(HasText(empty, "no data"));
  EXPECT_TRUE(HasText(empty, "bottle"));
}

// -------------------------------------------------------------- line chart

std::vector<std::string> PathsOf(const std::string& svg) {
  static const std::regex kPath("<path d=\"([^\"]*)\"");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kPath); it != std::sregex_iterator();
       ++it) {
    out.push_back((*it)[1]);
  }
  return out;
}

TEST(LineChart, MissingValuesBreakTheLine) {
  const std::vector<Series> s = {
      {.name = "G", .x = {0, 1, 2, 3, 4, 5, 6}, .y = {0.1, 0.2, kNaN, 0.4, kInf, 0.6, 0.7}}};
  const std::string svg = LineChart(s);
  ExpectValidChart(svg);
  const auto paths = PathsOf(svg);
  ASSERT_EQ(paths.size(), 1u);
  // Runs {0, 1}, {3}, {5, 6}: three subpaths; the lone point 3 is also a dot.
  EXPECT_EQ(Count(paths[0], "M"), 3u);
  EXPECT_EQ(Count(paths[0], "L"), 2u);
  EXPECT_EQ(Count(svg, "<circle"), 1u);
}

TEST(LineChart, TicksAxesAndLegend) {
  const std::vector<Series> s = {{.name = "init G", .x = {0, 7.5, 15}, .y = {0.013, 0.5, 0.97}},
                                 {.name = "init P", .x = {0, 15}, .y = {0.2, 0.3}, .dashed = true}};
  const std::string svg = LineChart(s, {.x_title = "time (s)", .y_title = "probability"});
  ExpectValidChart(svg);
  // y: NiceTicks(0.013, 0.97) = 0, 0.2, ..., 1 (loose); x: [0, 15] exactly,
  // ticks by 2 inside (NiceTicks(0, 15, 11) = 0...16), so 16 is not drawn.
  for (const char* label : {"0.0", "0.2", "0.4", "0.6", "0.8", "1.0", "0", "2", "14"}) {
    EXPECT_TRUE(HasText(svg, label)) << label;
  }
  EXPECT_FALSE(HasText(svg, "16"));
  EXPECT_TRUE(HasText(svg, "time (s)"));
  EXPECT_TRUE(HasText(svg, "probability"));
  EXPECT_TRUE(HasText(svg, "init G"));
  EXPECT_TRUE(HasText(svg, "init P"));
  // Series colours are the categorical palette in order; the second is dashed.
  EXPECT_NE(svg.find("stroke=\"#0072b2\" stroke-width=\"2\""), std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#e69f00\" stroke-width=\"2\" stroke-linejoin=\"round\" "
                     "stroke-dasharray=\"7 4\""),
            std::string::npos);
  const std::string percent = LineChart(s, {.y_min = 0.0, .y_max = 1.0, .y_percent = true});
  for (const char* label : {"0%", "20%", "100%"}) EXPECT_TRUE(HasText(percent, label)) << label;
}

TEST(LineChart, ThresholdMarkersAndSpans) {
  const std::vector<Series> s = {{.name = "G", .x = {0, 10}, .y = {0.1, 0.9}},
                                 {.name = "H", .x = {0, 10}, .y = {0.9, 0.1}, .colour = 2}};
  const std::string svg = LineChart(s, {.threshold = 0.3,
                                        .threshold_label = "30 %",
                                        .markers = {{2, "G"}, {2.1, "H"}, {8, "other"}},
                                        .spans = {{0, 4, "G"}, {4, 10, "unknown"}}});
  ExpectValidChart(svg);
  EXPECT_TRUE(HasText(svg, "30 %"));
  EXPECT_NE(svg.find("stroke=\"#555555\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\""),
            std::string::npos);
  // Colour override: H uses palette entry 2; its marker and span follow.
  EXPECT_NE(svg.find("stroke=\"#009e73\" stroke-width=\"2\""), std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#009e73\" stroke-width=\"1.5\" stroke-dasharray=\"3 3\""),
            std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#0072b2\" stroke-width=\"1.5\" stroke-dasharray=\"3 3\""),
            std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#777777\" stroke-width=\"1.5\" stroke-dasharray=\"3 3\""),
            std::string::npos);  // "other": no series of that name
  EXPECT_NE(svg.find("fill=\"#0072b2\" fill-opacity=\"0.13\""), std::string::npos);
  EXPECT_NE(svg.find("fill=\"#999999\" fill-opacity=\"0.13\""), std::string::npos);
  // The close markers G (x = 2) and H (x = 2.1) are put on two label rows.
  static const std::regex kMarkerLabel("<text x=\"[0-9.]+\" y=\"([0-9.]+)\"[^>]*><title>([GH]) at");
  std::map<std::string, double> label_y;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kMarkerLabel);
       it != std::sregex_iterator(); ++it) {
    label_y[(*it)[2]] = std::stod((*it)[1]);
  }
  ASSERT_EQ(label_y.size(), 2u);
  EXPECT_EQ(label_y["H"] - label_y["G"], 16);
}

TEST(LineChart, MarkerLabelsStayLegibleInLightColours) {
  // Yellow (#f0e442, 1.2 : 1 on white) is darkened for text until it reaches
  // 3 : 1; blue (#0072b2, 5.2 : 1) is used as it is.
  const std::vector<Series> s = {{.name = "Y", .x = {0, 1}, .y = {0, 1}, .colour = 6},
                                 {.name = "B", .x = {0, 1}, .y = {1, 0}, .colour = 0}};
  const std::string svg = LineChart(s, {.markers = {{0.2, "Y"}, {0.8, "B"}}});
  static const std::regex kLabel("fill=\"#([0-9a-f]{6})\"><title>([YB]) at");
  std::map<std::string, uint32_t> fill;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kLabel); it != std::sregex_iterator();
       ++it) {
    fill[(*it)[2]] = static_cast<uint32_t>(std::stoul((*it)[1], nullptr, 16));
  }
  ASSERT_EQ(fill.size(), 2u);
  EXPECT_EQ(fill["B"], 0x0072b2u);
  EXPECT_NE(fill["Y"], 0xf0e442u);
  EXPECT_GE(Contrast(fill["Y"], 0xffffff), 3);
  // Not darker than needed: one 10 % step less would not reach 3 : 1.
  EXPECT_LT(Contrast(fill["Y"], 0xffffff), 3.6);
  EXPECT_NE(svg.find("stroke=\"#f0e442\" stroke-width=\"2\""), std::string::npos);
}

TEST(LineChart, StepModeAndClipping) {
  const std::vector<Series> s = {{.name = "P", .x = {0, 10, 20}, .y = {0, 1, 0}}};
  EXPECT_EQ(Count(PathsOf(LineChart(s))[0], "L"), 2u);
  const std::string step = LineChart(s, {.step = true, .show_points = true});
  ExpectValidChart(step);
  // Post-step: each new point is reached horizontally, then vertically.
  EXPECT_EQ(Count(PathsOf(step)[0], "L"), 4u);
  EXPECT_EQ(Count(step, "<circle"), 3u);
  // Limits narrower than the data: the data is clipped by a nested <svg>.
  const std::string clipped = LineChart(s, {.y_min = 0.2, .y_max = 0.8});
  ExpectValidChart(clipped);
  EXPECT_NE(clipped.find("overflow=\"hidden\""), std::string::npos);
  // The y ticks are NiceTicks(0.2, 0.8) = 0.2 ... 0.8 (the x ticks are integers).
  EXPECT_TRUE(HasText(clipped, "0.2"));
  EXPECT_TRUE(HasText(clipped, "0.8"));
  EXPECT_FALSE(HasText(clipped, "1.0"));
  EXPECT_FALSE(HasText(clipped, "0.0"));
}

TEST(LineChart, EmptyDataIsAPlaceholder) {
  EXPECT_TRUE(HasText(LineChart({}), "no data"));
  const std::vector<Series> nan = {{.name = "a", .x = {0, 1}, .y = {kNaN, kNaN}}};
  const std::string svg = LineChart(nan, {.title = "bottle"});
  ExpectValidChart(svg);
  EXPECT_TRUE(HasText(svg, "no data"));
  EXPECT_TRUE(HasText(svg, "bottle"));
}

TEST(LineChart, InvalidInput) {
  const std::vector<Series> bad = {{.name = "G", .x = {0, 1}, .y = {0}}};
  APPRENTICE_EXPECT_THROW_WITH(LineChart(bad), InvalidArgument,
                               "series \"G\": expected as many y values as x values (2), found 1");
  const std::vector<Series> ok = {{.name = "G", .x = {0, 1}, .y = {0, 1}}};
  APPRENTICE_EXPECT_THROW_WITH(LineChart(ok, {.markers = {{kNaN, "m"}}}), InvalidArgument,
                               "marker \"m\": expected a finite x");
  APPRENTICE_EXPECT_THROW_WITH(LineChart(ok, {.spans = {{2, 1, "s"}}}), InvalidArgument,
                               "span \"s\": expected finite start < end, found [2, 1]");
  APPRENTICE_EXPECT_THROW_WITH(LineChart(ok, {.x_min = 1.0, .x_max = 0.0}), InvalidArgument,
                               "x limits: expected min < max");
  APPRENTICE_EXPECT_THROW_WITH(LineChart(ok, {.y_max = kInf}), InvalidArgument,
                               "y_max: expected a finite number");
  APPRENTICE_EXPECT_THROW_WITH(LineChart(ok, {.threshold = kNaN}), InvalidArgument,
                               "threshold: expected a finite number");
  APPRENTICE_EXPECT_THROW_WITH(LineChart(ok, {.plot_height = 50}), InvalidArgument,
                               "plot_height: expected 100 to 2000, found 50");
}

// --------------------------------------------------------------- bar chart

TEST(BarChart, GroupedBarsWithMissingValues) {
  const std::vector<std::string> metrics = {"op_perfect", "wrong_op"};
  const std::vector<BarSeries> series = {{.name = "apprentice", .values = {0.433, 0.112}},
                                         {.name = "seed 003", .values = {0.40, kNaN}}};
  const std::string svg = BarChart(metrics, series, {.y_title = "share"});
  ExpectValidChart(svg);
  EXPECT_EQ(Count(svg, "<rect class=\"bar\""), 3u);
  for (const char* text :
       {"43.3%", "11.2%", "40.0%", "n/a", "op_perfect", "share", "seed 003", "0%", "40%"}) {
    EXPECT_TRUE(HasText(svg, text)) << text;
  }
  EXPECT_NE(svg.find("fill=\"#0072b2\""), std::string::npos);
  EXPECT_NE(svg.find("fill=\"#e69f00\""), std::string::npos);
}

TEST(BarChart, MissingTextIsTheCallers) {
  const std::vector<std::string> metrics = {"proc_perfect5"};
  const std::vector<BarSeries> series = {{.name = "apprentice", .values = {kNaN}}};
  const std::string svg = BarChart(metrics, series, {.missing_text = "–"});
  ExpectValidChart(svg);
  EXPECT_TRUE(HasText(svg, "–"));
  EXPECT_FALSE(HasText(svg, "n/a"));
}

TEST(BarChart, NegativeValuesAndNumbers) {
  const std::vector<std::string> c = {"a", "b"};
  const std::vector<BarSeries> s = {{.name = "P", .values = {-0.2, 0.4}}};
  const std::string svg = BarChart(c, s);
  ExpectValidChart(svg);
  // NiceTicks(-20, 40) steps by 10: -20 % ... 40 %.
  EXPECT_TRUE(HasText(svg, "-20%"));
  EXPECT_TRUE(HasText(svg, "-20.0%"));
  const std::string plain = BarChart(c, s, {.percent = false, .decimals = 2});
  EXPECT_TRUE(HasText(plain, "0.40"));
  EXPECT_TRUE(HasText(plain, "-0.2"));
}

TEST(BarChart, InvalidInputAndEmptyData) {
  const std::vector<std::string> c = {"a", "b"};
  const std::vector<BarSeries> s = {{.name = "P", .values = {0.1}}};
  APPRENTICE_EXPECT_THROW_WITH(BarChart(c, s), InvalidArgument,
                               "bar series \"P\": expected one value per category (2), found 1");
  const std::vector<BarSeries> ok = {{.name = "P", .values = {0.1, 0.2}}};
  APPRENTICE_EXPECT_THROW_WITH(BarChart(c, ok, {.decimals = -1}), InvalidArgument, "decimals");
  APPRENTICE_EXPECT_THROW_WITH(BarChart(c, ok, {.y_min = 1.0, .y_max = 0.5}), InvalidArgument,
                               "y limits");
  EXPECT_TRUE(HasText(BarChart({}, {}), "no data"));
  EXPECT_TRUE(HasText(BarChart(c, {}), "no data"));
  const std::vector<BarSeries> all_missing = {{.name = "P", .values = {kNaN, kNaN}}};
  const std::string svg = BarChart(c, all_missing);
  ExpectValidChart(svg);
  EXPECT_EQ(Count(svg, "<rect class=\"bar\""), 0u);
  EXPECT_TRUE(HasText(svg, "100%"));  // an axis from 0 to 1
}

// -------------------------------------------------------- segment timeline

std::vector<std::string> SegmentFills(const std::string& svg) {
  static const std::regex kSeg("<rect class=\"segment\"[^>]* fill=\"(#[0-9a-f]{6})\"");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kSeg); it != std::sregex_iterator();
       ++it) {
    out.push_back((*it)[1]);
  }
  return out;
}

TEST(SegmentTimeline, ColoursAreStablePerLabel) {
  const std::vector<TimelineRow> rows = {{"truth", {{0, 3, "G"}, {3, 5, "H"}}},
                                         {"predicted", {{0, 2, "H"}, {2, 5, "G"}}}};
  const std::string svg = SegmentTimeline(rows);
  ExpectValidChart(svg);
  // First appearance: G -> colour 0, H -> colour 1, in both rows.
  EXPECT_EQ(SegmentFills(svg),
            (std::vector<std::string>{"#0072b2", "#e69f00", "#e69f00", "#0072b2"}));
  EXPECT_TRUE(HasText(svg, "truth"));
  EXPECT_TRUE(HasText(svg, "time (s)"));
  // Listed labels come first: H -> 0, then G (unlisted) -> 1.
  const std::string listed = SegmentTimeline(rows, {.labels = {"X", "H"}});
  EXPECT_EQ(SegmentFills(listed),
            (std::vector<std::string>{"#009e73", "#e69f00", "#e69f00", "#009e73"}));
  EXPECT_TRUE(HasText(listed, "X"));  // in the legend even when unused
  // The label is written inside a wide segment, in a contrasting colour.
  EXPECT_NE(svg.find("fill=\"#ffffff\">G</text>"), std::string::npos);
}

TEST(SegmentTimeline, EmptyRowsAndPlaceholder) {
  EXPECT_TRUE(HasText(SegmentTimeline({}), "no data"));
  const std::vector<TimelineRow> empty = {{"truth", {}}, {"predicted", {}}};
  EXPECT_TRUE(HasText(SegmentTimeline(empty), "no data"));
  const std::string limited = SegmentTimeline(empty, {.x_min = 0.0, .x_max = 10.0});
  ExpectValidChart(limited);
  EXPECT_TRUE(HasText(limited, "predicted"));
  EXPECT_EQ(SegmentFills(limited).size(), 0u);
  const std::vector<TimelineRow> one = {{"truth", {{0, 1, "G"}}}, {"predicted", {}}};
  const std::string partly = SegmentTimeline(one);
  ExpectValidChart(partly);
  EXPECT_TRUE(HasText(partly, "predicted"));
  EXPECT_EQ(SegmentFills(partly).size(), 1u);
}

TEST(SegmentTimeline, InvalidInput) {
  const auto with = [](TimelineSegment s) { return std::vector<TimelineRow>{{"truth", {s}}}; };
  APPRENTICE_EXPECT_THROW_WITH(SegmentTimeline(with({2, 2, "G"})), InvalidArgument,
                               "timeline row \"truth\", segment \"G\": expected finite start < "
                               "end, found [2, 2)");
  APPRENTICE_EXPECT_THROW_WITH(SegmentTimeline(with({kNaN, 2, "G"})), InvalidArgument,
                               "expected finite start < end");
  APPRENTICE_EXPECT_THROW_WITH(SegmentTimeline(with({0, 2, ""})), InvalidArgument,
                               "expected a label on every segment");
  APPRENTICE_EXPECT_THROW_WITH(SegmentTimeline(with({0, 2, "G"}), {.labels = {"G", "G"}}),
                               InvalidArgument, "expected each label once, found \"G\" twice");
  APPRENTICE_EXPECT_THROW_WITH(SegmentTimeline(with({0, 2, "G"}), {.labels = {""}}),
                               InvalidArgument, "expected non-empty names");
}

// ------------------------------------------------------ every chart, again

TEST(Charts, DeterministicAndWellFormedWithHostileText) {
  const std::string evil = "<&>\"' \x01 \xFF é";
  Eigen::MatrixXd m(2, 2);
  m << 0.5, kNaN, 0.1, 0.9;
  const std::vector<std::string> labels = {evil, "b"};
  const std::vector<Series> series = {{.name = evil, .x = {0, 1, 2}, .y = {0.1, kNaN, 0.3}}};
  const std::vector<BarSeries> bars = {{.name = evil, .values = {0.1, kNaN}}};
  const std::vector<TimelineRow> rows = {{evil, {{0, 1, evil}, {1, 2, "b"}}}};
  const auto all = [&] {
    return std::vector<std::string>{
        HeatMap(m, labels, labels, {.title = evil, .x_title = evil, .y_title = evil}),
        LineChart(series, {.title = evil,
                           .x_title = evil,
                           .y_title = evil,
                           .threshold = 0.2,
                           .threshold_label = evil,
                           .markers = {{0.5, evil}},
                           .spans = {{0, 1, evil}}}),
        BarChart(labels, bars, {.title = evil, .x_title = evil, .y_title = evil}),
        SegmentTimeline(rows, {.title = evil, .x_title = evil}), NoData(evil)};
  };
  const auto first = all();
  const auto second = all();
  ASSERT_EQ(first.size(), second.size());
  for (size_t i = 0; i < first.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(first[i], second[i]);
    ExpectValidChart(first[i]);
    EXPECT_EQ(first[i].find(evil), std::string::npos);
    EXPECT_EQ(first[i].find('\x01'), std::string::npos);
    EXPECT_NE(first[i].find("&lt;&amp;&gt;&quot;&#39;"), std::string::npos);
  }
}

}  // namespace
}  // namespace apprentice::report
