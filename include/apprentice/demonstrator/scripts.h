// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Operation motion scripts: each operation of seed 003 Table 2 as the
/// approach from the current wrist pose to the operation's location plus its
/// action, written into a HandPlan (the hand's noise-free signals over time).
///
/// Placement follows seed 003 section 3.3's offline calibration: while an operation
/// acts, the wrist is at `A - calibration*length`, where A is the operation's
/// actuation point (the object's reference point on the bench for G, P, GT,
/// PT and PW; the tip for SS, SL and C; the hammer face for H; the tape
/// roller for T) and `calibration` the operation's vector in the catalogue.
///
/// Fingers: the *base* flexion of each finger is the grip's closure; the
/// pressure of finger i is F_i*g(t)*S((base_i - contact_i) / squeeze) with
/// F_i the subject's grip force on the object, g the grip-force factor track,
/// contact_i the flexion at which the finger first touches the object and S
/// the minimum-jerk ramp clamped to [0, 1]: pressure rises only once the
/// fingers reach the object and falls to 0 as they open past it. Finger
/// motions that keep contact (rolling a screwdriver, a squeeze) are offsets
/// that do not move the contact point.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/motion.h"
#include "apprentice/demonstrator/random.h"
#include "apprentice/demonstrator/sensors.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/recording.h"

namespace apprentice::demonstrator {

/// The operation codes the scripts know: G, P, GT, PT, PW, SS, SL, H, T, C.
const std::vector<std::string>& KnownOperations();
/// True for G and GT (a regrasp repeats them).
bool IsGrasp(std::string_view code);
/// True for operations done with a top grasp (GT, PT).
bool IsTopGrip(std::string_view code);
/// True for the operations that act on something at a location (PW, SS, SL,
/// H, T, C), as opposed to taking and putting the object.
bool IsAction(std::string_view code);

/// The hand's planned signals before tremor and sensors.
class HandPlan {
 public:
  HandPlan(const Pose& pose, const Fingers& flexion);

  PoseTrack pose;
  std::array<ScalarTrack, 5> flexion;  ///< Base = closure; terms = contact-keeping motion.
  ScalarTrack grip{1.0};               ///< Grip-force factor (1 = holding force).
  Fingers contact_flexion{};           ///< Of the grip in use (degrees).
  Fingers grip_force_n{};              ///< Per finger at factor 1.
  Fingers max_flexion_deg{};           ///< Flexion readings stay within [0, this].
  double squeeze_deg = 5;

  /// The latest end of all tracks.
  double end_time() const;
  /// Every track holds until end_time().
  void Sync();
  /// Every track holds for `duration` after Sync().
  void HoldAll(double duration);
  /// The true hand at time t.
  HandState At(double t) const;
};

/// Where the object is and what the hand holds.
enum class Grip { kNone, kSide, kTop };
struct WorldState {
  Grip grip = Grip::kNone;
  Eigen::Vector3d object_point = Eigen::Vector3d::Zero();  ///< Reference point when on the bench.
  std::string object_area;       ///< Where it lies, or where it was taken from.
  std::string last_action_area;  ///< Where the last action acted ("" = none yet).
  std::string last_operation;    ///< The last operation performed ("" = none yet).
  Pose grasp_wrist;              ///< Wrist pose of the last grasp (for a regrasp).
};

/// Everything a script reads; `rng` is the recording's random stream.
struct ScriptContext {
  const DemonstratorConfig& config;
  const SubjectProfile& subject;
  const ObjectProfile& profile;
  const pbd::ObjectSpec& object;
  const pbd::Workbench& bench;
  Rng& rng;
};

/// The state `first_operation` usually follows, with the plan starting there:
/// the hand at rest with the object on the bench at `area` (G, GT), or the
/// object taken at `area` and lifted (side grasp for P and the actions, top
/// grasp for PT). The contact flexion is that of the grip `top_grip` names.
/// @throws InvalidArgument for an unknown operation or area.
HandPlan StartPlan(const ScriptContext& context, WorldState& state,
                   std::string_view first_operation, const std::string& area, bool top_grip);

/// Appends operation `code` at `area` (the area's name; for G and GT the area
/// where the object lies) and returns its ground truth: the segment from the
/// plan's end before it (its pause and approach included) to its end.
/// @throws InvalidArgument for an unknown operation or area.
pbd::TruthSegment PerformOperation(const ScriptContext& context, HandPlan& plan, WorldState& state,
                                   std::string_view code, const std::string& area);

/// A regrasp right after a G (or GT): lower the object back onto the bench,
/// open partially, close again, lift. Its truth names the grasp's code.
/// @pre state.grip is not Grip::kNone.
pbd::TruthSegment PerformRegrasp(const ScriptContext& context, HandPlan& plan, WorldState& state);

/// The operation's calibration vector times the object's length (the wrist ->
/// actuation point vector of section 3.3); zero when the object lacks `code`.
Eigen::Vector3d ActuationOffset(const pbd::ObjectSpec& object, std::string_view code);

}  // namespace apprentice::demonstrator
