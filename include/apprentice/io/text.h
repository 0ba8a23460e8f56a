// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Text-level checks shared by every reader: encoding and positions.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace apprentice::io {

/// A blank: a space or a tab (never a line end).
bool IsBlank(char c);

/// True when `line` holds only blanks (or nothing).
bool IsBlankLine(std::string_view line);

/// `text` without its leading and trailing blanks.
std::string_view TrimBlanks(std::string_view text);

/// The text cursor of every reader: the lines of `text` from byte `start`
/// (after CheckUtf8Text's BOM), each without its line end ("\n" or "\r\n");
/// a final line end does not start another line.
class TextLines {
 public:
  explicit TextLines(std::string_view text, size_t start = 0) : text_(text), pos_(start) {}

  /// Moves to the next line; false (and no move) after the last one.
  bool Next();
  /// The current line, without its line end.
  std::string_view line() const { return line_; }
  /// 1-based number of the current line (0 before the first Next()).
  int64_t number() const { return number_; }
  /// Byte offset just after the current line's end.
  size_t position() const { return pos_; }
  /// True when nothing but blanks and line ends follows the current line.
  bool RestIsBlank() const;

 private:
  std::string_view text_;
  size_t pos_ = 0;
  std::string_view line_;
  int64_t number_ = 0;
};

/// The result of ParseDouble.
struct ParsedDouble {
  double value = 0;
  /// std::errc() when read, std::errc::invalid_argument when no number
  /// starts the text, std::errc::result_out_of_range for a magnitude above
  /// the largest double.
  std::errc ec = std::errc();
  /// Bytes of the text the number spans (its end, for a caller that reads
  /// on), and whether that is the whole text.
  size_t size = 0;
  bool whole = false;
  /// True when the magnitude was below the smallest double and `value` is
  /// the nearest double (0 or a subnormal), as strtod gives it.
  bool underflow = false;
};

/// Reads a number at the start of `text` as std::from_chars does
/// (chars_format::general: no leading '+', no blanks; "inf" and "nan" read
/// as such), with an underflow read as the nearest double (docs/formats.md
/// section 2). The one number parser of the readers.
ParsedDouble ParseDouble(std::string_view text);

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
