// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The message schema v1 of `apprentice serve` (docs/serve.md section 2,
/// docs/schemas/serve-message-v1.schema.json): one JSON object per WebSocket
/// text message (or, on the plain-TCP listener, per output line). Clients send
/// `hello`, `frame` and `end`; the server answers with `welcome`,
/// `primitives`, `probabilities`, `operation`, `plan`, `error`,
/// `backpressure` and `end`, and sends watchers `session_start` and
/// `session_end`. Parsing never throws on bad input: a hostile message is a
/// MessageError value (a message number, a JSON pointer, expected versus
/// found), answered on its session while the session goes on.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "apprentice/primitives/live_streams.h"

namespace apprentice::serve {

/// The schema version every message of this header speaks.
inline constexpr int kProtocolVersion = 1;

/// {"type":"hello","version":1,"object":"bottle_big","variant":"small","name":"glove-1"}
/// Optional; only as a session's first message. `object` may be left out when
/// the WebSocket URL names it (/ws?object=NAME); `variant` and `name` (a
/// label shown in /sessions, never used as a path) are optional.
struct Hello {
  int version = kProtocolVersion;
  std::string object;
  std::string variant;
  std::string name;
  /// A seed-004 predictor session instead of an object's (docs/serve.md
  /// section 8); /ws?predictor=NAME names it too. Exclusive with `object`.
  std::string predictor;
  /// A seed-001 recogniser session (docs/serve.md section 8);
  /// /ws?recognizer=NAME names it too. Exclusive with `object` and `predictor`.
  std::string recognizer;
};

/// {"type":"frame","time":0.15,"bend":[5 x number|null],"pressure":[5],
///  "position":[3],"quaternion":[4]}
/// One glove + tracker frame (the 18 fields of pbd::kLiveHeader). A null
/// element, or a group left out, is a missing value (NaN), as an empty CSV
/// field; `time` is required and finite.
struct Frame {
  primitives::RawFrame frame;
};

/// {"type":"end"} or {"type":"end","end_s":12.3}: the stream is over; the
/// server finishes the segmentation, sends the final plan and `end`, writes
/// the plan file and closes.
struct End {
  std::optional<double> end_s;
};

/// Why a client message was refused. `line` is the message's 1-based number
/// on its session (the line number on the TCP listener); `field` a JSON
/// pointer ("/bend/2", "" for the whole message).
struct MessageError {
  int64_t line = 0;
  std::string field;
  std::string expected;
  std::string found;

