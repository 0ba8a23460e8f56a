// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The replay client of `apprentice stream` (docs/serve.md, "Replay client"):
/// plays recorded glove + tracker demonstrations to an `apprentice serve`
/// WebSocket as live streams -- N sessions at once, each paced by a monotonic
/// clock at `rate` times the recording's own speed -- and collects what the
/// server sends back (committed operations, the plan, errors; a predictor
/// session's predictions, a recogniser session's gestures). For tests,
/// benchmarks and users without hardware.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"
#include "apprentice/io/json.h"
#include "apprentice/primitives/live_streams.h"
#include "apprentice/serve/protocol.h"

namespace apprentice::serve {

/// One recording to play: its frames and the object the session names.
struct ReplayRecording {
  std::string id;                            ///< The demonstration's id (the session's `name`).
  std::string object;                        ///< The object named in the session's `hello`.
  std::string variant;                       ///< "" = the object's own.
  std::vector<primitives::RawFrame> frames;  ///< Strictly increasing times.
  /// The recording's end (its primary stream's end_time()), sent in `end`
  /// so that the server's final segmentation equals the batch one.
  double end_s = 0;
  /// Predictor and recogniser recordings only (ReadAssistReplaySource;
  /// `frames` is then empty): the primary stream, whose channels a session
  /// sends in the order the server's welcome names them (io/assist_frames.h:
  /// seed 004's frames, which seed 001's recogniser sessions take too).
  std::optional<TimeSeries> assist;
};

/// Reads the recordings of `source`:
/// - an information system (a folder with information-system.json, as
///   `pbd generate` or `pbd import` write it): its *process* recordings
///   (dataset.json entries with a `process` metadata value), each naming its
///   object by its `object` metadata;
/// - a dataset folder (dataset.json): every demonstration, its object from
///   its `object` metadata or else `default_object`.
/// A frame's sensor group (glove: bend + pressure, position, orientation)
/// whose channels the recording lacks is sent as missing (null).
/// @throws InputError for an unreadable source, a demonstration without an
///   object (and no default_object), a recording without frames or whose
///   channels are in streams of other times (naming the demonstration).
std::vector<ReplayRecording> ReadReplaySource(const std::string& source,
                                              const std::string& default_object = "",
                                              Reporter* reporter = nullptr);

/// Reads the recordings of a dataset folder (dataset.json, as `apprentice
/// assist learn` or `recognize run` read it) for a predictor or recogniser
/// session: every demonstration's
/// primary stream, all its channels (a session sends those the predictor
/// names, in its order; a recording without one of them fails that session).
/// @throws InputError for an unreadable dataset, no demonstration, or a
///   recording without frames (naming the demonstration).
std::vector<ReplayRecording> ReadAssistReplaySource(const std::string& source,
                                                    Reporter* reporter = nullptr);

struct ReplayOptions {
  /// The server: `ws://HOST:PORT` or `ws://HOST:PORT/PATH` (path default /ws).
  std::string url;
  /// Speed: 1 = real time, 2 = twice as fast, 0 = as fast as the socket
  /// takes frames (no pacing).
  double rate = 1;
  /// Sessions at once; session i plays recording i mod the number of
  /// recordings. 0 = one session per recording.
  int sessions = 0;
  /// Each session plays its recording this many times back to back (times
  /// shifted by the recording's length each time), for long load runs.
  int repeat = 1;
  /// After a session's `end`, how long to wait for the server's `end`, and
  /// the longest a connection attempt may take, seconds.
  double timeout_s = 30;
  /// "" = pbd sessions (each recording names its object); else every session
  /// is a predictor session of this name (/ws?predictor=NAME; the recordings
  /// of ReadAssistReplaySource).
  std::string predictor;
  /// Likewise a seed-001 recogniser session of this name (/ws?recognizer=NAME;
  /// the recordings of ReadAssistReplaySource). Exclusive with `predictor`.
  std::string recognizer;
};

/// @throws InvalidArgument for a URL that is not ws://HOST:PORT[/PATH], a
///   negative or non-finite rate, sessions < 0, repeat < 1, timeout_s <= 0,
///   both a predictor and a recognizer.
void Validate(const ReplayOptions& options);

/// What one session sent and received.
struct ReplaySession {
  std::string recording;  ///< ReplayRecording::id.
  std::string object;
  std::string session;  ///< The server's id (welcome), "" if none came.
  int64_t frames_sent = 0;
  int64_t messages_received = 0;
  std::vector<Operation> operations;  ///< Committed operations, in arrival order.
  std::vector<PlanStep> plan;         ///< The last plan received (the final one at the end).
  bool plan_final = false;
  std::optional<std::string> process;  ///< The final plan's process (nullopt: rejected or none).
  double confidence = 0;
  std::vector<std::string> errors;  ///< Every `error` message's text.
  int64_t backpressure = 0;         ///< `backpressure` messages.
  /// Predictor sessions: `prediction` messages received, and those of them
  /// with a predicted motion (a non-null mean).
  int64_t predictions = 0;
  int64_t predicted = 0;
  /// Recogniser sessions: every `gesture` message (the label decided for
  /// input frame `frame`), in arrival order, which is frame order.
  std::vector<GestureMessage> gestures;
  /// How late the most delayed frame was sent after its due time, seconds
  /// (paced sessions; 0 with rate 0): near 0 while the client and the server
  /// keep up, growing when either falls behind.
  double max_lag_s = 0;
  std::string end_reason;      ///< The server's `end` reason; "" = none came (see `failure`).
  int64_t server_frames = -1;  ///< Frames the server counted (its `end`), -1 = unknown.
  std::string failure;         ///< A connection or protocol failure on the client side, "" = none.
};

struct ReplayResult {
  std::string predictor;    ///< ReplayOptions::predictor.
  std::string recognizer;   ///< ReplayOptions::recognizer.
  int64_t frames_sent = 0;  ///< The total over every session.
  double elapsed_s = 0;     ///< Wall-clock time of the whole replay.
  std::vector<ReplaySession> sessions;
};

/// Plays the recordings (each session on its own WebSocket, all from one
/// thread with asynchronous I/O) and returns once every session has ended.
/// A session's failure (refused connection, the server closing early) is
/// recorded in ReplaySession::failure; the others go on. Progress goes to
/// `reporter` (null-safe) from the calling thread.
/// @throws InvalidArgument as Validate, or for no recordings.
ReplayResult Replay(const std::vector<ReplayRecording>& recordings, const ReplayOptions& options,
                    Reporter* reporter = nullptr);

/// The `--json` form: {"frames_sent", "elapsed_s", "sessions": [{"recording",
/// "object", "session", "frames_sent", "server_frames", "messages_received",
/// "operations": [{"operation", "location", "start_s", "score"}], "plan":
/// [{"operation", "location"}], "plan_final", "process", "confidence",
/// "errors", "backpressure", "max_lag_s", "end_reason", "failure"}]}; a
/// predictor replay's sessions also hold "predictor", "predictions" and
/// "predicted", and the top level "predictions" (the total); a recogniser
/// replay's sessions "recognizer" and "gestures" ([{"frame", "label", "id"}],
/// as received), and the top level "gestures" (their total).
io::Json ToJson(const ReplayResult& result);

}  // namespace apprentice::serve
