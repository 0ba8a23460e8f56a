// SPDX-License-Identifier: Apache-2.0
// The server of `apprentice serve` on Boost.Beast / Asio (docs/serve.md). Every
// connection runs on its own strand: its reads, writes, timers and its
// session's decoder never run concurrently, and connections never share
// mutable state except through Impl's mutex (the session list and the
// watcher subscriptions) and the atomic Metrics.

#include "apprentice/serve/server.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "apprentice/core/error.h"
#include "apprentice/io/assist_frames.h"
#include "apprentice/pbd/live_input.h"
#include "apprentice/serve/assets.h"

namespace apprentice::serve {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
// A connection's executor: the strand its socket was accepted on.
using Strand = asio::any_io_executor;
using Text = std::shared_ptr<const std::string>;

// How long a closing client may take to read what is queued for it.
constexpr auto kCloseGrace = std::chrono::seconds(2);

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

Text Share(std::string s) { return std::make_shared<const std::string>(std::move(s)); }

// What /sessions shows of one session; the counters are written on the
// session's strand and read by /sessions.
struct SessionStats {
  // kind: "object" (a pbd session), "predictor" or "recognizer"; object: the
  // object's, the predictor's or the recogniser's name.
  std::string id, kind, object, variant, transport, name;
  std::string welcome;  // sent first to a new watcher
  std::atomic<int64_t> frames{0}, operations{0}, queued{0};
};

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// A query value: "%41" -> "A", "+" -> " "; a malformed escape stays as it is.
std::string PercentDecoded(std::string_view s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      const int hi = HexDigit(s[i + 1]);
      const int lo = HexDigit(s[i + 2]);
      if (hi >= 0 && lo >= 0) {
        out += static_cast<char>(hi * 16 + lo);
        i += 2;
        continue;
      }
    }
    out += s[i] == '+' ? ' ' : s[i];
  }
  return out;
}

// "/ws?object=a&variant=b" -> path "/ws", parameters {object: a, variant: b}.
struct Target {
  std::string path;
  std::map<std::string, std::string> query;
};

Target ParseTarget(std::string_view target) {
  Target t;
  const size_t q = target.find('?');
  t.path = std::string(target.substr(0, q));
  if (q == std::string_view::npos) return t;
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const size_t amp = std::min(rest.find('&'), rest.size());
    const std::string_view pair = rest.substr(0, amp);
    const size_t eq = pair.find('=');
    if (eq != std::string_view::npos) {
      t.query[PercentDecoded(pair.substr(0, eq))] = PercentDecoded(pair.substr(eq + 1));
    }
    rest.remove_prefix(std::min(amp + 1, rest.size()));
  }
  return t;
}

}  // namespace

class Connection;
class SessionDriver;
class Watcher;

struct Server::Impl {
  Impl(std::shared_ptr<const ModelRegistry> m, ServerOptions o)
      : models(std::move(m)), options(std::move(o)) {}

  // Registers a session (false past max_sessions or while stopping).
  std::shared_ptr<SessionStats> AddSession(const std::string& kind, const std::string& object,
                                           const std::string& variant, const std::string& transport,
                                           const std::string& name);
  void RemoveSession(const std::string& id, const std::string& end_message);
  void ToWatchers(const std::string& session, const Text& message);
  void ToLobby(const Text& message);
  // Subscribes a watcher; false for an unknown session or past max_watchers.
  bool AddWatcher(const std::shared_ptr<Watcher>& w, const std::string& session,
                  std::string& welcome);
  void RemoveWatcher();
  void Track(const std::shared_ptr<Connection>& c);
  std::string SessionsJson();
  void AcceptHttp();
  void AcceptTcp();

  std::shared_ptr<const ModelRegistry> models;
  ServerOptions options;
  Metrics metrics;
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<SessionStats>> sessions;
  std::map<std::string, std::vector<std::weak_ptr<Watcher>>> session_watchers;
  std::vector<std::weak_ptr<Watcher>> lobby;
  std::vector<std::weak_ptr<Connection>> connections;
  int64_t watchers = 0;
  int64_t next_session = 0;
  bool stopping = false;
  bool started = false;
  bool stopped = false;
  int port = 0;
  int tcp_port = 0;
  std::vector<std::thread> threads;
  // Declared after everything the connections touch, so that it is destroyed
  // first: its pending handlers own the connections.
  asio::io_context ioc;
  std::optional<asio::strand<asio::io_context::executor_type>> accept_strand;
  std::optional<tcp::acceptor> http_acceptor, tcp_acceptor;
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work;
};

