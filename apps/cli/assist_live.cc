// SPDX-License-Identifier: Apache-2.0
// `apprentice assist live`: seed 004's online learning assistant on frames
// from stdin or a TCP socket on localhost, one line out per frame (the
// current primitive, the eq. 2 prediction) and per event (queries of section
// V-B, label requests of section II); the partner answers with command lines
// on the same input. The protocol is io/assist_frames.h, the learner
// assist::OnlineLearner; this file only reads lines and prints.

#include <omp.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <Eigen/Core>

#include "apprentice/assist/online_learner.h"
#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/io/assist_frames.h"
#include "apprentice/io/json.h"
#include "apprentice/io/primitive_tree_file.h"
#include "assist_anchor.h"
#include "context.h"
#include "line_source.h"

namespace apprentice::cli {
namespace {

// Prints what the learner says, as text lines or as JSON lines, each flushed
// at once so that a partner reading the pipe sees it before the next frame.
class LivePrinter {
 public:
  LivePrinter(const assist::OnlineLearner& learner, bool json) : learner_(learner), json_(json) {}

  std::string Label(int32_t node) const {
    const auto& nodes = learner_.tree().nodes();
    return node >= 0 && static_cast<size_t>(node) < nodes.size()
               ? nodes[static_cast<size_t>(node)].label
               : std::string();
  }

  void Frame(int64_t line, double time, const assist::LearnerUpdate& u) const {
    if (json_) {
      io::Json j = {{"line", line},
                    {"time", time},
                    {"frame", u.frame},
                    {"node", u.current},
                    {"label", Label(u.current)},
                    {"previous", u.previous},
                    {"next", u.next},
                    {"next_label", Label(u.next)},
                    {"p_next", u.p_next},
                    {"segment", u.closed ? SegmentJson(*u.closed) : io::Json(nullptr)}};
      if (u.prediction) {
        const assist::Prediction& p = *u.prediction;
        const Eigen::VectorXd variance = p.covariance.diagonal();
        j["state"] = p.state;
        j["prediction"] = {
            {"mean", std::vector<double>(p.mean.data(), p.mean.data() + p.mean.size())},
            {"variance", std::vector<double>(variance.data(), variance.data() + variance.size())},
            {"primitive", p.primitive},
            {"velocity_factor", p.velocity_factor}};
      } else {
        j["state"] = nullptr;
        j["prediction"] = nullptr;
      }
      io::Json events = io::Json::array();
      for (const assist::LearnerEvent& e : u.events) events.push_back(EventJson(e));
      j["events"] = std::move(events);
      Print(j.dump());
      return;
    }
    if (u.closed) Print(SegmentText(*u.closed));
    std::string prediction = "-";
    std::string state = "-";
    if (u.prediction) {
      const Eigen::VectorXd& m = u.prediction->mean;
      prediction = fmt::format("{:.6g}", fmt::join(m.data(), m.data() + m.size(), ","));
      state = fmt::format("{}", u.prediction->state);
    }
    Print(fmt::format(
        "frame {} t={:.3f} node={} label={} state={} next={} p_next={:.3f} "
        "prediction={}",
        u.frame, time, u.current, Quoted(Label(u.current)), state, u.next, u.p_next, prediction));
    for (const assist::LearnerEvent& e : u.events) Print(EventText(e));
  }

  void Command(int64_t line, const io::AssistCommand& c,
               const std::optional<assist::SegmentEvent>& flushed) const {
    static constexpr const char* kNames[] = {"label", "answer", "flush"};
    const char* name = kNames[static_cast<int>(c.kind)];
    if (json_) {
      io::Json j = {{"line", line}, {"command", name}};
      if (c.kind != io::AssistCommandKind::kFlush) j["node"] = c.node;
      if (c.kind == io::AssistCommandKind::kLabel) j["label"] = c.text;
      if (c.kind == io::AssistCommandKind::kFlush) {
        j["segment"] = flushed ? SegmentJson(*flushed) : io::Json(nullptr);
      }
      Print(j.dump());
      return;
    }
    if (flushed) Print(SegmentText(*flushed));
    switch (c.kind) {
      case io::AssistCommandKind::kLabel:
        Print(fmt::format("ok label node={} label={}", c.node, Quoted(c.text)));
        break;
      case io::AssistCommandKind::kAnswer:
        Print(fmt::format("ok answer next={} label={}", c.node, Quoted(Label(c.node))));
        break;
      case io::AssistCommandKind::kFlush:
        Print("ok flush");
        break;
    }
  }

