// SPDX-License-Identifier: Apache-2.0
// `apprentice pbd live`: glove + tracker frames as CSV lines from stdin or a
// TCP socket on localhost (seed 003 section 3.3 reads the devices over a socket
// every 0.15 s); prints every operation once, as it is committed, and the
// action plan once, at the end. The segmentation is the library's pbd::LiveSegmenter; this
// file only reads lines and prints.

#include <algorithm>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/live.h"
#include "apprentice/pbd/live_input.h"
#include "apprentice/pbd/process.h"
#include "apprentice/pbd/system.h"
#include "context.h"
#include "line_source.h"
#include "paths.h"

namespace apprentice::cli {

void AddLive(CLI::App& parent, Context& context) {
  struct Options {
    std::string root, object, plan, variant;
    int port = 0;
    pbd::LiveOptions live;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = parent.add_subcommand(
      "live", "Recognise operations while they are performed (frames from stdin or TCP)");
  cmd->footer(fmt::format(R"(Reads one glove + tracker frame per line, as CSV:
  {}
(bending in degrees, pressure in newtons, wrist position in metres, orientation quaternion;
an empty field is a missing value; the columns of a sensor group that ROOT's primitives.json
leaves out of streams.sensors are ignored, empty or not; a first line starting with "time"
is a header; a line longer than APPRENTICE_MAX_LINE_MIB, default 4 MiB, or a NUL byte ends
the run). With --port, listens on 127.0.0.1:PORT and reads one connection (for many
clients at once, with timeouts and limits, use apprentice serve --tcp-port). Algorithm 1 runs
on a sliding --window of the last seconds at every 0.15 s step; an operation is printed once
its start is older than --lag seconds, unless the same operation starting within --lag / 2
was printed before (docs/pbd.md section 5.2). With a --window and a --lag longer than the
recording, every operation is decided at the end on the whole recording: the plan is that
of pbd classify --plan of the same recording, except that an operation repeated within
--lag / 2 (such as a regrasp) is dropped. At the end of input the running action plan is
classified (Algorithm 2) and printed, or written to --plan. Each operation is printed once,
when committed; the plan once, at the end. The actuation points use the
length of --variant (an object of several sizes), else the object's length_m.

Examples:
  apprentice pbd live pbd-data --object bottle_big < frames.csv
  apprentice pbd live pbd-data --object bottle_big --port 5005 --plan plan.json
  apprentice pbd live my-data --object bottle --variant small --plan plan.json < frames.csv)",
                          pbd::kLiveHeader));
  cmd->add_option("ROOT", o->root, "Information-system folder (trained)")->required();
  cmd->add_option("--object", o->object, "Object being manipulated")->required();
  cmd->add_option("--port", o->port, "Listen on 127.0.0.1:PORT instead of reading stdin")
      ->check(CLI::Range(1, 65535));
  cmd->add_option("--window", o->live.window_s, "Sliding window, seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--lag", o->live.lag_s, "Decision lag, seconds")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--variant", o->variant,
                  "The object's variant being manipulated (object.json \"variants\"): its "
                  "length places the actuation points (default: the object's length_m)");
  cmd->add_option("--plan", o->plan, "Write the final action plan JSON here");
  cmd->add_flag("--json", o->json, "Print each committed operation as one JSON line");
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"--plan", o->plan}}, TreeFiles(o->root));
    const pbd::InformationSystem system = pbd::OpenInformationSystem(o->root, context.reporter);
    const pbd::ObjectEntry& entry = system.object(o->object);
    const pbd::ObjectSystem trained = pbd::LoadObjectSystem(system, entry);
    // A usage error (exit 2) naming the object's variants, before any input is read.
    if (!o->variant.empty()) {
      std::vector<std::string> names;
      for (const auto& v : entry.spec.variants) names.push_back(fmt::format("\"{}\"", v.name));
      if (std::find(names.begin(), names.end(), fmt::format("\"{}\"", o->variant)) == names.end()) {
        throw CLI::ValidationError(
            "--variant",
            names.empty()
                ? fmt::format("object \"{}\" has no variants, found \"{}\"", o->object, o->variant)
                : fmt::format("object \"{}\" has no variant \"{}\", "
                              "expected one of {}",
                              o->object, o->variant, fmt::join(names, ", ")));
      }
    }
    pbd::LiveOptions live_options = o->live;
    live_options.variant = o->variant;
    live_options.streams = system.config.streams;
    live_options.streams.stream_files.clear();
    pbd::Validate(live_options);
    pbd::LiveSegmenter live(trained.model, entry.spec, system.workbench, system.config.thresholds,
                            live_options);
    LineSource source = o->port > 0 ? LineSource::Tcp(o->port) : LineSource::Stdin();
    const auto& ops = trained.model.operations();
    auto announce = [&](const std::vector<pbd::SegmentedOperation>& committed, double now) {
      for (const auto& op : committed) {
        const std::string& code = ops[static_cast<size_t>(op.operation)];
        if (o->json) {
          io::Json j = {
              {"time_s", now},
              {"operation", code},
              {"location", op.location.empty() ? io::Json(nullptr) : io::Json(op.location)},
              {"start_s", op.start_s},
              {"score", op.score}};
          fmt::print("{}\n", j.dump());
        } else {
          // Only what changed: the operation; the plan is printed once, at the end.
          fmt::print("{:8.2f} s  {:<3} at {:<3} started {:.2f} s  score {:.3f}\n", now, code,
                     op.location.empty() ? "-" : op.location, op.start_s, op.score);
        }
        std::fflush(stdout);
      }
    };
    int64_t number = 0;  // Line number, for positions.
    int64_t frames = 0;  // Lines that were frames: neither the header nor empty.
    double last_time = 0;
    while (auto line = source.Next()) {
      ++number;
      if (line->empty() || (number == 1 && line->rfind("time", 0) == 0)) continue;
      const primitives::RawFrame frame = pbd::ParseLiveFrame(*line, source.name(), number);
      try {
        announce(live.Push(frame), frame.time);
      } catch (const InvalidArgument& e) {
        ThrowInputError(Location{.file = source.name(), .line = number, .column = 1}, e.what());
      }
      last_time = frame.time;
      ++frames;
    }
    if (frames == 0)
      throw InvalidArgument(fmt::format("{}: no frames, expected CSV lines", source.name()));
    announce(live.Finish(), last_time);
    // The running plan as a process (seed 003 Algorithm 2) and an action plan.
    const pbd::ActionPlan plan = pbd::LivePlan(live, entry.spec, trained.confusion.counts);
    if (!o->plan.empty()) pbd::WriteActionPlan(o->plan, plan);
    if (!o->json && !context.quiet) {
      std::string steps;
      for (const auto& s : live.RunningPlan()) steps += (steps.empty() ? "" : "-") + s.operation;
      fmt::print("plan: {}\n", steps.empty() ? std::string("(no operation)") : steps);
      fmt::print("process: {} (confidence {:.1f} %), {} frames, {} windows segmented\n",
                 plan.process ? *plan.process : std::string("none (rejected)"),
                 100 * plan.confidence, frames, live.segmentations());
    }
  });
}

}  // namespace apprentice::cli
