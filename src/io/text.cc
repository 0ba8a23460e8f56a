// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/text.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "utf8.h"

namespace apprentice::io {

// Length of the valid UTF-8 sequence at s[i], or 0 if invalid (RFC 3629:
// no overlongs, no surrogates, nothing above U+10FFFF). Declared in utf8.h.
size_t Utf8SequenceLength(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  const size_t left = s.size() - i;
  auto cont = [&](size_t k) { return k < s.size() && (b(k) & 0xC0) == 0x80; };
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) return left >= 2 && cont(i + 1) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    if (left < 3 || !cont(i + 1) || !cont(i + 2)) return 0;
    if (c == 0xE0 && b(i + 1) < 0xA0) return 0;
    if (c == 0xED && b(i + 1) > 0x9F) return 0;
    return 3;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    if (left < 4 || !cont(i + 1) || !cont(i + 2) || !cont(i + 3)) return 0;
    if (c == 0xF0 && b(i + 1) < 0x90) return 0;
    if (c == 0xF4 && b(i + 1) > 0x8F) return 0;
    return 4;
  }
  return 0;
}

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

bool IsBlankLine(std::string_view line) { return std::all_of(line.begin(), line.end(), IsBlank); }

std::string_view TrimBlanks(std::string_view text) {
  while (!text.empty() && IsBlank(text.front())) text.remove_prefix(1);
  while (!text.empty() && IsBlank(text.back())) text.remove_suffix(1);
  return text;
}

bool TextLines::Next() {
  if (pos_ >= text_.size()) return false;
  const size_t nl = text_.find('\n', pos_);
  const size_t end = nl == std::string_view::npos ? text_.size() : nl;
  line_ = text_.substr(pos_, end - pos_);
  if (!line_.empty() && line_.back() == '\r') line_.remove_suffix(1);
  pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
  ++number_;
  return true;
}

bool TextLines::RestIsBlank() const {
  for (size_t i = pos_; i < text_.size(); ++i) {
    const char c = text_[i];
    if (c != '\n' && c != '\r' && !IsBlank(c)) return false;
  }
  return true;
}

ParsedDouble ParseDouble(std::string_view text) {
  ParsedDouble p;
  const char* b = text.data();
  const char* e = b + text.size();
  const auto r = std::from_chars(b, e, p.value, std::chars_format::general);
  p.ec = r.ec;
  p.size = static_cast<size_t>(r.ptr - b);
  p.whole = r.ptr == e;
  if (r.ec == std::errc::result_out_of_range && p.whole) {
    // from_chars reports underflow (1e-400) and overflow alike; strtod tells
    // them apart and gives the nearest double for an underflow.
    const double v = std::strtod(std::string(text).c_str(), nullptr);
    if (std::isfinite(v)) {
      p.value = v;
      p.ec = std::errc();
      p.underflow = true;
    }
  }
  return p;
}

int64_t ColumnIn(std::string_view line, size_t offset) {
  int64_t col = 1;
  for (size_t i = 0; i < offset && i < line.size(); ++i) {
    if ((static_cast<unsigned char>(line[i]) & 0xC0) != 0x80) ++col;
  }
  return col;
}

TextPosition PositionOf(std::string_view content, size_t offset) {
  TextPosition p;
  size_t line_start = 0;
  for (size_t i = 0; i < offset && i < content.size(); ++i) {
    if (content[i] == '\n') {
      ++p.line;
      line_start = i + 1;
    }
  }
  p.column = ColumnIn(content.substr(line_start), offset - line_start);
  return p;
}

