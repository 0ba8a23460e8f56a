// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <utility>

#include <fmt/format.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/pbd/information_system.h"

namespace apprentice::serve {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

struct Url {
  std::string host, port, path;
};

// ws://HOST:PORT[/PATH]; the port is required (a server on port 0 prints the
// one it bound, and there is no default worth guessing).
std::optional<Url> ParseUrl(const std::string& url) {
  constexpr std::string_view kScheme = "ws://";
  if (!url.starts_with(kScheme)) return std::nullopt;
  const std::string rest = url.substr(kScheme.size());
  const size_t slash = rest.find('/');
  const std::string authority = rest.substr(0, slash);
  const size_t colon = authority.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == authority.size())
    return std::nullopt;
  Url out{authority.substr(0, colon), authority.substr(colon + 1),
          slash == std::string::npos ? "/ws" : rest.substr(slash)};
  if (!std::all_of(out.port.begin(), out.port.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
      out.port.size() > 5 || std::stoi(out.port) > 65535) {
    return std::nullopt;
  }
  if (out.path.empty() || out.path == "/") out.path = "/ws";
  return out;
}

// A session of assist frames (a seed-004 predictor's or a seed-001
// recogniser's): "predictor NAME" / "recognizer NAME"; "" for pbd sessions.
std::string AssistModel(const ReplayOptions& o) {
  if (!o.predictor.empty()) return "predictor " + o.predictor;
  if (!o.recognizer.empty()) return "recognizer " + o.recognizer;
  return "";
}

// The sensor groups whose every channel the demonstration has.
primitives::Sensors SensorsOf(const Demonstration& d) {
  auto has = [&](const std::string& name) {
    for (const auto& [stream, series] : d.streams) {
      for (const Channel& c : series.channels()) {
        if (c.name == name) return true;
      }
    }
    return false;
  };
  auto all = [&](const auto& names) { return std::all_of(names.begin(), names.end(), has); };
  const primitives::ChannelMap channels;
  return {.glove = all(channels.bend) && all(channels.pressure),
          .orientation = all(channels.quaternion),
          .position = all(channels.position)};
}

ReplayRecording ToRecording(const Demonstration& d, const std::string& source,
                            const std::string& default_object) {
  ReplayRecording r{.id = d.id};
  const std::string* object = d.FindMetadata("object");
  r.object = object != nullptr ? *object : default_object;
  if (r.object.empty()) {
    ThrowInputError({.file = source},
                    fmt::format("demonstration {}: expected an \"object\" metadata value (or "
                                "--object), found none",
                                d.id));
  }
  if (const std::string* variant = d.FindMetadata("variant")) r.variant = *variant;
  const TimeSeries& primary = d.primary_stream();
  if (primary.num_frames() == 0) {
    ThrowInputError({.file = source},
                    fmt::format("demonstration {}: expected frames, found none", d.id));
  }
  const primitives::Sensors sensors = SensorsOf(d);
  if (sensors.none()) {
    ThrowInputError({.file = source},
                    fmt::format("demonstration {}: expected glove or tracker channels (bend_*, "
                                "press_*, pos_*, quat_*), found none",
                                d.id));
  }
  constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();
  r.frames.reserve(primary.num_frames());
  for (int64_t t = 0; t < primary.num_frames(); ++t) {
    primitives::RawFrame f;
    try {
      f = primitives::RawFrameOf(d, t, {}, sensors);
    } catch (const InvalidArgument& e) {
      ThrowInputError({.file = source}, e.what());
    }
    // A group the recording lacks is missing (null in the frame message),
    // not RawFrame's neutral default.
    if (!sensors.glove) {
      f.bend.fill(kMissing);
      f.pressure.fill(kMissing);
    }
    if (!sensors.position) f.position.fill(kMissing);
    if (!sensors.orientation) f.quaternion.fill(kMissing);
    r.frames.push_back(f);
  }
  r.end_s = primary.end_time();
  return r;
}

// One session: connect, hello, paced frames, end; reads every server message
// meanwhile. Every handler runs on the one thread that runs the io_context.
class Client {
 public:
  Client(asio::io_context& io, const tcp::resolver::results_type& endpoints, const Url& url,
         const ReplayRecording& recording, const ReplayOptions& options, Clock::time_point start)
      : ws_(io),
        timer_(io),
        end_timer_(io),
        endpoints_(endpoints),
        url_(url),
        recording_(recording),
        options_(options),
        start_(start) {
    result_.recording = recording.id;
    result_.object = recording.object;
    total_ = static_cast<int64_t>(Count()) * options.repeat;
  }

