// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The built-in demonstrator's seed-002 scenario (Calinon and Billard,
/// sections 2 and 4): eight subjects draw the six gestures of section 2 --
/// the stylised letters A, B and C, waving goodbye, knocking on a door and
/// drinking -- with the right arm, recorded as the paper's two sensors
/// report them: the four arm joint angles at 100 Hz (x-sens motion sensors,
/// 1.5 deg precision; stream `joints`) and the 3-D hand path at 15 Hz (stereo
/// vision, 10 mm precision; stream `hand`). The paper's recordings are not
/// public; docs/demonstrator.md ("The seed-002 scenario") states every number
/// here, what the paper leaves open and what we chose.
///
/// Each subject has an arm of their own (kinematics/arm.h: link lengths and
/// a preferred posture), a speed, an amplitude and a style (a slant and
/// aspect of their strokes, the tilt of their drawing plane, a non-homogeneous
/// time warp as in the paper's Fig. 8); each repetition varies a little
/// around them. The hand path is designed in the shoulder frame, the joint
/// angles come from the inverse kinematics of kinematics/ik.h (warm-started
/// frame to frame, the subject's preferred posture in the null space), and
/// the hand stream is the forward kinematics of those joints.
///
/// @code
///   Dataset d = demonstrator::GenerateSeed002({.repetitions = 2, .seed = 7});
///   io::SaveDatasetFolder(d, "seed002");  // `apprentice dataset generate seed002`
/// @endcode

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/time_series.h"
#include "apprentice/kinematics/arm.h"

namespace apprentice::demonstrator {

inline constexpr std::string_view kSeed002JointStream = "joints";
inline constexpr std::string_view kSeed002HandStream = "hand";
inline constexpr double kSeed002JointRateHz = 100.0;  // section 2: x-sens at 100 Hz
inline constexpr double kSeed002HandRateHz = 15.0;    // section 2: stereo vision at 15 Hz
/// The metadata "generator" of every recording; a change of the generated
/// data makes a new version.
inline constexpr std::string_view kSeed002Generator = "apprentice-demonstrator seed002 1";

/// The six gestures of section 2, in this order: A, B, C, wave, knock, drink
/// (the metadata `class`).
const std::vector<std::string>& Seed002Gestures();
/// `joints`: joint_flexion, joint_abduction, joint_rotation, joint_elbow (deg;
/// the joints of kinematics/arm.h in its order and conventions).
const std::vector<Channel>& Seed002JointChannels();
/// `hand`: hand_x, hand_y, hand_z (m, the shoulder frame of kinematics/arm.h:
/// x forward, y to the left, z up).
const std::vector<Channel>& Seed002HandChannels();

/// One subject: who, their arm, and their way of moving.
struct Seed002Subject {
  std::string name;  ///< s1 ... s8
  kinematics::ArmParameters arm;
  kinematics::JointVector preferred =
      kinematics::JointVector::Zero();  ///< Null-space posture (rad).
  double speed = 1;                     ///< Gesture durations are divided by this.
  double amplitude = 1;                 ///< Gesture sizes are multiplied by this.
  double slant = 0;   ///< Shear of the strokes: rightwards shift per unit of height.
  double aspect = 1;  ///< Height / width factor of the strokes.
  double plane_yaw_rad = 0, plane_tilt_rad = 0;  ///< Turn of the gesture plane.
  double warp1 = 0, warp2 = 0;                   ///< Time-warp coefficients (docs/demonstrator.md).
};

/// What to generate.
struct Seed002Options {
  /// Subjects s1 ... sN, 1-8 (section 2: eight).
  int subjects = 8;
  /// Repetitions of every gesture by every subject, trial index 1 ... R;
  /// 1-100. One gives section 4's experiment: 24 gestures in each split.
  int repetitions = 1;
  uint64_t seed = 1;
  /// False: the sensors add no noise (the streams are the true joints and
  /// their forward kinematics), for tests of the geometry.
  bool noise = true;
};

/// The subjects of `seed` (drawn from their own random streams: subject k is
/// the same whatever the subject count). @throws InvalidArgument for a count
/// outside 1-8.
std::vector<Seed002Subject> Seed002Subjects(uint64_t seed, int subjects);

/// The seed-002 dataset: per subject, per gesture (Seed002Gestures order),
/// `repetitions` recordings with ids `<gesture>-<subject>-r<repetition>`
/// (`wave-s3-r1`), streams `joints` (100 Hz) then `hand` (15 Hz), both from
/// 0 s. Subject s1 ... sN, trial = repetition. Metadata: scenario, class (the
/// gesture), repetition, split ("train" for subjects 1 ... ceil(N/2), else
/// "test": section 4 trains on 4 subjects and tests on the other 4),
/// upper_arm_m and forearm_m (the subject's links), generator, seed.
/// Deterministic: each recording's random streams come from (seed, gesture,
/// subject, repetition) only, so the same options give the same bytes
/// whatever the thread count.
/// @throws InvalidArgument for options outside their ranges.
Dataset GenerateSeed002(const Seed002Options& options);

}  // namespace apprentice::demonstrator