  void Segment(const assist::SegmentEvent& s) const {
    Print(json_ ? io::Json{{"segment", SegmentJson(s)}}.dump() : SegmentText(s));
  }

 private:
  static std::string Quoted(const std::string& text) { return io::Json(text).dump(); }

  static void Print(const std::string& line) {
    fmt::print("{}\n", line);
    std::fflush(stdout);
  }

  static io::Json SegmentJson(const assist::SegmentEvent& s) {
    return {{"segment", s.segment}, {"start", s.start}, {"end", s.end}, {"node", s.node}};
  }
  static std::string SegmentText(const assist::SegmentEvent& s) {
    return fmt::format("segment {} frames={}-{} node={}", s.segment, s.start, s.end, s.node);
  }

  static const char* QueryName(assist::QueryKind q) {
    switch (q) {
      case assist::QueryKind::kNone:
        return "none";
      case assist::QueryKind::kReconfirm:
        return "reconfirm";
      case assist::QueryKind::kNeutral:
        return "neutral";
    }
    return "none";
  }

  io::Json EventJson(const assist::LearnerEvent& e) const {
    if (e.kind == assist::LearnerEventKind::kLabelRequest) {
      return {{"event", "label?"}, {"node", e.nodes.at(0)}, {"text", e.text}};
    }
    io::Json j = {{"event", "query"},
                  {"query", QueryName(e.query)},
                  {"node", e.nodes.at(0)},
                  {"label", e.labels.at(0)},
                  {"text", e.text}};
    if (e.nodes.size() > 1) {
      j["next"] = e.nodes[1];
      j["next_label"] = e.labels[1];
    }
    return j;
  }

  std::string EventText(const assist::LearnerEvent& e) const {
    if (e.kind == assist::LearnerEventKind::kLabelRequest) {
      return fmt::format("label? node={}", e.nodes.at(0));
    }
    std::string text = fmt::format("query {} node={}", QueryName(e.query), e.nodes.at(0));
    if (e.nodes.size() > 1) {
      text += fmt::format(" next={} label={}", e.nodes[1], Quoted(e.labels[1]));
    }
    return text;
  }