  void Start() {
    beast::get_lowest_layer(ws_).expires_after(Seconds(options_.timeout_s));
    beast::get_lowest_layer(ws_).async_connect(
        endpoints_, [this](beast::error_code ec, const tcp::endpoint&) { OnConnect(ec); });
  }

  bool done() const { return done_; }
  int64_t total() const { return total_; }  ///< Frames the session is to send.
  const ReplaySession& result() const { return result_; }
  int64_t frames_sent() const { return result_.frames_sent; }

 private:
  static std::chrono::nanoseconds Seconds(double s) {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
  }

  void Fail(const std::string& what, beast::error_code ec = {}) {
    if (result_.failure.empty()) {
      result_.failure = ec ? fmt::format("{}: {}", what, ec.message()) : what;
    }
    Finish();
  }

  void Finish() {
    if (done_) return;
    done_ = true;
    timer_.cancel();
    end_timer_.cancel();
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

  void OnConnect(beast::error_code ec) {
    if (ec) return Fail(fmt::format("cannot connect to {}:{}", url_.host, url_.port), ec);
    // The handshake has its own timeout from here on; the WebSocket keeps
    // none while streaming (the server's idle timeout decides).
    beast::get_lowest_layer(ws_).expires_never();
    // One small message per frame: without TCP_NODELAY, Nagle's algorithm
    // holds a frame back until the previous one is acknowledged.
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ignored);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
    ws_.text(true);
    ws_.async_handshake(fmt::format("{}:{}", url_.host, url_.port), url_.path,
                        [this](beast::error_code e) { OnHandshake(e); });
  }

  void OnHandshake(beast::error_code ec) {
    if (ec) return Fail("WebSocket handshake refused", ec);
    Read();
    if (!AssistModel(options_).empty()) {
      // A predictor or recogniser session's frames are the channels its
      // welcome names, in that order: the frames start once both the hello is
      // written and the welcome has come.
      out_ = FormatHello({.name = recording_.id,
                          .predictor = options_.predictor,
                          .recognizer = options_.recognizer});
      Write([this] {
        hello_written_ = true;
        if (!columns_.empty()) SendNext();
      });
      return;
    }
    out_ = FormatHello(
        {.object = recording_.object, .variant = recording_.variant, .name = recording_.id});
    Write([this] { SendNext(); });
  }

  // The frames of the recording: glove + tracker frames, or the rows of a
  // predictor recording's stream.
  size_t Count() const {
    return recording_.assist ? static_cast<size_t>(recording_.assist->num_frames())
                             : recording_.frames.size();
  }
  double FirstTime() const {
    return recording_.assist ? recording_.assist->Time(0) : recording_.frames.front().time;
  }
  // Frame k of the whole session (repeats included): its time and message.
  double TimeOf(int64_t k) const {
    const size_t n = Count();
    const size_t i = static_cast<size_t>(k) % n;
    const double base = recording_.assist ? recording_.assist->Time(static_cast<int64_t>(i))
                                          : recording_.frames[i].time;
    return base + static_cast<double>(k / static_cast<int64_t>(n)) * Length();
  }
  std::string MessageOf(int64_t k) const {
    const size_t i = static_cast<size_t>(k) % Count();
    if (recording_.assist) {
      std::vector<double> values;
      values.reserve(columns_.size());
      for (const int64_t c : columns_) {
        values.push_back(recording_.assist->frames()(static_cast<Eigen::Index>(i), c));
      }
      return FormatAssistFrame(TimeOf(k), values);
    }
    primitives::RawFrame frame = recording_.frames[i];
    frame.time = TimeOf(k);
    return FormatFrame(frame);
  }