size_t CheckUtf8Text(std::string_view content, std::string_view file) {
  auto fail = [&](size_t offset, std::string message) {
    TextPosition p = PositionOf(content, offset);
    ThrowInputError(Location{.file = std::string(file), .line = p.line, .column = p.column},
                    std::move(message));
  };
  const auto u = [&](size_t k) { return static_cast<unsigned char>(content[k]); };
  if (content.size() >= 4 && ((u(0) == 0xFF && u(1) == 0xFE && u(2) == 0 && u(3) == 0) ||
                              (u(0) == 0 && u(1) == 0 && u(2) == 0xFE && u(3) == 0xFF))) {
    ThrowInputError(Location{.file = std::string(file), .line = 1, .column = 1},
                    "the file is UTF-32 text (byte-order mark), expected UTF-8");
  }
  if (content.size() >= 2 && ((u(0) == 0xFF && u(1) == 0xFE) || (u(0) == 0xFE && u(1) == 0xFF))) {
    ThrowInputError(Location{.file = std::string(file), .line = 1, .column = 1},
                    "the file is UTF-16 text (byte-order mark), expected UTF-8");
  }
  size_t start = 0;
  if (content.size() >= 3 && u(0) == 0xEF && u(1) == 0xBB && u(2) == 0xBF) start = 3;

  // Fast path: pure ASCII without NUL is the common case; OR the bytes in
  // blocks so the compiler vectorises the scan.
  const char* data = content.data();
  const size_t n = content.size();
  bool ascii_clean = true;
  {
    size_t i = start;
    for (; i + 64 <= n && ascii_clean; i += 64) {
      unsigned char acc = 0;
      unsigned char zero = 0;
      for (size_t k = 0; k < 64; ++k) {
        const auto c = static_cast<unsigned char>(data[i + k]);
        acc |= c;
        zero |= static_cast<unsigned char>(c == 0);
      }
      if ((acc & 0x80) != 0 || zero != 0) ascii_clean = false;
    }
    for (; i < n && ascii_clean; ++i) {
      const auto c = static_cast<unsigned char>(data[i]);
      if (c >= 0x80 || c == 0) ascii_clean = false;
    }
  }
  if (ascii_clean) return start;

  for (size_t i = start; i < n;) {
    if (content[i] == '\0') {
      // NULs alternating with other bytes are the signature of UTF-16
      // without a BOM; a lone NUL in text, or a run of them (a sparse or
      // zero-filled file), is not.
      const auto nul_at = [&](size_t k) { return k < n && content[k] == '\0'; };
      const bool utf16 = (i == 0 || !nul_at(i - 1)) && (i + 1 == n || !nul_at(i + 1)) &&
                         (nul_at(i + 2) || (i >= 2 && nul_at(i - 2)));
      fail(i, utf16 ? "NUL byte (the file looks like UTF-16 text), expected UTF-8"
                    : "NUL byte, expected UTF-8 text");
    }
    size_t len = Utf8SequenceLength(content, i);
    if (len == 0) fail(i, fmt::format("invalid UTF-8 byte 0x{:02X}, expected UTF-8 text", u(i)));
    i += len;
  }
  return start;
}

std::vector<CsvTextField> SplitCsvLine(std::string_view line, std::string_view file,
                                       int64_t line_number, std::string_view what) {
  auto fail = [&](size_t offset, std::string message) {
    ThrowInputError(
        Location{.file = std::string(file), .line = line_number, .column = ColumnIn(line, offset)},
        std::move(message));
  };
  // Columns are counted on from the previous field's, not from the line's
  // start: recounting made a header of many short fields quadratic in its
  // length (a 48 KB fuzz input of commas took over 10 s under ASan).
  size_t counted_to = 0;
  int64_t column = 1;
  auto column_at = [&](size_t offset) {
    column += ColumnIn(line.substr(counted_to), offset - counted_to) - 1;
    counted_to = offset;
    return column;
  };
  std::vector<CsvTextField> fields;
  size_t i = 0;
  for (;;) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    const size_t field_start = i;
    CsvTextField field;
    field.column = column_at(field_start);
    if (i < line.size() && line[i] == '"') {
      ++i;
      bool closed = false;
      while (i < line.size()) {
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field.text += '"';
            i += 2;
            continue;
          }
          ++i;
          closed = true;
          break;
        }
        field.text += line[i++];
      }
      if (!closed)
        fail(field_start, fmt::format("unterminated quoted {}, expected a closing \"", what));
      while (i < line.size() && IsBlank(line[i])) ++i;
      if (i < line.size() && line[i] != ',') {
        fail(i, fmt::format("expected ',' after a quoted {}, found {}", what,
                            QuoteFound(line.substr(i, 1))));
      }
    } else {
      size_t e = line.find(',', i);
      if (e == std::string_view::npos) e = line.size();
      size_t t = e;
      while (t > i && IsBlank(line[t - 1])) --t;
      field.text.assign(line.substr(i, t - i));
      i = e;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) break;
    ++i;  // Skip ','.
  }
  return fields;
}

std::string CsvField(std::string_view text) {
  const bool quote = text.find_first_of(",\"\r\n") != std::string_view::npos ||
                     (!text.empty() && (IsBlank(text.front()) || IsBlank(text.back())));
  if (!quote) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

}  // namespace apprentice::io
