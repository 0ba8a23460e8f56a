// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The sensor-data discretisers of seed 003 section 3.3, Table 1: raw glove and
/// tracker samples -> primitive symbols (finger bending, fingertip pressure,
/// hand gesture, hand contact, hand rotation, hand orientation, hand XYZ
/// motion and hand RPY motion).
///
/// Every discretiser works on *steps*: the samples at the seed's fixed period
/// (0.15 s, section 3.3; streams.h resamples a recording onto steps). Inputs are SI
/// units or degrees: bending as flexion angles in degrees (0 = straight
/// finger, growing as the finger closes), fingertip pressure in newtons,
/// positions in metres in the world frame (Z up, against gravity),
/// orientations as unit quaternions hand -> world, components (w, x, y, z).
/// The hand frame is the seed's: roll about the hand's x axis, pitch about
/// its y axis, yaw about its z axis (section 3.3, "Roll with X, Pitch with Y, and Yaw
/// with Z").
///
/// Each discretiser has a batch form over all steps and a streaming form
/// (StreamingDiscretiser) whose output at step t equals the batch output at
/// step t exactly. All discretisers are causal: step t's symbol depends on
/// steps t-3 ... t only, so the streaming latency is 0 steps.
///
/// Readings of Table 1 where its typesetting is ambiguous (also in
/// docs/algorithms.md, "Primitives"):
/// - **Bending direction.** Table 1 calls a finger open when fb >= phi_b1: the
///   CaptoGlove's raw value falls as a finger bends. Our channels are flexion
///   angles that rise as it bends, so the inequalities are mirrored: open when
///   fb <= phi_open, half closed when phi_open < fb <= phi_closed, closed otherwise.
///   Hand gesture is mirrored the same way (the mean flexion rising by more
///   than the threshold over 3 steps is *closing*).
/// - **Contact.** Table 1 prints "contact if phi_p > fp > 0", which only works
///   for a sensor that reads exactly 0 below its 100 g floor. We use a
///   contact threshold phi_p1 (above the rest noise) and a strong-contact
///   threshold phi_p2: strong when fp >= phi_p2, contact when phi_p1 <= fp < phi_p2.
/// - **Orientation.** Table 1's second case reads "R[Z, A] >= -phi_o"; the
///   physically meaningful condition (the axis points down) is
///   R[Z, A] <= -phi_o, for the hand axis A with the largest |R[Z, A]|.
/// - **Fast motion.** Table 1's "fast if P[k] >= 0.5 phi_m" contradicts its
///   "motion if 0.5 phi_m >= P[k] >= phi_m". We read a higher fast threshold
///   `fast_factor`*phi_m (default 5, i.e. "5 phi_m"), checked on the 1-step
///   difference only, and signed motion as |P[k]| above the threshold with
///   the sign of P[k].
/// - **Rotation.** Table 1's R_t^{t-1} = (R_{t-1})^-^1 * R_t is the rotation of
///   step t in the hand frame of step t-1; its Euler angles (roll, pitch,
///   yaw) = intrinsic Z-Y-X (yaw, then pitch, then roll). Fast rotations
///   (section 3.3 "higher threshold values are also used to identify fast
///   rotations") use `fast_threshold`.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apprentice/core/time_series.h"

