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

namespace apprentice::io {

/// A parsed numeric CSV: its header and a row-major value matrix.
struct NumericTable {
  std::vector<std::string> header;
  FrameMatrix values;
  /// Timestamps when the first header field is `time` (then not in `values`
  /// nor in `header`).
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
/// @throws InputError with file:line:column and "expected …, found …" for:
///   non-UTF-8 text, a missing/empty/duplicate header name, a ragged row
///   (column = end of line for short rows, start of the first extra field
///   for long rows), a non-numeric or infinite field, a missing or
///   non-increasing time.
NumericTable ParseNumericCsv(std::string_view content, std::string_view file);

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

}  // namespace apprentice::io
