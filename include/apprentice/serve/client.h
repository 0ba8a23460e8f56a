// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A blocking WebSocket client of `apprentice serve` (the tests' and a replay
/// client's side of protocol.h), with Beast behind the pimpl.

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

  /// Sends one text message. @throws IoError when the connection is gone.
  void Send(const std::string& text);
  /// The next server message, or nullopt when the server closed the
  /// connection or nothing came within `timeout`.
  std::optional<std::string> Receive(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  /// Sends a close frame and waits (briefly) for the server's.
  void Close();
  /// True once the server closed the connection (Receive returned nullopt
  /// for that reason).
  bool closed() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::serve
