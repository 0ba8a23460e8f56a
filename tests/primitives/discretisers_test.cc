// SPDX-License-Identifier: Apache-2.0
// Tests of the Table 1 discretisers (seed 003 section 3.3) on hand-made traces: one
// trace per branch, expected symbols worked out by hand from the rule in
// the header, and streaming = batch on seeded random data.

#include "apprentice/primitives/discretisers.h"

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::primitives {
namespace {

using Q = Eigen::Quaterniond;
constexpr double kDeg = std::numbers::pi / 180.0;

// Sx5 flexion, every finger following `per_step` (degrees).
FrameMatrix AllFingers(const std::vector<double>& per_step) {
  FrameMatrix m(static_cast<Eigen::Index>(per_step.size()), kNumFingers);
  for (Eigen::Index t = 0; t < m.rows(); ++t)
    m.row(t).setConstant(per_step[static_cast<size_t>(t)]);
  return m;
}

// Sx3 positions moving along `axis` through the given coordinates (metres).
FrameMatrix AlongAxis(int axis, const std::vector<double>& coordinate) {
  FrameMatrix m = FrameMatrix::Zero(static_cast<Eigen::Index>(coordinate.size()), 3);
  for (Eigen::Index t = 0; t < m.rows(); ++t) m(t, axis) = coordinate[static_cast<size_t>(t)];
  return m;
}

// Positions 0, v, 2v, ... along `axis` for `steps` steps.
FrameMatrix Steady(int axis, double v, int steps) {
  std::vector<double> c;
  for (int t = 0; t < steps; ++t) c.push_back(v * t);
  return AlongAxis(axis, c);
}

std::vector<AxisMotion> Component(const std::vector<AxisMotions>& m, int axis) {
  std::vector<AxisMotion> out;
  for (const auto& s : m) out.push_back(s[static_cast<size_t>(axis)]);
  return out;
}

constexpr AxisMotion N = AxisMotion::kNone;
constexpr AxisMotion P = AxisMotion::kPositive;
constexpr AxisMotion PF = AxisMotion::kPositiveFast;
constexpr AxisMotion M = AxisMotion::kNegative;
constexpr AxisMotion MF = AxisMotion::kNegativeFast;

TEST(Names, AreStable) {
  EXPECT_EQ(Name(FingerBend::kOpen), "open");
  EXPECT_EQ(Name(FingerBend::kHalfClosed), "half_closed");
  EXPECT_EQ(Name(FingerBend::kClosed), "closed");
  EXPECT_EQ(Name(FingerContact::kNone), "none");
  EXPECT_EQ(Name(FingerContact::kContact), "contact");
  EXPECT_EQ(Name(FingerContact::kStrong), "strong");
  EXPECT_EQ(Name(Gesture::kOpening), "opening");
  EXPECT_EQ(Name(Gesture::kClosing), "closing");
  EXPECT_EQ(Name(Gesture::kNone), "none");
  EXPECT_EQ(Name(Orientation::kRandom), "random");
  EXPECT_EQ(Name(Orientation::kMinusPitch), "-pitch");
  EXPECT_EQ(Name(Orientation::kPlusYaw), "+yaw");
  EXPECT_EQ(Name(P, "x"), "+x");
  EXPECT_EQ(Name(MF, "z"), "-z_fast");
  EXPECT_EQ(Name(PF, "roll"), "+roll_fast");
  EXPECT_EQ(Name(N, "y"), "none");
  EXPECT_EQ(FingerNames()[4], "little");
}

// --- Fingers bending ---------------------------------------------------------

TEST(Bending, EveryStateOfEveryFingerAtItsBoundaries) {
  BendingThresholds t;
  t.open_max = {20, 25, 30, 35, 40};
  t.closed_min = {50, 55, 60, 65, 70};
  // Per finger: exactly open_max (open, <=), just above (half), exactly
  // closed_min (half, <=), just above (closed).
  FrameMatrix f(4, kNumFingers);
  for (Eigen::Index i = 0; i < kNumFingers; ++i) {
    const auto I = static_cast<size_t>(i);
    f(0, i) = t.open_max[I];
    f(1, i) = t.open_max[I] + 1e-9;
    f(2, i) = t.closed_min[I];
    f(3, i) = t.closed_min[I] + 1e-9;
  }
  const auto s = DiscretiseBending(f, t);
  ASSERT_EQ(s.size(), 4u);
  for (size_t i = 0; i < kNumFingers; ++i) {
    EXPECT_EQ(s[0][i], FingerBend::kOpen) << i;
    EXPECT_EQ(s[1][i], FingerBend::kHalfClosed) << i;
    EXPECT_EQ(s[2][i], FingerBend::kHalfClosed) << i;
    EXPECT_EQ(s[3][i], FingerBend::kClosed) << i;
  }
  // A straight finger (0 deg) and a fist (90 deg) with the defaults.
  EXPECT_EQ(ClassifyBending(0, 30, 60), FingerBend::kOpen);
  EXPECT_EQ(ClassifyBending(45, 30, 60), FingerBend::kHalfClosed);
  EXPECT_EQ(ClassifyBending(90, 30, 60), FingerBend::kClosed);
}

TEST(Bending, FingersAreIndependent) {
  FrameMatrix f(1, kNumFingers);
  f << 10, 45, 80, 10, 45;  // thumb open, index half, middle closed, ring open, little half
  const auto s = DiscretiseBending(f, {});
  EXPECT_EQ(s[0], (FingerBends{FingerBend::kOpen, FingerBend::kHalfClosed, FingerBend::kClosed,
                               FingerBend::kOpen, FingerBend::kHalfClosed}));
}

TEST(Bending, WrongShapeThrows) {
  APPRENTICE_EXPECT_THROW_WITH(DiscretiseBending(FrameMatrix::Zero(2, 4), {}), InvalidArgument,
                               "expected 5 columns, found 4");
}

// --- Fingers pressure and hand contact ---------------------------------------

TEST(Pressure, EveryStateAndHandContact) {
  // Defaults: contact from 0.5 N, strong from 5 N.
  FrameMatrix p(5, kNumFingers);
  p.setZero();
  p(1, 0) = 0.49;  // thumb below contact: none
  p(2, 1) = 0.5;   // index exactly contact_min: contact
  p(3, 2) = 4.99;  // middle below strong: contact
  p(4, 4) = 5.0;   // little exactly strong_min: strong
  const auto s = DiscretisePressure(p, {});
  EXPECT_EQ(s[0], FingerContacts{});
  EXPECT_EQ(s[1][0], FingerContact::kNone);
  EXPECT_EQ(s[2][1], FingerContact::kContact);
  EXPECT_EQ(s[3][2], FingerContact::kContact);
  EXPECT_EQ(s[4][4], FingerContact::kStrong);
  EXPECT_EQ(s[4][3], FingerContact::kNone);
  // Hand contact: any finger in contact or strong contact (section 3.3).
  EXPECT_EQ(DiscretiseHandContact(s), (std::vector<bool>{false, false, true, true, true}));
}

TEST(Pressure, PerFingerThresholds) {
  PressureThresholds t;
  t.contact_min = {1, 2, 3, 4, 5};
  t.strong_min = {10, 20, 30, 40, 50};
  FrameMatrix p(1, kNumFingers);
  p << 1.5, 1.5, 35, 35, 35;
  const auto s = DiscretisePressure(p, t);
  EXPECT_EQ(s[0],
            (FingerContacts{FingerContact::kContact, FingerContact::kNone, FingerContact::kStrong,
                            FingerContact::kContact, FingerContact::kContact}));
}

// --- Hand gesture ------------------------------------------------------------

TEST(Gesture, ClosingOpeningAndNoChangeOverThreeSteps) {
  // Flexion rises 5 deg/step: from step 3 on, the 3-step mean change is 15 deg > 10 deg.
  const auto closing = DiscretiseGesture(AllFingers({10, 15, 20, 25, 30, 35}), {});
  EXPECT_EQ(closing,
            (std::vector<Gesture>{Gesture::kNone, Gesture::kNone, Gesture::kNone, Gesture::kClosing,
                                  Gesture::kClosing, Gesture::kClosing}));
  const auto opening = DiscretiseGesture(AllFingers({80, 70, 60, 50, 50, 50, 50}), {});
  // Changes at steps 3-6: -30, -20, -10 (exactly -th: no change), 0.
  EXPECT_EQ(opening,
            (std::vector<Gesture>{Gesture::kNone, Gesture::kNone, Gesture::kNone, Gesture::kOpening,
                                  Gesture::kOpening, Gesture::kNone, Gesture::kNone}));
  // Exactly the threshold (mean change 10 deg) is no change: Table 1 is strict.
  const auto edge = DiscretiseGesture(AllFingers({0, 0, 0, 10}), {});
  EXPECT_EQ(edge[3], Gesture::kNone);
}

TEST(Gesture, UsesTheMeanOverTheFingers) {
  // Only the thumb closes by 45 deg in 3 steps: mean 9 deg < 10 deg, no change; by 55 deg: 11 deg >
  // 10 deg.
  FrameMatrix f = FrameMatrix::Zero(4, kNumFingers);
  f(3, 0) = 45;
  EXPECT_EQ(DiscretiseGesture(f, {})[3], Gesture::kNone);
  f(3, 0) = 55;
  EXPECT_EQ(DiscretiseGesture(f, {})[3], Gesture::kClosing);
}

// --- Hand XYZ motion -----------------------------------------------------------

TEST(WorldMotion, FastAndNormalMotionFromTheOneStepDifference) {
  // phi_m = 1 cm: 6 cm/step >= 5 phi_m is fast, 1.2 cm/step is motion.
  EXPECT_EQ(Component(DiscretiseWorldMotion(Steady(0, 0.06, 3), {}), 0),
            (std::vector<AxisMotion>{N, PF, PF}));
  EXPECT_EQ(Component(DiscretiseWorldMotion(Steady(1, -0.012, 3), {}), 1),
            (std::vector<AxisMotion>{N, M, M}));
  EXPECT_EQ(Component(DiscretiseWorldMotion(Steady(2, -0.07, 2), {}), 2),
            (std::vector<AxisMotion>{N, MF}));
  // Exactly phi_m is motion (>=).
  EXPECT_EQ(ClassifyMotion(0.01, std::nullopt, std::nullopt, {}), P);
  EXPECT_EQ(ClassifyMotion(0.05, std::nullopt, std::nullopt, {}), PF);
}

TEST(WorldMotion, SlowSteadyMotionIsFoundByTheTwoStepRule) {
  // 0.8 cm/step < phi_m: step 1 has only d1 = 0.8 cm (none); from step 2 on
  // d2 = 1.6 cm >= 1.5 phi_m.
  EXPECT_EQ(Component(DiscretiseWorldMotion(Steady(2, 0.008, 5), {}), 2),
            (std::vector<AxisMotion>{N, N, P, P, P}));
}

TEST(WorldMotion, SlowerSteadyMotionIsFoundByTheThreeStepRule) {
  // 0.6 cm/step: d2 = 1.2 cm < 1.5 cm, d3 = 1.8 cm >= 1.75 cm from step 3.
  EXPECT_EQ(Component(DiscretiseWorldMotion(Steady(0, -0.006, 6), {}), 0),
            (std::vector<AxisMotion>{N, N, N, M, M, M}));
  // 0.55 cm/step: d3 = 1.65 cm < 1.75 cm, never detected.
  EXPECT_EQ(Component(DiscretiseWorldMotion(Steady(0, 0.0055, 6), {}), 0),
            (std::vector<AxisMotion>(6, N)));
}

TEST(WorldMotion, IsolatedJitterIsIgnored) {
  // A 9 mm spike that returns: d1 = +/-9 mm < phi_m, d2 and d3 <= 9 mm, below
  // 1.5 phi_m and 1.75 phi_m.
  EXPECT_EQ(Component(DiscretiseWorldMotion(AlongAxis(2, {0, 0, 0, 0.009, 0, 0, 0}), {}), 2),
            (std::vector<AxisMotion>(7, N)));
  // A 9 mm jump that stays (a tracker glitch).
  EXPECT_EQ(
      Component(DiscretiseWorldMotion(AlongAxis(1, {0, 0, 0.009, 0.009, 0.009, 0.009}), {}), 1),
      (std::vector<AxisMotion>(6, N)));
  // Two jitters of 9 mm in the same direction do add up to 1.8 cm over 2
  // steps: the 2-step rule fires (a continued movement).
  EXPECT_EQ(Component(DiscretiseWorldMotion(AlongAxis(0, {0, 0, 0.009, 0.018, 0.018}), {}), 0),
            (std::vector<AxisMotion>{N, N, N, P, P}));
}

TEST(WorldMotion, AxesAreIndependent) {
  FrameMatrix p(2, 3);
  p << 0, 0, 0, 0.02, -0.1, 0.001;
  const auto m = DiscretiseWorldMotion(p, {});
  EXPECT_EQ(m[1], (AxisMotions{P, MF, N}));
}

// --- Hand RPY motion (translation in the hand frame) ---------------------------

TEST(HandMotion, DisplacementIsExpressedInTheHandFrameOfStepTMinusN) {
  // Hand yawed by +90 deg: hand x = world +y, hand y = world -x, hand z = world z.
  const Q yaw90(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  const std::vector<Q> q(3, yaw90);
  // World +y at 2 cm/step = along the hand's roll (x) axis.
  auto m = DiscretiseHandMotion(Steady(1, 0.02, 3), q, {});
  EXPECT_EQ(m[2], (AxisMotions{P, N, N}));
  // World +x = hand -y (pitch axis, negative).
  m = DiscretiseHandMotion(Steady(0, 0.02, 3), q, {});
  EXPECT_EQ(m[2], (AxisMotions{N, M, N}));
  // World -z fast = hand -z (yaw axis).
  m = DiscretiseHandMotion(Steady(2, -0.08, 3), q, {});
  EXPECT_EQ(m[2], (AxisMotions{N, N, MF}));
  // The frame is that of step t - n: the hand turns at step 1, so the 1-step
  // difference at step 1 uses step 0's (identity) orientation.
  const std::vector<Q> turning = {Q::Identity(), yaw90};
  m = DiscretiseHandMotion(Steady(0, 0.02, 2), turning, {});
  EXPECT_EQ(m[1], (AxisMotions{P, N, N}));
  APPRENTICE_EXPECT_THROW_WITH(DiscretiseHandMotion(Steady(0, 0.02, 2), q, {}), InvalidArgument,
                               "expected 2 steps");
}

// --- Hand rotation --------------------------------------------------------------

// Orientations rotating by `angle` per step about hand axis `axis`.
std::vector<Q> Rotating(const Q& start, int axis, double angle, int steps) {
  std::vector<Q> q = {start};
  const Eigen::Vector3d u = Eigen::Vector3d::Unit(axis);
  for (int t = 1; t < steps; ++t) q.push_back(q.back() * Q(Eigen::AngleAxisd(angle, u)));
  return q;
}

TEST(Rotation, EverySignAndSpeedOfEveryAxis) {
  // Defaults: 5 deg/step is a rotation, 15 deg/step a fast one.
  for (int axis = 0; axis < 3; ++axis) {
    for (auto [angle, expected] : std::vector<std::pair<double, AxisMotion>>{
             {6 * kDeg, P}, {-6 * kDeg, M}, {20 * kDeg, PF}, {-20 * kDeg, MF}, {3 * kDeg, N}}) {
      const auto r = DiscretiseRotation(Rotating(Q::Identity(), axis, angle, 3), {});
      AxisMotions want{N, N, N};
      want[static_cast<size_t>(axis)] = expected;
      EXPECT_EQ(r[0], (AxisMotions{N, N, N})) << "step 0 has no previous step";
      EXPECT_EQ(r[1], want) << "axis " << axis << " angle " << angle;
      EXPECT_EQ(r[2], want) << "axis " << axis << " angle " << angle;
    }
  }
}

TEST(Rotation, IsMeasuredInTheHandFrame) {
  // Hand pitched by 90 deg (hand x = world -z): a roll about the hand's own x
  // axis is still a roll, whatever the world sees.
  const Q pitched(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()));
  const auto r = DiscretiseRotation(Rotating(pitched, 0, -8 * kDeg, 2), {});
  EXPECT_EQ(r[1], (AxisMotions{M, N, N}));
}

TEST(Rotation, RollPitchYawInvertsZYXComposition) {
  const double roll = 0.3, pitch = -0.4, yaw = 1.1;
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d rpy = RollPitchYaw(r);
  EXPECT_NEAR(rpy(0), roll, 1e-12);
  EXPECT_NEAR(rpy(1), pitch, 1e-12);
  EXPECT_NEAR(rpy(2), yaw, 1e-12);
}

// --- Hand orientation ------------------------------------------------------------

TEST(Orientation, EachHandAxisUpAndDown) {
  // Rotations taking hand axis j to world +/-Z (hand x = roll, y = pitch, z = yaw).
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY();
  const double h = std::numbers::pi / 2;
  const std::vector<std::pair<Q, Orientation>> cases = {
      {Q(Eigen::AngleAxisd(-h, Y)), Orientation::kPlusRoll},    // Ry(-90 deg) x = +z
      {Q(Eigen::AngleAxisd(h, Y)), Orientation::kMinusRoll},    // Ry(+90 deg) x = -z
      {Q(Eigen::AngleAxisd(h, X)), Orientation::kPlusPitch},    // Rx(+90 deg) y = +z
      {Q(Eigen::AngleAxisd(-h, X)), Orientation::kMinusPitch},  // Rx(-90 deg) y = -z
      {Q::Identity(), Orientation::kPlusYaw},
      {Q(Eigen::AngleAxisd(std::numbers::pi, X)), Orientation::kMinusYaw},
      // Tilted 45 deg about x: the best axis has |R[Z, j]| = cos 45 deg < cos 30 deg.
      {Q(Eigen::AngleAxisd(h / 2, X)), Orientation::kRandom}};
  std::vector<Q> q;
  std::vector<Orientation> want;
  for (const auto& [quat, o] : cases) {
    q.push_back(quat);
    want.push_back(o);
  }
  EXPECT_EQ(DiscretiseOrientation(q, {}), want);
}

TEST(Orientation, ThresholdIsTheCosineToVertical) {
  // Tilted 29 deg from vertical: cos 29 deg >= cos 30 deg -> +yaw; 31 deg -> random.
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX();
  EXPECT_EQ(ClassifyOrientation(Eigen::AngleAxisd(29 * kDeg, X).toRotationMatrix(), {}),
            Orientation::kPlusYaw);
  EXPECT_EQ(ClassifyOrientation(Eigen::AngleAxisd(31 * kDeg, X).toRotationMatrix(), {}),
            Orientation::kRandom);
}

// --- Validation ------------------------------------------------------------------

TEST(Validate, RejectsInconsistentThresholds) {
  Thresholds t;
  t.bending.closed_min[2] = 20;
  APPRENTICE_EXPECT_THROW_WITH(Validate(t), InvalidArgument,
                               "bending.closed_min.middle: expected a finite number > open_max");
  t = {};
  t.pressure.contact_min[0] = 0;
  APPRENTICE_EXPECT_THROW_WITH(Validate(t), InvalidArgument, "pressure.contact_min.thumb");
  t = {};
  t.rotation.fast_threshold = t.rotation.threshold;
  APPRENTICE_EXPECT_THROW_WITH(Validate(t), InvalidArgument, "rotation.fast_threshold");
  t = {};
  t.orientation.threshold = 1.5;
  APPRENTICE_EXPECT_THROW_WITH(Validate(t), InvalidArgument, "orientation.threshold");
  t = {};
  t.motion.fast_factor = 1.6;
  APPRENTICE_EXPECT_THROW_WITH(Validate(t), InvalidArgument, "motion.fast_factor");
  t = {};
  t.motion.threshold = std::nan("");
  APPRENTICE_EXPECT_THROW_WITH(Validate(t), InvalidArgument, "motion.threshold");
  APPRENTICE_EXPECT_THROW_WITH(StreamingDiscretiser{t}, InvalidArgument, "motion.threshold");
  EXPECT_NO_THROW(Validate(Thresholds{}));
}

// --- All at once: streaming = batch ------------------------------------------------

// A random hand: random walks whose step sizes straddle every threshold.
HandSamples RandomHand(int steps, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> scale(0.0, 1.0);
  HandSamples h;
  h.flexion.resize(steps, kNumFingers);
  h.pressure.resize(steps, kNumFingers);
  h.position.resize(steps, 3);
  Eigen::RowVectorXd flex = Eigen::RowVectorXd::Constant(kNumFingers, 40);
  std::array<double, 3> pos = {0.3, 0.1, 0.2};
  Q q = Q::Identity();
  for (int t = 0; t < steps; ++t) {
    const double s = scale(rng) < 0.3 ? 0.1 : (scale(rng) < 0.5 ? 1.0 : 4.0);
    for (int i = 0; i < kNumFingers; ++i) {
      flex(i) += 6 * s * unit(rng);
      h.pressure(t, i) = std::max(0.0, 3 * s * unit(rng));
    }
    h.flexion.row(t) = flex;
    for (int k = 0; k < 3; ++k) {
      pos[static_cast<size_t>(k)] += 0.012 * s * unit(rng);
      h.position(t, k) = pos[static_cast<size_t>(k)];
    }
    const Eigen::Vector3d axis(unit(rng), unit(rng), unit(rng));
    q = (q * Q(Eigen::AngleAxisd(0.08 * s * unit(rng), axis.normalized()))).normalized();
    h.orientation.push_back(q);
  }
  return h;
}

TEST(Streaming, EqualsBatchOnRandomData) {
  const Thresholds th;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const HandSamples h = RandomHand(400, seed);
    const std::vector<HandSymbols> batch = Discretise(h, th);
    StreamingDiscretiser streaming(th);
    std::array<int, kNumAxisMotions> seen{};
    for (int64_t t = 0; t < h.size(); ++t) {
      const HandSymbols s = streaming.Push(h.at(t));
      ASSERT_EQ(s, batch[static_cast<size_t>(t)]) << "seed " << seed << " step " << t;
      for (auto m : s.world_motion) ++seen[static_cast<size_t>(m)];
    }
    EXPECT_EQ(streaming.steps(), 400);
    // The data reaches every branch of the motion rule.
    for (int m = 0; m < kNumAxisMotions; ++m) EXPECT_GT(seen[static_cast<size_t>(m)], 0) << m;
    // After Reset the discretiser starts over: step 0 again has no history.
    streaming.Reset();
    for (int64_t t = 0; t < 5; ++t) {
      ASSERT_EQ(streaming.Push(h.at(t)), batch[static_cast<size_t>(t)]);
    }
  }
}

TEST(Discretise, ChecksSizes) {
  HandSamples h = RandomHand(5, 9);
  h.pressure.conservativeResize(4, kNumFingers);
  APPRENTICE_EXPECT_THROW_WITH(Discretise(h, {}), InvalidArgument,
                               "expected 5 steps in every channel group");
}

}  // namespace
}  // namespace apprentice::primitives
