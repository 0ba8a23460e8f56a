// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The primitive-variable streams of streams.h computed online, one raw
/// sensor frame at a time (seed 003 section 3.3: the glove and tracker are read over
/// a socket and discretised as they arrive).
///
/// StreamingPrimitives is the streaming form of ExtractPrimitives: pushed the
/// frames of a demonstration's primary stream one by one, it emits exactly
/// the events (frame, time and symbol) ExtractPrimitives computes for every
/// variable of VariableNames() and for demo_long. The pipeline is the batch
/// one: sampling onto the steps tau_k = t_0 + k*step_s (SampleHand), the
/// StreamingDiscretiser, the per-step symbols (StepSymbols), the per-frame
/// change events, and the demo_long merge.
///
/// Terminology: a *frame* is one raw reading of both devices (RawFrame),
/// numbered from 0 in push order, so that an event's `frame` is the primary
/// frame ExtractPrimitives reports; a *step* is one 0.15 s sample.
///
/// Latency (how long after a step's frame arrives its events are emitted):
/// - a step tau_k is sampled when the first frame later than tau_k arrives (its
///   sample is the last frame at or before tau_k, which is known only then):
///   at most one frame period;
/// - hand_z knows a run's length only when the run ends or reaches
///   long_motion_steps, so its symbol (and demo_long, whose merge order
///   depends on it) waits up to long_motion_steps - 1 steps (0.45 s by
///   default);
/// - leading missing values take the channel's first value (as SampleHand
///   does), so nothing is emitted until every channel has had a value.

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/labels.h"
#include "apprentice/primitives/discretisers.h"
#include "apprentice/primitives/streams.h"

namespace apprentice::primitives {

/// One raw reading of the glove and the tracker together. Live mode reads both
/// devices in one frame; a device that did not deliver a value leaves NaN,
/// which takes the channel's last value (as SampleHand fills missing values).
/// Units as in ChannelMap: degrees, newtons, metres, quaternion hand -> world
/// (normalised on reading).
struct RawFrame {
  double time = 0;                   ///< Seconds, strictly increasing from frame to frame.
  FingerValues bend{};               ///< Flexion, degrees, thumb first.
  FingerValues pressure{};           ///< Fingertip pressure, newtons, thumb first.
  std::array<double, 3> position{};  ///< Wrist (tracker) x, y, z, metres, world frame.
  std::array<double, 4> quaternion = {1, 0, 0, 0};  ///< w, x, y, z.
};

/// The frame `frame` of a demonstration whose mapped channels are all in its
/// primary stream (the live layout); only the groups in `sensors` are read,
/// the others keep RawFrame's defaults. @throws InvalidArgument for a mapped
/// channel outside the primary stream, or a frame outside it.
RawFrame RawFrameOf(const Demonstration& demonstration, int64_t frame,
                    const ChannelMap& channels = {}, const Sensors& sensors = {});

/// One change event of one stream.
struct LiveEvent {
  int32_t stream = 0;  ///< Index into StreamingPrimitives::stream_names().
  SymbolEvent event;   ///< As in PrimitiveStream::events (frame = pushed frame index).

  friend bool operator==(const LiveEvent&, const LiveEvent&) = default;
};

/// One sampled step.
struct LiveStep {
  int64_t index = 0;  ///< k.
  double time = 0;    ///< tau_k, seconds (as SampledHand::times).
  int64_t frame = 0;  ///< The frame sampled (as SampledHand::frames).
  HandSample sample;  ///< Missing values filled, quaternion normalised; sample.position is the
                      ///< hand position of the step.
  HandSymbols symbols;
};

/// What one Push or Finish produced.
struct LiveUpdate {
  /// The steps sampled and discretised, in step order.
  std::vector<LiveStep> steps;
  /// The events that became known. Within one stream in time order, across
  /// streams in the order they became known (hand_z and demo_long late).
  std::vector<LiveEvent> events;

  void clear() {
    steps.clear();
    events.clear();
  }
};

/// The streaming form of ExtractPrimitives.
///
/// @code
///   StreamingPrimitives live(thresholds);
///   for (const RawFrame& f : socket_frames) {
///     for (const LiveEvent& e : live.Push(f).events) Use(live.stream_names()[e.stream], e.event);
///   }
///   live.Finish();  // the steps and events still pending at the end
/// @endcode
/// The concatenated events of one stream equal ExtractPrimitives' events of
/// that stream, frame, time and symbol, when the same frames are pushed and
/// Finish is given the primary stream's end_time() (see Finish).
///
/// Steady state allocates nothing per frame except StepSymbols' small
/// result vectors once per step; the returned update is a buffer reused by
/// the next call.
class StreamingPrimitives {
 public:
  /// StreamOptions::channels and stream_files do not apply (frames come as
  /// RawFrame). The values of a sensor group absent from options.sensors are
  /// ignored (NaN or not), and only ExtractedVariables(options) are streamed.
  /// @throws InvalidArgument for invalid thresholds or options.
  explicit StreamingPrimitives(const Thresholds& thresholds, const StreamOptions& options = {});

  /// Adds one frame. The update is valid until the next Push, Finish or Reset.
  /// @throws InvalidArgument (and leaves the state unchanged) for a
  ///   non-finite time or one not after the previous frame's, an infinite
  ///   value, a quaternion (after filling missing components) of norm below
  ///   1e-6, or a call after Finish.
  const LiveUpdate& Push(const RawFrame& frame);
  const LiveUpdate& Push(double time, const FingerValues& bend, const FingerValues& pressure,
                         const std::array<double, 3>& position,
                         const std::array<double, 4>& quaternion_wxyz);
  /// Adds several frames (one socket read may deliver a few), as many Push
  /// calls would, with one update for all of them. @throws as Push for the
  ///   first bad frame: the frames before it stay pushed (frames() counts
  ///   them) and their output is in update().
  const LiveUpdate& Push(std::span<const RawFrame> frames);

