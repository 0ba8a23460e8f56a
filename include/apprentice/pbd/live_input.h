// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The input format of `apprentice pbd live`: one glove + tracker frame per
/// CSV line (the `pbd live` help; docs/pbd.md section 5), read from a byte source in
/// chunks with a bounded line length. In the library, not the CLI, so that
/// the CLI and the fuzz target (tests/fuzz/live_frame_fuzz.cc) share it.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "apprentice/primitives/live_streams.h"

namespace apprentice::pbd {

/// Fields per line, and the header that names them.
inline constexpr int kLiveFields = 18;
inline constexpr std::string_view kLiveHeader =
    "time,bend_thumb,bend_index,bend_middle,bend_ring,bend_little,press_thumb,press_index,"
    "press_middle,press_ring,press_little,pos_x,pos_y,pos_z,quat_w,quat_x,quat_y,quat_z";

/// One CSV line (without its "\n"; a trailing "\r" is dropped) -> a frame. An
/// empty field (or "nan") is a missing value; the time may not be missing.
/// @throws InputError at source:number:column for a field that is not a
///   finite number, an empty time, or a count of fields other than
///   kLiveFields.
primitives::RawFrame ParseLiveFrame(std::string_view line, const std::string& source,
                                    int64_t number);

/// Splits a byte stream into lines, reading it in chunks: `read` fills up to
/// `size` bytes and returns how many (0 at the end of input). A line longer
/// than `max_line_bytes` or holding a NUL byte is refused as soon as it is
/// seen, so a hostile stream cannot grow the buffer without bound.
class LiveLineReader {
 public:
  using ReadFunction = std::function<size_t(char* data, size_t size)>;
  LiveLineReader(ReadFunction read, std::string source, uint64_t max_line_bytes);

  /// The next line without its "\n", or nullopt at the end of input (a last
  /// line without a line end counts).
  /// @throws InputError at source:line:column for a NUL byte or a line
  ///   longer than max_line_bytes.
  std::optional<std::string> Next();
  /// 1-based number of the line Next() returned last.
  int64_t number() const { return number_; }

 private:
  ReadFunction read_;
  std::string source_;
  uint64_t max_line_bytes_;
  std::string buffer_;
  size_t scanned_ = 0;  // bytes of buffer_ already searched for "\n" and NUL
  bool ended_ = false;
  int64_t number_ = 0;
};

}  // namespace apprentice::pbd