// ---------------------------------------------------------------------------
// A connection with a bounded output queue (the back-pressure of
// docs/serve.md section 4) and an idle deadline. All members run on strand_.

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(Server::Impl& server, Strand strand)
      : server_(server), strand_(std::move(strand)), idle_(strand_), grace_(strand_) {
    server_.metrics.ConnectionAccepted();
  }
  virtual ~Connection() { server_.metrics.QueueDelta(-static_cast<int64_t>(queue_.size())); }

  const Strand& strand() const { return strand_; }
  /// The server is stopping: the session ends (reason "shutdown") and the
  /// connection closes once its last messages are written.
  virtual void Shutdown();

  void Send(Text message) {
    if (closed_) return;
    const int64_t limit = server_.options.queue;
    if (static_cast<int64_t>(queue_.size()) >= limit) {
      closed_ = true;  // nothing more is queued while it is dropped
      server_.metrics.SlowClientDropped();
      OnSlow();
      Close();
      return;
    }
    Push(std::move(message));
    if (!warned_ && static_cast<int64_t>(queue_.size()) >= limit / 2) {
      warned_ = true;
      Push(Share(Format(Backpressure{static_cast<int64_t>(queue_.size()) + 1, limit})));
    }
    if (!writing_ && !held_) WriteNext();
  }

 protected:
  /// Until Release(), messages are queued but not written: a watcher
  /// subscribes before its WebSocket handshake is answered (so that no event
  /// after the client's connect is missed), and nothing may be written to the
  /// stream before the handshake is done.
  void Hold() { held_ = true; }
  void Release() {
    held_ = false;
    if (!writing_ && !queue_.empty()) WriteNext();
  }

  virtual void Write(const std::string& message) = 0;  // one async write, then Written()
  virtual void CloseTransport() = 0;                   // immediate
  virtual void CloseGracefully() = 0;                  // after the queue is flushed
  // Dropped as slow / idle for the idle timeout / the queue's depth changed:
  // the session's end and its /sessions figure (nothing without a session).
  virtual void OnSlow();
  virtual void OnIdle();
  /// Whether the client's bytes wait in the socket, not read yet.
  virtual bool InputWaiting() = 0;
  virtual void OnQueue(int64_t depth);
  /// Reading was paused (Paused()) and the queue has drained: read again.
  virtual void Resume() {}

  /// Flow control: a client whose queue is half full is not read until it
  /// drains to a quarter, so that a client that reads at all is slowed down
  /// rather than dropped; one that stays paused for the idle timeout is
  /// dropped as slow.
  bool Paused() {
    if (!paused_ && static_cast<int64_t>(queue_.size()) >= server_.options.queue / 2) {
      paused_ = true;
    }
    return paused_;
  }

  void Written(beast::error_code ec) {
    if (!queue_.empty()) {
      queue_.pop_front();
      server_.metrics.QueueDelta(-1);
      OnQueue(static_cast<int64_t>(queue_.size()));
    }
    writing_ = false;
    if (ec) {
      Close();
      return;
    }
    if (!queue_.empty()) {
      WriteNext();
    } else if (close_after_flush_ && !closed_) {
      closed_ = true;
      CloseGracefully();
    }
    if (static_cast<int64_t>(queue_.size()) < server_.options.queue / 4) {
      warned_ = false;
      // Resume may queue messages: writing_ tells Send that a write is on.
      if (paused_ && !closing()) {
        paused_ = false;
        Resume();
      }
    }
  }

  /// Closes once what is queued is written (at most kCloseGrace later).
  void CloseAfterFlush() {
    if (close_after_flush_) return;
    close_after_flush_ = true;
    grace_.expires_after(kCloseGrace);
    grace_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (!ec) self->Close();
    });
    if (!writing_ && queue_.empty() && !closed_) {
      closed_ = true;
      CloseGracefully();
    }
  }

  void Close() {
    closed_ = true;
    if (transport_closed_) return;
    transport_closed_ = true;
    idle_.cancel();
    grace_.cancel();
    CloseTransport();
  }

  /// A complete message or line arrived: the idle deadline starts again.
  void Touch() { deadline_ = Clock::now() + Seconds(server_.options.idle_timeout_s); }
  void StartIdleTimer() {
    Touch();
    WaitIdle();
  }

  bool closing() const { return closed_ || close_after_flush_; }

  Server::Impl& server_;
  Strand strand_;
  SessionDriver* session_ = nullptr;  // the stream's session; null for a watcher

 private:
  void Push(Text m) {
    queue_.push_back(std::move(m));
    server_.metrics.MessageOut();
    server_.metrics.QueueDelta(1);
    OnQueue(static_cast<int64_t>(queue_.size()));
  }
  void WriteNext() {
    writing_ = true;
    Write(*queue_.front());
  }
  void WaitIdle() {
    idle_.expires_at(deadline_);
    idle_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || self->transport_closed_) return;
      if (Clock::now() >= self->deadline_) {
        if (self->closing()) return;
        if (self->paused_) {
          // Not reading for the whole idle timeout: a slow consumer.
          self->closed_ = true;
          self->server_.metrics.SlowClientDropped();
          self->OnSlow();
          self->Close();
        } else if (self->InputWaiting()) {
          // Bytes sit unread in the socket: the client is not idle, this
          // process was too busy to read them (a loaded machine) -- reading
          // them decides, not the clock.
          self->Touch();
          self->WaitIdle();
        } else {
          self->OnIdle();
        }
      } else {
        self->WaitIdle();
      }
    });
  }

  asio::steady_timer idle_, grace_;
  Clock::time_point deadline_;
  std::deque<Text> queue_;
  bool writing_ = false;
  bool held_ = false;
  bool warned_ = false;
  bool close_after_flush_ = false;
  bool closed_ = false;
  bool transport_closed_ = false;
  bool paused_ = false;
};

// ---------------------------------------------------------------------------
// One stream's session on a connection: the decoder, its plan file, and the
// copies of its messages to watchers.

class SessionDriver {
 public:
  SessionDriver(Server::Impl& server, Connection& out, std::string transport)
      : server_(server), out_(out), transport_(std::move(transport)) {}

  bool started() const { return session_ != nullptr || feed_ != nullptr; }
  /// A predictor or recogniser session: it reads assist frames.
  bool assisting() const { return feed_ != nullptr; }
  size_t channels() const { return feed_ ? feed_->channels() : 0; }
  const std::vector<std::string>& channel_names() const { return feed_->channel_names(); }
  bool ended() const { return ended_; }
  const std::shared_ptr<SessionStats>& stats() const { return stats_; }

  /// Starts the session; false (with an error message sent) for an unknown
  /// object or variant, or past max_sessions.
  bool Start(const std::string& object, const std::string& variant, const std::string& name,
             int64_t line) {
    std::shared_ptr<const ObjectModels> models;
    try {
      models = server_.models->Find(object);
    } catch (const InvalidArgument& e) {
      Refuse(MessageError{line, "/object", "an object the server serves", e.what()});
      return false;
    }
    stats_ = server_.AddSession("object", object, variant, transport_, name);
    if (!stats_) {
      Refuse(MessageError{line, "", "a free session",
                          fmt::format("the limit of {} sessions reached (--max-sessions)",
                                      server_.options.max_sessions)});
      return false;
    }
    try {
      session_ = std::make_unique<Session>(stats_->id, models, variant);
    } catch (const InvalidArgument& e) {
      server_.RemoveSession(stats_->id, "");
      stats_.reset();
      Refuse(MessageError{line, "/variant", "a variant of the object", e.what()});
      return false;
    }
    const std::string welcome = Format(session_->welcome(server_.options.queue));
    {
      std::lock_guard lock(server_.mutex);
      stats_->welcome = welcome;
    }
    server_.metrics.SessionStarted();
    out_.Send(Share(welcome));
    server_.ToLobby(Share(Format(SessionStart{stats_->id, object, variant, transport_})));
    return true;
  }

