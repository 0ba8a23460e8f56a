// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/admittance.cc: the step response of eq. 3 against its
// closed form (exact integrator to round-off, semi-implicit Euler to first
// order), rest under zero input, a full (rotated) mass and damping, the
// assistive law of eq. 4, and the validation of parameters and inputs.
#include "apprentice/assist/admittance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// x(t) of M xdd + D xd = u from rest, per axis: u/D (t - M/D (1 - e^{-D t/M})).
double StepPose(double m, double d, double u, double t) {
  return u / d * (t - m / d * (1.0 - std::exp(-d * t / m)));
}
double StepVelocity(double m, double d, double u, double t) {
  return u / d * (1.0 - std::exp(-d * t / m));
}

// Runs the seed's diagonal admittance from rest under a constant wrench for
// `seconds` and returns the largest pose error against the closed form.
double StepResponseError(Integrator integrator, double dt, double seconds, const Vector& u) {
  AdmittanceParameters p{.dt_s = dt, .integrator = integrator};
  AdmittanceSimulator sim(p);
  const auto steps = static_cast<int>(std::lround(seconds / dt));
  double worst = 0;
  for (int k = 1; k <= steps; ++k) {
    sim.Step(u);
    const double t = k * dt;
    for (int i = 0; i < 3; ++i) {
      const double m = p.mass(i, i), d = p.damping(i, i);
      worst = std::max(worst, std::abs(sim.state().pose(i) - StepPose(m, d, u(i), t)));
      if (integrator == Integrator::kExact) {
        worst = std::max(worst, std::abs(sim.state().velocity(i) - StepVelocity(m, d, u(i), t)));
      }
    }
  }
  EXPECT_NEAR(sim.time_s(), seconds, 1e-12);
  return worst;
}

TEST(Admittance, ExactStepResponseMatchesClosedForm) {
  // 20 N, -12 N, 1.5 N m over 2 s at 1 kHz: poses up to 0.5 m and 0.43 rad.
  EXPECT_LE(StepResponseError(Integrator::kExact, 1e-3, 2.0, Vector(20, -12, 1.5)), 1e-12);
  // The exactness does not depend on the step: ten steps of 0.1 s.
  EXPECT_LE(StepResponseError(Integrator::kExact, 0.1, 1.0, Vector(20, -12, 1.5)), 1e-12);
}

TEST(Admittance, SemiImplicitEulerIsFirstOrder) {
  const Vector u(20, -12, 1.5);
  const double e1 = StepResponseError(Integrator::kSemiImplicitEuler, 2e-3, 1.0, u);
  const double e2 = StepResponseError(Integrator::kSemiImplicitEuler, 1e-3, 1.0, u);
  const double e3 = StepResponseError(Integrator::kSemiImplicitEuler, 5e-4, 1.0, u);
  EXPECT_GT(e2, 1e-6);  // an approximation, visibly
  EXPECT_NEAR(e1 / e2, 2.0, 0.1);
  EXPECT_NEAR(e2 / e3, 2.0, 0.1);
}

