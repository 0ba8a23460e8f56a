// SPDX-License-Identifier: Apache-2.0
// Tests of signal/rotation against scipy.spatial.transform.Rotation
// (tests/reference/make_resample_rotation_fixtures.py, fixtures in
// tests/data/reference/rotation/), closed-form cases and seeded random
// property tests. Quaternions are compared up to sign where the fixture is a
// rotation and not a particular quaternion (q and -q are the same rotation);
// canonical forms (w >= 0) are compared exactly.

#include "apprentice/signal/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "signal_test_util.h"
#include "test_util.h"

namespace apprentice::signal {
namespace {

using testing::ExpectIdentical;
using testing::kNaN;
constexpr double kInf = std::numeric_limits<double>::infinity();
using testing::Matches;

constexpr double kPi = std::numbers::pi;

/// A CSV of tests/data/reference/rotation/ (header row, then numbers).
FrameMatrix Fixture(const std::string& name) {
  return apprentice::testing::ReadReferenceFixture("rotation", name);
}

Eigen::Vector4d Wxyz(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

Eigen::Quaterniond Q(const FrameMatrix& m, Eigen::Index row, Eigen::Index col = 0) {
  return QuaternionAt(m, row, col);
}

Eigen::Matrix3d MatrixRow(const FrameMatrix& m, Eigen::Index row) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = m(row, 3 * i + j);
  }
  return r;
}

/// |a - b| <= tol entrywise, or |a + b| <= tol (same rotation).
::testing::AssertionResult SameRotation(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b,
                                        double tol = 1e-10) {
  const double plus = (Wxyz(a) - Wxyz(b)).cwiseAbs().maxCoeff();
  const double minus = (Wxyz(a) + Wxyz(b)).cwiseAbs().maxCoeff();
  if (std::min(plus, minus) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << Wxyz(a).transpose() << " vs " << Wxyz(b).transpose();
}

/// Entrywise |a - b| <= tol. Templated so fixed-size products are not copied
/// into dynamic matrices (which trips GCC 12's -Warray-bounds under AVX-512).
template <class A, class B>
::testing::AssertionResult Near(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b,
                                double tol = 1e-10) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "shapes differ";
  }
  double d = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      d = std::max(d, std::abs(static_cast<double>(a(i, j)) - static_cast<double>(b(i, j))));
    }
  }
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max difference " << d << "\n" << a << "\nvs\n" << b;
}

Eigen::Quaterniond RandomQuaternion(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

std::vector<Channel> Names(Eigen::Index n) {
  std::vector<Channel> c;
  for (Eigen::Index i = 0; i < n; ++i) c.push_back({"c" + std::to_string(i), "m"});
  return c;
}

// ---------------------------------------------------------------------------
// Conversions against scipy

TEST(Rotation, QuaternionToMatrixMatchesScipy) {
  const FrameMatrix q = Fixture("random_quat.csv"), m = Fixture("random_matrix.csv");
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    EXPECT_TRUE(Near(MatrixFromQuaternion(Q(q, i)), MatrixRow(m, i))) << i;
  }
}

TEST(Rotation, MatrixToQuaternionMatchesScipysCanonicalForm) {
  const FrameMatrix m = Fixture("random_matrix.csv"), c = Fixture("random_canonical.csv");
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const Eigen::Quaterniond q = QuaternionFromMatrix(MatrixRow(m, i));
    EXPECT_TRUE(Near(Wxyz(q), Wxyz(Q(c, i)))) << i;  // both canonical: exact sign
    EXPECT_GE(q.w(), 0.0);
  }
}

TEST(Rotation, RollPitchYawMatchesScipyFromEulerXyz) {
  const FrameMatrix angles = Fixture("euler_input.csv");
  const FrameMatrix quat = Fixture("euler_quat.csv"), mat = Fixture("euler_matrix.csv");
  for (Eigen::Index i = 0; i < angles.rows(); ++i) {
    const double r = angles(i, 0), p = angles(i, 1), y = angles(i, 2);
    EXPECT_TRUE(Near(MatrixFromRollPitchYaw(r, p, y), MatrixRow(mat, i))) << i;
    EXPECT_TRUE(Near(Wxyz(QuaternionFromRollPitchYaw(r, p, y)), Wxyz(Q(quat, i)))) << i;
  }
  // The convention written out: R = Rz(yaw)*Ry(pitch)*Rx(roll).
  const double r = 0.3, p = -0.4, y = 1.1;
  Eigen::Matrix3d rx, ry, rz;
  rx << 1, 0, 0, 0, std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r);
  ry << std::cos(p), 0, std::sin(p), 0, 1, 0, -std::sin(p), 0, std::cos(p);
  rz << std::cos(y), -std::sin(y), 0, std::sin(y), std::cos(y), 0, 0, 0, 1;
  const Eigen::Matrix3d product = rz * ry * rx;
  EXPECT_TRUE(Near(MatrixFromRollPitchYaw(r, p, y), product, 1e-15));
}