namespace apprentice::primitives {

/// The five fingers, in this order everywhere (arrays, channels, JSON).
inline constexpr int kNumFingers = 5;
/// "thumb", "index", "middle", "ring", "little".
const std::array<std::string_view, kNumFingers>& FingerNames();
/// Per-finger values, thumb first.
using FingerValues = std::array<double, kNumFingers>;

// ---------------------------------------------------------------------------
// Symbols

/// Finger bending state (Table 1, "Fingers bending").
enum class FingerBend : int8_t { kOpen = 0, kHalfClosed = 1, kClosed = 2 };
/// Fingertip contact state (Table 1, "Fingers pressure").
enum class FingerContact : int8_t { kNone = 0, kContact = 1, kStrong = 2 };
/// Hand gesture transition (Table 1, "Hand gesture").
enum class Gesture : int8_t { kNone = 0, kOpening = 1, kClosing = 2 };
/// Motion (or rotation) along one axis: none, slow or fast, + or -.
enum class AxisMotion : int8_t {
  kNone = 0,
  kPositive = 1,
  kPositiveFast = 2,
  kNegative = 3,
  kNegativeFast = 4
};
inline constexpr int kNumAxisMotions = 5;
/// Which hand axis points along world +Z or -Z (Table 1, "Hand orientation").
enum class Orientation : int8_t {
  kRandom = 0,
  kPlusRoll = 1,
  kMinusRoll = 2,
  kPlusPitch = 3,
  kMinusPitch = 4,
  kPlusYaw = 5,
  kMinusYaw = 6
};
inline constexpr int kNumOrientations = 7;

using FingerBends = std::array<FingerBend, kNumFingers>;
using FingerContacts = std::array<FingerContact, kNumFingers>;
/// One AxisMotion per axis: (x, y, z) in the world or (roll, pitch, yaw) in the hand.
using AxisMotions = std::array<AxisMotion, 3>;

/// Stable symbol names: "open", "half_closed", "closed".
std::string_view Name(FingerBend s);
/// "none", "contact", "strong".
std::string_view Name(FingerContact s);
/// "none", "opening", "closing".
std::string_view Name(Gesture s);
/// "random", "+roll", "-roll", "+pitch", "-pitch", "+yaw", "-yaw".
std::string_view Name(Orientation s);
/// "none", or `+axis`, `+axis_fast`, `-axis`, `-axis_fast` (e.g. "-z_fast").
std::string Name(AxisMotion s, std::string_view axis);
/// The sign of a motion: +1, -1 or 0.
int Sign(AxisMotion s);
/// True for kPositiveFast and kNegativeFast.
bool IsFast(AxisMotion s);

// ---------------------------------------------------------------------------
// Thresholds (one struct per discretiser; all of them in Thresholds)

/// Finger bending, per finger, flexion in degrees. Defaults (seed 003 gives
/// no values): a finger within 30 deg of straight is open, one bent past 60 deg is
/// closed. Requires open_max[i] < closed_min[i].
struct BendingThresholds {
  FingerValues open_max = {30, 30, 30, 30, 30};    ///< phi_open: open when fb <= this.
  FingerValues closed_min = {60, 60, 60, 60, 60};  ///< phi_closed: closed when fb > this.
};

/// Fingertip pressure, per finger, newtons. Defaults: contact from 0.5 N
/// (about 50 g, above typical rest noise and below the CaptoGlove's 100 g
/// floor, section 3.3), strong contact from 5 N (about 0.5 kg). Requires
/// 0 < contact_min[i] < strong_min[i].
struct PressureThresholds {
  FingerValues contact_min = {0.5, 0.5, 0.5, 0.5, 0.5};  ///< phi_p1.
  FingerValues strong_min = {5, 5, 5, 5, 5};             ///< phi_p2.
};

/// Hand gesture: the mean over the five fingers of the flexion change over 3
/// steps (Table 1), degrees. Default 10 deg (a fist closing over ~0.5 s changes
/// it by ~45 deg). Requires > 0.
struct GestureThresholds {
  double threshold = 10.0;  ///< th_HG.
};

/// Hand rotation between consecutive steps, radians. Defaults: 5 deg per step
/// (33 deg/s at 0.15 s) is a rotation, 15 deg per step (100 deg/s) a fast one.
/// Requires 0 < threshold < fast_threshold.
struct RotationThresholds {
  double threshold = 0.08726646259971647;       ///< phi_r = 5 deg in radians.
  double fast_threshold = 0.26179938779914941;  ///< 15 deg in radians.
};

/// Hand orientation: the world-Z component of a unit hand axis (the cosine of
/// its angle to world Z). Default cos 30 deg: the axis is within 30 deg of
/// vertical. Requires 0 < threshold <= 1.
struct OrientationThresholds {
  double threshold = 0.86602540378443865;  ///< phi_o.
};

/// Hand motion (XYZ in the world, RPY in the hand frame), metres per step.
/// phi_m on the 1-step difference, level2_factor*phi_m on the 2-step and
/// level3_factor*phi_m on the 3-step difference (seed 003 section 3.3: 1.5 and 1.75),
/// fast motion at fast_factor*phi_m on the 1-step difference. Default phi_m =
/// 1 cm per step (6.7 cm/s at 0.15 s), above hand tremor of a few mm. A
/// steady motion is detected down to about phi_m*1.75/3 ~ 0.58 phi_m per step.
/// Requires phi_m > 0 and 1 < level2_factor, level3_factor < fast_factor.
struct MotionThresholds {
  double threshold = 0.01;      ///< phi_m, metres.
  double level2_factor = 1.5;   ///< Seed 003 section 3.3.
  double level3_factor = 1.75;  ///< Seed 003 section 3.3.
  double fast_factor = 5.0;     ///< Our reading of Table 1's fast case (see the file comment).
};

/// Every discretiser's thresholds (see calibration.h for JSON and for
/// calibrating them from recordings).
struct Thresholds {
  BendingThresholds bending;
  PressureThresholds pressure;
  GestureThresholds gesture;
  RotationThresholds rotation;
  OrientationThresholds orientation;
  MotionThresholds motion;
};

/// @throws InvalidArgument naming the first violated requirement.
void Validate(const Thresholds& thresholds);

// ---------------------------------------------------------------------------
// Scalar rules (Table 1), shared by the batch and streaming forms

/// Table 1, fingers bending (mirrored: see the file comment).
FingerBend ClassifyBending(double flexion, double open_max, double closed_min);
/// Table 1, fingers pressure (with a contact threshold: see the file comment).
FingerContact ClassifyPressure(double pressure, double contact_min, double strong_min);
/// Table 1, hand gesture, from the mean 3-step flexion change.
Gesture ClassifyGesture(double mean_change, double threshold);
/// Table 1, hand motion along one axis, from the 1-, 2- and 3-step
/// differences (nullopt where the step does not exist yet, t < n): fast when
/// |d1| >= fast*phi_m, motion when |d1| >= phi_m, else |d2| >= 1.5 phi_m, else
/// |d3| >= 1.75 phi_m (sign of the difference that fired), none otherwise.
AxisMotion ClassifyMotion(std::optional<double> d1, std::optional<double> d2,
                          std::optional<double> d3, const MotionThresholds& thresholds);
/// Table 1, hand rotation about one axis from its Euler angle (radians).
AxisMotion ClassifyRotation(double angle, const RotationThresholds& thresholds);
/// Table 1, hand orientation from a hand -> world rotation matrix.
Orientation ClassifyOrientation(const Eigen::Matrix3d& hand_to_world,
                                const OrientationThresholds& thresholds);
/// (roll, pitch, yaw) of R = Rz(yaw)*Ry(pitch)*Rx(roll), pitch in [-pi/2, pi/2].
Eigen::Vector3d RollPitchYaw(const Eigen::Matrix3d& rotation);

// ---------------------------------------------------------------------------
// Batch forms: S steps in, S symbols out

/// Rows are steps, columns the fingers (Sx5), degrees.
std::vector<FingerBends> DiscretiseBending(const Eigen::Ref<const FrameMatrix>& flexion,
                                           const BendingThresholds& thresholds);
/// Rows are steps, columns the fingers (Sx5), newtons.
std::vector<FingerContacts> DiscretisePressure(const Eigen::Ref<const FrameMatrix>& pressure,
                                               const PressureThresholds& thresholds);
/// Hand contact (Table 1, section 3.3): true when any finger is in contact or
/// strong contact.
std::vector<bool> DiscretiseHandContact(const std::vector<FingerContacts>& contacts);
/// Hand gesture from Sx5 flexion: step t compares with step t-3; the first
/// three steps are kNone.
std::vector<Gesture> DiscretiseGesture(const Eigen::Ref<const FrameMatrix>& flexion,
                                       const GestureThresholds& thresholds);
/// Hand XYZ motion (Table 1, WM) from Sx3 world positions (metres):
/// P_t^{t-n} = P_t - P_{t-n}.
std::vector<AxisMotions> DiscretiseWorldMotion(const Eigen::Ref<const FrameMatrix>& position,
                                               const MotionThresholds& thresholds);
/// Hand RPY motion (Table 1, HM): the translation of (H_{t-n})^-^1*H_t, i.e.
/// R_{t-n}^T*(P_t - P_{t-n}), the displacement in the hand frame of step t-n.
/// `orientation` has one unit quaternion per step.
/// @throws InvalidArgument when the sizes differ.
std::vector<AxisMotions> DiscretiseHandMotion(const Eigen::Ref<const FrameMatrix>& position,
                                              std::span<const Eigen::Quaterniond> orientation,
                                              const MotionThresholds& thresholds);
/// Hand rotation (Table 1, HR): Euler angles of R_{t-1}^T*R_t; step 0 is none.
std::vector<AxisMotions> DiscretiseRotation(std::span<const Eigen::Quaterniond> orientation,
                                            const RotationThresholds& thresholds);
/// Hand orientation (Table 1, HO) of every step.
std::vector<Orientation> DiscretiseOrientation(std::span<const Eigen::Quaterniond> orientation,
                                               const OrientationThresholds& thresholds);

// ---------------------------------------------------------------------------
// Every discretiser at once, batch and streaming

/// The sensor data of one step.
struct HandSample {
  FingerValues flexion{};                                           ///< Degrees.
  FingerValues pressure{};                                          ///< Newtons.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< Metres, world frame.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< Unit, hand -> world.
};

/// S steps of sensor data, one row / element per step.
struct HandSamples {
  FrameMatrix flexion;                          ///< Sx5, degrees.
  FrameMatrix pressure;                         ///< Sx5, newtons.
  FrameMatrix position;                         ///< Sx3, metres.
  std::vector<Eigen::Quaterniond> orientation;  ///< S unit quaternions.

