// SPDX-License-Identifier: Apache-2.0
// Tests of src/kinematics/arm.cc: forward kinematics of hand-computed poses,
// the analytic Jacobian against central differences (also at singular poses)
// and the validation of the arm's parameters.
#include "apprentice/kinematics/arm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/SVD>

#include "test_util.h"

namespace apprentice::kinematics {
namespace {

constexpr double kPi = std::numbers::pi;

ArmParameters Arm() { return {.upper_arm_m = 0.3, .forearm_m = 0.25}; }

void ExpectNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol) {
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol) << a.transpose() << " vs " << b.transpose();
}

TEST(ArmForward, ZeroPoseHangsDown) {
  const ArmPoint p = ForwardKinematics(Arm(), JointVector::Zero());
  ExpectNear(p.elbow, {0, 0, -0.3}, 1e-15);
  ExpectNear(p.hand, {0, 0, -0.55}, 1e-15);
}

TEST(ArmForward, HandComputedPoses) {
  const ArmParameters arm = Arm();
  // Flexion 90: the straight arm points forward.
  ExpectNear(HandPosition(arm, JointVector(kPi / 2, 0, 0, 0)), {0.55, 0, 0}, 1e-15);
  // Abduction 90: to the right side (-y).
  ExpectNear(HandPosition(arm, JointVector(0, kPi / 2, 0, 0)), {0, -0.55, 0}, 1e-15);
  // Elbow 90: the forearm forward from the hanging upper arm.
  const ArmPoint bent = ForwardKinematics(arm, JointVector(0, 0, 0, kPi / 2));
  ExpectNear(bent.elbow, {0, 0, -0.3}, 1e-15);
  ExpectNear(bent.hand, {0.25, 0, -0.3}, 1e-15);
  // ... then internal rotation 90 turns it across the body (+y).
  ExpectNear(HandPosition(arm, JointVector(0, 0, kPi / 2, kPi / 2)), {0, 0.25, -0.3}, 1e-15);
  // Humeral rotation alone does not move the hand of a straight arm.
  ExpectNear(HandPosition(arm, JointVector(0.3, 0.2, 1.0, 0)),
             HandPosition(arm, JointVector(0.3, 0.2, -0.5, 0)), 1e-15);
  // Flexion 90 and elbow 90: upper arm forward, forearm up.
  const ArmPoint up = ForwardKinematics(arm, JointVector(kPi / 2, 0, 0, kPi / 2));
  ExpectNear(up.elbow, {0.3, 0, 0}, 1e-15);
  ExpectNear(up.hand, {0.3, 0, 0.25}, 1e-15);
  // Flexion 30 (a generic angle): the straight arm in the x-z plane.
  ExpectNear(HandPosition(arm, JointVector(kPi / 6, 0, 0, 0)),
             {0.55 * std::sin(kPi / 6), 0, -0.55 * std::cos(kPi / 6)}, 1e-15);
  // The segment lengths hold in any pose.
  const ArmPoint any = ForwardKinematics(arm, JointVector(0.7, -0.2, 0.4, 1.1));
  EXPECT_NEAR(any.elbow.norm(), 0.3, 1e-15);
  EXPECT_NEAR((any.hand - any.elbow).norm(), 0.25, 1e-15);
}

// d f / d theta_i at q by central differences of step h.
template <typename F>
auto Partial(F&& f, const JointVector& q, int i, double h) {
  JointVector a = q, b = q;
  a(i) += h;
  b(i) -= h;
  return ((f(a) - f(b)) / (2 * h)).eval();
}

ArmJacobian CentralDifferences(const ArmParameters& arm, const JointVector& q, double h) {
  ArmJacobian j;
  for (int i = 0; i < kArmJoints; ++i) {
    j.col(i) = Partial([&](const JointVector& t) { return HandPosition(arm, t); }, q, i, h);
  }
  return j;
}

// n poses with every joint uniform in [-pi, pi), from `seed`.
std::vector<JointVector> RandomPoses(uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  std::vector<JointVector> out;
  for (int k = 0; k < n; ++k) {
    JointVector q;
    for (int i = 0; i < kArmJoints; ++i) q(i) = u(rng);
    out.push_back(q);
  }
  return out;
}