  // A predictor's or recogniser's welcome: the recording's column of each
  // channel it names.
  void MapColumns(const io::Json& welcome) {
    const auto channels = welcome.find("channels");
    if (channels == welcome.end() || !channels->is_array() || channels->empty()) {
      return Fail(fmt::format("the welcome of {} names no channel", AssistModel(options_)));
    }
    std::vector<int64_t> columns;
    for (const io::Json& c : *channels) {
      const std::string name = c.is_string() ? c.get<std::string>() : std::string();
      const std::optional<int64_t> k = recording_.assist->FindChannel(name);
      if (!k) {
        return Fail(fmt::format("recording {} has no channel \"{}\" of {}", recording_.id, name,
                                AssistModel(options_)));
      }
      columns.push_back(*k);
    }
    columns_ = std::move(columns);
    if (hello_written_) SendNext();
  }

  template <typename Then>
  void Write(Then then) {
    ws_.async_write(asio::buffer(out_), [this, then](beast::error_code ec, size_t) {
      if (done_) return;
      if (ec) return Fail(fmt::format("sending failed after {} frames", result_.frames_sent), ec);
      then();
    });
  }

  // Sends frame `next_` when it is due (rate 0: at once), then the next one.
  void SendNext() {
    if (next_ == total_) return SendEnd();
    if (options_.rate > 0) {
      const auto due = start_ + Seconds((TimeOf(next_) - FirstTime()) / options_.rate);
      const auto now = Clock::now();
      result_.max_lag_s =
          std::max(result_.max_lag_s, std::chrono::duration<double>(now - due).count());
      if (due > now) {
        timer_.expires_at(due);
        timer_.async_wait([this](beast::error_code ec) {
          if (!ec && !done_) SendFrame();
        });
        return;
      }
    }
    SendFrame();
  }

  void SendFrame() {
    out_ = MessageOf(next_);
    Write([this] {
      ++result_.frames_sent;
      ++next_;
      SendNext();
    });
  }

  // A repeated recording starts again one length later: frame times stay
  // strictly increasing, as the server requires.
  double Length() const { return recording_.end_s - FirstTime(); }

  void SendEnd() {
    out_ = FormatEnd({.end_s = FirstTime() + static_cast<double>(options_.repeat) * Length()});
    Write([this] {
      sent_end_ = true;
      end_timer_.expires_after(Seconds(options_.timeout_s));
      end_timer_.async_wait([this](beast::error_code ec) {
        if (!ec && !done_) {
          Fail(fmt::format("no end from the server within {} s of the stream's end",
                           options_.timeout_s));
        }
      });
    });
  }

  void Read() {
    ws_.async_read(in_, [this](beast::error_code ec, size_t) {
      if (done_) return;
      if (ec) {
        if (result_.end_reason.empty()) {
          Fail(fmt::format("the server closed the session after {} of {} frames",
                           result_.frames_sent, total_),
               ec);
        }
        return Finish();
      }
      const std::string text = beast::buffers_to_string(in_.data());
      in_.consume(in_.size());
      ++result_.messages_received;
      Handle(text);
      // After the server's end the close handshake does its own reading.
      if (!done_ && result_.end_reason.empty()) Read();
    });
  }

  static std::string StringOr(const io::Json& j, const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
  }
  static double NumberOr(const io::Json& j, const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : 0.0;
  }

