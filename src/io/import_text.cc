// SPDX-License-Identifier: Apache-2.0
#include "import_text.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "apprentice/io/text.h"

namespace apprentice::io::import {

std::vector<Line> SplitLines(std::string_view content, size_t pos) {
  std::vector<Line> lines;
  TextLines cursor(content, pos);
  while (cursor.Next()) lines.push_back({cursor.line(), cursor.number()});
  return lines;
}

std::vector<Token> SplitBlanks(std::string_view line) {
  std::vector<Token> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    if (i >= line.size()) break;
    size_t start = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    tokens.push_back({line.substr(start, i - start), start});
  }
  return tokens;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::optional<double> FiniteNumber(std::string_view text) {
  const ParsedDouble r = ParseDouble(text);
  if (text.empty() || r.ec != std::errc() || r.underflow || !r.whole || !std::isfinite(r.value))
    return std::nullopt;
  return r.value;
}

// A non-negative integer of decimal digits only (at most 15 of them).
std::optional<int64_t> Digits(std::string_view text) {
  if (text.empty() || text.size() > 15) return std::nullopt;
  if (!std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  int64_t v = 0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

std::string Join(const std::vector<std::string>& names, std::string_view separator) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : std::string(separator)) + n;
  return out;
}

}  // namespace apprentice::io::import
