// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <unordered_set>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/text.h"

// Hand-written because no Debian-packaged CSV library is both strict (exact
// file:line:column diagnostics for ragged rows, bad numbers, bad encodings)
// and fast enough (≥ 200 MB/s); number conversion itself is std::from_chars,
// which libstdc++ 12 implements with the Eisel–Lemire fast path.

namespace apprentice::io {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Line {
  const char* begin;
  const char* end;  // Excludes '\n' and a trailing '\r'.
  int64_t number;   // 1-based.
  std::string_view view() const { return {begin, static_cast<size_t>(end - begin)}; }
};

class Parser {
 public:
  Parser(std::string_view content, std::string_view file) : content_(content), file_(file) {}

  [[noreturn]] void Fail(const Line& line, const char* at, std::string message) const {
    ThrowInputError(Location{.file = std::string(file_),
                             .line = line.number,
                             .column = ColumnIn(line.view(), static_cast<size_t>(at - line.begin))},
                    std::move(message));
  }

  // Next line starting at pos_, or false at the end of the content.
  bool NextLine(Line& line) {
    if (pos_ >= content_.size()) return false;
    const char* base = content_.data();
    const void* nl = std::memchr(base + pos_, '\n', content_.size() - pos_);
    size_t stop = nl ? static_cast<size_t>(static_cast<const char*>(nl) - base) : content_.size();
    line.begin = base + pos_;
    line.end = base + stop;
    if (line.end > line.begin && line.end[-1] == '\r') --line.end;
    line.number = ++line_number_;
    pos_ = nl ? stop + 1 : content_.size();
    return true;
  }

  void Start(size_t offset) { pos_ = offset; }
  size_t position() const { return pos_; }
  int64_t line_number() const { return line_number_; }

 private:
  std::string_view content_;
  std::string_view file_;
  size_t pos_ = 0;
  int64_t line_number_ = 0;
};

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

std::vector<std::string> ParseHeader(std::string_view file, const Line& line) {
  std::vector<std::string> names;
  std::unordered_set<std::string> seen;
  for (CsvTextField& field : SplitCsvLine(line.view(), file, line.number, "header field")) {
    auto fail = [&](std::string message) {
      ThrowInputError(
          Location{.file = std::string(file), .line = line.number, .column = field.column},
          std::move(message));
    };
    if (field.text.empty()) {
      fail(fmt::format("empty name for column {}, expected a channel name in the header",
                       names.size() + 1));
    }
    if (!seen.insert(field.text).second) {
      fail(fmt::format("duplicate column \"{}\", expected unique channel names", field.text));
    }
    if (field.text == "time" && !names.empty()) {
      fail(
          fmt::format("a column named \"time\" at position {}, expected the time column first "
                      "(or a channel of another name)",
                      names.size() + 1));
    }
    names.push_back(std::move(field.text));
  }
  return names;
}

// Parses the field starting at p (up to ',' or the line end) into *out and
// returns the position of the delimiter. Empty, "nan" and "NaN" fields are
// missing values.
const char* ParseField(Parser& parser, const Line& line, const char* p, double* out, bool is_time) {
  // Fast path: a plain number directly followed by the delimiter.
  auto r = std::from_chars(p, line.end, *out, std::chars_format::general);
  if (r.ec == std::errc() && (r.ptr == line.end || *r.ptr == ',') && std::isfinite(*out))
    return r.ptr;

  // Slow path: blanks, a leading '+', missing values, and the diagnostics.
  const char* field_end =
      static_cast<const char*>(std::memchr(p, ',', static_cast<size_t>(line.end - p)));
  if (field_end == nullptr) field_end = line.end;
  const char* b = p;
  const char* e = field_end;
  while (b < e && IsBlank(*b)) ++b;
  while (e > b && IsBlank(e[-1])) --e;
  std::string_view text(b, static_cast<size_t>(e - b));
  const char* what = is_time ? "a time in seconds" : "a number";
  if (text.empty() || text == "nan" || text == "NaN" || text == "NAN") {
    if (is_time) parser.Fail(line, p, fmt::format("expected {}, found a missing value", what));
    *out = kNaN;
    return field_end;
  }
  const char* q = b;
  if (*q == '+' && q + 1 < e && q[1] != '-' && q[1] != '+') ++q;
  r = std::from_chars(q, e, *out, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range && r.ptr == e) {
    // Underflow (1e-400) reads as the nearest double, 0 or a subnormal, as
    // strtod gives it; only overflow is an error.
    const double v = std::strtod(std::string(q, e).c_str(), nullptr);
    if (std::isfinite(v)) {
      *out = v;
      return field_end;
    }
  }
  if (r.ec == std::errc::result_out_of_range) {
    parser.Fail(
        line, p,
        fmt::format("expected {} within the range of a double, found {}", what, QuoteFound(text)));
  }
  if (r.ec != std::errc() || r.ptr != e) {
    parser.Fail(line, p, fmt::format("expected {}, found {}", what, QuoteFound(text)));
  }
  if (std::isinf(*out)) {
    parser.Fail(line, p, fmt::format("expected a finite number, found {}", QuoteFound(text)));
  }
  if (std::isnan(*out)) {  // "nan(0x1)" and similar spellings.
    if (is_time) parser.Fail(line, p, fmt::format("expected {}, found a missing value", what));
    *out = kNaN;
  }
  return field_end;
}

bool RestIsBlank(std::string_view content, size_t from) {
  for (size_t i = from; i < content.size(); ++i) {
    char c = content[i];
    if (c != '\n' && c != '\r' && !IsBlank(c)) return false;
  }
  return true;
}

}  // namespace

