// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/protocol.h"

#include <cmath>
#include <limits>
#include <span>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"

namespace apprentice::serve {
namespace {

using Json = io::Json;

// Hostile text must not make dump() throw (invalid UTF-8 in a string).
std::string Dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

MessageError Refuse(int64_t line, std::string field, std::string expected, std::string found) {
  return MessageError{line, std::move(field), std::move(expected), std::move(found)};
}

std::string Found(const Json& value) {
  if (value.is_string()) return QuoteFound(value.get_ref<const std::string&>());
  if (value.is_object()) return "an object";
  if (value.is_array()) return fmt::format("an array of {}", value.size());
  return QuoteFound(Dump(value));
}

// Reads the group `key` of `message` into `out` (absent = all missing).
std::optional<MessageError> ReadGroup(const Json& message, const char* key, std::span<double> out,
                                      int64_t line) {
  const auto it = message.find(key);
  for (double& v : out) v = std::numeric_limits<double>::quiet_NaN();
  if (it == message.end()) return std::nullopt;
  const std::string field = fmt::format("/{}", key);
  if (!it->is_array() || it->size() != out.size()) {
    return Refuse(line, field, fmt::format("an array of {} numbers or nulls", out.size()),
                  Found(*it));
  }
  for (size_t i = 0; i < out.size(); ++i) {
    const Json& v = (*it)[i];
    if (v.is_null()) continue;
    if (!v.is_number() || !std::isfinite(v.get<double>())) {
      return Refuse(line, fmt::format("{}/{}", field, i), "a finite number or null", Found(v));
    }
    out[i] = v.get<double>();
  }
  return std::nullopt;
}

std::optional<MessageError> OnlyFields(const Json& message, std::initializer_list<const char*> keys,
                                       const std::string& type, int64_t line) {
  for (const auto& [key, value] : message.items()) {
    bool known = false;
    for (const char* k : keys) known = known || key == k;
    if (!known) {
      std::string names;
      for (const char* k : keys) names += (names.empty() ? "" : ", ") + std::string(k);
      return Refuse(line, "/" + key, fmt::format("a field of a {} message ({})", type, names),
                    QuoteFound(key));
    }
  }
  return std::nullopt;
}

// The message as a JSON object (the project's one JSON reader: UTF-8
// checked, duplicate keys and a nesting deeper than io::kMaxJsonDepth
// refused, no deep recursion), or why it is not one.
std::variant<Json, MessageError> ReadObject(std::string_view text, int64_t line) {
  Json m;
  try {
    m = io::ParseJson(text, "message").root().raw();
  } catch (const InputError& e) {
    return Refuse(line, "", "a JSON object", e.what());
  }
  if (!m.is_object()) return Refuse(line, "", "a JSON object", Found(m));
  return m;
}

// The frame's required, finite "time".
std::optional<MessageError> ReadTime(const Json& m, int64_t line, double& out) {
  const auto time = m.find("time");
  if (time == m.end()) return Refuse(line, "/time", "the frame's time in seconds", "nothing");
  if (!time->is_number() || !std::isfinite(time->get<double>())) {
    return Refuse(line, "/time", "a finite number of seconds", Found(*time));
  }
  out = time->get<double>();
  return std::nullopt;
}

ClientMessage ParseHello(const Json& m, int64_t line) {
  if (auto e =
          OnlyFields(m, {"type", "version", "object", "variant", "name", "predictor", "recognizer"},
                     "hello", line))
    return *e;
  Hello hello;
  const auto version = m.find("version");
  if (version == m.end()) return Refuse(line, "/version", "the protocol version 1", "nothing");
  if (!version->is_number_integer() || version->get<int64_t>() != kProtocolVersion) {
    return Refuse(line, "/version", "the protocol version 1", Found(*version));
  }
  for (const auto& [key, out] : {std::pair<const char*, std::string*>{"object", &hello.object},
                                 {"variant", &hello.variant},
                                 {"name", &hello.name},
                                 {"predictor", &hello.predictor},
                                 {"recognizer", &hello.recognizer}}) {
    const auto it = m.find(key);
    if (it == m.end()) continue;
    if (!it->is_string()) return Refuse(line, std::string("/") + key, "a string", Found(*it));
    *out = it->get<std::string>();
  }
  return hello;
}

ClientMessage ParseFrameMessage(const Json& m, int64_t line) {
  if (auto e = OnlyFields(m, {"type", "time", "bend", "pressure", "position", "quaternion"},
                          "frame", line))
    return *e;
  Frame f;
  if (auto e = ReadTime(m, line, f.frame.time)) return *e;
  if (auto e = ReadGroup(m, "bend", f.frame.bend, line)) return *e;
  if (auto e = ReadGroup(m, "pressure", f.frame.pressure, line)) return *e;
  if (auto e = ReadGroup(m, "position", f.frame.position, line)) return *e;
  if (auto e = ReadGroup(m, "quaternion", f.frame.quaternion, line)) return *e;
  return f;
}

ClientMessage ParseEnd(const Json& m, int64_t line) {
  if (auto e = OnlyFields(m, {"type", "end_s"}, "end", line)) return *e;
  End end;
  if (const auto it = m.find("end_s"); it != m.end()) {
    if (!it->is_number() || !std::isfinite(it->get<double>())) {
      return Refuse(line, "/end_s", "a finite number of seconds", Found(*it));
    }
    end.end_s = it->get<double>();
  }
  return end;
}

Json Nullable(const std::string& s) { return s.empty() ? Json(nullptr) : Json(s); }

Json Group(std::span<const double> values) {
  Json a = Json::array();
  for (double v : values) a.push_back(std::isfinite(v) ? Json(v) : Json(nullptr));
  return a;
}

Json EndJson(const char* type, const SessionEnd& m) {
  return {{"type", type},
          {"session", m.session},
          {"reason", m.reason},
          {"frames", m.frames},
          {"plan_file", Nullable(m.plan_file)}};
}

}  // namespace

std::string MessageError::Describe() const {
  return fmt::format("message {}, field {}: expected {}, found {}", line,
                     field.empty() ? "(whole message)" : field, expected, found);
}

ClientMessage ParseClientMessage(std::string_view text, int64_t line) {
  auto object = ReadObject(text, line);
  if (auto* e = std::get_if<MessageError>(&object)) return *e;
  const Json& m = std::get<Json>(object);
  const auto type = m.find("type");
  if (type == m.end()) return Refuse(line, "/type", "\"hello\", \"frame\" or \"end\"", "nothing");
  if (type->is_string()) {
    const std::string& t = type->get_ref<const std::string&>();
    if (t == "frame") return ParseFrameMessage(m, line);
    if (t == "hello") return ParseHello(m, line);
    if (t == "end") return ParseEnd(m, line);
  }
  return Refuse(line, "/type", "\"hello\", \"frame\" or \"end\"", Found(*type));
}

std::string FormatHello(const Hello& hello) {
  Json j = {{"type", "hello"}, {"version", hello.version}};
  if (!hello.object.empty()) j["object"] = hello.object;
  if (!hello.variant.empty()) j["variant"] = hello.variant;
  if (!hello.name.empty()) j["name"] = hello.name;
  if (!hello.predictor.empty()) j["predictor"] = hello.predictor;
  if (!hello.recognizer.empty()) j["recognizer"] = hello.recognizer;
  return Dump(j);
}

std::string FormatFrame(const primitives::RawFrame& frame) {
  return Dump({{"type", "frame"},
               {"time", frame.time},
               {"bend", Group(frame.bend)},
               {"pressure", Group(frame.pressure)},
               {"position", Group(frame.position)},
               {"quaternion", Group(frame.quaternion)}});
}

std::string FormatEnd(const End& end) {
  Json j = {{"type", "end"}};
  if (end.end_s) j["end_s"] = *end.end_s;
  return Dump(j);
}

std::string Format(const Welcome& m) {
  return Dump({{"type", "welcome"},
               {"version", kProtocolVersion},
               {"session", m.session},
               {"object", m.object},
               {"variant", m.variant},
               {"operations", m.operations},
               {"streams", m.streams},
               {"queue_limit", m.queue_limit}});
}

std::string Format(const Primitives& m) {
  Json changes = Json::array();
  for (const auto& c : m.changes) {
    changes.push_back({{"stream", c.stream}, {"symbol", c.symbol}, {"time_s", c.time_s}});
  }
  return Dump({{"type", "primitives"}, {"time_s", m.time_s}, {"changes", std::move(changes)}});
}

std::string Format(const Probabilities& m) {
  Json ops = Json::object();
  for (size_t i = 0; i < m.operations.size() && i < m.values.size(); ++i) {
    ops[m.operations[i]] = m.values[i];
  }
  return Dump({{"type", "probabilities"},
               {"time_s", m.time_s},
               {"window_end_s", m.window_end_s},
               {"operations", std::move(ops)}});
}

std::string Format(const Operation& m) {
  return Dump({{"type", "operation"},
               {"time_s", m.time_s},
               {"operation", m.operation},
               {"location", Nullable(m.location)},
               {"start_s", m.start_s},
               {"score", m.score}});
}

std::string Format(const Plan& m) {
  Json steps = Json::array();
  for (const auto& s : m.steps) {
    steps.push_back({{"operation", s.operation}, {"location", Nullable(s.location)}});
  }
  Json j = {{"type", "plan"}, {"time_s", m.time_s}, {"final", m.final}, {"steps", steps}};
  if (m.final) {
    j["process"] = m.process ? Json(*m.process) : Json(nullptr);
    j["confidence"] = m.confidence;
  }
  return Dump(j);
}

std::string Format(const MessageError& m) {
  return Dump({{"type", "error"},
               {"line", m.line},
               {"field", m.field},
               {"expected", m.expected},
               {"found", m.found},
               {"message", m.Describe()}});
}

std::string Format(const Backpressure& m) {
  return Dump({{"type", "backpressure"}, {"queued", m.queued}, {"limit", m.limit}});
}

std::string Format(const SessionEnd& m) { return Dump(EndJson("end", m)); }
std::string FormatSessionEnd(const SessionEnd& m) { return Dump(EndJson("session_end", m)); }

std::string Format(const SessionStart& m) {
  return Dump({{"type", "session_start"},
               {"session", m.session},
               {"object", m.object},
               {"variant", m.variant},
               {"transport", m.transport}});
}

AssistMessage ParseAssistMessage(std::string_view text, int64_t line, size_t channels) {
  auto object = ReadObject(text, line);
  if (auto* e = std::get_if<MessageError>(&object)) return *e;
  const Json& m = std::get<Json>(object);
  const auto type = m.find("type");
  if (type == m.end()) return Refuse(line, "/type", "\"frame\" or \"end\"", "nothing");
  if (type->is_string() && type->get_ref<const std::string&>() == "end") {
    const ClientMessage end = ParseEnd(m, line);
    if (const auto* e = std::get_if<MessageError>(&end)) return *e;
    return std::get<End>(end);
  }
  if (!type->is_string() || type->get_ref<const std::string&>() != "frame") {
    return Refuse(line, "/type", "\"frame\" or \"end\" (a predictor session)", Found(*type));
  }
  if (auto e = OnlyFields(m, {"type", "time", "values"}, "predictor frame", line)) return *e;
  AssistFrame f;
  if (auto e = ReadTime(m, line, f.time)) return *e;
  const auto values = m.find("values");
  const std::string expected =
      fmt::format("an array of {} numbers (the model's channels)", channels);
  if (values == m.end()) return Refuse(line, "/values", expected, "nothing");
  if (!values->is_array() || values->size() != channels) {
    return Refuse(line, "/values", expected, Found(*values));
  }
  f.values.resize(channels);
  for (size_t i = 0; i < channels; ++i) {
    const Json& v = (*values)[i];
    if (!v.is_number() || !std::isfinite(v.get<double>())) {
      return Refuse(line, fmt::format("/values/{}", i), "a finite number", Found(v));
    }
    f.values[i] = v.get<double>();
  }
  return f;
}

std::string FormatAssistFrame(double time, const std::vector<double>& values) {
  return Dump({{"type", "frame"}, {"time", time}, {"values", values}});
}

std::string Format(const PredictionMessage& m) {
  Json j = {{"type", "prediction"}, {"time_s", m.time_s},         {"frame", m.frame},
            {"node", m.node},       {"label", Nullable(m.label)}, {"next", m.next},
            {"p_next", m.p_next}};
  if (m.has_prediction) {
    j["state"] = m.state;
    j["primitive"] = m.primitive;
    j["mean"] = m.mean;
    j["covariance"] = m.covariance;
  } else {
    for (const char* k : {"state", "primitive", "mean", "covariance"}) j[k] = nullptr;
  }
  j["values"] = m.values;
  return Dump(j);
}

std::string Format(const PredictorWelcome& m) {
  return Dump({{"type", "welcome"},
               {"version", kProtocolVersion},
               {"session", m.session},
               {"predictor", m.predictor},
               {"channels", m.channels},
               {"horizon_frames", m.horizon_frames},
               {"queue_limit", m.queue_limit}});
}

std::string Format(const GestureMessage& m) {
  return Dump({{"type", "gesture"}, {"frame", m.frame}, {"label", m.label}, {"id", m.id}});
}

std::string Format(const RecognizerWelcome& m) {
  return Dump({{"type", "welcome"},
               {"version", kProtocolVersion},
               {"session", m.session},
               {"recognizer", m.recognizer},
               {"level", m.level},
               {"channels", m.channels},
               {"labels", m.labels},
               {"latency_frames", m.latency_frames},
               {"queue_limit", m.queue_limit}});
}

}  // namespace apprentice::serve
