// SPDX-License-Identifier: Apache-2.0
#pragma once

// Shared by the serve tests: a small trained information system (generated
// once per test binary), its process recordings as frames, the reference
// outputs of an offline Session, an in-process server on port 0, and plain
// POSIX socket clients (the hostile ones need raw bytes).

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "apprentice/primitives/live_streams.h"
#include "apprentice/serve/server.h"
#include "apprentice/serve/session.h"

namespace apprentice::serve::testing {

struct Recording {
  std::string id;
  std::vector<primitives::RawFrame> frames;
};

struct Fixture {
  std::string root;  // the information system
  std::shared_ptr<const ModelRegistry> models;
  std::vector<Recording> processes;  // bottle_big's, at least 9
};
/// Generated and trained on first use (about 2 s).
const Fixture& Data();

/// The messages of an offline Session over `frames` that a client must see
/// the same: "operation" and the final "plan".
std::vector<std::string> Reference(const Recording& r);
/// The same selection of a session's received messages.
std::vector<std::string> Decisions(const std::vector<std::string>& messages);
/// The "type" of a server message.
std::string TypeOf(const std::string& message);

/// The first message a new WebSocket client of `path` receives ("" if none):
/// the welcome or the refusal of a session named in the URL.
std::string FirstMessage(int port, const std::string& path);
/// The "field" of the error with which a session opened at `path` (a
/// predictor or recogniser URL) answers `frame` after its welcome ("" if
/// none, or no welcome came first).
std::string RefusedField(int port, const std::string& path, const std::string& frame);

/// A server on 127.0.0.1, ports 0, with short limits for tests.
ServerOptions TestOptions(const std::string& plans = {});

/// One frame of a recording as a pbd live CSV line.
std::string CsvLine(const primitives::RawFrame& f);

/// A blocking TCP socket; every call fails the test on error, never throws.
class RawSocket {
 public:
  explicit RawSocket(int port, int receive_buffer = 0);
  ~RawSocket();
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  /// Sends all; false once the peer has closed (EPIPE, ECONNRESET).
  bool Send(std::string_view data);
  void ShutdownSend();
  /// Everything until the peer closes or `timeout` passes.
  std::string ReadAll(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  /// True if the peer closed within `timeout` (reads and discards).
  bool ClosedWithin(std::chrono::milliseconds timeout);
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

/// One HTTP GET: the whole response (status line, headers, body).
std::string HttpGet(int port, const std::string& target);

/// Streams `r` over WebSocket (/ws?object=bottle_big) and returns every
/// message received until the server closes.
std::vector<std::string> StreamWs(int port, const Recording& r);
/// The same over the TCP line listener.
std::vector<std::string> StreamTcp(int port, const Recording& r);

/// Splits text into its lines.
std::vector<std::string> Lines(const std::string& text);

}  // namespace apprentice::serve::testing
