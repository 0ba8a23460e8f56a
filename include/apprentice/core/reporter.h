// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The injectable sink for the library's log messages and progress. The
/// library never prints: long-running functions take a `Reporter*` in their
/// options (nullptr = silent) and the front-end decides where output goes.

#include <cstdint>
#include <string_view>

namespace apprentice {

enum class LogLevel { kDebug, kInfo, kWarning };

/// Receives log lines and progress from library calls. Implementations must be
/// callable from the thread that made the library call; functions that run in
/// parallel report only from that thread.
class Reporter {
 public:
  virtual ~Reporter() = default;
  /// A human-readable message; no trailing newline.
  virtual void Log(LogLevel level, std::string_view message) = 0;
  /// `done` of `total` units of `task` are finished (total > 0).
  virtual void Progress(std::string_view task, int64_t done, int64_t total) = 0;
};

/// Null-safe helpers so that call sites stay one line.
inline void LogTo(Reporter* reporter, LogLevel level, std::string_view message) {
  if (reporter != nullptr) reporter->Log(level, message);
}
inline void ProgressTo(Reporter* reporter, std::string_view task, int64_t done, int64_t total) {
  if (reporter != nullptr) reporter->Progress(task, done, total);
}

}  // namespace apprentice
