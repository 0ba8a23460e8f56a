// SPDX-License-Identifier: Apache-2.0
#pragma once

// The line source of the live commands (`pbd live`, `assist live`): stdin or
// one accepted TCP connection on 127.0.0.1, split into lines by the bounded
// pbd::LiveLineReader (a line longer than APPRENTICE_MAX_LINE_MIB or a NUL
// byte is refused as soon as it is seen, so memory stays bounded).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "apprentice/pbd/live_input.h"

namespace apprentice::cli {

class LineSource {
 public:
  static LineSource Stdin();
  /// Listens on 127.0.0.1:port (localhost only) and accepts one connection.
  /// @throws IoError when the port cannot be listened on.
  static LineSource Tcp(int port);

  LineSource(LineSource&& o) noexcept;
  LineSource& operator=(LineSource&&) = delete;
  ~LineSource();

  const std::string& name() const { return name_; }
  /// 1-based number of the line Next() returned last.
  int64_t number() const { return lines_->number(); }

  /// The next line without its end, or nullopt at the end of input.
  std::optional<std::string> Next() { return lines_->Next(); }

 private:
  LineSource(int fd, std::string name);

  int fd_;
  std::string name_;
  std::unique_ptr<pbd::LiveLineReader> lines_;
};

}  // namespace apprentice::cli
