// SPDX-License-Identifier: Apache-2.0
// Tests of src/kinematics/ik.cc: reachable targets to 1e-9 from several
// starts, unreachable ones at the closest reachable point, joint limits never
// violated (a seeded property test), the weighted hand + joint target at its
// two extremes, paths, and refused inputs.
#include "apprentice/kinematics/ik.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "test_util.h"

namespace apprentice::kinematics {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const ArmParameters& Arm() {
  static const ArmParameters arm{.upper_arm_m = 0.3, .forearm_m = 0.27};
  return arm;
}

JointVector RandomWithin(const ArmParameters& arm, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  JointVector q;
  for (int i = 0; i < kArmJoints; ++i) {
    q(i) = arm.lower_rad(i) + u(rng) * (arm.upper_rad(i) - arm.lower_rad(i));
  }
  return q;
}

std::vector<JointVector> Starts() {
  return {JointVector::Zero(), JointVector(Radians(60), Radians(20), 0, Radians(80)),
          JointVector(Radians(150), Radians(100), Radians(-60), Radians(140)),
          JointVector(Radians(-40), Radians(-20), Radians(50), Radians(5))};
}

TEST(SolvePosition, ReachesReachableTargetsFromSeveralStarts) {
  std::mt19937_64 rng(2);
  for (int k = 0; k < 60; ++k) {
    // A target made by FK of a pose within the limits is reachable.
    const JointVector truth = RandomWithin(Arm(), rng);
    const Eigen::Vector3d x = HandPosition(Arm(), truth);
    for (const JointVector& start : Starts()) {
      const IkResult r = SolvePosition(Arm(), x, start);
      EXPECT_TRUE(r.converged) << "target " << x.transpose() << " start " << start.transpose()
                               << " residual " << r.residual;
      EXPECT_LE((HandPosition(Arm(), r.joints) - x).norm(), 1e-9);
      EXPECT_NEAR(r.residual, (HandPosition(Arm(), r.joints) - x).norm(), 1e-15);
      EXPECT_TRUE(Arm().Within(r.joints));
      EXPECT_GT(r.iterations, 0);
    }
  }
}

TEST(SolvePosition, PostureTaskPicksTheSwivelNearestThePreferredPosture) {
  // Two preferred postures give two elbows for the same hand.
  const Eigen::Vector3d x(0.35, -0.1, 0.0);
  IkOptions low{.preferred = JointVector(Radians(40), Radians(10), Radians(0), Radians(60))};
  IkOptions high{.preferred = JointVector(Radians(40), Radians(80), Radians(0), Radians(60))};
  const IkResult a = SolvePosition(Arm(), x, *low.preferred, low);
  const IkResult b = SolvePosition(Arm(), x, *low.preferred, high);
  ASSERT_TRUE(a.converged);
  ASSERT_TRUE(b.converged);
  const double za = ForwardKinematics(Arm(), a.joints).elbow.z();
  const double zb = ForwardKinematics(Arm(), b.joints).elbow.z();
  EXPECT_GT(zb, za + 0.02) << "abducted preference raises the elbow";
  // Without the posture task the start's swivel is kept (minimum-norm steps).
  const IkResult none = SolvePosition(Arm(), x, *low.preferred, {.posture_gain = 0});
  EXPECT_TRUE(none.converged);
  EXPECT_LE(none.residual, 1e-9);
}

TEST(SolvePosition, TooFarEndsAtTheClosestReachablePoint) {
  const double reach = Arm().upper_arm_m + Arm().forearm_m;
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(1.0, 0, 0), Eigen::Vector3d(0.5, -0.5, 0.3),
                                   Eigen::Vector3d(0.3, 0.0, -2.0)}) {
    const IkResult r = SolvePosition(Arm(), x, JointVector(0.5, 0.3, 0.1, 0.7));
    EXPECT_FALSE(r.converged);
    EXPECT_TRUE(Arm().Within(r.joints));
    const Eigen::Vector3d closest = reach * x.normalized();
    EXPECT_LE((HandPosition(Arm(), r.joints) - closest).norm(), 1e-6) << x.transpose();
    EXPECT_NEAR(r.residual, x.norm() - reach, 1e-6);
  }
}

