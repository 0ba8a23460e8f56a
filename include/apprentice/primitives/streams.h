// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The primitive-variable streams of seed 003 section 3.2.1 and section 4 from a
/// demonstration's glove and tracker channels: hand_xyz, hand_z,
/// hand_rotation, hand_orientation, finger_bending, finger_pressure,
/// hand_gesture, hand_contact, hand_rpy, demo_short (one symbol per frame,
/// kept as the sequence of changes) and demo_long (the chronological merge of
/// the changes of several variables).
///
/// Pipeline: the demonstration is sampled onto *steps* of `step_s` seconds
/// (seed 003 section 3.3: the sensors are read every 0.15 s), the discretisers of
/// discretisers.h turn every step into symbols, each variable maps a step's
/// symbols to one id of its vocabulary, and every frame of the primary stream
/// takes the symbol of the latest step at or before it.
///
/// Every vocabulary is fixed in advance (it does not depend on the data), so
/// a symbol's id is stable across demonstrations and datasets, ready for the
/// per-variable Markov models of seed 003 section 3.2.1.

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/demonstration.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/reporter.h"
#include "apprentice/primitives/discretisers.h"

namespace apprentice::primitives {

/// Which channels carry which sensor reading. The default names are our
/// convention:
/// - `bend_thumb` ... `bend_little`: finger flexion, degrees (0 = straight);
/// - `press_thumb` ... `press_little`: fingertip pressure, newtons;
/// - `pos_x`, `pos_y`, `pos_z`: hand (tracker) position in the world frame,
///   metres, Z up;
/// - `quat_w`, `quat_x`, `quat_y`, `quat_z`: hand orientation hand -> world as
///   a quaternion (normalised on reading).
/// A name is looked up in every stream of the demonstration and must occur in
/// exactly one; `STREAM:CHANNEL` names the stream explicitly.
struct ChannelMap {
  std::array<std::string, kNumFingers> bend = {"bend_thumb", "bend_index", "bend_middle",
                                               "bend_ring", "bend_little"};
  std::array<std::string, kNumFingers> pressure = {"press_thumb", "press_index", "press_middle",
                                                   "press_ring", "press_little"};
  std::array<std::string, 3> position = {"pos_x", "pos_y", "pos_z"};
  std::array<std::string, 4> quaternion = {"quat_w", "quat_x", "quat_y", "quat_z"};

  friend bool operator==(const ChannelMap&, const ChannelMap&) = default;
};

/// The sensor groups of a set-up (issue 21 item 2: glove-only and
/// tracker-only recordings):
/// - `glove`: bending and pressure (ChannelMap::bend, ::pressure);
/// - `orientation`: the IMU's quaternion (ChannelMap::quaternion);
/// - `position`: the wrist tracker (ChannelMap::position).
/// A set-up names which are present (StreamOptions::sensors, primitives.json
/// `streams.sensors`); their channels are then required and the others are
/// never read. The variables needing an absent group (VariablesNeeding) are
/// not extracted, written, merged into demo_long or modelled, and without
/// position no location is read: nothing stands in for a missing sensor.
struct Sensors {
  bool glove = true;
  bool orientation = true;
  bool position = true;

