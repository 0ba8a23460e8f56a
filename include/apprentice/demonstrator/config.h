// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Every number the built-in demonstrator uses: sample rate, reach model,
/// hand geometry, the physical objects, the motion profile of each operation,
/// the four subjects, per-trial variation, process disturbances and the
/// sensor models. The defaults are version 1 of the demonstrator, frozen:
/// docs/demonstrator.md states each number and where it comes from, and a
/// released version never changes (new numbers make a new version).
///
/// Units are in the member names: `_s` seconds, `_m` metres, `_mm`
/// millimetres, `_deg` degrees, `_n` newtons, `_kg` kilograms, `_hz` hertz.
/// Frames: the workbench frame of pbd::Workbench (x along the bench, y away
/// from the user, z up, z = 0 on the bench); the hand frame of the glove
/// (x = roll axis, forearm -> middle finger; y = pitch axis, thumb side; z =
/// yaw axis, out of the back of the hand). Orientations in the configuration
/// are roll-pitch-yaw of the hand frame in the workbench frame, R =
/// Rz(yaw)*Ry(pitch)*Rx(roll), in degrees.
///
/// JSON form: `{"format": "apprentice-demonstrator", "version": 1, ...}` with
/// one member per struct below, names as the member names. Members of objects
/// may be omitted (they keep their version-1 values); every element of the
/// `objects` and `subjects` arrays must be complete.

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/io/json.h"