TEST(Rotation, RollPitchYawFromQuaternionMatchesScipyAsEuler) {
  // scipy 1.10's as_euler("xyz") is accurate to ~1e-10 only away from gimbal
  // lock (its pitch is off by 4e-11 at 1e-6 rad from it), so angles are
  // compared where |pitch| <= pi/2 - 1e-3; nearer, the angles are checked by
  // reproducing scipy's matrix.
  const FrameMatrix q = Fixture("random_quat.csv"), e = Fixture("random_euler.csv");
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    EXPECT_TRUE(Near(RollPitchYawFromQuaternion(Q(q, i)), e.row(i).transpose())) << i;
  }
  const FrameMatrix angles = Fixture("euler_input.csv"), mat = Fixture("euler_matrix.csv");
  const FrameMatrix scipy = Fixture("euler_roundtrip.csv");
  for (Eigen::Index i = 0; i < angles.rows(); ++i) {
    const Eigen::Vector3d rpy = RollPitchYawFromMatrix(MatrixRow(mat, i));
    EXPECT_TRUE(Near(MatrixFromRollPitchYaw(rpy(0), rpy(1), rpy(2)), MatrixRow(mat, i), 1e-11))
        << i;
    if (std::abs(angles(i, 1)) <= kPi / 2 - 1e-3) {
      EXPECT_TRUE(Near(rpy, scipy.row(i).transpose())) << i;
    } else {
      EXPECT_NEAR(rpy(1), angles(i, 1), 1e-11) << i;  // pitch itself is well conditioned
    }
  }
}

TEST(Rotation, GimbalLockSetsYawToZeroDeterministically) {
  for (double pitch : {kPi / 2, -kPi / 2}) {
    for (double roll : {-2.0, 0.3, 1.7}) {
      const Eigen::Quaterniond q = QuaternionFromRollPitchYaw(roll, pitch, 0.5);
      const Eigen::Vector3d rpy = RollPitchYawFromQuaternion(q);
      EXPECT_EQ(rpy(2), 0.0);
      EXPECT_NEAR(rpy(1), pitch, 1e-12);
      // Only roll - yaw (pitch +pi/2) or roll + yaw (-pi/2) is defined; as scipy
      // (from_euler('xyz', [0.3, +/-pi/2, 0.5]).as_euler -> [-0.2, pi/2, 0] / [0.8, -pi/2, 0]).
      const double expected = pitch > 0 ? roll - 0.5 : roll + 0.5;
      EXPECT_NEAR(std::remainder(rpy(0) - expected, 2 * kPi), 0.0, 1e-12);
      EXPECT_TRUE(SameRotation(QuaternionFromRollPitchYaw(rpy(0), rpy(1), rpy(2)), q, 1e-12));
      // Deterministic: the same input gives the same output.
      EXPECT_EQ(RollPitchYawFromQuaternion(q), rpy);
    }
  }
  const FrameMatrix scipy = Fixture("euler_roundtrip.csv");
  const FrameMatrix mat = Fixture("euler_matrix.csv");
  // The exact-lock rows of the fixture (d = 0, the last two): scipy's yaw is 0 too.
  for (Eigen::Index i = scipy.rows() - 2; i < scipy.rows(); ++i) {
    const Eigen::Vector3d rpy = RollPitchYawFromMatrix(MatrixRow(mat, i));
    EXPECT_EQ(scipy(i, 2), 0.0);
    EXPECT_EQ(rpy(2), 0.0);
    EXPECT_NEAR(rpy(0), scipy(i, 0), 1e-7);  // scipy 1.10 resolves the lock to ~1e-8
  }
}

