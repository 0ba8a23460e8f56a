// SPDX-License-Identifier: Apache-2.0
// The seed-002 arm (section 2): forward kinematics and the hand Jacobian.
// The conventions are in arm.h and docs/kinematics.md.
#include "apprentice/kinematics/arm.h"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "apprentice/core/error.h"

namespace apprentice::kinematics {

namespace {

constexpr double kMaxLengthM = 10.0;
constexpr double kMaxAngleRad = 2.0 * std::numbers::pi;

Eigen::Matrix3d Rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// The shoulder's rotation and the frames the joint axes live in.
struct Frames {
  Eigen::Matrix3d flexed;    // Ry(-theta_1)
  Eigen::Matrix3d abducted;  // Ry(-theta_1) Rx(-theta_2)
  Eigen::Matrix3d shoulder;  // ... Rz(theta_3)
};

Frames ShoulderFrames(const JointVector& theta) {
  Frames f;
  f.flexed = Rotation(Eigen::Vector3d::UnitY(), -theta(0));
  f.abducted = f.flexed * Rotation(Eigen::Vector3d::UnitX(), -theta(1));
  f.shoulder = f.abducted * Rotation(Eigen::Vector3d::UnitZ(), theta(2));
  return f;
}

ArmPoint Points(const ArmParameters& arm, const JointVector& theta, const Frames& f) {
  ArmPoint p;
  p.elbow = f.shoulder * Eigen::Vector3d(0, 0, -arm.upper_arm_m);
  const Eigen::Vector3d forearm(std::sin(theta(3)) * arm.forearm_m, 0,
                                -std::cos(theta(3)) * arm.forearm_m);  // Ry(-theta_4) (0, 0, -l)
  p.hand = p.elbow + f.shoulder * forearm;
  return p;
}

}  // namespace

const std::array<std::string_view, kArmJoints>& JointNames() {
  static const std::array<std::string_view, kArmJoints> names{"flexion", "abduction", "rotation",
                                                              "elbow"};
  return names;
}

void ArmParameters::Validate() const {
  auto length = [](std::string_view name, double v) {
    if (!std::isfinite(v) || v <= 0 || v > kMaxLengthM) {
      throw InvalidArgument(fmt::format("arm {}: expected a finite length in (0, {}] m, found {}",
                                        name, kMaxLengthM, v));
    }
  };
  length("upper_arm_m", upper_arm_m);
  length("forearm_m", forearm_m);
  for (int i = 0; i < kArmJoints; ++i) {
    const auto name = JointNames()[static_cast<size_t>(i)];
    for (const auto& [which, v] : {std::pair{"lower", lower_rad(i)}, {"upper", upper_rad(i)}}) {
      if (!std::isfinite(v) || std::abs(v) > kMaxAngleRad) {
        throw InvalidArgument(fmt::format(
            "arm {} limit of {}: expected a finite angle in [-2 pi, 2 pi] rad, found {}", which,
            name, v));
      }
    }
    if (lower_rad(i) > upper_rad(i)) {
      throw InvalidArgument(fmt::format(
          "arm limits of {}: expected lower <= upper, found lower {} rad above upper {} rad", name,
          lower_rad(i), upper_rad(i)));
    }
  }
}

JointVector ArmParameters::Clamp(const JointVector& theta) const {
  return theta.cwiseMax(lower_rad).cwiseMin(upper_rad);
}

bool ArmParameters::Within(const JointVector& theta) const {
  return (theta.array() >= lower_rad.array()).all() && (theta.array() <= upper_rad.array()).all();
}

ArmPoint ForwardKinematics(const ArmParameters& arm, const JointVector& theta) {
  return Points(arm, theta, ShoulderFrames(theta));
}

Eigen::Vector3d HandPosition(const ArmParameters& arm, const JointVector& theta) {
  return ForwardKinematics(arm, theta).hand;
}

namespace {

// World axes of the joints (arm.h): -y; the flexed -x; the upper arm's z
// (its long axis); the rotated -y at the elbow.
ArmJacobian Axes(const Frames& f) {
  ArmJacobian a;
  a.col(0) = -Eigen::Vector3d::UnitY();
  a.col(1) = f.flexed * -Eigen::Vector3d::UnitX();
  a.col(2) = f.abducted * Eigen::Vector3d::UnitZ();
  a.col(3) = f.shoulder * -Eigen::Vector3d::UnitY();
  return a;
}

}  // namespace

ArmJacobian HandJacobian(const ArmParameters& arm, const JointVector& theta) {
  const Frames f = ShoulderFrames(theta);
  const ArmPoint p = Points(arm, theta, f);
  const ArmJacobian a = Axes(f);
  ArmJacobian j;
  for (int i = 0; i < 3; ++i) j.col(i) = a.col(i).cross(p.hand);  // axes through the shoulder
  j.col(3) = a.col(3).cross(p.hand - p.elbow);
  return j;
}

ArmJacobian JointAxes(const JointVector& theta) { return Axes(ShoulderFrames(theta)); }

}  // namespace apprentice::kinematics
