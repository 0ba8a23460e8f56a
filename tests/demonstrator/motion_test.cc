// SPDX-License-Identifier: Apache-2.0
// Tests of src/demonstrator/motion.cc and src/demonstrator/subject.cc.
#include "apprentice/demonstrator/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "apprentice/demonstrator/subject.h"
#include "test_util.h"

namespace apprentice::demonstrator {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(MinimumJerkTest, MatchesTheClosedForm) {
  // Hand-computed from s(tau) = 10tau^3 - 15tau^4 + 6tau^5:
  // s(1/4) = 10/64 - 15/256 + 6/1024 = 0.103515625, s(1/2) = 1/2, s(3/4) = 1 - s(1/4).
  EXPECT_DOUBLE_EQ(MinimumJerk(0.0), 0.0);
  EXPECT_DOUBLE_EQ(MinimumJerk(0.25), 0.103515625);
  EXPECT_DOUBLE_EQ(MinimumJerk(0.5), 0.5);
  EXPECT_DOUBLE_EQ(MinimumJerk(0.75), 0.896484375);
  EXPECT_DOUBLE_EQ(MinimumJerk(1.0), 1.0);
  // Clamped outside [0, 1].
  EXPECT_EQ(MinimumJerk(-0.3), 0.0);
  EXPECT_EQ(MinimumJerk(1.7), 1.0);
  // ds/dtau(1/2) = 30/4 - 60/8 + 30/16 = 1.875, the peak; d^2s/dtau^2(1/2) = 30 - 45 + 15 = 0.
  EXPECT_DOUBLE_EQ(MinimumJerkVelocity(0.5), 1.875);
  EXPECT_NEAR(MinimumJerkAcceleration(0.5), 0.0, 1e-12);
  // Rest at both ends: velocity and acceleration are zero.
  for (double tau : {0.0, 1.0}) {
    EXPECT_EQ(MinimumJerkVelocity(tau), 0.0);
    EXPECT_EQ(MinimumJerkAcceleration(tau), 0.0);
  }
}

TEST(MinimumJerkTest, DerivativesMatchFiniteDifferences) {
  const double h = 1e-5;
  for (double tau = 0.01; tau < 1.0; tau += 0.0137) {
    const double v = (MinimumJerk(tau + h) - MinimumJerk(tau - h)) / (2 * h);
    const double a = (MinimumJerkVelocity(tau + h) - MinimumJerkVelocity(tau - h)) / (2 * h);
    EXPECT_NEAR(MinimumJerkVelocity(tau), v, 1e-7) << tau;
    EXPECT_NEAR(MinimumJerkAcceleration(tau), a, 1e-6) << tau;
    EXPECT_LE(MinimumJerkVelocity(tau), 1.875 + 1e-12);
  }
}

TEST(ScalarTrackTest, MovesHoldsAndTerms) {
  ScalarTrack track(2.0, 0.5);
  track.MoveTo(5.0, 1.0);   // [0.5, 1.5]
  track.Hold(0.5);          // [1.5, 2.0]
  track.MoveTo(-1.0, 0.0);  // a step at 2.0
  EXPECT_DOUBLE_EQ(track.end_time(), 2.0);
  EXPECT_EQ(track(0.0), 2.0);  // before the first key
  for (double tau : {0.0, 0.25, 0.5, 0.9, 1.0}) {
    EXPECT_NEAR(track(0.5 + tau), 2.0 + 3.0 * MinimumJerk(tau), 1e-12) << tau;
  }
  EXPECT_EQ(track(1.8), 5.0);
  EXPECT_EQ(track(2.0), -1.0);
  EXPECT_EQ(track(9.0), -1.0);
  track.AddTerm(1.5, 2.0, [](double t) { return 10.0 * t; });
  EXPECT_DOUBLE_EQ(track(1.75), 5.0 + 2.5);
  EXPECT_DOUBLE_EQ(track.Base(1.75), 5.0);
  EXPECT_DOUBLE_EQ(track.Offset(1.4), 0.0);
  track.HoldUntil(1.0);  // earlier than the end: nothing
  EXPECT_DOUBLE_EQ(track.end_time(), 2.0);
  track.HoldUntil(3.0);
  EXPECT_DOUBLE_EQ(track.end_time(), 3.0);
}

TEST(PoseTrackTest, StraightMoveRestsAtBothEnds) {
  const Eigen::Vector3d a(0.1, 0.0, 0.1), b(0.5, 0.3, 0.2);
  PoseTrack track(Pose{a, Eigen::Quaterniond::Identity()});
  const double duration = 0.8;
  track.MoveTo(Pose{b, Eigen::Quaterniond::Identity()}, duration);
  EXPECT_TRUE(track.At(duration / 2).position.isApprox(0.5 * (a + b), 1e-12));
  // Velocity by central differences: zero at the ends, the closed-form peak
  // 1.875*D/T in the middle.
  const double h = 1e-6;
  auto speed = [&](double t) {
    return (track.At(t + h).position - track.At(t - h).position).norm() / (2 * h);
  };
  EXPECT_NEAR(speed(0.0 + h), 0.0, 1e-4);
  EXPECT_NEAR(speed(duration - h), 0.0, 1e-4);
  EXPECT_NEAR(speed(duration / 2), 1.875 * (b - a).norm() / duration, 1e-6);
  // Acceleration at the ends is zero too (second difference).
  const double hh = 1e-4;
  auto accel = [&](double t) {
    return (track.At(t + hh).position - 2 * track.At(t).position + track.At(t - hh).position)
               .norm() /
           (hh * hh);
  };
  EXPECT_NEAR(accel(hh), 0.0, 0.05);
  EXPECT_NEAR(accel(duration - hh), 0.0, 0.05);
}

TEST(PoseTrackTest, ViaPointIsReachedAtTheMidpoint) {
  const Eigen::Vector3d a(0, 0, 0.1), b(0.4, 0, 0.1), via(0.2, 0.05, 0.2);
  PoseTrack track(Pose{a, Eigen::Quaterniond::Identity()}, 1.0);
  track.MoveTo(Pose{b, Eigen::Quaterniond::Identity()}, 1.0, via);
  EXPECT_TRUE(track.At(1.5).position.isApprox(via, 1e-12));
  EXPECT_TRUE(track.At(1.0).position.isApprox(a, 1e-12));
  EXPECT_TRUE(track.At(2.0).position.isApprox(b, 1e-12));
  // The path bulges: every intermediate point is above the straight line.
  for (double t = 1.05; t < 2.0; t += 0.1) EXPECT_GT(track.At(t).position.z(), 0.1) << t;
}

TEST(PoseTrackTest, OrientationSlerpsOnTheMinimumJerkPhase) {
  const Eigen::Quaterniond q0 = FromRpyDeg({90, 0, 90});
  const Eigen::Quaterniond q1 = q0 * AxisAngle(Eigen::Vector3d::UnitX(), -110 * kDeg);
  PoseTrack track(Pose{Eigen::Vector3d::Zero(), q0});
  track.MoveTo(Pose{Eigen::Vector3d::Zero(), q1}, 1.0);
  for (double tau : {0.1, 0.3, 0.5, 0.8}) {
    const Eigen::Quaterniond expected = q0.slerp(MinimumJerk(tau), q1);
    EXPECT_NEAR(track.At(tau).orientation.angularDistance(expected), 0.0, 1e-9) << tau;
    // The rotation so far is the phase times the whole angle (110 deg).
    EXPECT_NEAR(track.At(tau).orientation.angularDistance(q0), MinimumJerk(tau) * 110 * kDeg, 1e-9);
  }
}

TEST(PoseTrackTest, QuaternionsAreUnitAndContinuous) {
  PoseTrack track(Pose{Eigen::Vector3d::Zero(), FromRpyDeg({45, 0, 90})});
  // Moves whose targets lie in opposite hemispheres of the quaternion sphere.
  track.MoveTo(Pose{Eigen::Vector3d::Zero(), FromRpyDeg({90, 0, 90})}, 0.5);
  Eigen::Quaterniond flipped = FromRpyDeg({0, 0, -170});
  flipped.coeffs() *= -1.0;
  track.MoveTo(Pose{Eigen::Vector3d::Zero(), flipped}, 0.7);
  track.AddRotationTerm(0.2, 1.0, Eigen::Vector3d::UnitX(),
                        [](double t) { return 0.8 * RampedSine(t, 0.8, 0.4, 0.1); });
  Eigen::Quaterniond previous = track.At(0.0).orientation;
  for (double t = 0.0; t <= 1.2; t += 1.0 / 240) {
    const Eigen::Quaterniond q = track.At(t).orientation;
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    // Continuous in sign and value: consecutive samples 1/240 s apart are
    // close as 4-vectors (not merely as rotations).
    EXPECT_LT((q.coeffs() - previous.coeffs()).norm(), 0.08) << t;
    previous = q;
  }
}

TEST(ReachTest, PeakSpeedsAreThoseOfHumanReaches) {
  // Reaches of 10-80 cm peak between 0.3 and 1 m/s (the brief's range; the
  // closed-form peak 1.875*D/T, measured here on a track).
  const ReachConfig reach;
  for (double d = 0.1; d <= 0.8 + 1e-9; d += 0.05) {
    const double duration = ReachDuration(d, reach);
    PoseTrack track(Pose{});
    track.MoveTo(Pose{Eigen::Vector3d(d, 0, 0), Eigen::Quaterniond::Identity()}, duration);
    double peak = 0;
    const double dt = 1e-3;
    for (double t = 0; t < duration; t += dt) {
      peak = std::max(peak, (track.At(t + dt).position - track.At(t).position).norm() / dt);
    }
    EXPECT_GE(peak, 0.3) << d;
    EXPECT_LE(peak, 1.0) << d;
  }
  // Long reaches are slowed to the configured maximum speed.
  EXPECT_DOUBLE_EQ(ReachDuration(2.0, reach), 1.875 * 2.0 / reach.max_speed_m_s);
  EXPECT_DOUBLE_EQ(ReachDuration(0.0, reach), reach.base_s);
}

TEST(OrientationTest, CanonicalPosesPointTheHandAxesAsDocumented) {
  // Side grasp (90, 0, 90): roll axis +y (forward), pitch axis +z (thumb
  // up), yaw axis +x. Top grasp (0, 0, 90): roll +y, pitch -x, yaw +z (palm
  // down, the back of the hand up).
  const Eigen::Matrix3d side = FromRpyDeg({90, 0, 90}).toRotationMatrix();
  EXPECT_TRUE(side.col(0).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(side.col(1).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(side.col(2).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  const Eigen::Matrix3d top = FromRpyDeg({0, 0, 90}).toRotationMatrix();
  EXPECT_TRUE(top.col(0).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(top.col(1).isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE(top.col(2).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(OscillationTest, RampedSineVanishesAtBothEnds) {
  const double duration = 2.7, period = 0.9, ramp = 0.225;
  EXPECT_EQ(RampedSine(0.0, duration, period, ramp), 0.0);
  EXPECT_EQ(RampedSine(duration, duration, period, ramp), 0.0);
  EXPECT_EQ(RampedSine(-1.0, duration, period, ramp), 0.0);
  EXPECT_NEAR(RampedSine(1e-4, duration, period, ramp), 0.0, 1e-6);
  // Past the ramp it is the plain sine: sin(2pi*1.125/0.9) = sin(2.5pi) = 1.
  EXPECT_NEAR(RampedSine(1.125, duration, period, ramp), 1.0, 1e-12);
  EXPECT_NEAR(RampedSine(1.35, duration, period, ramp, std::numbers::pi), 0.0, 1e-12);
}

TEST(OscillationTest, StrikeRisesFallsFastAndRebounds) {
  const StrikeTiming timing{
      .backswing_s = 0.4, .downswing_s = 0.1, .rebound_s = 0.1, .pause_s = 0.1};
  EXPECT_EQ(StrikeAt(0.0, timing, 0.1).height, 0.0);
  EXPECT_NEAR(StrikeAt(0.4 - 1e-9, timing, 0.1).height, 1.0, 1e-6);
  EXPECT_NEAR(StrikeAt(0.45, timing, 0.1).height, 0.75, 1e-12);  // 1 - 1/2^2
  EXPECT_NEAR(StrikeAt(0.5 - 1e-12, timing, 0.1).height, 0.0, 1e-9);
  EXPECT_NEAR(StrikeAt(0.55, timing, 0.1).height, 0.1, 1e-12);  // rebound peak
  EXPECT_EQ(StrikeAt(0.65, timing, 0.1).height, 0.0);
  // The downswing is the fastest part: 2/downswing_s of the raise per second
  // just before impact, versus 1.875/backswing_s at the backswing's peak.
  const double h = 1e-7;
  const double impact_speed =
      (StrikeAt(0.5 - 2 * h, timing, 0.1).height - StrikeAt(0.5 - h, timing, 0.1).height) / h;
  EXPECT_NEAR(impact_speed, 2.0 / 0.1, 1e-3);
  EXPECT_GT(impact_speed, 1.875 / 0.4);
  // The cock angle follows the height until impact, then is 0.
  EXPECT_DOUBLE_EQ(StrikeAt(0.3, timing, 0.1).angle, StrikeAt(0.3, timing, 0.1).height);
  EXPECT_EQ(StrikeAt(0.55, timing, 0.1).angle, 0.0);
}

// ---------------------------------------------------------------------------
// Subjects

TEST(SubjectTest, ContactFlexionFollowsTheWrapGeometry) {
  const HandConfig hand;
  // Middle finger of a 19.4 cm hand on a 9 cm bottle, by hand: l = 0.43 x
  // 0.194 = 0.08342 m; wrap = l / (0.045 + 0.009) = 1.54481 rad = 88.511 deg;
  // raw = 0.5 x 88.511 = 44.256 deg; 105*tanh(44.256/105) = 105 x 0.39818 =
  // 41.809 deg.
  const Fingers big = ContactFlexion(hand, 0.194, 0.090);
  EXPECT_NEAR(big[2], 41.809, 0.001);
  // Thinner handles need more flexion; smaller hands touch earlier.
  const Fingers small = ContactFlexion(hand, 0.194, 0.032);
  const Fingers little_hand = ContactFlexion(hand, 0.172, 0.090);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_GT(small[i], big[i]);
    EXPECT_LT(little_hand[i], big[i]);
    EXPECT_LT(small[i], hand.max_flexion_deg[i]);
  }
  APPRENTICE_EXPECT_THROW_WITH(ContactFlexion(hand, 0.19, 0.0), InvalidArgument, "diameter");
}

TEST(SubjectTest, GripForcesHoldTheWeightWithAMargin) {
  const HandConfig hand;
  const SubjectProfile subject{.name = "x", .sex = "male", .strength = 1.0};
  // 1.6 kg at mu = 0.45: slip force 1.6*9.81/(2*0.45) = 17.44 N, times the
  // safety 1.8 = 31.392 N; the thumb carries 32 % = 10.045 N.
  const ObjectProfile bottle{
      .name = "b", .grip_diameter_m = 0.09, .mass_kg = 1.6, .friction = 0.45};
  const Fingers f = GripForces(hand, subject, bottle);
  EXPECT_NEAR(f[0], 0.32 * 31.392, 1e-9);
  double total = 0;
  for (double v : f) total += v;
  EXPECT_NEAR(total, 31.392, 1e-9);
  // A light tool gets the minimum grip; a weaker subject grips less.
  const ObjectProfile tool{.name = "t", .grip_diameter_m = 0.03, .mass_kg = 0.1, .friction = 0.6};
  const SubjectProfile weak{.name = "y", .sex = "female", .strength = 0.75};
  EXPECT_NEAR(GripForces(hand, subject, tool)[1], 0.22 * hand.min_grip_force_n, 1e-12);
  EXPECT_NEAR(GripForces(hand, weak, tool)[1], 0.75 * 0.22 * hand.min_grip_force_n, 1e-12);
}

TEST(SubjectTest, TrialVariationStaysInItsBounds) {
  Rng rng(7);
  const VariationConfig v;
  const SubjectProfile fast{.name = "f", .sex = "male", .speed = 1.25};
  for (int i = 0; i < 1000; ++i) {
    const double d = TrialDuration(1.0, fast, v, rng);
    EXPECT_GE(d, (1 - v.duration) / 1.25);
    EXPECT_LE(d, (1 + v.duration) / 1.25);
    const double a = TrialAmplitude(-2.0, v, rng);
    EXPECT_LE(a, -2.0 * (1 - v.amplitude));
    EXPECT_GE(a, -2.0 * (1 + v.amplitude));
  }
}

TEST(SubjectTest, PointsInDiscAreUniform) {
  // Uniform in a disc of radius R: every point inside, E[r^2] = R^2/2 (the
  // sample mean of n = 20000 draws has sd R^2/sqrt12/sqrtn ~ 0.002 R^2).
  Rng rng(11);
  const double radius = 0.05;
  double sum_r2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = PointInDisc(radius, rng);
    EXPECT_LE(p.norm(), radius);
    sum_r2 += p.squaredNorm();
  }
  EXPECT_NEAR(sum_r2 / n / (radius * radius), 0.5, 5 * 0.0021);
}

TEST(SubjectTest, InvoluntaryMotionHasTheProfilesAmplitude) {
  // Two sinusoids of amplitude a per component kind have RMS a each; tremor
  // and sway together sqrt(tremor^2 + sway^2) per axis. Over 200 s the RMS of
  // incommensurate sinusoids is within a few per cent of that.
  const SubjectProfile s{
      .name = "s", .sex = "male", .tremor_mm = 0.5, .tremor_hz = 9.5, .sway_mm = 1.0};
  Rng rng(3);
  const double rate = 30.0;
  const auto motion = InvoluntaryMotion(6000, rate, s, rng);
  ASSERT_EQ(motion.size(), 6000u);
  for (int axis = 0; axis < 3; ++axis) {
    double sum2 = 0;
    for (const auto& m : motion) sum2 += m(axis) * m(axis);
    const double rms_mm = std::sqrt(sum2 / static_cast<double>(motion.size())) * 1e3;
    EXPECT_NEAR(rms_mm, std::sqrt(0.25 + 1.0), 0.1 * std::sqrt(1.25)) << axis;
  }
  // Without tremor or sway the hand is still.
  const SubjectProfile still{.name = "z", .sex = "male", .tremor_mm = 0, .sway_mm = 0};
  for (const auto& m : InvoluntaryMotion(100, rate, still, rng)) EXPECT_EQ(m.norm(), 0.0);
}

}  // namespace
}  // namespace apprentice::demonstrator