  /// Starts a seed-004 predictor session (`kind` "predictor") or a seed-001
  /// recogniser session ("recognizer") of the model `model`; false (with an
  /// error message sent) for an unknown model or past max_sessions.
  bool StartAssist(const std::string& kind, const std::string& model, const std::string& name,
                   int64_t line) {
    std::shared_ptr<const PredictorModel> predictor;
    std::shared_ptr<const RecognizerModel> recognizer;
    try {
      if (kind == "predictor") {
        if (!server_.options.predictors) {
          throw InvalidArgument("no predictor is served (DIR holds no primitive-tree file)");
        }
        predictor = server_.options.predictors->Find(model);
      } else {
        if (!server_.options.recognizers) {
          throw InvalidArgument("no recognizer is served (DIR holds no svm-hmm-recognizer file)");
        }
        recognizer = server_.options.recognizers->Find(model);
      }
    } catch (const InvalidArgument& e) {
      Refuse(MessageError{line, "/" + kind, fmt::format("a {} the server serves", kind), e.what()});
      return false;
    }
    stats_ = server_.AddSession(kind, model, "", transport_, name);
    if (!stats_) {
      Refuse(MessageError{line, "", "a free session",
                          fmt::format("the limit of {} sessions reached (--max-sessions)",
                                      server_.options.max_sessions)});
      return false;
    }
    std::string welcome;
    if (predictor) {
      feed_ = std::make_unique<PredictorSession>(stats_->id, predictor);
      welcome =
          Format(PredictorWelcome{stats_->id, model, predictor->model.channels,
                                  predictor->model.options.predict.horizon, server_.options.queue});
    } else {
      auto r = std::make_unique<RecognizerSession>(stats_->id, recognizer,
                                                   server_.options.recognizer_lag);
      welcome = Format(RecognizerWelcome{
          stats_->id, model, recognizer->recognizer.level(), recognizer->channels,
          recognizer->recognizer.labels().names(), r->latency(), server_.options.queue});
      feed_ = std::move(r);
    }
    {
      std::lock_guard lock(server_.mutex);
      stats_->welcome = welcome;
    }
    server_.metrics.SessionStarted();
    out_.Send(Share(welcome));
    server_.ToLobby(Share(Format(SessionStart{stats_->id, model, "", transport_})));
    return true;
  }

  void Refuse(const MessageError& e) {
    server_.metrics.ClientError();
    Publish(Format(e));
  }

  void Predict(const AssistFrame& frame, int64_t line, Clock::time_point arrived) {
    if (ended_) {
      server_.metrics.FrameDropped();
      return;
    }
    out_buffer_.clear();
    if (!feed_->Push(frame, line, out_buffer_)) {
      server_.metrics.FrameDropped();
      server_.metrics.ClientError();
    }
    for (std::string& m : out_buffer_) Publish(std::move(m));
    stats_->frames = feed_->frames();
    server_.metrics.ObserveLatency(std::chrono::duration<double>(Clock::now() - arrived).count());
  }

  void Frame(const primitives::RawFrame& frame, int64_t line, Clock::time_point arrived) {
    if (ended_) {
      server_.metrics.FrameDropped();
      return;
    }
    out_buffer_.clear();
    if (!session_->Push(frame, line, out_buffer_)) {
      server_.metrics.FrameDropped();
      server_.metrics.ClientError();
    }
    for (std::string& m : out_buffer_) Publish(std::move(m));
    stats_->frames = session_->frames();
    stats_->operations = session_->operations();
    server_.metrics.ObserveLatency(std::chrono::duration<double>(Clock::now() - arrived).count());
  }

  /// Ends the session (once): decodes to the end, writes the plan file,
  /// sends the final messages (to the client only when `tell_client`) and
  /// the end to watchers.
  void End(const std::string& reason, bool tell_client, std::optional<double> end_s = {}) {
    if (!started() || ended_) return;
    ended_ = true;
    tell_client_ = tell_client;
    if (feed_) {
      // A predictor or recogniser session has no plan: its end is its last
      // messages (a recogniser's undecided gestures) and the frame count.
      out_buffer_.clear();
      feed_->Finish(out_buffer_);
      for (std::string& m : out_buffer_) Publish(std::move(m));
      const SessionEnd end{feed_->id(), reason, feed_->frames(), ""};
      Publish(Format(end));
      server_.RemoveSession(feed_->id(), FormatSessionEnd(end));
      server_.metrics.SessionEnded();
      return;
    }
    out_buffer_.clear();
    std::optional<pbd::ActionPlan> plan;
    try {
      plan = session_->Finish(end_s, out_buffer_);
    } catch (const Error& e) {
      out_buffer_.push_back(
          Format(MessageError{0, "", "a stream the decoder can finish", e.what()}));
    }
    for (std::string& m : out_buffer_) Publish(std::move(m));
    SessionEnd end{session_->id(), reason, session_->frames(), ""};
    if (plan && !server_.options.plans.empty()) {
      const std::string name = PlanFileName(session_->id(), session_->models().name);
      try {
        pbd::WriteActionPlan((std::filesystem::path(server_.options.plans) / name).string(), *plan);
        end.plan_file = name;
      } catch (const Error& e) {
        Publish(Format(MessageError{0, "", "a plan file written", e.what()}));
      }
    }
    const std::string message = Format(end);
    Publish(message);
    server_.RemoveSession(session_->id(), FormatSessionEnd(end));
    server_.metrics.SessionEnded();
  }

 private:
  void Publish(std::string message) {
    Text t = Share(std::move(message));
    if (tell_client_) out_.Send(t);
    if (stats_) server_.ToWatchers(stats_->id, t);
  }

  Server::Impl& server_;
  Connection& out_;
  std::string transport_;
  std::unique_ptr<Session> session_;
  std::unique_ptr<FrameSession> feed_;
  std::shared_ptr<SessionStats> stats_;
  std::vector<std::string> out_buffer_;
  bool ended_ = false;
  bool tell_client_ = true;
};

void Connection::Shutdown() {
  if (session_ && session_->started()) session_->End("shutdown", true);
  CloseAfterFlush();
}
void Connection::OnSlow() {
  if (session_) session_->End("slow", false);
}
void Connection::OnIdle() {
  if (session_) session_->End("idle", true);
  CloseAfterFlush();
}
void Connection::OnQueue(int64_t depth) {
  if (session_ && session_->stats()) session_->stats()->queued = depth;
}

// ---------------------------------------------------------------------------
// WebSocket connections: a stream client or a watcher.

class WsConnection : public Connection {
 public:
  WsConnection(Server::Impl& server, beast::tcp_stream stream)
      : Connection(server, stream.get_executor()), ws_(std::move(stream)) {}