  bool all() const { return glove && orientation && position; }
  bool none() const { return !glove && !orientation && !position; }
  friend bool operator==(const Sensors&, const Sensors&) = default;
};

/// "glove", "orientation", "position" (the names of the groups in files and options).
const std::vector<std::string>& SensorNames();
/// The names of the groups present, in SensorNames() order.
std::vector<std::string> SensorList(const Sensors& sensors);
/// The set-up of the named groups (each of SensorNames(), at most once; no
/// name gives Sensors::none(), which Validate refuses).
/// @throws InvalidArgument "sensors: ..." for an unknown or repeated name.
Sensors ParseSensors(std::span<const std::string> names);
/// The primitive variables (of VariableNames()) that need the group `sensor`:
/// glove: finger_bending, finger_pressure, hand_gesture, hand_contact;
/// orientation: hand_rotation, hand_orientation, hand_rpy; position: hand_xyz,
/// hand_z, hand_rpy, demo_short (and the operations' locations, pbd).
/// @throws InvalidArgument for an unknown group.
const std::vector<std::string>& VariablesNeeding(std::string_view sensor);
/// Whether every group `variable` (a name of VariableNames()) needs is present.
/// @throws InvalidArgument for an unknown variable and for demo_long.
bool HasSensorsFor(std::string_view variable, const Sensors& sensors);

/// The per-frame variables, in output order: hand_xyz, hand_z, hand_rotation,
/// hand_orientation, finger_bending, finger_pressure, hand_gesture,
/// hand_contact, hand_rpy, demo_short.
const std::vector<std::string>& VariableNames();
/// The merged stream's name, "demo_long".
inline constexpr std::string_view kDemoLong = "demo_long";
/// The variables demo_long merges by default: the six of seed 003 section 4
/// (hand_xyz, hand_z, hand_rotation, hand_orientation, finger_bending,
/// finger_pressure) and hand_gesture, whose "hand closing" section 3.2.1 lists among
/// demo_long's primitives.
const std::vector<std::string>& DefaultDemoLongVariables();

/// How a demonstration becomes streams.
struct StreamOptions {
  ChannelMap channels;
  /// Step period in seconds (seed 003 section 3.3: 0.15 s); the thresholds are per
  /// step. 0 = one step per primary-stream frame.
  double step_s = 0.15;
  /// hand_z: a run of one z motion lasting at least this many steps is
  /// "long" (default 4 steps = 0.6 s), a shorter one "short". >= 1.
  int64_t long_motion_steps = 4;
  /// The variables merged into demo_long, in tie-breaking order; each a
  /// name of VariableNames(), no repeats.
  std::vector<std::string> demo_long_variables = DefaultDemoLongVariables();
  /// Optional: the file each stream was read from (stream name -> path). Bad
  /// values are then reported at FILE:LINE:COLUMN (line = frame + 2, below
  /// the CSV header); otherwise at "demonstration ID, stream NAME".
  std::map<std::string, std::string> stream_files;
  /// The sensor groups present (default all three). Variables needing an
  /// absent one are left out (ExtractedVariables, MergedVariables).
  Sensors sensors;
};

/// The variables ExtractPrimitives produces besides demo_long: VariableNames()
/// whose sensors options.sensors has, in that order.
std::vector<std::string> ExtractedVariables(const StreamOptions& options);
/// The variables demo_long merges: options.demo_long_variables whose sensors
/// are present, in that order.
std::vector<std::string> MergedVariables(const StreamOptions& options);
/// One message per absent sensor group naming it and the variables left out
/// (and, without position, the locations); none when all are present.
std::vector<std::string> AbsentSensorMessages(const StreamOptions& options);
/// AbsentSensorMessages as warnings to `reporter` (null-safe). Every command
/// that reads or writes primitives of a set-up calls it once.
void ReportAbsentSensors(const StreamOptions& options, Reporter* reporter);

/// @throws InvalidArgument for a negative or non-finite step, a long_motion_steps
///   below 1, an unknown or repeated demo_long variable, no sensor group at
///   all, or no demo_long variable whose sensors are present.
void Validate(const StreamOptions& options);

/// Refuses a step shorter than the sample period of `d`'s primary stream (its
/// frame period, or for timestamps the mean spacing of its frames): a finer
/// grid only repeats frames, and its size grows without bound (a step of
/// 1e-12 s asked for 8.4 GB). step_s = 0 (one step per frame) always passes.
/// `primitives extract` and `calibrate` call it on every recording; SampleHand
/// itself accepts several steps on one frame and refuses only more than
/// 2^31 - 1 steps.
/// @throws InvalidArgument "step_s: ..." naming the demonstration.
void CheckStep(const StreamOptions& options, const Demonstration& d);

/// `demonstration` as a set-up with only options.sensors would have
/// recorded it: the mapped channels of every absent group are removed from
/// the streams (found as SampleHand finds them, when present), and a stream
/// left without channels is removed (`pbd generate --sensors`: the
/// demonstrator's tracker or glove taken away, so that no file holds a
/// reading the set-up lacks).
/// @throws InvalidArgument when every stream would be removed, or when the
///   primary stream is removed and the new one has another number of frames
///   while the demonstration has label tracks (they are on the primary frames).
Demonstration WithoutAbsentSensors(const Demonstration& demonstration,
                                   const StreamOptions& options);

/// The fixed vocabulary of a variable (a name of VariableNames() or
/// "demo_long" with the default variables). Symbol names:
/// - hand_xyz: the moving axes in x, y, z order, each `+x`, `+x_fast`, `-x`,
///   `-x_fast`, joined by one space ("+x -z_fast"), or "none" (125 symbols);
/// - hand_rpy: the same over the hand axes roll, pitch, yaw (translation in
///   the hand frame, Table 1 HM);
/// - hand_rotation: the same over roll, pitch, yaw rotations (Table 1 HR);
/// - hand_z: "none", or the z motion of a run of steps with its speed and
///   length: `+z_short`, `+z_long`, `+z_fast_short`, `+z_fast_long`, and the
///   same with `-z` (9 symbols; seed 003 section 4 "positive or negative, fast or
///   slow, long or short");
/// - hand_orientation: "random", "+roll", "-roll", "+pitch", "-pitch",
///   "+yaw", "-yaw" (the hand axis along world +Z / -Z);
/// - finger_bending: how many fingers are open, half closed and closed,
///   `open3_half1_closed1` (21 symbols; seed 003 section 3.2.1 "5 fingers open 0
///   closed, 3 fingers open 2 closed...");
/// - finger_pressure: `none4_contact1_strong0` likewise (21 symbols);
/// - hand_gesture: "none", "opening", "closing";
/// - hand_contact: "none", "contact";
/// - demo_short: "none", "+z", "-z" (the direction of z motion only);
/// - demo_long: `VARIABLE:SYMBOL` for every symbol of every merged variable,
///   in variable order.
/// @throws InvalidArgument for an unknown variable.
LabelVocabulary VariableVocabulary(std::string_view variable);
/// demo_long's vocabulary for the given merged variables.
LabelVocabulary DemoLongVocabulary(std::span<const std::string> variables);

/// One kept symbol: where it starts.
struct SymbolEvent {
  int64_t frame = 0;   ///< Primary-stream frame.
  double time = 0;     ///< That frame's time, seconds.
  int32_t symbol = 0;  ///< Id in the stream's vocabulary.

