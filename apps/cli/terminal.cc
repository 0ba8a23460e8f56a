// SPDX-License-Identifier: Apache-2.0
#include "terminal.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include <fmt/format.h>

namespace apprentice::cli {

TerminalReporter::TerminalReporter(bool quiet)
    : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}

TerminalReporter::~TerminalReporter() { Clear(); }

void TerminalReporter::Clear() {
  if (drawn_) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    drawn_ = false;
  }
}

void TerminalReporter::Log(LogLevel level, std::string_view message) {
  if (quiet_ || level == LogLevel::kDebug) return;
  Clear();
  fmt::print(stderr, "{}{}\n", level == LogLevel::kWarning ? "warning: " : "", message);
}

void TerminalReporter::Progress(std::string_view task, int64_t done, int64_t total) {
  if (quiet_ || !tty_) return;
  const auto now = std::chrono::steady_clock::now();
  if (task != task_) {
    Clear();
    task_ = task;
    task_start_ = now;
  }
  if (done >= total) {
    Clear();
    return;
  }
  using std::chrono::milliseconds;
  if (now - task_start_ < milliseconds(500) || (drawn_ && now - last_draw_ < milliseconds(100)))
    return;
  const int width = 30;
  const int filled = total > 0 ? static_cast<int>(width * done / total) : 0;
  fmt::print(stderr, "\r\033[K{} [{}{}] {}/{}", task_,
             std::string(static_cast<size_t>(filled), '#'),
             std::string(static_cast<size_t>(width - filled), '.'), done, total);
  std::fflush(stderr);
  drawn_ = true;
  last_draw_ = now;
}

std::string FormatTable(const std::vector<std::string>& header,
                        const std::vector<std::vector<std::string>>& rows) {
  std::vector<size_t> widths(header.size());
  auto chars = [](const std::string& s) {
    return static_cast<size_t>(
        std::count_if(s.begin(), s.end(), [](char c) { return (c & 0xC0) != 0x80; }));
  };
  for (size_t c = 0; c < header.size(); ++c) widths[c] = chars(header[c]);
  for (const auto& r : rows) {
    for (size_t c = 0; c < r.size() && c < widths.size(); ++c)
      widths[c] = std::max(widths[c], chars(r[c]));
  }
  std::string out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t c = 0; c < widths.size(); ++c) {
      const std::string cell = c < cells.size() ? cells[c] : "";
      const std::string pad(widths[c] - chars(cell), ' ');
      if (c > 0) out += "  ";
      out += c == 0 ? cell + pad : pad + cell;
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    out += '\n';
  };
  line(header);
  for (const auto& r : rows) line(r);
  return out;
}

}  // namespace apprentice::cli
