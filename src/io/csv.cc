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
// and fast enough (>= 200 MB/s); number conversion itself is std::from_chars,
// which libstdc++ 12 implements with the Eisel-Lemire fast path.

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
  Parser(std::string_view content, std::string_view file, size_t start)
      : lines_(content, start), file_(file) {}

  [[noreturn]] void Fail(const Line& line, const char* at, std::string message) const {
    ThrowInputError(Location{.file = std::string(file_),
                             .line = line.number,
                             .column = ColumnIn(line.view(), static_cast<size_t>(at - line.begin))},
                    std::move(message));
  }

  // The next line, or false at the end of the content.
  bool NextLine(Line& line) {
    if (!lines_.Next()) return false;
    const std::string_view text = lines_.line();
    line.begin = text.data();
    line.end = text.data() + text.size();
    line.number = lines_.number();
    return true;
  }

  size_t position() const { return lines_.position(); }
  bool RestIsBlank() const { return lines_.RestIsBlank(); }

 private:
  TextLines lines_;
  std::string_view file_;
};

// A carriage return outside quotes in the header is a file with CR-only line
// ends (classic Mac OS): read as one line it would give channels named
// "a\r0" and no frames, so it is refused where the first CR stands.
void CheckNoBareCr(std::string_view file, const Line& line) {
  const std::string_view text = line.view();
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '"') quoted = !quoted;
    if (text[i] == '\r' && !quoted) {
      ThrowInputError(
          Location{.file = std::string(file), .line = line.number, .column = ColumnIn(text, i)},
          "carriage return inside the header line (CR-only line ends?), expected lines ending in "
          "\\n or \\r\\n");
    }
  }
}

std::vector<std::string> ParseHeader(std::string_view file, const Line& line,
                                     std::optional<std::string_view> time_column) {
  CheckNoBareCr(file, line);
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
    if (field.text == "time" && !time_column && !names.empty()) {
      fail(
          fmt::format("a column named \"time\" at position {}, expected the time column first "
                      "(or a channel of another name)",
                      names.size() + 1));
    }
    // "time" stays reserved (the dataset index refuses a channel of that
    // name), so a file with another time column cannot also have one.
    if (field.text == "time" && time_column && *time_column != "time") {
      fail(
          fmt::format("a column named \"time\" besides the time column \"{}\", expected a "
                      "channel of another name (\"time\" is reserved)",
                      *time_column));
    }
    names.push_back(std::move(field.text));
  }
  return names;
}

