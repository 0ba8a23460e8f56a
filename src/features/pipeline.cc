// SPDX-License-Identifier: Apache-2.0
#include "apprentice/features/pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/model_file.h"

namespace apprentice::features {
namespace {

// Any count above 2^31 - 1 is refused (issue 15).
constexpr Eigen::Index kMaxFrames = INT32_MAX;

std::string Describe(const Step& step) {
  return fmt::format("step {} ({})", step.name(), step.origin().ToString());
}

// Runs `f`, prefixing an InvalidArgument with the step and sequence it came from.
template <class F>
auto Located(const Step& step, std::optional<size_t> sequence, F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("{}{}: {}",
                                      sequence ? fmt::format("sequence {}: ", *sequence) : "",
                                      Describe(step), e.what()));
  }
}

std::string Names(const std::vector<Channel>& channels) {
  std::string list;
  for (const auto& c : channels) list += fmt::format("{}{}", list.empty() ? "" : ", ", c.name);
  return fmt::format("[{}]", list);
}

io::Json ChannelsToJson(const std::vector<Channel>& channels) {
  io::Json out = io::Json::array();
  for (const auto& c : channels) {
    if (c.unit.empty()) {
      out.push_back(c.name);
    } else {
      out.push_back({{"name", c.name}, {"unit", c.unit}});
    }
  }
  return out;
}

// The dataset index's channel form: a name, or {"name", "unit"}.
std::vector<Channel> ChannelsFromJson(const io::JsonValue& v) {
  std::vector<Channel> out;
  const size_t n = v.ArraySize();
  for (size_t i = 0; i < n; ++i) {
    const io::JsonValue c = v.At(i);
    if (c.is_string()) {
      out.push_back({c.Name(), ""});
    } else {
      c.CheckKeys({"name", "unit"});
      out.push_back({c.At("name").Name(), c.Find("unit") ? c.At("unit").String() : ""});
    }
    for (size_t j = 0; j + 1 < out.size(); ++j) {
      if (out[j].name == out.back().name) {
        c.Fail(fmt::format("expected unique channel names, found {} twice",
                           QuoteFound(out.back().name)));
      }
    }
  }
  if (out.empty()) v.Fail("expected at least one channel, found []");
  return out;
}

std::vector<std::unique_ptr<Step>> ParseSteps(const io::JsonValue& steps) {
  if (!steps.is_array()) {
    steps.Fail(
        fmt::format("expected a pipeline: an array of steps such as "
                    "[{{\"median\": {{\"window\": 7}}}}], found {}",
                    steps.is_object() ? "an object" : steps.raw().type_name()));
  }
  std::vector<std::unique_ptr<Step>> out;
  const size_t n = steps.ArraySize();
  for (size_t i = 0; i < n; ++i) out.push_back(ParseStep(steps.At(i)));
  return out;
}

}  // namespace

Pipeline Pipeline::FromSpec(const io::JsonValue& steps) {
  Pipeline p;
  p.steps_ = ParseSteps(steps);
  return p;
}

Pipeline::Pipeline(Pipeline&&) noexcept = default;
Pipeline& Pipeline::operator=(Pipeline&&) noexcept = default;
Pipeline::~Pipeline() = default;

std::vector<Channel> Pipeline::BindStep(size_t k, const std::vector<Channel>& channels) {
  Step& step = *steps_[k];
  try {
    return step.Bind(channels);
  } catch (const InvalidArgument& e) {
    ThrowInputError(step.origin(), fmt::format("step {} on channels {}: {}", step.name(),
                                               Names(channels), e.what()));
  }
}

void Pipeline::Fit(const std::vector<Channel>& input, size_t count, const SequenceSource& sequence,
                   const FitOptions& options) {
  // Steps are bound and fitted in order: a learning step's output channels
  // (the number of PCA components) are known only after its fit, and the
  // steps after it select among them.
  bound_ = false;
  input_ = input;
  LocalCommunicator alone;
  Communicator& communicator = options.communicator ? *options.communicator : alone;
  std::vector<Channel> channels = input;
  for (size_t k = 0; k < steps_.size(); ++k) {
    Step& step = *steps_[k];
    channels = BindStep(k, channels);
    if (!step.learns()) continue;
    if (count == 0) {
      throw InvalidArgument(
          fmt::format("{}: learns from data, expected at least one training sequence, found none",
                      Describe(step)));
    }
    const std::string task = fmt::format("fitting {}", step.name());
    // The input of step k for sequence i: the steps before it, applied to the
    // raw sequence. Recomputed per learning step so that only one sequence is
    // ever held in memory.
    const SequenceSource prefix = [&](size_t i) {
      TimeSeries x = sequence(i);
      if (x.channels() != input_) {
        throw InvalidArgument(fmt::format("sequence {}: channels {}, expected {}", i,
                                          Names(x.channels()), Names(input_)));
      }
      for (size_t j = 0; j < k; ++j) {
        x = Located(*steps_[j], i, [&] { return steps_[j]->Apply(x); });
      }
      ProgressTo(options.reporter, task, static_cast<int64_t>(i + 1), static_cast<int64_t>(count));
      return x;
    };
    Located(step, std::nullopt, [&] {
      step.Fit(count, prefix, communicator);
      return 0;
    });
    channels = step.output_channels();
  }
  output_ = std::move(channels);
  bound_ = true;
}

