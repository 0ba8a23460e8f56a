// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Feature pipelines: a list of preprocessing steps (features/steps.h) written
/// as JSON, fitted once on training data and then run unchanged, in batch or
/// one frame at a time, at recognition time. Seed 001 section 4.3 is the model case:
/// @code{.json}
///   [{"median": {"window": 7, "repeat": 2}},
///    {"gaussian": {"sigma": 2}},
///    {"velocity": {"append": true}},
///    {"scale": {"type": "min-max"}}]
/// @endcode
/// A *specification* is that list. A *fitted* pipeline is bound to the
/// channels of its input, has learnt the parameters of its learning steps
/// (scale, pca), and is saved as a model file of kind "pipeline"
/// (io/model_file.h) or embedded in another model file (PipelineToJson /
/// PipelineFromJson):
/// @code{.json}
///   {"format": "apprentice-model", "version": 1, "kind": "pipeline", "provenance": {...},
///    "input": [{"name": "x", "unit": "m"}, ...],
///    "steps": [{"median": {"window": 7, "repeat": 2, "mode": "reflect", ...}}, ...],
///    "output": [{"name": "x", "unit": "m"}, ..., {"name": "x_velocity", "unit": "m/s"}, ...]}
/// @endcode

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "apprentice/core/distributed.h"
#include "apprentice/core/provenance.h"
#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"
#include "apprentice/features/steps.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"

namespace apprentice::features {

inline constexpr std::string_view kPipelineKind = "pipeline";
inline constexpr int kPipelineVersion = 1;

/// Options of Pipeline::Fit.
struct FitOptions {
  Reporter* reporter = nullptr;  ///< Progress "fitting <step>", one unit per sequence.
  /// The processes of a distributed fit (docs/distributed.md): rank r is asked
  /// only for the sequences of its chunks (train/sharding.h ShardOf) and every
  /// rank gets the same pipeline. nullptr: this process alone (the same bits).
  Communicator* communicator = nullptr;
};

/// An ordered list of steps. Move-only (it owns its steps).
///
/// @code
///   auto doc = io::ReadJsonFile("pipeline.json");
///   features::Pipeline p = features::Pipeline::FromSpec(doc.root());
///   p.Fit(train.size(), [&](size_t i) { return train[i]; }, channels);
///   TimeSeries features = p.Apply(recording);
/// @endcode
class Pipeline {
 public:
  /// Parses a specification: a JSON array of steps.
  /// @throws InputError at the pointer of the first bad step or parameter.
  static Pipeline FromSpec(const io::JsonValue& steps);

  Pipeline(Pipeline&&) noexcept;
  Pipeline& operator=(Pipeline&&) noexcept;
  ~Pipeline();

  /// Binds every step to the channels flowing into it, starting from `input`,
  /// and fits the learning steps in order on `count` training sequences, each
  /// produced on demand by `sequence` (a series with the `input` channels).
  /// Each learning step sees the sequences after the steps before it; the
  /// sequences are processed one at a time (never concatenated), their sums
  /// per fixed chunk merged in chunk order (Step::Fit). With a communicator
  /// of several processes `sequence(i)` is called only for this rank's
  /// sequences, and the call is collective.
  /// This form does not measure the sequences: call CheckLengths on their
  /// lengths first (`features fit` does).
  /// @throws InputError at the step's pointer when a channel selection does not
  ///   match; InvalidArgument for no sequences while a step learns, a sequence
  ///   with other channels, or data a step cannot process or fit (the message
  ///   names the step and the sequence index).
  void Fit(const std::vector<Channel>& input, size_t count, const SequenceSource& sequence,
           const FitOptions& options = {});
  /// The same over sequences held in memory (their channels are the input),
  /// after CheckLengths on them.
  void Fit(std::span<const TimeSeries> sequences, const FitOptions& options = {});

  /// Checks the steps' parameters against the data (issue 15): a filter
  /// whose window (a Gaussian's truncation radius included) reads more frames
  /// than the longest of `lengths` has at that step's input, or a step whose
  /// output would exceed 2^31 - 1 frames, is refused before anything is
  /// allocated. `against` names the data in the message ("fitted on",
  /// "applied to"). Shorter series are still filtered: the edge mode extends
  /// them. Nothing is checked for an empty `lengths`.
  /// @throws InputError at the JSON pointer of the parameter
  ///   (".../median/window").
  void CheckLengths(std::span<const SeriesLength> lengths, std::string_view against) const;

  /// True once bound to an input and every learning step is fitted.
  bool fitted() const;
  /// True when a step learns from data.
  bool learns() const;

  /// The channels the fitted pipeline expects and produces. @pre fitted().
  const std::vector<Channel>& input_channels() const;
  const std::vector<Channel>& output_channels() const;

