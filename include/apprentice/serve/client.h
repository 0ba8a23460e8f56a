// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A WebSocket client of `apprentice serve` (the tests' and a replay client's
/// side of protocol.h), with Beast behind the pimpl. Full duplex: a thread of
/// its own reads continuously into an inbox and writes the outbox, so that a
/// client sending fast never stops reading (the server drops a client that
/// does, docs/serve.md section 4).

#include <chrono>
#include <memory>
#include <optional>
#include <string>

namespace apprentice::serve {

class WsClient {
 public:
  /// Connects to ws://host:port`target` ("/ws?object=bottle_big").
  /// @throws IoError naming the address when the connection or the handshake fails.
  WsClient(const std::string& host, int port, const std::string& target);
  ~WsClient();
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  /// Queues one text message (waiting while 1024 are queued).
  /// @throws IoError when the connection is gone.
  void Send(const std::string& text);
  /// The next server message, or nullopt when the connection is closed and
  /// every message was received, or nothing came within `timeout` (the
  /// connection stays open).
  std::optional<std::string> Receive(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  /// Sends a close frame and waits (up to 2 s) for the connection to close.
  void Close();
  /// True once the connection is closed (by either side).
  bool closed() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::serve