void Pipeline::Fit(std::span<const TimeSeries> sequences, const FitOptions& options) {
  if (sequences.empty()) {
    throw InvalidArgument("pipeline fit: expected at least one sequence, found none");
  }
  std::vector<SeriesLength> lengths;
  for (const auto& x : sequences) lengths.push_back(LengthOf(x));
  CheckLengths(lengths, "fitted on");
  Fit(
      sequences.front().channels(), sequences.size(), [&](size_t i) { return sequences[i]; },
      options);
}

SeriesLength LengthOf(const TimeSeries& series) {
  const Eigen::Index n = series.num_frames();
  return {n, n > 0 ? series.Time(n - 1) - series.Time(0) : 0.0};
}

void Pipeline::CheckLengths(std::span<const SeriesLength> lengths, std::string_view against) const {
  if (lengths.empty()) return;
  std::vector<SeriesLength> at(lengths.begin(), lengths.end());
  for (const auto& step : steps_) {
    const Location& origin = step->origin();
    const std::string parameter =
        fmt::format("{}/{}/{}", origin.json_pointer == "/" ? "" : origin.json_pointer, step->name(),
                    step->extent_parameter());
    Eigen::Index longest = 0;
    for (const auto& l : at) longest = std::max(longest, l.frames);
    const Eigen::Index extent = step->extent();
    // A window longer than every series reads nothing but its edge extension,
    // and its buffers grow with it (a median window of 1e9 + 1 took 7.8 GB).
    if (extent > 1 && extent > longest) {
      ThrowInputError(
          Location{.file = origin.file, .json_pointer = parameter},
          fmt::format("step {}: expected a window of at most {} frames (the longest demonstration "
                      "it is {}), found one of {} frames{}",
                      step->name(), longest, against, extent,
                      step->extent_parameter() == "sigma"    ? " (2 * truncate * sigma + 1)"
                      : step->extent_parameter() == "radius" ? " (2 * radius + 1)"
                                                             : ""));
    }
    for (auto& l : at) {
      l = step->OutputLength(l);
      if (l.frames > kMaxFrames) {
        ThrowInputError(Location{.file = origin.file, .json_pointer = parameter},
                        fmt::format("step {}: expected at most {} output frames, found {} (a "
                                    "demonstration of {} s)",
                                    step->name(), kMaxFrames, l.frames, l.duration_s));
      }
    }
  }
}

bool Pipeline::fitted() const {
  if (!bound_) return false;
  for (const auto& s : steps_) {
    if (!s->fitted()) return false;
  }
  return true;
}

bool Pipeline::learns() const {
  for (const auto& s : steps_) {
    if (s->learns()) return true;
  }
  return false;
}

const std::vector<Channel>& Pipeline::input_channels() const {
  APPRENTICE_DEMAND(bound_);
  return input_;
}
const std::vector<Channel>& Pipeline::output_channels() const {
  APPRENTICE_DEMAND(bound_);
  return output_;
}

TimeSeries Pipeline::Apply(const TimeSeries& series) const {
  if (!fitted()) {
    throw InvalidArgument(
        "pipeline: expected a fitted pipeline, found one that has not been fitted (call Fit)");
  }
  if (series.channels() != input_) {
    throw InvalidArgument(fmt::format("pipeline input: expected the channels {}, found {}",
                                      Names(input_), Names(series.channels())));
  }
  TimeSeries x = series;
  for (const auto& step : steps_) {
    x = Located(*step, std::nullopt, [&] { return step->Apply(x); });
  }
  return x;
}

const Step* Pipeline::FirstBatchOnlyStep() const {
  for (const auto& s : steps_) {
    if (!s->streamable()) return s.get();
  }
  return nullptr;
}