TEST(Rotation, InverseCompositionAndRelativeMatchScipy) {
  const FrameMatrix q = Fixture("random_quat.csv"), inv = Fixture("random_inverse.csv");
  const FrameMatrix comp = Fixture("compose.csv"), rel = Fixture("relative.csv");
  const Eigen::Index half = q.rows() / 2;
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    EXPECT_TRUE(SameRotation(Q(q, i).inverse(), Q(inv, i))) << i;
  }
  for (Eigen::Index i = 0; i < half; ++i) {
    EXPECT_TRUE(SameRotation(Q(q, i) * Q(q, half + i), Q(comp, i))) << i;
    EXPECT_TRUE(SameRotation(RelativeRotation(Q(q, i), Q(q, half + i)), Q(rel, i))) << i;
    EXPECT_TRUE(
        Near(MatrixFromQuaternion(RelativeRotation(Q(q, i), Q(q, half + i))),
             MatrixFromQuaternion(Q(q, i)).transpose() * MatrixFromQuaternion(Q(q, half + i))));
  }
}

// ---------------------------------------------------------------------------
// Properties on seeded random rotations

TEST(Rotation, RoundTripsOnRandomRotations) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> angle(-kPi, kPi), half(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (int n = 0; n < 500; ++n) {
    const Eigen::Quaterniond q = RandomQuaternion(rng);
    // matrix -> quaternion -> matrix, and quaternion -> matrix -> quaternion (up to sign).
    const Eigen::Matrix3d m = MatrixFromQuaternion(q);
    EXPECT_TRUE(Near(MatrixFromQuaternion(QuaternionFromMatrix(m)), m, 1e-14));
    EXPECT_TRUE(SameRotation(QuaternionFromMatrix(m), q, 1e-14));
    EXPECT_TRUE(Near(Wxyz(CanonicalQuaternion(q)), Wxyz(QuaternionFromMatrix(m)), 1e-14));
    // quaternion -> RPY -> quaternion (any rotation, the lock included).
    const Eigen::Vector3d rpy = RollPitchYawFromQuaternion(q);
    EXPECT_TRUE(SameRotation(QuaternionFromRollPitchYaw(rpy(0), rpy(1), rpy(2)), q, 1e-14));
    EXPECT_LE(std::abs(rpy(1)), kPi / 2);
    // RPY -> quaternion -> RPY away from gimbal lock.
    const double r = angle(rng), p = half(rng), y = angle(rng);
    EXPECT_TRUE(Near(RollPitchYawFromQuaternion(QuaternionFromRollPitchYaw(r, p, y)),
                     Eigen::Vector3d(r, p, y), 1e-11));
    // relative(a, a) = identity; a*relative(a, b) = b.
    const Eigen::Quaterniond b = RandomQuaternion(rng);
    EXPECT_TRUE(SameRotation(RelativeRotation(q, q), Eigen::Quaterniond::Identity(), 1e-15));
    EXPECT_TRUE(SameRotation(q * RelativeRotation(q, b), b, 1e-14));
  }
}

TEST(Rotation, NearGimbalRotationsAreReproduced) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (double d : {1e-4, 1e-7, 1e-10, 1e-12, 1e-13, 1e-15, 0.0}) {
    for (double s : {1.0, -1.0}) {
      const double r = angle(rng), y = angle(rng), p = s * (kPi / 2 - d);
      const Eigen::Quaterniond q = QuaternionFromRollPitchYaw(r, p, y);
      const Eigen::Vector3d rpy = RollPitchYawFromQuaternion(q);
      EXPECT_TRUE(SameRotation(QuaternionFromRollPitchYaw(rpy(0), rpy(1), rpy(2)), q, 1e-12)) << d;
      EXPECT_NEAR(rpy(1), p, 1e-12) << d;
    }
  }
}

TEST(Rotation, CanonicalQuaternionFollowsScipy) {
  EXPECT_EQ(Wxyz(CanonicalQuaternion(Eigen::Quaterniond(-2, 0, 0, 0))),
            Eigen::Vector4d(1, 0, 0, 0));
  EXPECT_EQ(Wxyz(CanonicalQuaternion(Eigen::Quaterniond(0, 0, -1, 0))),
            Eigen::Vector4d(0, 0, 1, 0));
  EXPECT_EQ(Wxyz(CanonicalQuaternion(Eigen::Quaterniond(0, 0, 0, -3))),
            Eigen::Vector4d(0, 0, 0, 1));
  EXPECT_EQ(Wxyz(CanonicalQuaternion(Eigen::Quaterniond(0, -1, 1, 0)))(1), 1 / std::sqrt(2.0));
}

