// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Text-level checks shared by every reader: encoding and positions.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace apprentice::io {

/// 1-based line and character column of a byte offset.
struct TextPosition {
  int64_t line = 1;
  int64_t column = 1;
};

/// Checks that `content` is UTF-8 text and returns the offset just after a
/// UTF-8 byte-order mark (0 when there is none).
/// @throws InputError at the offending line and column for UTF-16/UTF-32
///   (by byte-order mark or NUL bytes) and for any invalid UTF-8 sequence.
size_t CheckUtf8Text(std::string_view content, std::string_view file);

/// Line and column (counted in UTF-8 characters; a tab is one) of byte
/// `offset` in `content`.
TextPosition PositionOf(std::string_view content, size_t offset);

/// Character column (1-based) of byte `offset` within `line`.
int64_t ColumnIn(std::string_view line, size_t offset);

/// One field of a CSV line: its text (unquoted, blanks around it dropped) and
/// the 1-based character column where it starts.
struct CsvTextField {
  std::string text;
  int64_t column = 1;
};

/// Splits one line (without its line end) at commas. A field may be
/// double-quoted, with "" for a quote inside; blanks around fields are dropped.
/// `what` names the fields in messages ("field", "header field").
/// @throws InputError at file:line:column for an unterminated quote or text
///   between a closing quote and the next comma.
std::vector<CsvTextField> SplitCsvLine(std::string_view line, std::string_view file,
                                       int64_t line_number, std::string_view what = "field");

/// `text` as one CSV field that SplitCsvLine reads back unchanged: quoted when it
/// holds a comma, a quote or a line end, or starts or ends with a blank.
std::string CsvField(std::string_view text);

}  // namespace apprentice::io
