// SPDX-License-Identifier: Apache-2.0
// `apprentice stream`: the replay client of `apprentice serve` (serve/replay.h;
// docs/serve.md, "Replay client").

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/serve/replay.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

struct StreamSettings {
  std::string source, object, json;
  serve::ReplayOptions replay;
};

// The runs of one label in a recogniser session's gestures: "G1-G3-G2" (the
// first 8, then "-..."), and their number.
std::pair<std::string, int64_t> Runs(const std::vector<serve::GestureMessage>& gestures) {
  std::string runs;
  int64_t count = 0;
  for (size_t k = 0; k < gestures.size(); ++k) {
    if (k > 0 && gestures[k].label == gestures[k - 1].label) continue;
    if (++count <= 8) runs += fmt::format("{}{}", runs.empty() ? "" : "-", gestures[k].label);
  }
  if (count > 8) runs += "-...";
  return {runs.empty() ? "(none)" : runs, count};
}

// One session's line: what it sent and what the server answered.
std::string SessionLine(const serve::ReplaySession& session, const serve::ReplayOptions& o) {
  const std::string id = session.session.empty() ? "-" : session.session;
  const std::string errors =
      session.errors.empty() ? "" : fmt::format(", {} errors", session.errors.size());
  if (!o.predictor.empty()) {
    return fmt::format(
        "{} {} (predictor {}): {} frames sent, {} predictions ({} with a predicted "
        "motion){}",
        id, session.recording, o.predictor, session.frames_sent, session.predictions,
        session.predicted, errors);
  }
  if (!o.recognizer.empty()) {
    const auto [runs, count] = Runs(session.gestures);
    return fmt::format("{} {} (recognizer {}): {} frames sent, {} gestures, {} segments {}{}", id,
                       session.recording, o.recognizer, session.frames_sent,
                       session.gestures.size(), count, runs, errors);
  }
  std::string plan;
  for (const serve::PlanStep& step : session.plan) {
    plan += fmt::format("{}{}{}", plan.empty() ? "" : "-", step.operation,
                        step.location.empty() ? "" : "@" + step.location);
  }
  return fmt::format(
      "{} {} ({}): {} frames sent, {} operations, plan {}{}{}", id, session.recording,
      session.object, session.frames_sent, session.operations.size(),
      plan.empty() ? "(empty)" : plan,
      session.plan_final ? fmt::format(", process {}", session.process.value_or("rejected")) : "",
      errors);
}

void RunStream(const StreamSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"--json", s.json}}, InputFiles(s.source));
  serve::Validate(s.replay);
  const bool assist = !s.replay.predictor.empty() || !s.replay.recognizer.empty();
  const std::vector<serve::ReplayRecording> recordings =
      assist ? serve::ReadAssistReplaySource(s.source, context.reporter)
             : serve::ReadReplaySource(s.source, s.object, context.reporter);
  const serve::ReplayResult r = serve::Replay(recordings, s.replay, context.reporter);
  int failures = 0;
  for (const serve::ReplaySession& session : r.sessions) failures += !session.failure.empty();
  if (s.json != "-") {
    for (const serve::ReplaySession& session : r.sessions) {
      fmt::print("{}\n", SessionLine(session, s.replay));
      if (!session.failure.empty()) fmt::print("  failed: {}\n", session.failure);
    }
    fmt::print("{} sessions, {} frames sent in {:.1f} s\n", r.sessions.size(), r.frames_sent,
               r.elapsed_s);
  }
  if (!s.json.empty()) WriteJsonOutput(s.json, serve::ToJson(r));
  if (failures > 0) {
    throw Error(fmt::format("{} of {} sessions failed (see above)", failures, r.sessions.size()));
  }
}

}  // namespace

void AddStreamCommand(CLI::App& app, Context& context) {
  auto s = std::make_shared<StreamSettings>();
  CLI::App* cmd = app.add_subcommand(
      "stream", "Replay recordings to an `apprentice serve` as live streams (a replay client)");
  cmd->footer(R"(SOURCE is an information system (its process recordings, each session
naming its object) or a dataset folder (every demonstration; its object from
its "object" metadata, else --object). Session i plays recording i mod the
number of recordings, paced by a monotonic clock at --rate times the
recording's own speed (0 = as fast as the server takes frames). It prints one
line per session (frames sent, operations committed, the plan) and exits 1 if
any session failed (refused, or ended by the server before its end).
With --predictor NAME, SOURCE is a dataset folder (as assist learn reads it)
and every session is a predictor session (/ws?predictor=NAME): each frame is
the channels of the recording's primary stream that the server's welcome
names, in that order; --json then counts the predictions received.
With --recognizer NAME, likewise every session is a seed-001 recogniser
session (/ws?recognizer=NAME) sending the recogniser's input channels; each
line counts the gestures received (one per frame) and their segments, and
--json lists every gesture (frame, label, id).
docs/serve.md, "Replay client".

Examples:
  apprentice stream pbd-data --to ws://127.0.0.1:8080
  apprentice stream pbd-data --to ws://127.0.0.1:8080 --rate 0 --sessions 32 --json out.json
  apprentice stream icsc-data --to ws://127.0.0.1:8080 --predictor tree --json out.json
  apprentice stream jigsaws-kt --to ws://127.0.0.1:8080 --recognizer kt --rate 0 --json out.json)");
  cmd->add_option("SOURCE", s->source, "Information system or dataset folder")->required();
  cmd->add_option("--to", s->replay.url, "Server: ws://HOST:PORT[/PATH] (path default /ws)")
      ->required();
  cmd->add_option("--rate", s->replay.rate,
                  "Speed: 1 = real time, 2 = twice as fast, 0 = as fast as possible")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--sessions", s->replay.sessions,
                  "Sessions at once (0 = one per recording; more repeat the recordings)")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  cmd->add_option("--repeat", s->replay.repeat,
                  "Play each session's recording this many times back to back (long runs)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--timeout", s->replay.timeout_s,
                  "Seconds to wait for a connection, and for the server's end after a stream's end")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  CLI::Option* object =
      cmd->add_option("--object", s->object,
                      "Object of a dataset's demonstrations without an \"object\" metadata value");
  CLI::Option* predictor =
      cmd->add_option("--predictor", s->replay.predictor,
                      "Play a dataset's recordings to this seed-004 predictor of the server")
          ->excludes(object);
  cmd->add_option("--recognizer", s->replay.recognizer,
                  "Play a dataset's recordings to this seed-001 recogniser of the server")
      ->excludes(object)
      ->excludes(predictor);
  cmd->add_option("--json", s->json,
                  "Write what was sent and received as JSON to FILE ('-' = stdout only)");
  cmd->callback([&context, s] { RunStream(*s, context); });
}

}  // namespace apprentice::cli