NumericTable ParseNumericCsv(std::string_view content, std::string_view file) {
  const size_t start = CheckUtf8Text(content, file);
  Parser parser(content, file);
  parser.Start(start);
  Line line{};
  if (!parser.NextLine(line) || (line.begin == line.end && RestIsBlank(content, start))) {
    ThrowInputError(Location{.file = std::string(file), .line = 1, .column = 1},
                    "empty file, expected a header row of channel names");
  }
  NumericTable table;
  table.header = ParseHeader(file, line);
  const bool has_time = table.header.front() == "time";
  if (has_time) table.header.erase(table.header.begin());
  const auto num_fields = static_cast<int64_t>(table.header.size()) + (has_time ? 1 : 0);
  const auto d = static_cast<int64_t>(table.header.size());

  // Upper bound of the row count: the remaining newlines + 1.
  const size_t body = parser.position();
  const auto rows_cap =
      static_cast<int64_t>(
          std::count(content.begin() + static_cast<std::ptrdiff_t>(body), content.end(), '\n')) +
      1;
  table.values.resize(rows_cap, d);
  std::vector<double> time;
  if (has_time) time.reserve(static_cast<size_t>(rows_cap));

  double* out = table.values.data();
  int64_t rows = 0;
  while (parser.NextLine(line)) {
    if (line.begin == line.end) {
      if (RestIsBlank(content, parser.position())) break;
      parser.Fail(
          line, line.begin,
          fmt::format("expected {} fields (as in the header), found an empty line", num_fields));
    }
    const char* p = line.begin;
    if (has_time) {
      double t;
      p = ParseField(parser, line, p, &t, true);
      if (!time.empty() && !(t > time.back())) {
        parser.Fail(line, line.begin,
                    fmt::format("expected a time after {} (strictly increasing), found {}",
                                time.back(), t));
      }
      time.push_back(t);
      if (d > 0) {
        if (p == line.end)
          parser.Fail(line, line.end,
                      fmt::format("expected {} fields (as in the header), found 1", num_fields));
        ++p;
      }
    }
    for (int64_t c = 0; c < d; ++c) {
      p = ParseField(parser, line, p, out + c, false);
      if (c + 1 < d) {
        if (p == line.end) {
          parser.Fail(line, line.end,
                      fmt::format("expected {} fields (as in the header), found {}", num_fields,
                                  c + 1 + (has_time ? 1 : 0)));
        }
        ++p;
      }
    }
    if (p != line.end) {
      int64_t found = num_fields + static_cast<int64_t>(std::count(p + 1, line.end, ',')) + 1;
      parser.Fail(
          line, p + 1,
          fmt::format("expected {} fields (as in the header), found {}", num_fields, found));
    }
    out += d;
    ++rows;
  }
  table.values.conservativeResize(rows, d);
  if (has_time) table.time = std::move(time);
  return table;
}

TimeSeries ParseTimeSeriesCsv(std::string_view content, std::string_view file,
                              const CsvReadOptions& options) {
  NumericTable table = ParseNumericCsv(content, file);
  std::vector<Channel> channels;
  channels.reserve(table.header.size());
  if (!options.units.empty() && options.units.size() != table.header.size()) {
    throw InvalidArgument(fmt::format("{}: {} units given for {} channels", file,
                                      options.units.size(), table.header.size()));
  }
  for (size_t i = 0; i < table.header.size(); ++i) {
    channels.push_back(
        Channel{std::move(table.header[i]), options.units.empty() ? "" : options.units[i]});
  }
  if (table.time) {
    if (options.rate_hz) {
      ThrowInputError(
          Location{.file = std::string(file), .line = 1, .column = 1},
          "the file has a time column and a sample rate is also declared, expected one of the two");
    }
    return TimeSeries::WithTimestamps(std::move(table.values), std::move(channels),
                                      std::move(*table.time));
  }
  if (!options.rate_hz) {
    ThrowInputError(
        Location{.file = std::string(file), .line = 1, .column = 1},
        "expected a first column named \"time\" or a declared sample rate, found neither");
  }
  return TimeSeries::WithRate(std::move(table.values), std::move(channels), *options.rate_hz);
}

TimeSeries ReadTimeSeriesCsv(const std::string& path, const CsvReadOptions& options) {
  std::string bytes = ReadInputFile(path);
  return ParseTimeSeriesCsv(bytes, path, options);
}

bool CsvHasTimeColumn(const TimeSeries& series) {
  return series.has_timestamps() || series.start_time() != 0.0;
}

std::string FormatTimeSeriesCsv(const TimeSeries& series) {
  const bool time_column = CsvHasTimeColumn(series);
  std::string out;
  fmt::memory_buffer buf;
  bool first = true;
  auto sep = [&] {
    if (!first) buf.push_back(',');
    first = false;
  };
  if (time_column) {
    sep();
    fmt::format_to(std::back_inserter(buf), "time");
  }
  for (const auto& c : series.channels()) {
    sep();
    const std::string field = CsvField(c.name);
    buf.append(field.data(), field.data() + field.size());
  }
  buf.push_back('\n');
  const auto& f = series.frames();
  for (int64_t t = 0; t < series.num_frames(); ++t) {
    first = true;
    if (time_column) {
      sep();
      fmt::format_to(std::back_inserter(buf), "{}", series.Time(t));
    }
    for (int64_t c = 0; c < series.num_channels(); ++c) {
      sep();
      const double v = f(t, c);
      if (std::isnan(v)) {
        fmt::format_to(std::back_inserter(buf), "nan");
      } else {
        fmt::format_to(std::back_inserter(buf), "{}", v);
      }
    }
    buf.push_back('\n');
  }
  out.assign(buf.data(), buf.size());
  return out;
}

void WriteTimeSeriesCsv(const std::string& path, const TimeSeries& series) {
  WriteFileAtomically(path, FormatTimeSeriesCsv(series));
}

}  // namespace apprentice::io
