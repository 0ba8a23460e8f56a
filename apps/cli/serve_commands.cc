// SPDX-License-Identifier: Apache-2.0
// `apprentice serve`: the options of serve::Server and its run until SIGTERM
// (docs/serve.md). The server, its protocol and its sessions are the
// library's serve module; this file only parses options and prints the ports.

#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "apprentice/serve/server.h"
#include "context.h"

namespace apprentice::cli {

void AddServeCommand(CLI::App& app, Context& context) {
  struct Options {
    std::string models;
    serve::ServerOptions server;
    int tcp_port = -1;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "serve", "Serve live recognition to many streams over WebSocket and TCP, with a dashboard");
  cmd->footer(R"(Loads whatever DIR holds once -- the trained objects of an information system
(pbd train), every primitive-tree model file DIR/NAME.json (assist learn) and every
svm-hmm-recognizer model file (recognize fit) -- and serves one session per stream: WebSocket
clients at ws://BIND:PORT/ws?object=NAME, /ws?predictor=NAME or /ws?recognizer=NAME (or naming
it in a first hello message), read-only watchers at /ws/watch?session=ID and
/ws/watch, and GET /health, /metrics (Prometheus), /sessions (JSON) and the dashboard at /.
With --tcp-port, a second listener reads pbd live's CSV lines (a first line "# object=NAME", else
--tcp-object) and answers with the same JSON messages, one per line. The messages are those
of docs/schemas/serve-message-v1.schema.json. Prints "listening http=ADDR:PORT tcp=ADDR:PORT"
once the ports are bound (port 0 = an ephemeral port; "tcp=-" without --tcp-port). A client
reading too slowly is told (a backpressure message at half of --queue) and dropped alone at
--queue; a client silent for --idle-timeout seconds is closed; each session's plan so far is
written to --plans on any end of the session. A DIR holding nothing to serve exits 3. SIGTERM or SIGINT: every session is finished,
its plan written, and the server exits 0. The global --threads sets the I/O and decoder
threads (default 2).

Examples:
  apprentice serve --models pbd-data --port 8080 --tcp-port 5005 --plans plans
  apprentice serve --models pbd-data --port 0 --queue 64 --idle-timeout 10)");
  cmd->add_option("--models", o->models,
                  "Models folder: a trained information system and/or primitive-tree files")
      ->required();
  cmd->add_option("--port", o->server.port, "HTTP + WebSocket port (0 = ephemeral)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--tcp-port", o->tcp_port,
                  "Also listen for pbd live's CSV lines on this port (0 = ephemeral)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--bind", o->server.bind, "Address of both listeners")->capture_default_str();
  cmd->add_option("--plans", o->server.plans,
                  "Write each session's plan here on any end of the session (created)");
  cmd->add_option("--queue", o->server.queue, "Output messages queued per client at most")
      ->check(CLI::Range(int64_t{2}, int64_t{1} << 20))
      ->capture_default_str();
  cmd->add_option("--idle-timeout", o->server.idle_timeout_s,
                  "Seconds without a complete message before a client is closed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--read-timeout", o->server.read_timeout_s,
                  "Seconds for an HTTP request or a WebSocket handshake")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-message-bytes", o->server.max_message_bytes,
                  "Largest WebSocket message and HTTP request header")
      ->check(CLI::Range(int64_t{256}, int64_t{1} << 30))
      ->capture_default_str();
  cmd->add_option("--max-line-bytes", o->server.max_line_bytes, "Largest TCP line")
      ->check(CLI::Range(int64_t{256}, int64_t{1} << 30))
      ->capture_default_str();
  cmd->add_option("--max-sessions", o->server.max_sessions, "Sessions at once")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 20))
      ->capture_default_str();
  cmd->add_option("--recognizer-lag", o->server.recognizer_lag,
                  "Frames of look-ahead of a recognizer session's fixed-lag Viterbi (0 = decide "
                  "at once)")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 20))
      ->capture_default_str();
  cmd->add_option("--tcp-object", o->server.tcp_object,
                  "Object of the TCP sessions whose first line names none");
  cmd->callback([&context, o] {
    if (o->tcp_port >= 0) o->server.tcp_port = o->tcp_port;
    if (context.threads > 0) o->server.threads = std::min(context.threads, 64);
    auto models = std::make_shared<const serve::ModelRegistry>(o->models, context.reporter);
    auto predictors = std::make_shared<const serve::PredictorRegistry>(o->models);
    auto recognizers = std::make_shared<const serve::RecognizerRegistry>(o->models);
    serve::RequireServable(o->models, *models, *predictors, recognizers.get());
    o->server.predictors = std::move(predictors);
    o->server.recognizers = std::move(recognizers);
    serve::Server server(models, o->server);
    server.Start();
    server.RunUntilSignal([&] {
      fmt::print("listening http={}:{} tcp={}\n", o->server.bind, server.port(),
                 o->server.tcp_port ? fmt::format("{}:{}", o->server.bind, server.tcp_port())
                                    : std::string("-"));
      std::fflush(stdout);
    });
    if (!context.quiet) {
      fmt::print(stderr, "stopped: {} frames in, {} not decoded\n", server.metrics().frames_in(),
                 server.metrics().frames_dropped());
    }
  });
}

}  // namespace apprentice::cli