  const assist::OnlineLearner& learner_;
  bool json_;
};

}  // namespace

void AddAssistLive(CLI::App& assist, Context& context) {
  struct Options {
    std::string model, save, anchor;
    int port = 0;
    bool learn = false;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = assist.add_subcommand(
      "live", "Run the assistant on frames as they come (stdin or TCP), partner answers inline");
  cmd->footer(
      fmt::format(R"(Reads one frame per line, as CSV: the time in seconds, then one value per
channel of the model, in the model's channel order (`apprentice model check TREE.json`
lists them), at the rate the model was learned at (seed 004: 20 Hz). A header line
"time,NAME,..." before the first frame names the columns in another order. Every value
must be a finite number and the time must increase. A line may instead be a command:
  label N TEXT   node N is called TEXT (at most {} bytes of UTF-8)
  answer N       the next primitive is node N (the answer to a query)
  flush          the demonstration ended: learn its last primitive, start a new stream
Writes one line per frame: the current node and its label, the state, the graph's next
node, and the eq. 2 prediction (--json: one JSON object per line, with the prediction's
variance), each followed by its events:
  query none node=C next=N label="..."        the next step is certainly N
  query reconfirm node=C next=N label="..."   the next step is probably N: confirm it
  query neutral node=C [next=N label="..."]   the next step is uncertain: ask for it
  label? node=N                               node N was seen repeatedly and has no label
Without --learn the model's tree and graph stay as they are (segments are only recognised);
with --learn they grow, the last primitive is learned at the end of input, and --save
writes the grown model. Bad input (a line longer than APPRENTICE_MAX_LINE_MIB, default
4 MiB, a NUL byte, a wrong field count, a non-finite value, the time going backwards, an
unknown node) ends the run with exit 3 at <stdin>:LINE:COLUMN. With --port, listens on
127.0.0.1:PORT and reads one connection. The line protocol is in docs/formats.md.

Examples:
  apprentice assist live --model tree.json < frames.csv
  apprentice assist live --model tree.json --learn --save tree2.json --json --port 5006)",
                  io::kMaxAssistLabelBytes));
  cmd->add_option("--model", o->model, "primitive-tree model (assist learn)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--learn", o->learn, "Keep learning: grow the tree and graph from the frames");
  cmd->add_option("--save", o->save, "With --learn: write the grown model here at the end")
      ->needs("--learn");
  cmd->add_option("--port", o->port, "Listen on 127.0.0.1:PORT instead of reading stdin")
      ->check(CLI::Range(1, 65535));
  AddAnchorOption(cmd, o->anchor,
                  "Where the predictions stand, in place of the model file's (observed, model "
                  "or blend; see assist learn --help)");
  cmd->add_flag("--json", o->json, "One JSON object per output line");
  cmd->callback([&context, o] {
    io::PrimitiveTreeModelFile file = io::ReadPrimitiveTreeModel(o->model);
    if (!o->anchor.empty()) file.model.options.predict.anchor = AnchorNamed(o->anchor);
    const std::unique_ptr<assist::OnlineLearner> learner = io::MakeLearner(file.model, o->learn);
    LineSource source = o->port > 0 ? LineSource::Tcp(o->port) : LineSource::Stdin();
    io::AssistFrameParser parser(file.model.channels, source.name());
    const LivePrinter print(*learner, o->json);
    Eigen::VectorXd frame(static_cast<Eigen::Index>(file.model.channels.size()));
    auto at = [&](int64_t column) {
      return Location{.file = source.name(), .line = source.number(), .column = column};
    };
    while (auto text = source.Next()) {
      const io::AssistLine line = parser.Parse(*text, source.number());
      if (line.kind == io::AssistLineKind::kFrame) {
        frame = Eigen::Map<const Eigen::VectorXd>(line.values.data(), frame.size());
        assist::LearnerUpdate update;
        try {
          update = learner->Push(frame);
        } catch (const InvalidArgument& e) {
          ThrowInputError(at(1), e.what());
        }
        print.Frame(source.number(), line.time, update);
      } else if (line.kind == io::AssistLineKind::kCommand) {
        const io::AssistCommand& c = line.command;
        std::optional<assist::SegmentEvent> flushed;
        try {
          switch (c.kind) {
            case io::AssistCommandKind::kLabel:
              learner->Label(c.node, c.text);
              break;
            case io::AssistCommandKind::kAnswer:
              learner->Answer(c.node);
              break;
            case io::AssistCommandKind::kFlush:
              flushed = learner->Flush();
              break;
          }
        } catch (const InvalidArgument& e) {
          ThrowInputError(at(c.node_column), e.what());
        }
        print.Command(source.number(), c, flushed);
      }
    }
    if (parser.frames() == 0) {
      ThrowInputError(Location{.file = source.name()},
                      fmt::format("no frames, expected CSV lines: {}", parser.Header()));
    }
    // The demonstration ends with the input: with --learn its last primitive is learned.
    if (o->learn) {
      if (const auto last = learner->Flush()) print.Segment(*last);
    }
    if (!o->save.empty()) {
      io::WritePrimitiveTreeModel(
          o->save, io::PrimitiveTreeModelOf(*learner, file.model.channels, file.model.rate),
          CurrentProvenance(context.command_line, std::nullopt, omp_get_max_threads()));
    }
    if (!o->json && !context.quiet) {
      fmt::print("end: {} frames, {} nodes, {} segments\n", parser.frames(),
                 learner->tree().nodes().size(), learner->tree().Segments().size());
    }
  });
}

}  // namespace apprentice::cli
