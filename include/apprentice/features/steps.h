// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The steps of a feature pipeline (features/pipeline.h): one preprocessing
/// operation each, in a batch form (a whole TimeSeries) and a streaming form
/// (one frame at a time) that gives bit-identical frames. A step is written in
/// JSON as an object with one member, the step's name, whose value holds its
/// parameters:
/// @code{.json}
///   {"median": {"window": 7, "repeat": 2, "channels": ["bend_*"]}}
/// @endcode
/// The steps and their parameters are listed in docs/algorithms.md, "Feature pipelines".
///
/// Terminology: the step's *input channels* are the channels of the frames it
/// receives; its *selected channels* are those its "channels" patterns match
/// (all when absent); the others pass through unchanged (delayed by the step's
/// latency in the streaming form, so that every output frame stays one instant).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "apprentice/core/distributed.h"
#include "apprentice/core/error.h"
#include "apprentice/core/glob.h"
#include "apprentice/core/time_series.h"
#include "apprentice/io/json.h"

namespace apprentice::features {

/// A growable list of timed frames that keeps its capacity when cleared, so
/// streaming stages reuse it without allocating in the steady state.
class FrameBuffer {
 public:
  explicit FrameBuffer(Eigen::Index num_channels = 0) : num_channels_(num_channels) {}

  /// Drops every frame and sets the width (capacity is kept).
  void Clear(Eigen::Index num_channels) {
    num_channels_ = num_channels;
    times_.clear();
    values_.clear();
  }
  void Clear() { Clear(num_channels_); }
  /// Appends one frame of num_channels() values.
  void Append(double time, std::span<const double> frame);
  /// Appends a frame and returns where to write its num_channels() values.
  double* AppendUninitialised(double time);

  Eigen::Index size() const { return static_cast<Eigen::Index>(times_.size()); }
  Eigen::Index num_channels() const { return num_channels_; }
  std::span<const double> times() const { return times_; }
  double time(Eigen::Index i) const { return times_[static_cast<size_t>(i)]; }
  std::span<const double> frame(Eigen::Index i) const {
    return {values_.data() + i * num_channels_, static_cast<size_t>(num_channels_)};
  }
  /// All frames as rows (valid until the next change).
  ConstFramesView frames() const { return {values_.data(), size(), num_channels_}; }

 private:
  Eigen::Index num_channels_;
  std::vector<double> times_;
  std::vector<double> values_;
};

/// The streaming form of one bound step.
class StepStream {
 public:
  virtual ~StepStream() = default;
  /// Adds the frame taken at `time` and appends the output frames it completes
  /// (with their times) to `out`.
  /// @throws InvalidArgument when the frame cannot be processed (a time that
  ///   does not increase).
  virtual void Push(double time, std::span<const double> frame, FrameBuffer& out) = 0;
  /// Ends the sequence: appends the remaining output frames and resets.
  virtual void Flush(FrameBuffer& out) = 0;
  /// Drops everything pushed since the last Flush.
  virtual void Reset() = 0;
};

/// The length of one series as the parameter checks see it
/// (Pipeline::CheckLengths): its frames and its duration (last time minus
/// first time, seconds).
struct SeriesLength {
  Eigen::Index frames = 0;
  double duration_s = 0;
};
/// The length of `series`.
SeriesLength LengthOf(const TimeSeries& series);

/// Produces the input of a step for training sequence i (the training data
/// after the steps before it), one sequence at a time.
using SequenceSource = std::function<TimeSeries(size_t)>;

/// One pipeline step. Created by ParseStep (from JSON), then bound to its input
/// channels (Bind), fitted when it learns from data (Fit), then applied.
class Step {
 public:
  virtual ~Step() = default;

  /// The step's JSON name ("median", "scale", ...).
  virtual std::string_view name() const = 0;
  /// Where the step was defined (file and JSON pointer), for error messages.
  const Location& origin() const { return origin_; }

  /// The step as JSON, {"name": {parameters...}}, every parameter explicit; a
  /// fitted learning step includes its "fitted" parameters.
  virtual io::Json ToJson() const = 0;

  /// Resolves the channel selection against `input` and returns the output
  /// channels. Forgets a previous fit when the input differs.
  /// @throws InvalidArgument for a pattern that matches no channel, an
  ///   unknown channel name, or output names that would repeat.
  std::vector<Channel> Bind(const std::vector<Channel>& input);
  bool bound() const { return bound_; }
  const std::vector<Channel>& input_channels() const { return input_; }
  const std::vector<Channel>& output_channels() const { return output_; }
  /// Indices of the selected input channels (after Bind).
  const std::vector<Eigen::Index>& selected() const { return selected_; }

