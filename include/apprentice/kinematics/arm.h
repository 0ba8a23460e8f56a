// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A 4-DOF arm as in seed 002 section 2 (Calinon and Billard): three shoulder
/// joints and one elbow joint, the right arm of the HOAP-2 humanoid and of the
/// demonstrators wearing the x-sens sensors. Forward kinematics of the elbow
/// and the hand, and the analytic 3x4 Jacobian of the hand position.
///
/// Conventions (docs/kinematics.md has the figure-free version with examples):
/// - The shoulder frame: origin at the centre of the right shoulder joint,
///   x forward (in front of the body), y to the subject's left, z up; metres.
/// - The zero pose: the arm hangs straight down (upper arm and forearm along
///   -z), the palm facing the body.
/// - Joint angles in radians, applied in this order from the torso out:
///   theta_1 shoulder flexion (+) / extension (-): about -y, +90 deg points
///            the straight arm forward (+x);
///   theta_2 shoulder abduction (+) / adduction (-): about the flexed -x
///            axis, +90 deg from the zero pose points the arm to the right
///            side (-y);
///   theta_3 humeral rotation, internal (+) / external (-): about the upper
///            arm's long axis; with the elbow bent 90 deg and theta_1 = theta_2
///            = 0, +90 deg turns the forearm from forward (+x) to across the
///            body (+y);
///   theta_4 elbow flexion (+): about the upper arm's rotated -y axis, 0 =
///            straight, +90 deg = the forearm at a right angle, bending the
///            same way as flexion.
///   So R_shoulder = Ry(-theta_1) Rx(-theta_2) Rz(theta_3), the elbow is at
///   R_shoulder (0, 0, -l_upper) and the hand at elbow + R_shoulder
///   Ry(-theta_4) (0, 0, -l_fore).
/// - Singular poses: the straight elbow (theta_4 = 0: the hand cannot move
///   along the arm, and humeral rotation does not move it at all) and the
///   gimbal lock at theta_2 = +/-90 deg (the flexion and rotation axes align).
///
/// @code
///   kinematics::ArmParameters arm;  // 0.30 m + 0.27 m, human joint ranges
///   arm.Validate();
///   kinematics::JointVector q(std::numbers::pi / 2, 0, 0, 0);  // straight forward
///   Eigen::Vector3d hand = kinematics::HandPosition(arm, q);  // (0.57, 0, 0)
///   kinematics::ArmJacobian j = kinematics::HandJacobian(arm, q);
/// @endcode

#include <array>
#include <numbers>
#include <string_view>

#include <Eigen/Core>

namespace apprentice::kinematics {

inline constexpr int kArmJoints = 4;
/// Joint angles (rad): flexion, abduction, humeral rotation, elbow flexion.
using JointVector = Eigen::Matrix<double, kArmJoints, 1>;
/// d hand / d theta (m/rad), one column per joint.
using ArmJacobian = Eigen::Matrix<double, 3, kArmJoints>;

/// The joints' names in JointVector order (for messages and channel names):
/// flexion, abduction, rotation, elbow.
const std::array<std::string_view, kArmJoints>& JointNames();

/// Degrees to radians, for limits written in degrees.
inline constexpr double Radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

/// The arm: link lengths and joint limits. Defaults: an adult arm (upper arm
/// 0.30 m shoulder to elbow, forearm 0.27 m elbow to the hand marker) and
/// active human ranges of motion: flexion -60 ... 180 deg, abduction
/// -30 ... 180 deg, humeral rotation -90 (external) ... 70 (internal) deg,
/// elbow 0 ... 150 deg.
struct ArmParameters {
  double upper_arm_m = 0.30;
  double forearm_m = 0.27;
  JointVector lower_rad{Radians(-60), Radians(-30), Radians(-90), Radians(0)};
  JointVector upper_rad{Radians(180), Radians(180), Radians(70), Radians(150)};

  /// @throws InvalidArgument naming the member: a length not finite or not in
  /// (0, 10] m, a limit not finite or outside [-2 pi, 2 pi], a lower limit
  /// above its upper limit.
  void Validate() const;
  /// theta clamped into the limits, joint by joint.
  JointVector Clamp(const JointVector& theta) const;
  /// True when every joint is within its limits (bounds included).
  bool Within(const JointVector& theta) const;
};

/// The elbow and the hand (metres, shoulder frame).
struct ArmPoint {
  Eigen::Vector3d elbow = Eigen::Vector3d::Zero();
  Eigen::Vector3d hand = Eigen::Vector3d::Zero();
};

/// Forward kinematics. Does not check limits (the pose may be outside them).
/// @pre arm.Validate() passes and theta is finite.
ArmPoint ForwardKinematics(const ArmParameters& arm, const JointVector& theta);
/// The hand of ForwardKinematics.
Eigen::Vector3d HandPosition(const ArmParameters& arm, const JointVector& theta);
/// The analytic Jacobian of HandPosition: column i = a_i x (hand - o_i), a_i
/// the world axis of joint i and o_i a point on it (the shoulder for the
/// first three, the elbow for the fourth).
ArmJacobian HandJacobian(const ArmParameters& arm, const JointVector& theta);
/// The joints' unit axes in the shoulder frame, one column per joint (the
/// a_i above). With them the second derivatives of the hand follow from the
/// Jacobian's columns J_j: d^2 hand / d theta_i d theta_j = a_i x J_j for
/// i <= j (a joint turns everything beyond it).
ArmJacobian JointAxes(const JointVector& theta);

}  // namespace apprentice::kinematics