// Parses the field starting at p (up to ',' or the line end) into *out and
// returns the position of the delimiter. Empty, "nan" and "NaN" fields are
// missing values.
const char* ParseField(Parser& parser, const Line& line, const char* p, double* out, bool is_time) {
  // Fast path: a plain number directly followed by the delimiter (from_chars
  // inline here: this is the inner loop of every recording).
  const auto fast = std::from_chars(p, line.end, *out, std::chars_format::general);
  if (fast.ec == std::errc() && (fast.ptr == line.end || *fast.ptr == ',') && std::isfinite(*out))
    return fast.ptr;

  // Slow path: blanks, a leading '+', missing values, and the diagnostics.
  const char* field_end =
      static_cast<const char*>(std::memchr(p, ',', static_cast<size_t>(line.end - p)));
  if (field_end == nullptr) field_end = line.end;
  const char* b = p;
  const char* e = field_end;
  const std::string_view text = TrimBlanks({b, static_cast<size_t>(e - b)});
  b = text.data();
  e = b + text.size();
  const char* what = is_time ? "a time in seconds" : "a number";
  if (text.empty() || text == "nan" || text == "NaN" || text == "NAN") {
    if (is_time) parser.Fail(line, p, fmt::format("expected {}, found a missing value", what));
    *out = kNaN;
    return field_end;
  }
  const char* q = b;
  if (*q == '+' && q + 1 < e && q[1] != '-' && q[1] != '+') ++q;
  const ParsedDouble r = ParseDouble({q, static_cast<size_t>(e - q)});
  *out = r.value;
  if (r.underflow) return field_end;  // 0 or a subnormal; only overflow is an error.
  if (r.ec == std::errc::result_out_of_range) {
    parser.Fail(
        line, p,
        fmt::format("expected {} within the range of a double, found {}", what, QuoteFound(text)));
  }
  if (r.ec != std::errc() || !r.whole) {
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

}  // namespace

NumericTable ParseNumericCsv(std::string_view content, std::string_view file,
                             std::optional<std::string_view> time_column) {
  const size_t start = CheckUtf8Text(content, file);
  Parser parser(content, file, start);
  Line line{};
  if (!parser.NextLine(line) || (line.begin == line.end && parser.RestIsBlank())) {
    ThrowInputError(Location{.file = std::string(file), .line = 1, .column = 1},
                    "empty file, expected a header row of channel names");
  }
  NumericTable table;
  table.header = ParseHeader(file, line, time_column);
  // The field index of the timestamps, -1 for none.
  int64_t time_index = -1;
  if (time_column) {
    const auto it = std::find(table.header.begin(), table.header.end(), *time_column);
    if (it == table.header.end()) {
      std::string found;
      for (const auto& h : table.header) found += (found.empty() ? "" : ",") + h;
      ThrowInputError(Location{.file = std::string(file), .line = 1, .column = 1},
                      fmt::format("expected a time column named \"{}\" (the time column given), "
                                  "found the columns {}",
                                  *time_column, found));
    }
    time_index = it - table.header.begin();
  } else if (table.header.front() == "time") {
    time_index = 0;
  }
  const bool has_time = time_index >= 0;
  if (has_time) table.header.erase(table.header.begin() + time_index);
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
      if (parser.RestIsBlank()) break;
      parser.Fail(
          line, line.begin,
          fmt::format("expected {} fields (as in the header), found an empty line", num_fields));
    }
    const char* p = line.begin;
    int64_t c = 0;  // The next channel.
    for (int64_t f = 0; f < num_fields; ++f) {
      if (f > 0) {
        if (p == line.end) {
          parser.Fail(
              line, line.end,
              fmt::format("expected {} fields (as in the header), found {}", num_fields, f));
        }
        ++p;
      }
      if (f != time_index) {
        p = ParseField(parser, line, p, out + c++, false);
        continue;
      }
      const char* field = p;
      double t;
      p = ParseField(parser, line, p, &t, true);
      if (!time.empty() && !(t > time.back())) {
        parser.Fail(line, field,
                    fmt::format("expected a time after {} (strictly increasing), found {}",
                                time.back(), t));
      }
      time.push_back(t);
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

// ---------------------------------------------------------------------------
// CsvRowReader

CsvRowReader::CsvRowReader(std::string_view text, std::string file, std::string_view header)
    : file_(std::move(file)), header_(header), lines_(text, CheckUtf8Text(text, file_)) {
  std::vector<std::string> names;
  for (size_t b = 0; b <= header.size();) {
    const size_t e = std::min(header.find(',', b), header.size());
    names.emplace_back(header.substr(b, e - b));
    b = e + 1;
  }
  count_ = names.size();
  if (lines_.RestIsBlank() || !lines_.Next()) {
    Fail(1, fmt::format("empty file, expected the header row \"{}\"", header));
  }
  if (IsBlankLine(lines_.line())) {
    Fail(1, fmt::format("expected the header row \"{}\", found an empty line", header));
  }
  const auto fields = SplitCsvLine(lines_.line(), file_, lines_.number(), "header field");
  for (size_t i = 0; i < names.size(); ++i) {
    if (i >= fields.size()) {
      Fail(EndColumn(), fmt::format("expected {} header fields ({}), found {}", names.size(),
                                    header, fields.size()));
    }
    if (fields[i].text != names[i]) {
      Fail(fields[i].column, fmt::format("expected the header field \"{}\", found {}", names[i],
                                         QuoteFound(fields[i].text)));
    }
  }
  if (fields.size() > names.size()) {
    Fail(fields[names.size()].column, fmt::format("expected {} header fields ({}), found {}",
                                                  names.size(), header, fields.size()));
  }
}

bool CsvRowReader::Next() {
  if (!lines_.Next()) return false;
  if (IsBlankLine(lines_.line())) {
    if (lines_.RestIsBlank()) return false;
    Fail(1, fmt::format("expected a row {} (blank lines may only end the file), found an "
                        "empty line",
                        header_));
  }
  fields_ = SplitCsvLine(lines_.line(), file_, lines_.number());
  if (fields_.size() < count_) {
    Fail(EndColumn(),
         fmt::format("expected {} fields ({}), found {}", count_, header_, fields_.size()));
  }
  if (fields_.size() > count_) {
    Fail(fields_[count_].column,
         fmt::format("expected {} fields ({}), found {}", count_, header_, fields_.size()));
  }
  return true;
}

double CsvRowReader::Number(const CsvTextField& field, std::string_view what) const {
  const std::string& text = field.text;
  if (text.empty()) Fail(field.column, fmt::format("expected {}, found an empty field", what));
  const ParsedDouble r = ParseDouble(text);
  if (r.ec == std::errc::result_out_of_range && r.whole) {
    Fail(field.column,
         fmt::format("expected {} within the range of a double, found {}", what, QuoteFound(text)));
  }
  if (r.ec != std::errc() || !r.whole) {
    Fail(field.column, fmt::format("expected {}, found {}", what, QuoteFound(text)));
  }
  if (!std::isfinite(r.value)) {
    Fail(field.column, fmt::format("expected {} (finite), found {}", what, QuoteFound(text)));
  }
  return r.value;
}

void CsvRowReader::Fail(int64_t column, std::string message) const {
  ThrowInputError(
      Location{.file = file_, .line = lines_.number() == 0 ? 1 : lines_.number(), .column = column},
      std::move(message));
}

int64_t CsvRowReader::EndColumn() const { return ColumnIn(lines_.line(), lines_.line().size()); }

}  // namespace apprentice::io