  int64_t size() const { return static_cast<int64_t>(orientation.size()); }
  HandSample at(int64_t t) const;
};

/// Every primitive of one step.
struct HandSymbols {
  FingerBends bending{};
  FingerContacts pressure{};
  bool contact = false;
  Gesture gesture = Gesture::kNone;
  AxisMotions world_motion{};  ///< x, y, z.
  AxisMotions hand_motion{};   ///< roll, pitch, yaw axes (translation in the hand frame).
  AxisMotions rotation{};      ///< roll, pitch, yaw.
  Orientation orientation = Orientation::kRandom;

  friend bool operator==(const HandSymbols&, const HandSymbols&) = default;
};

/// Every discretiser over all steps.
/// @throws InvalidArgument for inconsistent sizes or invalid thresholds.
std::vector<HandSymbols> Discretise(const HandSamples& samples, const Thresholds& thresholds);

/// Every discretiser one step at a time: Push(sample t) returns the symbols of
/// step t, equal to Discretise(...)[t]. Latency 0 steps (it keeps the last 3
/// steps). No allocation after construction.
class StreamingDiscretiser {
 public:
  /// @throws InvalidArgument for invalid thresholds.
  explicit StreamingDiscretiser(const Thresholds& thresholds);
  HandSymbols Push(const HandSample& sample);
  /// Forgets the history (the next Push is step 0).
  void Reset();
  /// Steps pushed since construction or Reset().
  int64_t steps() const { return steps_; }

 private:
  static constexpr int kHistory = 4;    // steps t-3 ... t
  const HandSample& Back(int n) const;  // step t - n
  Thresholds thresholds_;
  std::array<HandSample, kHistory> history_;
  int64_t steps_ = 0;
};

}  // namespace apprentice::primitives