// ---------------------------------------------------------------------------
// Quaternion channels

TEST(QuaternionChannels, NormalizeMakesUnitNormAndInvalidBecomesNaN) {
  FrameMatrix f(4, 5);
  f << 7, 2, 0, 0, 0,  //
      7, 1, 1, 1, 1,   //
      7, 0, 0, 0, 0,   //
      7, 1, kNaN, 0, 0;
  NormalizeQuaternions(f, 1);
  FrameMatrix expected(4, 5);
  expected << 7, 1, 0, 0, 0, 7, 0.5, 0.5, 0.5, 0.5, 7, kNaN, kNaN, kNaN, kNaN, 7, kNaN, kNaN, kNaN,
      kNaN;
  EXPECT_TRUE(Matches(f, expected, 1e-15));
  APPRENTICE_EXPECT_THROW_WITH(NormalizeQuaternions(f, 2), InvalidArgument,
                               "expected 4 columns starting at column 2 within the 5 columns");
  APPRENTICE_EXPECT_THROW_WITH(NormalizeQuaternions(f, -1), InvalidArgument,
                               "found first column -1");
  const auto series = TimeSeries::WithRate(FrameMatrix::Constant(3, 4, 2.0), Names(4), 10.0, 1.0);
  const TimeSeries n = NormalizeQuaternions(series, 0);
  EXPECT_TRUE(Matches(n.frames(), FrameMatrix::Constant(3, 4, 0.5), 1e-15));
  EXPECT_EQ(n.start_time(), 1.0);
  EXPECT_EQ(n.channels(), series.channels());
}

TEST(QuaternionChannels, ContinuityFlipsNegativeDotsAndSkipsInvalid) {
  FrameMatrix f(6, 4);
  f << 1, 0, 0, 0,      // kept
      -1, 0, 0, 0,      // flipped
      0, 0, 0, 0,       // invalid -> NaN, not the reference
      -0.9, 0.1, 0, 0,  // compared with frame 1's output (1, 0, 0, 0): flipped
      0.2, -1, 0, 0,    // dot with (0.9, -0.1, 0, 0) = 0.28 > 0: kept
      -0.2, 1, 0, 0;    // flipped
  MakeQuaternionsContinuous(f, 0);
  FrameMatrix expected(6, 4);
  expected << 1, 0, 0, 0, 1, 0, 0, 0, kNaN, kNaN, kNaN, kNaN, 0.9, -0.1, 0, 0, 0.2, -1, 0, 0, 0.2,
      -1, 0, 0;
  EXPECT_TRUE(Matches(f, expected, 0.0));
}

TEST(QuaternionChannels, StreamingContinuityEqualsBatch) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Index n = 200, channels = 6, first = trial % 3;
    FrameMatrix x(n, channels);
    Eigen::Quaterniond q = RandomQuaternion(rng);
    for (Eigen::Index t = 0; t < n; ++t) {
      // A slowly turning rotation whose stored sign flips at random, with a few invalid frames.
      q = (q *
           Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d(u(rng), 1, 0.5).normalized())))
              .normalized();
      for (Eigen::Index c = 0; c < channels; ++c) x(t, c) = u(rng);
      const double sign = u(rng) < 0.3 ? -1 : 1;
      SetQuaternion(x, t, first, Eigen::Quaterniond(sign * q.coeffs()));
      if (u(rng) < 0.03) x(t, first + 1) = kNaN;
    }
    FrameMatrix batch = x;
    MakeQuaternionsContinuous(batch, first);
    StreamingQuaternionContinuity stream(channels, first);
    FrameMatrix out(n, channels);
    for (Eigen::Index t = 0; t < n; ++t) {
      out.row(t) = stream.Push(std::span<const double>(x.row(t).data(), channels)).row(0);
    }
    ExpectIdentical(out, batch, "stream vs batch");
    // Consecutive valid outputs are in the same hemisphere.
    Eigen::Index previous = -1;
    for (Eigen::Index t = 0; t < n; ++t) {
      if (std::isnan(out(t, first))) continue;
      if (previous >= 0) {
        EXPECT_GE(Wxyz(QuaternionAt(out, t, first)).dot(Wxyz(QuaternionAt(out, previous, first))),
                  0.0);
      }
      previous = t;
    }
  }
  APPRENTICE_EXPECT_THROW_WITH(StreamingQuaternionContinuity(3, 0), InvalidArgument,
                               "expected 4 columns starting at column 0 within the 3 columns");
  StreamingQuaternionContinuity s(4, 0);
  const std::vector<double> wrong(5, 1.0);
  APPRENTICE_EXPECT_THROW_WITH(s.Push(wrong), InvalidArgument,
                               "expected a frame of 4 channels, found 5");
}