  /// "message 3, field /bend/2: expected a number or null, found \"x\"".
  std::string Describe() const;
};

using ClientMessage = std::variant<Hello, Frame, End, MessageError>;

/// Parses one client message (`line` = its number, for the error) with
/// io::ParseJson. Never throws for any input bytes; refuses invalid JSON or
/// UTF-8, a duplicated key, a nesting deeper than io::kMaxJsonDepth, an
/// unknown type or field, a wrong array length, a non-finite or non-number
/// value.
ClientMessage ParseClientMessage(std::string_view text, int64_t line);

/// The client side (the replay client and the tests): one message each.
std::string FormatHello(const Hello& hello);
std::string FormatFrame(const primitives::RawFrame& frame);
std::string FormatEnd(const End& end = {});

// ---- Server messages: each Format* returns one JSON object as text. ----

/// {"type":"welcome","version":1,"session":"s1","object":..,"variant":..,
///  "operations":[codes],"streams":[primitive stream names],"queue_limit":N}
struct Welcome {
  std::string session;
  std::string object;
  std::string variant;
  std::vector<std::string> operations;
  std::vector<std::string> streams;
  int64_t queue_limit = 0;
};
std::string Format(const Welcome& m);

/// One primitive change: stream `stream` shows `symbol` from `time_s` on.
struct PrimitiveChange {
  std::string stream;
  std::string symbol;
  double time_s = 0;
};
/// {"type":"primitives","time_s":now,"changes":[{"stream","symbol","time_s"}]}
/// Only the changes that became known with this frame.
struct Primitives {
  double time_s = 0;
  std::vector<PrimitiveChange> changes;
};
std::string Format(const Primitives& m);

/// {"type":"probabilities","time_s":now,"window_end_s":t,"operations":{code:p}}
/// The fitted transition probability (seed 003 Algorithm 1) of every
/// operation at the end of the last segmented window; sent when a window was
/// segmented.
struct Probabilities {
  double time_s = 0;
  double window_end_s = 0;
  std::vector<std::string> operations;
  std::vector<double> values;
};
std::string Format(const Probabilities& m);

/// {"type":"operation","time_s":now,"operation":code,"location":area|null,
///  "start_s":..,"score":..}: one committed operation (final, sent once).
struct Operation {
  double time_s = 0;
  std::string operation;
  std::string location;  ///< "" -> null
  double start_s = 0;
  double score = 0;
};
std::string Format(const Operation& m);

/// {"type":"plan","time_s":now,"final":false,"steps":[{"operation","location"}]}
/// Sent when the running plan changed; with "final":true (and "process",
/// "confidence", the Algorithm 2 classification) once at the session's end.
struct PlanStep {
  std::string operation;
  std::string location;
};
struct Plan {
  double time_s = 0;
  bool final = false;
  std::vector<PlanStep> steps;
  std::optional<std::string> process;  ///< final only; nullopt = rejected
  double confidence = 0;               ///< final only
};
std::string Format(const Plan& m);

/// {"type":"error","line":N,"field":"/bend/2","expected":..,"found":..,"message":..}
/// The session goes on.
std::string Format(const MessageError& m);

/// {"type":"backpressure","queued":N,"limit":L}: the client reads too slowly;
/// at `limit` queued messages it is dropped (end reason "slow").
struct Backpressure {
  int64_t queued = 0;
  int64_t limit = 0;
};
std::string Format(const Backpressure& m);

/// {"type":"end","session":"s1","reason":..,"frames":N,"plan_file":name|null}
/// reason: "client" (end message or close), "idle" (idle timeout), "slow"
/// (queue limit), "shutdown" (SIGTERM), "error" (an unrecoverable error, such
/// as a line over the limit).
struct SessionEnd {
  std::string session;
  std::string reason;
  int64_t frames = 0;
  std::string plan_file;  ///< the file name inside --plans, "" -> null
};
std::string Format(const SessionEnd& m);

/// Watchers of /ws/watch (no session): {"type":"session_start","session",
/// "object","variant","transport":"ws"|"tcp"}; a session's end is its
/// SessionEnd with "type":"session_end".
struct SessionStart {
  std::string session;
  std::string object;
  std::string variant;
  std::string transport;
};
std::string Format(const SessionStart& m);
std::string FormatSessionEnd(const SessionEnd& m);

// ---- Seed 004 predictor sessions (/ws?predictor=NAME; docs/serve.md section 8).
// Optional additions to v1: a pbd session never sees them, so v1 clients are
// unaffected and the version stays 1. ----

/// {"type":"frame","time":0.05,"values":[D numbers]}: one frame of the
/// assist layout (io/assist_frames.h: the model's channels in its order).
struct AssistFrame {
  double time = 0;
  std::vector<double> values;
};

using AssistMessage = std::variant<AssistFrame, End, MessageError>;

/// Parses one message of a predictor session: a frame of exactly `channels`
/// finite values, or `end`. Never throws; refuses as ParseClientMessage does.
AssistMessage ParseAssistMessage(std::string_view text, int64_t line, size_t channels);
std::string FormatAssistFrame(double time, const std::vector<double>& values);

/// {"type":"prediction","time_s":t,"frame":n,"node":id,"label":text|null,
///  "next":id,"p_next":p,"state":s|null,"primitive":k|null,"mean":[D]|null,
///  "covariance":[[D]]|null,"values":[D]}: seed 004's answer to one frame:
/// the recognised top-level node (-1: none yet), the graph's next node, the
/// eq. 2 prediction at the model's horizon (absent until a primitive is
/// known), and the frame's own values (so that a watcher, which sees no
/// client message, can plot the frames against the predictions).
struct PredictionMessage {
  double time_s = 0;
  int64_t frame = 0;
  int32_t node = -1;
  std::string label;  ///< "" -> null
  int32_t next = -1;
  double p_next = 0;
  bool has_prediction = false;
  int32_t state = 0;
  int32_t primitive = 0;
  std::vector<double> mean;
  std::vector<std::vector<double>> covariance;
  std::vector<double> values;
};
std::string Format(const PredictionMessage& m);

/// {"type":"welcome","version":1,"session":"s1","predictor":NAME,
///  "channels":[names],"horizon_frames":L,"queue_limit":N}: a predictor
/// session's welcome; L is the prediction horizon in frames (a prediction at
/// frame n is of frame n + L).
struct PredictorWelcome {
  std::string session;
  std::string predictor;
  std::vector<std::string> channels;
  double horizon_frames = 0;
  int64_t queue_limit = 0;
};
std::string Format(const PredictorWelcome& m);

// ---- Seed 001 recogniser sessions (/ws?recognizer=NAME; docs/serve.md
// section 8): the same assist frames in, optional additions to v1 out.

/// {"type":"gesture","frame":n,"label":NAME,"id":k}: the label decided for
/// input frame n (0-based), `latency` frames after it arrived (or at the end).
struct GestureMessage {
  int64_t frame = 0;
  int32_t id = 0;
  std::string label;
};
std::string Format(const GestureMessage& m);

/// {"type":"welcome","version":1,"session":"s1","recognizer":NAME,
///  "level":L,"channels":[names],"labels":[names],"latency_frames":n,
///  "queue_limit":N}: a recogniser session's first message.
struct RecognizerWelcome {
  std::string session;
  std::string recognizer;
  std::string level;
  std::vector<std::string> channels;
  std::vector<std::string> labels;
  int64_t latency_frames = 0;
  int64_t queue_limit = 0;
};
std::string Format(const RecognizerWelcome& m);

}  // namespace apprentice::serve