TEST(Admittance, ZeroInputKeepsRestAndDecaysVelocity) {
  for (const auto integrator : {Integrator::kExact, Integrator::kSemiImplicitEuler}) {
    AdmittanceSimulator rest(AdmittanceParameters{.integrator = integrator},
                             {.pose = Vector(0.4, -1.0, 3.0)});
    for (int k = 0; k < 1000; ++k) rest.Step(Vector::Zero());
    EXPECT_EQ(rest.state().pose, Vector(0.4, -1.0, 3.0));
    EXPECT_EQ(rest.state().velocity, Vector::Zero());
  }
  // A moving admittance coasts to x0 + M/D v0 (the integral of v0 e^{-D t/M}).
  AdmittanceParameters p;
  AdmittanceSimulator coast(p, {.velocity = Vector(0.5, 0, -1)});
  for (int k = 0; k < 20000; ++k) coast.Step(Vector::Zero());
  EXPECT_NEAR(coast.state().pose(0), 0.5 * 15.0 / 80.0, 1e-12);
  EXPECT_NEAR(coast.state().pose(2), -1.0 * 0.3 / 7.0, 1e-12);
  EXPECT_LE(coast.state().velocity.cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Admittance, FullMatricesMatchTheRotatedDiagonalSystem) {
  // M = R diag R^T and D = R diag' R^T decouple in the rotated frame, where
  // the per-axis closed form holds for R^T u.
  const Matrix r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const Vector m(15, 9, 0.3), d(80, 40, 7);
  AdmittanceParameters p{.mass = r * m.asDiagonal() * r.transpose(),
                         .damping = r * d.asDiagonal() * r.transpose()};
  AdmittanceSimulator sim(p);
  const Vector u(10, 3, -0.5);
  const Vector u_rotated = r.transpose() * u;
  for (int k = 0; k < 500; ++k) sim.Step(u);
  Vector expected;
  for (int i = 0; i < 3; ++i) expected(i) = StepPose(m(i), d(i), u_rotated(i), 0.5);
  EXPECT_LE((sim.state().pose - r * expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(AssistiveLaw, PerfectPredictionGivesNoForce) {
  const AssistiveLaw law{.kp = Vector(5, 5, 1).asDiagonal()};
  const AdmittanceState now{.pose = Vector(1, 2, 0.3), .velocity = Vector(0.2, -0.1, 0.05)};
  EXPECT_EQ(law.RobotInput(now, now), Vector::Zero());
  EXPECT_EQ(law.TotalInput(Vector(3, 4, 0.5), now, now), Vector(3, 4, 0.5));
}

TEST(AssistiveLaw, PushesTowardsAPredictionAhead) {
  const AssistiveLaw law;  // the seed's Kp = 0, Kd = diag(30, 30, 0.1)
  const AdmittanceState now{.velocity = Vector(0.1, 0, 0)};
  const AdmittanceState ahead{.pose = Vector(0.3, 0.1, 0), .velocity = Vector(0.3, 0.1, 0.2)};
  const Vector u_r = law.RobotInput(ahead, now);
  EXPECT_NEAR(u_r(0), 30 * 0.2, 1e-12);
  EXPECT_NEAR(u_r(1), 30 * 0.1, 1e-12);
  EXPECT_NEAR(u_r(2), 0.1 * 0.2, 1e-12);
  EXPECT_GT(u_r.dot(ahead.velocity - now.velocity), 0);
  // Closing the loop with no human force: the unassisted admittance coasts to
  // a stop, the assisted one keeps moving along the prediction.
  AdmittanceSimulator robot(AdmittanceParameters{}, now), passive(AdmittanceParameters{}, now);
  for (int k = 0; k < 3000; ++k) {
    robot.Step(law.TotalInput(Vector::Zero(), ahead, robot.state()));
    passive.Step(Vector::Zero());
  }
  EXPECT_LT(passive.state().velocity(0), 1e-6);
  EXPECT_GT(robot.state().pose(0), passive.state().pose(0));
  // The steady state of eq. 3 + 4: D xd = Kd (xd_pred - xd), xd = 30/110 * 0.3.
  EXPECT_NEAR(robot.state().velocity(0), 30.0 / 110.0 * 0.3, 1e-6);
}

TEST(AdmittanceParameters, RefusesInvalidValues) {
  EXPECT_NO_THROW(AdmittanceParameters{}.Validate());
  auto refused = [](AdmittanceParameters p) {
    EXPECT_THROW(p.Validate(), InvalidArgument);
    EXPECT_THROW(AdmittanceSimulator{p}, InvalidArgument);
  };
  refused({.mass = Vector(15, 0, 0.3).asDiagonal()});
  refused({.mass = Vector(15, 15, -0.3).asDiagonal()});
  refused({.damping = Vector(80, 80, 0).asDiagonal()});
  refused({.damping = Vector(80, kNaN, 7).asDiagonal()});
  refused({.dt_s = 0});
  refused({.dt_s = -1e-3});
  refused({.dt_s = kNaN});
  refused({.dt_s = std::numeric_limits<double>::infinity()});
  refused({.dt_s = 2.0});
  AdmittanceParameters asymmetric;
  asymmetric.mass(0, 1) = 1;
  refused(asymmetric);
  AdmittanceParameters indefinite;  // symmetric, positive diagonal, one negative eigenvalue
  indefinite.mass(0, 1) = indefinite.mass(1, 0) = 20;
  refused(indefinite);
  // Euler diverges for dt >= 2 M/D: 2 * 0.3 / 7 = 0.0857 s on yaw.
  EXPECT_NO_THROW((AdmittanceParameters{.dt_s = 0.08}.Validate()));
  refused({.dt_s = 0.09, .integrator = Integrator::kSemiImplicitEuler});
  EXPECT_NO_THROW((
      AdmittanceParameters{.dt_s = 0.08, .integrator = Integrator::kSemiImplicitEuler}.Validate()));
}

TEST(AdmittanceSimulator, RefusesNonFiniteStateAndInput) {
  EXPECT_THROW((AdmittanceSimulator{AdmittanceParameters{}, {.pose = Vector(kNaN, 0, 0)}}),
               InvalidArgument);
  AdmittanceSimulator sim{AdmittanceParameters{}};
  EXPECT_THROW(sim.Step(Vector(0, std::numeric_limits<double>::infinity(), 0)), InvalidArgument);
  EXPECT_THROW(sim.Reset({.velocity = Vector(0, 0, kNaN)}), InvalidArgument);
  EXPECT_EQ(sim.state().pose, Vector::Zero());  // a refused call changes nothing
}

TEST(AssistiveLaw, RefusesInvalidGainsAndInputs) {
  EXPECT_NO_THROW(AssistiveLaw{}.Validate());
  EXPECT_THROW((AssistiveLaw{.kp = Vector(1, -1, 0).asDiagonal()}.Validate()), InvalidArgument);
  EXPECT_THROW((AssistiveLaw{.kd = Vector(kNaN, 1, 1).asDiagonal()}.Validate()), InvalidArgument);
  Matrix asymmetric = Matrix::Identity();
  asymmetric(2, 0) = 0.5;
  EXPECT_THROW((AssistiveLaw{.kd = asymmetric}.Validate()), InvalidArgument);
  const AssistiveLaw law;
  const AdmittanceState bad{.velocity = Vector(kNaN, 0, 0)};
  EXPECT_THROW(law.RobotInput(bad, {}), InvalidArgument);
  EXPECT_THROW(law.RobotInput({}, bad), InvalidArgument);
  EXPECT_THROW(law.TotalInput(Vector(kNaN, 0, 0), {}, {}), InvalidArgument);
}

}  // namespace
}  // namespace apprentice::assist