TEST(SolvePosition, TooCloseBehindTheElbowLimitEndsAtTheLimit) {
  // Elbow at most 90 deg: nothing nearer the shoulder than sqrt(l1^2 + l2^2).
  ArmParameters arm = Arm();
  arm.upper_rad(3) = Radians(90);
  const double inner = std::hypot(arm.upper_arm_m, arm.forearm_m);
  const Eigen::Vector3d x(0.1, -0.05, -0.05);
  const IkResult r = SolvePosition(arm, x, JointVector(0.5, 0.3, 0.1, 0.7));
  EXPECT_FALSE(r.converged);
  EXPECT_TRUE(arm.Within(r.joints));
  EXPECT_NEAR(r.joints(3), arm.upper_rad(3), 1e-9) << "the elbow ends on its limit";
  EXPECT_LE((HandPosition(arm, r.joints) - inner * x.normalized()).norm(), 1e-6);
}

TEST(SolvePosition, NeverViolatesLimitsOnRandomTargets) {
  // Tight limits and targets anywhere (many out of reach): every result is
  // within the limits and finite, and never farther than the start.
  ArmParameters arm = Arm();
  arm.lower_rad = JointVector(Radians(0), Radians(-10), Radians(-30), Radians(10));
  arm.upper_rad = JointVector(Radians(90), Radians(60), Radians(40), Radians(120));
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d x(u(rng), u(rng), u(rng));
    const JointVector start = RandomWithin(arm, rng);
    const IkResult r = SolvePosition(arm, x, start);
    EXPECT_TRUE(arm.Within(r.joints)) << r.joints.transpose();
    EXPECT_TRUE(r.joints.allFinite());
    EXPECT_TRUE(std::isfinite(r.residual));
    EXPECT_LE(r.residual, (HandPosition(arm, start) - x).norm() + 1e-12);
    const IkResult w = SolveWeighted(arm, x, start, {.hand = 1, .joints = 0.01}, start);
    EXPECT_TRUE(arm.Within(w.joints)) << w.joints.transpose();
    EXPECT_TRUE(w.converged) << "a stationary point within the limits";
    EXPECT_LE(w.cost, (HandPosition(arm, start) - x).squaredNorm() + 1e-15);
  }
}

TEST(SolveWeighted, NoHandWeightGivesTheClampedJointTarget) {
  const JointVector q(Radians(70), Radians(200), Radians(-20), Radians(-10));  // two beyond
  const IkResult r = SolveWeighted(Arm(), Eigen::Vector3d(0.4, 0, 0), q, {.hand = 0, .joints = 1},
                                   JointVector::Zero());
  EXPECT_TRUE(r.converged);
  EXPECT_LE((r.joints - Arm().Clamp(q)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(Arm().Within(r.joints));
}

TEST(SolveWeighted, NoJointWeightReachesTheHandTarget) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d x = HandPosition(Arm(), RandomWithin(Arm(), rng));
    for (const JointVector& start : Starts()) {
      const IkResult r =
          SolveWeighted(Arm(), x, JointVector::Zero(), {.hand = 1, .joints = 0}, start);
      EXPECT_LE(r.residual, 1e-9) << x.transpose() << " from " << start.transpose();
      EXPECT_TRUE(Arm().Within(r.joints));
    }
  }
}

TEST(SolveWeighted, BalancesTheTwoTargets) {
  // A joint target whose FK is off the hand target: the solution lies between,
  // nearer the heavier target, and is a stationary point of the cost.
  const JointVector q(Radians(50), Radians(20), Radians(10), Radians(70));
  const Eigen::Vector3d x = HandPosition(Arm(), q) + Eigen::Vector3d(0.05, 0.02, -0.03);
  const IkResult hand_heavy = SolveWeighted(Arm(), x, q, {.hand = 100, .joints = 1}, q);
  const IkResult joint_heavy = SolveWeighted(Arm(), x, q, {.hand = 1, .joints = 100}, q);
  EXPECT_TRUE(hand_heavy.converged);
  EXPECT_TRUE(joint_heavy.converged);
  EXPECT_LT(hand_heavy.residual, joint_heavy.residual);
  EXPECT_LT((joint_heavy.joints - q).norm(), (hand_heavy.joints - q).norm());
  // Stationary: no central-difference direction lowers the cost.
  auto cost = [&](const JointVector& t) {
    return 100 * (HandPosition(Arm(), t) - x).squaredNorm() + (t - q).squaredNorm();
  };
  EXPECT_NEAR(hand_heavy.cost, cost(hand_heavy.joints), 1e-12);
  for (int i = 0; i < kArmJoints; ++i) {
    JointVector a = hand_heavy.joints, b = hand_heavy.joints;
    a(i) += 1e-6;
    b(i) -= 1e-6;
    EXPECT_NEAR((cost(a) - cost(b)) / 2e-6, 0.0, 1e-6);
  }
}