  // One server message (docs/schemas/serve-message-v1.schema.json).
  void Handle(const std::string& text) {
    const io::Json m = io::Json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (!m.is_object()) return Fail("the server sent a message that is not a JSON object");
    const std::string type = StringOr(m, "type");
    if (type == "welcome") {
      result_.session = StringOr(m, "session");
      if (recording_.assist && columns_.empty()) MapColumns(m);
    } else if (type == "prediction") {
      ++result_.predictions;
      if (const auto mean = m.find("mean"); mean != m.end() && mean->is_array()) {
        ++result_.predicted;
      }
    } else if (type == "gesture") {
      const auto frame = m.find("frame");
      const auto id = m.find("id");
      result_.gestures.push_back(
          {.frame = frame != m.end() && frame->is_number_integer() ? frame->get<int64_t>() : -1,
           .id = id != m.end() && id->is_number_integer() ? id->get<int32_t>() : -1,
           .label = StringOr(m, "label")});
    } else if (type == "operation") {
      result_.operations.push_back({.time_s = NumberOr(m, "time_s"),
                                    .operation = StringOr(m, "operation"),
                                    .location = StringOr(m, "location"),
                                    .start_s = NumberOr(m, "start_s"),
                                    .score = NumberOr(m, "score")});
    } else if (type == "plan") {
      result_.plan.clear();
      if (const auto steps = m.find("steps"); steps != m.end() && steps->is_array()) {
        for (const io::Json& s : *steps) {
          if (s.is_object())
            result_.plan.push_back({StringOr(s, "operation"), StringOr(s, "location")});
        }
      }
      result_.plan_final = m.value("final", false);
      if (result_.plan_final) {
        const auto process = m.find("process");
        if (process != m.end() && process->is_string())
          result_.process = process->get<std::string>();
        result_.confidence = NumberOr(m, "confidence");
      }
    } else if (type == "error") {
      result_.errors.push_back(StringOr(m, "message"));
      // A predictor or recogniser session refused at its hello (an unknown
      // model, no free session) gets no welcome: its frames would never start.
      if (recording_.assist && columns_.empty()) {
        return Fail(fmt::format("the server refused the session: {}", StringOr(m, "message")));
      }
    } else if (type == "backpressure") {
      ++result_.backpressure;
    } else if (type == "end") {
      result_.end_reason = StringOr(m, "reason");
      if (const auto f = m.find("frames"); f != m.end() && f->is_number_integer()) {
        result_.server_frames = f->get<int64_t>();
      }
      if (!sent_end_ && result_.failure.empty()) {
        result_.failure = fmt::format("the server ended the session ({}) after {} of {} frames",
                                      result_.end_reason, result_.frames_sent, total_);
      }
      Close();
    }
  }

  void Close() {
    timer_.cancel();
    end_timer_.cancel();
    ws_.async_close(websocket::close_code::normal, [this](beast::error_code) { Finish(); });
  }

  websocket::stream<beast::tcp_stream> ws_;
  asio::steady_timer timer_;      // paces the frames
  asio::steady_timer end_timer_;  // waits for the server's end
  const tcp::resolver::results_type& endpoints_;
  const Url& url_;
  const ReplayRecording& recording_;
  const ReplayOptions& options_;
  Clock::time_point start_;
  beast::flat_buffer in_;
  std::string out_;  // the message being written (alive until its write completes)
  int64_t next_ = 0, total_ = 0;
  bool sent_end_ = false, done_ = false;
  bool hello_written_ = false;    // assist-frame sessions: the frames wait for it
  std::vector<int64_t> columns_;  // assist-frame sessions: the welcome's channels
  ReplaySession result_;
};

}  // namespace

