// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/live_input.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/text.h"

namespace apprentice::pbd {

primitives::RawFrame ParseLiveFrame(std::string_view line, const std::string& source,
                                    int64_t number) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::vector<double> values;
  size_t begin = 0;
  size_t end = 0;
  int column = 1;
  for (;;) {
    end = std::min(line.find(',', begin), line.size());
    std::string_view field = line.substr(begin, end - begin);
    while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
    while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
    double v = std::numeric_limits<double>::quiet_NaN();
    if (!field.empty()) {
      auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
      // "nan" (as our CSV writer spells a missing value) is missing too.
      if (ec != std::errc() || ptr != field.data() + field.size() || std::isinf(v)) {
        ThrowInputError(
            Location{.file = source, .line = number, .column = io::ColumnIn(line, begin)},
            fmt::format("field {} is {}, expected a finite number or an empty field "
                        "(missing)",
                        column, QuoteFound(field)));
      }
    }
    if (column == 1 && std::isnan(v)) {
      ThrowInputError(Location{.file = source, .line = number, .column = 1},
                      "the time is empty, expected seconds");
    }
    values.push_back(v);
    // Past a frame's fields the rest is only counted, not stored.
    if (end == line.size() || values.size() == static_cast<size_t>(kLiveFields)) break;
    begin = end + 1;
    ++column;
  }
  const size_t fields =
      values.size() +
      static_cast<size_t>(std::count(line.begin() + static_cast<ptrdiff_t>(end), line.end(), ','));
  if (fields != static_cast<size_t>(kLiveFields)) {
    ThrowInputError(Location{.file = source, .line = number, .column = 1},
                    fmt::format("{} fields, expected {}: {}", fields, kLiveFields, kLiveHeader));
  }
  primitives::RawFrame f;
  f.time = values[0];
  for (size_t i = 0; i < 5; ++i) {
    f.bend[i] = values[1 + i];
    f.pressure[i] = values[6 + i];
  }
  for (size_t i = 0; i < 3; ++i) f.position[i] = values[11 + i];
  for (size_t i = 0; i < 4; ++i) f.quaternion[i] = values[14 + i];
  return f;
}

LiveLineReader::LiveLineReader(ReadFunction read, std::string source, uint64_t max_line_bytes)
    : read_(std::move(read)), source_(std::move(source)), max_line_bytes_(max_line_bytes) {}

std::optional<std::string> LiveLineReader::Next() {
  for (;;) {
    const size_t nl = buffer_.find('\n', scanned_);
    const size_t end = nl == std::string::npos ? buffer_.size() : nl;
    if (const size_t nul = buffer_.find('\0', scanned_); nul < end) {
      ThrowInputError(
          Location{.file = source_, .line = number_ + 1, .column = io::ColumnIn(buffer_, nul)},
          "NUL byte, expected UTF-8 text");
    }
    if (end > max_line_bytes_) {
      ThrowInputError(Location{.file = source_,
                               .line = number_ + 1,
                               .column = io::ColumnIn(buffer_, max_line_bytes_)},
                      fmt::format("line longer than {} bytes, the line limit (set {} to raise it)",
                                  max_line_bytes_, io::kMaxLineEnv));
    }
    if (nl != std::string::npos || (ended_ && !buffer_.empty())) {
      std::string line = buffer_.substr(0, end);
      buffer_.erase(0, nl == std::string::npos ? buffer_.size() : nl + 1);
      scanned_ = 0;
      ++number_;
      return line;
    }
    if (ended_) return std::nullopt;
    scanned_ = buffer_.size();
    char chunk[4096];
    const size_t n = read_(chunk, sizeof chunk);
    if (n == 0) {
      ended_ = true;
    } else {
      buffer_.append(chunk, n);
    }
  }
}

}  // namespace apprentice::pbd
