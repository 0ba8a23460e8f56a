// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// `apprentice serve`'s server (docs/serve.md): HTTP + WebSocket on one port
/// (/ws, /ws/watch, /health, /metrics, /sessions, the dashboard's assets) and
/// an optional plain-TCP listener speaking `pbd live`'s CSV line protocol,
/// one serve::Session per stream. Boost.Beast / Asio stay behind the pimpl.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "apprentice/serve/metrics.h"
#include "apprentice/serve/predictor.h"
#include "apprentice/serve/recognizer.h"
#include "apprentice/serve/session.h"

namespace apprentice::serve {

/// Every limit with its default (docs/serve.md section 3).
struct ServerOptions {
  std::string bind = "127.0.0.1";
  /// HTTP + WebSocket port; 0 = ephemeral (Server::port() tells which).
  int port = 8080;
  /// The TCP line listener's port; nullopt = none, 0 = ephemeral.
  std::optional<int> tcp_port;
  /// Folder for the session plans ("" = none); created when missing.
  std::string plans;
  /// Output messages queued per client: a backpressure message at half,
  /// dropped (reason "slow") at the limit.
  int64_t queue = 256;
  /// Seconds without a complete message or line before a client is closed.
  double idle_timeout_s = 60;
  /// Seconds for an HTTP request or a WebSocket handshake to arrive whole.
  double read_timeout_s = 10;
  /// Largest WebSocket message and HTTP request header, bytes.
  int64_t max_message_bytes = 65536;
  /// Largest TCP line, bytes.
  int64_t max_line_bytes = 65536;
  /// Sessions at once.
  int64_t max_sessions = 256;
  /// Watchers (/ws/watch) at once.
  int64_t max_watchers = 64;
  /// The object of a TCP session whose first line names none ("" = required).
  std::string tcp_object;
  /// Threads running the I/O and the decoders.
  int threads = 2;
  /// The seed-004 predictors (/ws?predictor=NAME); null = none served.
  std::shared_ptr<const PredictorRegistry> predictors;
  /// The seed-001 recognisers (/ws?recognizer=NAME); null = none served.
  std::shared_ptr<const RecognizerRegistry> recognizers;
  /// Frames of look-ahead of a recogniser session's fixed-lag Viterbi (>= 0):
  /// a gesture is decided `lag` frames (plus the pipeline's latency) after
  /// its frame; 0 decides at once, and a lag longer than a stream gives the
  /// batch labels exactly.
  int64_t recognizer_lag = 30;
};

/// Refuses a models DIR that serves nothing: no trained object, no
/// predictor, no recogniser (docs/serve.md section 3).
/// @throws InputError naming `root`, what it expected, and what it found (the
///   first untrained object's load error, or the broken model files).
void RequireServable(const std::string& root, const ModelRegistry& models,
                     const PredictorRegistry& predictors,
                     const RecognizerRegistry* recognizers = nullptr);

/// @throws InvalidArgument naming the first bad option: a port outside
///   [0, 65535], a queue < 2, timeouts not finite and positive, byte limits
///   < 256, max_sessions or max_watchers < 1, threads outside [1, 64], a
///   recognizer_lag < 0.
void Validate(const ServerOptions& options);

class Server {
 public:
  /// @throws InvalidArgument for bad options.
  Server(std::shared_ptr<const ModelRegistry> models, ServerOptions options);
  /// Stops (as Stop) if still running.
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds the listeners and starts the threads.
  /// @throws IoError naming the address when a port cannot be bound, or
  ///   the plans folder cannot be created.
  void Start();
  /// The bound ports (after Start); tcp_port() is 0 without a TCP listener.
  int port() const;
  int tcp_port() const;
  /// Graceful shutdown: stops accepting, ends every session (reason
  /// "shutdown": decoded to the end, its final plan and end message sent,
  /// its plan file written), gives clients up to 2 s to read them, then
  /// closes everything and joins the threads. Idempotent.
  void Stop();
  /// Waits for SIGTERM or SIGINT (asio::signal_set, registered before
  /// `ready` is called), then Stop()s.
  void RunUntilSignal(const std::function<void()>& ready = {});

  const Metrics& metrics() const;
  /// The /sessions document: [{"session","object","variant","transport",
  /// "name","frames","operations","queued"}].
  std::string SessionsJson() const;

  /// The state behind the pimpl (defined in server.cc only).
  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace apprentice::serve