  void Accept(http::request<http::string_body> request) {
    ws_.set_option(websocket::stream_base::timeout{
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            Seconds(server_.options.read_timeout_s)),
        websocket::stream_base::none(), false});
    ws_.read_message_max(static_cast<size_t>(server_.options.max_message_bytes));
    ws_.text(true);
    BeforeAccept();
    ws_.async_accept(request, [self = Self()](beast::error_code ec) {
      if (ec) {
        self->Close();
        return;
      }
      self->Opened();
      self->Read();
    });
  }

 protected:
  std::shared_ptr<WsConnection> Self() {
    return std::static_pointer_cast<WsConnection>(shared_from_this());
  }
  /// On the connection's strand, before the handshake is answered.
  virtual void BeforeAccept() {}
  virtual void Opened() = 0;
  virtual void OnMessage(std::string text, Clock::time_point arrived) = 0;
  /// The client closed, reset, or broke a limit (`too_big`).
  virtual void OnDisconnected(bool too_big) = 0;

  void Write(const std::string& message) override {
    ws_.async_write(asio::buffer(message),
                    [self = Self()](beast::error_code ec, size_t) { self->Written(ec); });
  }
  void CloseTransport() override {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).close();
  }
  bool InputWaiting() override {
    beast::error_code ec;
    return beast::get_lowest_layer(ws_).socket().available(ec) > 0 && !ec;
  }
  void CloseGracefully() override {
    ws_.async_close(websocket::close_code::normal,
                    [self = Self()](beast::error_code) { self->Close(); });
  }

 private:
  void Read() {
    ws_.async_read(buffer_, [self = Self()](beast::error_code ec, size_t) {
      if (ec) {
        self->OnDisconnected(ec == websocket::error::message_too_big);
        self->Close();
        return;
      }
      std::string text = beast::buffers_to_string(self->buffer_.data());
      self->buffer_.consume(self->buffer_.size());
      self->OnMessage(std::move(text), Clock::now());
      if (!self->Paused()) self->Read();
    });
  }
  void Resume() override { Read(); }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
};

class WsStream : public WsConnection {
 public:
  WsStream(Server::Impl& server, beast::tcp_stream stream, Target target)
      : WsConnection(server, std::move(stream)),
        target_(std::move(target)),
        driver_(server, *this, "ws") {
    session_ = &driver_;
  }

 protected:
  void Opened() override {
    StartIdleTimer();
    const auto object = target_.query.find("object");
    const auto predictor = target_.query.find("predictor");
    const auto recognizer = target_.query.find("recognizer");
    const int named = static_cast<int>(object != target_.query.end()) +
                      static_cast<int>(predictor != target_.query.end()) +
                      static_cast<int>(recognizer != target_.query.end());
    if (named > 1) {
      driver_.Refuse({0, "", "one of an object, a predictor or a recognizer in the URL",
                      fmt::format("{} of them", named)});
    } else if (predictor != target_.query.end()) {
      driver_.StartAssist("predictor", predictor->second, "", 0);
    } else if (recognizer != target_.query.end()) {
      driver_.StartAssist("recognizer", recognizer->second, "", 0);
    } else if (object != target_.query.end()) {
      const auto variant = target_.query.find("variant");
      driver_.Start(object->second, variant == target_.query.end() ? "" : variant->second, "", 0);
    }
  }

  void OnMessage(std::string text, Clock::time_point arrived) override {
    if (closing()) return;
    Touch();
    ++line_;
    if (driver_.assisting()) {
      AssistInput(text, arrived);
      return;
    }
    ClientMessage m = ParseClientMessage(text, line_);
    if (auto* e = std::get_if<MessageError>(&m)) {
      // A message that looks like a frame counts as a frame not decoded.
      if (text.find("\"frame\"") != std::string::npos) {
        server_.metrics.FrameIn();
        server_.metrics.FrameDropped();
      }
      driver_.Refuse(*e);
    } else if (auto* h = std::get_if<Hello>(&m)) {
      if (driver_.started()) {
        driver_.Refuse({line_, "/type", "a frame or an end (the session has started)", "hello"});
        return;
      }
      if (!h->predictor.empty() || !h->recognizer.empty() ||
          target_.query.count("predictor") != 0 || target_.query.count("recognizer") != 0) {
        HelloAssist(*h);
        return;
      }
      const auto url = target_.query.find("object");
      std::string object = h->object;
      if (url != target_.query.end()) {
        if (!object.empty() && object != url->second) {
          driver_.Refuse({line_, "/object", fmt::format("the URL's object \"{}\"", url->second),
                          QuoteFound(object)});
          return;
        }
        object = url->second;
      }
      if (object.empty()) {
        driver_.Refuse({line_, "/object", "the object's name", "nothing"});
        return;
      }
      driver_.Start(object, h->variant, h->name, line_);
    } else if (auto* f = std::get_if<Frame>(&m)) {
      server_.metrics.FrameIn();
      if (!driver_.started()) {
        server_.metrics.FrameDropped();
        driver_.Refuse(
            {line_, "/type", "a hello naming the object first (or /ws?object=NAME)", "a frame"});
        return;
      }
      driver_.Frame(f->frame, line_, arrived);
    } else if (auto* end = std::get_if<End>(&m)) {
      driver_.End("client", true, end->end_s);
      CloseAfterFlush();
    }
  }

  void OnDisconnected(bool too_big) override { driver_.End(too_big ? "error" : "client", false); }

 private:
  // A started predictor or recogniser session reads assist frames (protocol.h).
  void AssistInput(const std::string& text, Clock::time_point arrived) {
    const AssistMessage m = ParseAssistMessage(text, line_, driver_.channels());
    if (const auto* e = std::get_if<MessageError>(&m)) {
      if (text.find("\"frame\"") != std::string::npos) {
        server_.metrics.FrameIn();
        server_.metrics.FrameDropped();
      }
      driver_.Refuse(*e);
    } else if (const auto* f = std::get_if<AssistFrame>(&m)) {
      server_.metrics.FrameIn();
      driver_.Predict(*f, line_, arrived);
    } else {
      driver_.End("client", true);
      CloseAfterFlush();
    }
  }