  /// True for steps that learn parameters from training data (scale, pca).
  virtual bool learns() const { return false; }
  /// False for a learning step that has not been fitted.
  virtual bool fitted() const { return true; }
  /// Learns the parameters from `count` training sequences produced one at a
  /// time by `sequence` (streaming accumulators; the data are never
  /// concatenated). The sums are taken per fixed chunk of sequences
  /// (train/sharding.h) and merged in chunk order over `communicator`: rank r
  /// asks `sequence` only for the sequences of its chunks (ShardOf), and every
  /// rank gets the same parameters, the same bits for any number of processes
  /// (docs/distributed.md). Collective: every rank calls it.
  /// @pre bound(). @throws InvalidArgument when the data cannot be fitted
  ///   (e.g. a channel without any value), on every rank alike.
  virtual void Fit(size_t count, const SequenceSource& sequence, Communicator& communicator);
  /// Reads the fitted parameters of a learning step from its JSON form (as
  /// written by ToJson) after Bind. Other steps ignore it.
  /// @throws InputError at the pointer of missing or inconsistent parameters.
  virtual void LoadFitted(const io::JsonValue& step_json);

  /// Applies the step to a whole series (channels = input_channels()).
  /// @pre bound() and fitted().
  virtual TimeSeries Apply(const TimeSeries& series) const = 0;

  /// Frames of its input that one output frame of the step reads: a filter's
  /// window (median, moving_average, savgol: `window`; gaussian: 2 * radius + 1),
  /// 1 for the other steps. Its buffers grow with it, so it is checked against
  /// the data (Pipeline::CheckLengths).
  virtual Eigen::Index extent() const { return 1; }
  /// The parameter that sets extent(), for messages ("window", "radius", "sigma").
  virtual std::string_view extent_parameter() const { return "window"; }
  /// The length of the output for an input of length `in` (an estimate, at
  /// most one frame over, for the steps that change the time axis).
  virtual SeriesLength OutputLength(SeriesLength in) const { return in; }

  /// False for batch-only steps (normalize_length).
  virtual bool streamable() const { return true; }
  /// True when output frame t is at the time of input frame t (false for the
  /// steps that change the time axis: resample, downsample, normalize_length).
  virtual bool keeps_time_axis() const { return true; }
  /// Output frames lag the input by at most this many input frames in the
  /// streaming form (0 for frame-wise steps; for steps that change the time
  /// axis, input frames held back before the output frame they complete).
  virtual Eigen::Index latency() const { return 0; }
  /// The output's uniform rate given the input's (unset = timestamps).
  virtual std::optional<double> OutputRate(std::optional<double> input_rate_hz) const {
    return input_rate_hz;
  }
  /// A fresh streaming form for input at `input_rate_hz` (unset: the pushed
  /// times are the timestamps). @pre bound(), fitted(), streamable().
  /// @throws InvalidArgument when the options do not stream (edge mode "wrap").
  virtual std::unique_ptr<StepStream> Stream(std::optional<double> input_rate_hz) const = 0;

 protected:
  /// Steps that accept "channels" set these from the JSON.
  Step(Location origin, std::optional<std::vector<std::string>> patterns)
      : origin_(std::move(origin)), patterns_(std::move(patterns)) {}

  /// The "channels" member as written (unset = all channels).
  const std::optional<std::vector<std::string>>& patterns() const { return patterns_; }
  /// Adds "channels" to a parameter object when it was given.
  void PatternsToJson(io::Json& parameters) const;
  /// Resolves the selection (default: every channel matched by the patterns,
  /// in input order) into `selected`.
  virtual std::vector<Eigen::Index> Select(const std::vector<Channel>& input) const;
  /// The output channels for the bound input and selection.
  virtual std::vector<Channel> OutputChannels() const = 0;
  /// Called when Bind changes the input (learning steps drop their fit).
  virtual void Unfit() {}

 private:
  Location origin_;
  std::optional<std::vector<std::string>> patterns_;
  bool bound_ = false;
  std::vector<Channel> input_, output_;
  std::vector<Eigen::Index> selected_;
};

/// The step names ParseStep knows, in documentation order.
std::span<const std::string_view> StepNames();

/// Parses one step object {"name": {parameters}} (a bare "name" string means
/// every parameter at its default).
/// @throws InputError at the JSON pointer of an unknown step, an unknown or
///   invalid parameter, or a missing required parameter.
std::unique_ptr<Step> ParseStep(const io::JsonValue& json);

/// Shell-style matching of a whole channel name (core/glob.h).
using ::apprentice::MatchGlob;

/// Indices of the channels matched by `patterns` (names or glob patterns), in
/// pattern order, each channel once (`in_input_order`: sorted by index instead).
/// @throws InvalidArgument naming a pattern that matches no channel.
std::vector<Eigen::Index> SelectChannels(const std::vector<Channel>& channels,
                                         std::span<const std::string> patterns,
                                         bool in_input_order);

}  // namespace apprentice::features