  friend bool operator==(const SymbolEvent&, const SymbolEvent&) = default;
};

/// One primitive variable of one demonstration.
struct PrimitiveStream {
  std::string name;
  LabelVocabulary vocabulary;
  /// One symbol per primary-stream frame; empty for demo_long, whose
  /// simultaneous changes do not fit one symbol per frame.
  LabelTrack track;
  /// The changes only: the first symbol and every symbol that differs from
  /// the one before (for demo_long: every change of every merged variable,
  /// ordered by frame, ties in variable order).
  std::vector<SymbolEvent> events;

  /// The symbol ids of the events (what a Markov model is trained on).
  std::vector<int32_t> Symbols() const;
};

/// A demonstration sampled onto steps.
struct SampledHand {
  std::vector<int64_t> frames;  ///< The primary frame of each step (non-decreasing).
  std::vector<double> times;    ///< Each step's time, seconds.
  /// The readings of the groups in `sensors`; an absent group's part holds
  /// the neutral reading (0, identity quaternion) so that the discretisers
  /// run, and no output variable uses it (ExtractedVariables).
  HandSamples samples;
  Sensors sensors;  ///< StreamOptions::sensors.
};

/// Samples the mapped channels at steps tau_k = t_0 + k*step_s (t_0 the primary
/// stream's start, tau_k < its end time): each stream contributes its last
/// frame at or before tau_k (its first frame before it starts). A missing value
/// (NaN) takes the channel's last value before it (its first value, for
/// leading gaps). Quaternions are normalised. Only the channels of the
/// groups in options.sensors are looked up.
/// @throws InvalidArgument for a channel that is absent or ambiguous, or for
///   invalid options. @throws InputError for a channel without any value or a
///   quaternion of norm below 1e-6 (located as StreamOptions::stream_files says).
SampledHand SampleHand(const Demonstration& demonstration, const StreamOptions& options);

/// Every stream of one demonstration: ExtractedVariables() in order, then demo_long.
struct PrimitiveStreams {
  std::vector<PrimitiveStream> streams;
  int64_t steps = 0;  ///< Steps the demonstration was sampled onto.

  /// @throws InvalidArgument naming the streams if `name` is absent.
  const PrimitiveStream& stream(std::string_view name) const;
};

/// The per-step symbol id of `variable` (not demo_long) for every step.
/// hand_z needs the whole run to know its length: its symbol at step t is
/// final once the run ends or reaches long_motion_steps (the only variable
/// whose streaming latency is not 0: up to long_motion_steps - 1 steps).
std::vector<int32_t> StepSymbols(std::string_view variable, const std::vector<HandSymbols>& steps,
                                 const StreamOptions& options);

/// Samples, discretises and builds every stream of ExtractedVariables(options)
/// and demo_long (of MergedVariables(options)); with every sensor present,
/// all of VariableNames(). A kept variable's stream does not depend on the
/// sensors present.
/// @throws as SampleHand, and InvalidArgument for invalid thresholds.
PrimitiveStreams ExtractPrimitives(const Demonstration& demonstration, const Thresholds& thresholds,
                                   const StreamOptions& options = {});

/// A per-frame stream from a track (e.g. a level read back from a dataset):
/// its events are the starts of its runs, timed by `primary`.
/// @throws InvalidArgument if the track has unlabelled frames, ids outside
///   the vocabulary, or a length other than primary's frames.
PrimitiveStream StreamFromTrack(std::string name, LabelTrack track, LabelVocabulary vocabulary,
                                const TimeSeries& primary);

/// demo_long: the events of `streams` (per-frame streams, merged in the given
/// order), each symbol renamed `NAME:SYMBOL` in DemoLongVocabulary(names).
/// @throws InvalidArgument for a stream that is not a known variable.
PrimitiveStream MergeStreams(std::span<const PrimitiveStream* const> streams);

}  // namespace apprentice::primitives