  void HelloAssist(const Hello& h) {
    if (!h.object.empty()) {
      driver_.Refuse({line_, "/object", "no object in a predictor or recognizer session",
                      QuoteFound(h.object)});
      return;
    }
    if (!h.predictor.empty() && !h.recognizer.empty()) {
      driver_.Refuse({line_, "/recognizer", "a predictor or a recognizer", "both"});
      return;
    }
    const bool recognizing = !h.recognizer.empty() || target_.query.count("recognizer") != 0;
    const std::string kind = recognizing ? "recognizer" : "predictor";
    const auto url = target_.query.find(kind);
    std::string model = recognizing ? h.recognizer : h.predictor;
    if (url != target_.query.end()) {
      if (!model.empty() && model != url->second) {
        driver_.Refuse({line_, "/" + kind, fmt::format("the URL's {} \"{}\"", kind, url->second),
                        QuoteFound(model)});
        return;
      }
      model = url->second;
    }
    driver_.StartAssist(kind, model, h.name, line_);
  }

  Target target_;
  SessionDriver driver_;
  int64_t line_ = 0;
};

class Watcher : public WsConnection {
 public:
  Watcher(Server::Impl& server, beast::tcp_stream stream, std::string session)
      : WsConnection(server, std::move(stream)), session_(std::move(session)) {}
  ~Watcher() override {
    if (subscribed_) server_.RemoveWatcher();
  }
  /// The watched session ended: close once its end is written.
  void SessionOver() { CloseAfterFlush(); }

 protected:
  // Subscribed before the handshake's answer: a client whose connect has
  // completed receives every event from then on (a session started right
  // after a lobby watcher's connect was missed while the subscription waited
  // for the handshake's completion). The messages wait in the queue until
  // Opened().
  void BeforeAccept() override {
    Hold();
    std::string welcome;
    subscribed_ = server_.AddWatcher(std::static_pointer_cast<Watcher>(shared_from_this()),
                                     session_, welcome);
    if (subscribed_ && !welcome.empty()) Send(Share(welcome));
  }
  void Opened() override {
    if (!subscribed_) {
      Send(Share(Format(MessageError{
          0, "?session", "a session of /sessions and a free watcher",
          session_.empty() ? std::string("the watcher limit reached") : QuoteFound(session_)})));
      CloseAfterFlush();
    }
    Release();
  }
  // Watchers only receive.
  void OnMessage(std::string, Clock::time_point) override {}
  void OnDisconnected(bool) override {}

 private:
  std::string session_;
  bool subscribed_ = false;
};

// ---------------------------------------------------------------------------
// The plain-TCP line protocol (docs/serve.md section 1).

class TcpClient : public Connection {
 public:
  TcpClient(Server::Impl& server, tcp::socket socket)
      : Connection(server, socket.get_executor()),
        socket_(std::move(socket)),
        driver_(server, *this, "tcp") {
    session_ = &driver_;
  }

  void Begin() {
    StartIdleTimer();
    Read();
  }