  /// Ends the stream: samples the remaining steps tau_k < end_s (the last frame
  /// for all of them), resolves hand_z's last run and flushes every stream.
  /// `end_s` is the time just after the last frame (TimeSeries::end_time());
  /// by default the last time plus the mean frame spacing (what end_time()
  /// gives for timestamps; for a uniformly sampled series pass its
  /// end_time(), start + n / rate, which may differ in the last bit). Without
  /// any frame pushed, nothing is emitted.
  /// @throws InvalidArgument for an end before the last frame, a channel that
  ///   never had a value, or a second Finish.
  const LiveUpdate& Finish(std::optional<double> end_s = std::nullopt);

  /// The last call's output.
  const LiveUpdate& update() const { return update_; }

  /// Forgets everything (the next Push is frame 0).
  void Reset();

  /// ExtractedVariables(options) in order, then "demo_long".
  const std::vector<std::string>& stream_names() const { return names_; }
  /// The index of `name` in stream_names(). @throws InvalidArgument if absent.
  int32_t StreamIndex(std::string_view name) const;
  /// The vocabulary of stream `index` (demo_long's for the configured variables).
  const LabelVocabulary& vocabulary(int32_t index) const;
  const StreamOptions& options() const { return options_; }
  int64_t frames() const { return frames_; }          ///< Frames pushed.
  int64_t steps() const { return processed_steps_; }  ///< Steps discretised so far.
  bool finished() const { return finished_; }
  /// Every event of a frame earlier than this time has been emitted, in
  /// every stream: the streams are final before it (-inf before the first
  /// emission, +inf after Finish). Steps are final once emitted.
  double complete_until() const { return complete_until_; }

 private:
  static constexpr int kChannels = 2 * kNumFingers + 3 + 4;
  using Values = std::array<double, kChannels>;

  // A step sampled but not yet discretised (leading channels without a value).
  struct HeldStep {
    int64_t index = 0;
    double time = 0;
    int64_t frame = 0;
    double frame_time = 0;
    Values values{};
  };
  // A step of a hand_z run whose length is not known yet.
  struct PendingZ {
    int64_t frame = 0;
    double frame_time = 0;
  };
  // The per-frame change events of one per-step stream: the steps of one
  // frame collapse to the last one (ExtractPrimitives' per-frame fill).
  struct Grouper {
    bool has_pending = false;
    int64_t frame = 0;
    double time = 0;
    int32_t symbol = 0;
    bool has_emitted = false;
    int32_t last_emitted = 0;
  };

  static Values ToValues(const RawFrame& frame);
  void PushOne(const RawFrame& frame);
  // The filled values of step index `index` sampled at `frame`.
  void SampleStep(int64_t index, int64_t frame, double frame_time);
  void ProcessStep(int64_t index, double time, int64_t frame, double frame_time,
                   const Values& values);
  void FeedZ(int64_t frame, double frame_time, AxisMotion motion);
  void Feed(size_t variable, int64_t frame, double frame_time, int32_t symbol);
  // Turns a variable's pending frame into an event if its symbol changed.
  void Emit(size_t variable);
  // Emits every pending event no future step can change; `future_frame` is the
  // smallest frame a step not yet sampled can have.
  void Flush(int64_t future_frame);
  double StepTime(int64_t k) const;
  bool Complete() const { return known_count_ == kChannels; }

  Thresholds thresholds_;
  StreamOptions options_;
  std::vector<std::string> names_;
  std::vector<LabelVocabulary> vocabularies_;
  std::vector<size_t> merged_;            // variable indices merged into demo_long, in order
  std::vector<int32_t> merged_offset_;    // their offsets in demo_long's vocabulary
  std::vector<int32_t> merged_position_;  // per variable, its index in merged_ or -1
  std::vector<int32_t> stream_of_;        // per variable, its index in names_ or -1 (left out)
  Values neutral_{};                      // per channel: NaN = read, else an absent group's value
  size_t hand_z_ = 0;                     // index of hand_z in VariableNames()
  std::array<int32_t, kNumAxisMotions> z_short_{}, z_long_{};

  StreamingDiscretiser discretiser_;
  LiveUpdate update_;
  std::vector<HandSymbols> one_step_;  // StepSymbols' input, reused

  // Frames.
  int64_t frames_ = 0;
  double first_time_ = 0, last_time_ = 0;
  Values last_{};        // last value of every channel (NaN while none)
  Values first_{};       // first value of every channel
  int known_count_ = 0;  // channels with a value
  bool finished_ = false;
  double complete_until_ = 0;

  // Steps.
  int64_t next_step_ = 0;  // next step index to sample
  int64_t processed_steps_ = 0;
  std::vector<HeldStep> held_;

  // hand_z runs.
  bool z_in_run_ = false;
  AxisMotion z_motion_ = AxisMotion::kNone;
  int64_t z_length_ = 0;
  bool z_resolved_ = false;
  std::vector<PendingZ> z_pending_;

  std::vector<Grouper> groupers_;                      // one per variable of VariableNames()
  std::vector<std::deque<SymbolEvent>> merge_queues_;  // per merged variable
};

}  // namespace apprentice::primitives