namespace apprentice::demonstrator {

inline constexpr std::string_view kConfigFormat = "apprentice-demonstrator";
inline constexpr int kConfigVersion = 1;

/// Per-finger values, thumb first (as primitives::FingerValues).
using Fingers = std::array<double, 5>;
/// A 3-vector (x, y, z) or (roll, pitch, yaw).
using Vec3 = std::array<double, 3>;

/// A value drawn uniformly from [min, max] for every trial. JSON: [min, max].
struct Interval {
  double min = 0;
  double max = 0;
  friend bool operator==(const Interval&, const Interval&) = default;
};

/// A count drawn uniformly from {min, ..., max}. JSON: [min, max].
struct CountInterval {
  int min = 0;
  int max = 0;
  friend bool operator==(const CountInterval&, const CountInterval&) = default;
};

/// Rests and pauses.
struct TimingConfig {
  Interval rest_s = {0.5, 1.5};     ///< Still hand at the start and at the end of a recording.
  Interval pause_s = {0.05, 0.25};  ///< Hesitation before each operation (part of its segment).
  friend bool operator==(const TimingConfig&, const TimingConfig&) = default;
};

/// Point-to-point reaches: minimum-jerk, duration T = base_s + per_m_s*D for a
/// distance D, scaled by the subject and the trial, and lengthened when the
/// peak speed 1.875*D/T would pass max_speed.
struct ReachConfig {
  double base_s = 0.35;
  double per_m_s = 1.3;
  double max_speed_m_s = 0.95;
  /// Reaches longer than 0.1 m pass a via point this far above the midpoint.
  double clearance_m = 0.05;
  /// Final approach / retreat: the hand's last straight stretch onto a grasp
  /// or an engagement (and back), along the approach direction.
  double approach_m = 0.07;
  double approach_s = 0.45;
  friend bool operator==(const ReachConfig&, const ReachConfig&) = default;
};

/// Hand posture and grip geometry.
struct HandConfig {
  Vec3 rest_position_m = {0.60, 0.04, 0.07};  ///< Wrist at rest, in front of the user.
  Vec3 rest_rpy_deg = {45, 0, 90};            ///< Relaxed, half-way between palm down and thumb up.
  Vec3 side_rpy_deg = {90, 0, 90};            ///< Side grasp: fingers forward (+y), thumb up (+z).
  Vec3 top_rpy_deg = {0, 0, 90};              ///< Top grasp: fingers forward, palm down.
  Fingers rest_flexion_deg = {15, 18, 20, 22, 24};
  Fingers open_flexion_deg = {6, 5, 5, 6, 8};          ///< Pre-shaped open hand before a grasp.
  Fingers max_flexion_deg = {75, 100, 105, 105, 100};  ///< Fist (soft limit of the contact model).
  /// Finger length / hand length (thumb's free part, index ... little).
  Fingers finger_length_fraction = {0.33, 0.38, 0.43, 0.40, 0.32};
  /// Glove flexion per radian of wrap angle around a handle.
  Fingers wrap_gain = {0.45, 0.5, 0.5, 0.5, 0.5};
  double finger_half_thickness_m = 0.009;
  /// Flexion past first contact at full grip force (soft tissue compression).
  double squeeze_deg = 5;
  /// Share of the grip's normal force carried by each finger (sums to 1).
  Fingers force_share = {0.32, 0.22, 0.20, 0.15, 0.11};
  /// After a release the fingers relax this fraction of the way from open to
  /// rest while the hand retracts (they reach rest only at the next reach).
  double relax_fraction = 0.5;
  double min_grip_force_n = 8;  ///< People grip light objects with at least this total force.
  double grip_safety = 1.8;     ///< Grip force / the force that just avoids slip.
  friend bool operator==(const HandConfig&, const HandConfig&) = default;
};

/// The physical object behind a catalogue object (by name).
struct ObjectProfile {
  std::string name;
  double grip_diameter_m = 0.03;     ///< What the fingers wrap around in a side grasp.
  double top_grip_diameter_m = 0.0;  ///< Cap / neck for a top grasp; 0 = none.
  double mass_kg = 0.2;
  double friction = 0.5;    ///< Skin-on-object friction coefficient.
  double adjust_deg = 0.0;  ///< Precise finger adjustments during G and P (0 = none).
  friend bool operator==(const ObjectProfile&, const ObjectProfile&) = default;
};

/// G and GT.
struct GraspConfig {
  double close_s = 0.55;
  double hold_s = 0.15;
  double lift_s = 0.55;
  double top_descent_m = 0.10;  ///< GT / PT: vertical approach from above.
  double top_descent_s = 0.5;
  friend bool operator==(const GraspConfig&, const GraspConfig&) = default;
};

/// P and PT.
struct PlaceConfig {
  double lower_s = 0.6;
  double release_grip = 0.6;  ///< Grip force factor once the object rests on the bench.
  double open_s = 0.45;
  double retract_s = 0.45;
  double retract_up_m = 0.03;
  friend bool operator==(const PlaceConfig&, const PlaceConfig&) = default;
};

/// A regrasp (section 3.2.4): the extra G right after a G.
struct RegraspConfig {
  double lower_m = 0.0;  ///< Height above the grasp pose where the object is regrasped.
  double lower_s = 0.45;
  double open_deg = 15;  ///< Partial opening below the contact flexion.
  double open_s = 0.3;
  double close_s = 0.35;
  friend bool operator==(const RegraspConfig&, const RegraspConfig&) = default;
};

/// PW: wrist roll about the hand's roll axis (negative = pronation, pouring to the left).
struct PourConfig {
  Interval roll_deg = {-120, -90};
  double roll_s = 1.0;
  Interval hold_s = {1.0, 2.0};
  double hold_roll_deg = -10;  ///< Further roll while pouring (the bottle empties).
  double return_s = 0.9;
  double height_m = 0.17;  ///< Bottle base above the bench while pouring (beside a glass).
  friend bool operator==(const PourConfig&, const PourConfig&) = default;
};

/// SS: wrist rotation about the roll axis (the screwdriver's axis).
struct ScrewStrongConfig {
  CountInterval turns = {3, 5};
  Interval amplitude_deg = {40, 70};  ///< +/- about the mean roll.
  double period_s = 0.9;
  double pressure_factor = 2.5;  ///< Grip force while turning / holding force.
  double regrip_deg = 6;         ///< Fingers loosen on each return stroke.
  double push_m = 0.003;         ///< Forward advance per turn (the screw going in).
  double height_m = 0.06;        ///< Screw height (in a vertical panel).
  friend bool operator==(const ScrewStrongConfig&, const ScrewStrongConfig&) = default;
};

/// SL: thumb, index and middle roll the handle; the wrist stays still.
struct ScrewLightConfig {
  CountInterval cycles = {4, 7};
  Interval amplitude_deg = {15, 20};
  double period_s = 0.6;
  /// Per-finger share and phase of the oscillation (-1 = opposite phase).
  Fingers finger_weights = {-1, 1, 1, 0, 0};
  double pressure_factor = 0.9;
  double height_m = 0.06;
  friend bool operator==(const ScrewLightConfig&, const ScrewLightConfig&) = default;
};

/// H: strikes = backswing (raise and cock), fast downswing, impact, rebound.
struct HammerConfig {
  CountInterval strikes = {3, 6};
  Interval raise_m = {0.08, 0.14};
  double cock_deg = 35;  ///< Rotation at the top of the backswing (head up).
  /// Rotation axis of the swing in the hand frame: the palm normal, the axis of
  /// a blow with the thumb on top.
  Vec3 axis = {0, 0, 1};
  double grip_factor = 1.4;
  double backswing_s = 0.38;
  double downswing_s = 0.13;
  double rebound_m = 0.012;
  double rebound_s = 0.12;
  double pause_s = 0.12;
  double impact_factor = 3.0;  ///< Extra grip force at impact, decaying.
  double impact_decay_s = 0.05;
  double height_m = 0.03;  ///< Nail head height.
  friend bool operator==(const HammerConfig&, const HammerConfig&) = default;
};

/// T: press the roller onto the surface, stroke, twist to cut.
struct TapeConfig {
  Interval stroke_m = {0.20, 0.30};
  double speed_m_s = 0.25;      ///< Mean stroke speed.
  Vec3 direction = {0, -1, 0};  ///< Stroke direction in the bench frame (towards the user).
  double hover_m = 0.04;        ///< Above the start before pressing down.
  double press_s = 0.3;
  double press_down_m = 0.004;
  double press_factor = 1.8;
  double twist_deg = 40;
  Vec3 twist_axis = {1, 0, 0};  ///< In the hand frame.
  double twist_s = 0.35;
  double lift_m = 0.04;
  double height_m = 0.0;  ///< Taped surface height.
  friend bool operator==(const TapeConfig&, const TapeConfig&) = default;
};

/// C: squeezes of the handles.
struct CutConfig {
  CountInterval squeezes = {1, 3};
  Interval flexion_deg = {10, 20};
  double squeeze_s = 0.35;
  double release_s = 0.3;
  double pause_s = 0.2;
  double pressure_factor = 3.0;
  double height_m = 0.06;  ///< Wire height.
  friend bool operator==(const CutConfig&, const CutConfig&) = default;
};

/// The motion profile of every operation.
struct OperationsConfig {
  GraspConfig grasp;
  PlaceConfig place;
  RegraspConfig regrasp;
  PourConfig pour;
  ScrewStrongConfig screw_strong;
  ScrewLightConfig screw_light;
  HammerConfig hammer;
  TapeConfig tape;
  CutConfig cut;
  friend bool operator==(const OperationsConfig&, const OperationsConfig&) = default;
};

/// One demonstrator (seed 003 section 4: three men and a woman, different hand sizes).
struct SubjectProfile {
  std::string name;             ///< Demonstration subject: "s1".
  std::string sex;              ///< "male" or "female" (documentation only).
  double hand_length_m = 0.19;  ///< Wrist crease to middle fingertip.
  double strength = 1.0;        ///< Grip force factor.
  double speed = 1.0;           ///< Durations are divided by this.
  double lift_height_m = 0.10;
  double roll_factor = 1.0;   ///< Scales wrist-roll amplitudes (PW, SS, T).
  double curvature_m = 0.03;  ///< Sideways bulge of reaches (+ = to the right).
  double tremor_mm = 0.03;    ///< Physiological tremor, RMS per axis.
  double tremor_hz = 9.5;     ///< Its centre frequency (two components +/-1 Hz).
  double sway_mm = 0.8;       ///< Slow postural sway, RMS per axis (0.3-1.5 Hz).
  friend bool operator==(const SubjectProfile&, const SubjectProfile&) = default;
};

/// Per-trial variation.
struct VariationConfig {
  double duration = 0.12;      ///< Each phase's duration x U(1 - d, 1 + d).
  double amplitude = 0.10;     ///< Heights, curvature and roll amplitudes x U(1 - a, 1 + a).
  double location = 0.5;       ///< Objects land uniformly within this fraction of an area's radius.
  double orientation_deg = 4;  ///< Heading +/- this, tilt +/- half of it, per operation.
  Vec3 rest_position_m = {0.08, 0.03, 0.01};  ///< Rest pose jitter (+/- per axis).
  friend bool operator==(const VariationConfig&, const VariationConfig&) = default;
};

/// Process disturbances (seed 003 section 3.2.4).
struct DisturbanceConfig {
  double regrasp_probability = 0.10;  ///< After each G / GT: an extra one.
  /// After a G / GT followed by more operations: an intermediate set-down and
  /// re-grasp (P + G, or PT + GT) at another area.
  double superfluous_probability = 0.08;
  friend bool operator==(const DisturbanceConfig&, const DisturbanceConfig&) = default;
};

/// Glove flex sensors: reading = gain*flexion + offset + drift + noise.
struct FlexSensorConfig {
  double noise_deg = 0.8;
  double gain_sd = 0.03;  ///< Per-finger, per-recording gain error.
  double offset_sd_deg = 1.5;
  double drift_sd_deg = 1.0;  ///< Ornstein-Uhlenbeck baseline drift.
  double drift_time_s = 20;
  friend bool operator==(const FlexSensorConfig&, const FlexSensorConfig&) = default;
};

/// Fingertip pressure (CaptoGlove: 100 g - 10 kg, seed 003 section 3.3).
struct PressureSensorConfig {
  double floor_n = 0.98;       ///< Readings below read 0 (100 g).
  double saturation_n = 98.1;  ///< 10 kg.
  double noise_n = 0.1;
  double noise_fraction = 0.03;  ///< Plus this fraction of the force.
  double bend_crosstalk_n_per_deg = 0.004;
  double neighbour_crosstalk = 0.05;  ///< Share of each neighbouring finger's force.
  friend bool operator==(const PressureSensorConfig&, const PressureSensorConfig&) = default;
};

/// Glove IMU orientation.
struct ImuConfig {
  double noise_deg = 1.0;                 ///< RMS rotation angle of the noise.
  double noise_time_s = 0.1;              ///< Its correlation time (the attitude filter).
  double alignment_sd_deg = 1.0;          ///< Glove-on-hand misalignment per recording.
  double yaw_drift_sd_deg_per_min = 1.0;  ///< Heading drift rate per recording.
  friend bool operator==(const ImuConfig&, const ImuConfig&) = default;
};

/// VIVE Tracker 2.0 position.
struct TrackerConfig {
  double jitter_mm = 0.3;   ///< White noise per axis.
  double bias_sd_mm = 1.2;  ///< Per-recording offset per axis.
  double wander_mm = 0.5;   ///< Ornstein-Uhlenbeck error per axis.
  double wander_time_s = 2.0;
  friend bool operator==(const TrackerConfig&, const TrackerConfig&) = default;
};

/// Dropped frames: a two-state (Gilbert-Elliott) chain with this long-run
/// fraction of dropped frames and this mean burst length.
struct DropoutConfig {
  double rate = 0.01;
  double burst_frames = 3.0;
  friend bool operator==(const DropoutConfig&, const DropoutConfig&) = default;
};

/// Every sensor.
struct SensorConfig {
  FlexSensorConfig flex;
  PressureSensorConfig pressure;
  ImuConfig imu;
  TrackerConfig tracker;
  DropoutConfig glove_dropout = {.rate = 0.01, .burst_frames = 3.0};
  DropoutConfig tracker_dropout = {.rate = 0.005, .burst_frames = 4.0};
  friend bool operator==(const SensorConfig&, const SensorConfig&) = default;
};

/// The objects of DefaultCatalogue() as version 1 knows them.
std::vector<ObjectProfile> DefaultObjectProfiles();
/// The four subjects of version 1.
std::vector<SubjectProfile> DefaultSubjects();

/// Everything. A default-constructed config is version 1 (DefaultConfig()).
struct DemonstratorConfig {
  double rate_hz = 30;  ///< Both devices' sample rate.
  TimingConfig timing;
  ReachConfig reach;
  HandConfig hand;
  std::vector<ObjectProfile> objects = DefaultObjectProfiles();
  OperationsConfig operations;
  std::vector<SubjectProfile> subjects = DefaultSubjects();
  VariationConfig variation;
  DisturbanceConfig disturbances;
  SensorConfig sensors;

  /// The profile called `name`. @throws InvalidArgument naming the profiles.
  const ObjectProfile& object(std::string_view name) const;

  friend bool operator==(const DemonstratorConfig&, const DemonstratorConfig&) = default;
};

/// Version 1, frozen.
DemonstratorConfig DefaultConfig();

/// @throws InvalidArgument naming the first invalid member by its dotted path
///   ("sensors.flex.noise_deg: expected a number >= 0, found -1").
void Validate(const DemonstratorConfig& config);

/// The JSON form (validates first). @throws InvalidArgument if invalid.
io::Json ConfigToJson(const DemonstratorConfig& config);
/// Strict parse: unknown members, wrong types, out-of-range values, a wrong
/// format or version all throw InputError at `file` and the JSON Pointer.
DemonstratorConfig ParseConfig(std::string_view text, const std::string& file);
/// ParseConfig of a file's contents. @throws InputError if unreadable.
DemonstratorConfig ReadConfig(const std::string& path);
/// Writes ConfigToJson atomically. @throws IoError, InvalidArgument.
void WriteConfig(const std::string& path, const DemonstratorConfig& config);

}  // namespace apprentice::demonstrator