std::vector<ReplayRecording> ReadReplaySource(const std::string& source,
                                              const std::string& default_object,
                                              Reporter* reporter) {
  namespace fs = std::filesystem;
  const bool information_system =
      fs::is_regular_file(fs::path(source) / pbd::kInformationSystemFile);
  if (!information_system && !fs::is_regular_file(fs::path(source) / "dataset.json")) {
    ThrowInputError({.file = source},
                    fmt::format("expected an information system ({}) or a dataset folder "
                                "(dataset.json), found neither",
                                pbd::kInformationSystemFile));
  }
  const Dataset dataset = io::LoadDataset(source, {.reporter = reporter});
  std::vector<ReplayRecording> out;
  for (const Demonstration& d : dataset.demonstrations()) {
    // An information system's operation demonstrations are training data,
    // not streams: only its processes are played.
    if (information_system && d.FindMetadata("process") == nullptr) continue;
    out.push_back(ToRecording(d, source + "/dataset.json", default_object));
  }
  if (out.empty()) {
    ThrowInputError({.file = source + "/dataset.json"},
                    information_system
                        ? "expected process recordings (a \"process\" metadata value), found none"
                        : "expected demonstrations, found none");
  }
  return out;
}

std::vector<ReplayRecording> ReadAssistReplaySource(const std::string& source, Reporter* reporter) {
  if (!std::filesystem::is_regular_file(std::filesystem::path(source) / "dataset.json")) {
    ThrowInputError({.file = source}, "expected a dataset folder (dataset.json), found none");
  }
  const Dataset dataset = io::LoadDataset(source, {.reporter = reporter});
  std::vector<ReplayRecording> out;
  for (const Demonstration& d : dataset.demonstrations()) {
    const TimeSeries& primary = d.primary_stream();
    if (primary.num_frames() == 0) {
      ThrowInputError({.file = source + "/dataset.json"},
                      fmt::format("demonstration {}: expected frames, found none", d.id));
    }
    out.push_back({.id = d.id, .end_s = primary.end_time(), .assist = primary});
  }
  if (out.empty()) {
    ThrowInputError({.file = source + "/dataset.json"}, "expected demonstrations, found none");
  }
  return out;
}

void Validate(const ReplayOptions& options) {
  if (!ParseUrl(options.url)) {
    throw InvalidArgument(
        fmt::format("expected a server URL ws://HOST:PORT[/PATH], found \"{}\"", options.url));
  }
  if (!std::isfinite(options.rate) || options.rate < 0) {
    throw InvalidArgument(
        fmt::format("expected a rate >= 0 (0 = as fast as possible), found {}", options.rate));
  }
  if (options.sessions < 0) {
    throw InvalidArgument(fmt::format("expected sessions >= 0, found {}", options.sessions));
  }
  if (options.repeat < 1) {
    throw InvalidArgument(fmt::format("expected repeat >= 1, found {}", options.repeat));
  }
  if (!std::isfinite(options.timeout_s) || options.timeout_s <= 0) {
    throw InvalidArgument(fmt::format("expected a timeout > 0 s, found {}", options.timeout_s));
  }
  if (!options.predictor.empty() && !options.recognizer.empty()) {
    throw InvalidArgument(fmt::format(
        "expected a predictor or a recognizer session, found both (predictor \"{}\", recognizer "
        "\"{}\")",
        options.predictor, options.recognizer));
  }
}