TEST(SolvePath, WarmStartsEachFrame) {
  // A circle in front of the body, 100 frames.
  Eigen::MatrixXd path(100, 3);
  for (int t = 0; t < 100; ++t) {
    const double a = 2 * kPi * t / 100.0;
    path.row(t) << 0.4, -0.1 + 0.08 * std::cos(a), 0.08 * std::sin(a);
  }
  const JointVector start(Radians(60), Radians(20), 0, Radians(60));
  const std::vector<IkResult> r = SolvePositionPath(Arm(), path, start);
  ASSERT_EQ(r.size(), 100u);
  double largest_jump = 0;
  for (int t = 0; t < 100; ++t) {
    EXPECT_TRUE(r[static_cast<size_t>(t)].converged) << t;
    EXPECT_LE(r[static_cast<size_t>(t)].residual, 1e-9);
    if (t > 0) {
      largest_jump = std::max(
          largest_jump,
          (r[static_cast<size_t>(t)].joints - r[static_cast<size_t>(t - 1)].joints).norm());
    }
  }
  EXPECT_LT(largest_jump, Radians(10)) << "warm starts keep the solution branch";
  // Frame t alone from frame t-1's joints gives the same joints.
  const IkResult alone = SolvePosition(Arm(), path.row(50).transpose(), r[49].joints);
  EXPECT_EQ(alone.joints, r[50].joints);

  Eigen::MatrixXd joints(100, 4);
  for (int t = 0; t < 100; ++t) joints.row(t) = start.transpose();
  const std::vector<IkResult> w =
      SolveWeightedPath(Arm(), path, joints, {.hand = 1, .joints = 0}, start);
  ASSERT_EQ(w.size(), 100u);
  for (const IkResult& f : w) EXPECT_LE(f.residual, 1e-9);
}

TEST(SolvePosition, RefusesBadInput) {
  using testing::InvalidArgumentMessage;
  EXPECT_THAT(InvalidArgumentMessage(
                  [] { SolvePosition(Arm(), Eigen::Vector3d(kNaN, 0, 0), JointVector::Zero()); }),
              ::testing::HasSubstr("hand target: expected finite values, found nan"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolvePosition(Arm(), Eigen::Vector3d(0.3, 0, 0), JointVector(0, kNaN, 0, 0));
              }),
              ::testing::HasSubstr("start joints"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolvePosition(Arm(), Eigen::Vector3d(0.3, 0, 0), JointVector::Zero(),
                              {.max_iterations = 0});
              }),
              ::testing::HasSubstr("max_iterations: expected 1 to 100000, found 0"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolvePosition(Arm(), Eigen::Vector3d(0.3, 0, 0), JointVector::Zero(),
                              {.posture_gain = 2});
              }),
              ::testing::HasSubstr("posture_gain: expected a number in [0, 1], found 2"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolvePosition(Arm(), Eigen::Vector3d(0.3, 0, 0), JointVector::Zero(),
                              {.position_tolerance_m = -1});
              }),
              ::testing::HasSubstr("position_tolerance_m"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolvePosition(ArmParameters{.forearm_m = -1}, Eigen::Vector3d(0.3, 0, 0),
                              JointVector::Zero());
              }),
              ::testing::HasSubstr("arm forearm_m"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolveWeighted(Arm(), Eigen::Vector3d(0.3, 0, 0), JointVector::Zero(),
                              {.hand = 0, .joints = 0}, JointVector::Zero());
              }),
              ::testing::HasSubstr("found both 0"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolveWeighted(Arm(), Eigen::Vector3d(0.3, 0, 0), JointVector::Zero(),
                              {.hand = -1, .joints = 1}, JointVector::Zero());
              }),
              ::testing::HasSubstr("weight hand: expected a finite number >= 0, found -1"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolveWeighted(Arm(), Eigen::Vector3d(0.3, 0, 0), JointVector(0, 0, kNaN, 0), {},
                              JointVector::Zero());
              }),
              ::testing::HasSubstr("joint target"));
  Eigen::MatrixXd path = Eigen::MatrixXd::Constant(5, 3, 0.2);
  path(3, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THAT(InvalidArgumentMessage([&] { SolvePositionPath(Arm(), path, JointVector::Zero()); }),
              ::testing::HasSubstr("hand target (frame 3): expected finite values, found inf"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolvePositionPath(Arm(), Eigen::MatrixXd::Zero(4, 2), JointVector::Zero());
              }),
              ::testing::HasSubstr("hand targets: expected 3 columns, found 2"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                SolveWeightedPath(Arm(), Eigen::MatrixXd::Zero(4, 3), Eigen::MatrixXd::Zero(3, 4),
                                  {}, JointVector::Zero());
              }),
              ::testing::HasSubstr("expected as many joint targets as hand targets (4), found 3"));
}

}  // namespace
}  // namespace apprentice::kinematics
