// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Strict, fast reading and writing of numeric CSV recordings.
///
/// Format (docs/formats.md): UTF-8 (a BOM is skipped), LF or CRLF line ends,
/// a header row of unique non-empty channel names, then one row per frame
/// with exactly one field per header column. A first column named `time`
/// holds strictly increasing timestamps in seconds; otherwise the rate comes
/// from the caller (the dataset index). Empty fields, `nan` and `NaN` are
/// missing values; infinities are rejected. Files may be gzip-compressed.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/time_series.h"
#include "apprentice/io/text.h"

namespace apprentice::io {

/// A parsed numeric CSV: its header and a row-major value matrix.
struct NumericTable {
  std::vector<std::string> header;
  FrameMatrix values;
  /// Timestamps when the first header field is `time`, or from the named time
  /// column (then not in `values` nor in `header`).
  std::optional<std::vector<double>> time;
};

/// Options for reading a recording.
struct CsvReadOptions {
  /// Sample rate for files without a `time` column. A file with a `time`
  /// column and a declared rate is rejected as ambiguous.
  std::optional<double> rate_hz;
  /// Units for the channels, by position (empty = unspecified).
  std::vector<std::string> units;
};

/// Parses CSV text. `file` names the source in error messages.
/// @throws InputError with file:line:column and "expected ..., found ..." for:
///   non-UTF-8 text, a missing/empty/duplicate header name, a ragged row
///   (column = end of line for short rows, start of the first extra field
///   for long rows), a non-numeric or infinite field, a missing or
///   non-increasing time.
/// `time_column` names the column of timestamps (`dataset init --time-column`):
/// it may stand anywhere in the header and must be there (else InputError at
/// line 1 naming it); a column named `time` besides it is refused. Unset: an
/// optional first column named `time`.
NumericTable ParseNumericCsv(std::string_view content, std::string_view file,
                             std::optional<std::string_view> time_column = std::nullopt);

/// ParseNumericCsv + conversion to a TimeSeries.
/// @throws InputError also when there is neither a `time` column nor a rate.
TimeSeries ParseTimeSeriesCsv(std::string_view content, std::string_view file,
                              const CsvReadOptions& options = {});

/// Reads `path` (plain or gzip) as a recording.
TimeSeries ReadTimeSeriesCsv(const std::string& path, const CsvReadOptions& options = {});

/// True when FormatTimeSeriesCsv writes a `time` column for `series`: when it
/// has timestamps, or a rate and a start time other than 0 (which a rate alone
/// cannot carry).
bool CsvHasTimeColumn(const TimeSeries& series);

/// CSV text for `series`: a `time` column first when CsvHasTimeColumn;
/// values in the shortest form that reads back bit-exactly; NaN as `nan`.
std::string FormatTimeSeriesCsv(const TimeSeries& series);

/// Writes FormatTimeSeriesCsv(series) atomically.
void WriteTimeSeriesCsv(const std::string& path, const TimeSeries& series);

/// A reader of a small CSV file with a fixed header row, such as the primitive
/// files and hand.csv of an information system (docs/formats.md section 11): the
/// checks every apprentice CSV makes (section 2: UTF-8 with an optional BOM, LF or
/// CRLF, fields split by SplitCsvLine), exactly the header's fields in every
/// row, blank lines only at the end.
class CsvRowReader {
 public:
  /// Checks the encoding and reads the header row, which must be exactly
  /// `header` (names separated by commas, e.g. "time,x,y,z").
  /// @throws InputError at file:line:column for an empty file, a blank or
  ///   different header row, or a bad encoding.
  CsvRowReader(std::string_view text, std::string file, std::string_view header);

  /// Reads the next row into fields(); false at the end of the data (only
  /// blank lines may follow it).
  /// @throws InputError for a blank line before the end or a row with
  ///   another number of fields than the header.
  bool Next();
  const std::vector<CsvTextField>& fields() const { return fields_; }

  /// `field` as a finite double (read as section 2 reads numbers: std::from_chars,
  /// an underflow as the nearest double, no missing values); `what` names it
  /// in messages ("a time in seconds").
  /// @throws InputError at the field for an empty, non-numeric, out-of-range
  ///   or infinite field.
  double Number(const CsvTextField& field, std::string_view what) const;

  /// Throws an InputError at the current line (line 1 before any) and `column`.
  [[noreturn]] void Fail(int64_t column, std::string message) const;

 private:
  int64_t EndColumn() const;

  std::string file_;
  std::string_view header_;
  size_t count_ = 0;
  TextLines lines_;
  std::vector<CsvTextField> fields_;
};

}  // namespace apprentice::io