TEST(ArmJacobian, MatchesCentralDifferences) {
  const ArmParameters arm = Arm();
  for (const JointVector& q : RandomPoses(17, 200)) {
    const ArmJacobian diff = HandJacobian(arm, q) - CentralDifferences(arm, q, 1e-5);
    EXPECT_LE(diff.cwiseAbs().maxCoeff(), 1e-7) << q.transpose();
  }
}

TEST(ArmJacobian, SingularPoses) {
  const ArmParameters arm = Arm();
  // Straight elbow: humeral rotation's column is zero, and the hand cannot
  // move along the arm (no column has a radial component): rank 2.
  for (const JointVector& q : {JointVector(0.4, 0.3, 0.2, 0), JointVector(kPi / 2, 0, 0, 0)}) {
    const ArmJacobian j = HandJacobian(arm, q);
    EXPECT_LE((j - CentralDifferences(arm, q, 1e-5)).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LE(j.col(2).norm(), 1e-15);
    const Eigen::Vector3d radial = HandPosition(arm, q).normalized();
    EXPECT_LE((radial.transpose() * j).cwiseAbs().maxCoeff(), 1e-15);
    Eigen::JacobiSVD<ArmJacobian> svd(j);
    EXPECT_LE(svd.singularValues()(2), 1e-12);
  }
  // Gimbal lock at abduction 90: the flexion and rotation axes align, their
  // columns are parallel.
  const JointVector lock(0.5, kPi / 2, 0.3, 0.8);
  const ArmJacobian j = HandJacobian(arm, lock);
  EXPECT_LE((j - CentralDifferences(arm, lock, 1e-5)).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LE(j.col(0).cross(j.col(2)).norm(), 1e-15);
}

TEST(ArmJacobian, SecondDerivativesFromTheAxes) {
  // d^2 hand / d theta_i d theta_j = a_i x J_j (i <= j), against central
  // differences of the analytic Jacobian; the axes are unit vectors.
  const ArmParameters arm = Arm();
  for (const JointVector& q : RandomPoses(3, 50)) {
    const ArmJacobian a = JointAxes(q);
    const ArmJacobian j = HandJacobian(arm, q);
    for (int i = 0; i < kArmJoints; ++i) {
      EXPECT_NEAR(a.col(i).norm(), 1.0, 1e-15);
      const ArmJacobian d =
          Partial([&](const JointVector& t) { return HandJacobian(arm, t); }, q, i, 1e-5);
      for (int c = 0; c < kArmJoints; ++c) {
        const Eigen::Vector3d analytic =
            i <= c ? a.col(i).cross(j.col(c)) : Eigen::Vector3d(a.col(c).cross(j.col(i)));
        EXPECT_LE((d.col(c) - analytic).cwiseAbs().maxCoeff(), 1e-7) << i << " " << c;
      }
    }
  }
}

TEST(ArmParameters, ValidateRefusesBadValues) {
  EXPECT_NO_THROW(ArmParameters{}.Validate());
  using testing::InvalidArgumentMessage;
  EXPECT_THAT(InvalidArgumentMessage([] { ArmParameters{.upper_arm_m = 0}.Validate(); }),
              ::testing::HasSubstr("arm upper_arm_m: expected a finite length in (0, 10] m"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                ArmParameters{.forearm_m = std::numeric_limits<double>::quiet_NaN()}.Validate();
              }),
              ::testing::HasSubstr("arm forearm_m"));
  ArmParameters limits;
  limits.lower_rad(3) = 2.0;
  limits.upper_rad(3) = 1.0;
  EXPECT_THAT(InvalidArgumentMessage([&] { limits.Validate(); }),
              ::testing::HasSubstr("arm limits of elbow: expected lower <= upper"));
  ArmParameters inf;
  inf.upper_rad(0) = std::numeric_limits<double>::infinity();
  EXPECT_THAT(InvalidArgumentMessage([&] { inf.Validate(); }),
              ::testing::HasSubstr("arm upper limit of flexion"));
}

TEST(ArmParameters, ClampAndWithin) {
  const ArmParameters arm;
  const JointVector q(10, -10, 0, 1);
  const JointVector c = arm.Clamp(q);
  EXPECT_TRUE(arm.Within(c));
  EXPECT_FALSE(arm.Within(q));
  EXPECT_EQ(c(0), arm.upper_rad(0));
  EXPECT_EQ(c(1), arm.lower_rad(1));
  EXPECT_EQ(c(3), 1.0);
}

}  // namespace
}  // namespace apprentice::kinematics