ReplayResult Replay(const std::vector<ReplayRecording>& recordings, const ReplayOptions& options,
                    Reporter* reporter) {
  Validate(options);
  if (recordings.empty()) throw InvalidArgument("expected recordings to replay, found none");
  for (const ReplayRecording& r : recordings) {
    // A predictor or recogniser replays a stream's rows, an object's session
    // raw frames.
    const bool assist = !AssistModel(options).empty();
    if (assist ? (!r.assist || r.assist->num_frames() == 0) : r.frames.empty()) {
      throw InvalidArgument(fmt::format("recording {}: expected {}, found none", r.id,
                                        assist ? "a stream with frames" : "frames"));
    }
  }
  const Url url = *ParseUrl(options.url);
  asio::io_context io(1);
  tcp::resolver::results_type endpoints;
  {
    tcp::resolver resolver(io);
    beast::error_code ec;
    endpoints = resolver.resolve(url.host, url.port, ec);
    if (ec) throw IoError(fmt::format("cannot resolve {}: {}", url.host, ec.message()));
  }
  const size_t n = options.sessions > 0 ? static_cast<size_t>(options.sessions) : recordings.size();
  const Clock::time_point start = Clock::now();
  std::vector<std::unique_ptr<Client>> clients;
  clients.reserve(n);
  int64_t total = 0;
  for (size_t i = 0; i < n; ++i) {
    const ReplayRecording& r = recordings[i % recordings.size()];
    clients.push_back(std::make_unique<Client>(io, endpoints, url, r, options, start));
    total += clients.back()->total();
  }
  for (auto& c : clients) c->Start();
  // Progress about once a second, from this thread between handlers.
  auto last = Clock::now();
  while (io.run_one() > 0) {
    if (reporter != nullptr && Clock::now() - last > std::chrono::seconds(1)) {
      last = Clock::now();
      int64_t sent = 0;
      for (const auto& c : clients) sent += c->frames_sent();
      reporter->Progress("streaming frames", sent, total);
    }
  }
  ReplayResult out;
  out.predictor = options.predictor;
  out.recognizer = options.recognizer;
  out.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  for (const auto& c : clients) {
    out.sessions.push_back(c->result());
    out.frames_sent += c->result().frames_sent;
  }
  return out;
}

io::Json ToJson(const ReplayResult& result) {
  io::Json sessions = io::Json::array();
  for (const ReplaySession& s : result.sessions) {
    io::Json operations = io::Json::array();
    for (const Operation& op : s.operations) {
      operations.push_back({{"operation", op.operation},
                            {"location", op.location.empty() ? io::Json() : io::Json(op.location)},
                            {"start_s", op.start_s},
                            {"score", op.score}});
    }
    io::Json plan = io::Json::array();
    for (const PlanStep& step : s.plan) {
      plan.push_back({{"operation", step.operation},
                      {"location", step.location.empty() ? io::Json() : io::Json(step.location)}});
    }
    sessions.push_back({{"recording", s.recording},
                        {"object", s.object},
                        {"session", s.session},
                        {"frames_sent", s.frames_sent},
                        {"server_frames", s.server_frames},
                        {"messages_received", s.messages_received},
                        {"operations", operations},
                        {"plan", plan},
                        {"plan_final", s.plan_final},
                        {"process", s.process ? io::Json(*s.process) : io::Json()},
                        {"confidence", s.confidence},
                        {"errors", s.errors},
                        {"backpressure", s.backpressure},
                        {"max_lag_s", s.max_lag_s},
                        {"end_reason", s.end_reason},
                        {"failure", s.failure.empty() ? io::Json() : io::Json(s.failure)}});
    if (!result.predictor.empty()) {
      sessions.back()["predictor"] = result.predictor;
      sessions.back()["predictions"] = s.predictions;
      sessions.back()["predicted"] = s.predicted;
    }
    if (!result.recognizer.empty()) {
      io::Json gestures = io::Json::array();
      for (const GestureMessage& g : s.gestures) {
        gestures.push_back({{"frame", g.frame}, {"label", g.label}, {"id", g.id}});
      }
      sessions.back()["recognizer"] = result.recognizer;
      sessions.back()["gestures"] = std::move(gestures);
    }
  }
  io::Json out = {
      {"frames_sent", result.frames_sent}, {"elapsed_s", result.elapsed_s}, {"sessions", sessions}};
  if (!result.predictor.empty()) {
    int64_t predictions = 0;
    for (const ReplaySession& s : result.sessions) predictions += s.predictions;
    out["predictions"] = predictions;
  }
  if (!result.recognizer.empty()) {
    size_t gestures = 0;
    for (const ReplaySession& s : result.sessions) gestures += s.gestures.size();
    out["gestures"] = gestures;
  }
  return out;
}

}  // namespace apprentice::serve