Eigen::Index Pipeline::latency() const {
  Eigen::Index sum = 0;
  for (const auto& s : steps_) sum += s->latency();
  return sum;
}

bool Pipeline::keeps_time_axis() const {
  for (const auto& s : steps_) {
    if (!s->keeps_time_axis()) return false;
  }
  return true;
}

std::optional<double> Pipeline::OutputRate(std::optional<double> input_rate_hz) const {
  for (const auto& s : steps_) input_rate_hz = s->OutputRate(input_rate_hz);
  return input_rate_hz;
}

// ---------------------------------------------------------------------------
// JSON and files.

io::Json PipelineToJson(const Pipeline& pipeline) {
  if (!pipeline.fitted()) {
    throw InvalidArgument("pipeline: expected a fitted pipeline to save, found an unfitted one");
  }
  io::Json out = io::Json::object();
  out["input"] = ChannelsToJson(pipeline.input_channels());
  io::Json steps = io::Json::array();
  for (size_t i = 0; i < pipeline.size(); ++i) steps.push_back(pipeline.step(i).ToJson());
  out["steps"] = std::move(steps);
  out["output"] = ChannelsToJson(pipeline.output_channels());
  return out;
}

Pipeline PipelineFromJson(const io::JsonValue& json) {
  json.CheckKeys({"input", "steps", "output"});
  Pipeline p;
  const io::JsonValue steps = json.At("steps");
  p.steps_ = ParseSteps(steps);
  p.input_ = ChannelsFromJson(json.At("input"));
  std::vector<Channel> channels = p.input_;
  for (size_t k = 0; k < p.steps_.size(); ++k) {
    channels = p.BindStep(k, channels);
    Step& step = *p.steps_[k];
    if (step.learns()) {
      step.LoadFitted(steps.At(k));
      channels = step.output_channels();
    }
  }
  const io::JsonValue out = json.At("output");
  const std::vector<Channel> written = ChannelsFromJson(out);
  if (written != channels) {
    out.Fail(fmt::format("expected the channels the steps produce, {}, found {}", Names(channels),
                         Names(written)));
  }
  p.output_ = std::move(channels);
  p.bound_ = true;
  return p;
}

namespace {

// The root of a pipeline file with the envelope members taken off, so that
// PipelineFromJson sees only its own members.
io::JsonDocument WithoutEnvelope(const io::JsonValue& root) {
  io::Json body = io::Json::object();
  for (auto it = root.raw().begin(); it != root.raw().end(); ++it) {
    if (it.key() != "format" && it.key() != "version" && it.key() != "kind" &&
        it.key() != "provenance") {
      body[it.key()] = it.value();
    }
  }
  return io::JsonDocument(std::move(body), root.file());
}

}  // namespace

void WritePipelineFile(const std::string& path, const Pipeline& pipeline,
                       const Provenance& provenance) {
  io::Json body = PipelineToJson(pipeline);
  io::Json root = io::ModelEnvelope(kPipelineKind, kPipelineVersion, provenance);
  for (auto it = body.begin(); it != body.end(); ++it) root[it.key()] = it.value();
  io::WriteJsonFile(path, root);
}

PipelineFile ReadPipelineFile(const std::string& path) {
  const io::JsonDocument doc = io::ReadJsonFile(path);
  const io::JsonValue root = doc.root();
  if (root.is_array()) {
    root.Fail(
        "expected a fitted pipeline (a model file of kind \"pipeline\", written by `apprentice "
        "features fit`), found a pipeline specification (a list of steps); fit it first");
  }
  io::ModelHeader header = io::ReadModelHeader(root, kPipelineKind, kPipelineVersion);
  const io::JsonDocument body = WithoutEnvelope(root);
  return {std::move(header), PipelineFromJson(body.root())};
}

Pipeline ReadPipelineSpec(const std::string& path) {
  const io::JsonDocument doc = io::ReadJsonFile(path);
  const io::JsonValue root = doc.root();
  // A fitted pipeline file may be refitted: its steps are the specification.
  if (root.is_object() && root.raw().contains("format")) {
    io::ReadModelHeader(root, kPipelineKind, kPipelineVersion);
    return Pipeline::FromSpec(root.At("steps"));
  }
  return Pipeline::FromSpec(root);
}

// ---------------------------------------------------------------------------
// Streaming.

struct StreamingPipeline::Impl {
  std::vector<std::unique_ptr<StepStream>> stages;
  std::vector<FrameBuffer> buffers;  // buffers[k]: the output of stage k.
  FrameBuffer passthrough;           // The output of a pipeline without steps.
  Eigen::Index input_width = 0, output_width = 0, latency = 0;
  std::optional<double> last_time;