 protected:
  void Write(const std::string& message) override {
    // One message per line: the text and its line end as two buffers.
    static const char kNewline = '\n';
    const std::array<asio::const_buffer, 2> buffers = {asio::buffer(message),
                                                       asio::buffer(&kNewline, 1)};
    asio::async_write(socket_, buffers,
                      [self = shared_from_this(), this](beast::error_code ec, size_t) {
                        (void)self;
                        Written(ec);
                      });
  }
  void CloseTransport() override {
    beast::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
  }
  bool InputWaiting() override {
    beast::error_code ec;
    return socket_.available(ec) > 0 && !ec;
  }
  // The send side is shut down; the reads go on (discarding) until the client
  // closes or the grace ends, so that a close does not reset what it has not
  // read yet.
  void CloseGracefully() override {
    beast::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_send, ec);
  }

 private:
  void Read() {
    socket_.async_read_some(asio::buffer(chunk_),
                            [self = shared_from_this(), this](beast::error_code ec, size_t n) {
                              (void)self;
                              if (ec) {
                                Ended(ec == asio::error::eof);
                                return;
                              }
                              unread_.assign(chunk_.data(), n);
                              Continue(Clock::now());
                            });
  }

  // Consumes unread_ line by line, then reads on, unless paused. Once the
  // session is over the rest is read and discarded until the client closes
  // or the grace ends (a close with unread data would reset the connection
  // and could lose the answer the client has not read yet).
  void Continue(Clock::time_point arrived) {
    std::string_view data = unread_;
    if (!closing()) Consume(data, arrived);
    unread_.erase(0, unread_.size() - data.size());
    if (closing()) {
      unread_.clear();
      Read();
    } else if (unread_.empty() && !Paused()) {
      Read();
    }
  }
  void Resume() override { Continue(Clock::now()); }

  // Takes lines off the front of `data` until it is empty or the client is paused.
  void Consume(std::string_view& data, Clock::time_point arrived) {
    while (!data.empty() && !closing() && !Paused()) {
      const size_t nl = data.find('\n');
      const std::string_view part = data.substr(0, nl);
      if (const size_t nul = part.find('\0'); nul != std::string_view::npos) {
        Fatal(fmt::format("a NUL byte at column {}", pending_.size() + nul + 1), "UTF-8 text");
        return;
      }
      if (pending_.size() + part.size() > static_cast<size_t>(server_.options.max_line_bytes)) {
        Fatal(fmt::format("a line longer than {} bytes", server_.options.max_line_bytes),
              fmt::format("a line of at most {} bytes (--max-line-bytes)",
                          server_.options.max_line_bytes));
        return;
      }
      pending_.append(part);
      if (nl == std::string_view::npos) {
        data = {};
        return;
      }
      data.remove_prefix(nl + 1);
      ++line_;
      Touch();
      Line(pending_, arrived);
      pending_.clear();
    }
  }

  // An error that ends the session: the line cannot be found again.
  void Fatal(const std::string& found, const std::string& expected) {
    driver_.Refuse({line_ + 1, "", expected, found});
    driver_.End("error", true);
    CloseAfterFlush();
  }

  void Line(std::string_view line, Clock::time_point arrived) {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_ == 1 && !line.empty() && line.front() == '#') {
      ObjectLine(line);
      return;
    }
    if (driver_.assisting()) {
      AssistLine(line, arrived);
      return;
    }
    if (line.empty() || (!frames_seen_ && line.rfind("time", 0) == 0)) return;
    frames_seen_ = true;
    server_.metrics.FrameIn();
    if (!driver_.started() && !StartSession("", "", "")) return;
    if (driver_.ended()) {
      server_.metrics.FrameDropped();
      return;
    }
    primitives::RawFrame frame;
    try {
      frame = pbd::ParseLiveFrame(line, "tcp", line_);
    } catch (const InputError& e) {
      server_.metrics.FrameDropped();
      driver_.Refuse(
          {line_, "", fmt::format("a frame line of {} fields", pbd::kLiveFields), e.what()});
      return;
    }
    driver_.Frame(frame, line_, arrived);
  }

  // A predictor or recogniser session's line: the assist live CSV (io/assist_frames.h),
  // frames and a header only (the session does not learn: no commands).
  void AssistLine(std::string_view line, Clock::time_point arrived) {
    io::AssistLine parsed;
    try {
      parsed = assist_parser_->Parse(line, line_);
    } catch (const InputError& e) {
      server_.metrics.FrameIn();
      server_.metrics.FrameDropped();
      driver_.Refuse(
          {line_, "", fmt::format("a frame line of {} fields", 1 + driver_.channels()), e.what()});
      return;
    }
    if (parsed.kind == io::AssistLineKind::kCommand) {
      driver_.Refuse({line_, "", "a frame line (the session takes no command)", QuoteFound(line)});
      return;
    }
    if (parsed.kind != io::AssistLineKind::kFrame) return;
    server_.metrics.FrameIn();
    driver_.Predict(AssistFrame{parsed.time, std::move(parsed.values)}, line_, arrived);
  }

  // "# object=NAME variant=V name=LABEL", "# predictor=NAME name=LABEL" or
  // "# recognizer=NAME name=LABEL".
  void ObjectLine(std::string_view line) {
    std::string object, variant, name, predictor, recognizer;
    std::string_view rest = line.substr(1);
    while (!rest.empty()) {
      while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
      const size_t end = std::min(rest.find(' '), rest.size());
      const std::string_view word = rest.substr(0, end);
      rest.remove_prefix(end);
      if (word.empty()) continue;
      const size_t eq = word.find('=');
      const std::string_view key = word.substr(0, std::min(eq, word.size()));
      const std::string value =
          eq == std::string_view::npos ? "" : std::string(word.substr(eq + 1));
      if (key == "object") {
        object = value;
      } else if (key == "variant") {
        variant = value;
      } else if (key == "name") {
        name = value;
      } else if (key == "predictor") {
        predictor = value;
      } else if (key == "recognizer") {
        recognizer = value;
      } else {
        driver_.Refuse({line_, "",
                        "object=NAME, variant=V, predictor=NAME, recognizer=NAME or name=LABEL",
                        QuoteFound(word)});
      }
    }
    const int named = static_cast<int>(!object.empty()) + static_cast<int>(!predictor.empty()) +
                      static_cast<int>(!recognizer.empty());
    if (predictor.empty() && recognizer.empty()) {
      StartSession(object, variant, name);
    } else if (named > 1) {
      Fatal("more than one of an object, a predictor and a recognizer",
            "one of object=NAME, predictor=NAME or recognizer=NAME");
    } else if (!driver_.StartAssist(predictor.empty() ? "recognizer" : "predictor",
                                    predictor.empty() ? recognizer : predictor, name, line_)) {
      CloseAfterFlush();
    } else {
      assist_parser_.emplace(driver_.channel_names(), "tcp");
    }
  }

  bool StartSession(std::string object, const std::string& variant, const std::string& name) {
    if (object.empty()) object = server_.options.tcp_object;
    if (object.empty()) {
      Fatal("no object", "a first line \"# object=NAME\" (or the server's --tcp-object)");
      return false;
    }
    if (!driver_.Start(object, variant, name, line_)) {
      CloseAfterFlush();
      return false;
    }
    return true;
  }

  void Ended(bool eof) {
    if (eof && !pending_.empty() && !closing() && driver_.started()) {
      // A client that disconnected mid-line: the fragment is not a frame.
      server_.metrics.FrameIn();
      server_.metrics.FrameDropped();
      driver_.Refuse({line_ + 1, "", "a line end", "the end of input inside a line"});
    }
    if (eof && !closing()) {
      // The client shut its sending side down: the end of the stream.
      driver_.End("client", true);
      CloseAfterFlush();
      return;
    }
    driver_.End("client", false);
    Close();
  }

  tcp::socket socket_;
  SessionDriver driver_;
  std::optional<io::AssistFrameParser> assist_parser_;  // predictor and recognizer sessions
  std::array<char, 16384> chunk_{};
  std::string unread_;  // read but not consumed yet (while paused)
  std::string pending_;
  int64_t line_ = 0;
  bool frames_seen_ = false;
};

// ---------------------------------------------------------------------------
// HTTP: one request per connection, then the answer or the WebSocket upgrade.

class HttpConnection : public std::enable_shared_from_this<HttpConnection> {
 public:
  HttpConnection(Server::Impl& server, tcp::socket socket)
      : server_(server), stream_(std::move(socket)) {
    server_.metrics.ConnectionAccepted();
  }

  void Begin() {
    parser_.emplace();
    parser_->header_limit(static_cast<uint32_t>(server_.options.max_message_bytes));
    parser_->body_limit(static_cast<uint64_t>(server_.options.max_message_bytes));
    stream_.expires_after(Seconds(server_.options.read_timeout_s));
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, size_t) {
                       if (ec) {
                         if (ec != http::error::end_of_stream && ec != beast::error::timeout &&
                             ec != asio::error::eof && ec != asio::error::connection_reset) {
                           self->Respond(http::status::bad_request, "application/json",
                                         nlohmann::json{{"error", ec.message()}}.dump());
                         }
                         return;
                       }
                       self->Handle(self->parser_->release());
                     });
  }

 private:
  void Handle(http::request<http::string_body> request) {
    Target target = ParseTarget(std::string_view(request.target().data(), request.target().size()));
    if (websocket::is_upgrade(request)) {
      if (target.path == "/ws" || target.path == "/ws/watch") {
        stream_.expires_never();
        std::shared_ptr<WsConnection> c;
        if (target.path == "/ws") {
          c = std::make_shared<WsStream>(server_, std::move(stream_), std::move(target));
        } else {
          const auto s = target.query.find("session");
          c = std::make_shared<Watcher>(server_, std::move(stream_),
                                        s == target.query.end() ? "" : s->second);
        }
        server_.Track(c);
        c->Accept(std::move(request));
        return;
      }
    }
    if (request.method() != http::verb::get && request.method() != http::verb::head) {
      Respond(http::status::method_not_allowed, "application/json",
              R"({"error":"only GET and HEAD"})");
      return;
    }
    if (target.path == "/health") {
      Respond(http::status::ok, "application/json",
              nlohmann::json{
                  {"status", "ok"},
                  {"sessions", server_.metrics.sessions()},
                  {"objects", server_.models->objects()},
                  {"predictors", server_.options.predictors ? server_.options.predictors->names()
                                                            : std::vector<std::string>{}},
                  {"recognizers", server_.options.recognizers ? server_.options.recognizers->names()
                                                              : std::vector<std::string>{}}}
                  .dump());
    } else if (target.path == "/metrics") {
      Respond(http::status::ok, "text/plain; version=0.0.4", server_.metrics.Prometheus());
    } else if (target.path == "/sessions") {
      Respond(http::status::ok, "application/json", server_.SessionsJson());
    } else if (const Asset* a = FindAsset(target.path == "/" ? "/index.html" : target.path)) {
      Respond(http::status::ok, a->mime, std::string(a->content));
    } else {
      Respond(http::status::not_found, "application/json",
              nlohmann::json{{"error", "not found"}, {"path", target.path}}.dump(
                  -1, ' ', false, nlohmann::json::error_handler_t::replace));
    }
  }

  void Respond(http::status status, std::string_view type, std::string body) {
    auto response = std::make_shared<http::response<http::string_body>>(status, 11);
    response->set(http::field::server, "apprentice");
    response->set(http::field::content_type, beast::string_view(type.data(), type.size()));
    response->set(http::field::cache_control, "no-store");
    response->keep_alive(false);
    response->body() = std::move(body);
    response->prepare_payload();
    stream_.expires_after(kCloseGrace);
    http::async_write(stream_, *response,
                      [self = shared_from_this(), response](beast::error_code, size_t) {
                        beast::error_code ec;
                        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
                      });
  }

  Server::Impl& server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