  size_t size() const { return steps_.size(); }
  const Step& step(size_t i) const { return *steps_[i]; }

  /// Runs every step on a whole series.
  /// @throws InvalidArgument when not fitted, when the series' channels differ
  ///   from input_channels(), or when a step cannot process it (too short).
  TimeSeries Apply(const TimeSeries& series) const;

  /// The first step without a streaming form, or nullptr when all stream.
  const Step* FirstBatchOnlyStep() const;
  /// Sum of the steps' latencies: for a pipeline whose steps all keep the
  /// time axis, the streamed output of input frame t comes out by the push of
  /// frame t + latency() at the latest.
  Eigen::Index latency() const;
  /// True when every step keeps the time axis (no resample, downsample or
  /// normalize_length).
  bool keeps_time_axis() const;
  /// The output's uniform rate for an input at `input_rate_hz` (unset =
  /// timestamps), as the streaming form assumes it.
  std::optional<double> OutputRate(std::optional<double> input_rate_hz) const;

 private:
  Pipeline() = default;
  friend Pipeline PipelineFromJson(const io::JsonValue& json);
  std::vector<Channel> BindStep(size_t k, const std::vector<Channel>& channels);

  std::vector<std::unique_ptr<Step>> steps_;
  std::vector<Channel> input_, output_;
  bool bound_ = false;
};

/// The fitted pipeline as a JSON object {"input": [...], "steps": [...], "output": [...]}
/// for embedding in other model files.
/// @throws InvalidArgument when not fitted.
io::Json PipelineToJson(const Pipeline& pipeline);
/// Reads that object: parses the steps, binds them to "input", reads every
/// learning step's fitted parameters and checks "output".
/// @throws InputError at the offending pointer (a learning step without
///   "fitted" reads "...: missing member "fitted" (the step has not been fitted)").
Pipeline PipelineFromJson(const io::JsonValue& json);

/// A pipeline model file and its header.
struct PipelineFile {
  io::ModelHeader header;
  Pipeline pipeline;
};

/// Writes the fitted pipeline as a model file of kind "pipeline", atomically.
/// @throws InvalidArgument when not fitted, IoError when writing fails.
void WritePipelineFile(const std::string& path, const Pipeline& pipeline,
                       const Provenance& provenance);
/// Reads a fitted pipeline file. A specification (a JSON array) is refused
/// with a message saying to fit it first.
/// @throws InputError with the file and JSON pointer.
PipelineFile ReadPipelineFile(const std::string& path);
/// Reads a specification file (a JSON array of steps).
/// @throws InputError with the file and JSON pointer.
Pipeline ReadPipelineSpec(const std::string& path);

/// One batch of streamed output: times and frames (valid until the next call).
struct StreamOutput {
  std::span<const double> times;
  ConstFramesView frames;
  Eigen::Index size() const { return frames.rows(); }
};

/// A fitted pipeline run one frame at a time. Push a frame with its time and
/// get the output frames it completes (zero or more); Finish flushes the rest
/// and readies the stream for a new sequence. The frames (and times) of a whole
/// sequence equal Pipeline::Apply on it bit for bit, when `input_rate_hz` is
/// the series' rate (unset for a series with timestamps). For a pipeline that
/// keeps the frame rate, the output of input frame t comes out by the push of
/// frame t + latency() at the latest. No allocation once the internal buffers
/// have reached their working size.
///
/// The stream refers to `pipeline`, which must outlive it.
/// @throws InvalidArgument (constructor) when the pipeline is not fitted, has
///   a batch-only step (normalize_length) or a step whose options do not
///   stream (edge mode "wrap").
class StreamingPipeline {
 public:
  explicit StreamingPipeline(const Pipeline& pipeline,
                             std::optional<double> input_rate_hz = std::nullopt);
  ~StreamingPipeline();
  StreamingPipeline(StreamingPipeline&&) noexcept;
  StreamingPipeline& operator=(StreamingPipeline&&) noexcept;

  /// Adds one frame of input_channels().size() values taken at `time`
  /// (seconds, finite, after the previous frame's).
  /// @throws InvalidArgument for a wrong frame size or time (the stream is then
  ///   reset).
  StreamOutput Push(double time, std::span<const double> frame);
  /// Ends the sequence: the remaining output frames. Resets.
  /// @throws InvalidArgument (after resetting) when the sequence is too short
  ///   for a step (a derivative of one frame).
  StreamOutput Finish();
  /// Drops the frames pushed since the last Finish.
  void Reset();

  Eigen::Index latency() const;
  Eigen::Index num_input_channels() const;
  Eigen::Index num_output_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::features
