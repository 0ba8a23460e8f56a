// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Text-level checks shared by every reader: encoding and positions.

#include <cstddef>
#include <cstdint>
#include <string_view>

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

}  // namespace apprentice::io