// ---------------------------------------------------------------------------
// Impl

std::shared_ptr<SessionStats> Server::Impl::AddSession(const std::string& kind,
                                                       const std::string& object,
                                                       const std::string& variant,
                                                       const std::string& transport,
                                                       const std::string& name) {
  std::lock_guard lock(mutex);
  if (stopping || static_cast<int64_t>(sessions.size()) >= options.max_sessions) return nullptr;
  auto s = std::make_shared<SessionStats>();
  s->id = fmt::format("s{}", ++next_session);
  s->kind = kind;
  s->object = object;
  s->variant = variant;
  s->transport = transport;
  s->name = name;
  sessions[s->id] = s;
  return s;
}

void Server::Impl::RemoveSession(const std::string& id, const std::string& end_message) {
  std::vector<std::shared_ptr<Watcher>> over;
  {
    std::lock_guard lock(mutex);
    sessions.erase(id);
    if (auto it = session_watchers.find(id); it != session_watchers.end()) {
      for (const auto& w : it->second) {
        if (auto s = w.lock()) over.push_back(std::move(s));
      }
      session_watchers.erase(it);
    }
  }
  for (auto& w : over) asio::post(w->strand(), [w] { w->SessionOver(); });
  if (!end_message.empty()) ToLobby(Share(end_message));
}

void Server::Impl::ToWatchers(const std::string& session, const Text& message) {
  std::vector<std::shared_ptr<Watcher>> targets;
  {
    std::lock_guard lock(mutex);
    const auto it = session_watchers.find(session);
    if (it == session_watchers.end()) return;
    std::erase_if(it->second, [&targets](const std::weak_ptr<Watcher>& w) {
      auto s = w.lock();
      if (s) targets.push_back(s);
      return !s;
    });
  }
  for (auto& w : targets) asio::post(w->strand(), [w, message] { w->Send(message); });
}

void Server::Impl::ToLobby(const Text& message) {
  std::vector<std::shared_ptr<Watcher>> targets;
  {
    std::lock_guard lock(mutex);
    std::erase_if(lobby, [&targets](const std::weak_ptr<Watcher>& w) {
      auto s = w.lock();
      if (s) targets.push_back(s);
      return !s;
    });
  }
  for (auto& w : targets) asio::post(w->strand(), [w, message] { w->Send(message); });
}

bool Server::Impl::AddWatcher(const std::shared_ptr<Watcher>& w, const std::string& session,
                              std::string& welcome) {
  std::lock_guard lock(mutex);
  if (watchers >= options.max_watchers) return false;
  if (session.empty()) {
    lobby.push_back(w);
  } else {
    const auto it = sessions.find(session);
    if (it == sessions.end()) return false;
    welcome = it->second->welcome;
    session_watchers[session].push_back(w);
  }
  ++watchers;
  return true;
}

void Server::Impl::RemoveWatcher() {
  std::lock_guard lock(mutex);
  --watchers;
}

void Server::Impl::Track(const std::shared_ptr<Connection>& c) {
  bool stop = false;
  {
    std::lock_guard lock(mutex);
    std::erase_if(connections, [](const std::weak_ptr<Connection>& w) { return w.expired(); });
    connections.push_back(c);
    stop = stopping;
  }
  if (stop) asio::post(c->strand(), [c] { c->Shutdown(); });
}

