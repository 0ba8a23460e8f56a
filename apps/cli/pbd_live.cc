// SPDX-License-Identifier: Apache-2.0
// `apprentice pbd live`: glove + tracker frames as CSV lines from stdin or a
// TCP socket on localhost (seed 003 section 3.3 reads the devices over a socket
// every 0.15 s); prints every operation as it is recognised and the running
// action plan. The segmentation is the library's pbd::LiveSegmenter; this
// file only reads lines and prints.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/live.h"
#include "apprentice/pbd/process.h"
#include "apprentice/pbd/system.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

constexpr int kFields = 18;
constexpr std::string_view kHeader =
    "time,bend_thumb,bend_index,bend_middle,bend_ring,bend_little,press_thumb,press_index,"
    "press_middle,press_ring,press_little,pos_x,pos_y,pos_z,quat_w,quat_x,quat_y,quat_z";

// A source of lines: stdin, or one accepted TCP connection on 127.0.0.1.
class LineSource {
 public:
  static LineSource Stdin() { return LineSource(-1, "<stdin>"); }

  static LineSource Tcp(int port) {
    const int server = ::socket(AF_INET, SOCK_STREAM, 0);
    if (server < 0) throw IoError(fmt::format("socket: {}", std::strerror(errno)));
    const int yes = 1;
    ::setsockopt(server, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // localhost only
    if (::bind(server, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
        ::listen(server, 1) != 0) {
      const std::string why = std::strerror(errno);
      ::close(server);
      throw IoError(fmt::format("--port {}: cannot listen on 127.0.0.1:{}: {}", port, port, why));
    }
    std::fprintf(stderr, "listening on 127.0.0.1:%d\n", port);
    const int client = ::accept(server, nullptr, nullptr);
    ::close(server);
    if (client < 0) throw IoError(fmt::format("accept: {}", std::strerror(errno)));
    return LineSource(client, fmt::format("tcp:{}", port));
  }

  LineSource(LineSource&& o) noexcept
      : fd_(o.fd_), name_(std::move(o.name_)), buffer_(std::move(o.buffer_)) {
    o.fd_ = -1;
  }
  ~LineSource() {
    if (fd_ >= 0) ::close(fd_);
  }

  const std::string& name() const { return name_; }

  // The next line without its end, or nullopt at the end of input.
  std::optional<std::string> Next() {
    if (fd_ < 0) {
      std::string line;
      if (!std::getline(std::cin, line)) return std::nullopt;
      return line;
    }
    for (;;) {
      if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) throw IoError(fmt::format("{}: {}", name_, std::strerror(errno)));
      if (n == 0) {
        if (buffer_.empty()) return std::nullopt;
        std::string line = std::move(buffer_);
        buffer_.clear();
        return line;
      }
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }

 private:
  LineSource(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  int fd_;
  std::string name_;
  std::string buffer_;
};

// One CSV line -> a frame; an empty field is a missing value (NaN).
primitives::RawFrame ParseFrame(std::string_view line, const std::string& source, int64_t number) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::vector<double> values;
  size_t begin = 0;
  int column = 1;
  for (;;) {
    const size_t end = std::min(line.find(',', begin), line.size());
    std::string_view field = line.substr(begin, end - begin);
    while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
    while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
    double v = std::numeric_limits<double>::quiet_NaN();
    if (!field.empty()) {
      auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
      // "nan" (as our CSV writer spells a missing value) is missing too.
      if (ec != std::errc() || ptr != field.data() + field.size() || std::isinf(v)) {
        ThrowInputError(
            Location{.file = source, .line = number, .column = static_cast<int64_t>(begin + 1)},
            fmt::format("field {} is {}, expected a finite number or an empty field "
                        "(missing)",
                        column, QuoteFound(field)));
      }
    }
    if (column == 1 && std::isnan(v)) {
      ThrowInputError(Location{.file = source, .line = number, .column = 1},
                      "the time is empty, expected seconds");
    }
    values.push_back(v);
    if (end == line.size()) break;
    begin = end + 1;
    ++column;
  }
  if (static_cast<int>(values.size()) != kFields) {
    ThrowInputError(Location{.file = source, .line = number, .column = 1},
                    fmt::format("{} fields, expected {}: {}", values.size(), kFields, kHeader));
  }
  primitives::RawFrame f;
  f.time = values[0];
  for (size_t i = 0; i < 5; ++i) {
    f.bend[i] = values[1 + i];
    f.pressure[i] = values[6 + i];
  }
  for (size_t i = 0; i < 3; ++i) f.position[i] = values[11 + i];
  for (size_t i = 0; i < 4; ++i) f.quaternion[i] = values[14 + i];
  return f;
}

}  // namespace

void AddLive(CLI::App& parent, Context& context) {
  struct Options {
    std::string root, object, plan;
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
an empty field is a missing value; a first line starting with "time" is a header). With
--port, listens on 127.0.0.1:PORT and reads one connection. Algorithm 1 runs on a sliding
--window of the last seconds at every 0.15 s step; an operation is printed once its start
is older than --lag seconds (docs/algorithms.md, "Live recognition"). At the end of input
the running action plan is classified (Algorithm 2) and printed, or written to --plan.

Examples:
  apprentice pbd live pbd-data --object bottle_big < frames.csv
  apprentice pbd live pbd-data --object bottle_big --port 5005 --plan plan.json)",
                          kHeader));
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
  cmd->add_option("--plan", o->plan, "Write the final action plan JSON here");
  cmd->add_flag("--json", o->json, "Print each committed operation as one JSON line");
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"--plan", o->plan}}, TreeFiles(o->root));
    const pbd::InformationSystem system = pbd::OpenInformationSystem(o->root);
    const pbd::ObjectEntry& entry = system.object(o->object);
    const pbd::ObjectSystem trained = pbd::LoadObjectSystem(system, entry);
    pbd::LiveOptions live_options = o->live;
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
          fmt::print("{:8.2f} s  {:<3} at {:<3} started {:.2f} s  score {:.3f}   plan: ", now, code,
                     op.location.empty() ? "-" : op.location, op.start_s, op.score);
          std::string plan;
          for (const auto& s : live.RunningPlan()) {
            plan += (plan.empty() ? "" : "-") + s.operation;
          }
          fmt::print("{}\n", plan);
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
      const primitives::RawFrame frame = ParseFrame(*line, source.name(), number);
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
    std::vector<int32_t> seg;
    std::vector<std::string> locations;
    for (const auto& op : live.committed()) {
      seg.push_back(op.operation);
      locations.push_back(op.location);
    }
    const pbd::ProcessClassification c =
        pbd::ClassifyProcess(seg, locations, entry.spec, trained.confusion.counts);
    pbd::Segmentation segmentation;
    segmentation.operations = live.committed();
    const pbd::ActionPlan plan = pbd::MakeActionPlan(entry.spec, segmentation, c, live.recording());
    if (!o->plan.empty()) pbd::WriteActionPlan(o->plan, plan);
    if (!o->json && !context.quiet) {
      fmt::print("process: {} (confidence {:.1f} %), {} frames, {} windows segmented\n",
                 plan.process ? *plan.process : std::string("none (rejected)"),
                 100 * plan.confidence, frames, live.segmentations());
    }
  });
}

}  // namespace apprentice::cli