TEST(QuaternionChannels, BatchConversionsOfColumns) {
  const FrameMatrix angles = Fixture("euler_input.csv");
  const FrameMatrix q = QuaternionsFromRollPitchYaw(angles, 0);
  EXPECT_TRUE(Matches(q, Fixture("euler_quat.csv")));
  const FrameMatrix back = RollPitchYawFromQuaternions(q, 0);
  for (Eigen::Index i = 0; i < 40; ++i) {  // the rows away from gimbal lock
    EXPECT_TRUE(Near(back.row(i).transpose(), angles.row(i).transpose(), 1e-11)) << i;
  }
  FrameMatrix bad(1, 4);
  bad << kNaN, 0, 0, 0;
  EXPECT_TRUE(RollPitchYawFromQuaternions(bad, 0).array().isNaN().all());
  FrameMatrix bad_angles(1, 3);
  bad_angles << 0, kInf, 0;
  EXPECT_TRUE(QuaternionsFromRollPitchYaw(bad_angles, 0).array().isNaN().all());
  APPRENTICE_EXPECT_THROW_WITH(QuaternionsFromRollPitchYaw(angles, 1), InvalidArgument,
                               "expected 3 columns starting at column 1");
  APPRENTICE_EXPECT_THROW_WITH(QuaternionAt(q, 99, 0), InvalidArgument,
                               "expected a row in [0, 50), found 99");
}

// ---------------------------------------------------------------------------
// Angular velocity

TEST(AngularVelocity, MatchesScipyRotvecDifferencesInBothFrames) {
  const FrameMatrix in = Fixture("angvel_input.csv");
  std::vector<double> t(static_cast<size_t>(in.rows()));
  for (Eigen::Index i = 0; i < in.rows(); ++i) t[static_cast<size_t>(i)] = in(i, 0);
  const auto series = TimeSeries::WithTimestamps(in.rightCols(4), Names(4), t);
  EXPECT_TRUE(Matches(AngularVelocity(series, 0), Fixture("angvel_body.csv")));
  EXPECT_TRUE(Matches(AngularVelocity(series, 0, {.frame = AngularVelocityFrame::kWorld}),
                      Fixture("angvel_world.csv")));
}

TEST(AngularVelocity, ConstantRotationIsExactAndWorldIsRTimesBody) {
  // q_t = q_0*exp(omega t / 2) with a constant body rate omega: every difference is exact.
  const Eigen::Vector3d omega(0.4, -1.1, 2.0);
  const Eigen::Quaterniond q0 = QuaternionFromRollPitchYaw(0.3, 0.2, -1.0);
  const Eigen::Index n = 20;
  FrameMatrix x(n, 4);
  for (Eigen::Index t = 0; t < n; ++t) {
    const double time = static_cast<double>(t) / 50.0;
    SetQuaternion(
        x, t, 0,
        q0 * Eigen::Quaterniond(Eigen::AngleAxisd(omega.norm() * time, omega.normalized())));
  }
  const auto series = TimeSeries::WithRate(x, Names(4), 50.0);
  const FrameMatrix body = AngularVelocity(series, 0);
  const FrameMatrix world = AngularVelocity(series, 0, {.frame = AngularVelocityFrame::kWorld});
  for (Eigen::Index t = 0; t < n; ++t) {
    EXPECT_TRUE(Near(body.row(t).transpose(), omega, 1e-12)) << t;
    EXPECT_TRUE(Near(world.row(t).transpose(), MatrixFromQuaternion(Q(x, t)) * omega, 1e-12)) << t;
  }
}