std::string Server::Impl::SessionsJson() {
  nlohmann::json list = nlohmann::json::array();
  std::lock_guard lock(mutex);
  for (const auto& [id, s] : sessions) {
    list.push_back({{"session", s->id},
                    {"kind", s->kind},
                    {"object", s->object},
                    {"variant", s->variant},
                    {"transport", s->transport},
                    {"name", s->name},
                    {"frames", s->frames.load()},
                    {"operations", s->operations.load()},
                    {"queued", s->queued.load()}});
  }
  return list.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void Server::Impl::AcceptHttp() {
  http_acceptor->async_accept(
      asio::make_strand(ioc),
      asio::bind_executor(*accept_strand, [this](beast::error_code ec, tcp::socket socket) {
        if (!http_acceptor->is_open()) return;
        if (!ec) std::make_shared<HttpConnection>(*this, std::move(socket))->Begin();
        AcceptHttp();
      }));
}

void Server::Impl::AcceptTcp() {
  tcp_acceptor->async_accept(
      asio::make_strand(ioc),
      asio::bind_executor(*accept_strand, [this](beast::error_code ec, tcp::socket socket) {
        if (!tcp_acceptor->is_open()) return;
        if (!ec) {
          auto c = std::make_shared<TcpClient>(*this, std::move(socket));
          Track(c);
          asio::post(c->strand(), [c] { c->Begin(); });
        }
        AcceptTcp();
      }));
}

// ---------------------------------------------------------------------------
// Server

void RequireServable(const std::string& root, const ModelRegistry& models,
                     const PredictorRegistry& predictors, const RecognizerRegistry* recognizers) {
  if (!models.objects().empty() || !predictors.names().empty() ||
      (recognizers != nullptr && !recognizers->names().empty())) {
    return;
  }
  std::string found = "none";
  if (!models.errors().empty()) {
    found = fmt::format("no trained object ({})", models.errors().begin()->second);
  } else if (!predictors.errors().empty()) {
    found = fmt::format("no readable model file ({})", predictors.errors().begin()->second);
  } else if (recognizers != nullptr && !recognizers->errors().empty()) {
    found = fmt::format("no servable model file ({})", recognizers->errors().begin()->second);
  }
  ThrowInputError({.file = root},
                  fmt::format("expected something to serve: a trained information system (pbd "
                              "train), primitive-tree model files (assist learn) or "
                              "svm-hmm-recognizer model files (recognize fit), found {}",
                              found));
}

void Validate(const ServerOptions& o) {
  auto port_ok = [](int p) { return p >= 0 && p <= 65535; };
  if (!port_ok(o.port)) throw InvalidArgument(fmt::format("port {}, expected 0 to 65535", o.port));
  if (o.tcp_port && !port_ok(*o.tcp_port)) {
    throw InvalidArgument(fmt::format("TCP port {}, expected 0 to 65535", *o.tcp_port));
  }
  if (o.queue < 2) throw InvalidArgument(fmt::format("queue {}, expected at least 2", o.queue));
  if (o.recognizer_lag < 0) {
    throw InvalidArgument(fmt::format("recognizer lag {}, expected at least 0", o.recognizer_lag));
  }
  for (const auto& [name, v] : {std::pair<const char*, double>{"idle timeout", o.idle_timeout_s},
                                {"read timeout", o.read_timeout_s}}) {
    if (!(std::isfinite(v) && v > 0)) {
      throw InvalidArgument(fmt::format("{} {} s, expected a positive number", name, v));
    }
  }
  for (const auto& [name, v] :
       {std::pair<const char*, int64_t>{"max message bytes", o.max_message_bytes},
        {"max line bytes", o.max_line_bytes}}) {
    if (v < 256 || v > (int64_t{1} << 30)) {
      throw InvalidArgument(fmt::format("{} {}, expected 256 to 2^30", name, v));
    }
  }
  if (o.max_sessions < 1 || o.max_watchers < 1) {
    throw InvalidArgument("max sessions and max watchers must be at least 1");
  }
  if (o.threads < 1 || o.threads > 64) {
    throw InvalidArgument(fmt::format("{} threads, expected 1 to 64", o.threads));
  }
}

Server::Server(std::shared_ptr<const ModelRegistry> models, ServerOptions options) {
  Validate(options);
  impl_ = std::make_shared<Impl>(std::move(models), std::move(options));
}

Server::~Server() { Stop(); }

namespace {

tcp::acceptor Listen(asio::io_context& ioc, const std::string& bind, int port) {
  beast::error_code ec;
  const asio::ip::address address = asio::ip::make_address(bind, ec);
  if (ec) throw InvalidArgument(fmt::format("bind address \"{}\": {}", bind, ec.message()));
  tcp::acceptor a(ioc);
  const tcp::endpoint endpoint(address, static_cast<uint16_t>(port));
  a.open(endpoint.protocol(), ec);
  if (!ec) a.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) a.bind(endpoint, ec);
  if (!ec) a.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw IoError(fmt::format("{}:{}: cannot listen: {}", bind, port, ec.message()));
  return a;
}

}  // namespace

void Server::Start() {
  Impl& s = *impl_;
  if (s.started) return;
  if (!s.options.plans.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(s.options.plans, ec);
    if (ec)
      throw IoError(
          fmt::format("{}: cannot create the plans folder: {}", s.options.plans, ec.message()));
  }
  s.accept_strand.emplace(asio::make_strand(s.ioc));
  s.http_acceptor.emplace(Listen(s.ioc, s.options.bind, s.options.port));
  s.port = s.http_acceptor->local_endpoint().port();
  if (s.options.tcp_port) {
    s.tcp_acceptor.emplace(Listen(s.ioc, s.options.bind, *s.options.tcp_port));
    s.tcp_port = s.tcp_acceptor->local_endpoint().port();
  }
  s.work.emplace(s.ioc.get_executor());
  asio::post(*s.accept_strand, [&s] {
    s.AcceptHttp();
    if (s.tcp_acceptor) s.AcceptTcp();
  });
  for (int i = 0; i < s.options.threads; ++i) s.threads.emplace_back([&s] { s.ioc.run(); });
  s.started = true;
}

int Server::port() const { return impl_->port; }
int Server::tcp_port() const { return impl_->tcp_port; }
const Metrics& Server::metrics() const { return impl_->metrics; }
std::string Server::SessionsJson() const { return impl_->SessionsJson(); }

void Server::Stop() {
  Impl& s = *impl_;
  std::vector<std::shared_ptr<Connection>> live;
  {
    std::lock_guard lock(s.mutex);
    if (!s.started || s.stopped) return;
    s.stopped = true;
    s.stopping = true;
    for (const auto& w : s.connections) {
      if (auto c = w.lock()) live.push_back(std::move(c));
    }
  }
  asio::post(*s.accept_strand, [&s] {
    beast::error_code ec;
    s.http_acceptor->close(ec);
    if (s.tcp_acceptor) s.tcp_acceptor->close(ec);
  });
  for (auto& c : live) asio::post(c->strand(), [c] { c->Shutdown(); });
  std::vector<std::weak_ptr<Connection>> watch(live.begin(), live.end());
  live.clear();
  // Every connection ends itself within kCloseGrace; a little more, then stop.
  const auto until = Clock::now() + kCloseGrace + std::chrono::milliseconds(500);
  while (Clock::now() < until &&
         std::any_of(watch.begin(), watch.end(), [](const auto& w) { return !w.expired(); })) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  s.work.reset();
  s.ioc.stop();
  for (auto& t : s.threads) t.join();
  s.threads.clear();
}

void Server::RunUntilSignal(const std::function<void()>& ready) {
  asio::io_context signals_context;
  asio::signal_set signals(signals_context, SIGINT, SIGTERM);
  signals.async_wait([](beast::error_code, int) {});
  if (ready) ready();
  signals_context.run();
  Stop();
}

}  // namespace apprentice::serve