  FrameBuffer& output() { return stages.empty() ? passthrough : buffers.back(); }
  StreamOutput View() {
    const FrameBuffer& b = output();
    return {b.times(), b.frames()};
  }
  void Reset() {
    for (auto& s : stages) s->Reset();
    for (auto& b : buffers) b.Clear();
    passthrough.Clear();
    last_time.reset();
  }
  // Feeds the frames of buffers[k - 1] to stage k.
  void Forward(size_t k) {
    const FrameBuffer& in = buffers[k - 1];
    for (Eigen::Index i = 0; i < in.size(); ++i)
      stages[k]->Push(in.time(i), in.frame(i), buffers[k]);
  }
};

StreamingPipeline::StreamingPipeline(const Pipeline& pipeline, std::optional<double> input_rate_hz)
    : impl_(std::make_unique<Impl>()) {
  if (!pipeline.fitted()) {
    throw InvalidArgument(
        "streaming pipeline: expected a fitted pipeline, found one that has not been fitted");
  }
  if (const Step* s = pipeline.FirstBatchOnlyStep()) {
    throw InvalidArgument(
        fmt::format("streaming pipeline: {} has no streaming form (it needs the whole sequence)",
                    Describe(*s)));
  }
  if (input_rate_hz && !(std::isfinite(*input_rate_hz) && *input_rate_hz > 0)) {
    throw InvalidArgument(fmt::format(
        "streaming pipeline: expected a positive finite input rate, found {}", *input_rate_hz));
  }
  std::optional<double> rate = input_rate_hz;
  for (size_t i = 0; i < pipeline.size(); ++i) {
    const Step& step = pipeline.step(i);
    impl_->stages.push_back(Located(step, std::nullopt, [&] { return step.Stream(rate); }));
    impl_->buffers.emplace_back(static_cast<Eigen::Index>(step.output_channels().size()));
    rate = step.OutputRate(rate);
  }
  impl_->input_width = static_cast<Eigen::Index>(pipeline.input_channels().size());
  impl_->output_width = static_cast<Eigen::Index>(pipeline.output_channels().size());
  impl_->passthrough = FrameBuffer(impl_->input_width);
  impl_->latency = pipeline.latency();
}

StreamingPipeline::~StreamingPipeline() = default;
StreamingPipeline::StreamingPipeline(StreamingPipeline&&) noexcept = default;
StreamingPipeline& StreamingPipeline::operator=(StreamingPipeline&&) noexcept = default;

StreamOutput StreamingPipeline::Push(double time, std::span<const double> frame) {
  Impl& m = *impl_;
  if (static_cast<Eigen::Index>(frame.size()) != m.input_width) {
    m.Reset();
    throw InvalidArgument(fmt::format("streaming pipeline: a frame of {} values, expected {}",
                                      frame.size(), m.input_width));
  }
  if (!std::isfinite(time) || (m.last_time && !(time > *m.last_time))) {
    const std::string previous = m.last_time ? fmt::format("{}", *m.last_time) : "";
    m.Reset();
    throw InvalidArgument(fmt::format(
        "streaming pipeline: time {}, expected a finite time{}", time,
        previous.empty() ? "" : fmt::format(" after the previous frame's {}", previous)));
  }
  m.last_time = time;
  try {
    if (m.stages.empty()) {
      m.passthrough.Clear();
      m.passthrough.Append(time, frame);
    } else {
      m.buffers[0].Clear();
      m.stages[0]->Push(time, frame, m.buffers[0]);
      for (size_t k = 1; k < m.stages.size(); ++k) {
        m.buffers[k].Clear();
        m.Forward(k);
      }
    }
  } catch (...) {
    m.Reset();
    throw;
  }
  return m.View();
}

StreamOutput StreamingPipeline::Finish() {
  Impl& m = *impl_;
  try {
    m.passthrough.Clear();
    for (size_t k = 0; k < m.stages.size(); ++k) {
      m.buffers[k].Clear();
      if (k > 0) m.Forward(k);
      m.stages[k]->Flush(m.buffers[k]);
    }
  } catch (...) {
    m.Reset();
    throw;
  }
  m.last_time.reset();
  return m.View();
}

void StreamingPipeline::Reset() { impl_->Reset(); }
Eigen::Index StreamingPipeline::latency() const { return impl_->latency; }
Eigen::Index StreamingPipeline::num_input_channels() const { return impl_->input_width; }
Eigen::Index StreamingPipeline::num_output_channels() const { return impl_->output_width; }

}  // namespace apprentice::features