TEST(AngularVelocity, InvalidQuaternionsGiveNaNAndBadInputThrows) {
  FrameMatrix x = FrameMatrix::Zero(4, 4);
  x.col(0).setOnes();
  x(2, 0) = 0;  // frame 2 invalid: frames 1, 2 (not), 3 use it
  const FrameMatrix w = AngularVelocity(x, std::vector<double>{0, 1, 2, 3}, 0);
  EXPECT_EQ(w.row(0), Eigen::RowVector3d::Zero());
  EXPECT_TRUE(w.row(1).array().isNaN().all());
  EXPECT_EQ(w.row(2), Eigen::RowVector3d::Zero());  // uses frames 1 and 3
  EXPECT_TRUE(w.row(3).array().isNaN().all());
  APPRENTICE_EXPECT_THROW_WITH(AngularVelocity(x, std::vector<double>{0, 1, 2}, 0), InvalidArgument,
                               "expected one time per frame (4), found 3");
  APPRENTICE_EXPECT_THROW_WITH(AngularVelocity(x, std::vector<double>{0, 1, 1, 3}, 0),
                               InvalidArgument,
                               "expected finite, strictly increasing times, found 1 at frame 2");
  APPRENTICE_EXPECT_THROW_WITH(AngularVelocity(x.topRows(1), std::vector<double>{0}, 0),
                               InvalidArgument, "expected at least 2 frames, found 1");
  APPRENTICE_EXPECT_THROW_WITH(AngularVelocity(x, std::vector<double>{0, 1, 2, 3}, 1),
                               InvalidArgument, "expected 4 columns starting at column 1");
}

// ---------------------------------------------------------------------------
// Poses

TEST(Pose, RelativePoseMatchesScipy) {
  const FrameMatrix hand = Fixture("pose_hand.csv"), object = Fixture("pose_object.csv");
  const FrameMatrix expected = Fixture("pose_relative.csv");
  const FrameMatrix rel = RelativePose(hand, object);
  ASSERT_EQ(rel.rows(), expected.rows());
  EXPECT_TRUE(Matches(rel.leftCols(3), expected.leftCols(3)));
  for (Eigen::Index i = 0; i < rel.rows(); ++i) {
    EXPECT_TRUE(SameRotation(Q(rel, i, 3), Q(expected, i, 3))) << i;
    // T_rel = T_o^-^1*T_h with Eigen's isometries.
    const Eigen::Isometry3d th = MakePose(hand.row(i).head<3>().transpose(), Q(hand, i, 3));
    const Eigen::Isometry3d to = MakePose(object.row(i).head<3>().transpose(), Q(object, i, 3));
    EXPECT_TRUE(Near((to.inverse() * th).matrix(),
                     MakePose(rel.row(i).head<3>().transpose(), Q(rel, i, 3)).matrix()));
  }
  // The series form: same time axis, named channels, hand's position unit.
  std::vector<Channel> names;
  for (const char* n : {"x", "y", "z", "qw", "qx", "qy", "qz"}) names.push_back({n, "mm"});
  const auto hs = TimeSeries::WithRate(hand, names, 30.0, 2.0);
  const auto os = TimeSeries::WithRate(object, names, 30.0, 2.0);
  const TimeSeries r = RelativePose(hs, os, {.prefix = "h_in_o_"});
  ExpectIdentical(r.frames(), rel, "series vs matrix");
  EXPECT_EQ(r.channels()[0], (Channel{"h_in_o_x", "mm"}));
  EXPECT_EQ(r.channels()[6], (Channel{"h_in_o_qz", ""}));
  EXPECT_EQ(r.start_time(), 2.0);
  // Pose relative to itself is the identity.
  const FrameMatrix self = RelativePose(hand, hand);
  for (Eigen::Index i = 0; i < self.rows(); ++i) {
    EXPECT_TRUE(Near(self.row(i).head<3>().transpose(), Eigen::Vector3d::Zero(), 1e-15));
    EXPECT_TRUE(SameRotation(Q(self, i, 3), Eigen::Quaterniond::Identity(), 1e-15));
  }
}

TEST(Pose, RelativePoseChannelLayoutAndMissingData) {
  // Hand quaternion first, then position, and an object with an extra channel.
  FrameMatrix hand(2, 7), object(2, 8);
  hand << 1, 0, 0, 0, 1, 2, 3,  //
      0, 0, 0, 0, 1, 2, 3;
  object << 9, 0, 0, 0, 0.5, 0.5, 0.5, 0.5,  //
      9, 0, 0, 0, kNaN, 0, 0, 0;
  const RelativePoseOptions options{.hand = {.position = 4, .quaternion = 0},
                                    .object = {.position = 1, .quaternion = 4}};
  const FrameMatrix rel = RelativePose(hand, object, options);
  // Object rotation: 120 deg about (1,1,1)/sqrt3, mapping x->y->z->x; its inverse maps (1,2,3) to
  // (2,3,1).
  EXPECT_TRUE(Near(rel.row(0).head<3>().transpose(), Eigen::Vector3d(2, 3, 1), 1e-15));
  EXPECT_TRUE(SameRotation(Q(rel, 0, 3), Eigen::Quaterniond(0.5, -0.5, -0.5, -0.5), 1e-15));
  EXPECT_TRUE(rel.row(1).array().isNaN().all());  // invalid hand and object quaternions
  APPRENTICE_EXPECT_THROW_WITH(RelativePose(hand, object.leftCols(6)), InvalidArgument,
                               "RelativePose object quaternion: expected 4 columns starting at "
                               "column 3 within the 6 columns");
  APPRENTICE_EXPECT_THROW_WITH(RelativePose(hand, hand.topRows(1)), InvalidArgument,
                               "expected as many object frames as hand frames (2), found 1");
  const auto hs = TimeSeries::WithRate(hand, Names(7), 30.0);
  const auto os = TimeSeries::WithRate(hand, Names(7), 25.0);
  APPRENTICE_EXPECT_THROW_WITH(RelativePose(hs, os), InvalidArgument,
                               "expected the object on the hand's time axis (2 frames at 30 Hz "
                               "from 0 s), found 2 frames at 25 Hz from 0 s");
}

TEST(Pose, TransformsComposeInvertAndApply) {
  const FrameMatrix hand = Fixture("pose_hand.csv"), pts = Fixture("points_input.csv");
  const Eigen::Isometry3d a = MakePose(hand.row(0).head<3>().transpose(), Q(hand, 0, 3));
  EXPECT_TRUE(Matches(TransformPoints(a, pts), Fixture("points_transformed.csv")));
  // 4x4 round trip, inverse, composition.
  const Eigen::Isometry3d m = TransformFromMatrix(a.matrix());
  EXPECT_EQ(m.matrix(), a.matrix());
  EXPECT_TRUE(Near((a * a.inverse()).matrix(), Eigen::Matrix4d::Identity(), 1e-14));
  const Eigen::Isometry3d b = MakePose(hand.row(1).head<3>().transpose(), Q(hand, 1, 3));
  EXPECT_TRUE(
      Near(TransformPoints(a * b, pts), TransformPoints(a, TransformPoints(b, pts)), 1e-13));
  // Malformed input.
  Eigen::Matrix4d bad = a.matrix();
  bad(3, 0) = 0.1;
  APPRENTICE_EXPECT_THROW_WITH(TransformFromMatrix(bad), InvalidArgument,
                               "expected the last row (0 0 0 1), found (0.1 0 0 1)");
  bad = a.matrix();
  bad(0, 0) *= 1.01;
  APPRENTICE_EXPECT_THROW_WITH(TransformFromMatrix(bad), InvalidArgument,
                               "expected a rotation block");
  bad = Eigen::Matrix4d::Identity();
  bad(2, 2) = -1;  // a reflection
  APPRENTICE_EXPECT_THROW_WITH(TransformFromMatrix(bad), InvalidArgument, "det R = -1");
  bad(0, 3) = kNaN;
  APPRENTICE_EXPECT_THROW_WITH(TransformFromMatrix(bad), InvalidArgument,
                               "expected finite entries");
  APPRENTICE_EXPECT_THROW_WITH(MakePose(Eigen::Vector3d::Zero(), Eigen::Quaterniond(0, 0, 0, 0)),
                               InvalidArgument, "expected a finite quaternion of positive norm");
  APPRENTICE_EXPECT_THROW_WITH(
      MakePose(Eigen::Vector3d(kNaN, 0, 0), Eigen::Quaterniond::Identity()), InvalidArgument,
      "expected a finite position");
  APPRENTICE_EXPECT_THROW_WITH(TransformPoints(a, FrameMatrix::Zero(2, 4)), InvalidArgument,
                               "expected 3 columns (x, y, z), found 4");
}

}  // namespace
}  // namespace apprentice::signal
