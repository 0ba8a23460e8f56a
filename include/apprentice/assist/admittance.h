// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 section VI.B: the admittance law (eq. 3) M_r xdd + D_r xd = u that
/// renders the robot as a virtual mass on viscous friction, driven by the
/// wrench u at its contact point, and the assistive impedance law (eq. 4)
/// u_r = Kp (x_pred - x) + Kd (xd_pred - xd) that turns the predicted motion
/// into a virtual force, so the total input is u = u_h + u_r.
///
/// Coordinates (docs/assist.md): the planar object pose in inertial
/// coordinates, x = (x, y, yaw): x and y in metres, yaw in radians, measured
/// counter-clockwise about the vertical axis and unwrapped (continuous, not
/// reduced to (-pi, pi]: the admittance integrates it like any coordinate).
/// Wrenches are (F_x N, F_y N, torque N m); M in kg, kg m^2; D in N s/m,
/// N m s/rad; Kp in N/m, N m/rad; Kd like D.
///
/// @code
///   assist::AdmittanceParameters params;  // the seed's M_r, D_r at 1 kHz
///   assist::AdmittanceSimulator robot(params);
///   assist::AssistiveLaw law;             // the seed's Kp = 0, Kd
///   for (...) robot.Step(law.TotalInput(u_h, prediction, robot.state()));
/// @endcode

#include <Eigen/Core>

namespace apprentice::assist {

/// (x m, y m, yaw rad), or a velocity, or a wrench (N, N, N m), in that order.
using Vector = Eigen::Vector3d;
/// A 3x3 matrix over (x, y, yaw): mass, damping or a gain.
using Matrix = Eigen::Matrix3d;

/// How AdmittanceSimulator::Step integrates eq. 3 over one step.
enum class Integrator {
  /// Exact for an input held constant over the step (zero-order hold): the
  /// discrete transition of the linear system from the matrix exponential.
  kExact,
  /// Semi-implicit (symplectic) Euler: the velocity first, then the pose from
  /// the new velocity. First order in dt; kept for comparison.
  kSemiImplicitEuler,
};

/// The pose and velocity of the rendered admittance (or of a prediction).
struct AdmittanceState {
  Vector pose = Vector::Zero();      ///< (x m, y m, yaw rad)
  Vector velocity = Vector::Zero();  ///< (m/s, m/s, rad/s)
};

/// The admittance: virtual mass M_r and damping D_r, full 3x3 or diagonal,
/// and the control period. Defaults: the seed's section VII.B gains,
/// M_r = diag(15 kg, 15 kg, 0.3 kg m^2), D_r = diag(80 N s/m, 80 N s/m,
/// 7 N m s/rad), and 1 kHz control (dt = 1 ms).
struct AdmittanceParameters {
  Matrix mass = Vector(15.0, 15.0, 0.3).asDiagonal();
  Matrix damping = Vector(80.0, 80.0, 7.0).asDiagonal();
  double dt_s = 1e-3;
  Integrator integrator = Integrator::kExact;

  /// @throws InvalidArgument naming the member: M or D not finite, not
  /// symmetric (to 1e-12 relative) or not positive definite; dt not finite
  /// or not in (0, 1] s; with semi-implicit Euler, dt at or beyond its
  /// stability bound 2 / lambda_max(M^-1 D).
  void Validate() const;
};

/// Integrates eq. 3 step by step from a state. Both integrators are linear
/// maps (pose, velocity) -> (pose, velocity) plus a term in u, computed once
/// at construction, so a step costs two small matrix products.
class AdmittanceSimulator {
 public:
  /// @throws InvalidArgument if the parameters fail Validate or the initial
  /// state is not finite.
  explicit AdmittanceSimulator(const AdmittanceParameters& params,
                               const AdmittanceState& initial = {});

  /// Advances by one period dt with the total input u (u_h + u_r) held
  /// constant over the step. @throws InvalidArgument if u is not finite.
  void Step(const Vector& u);

  /// Replaces the state and sets the time back to 0. @throws InvalidArgument
  /// if it is not finite.
  void Reset(const AdmittanceState& state);

  const AdmittanceState& state() const { return state_; }
  /// Steps taken times dt, in seconds.
  double time_s() const { return static_cast<double>(steps_) * params_.dt_s; }
  const AdmittanceParameters& parameters() const { return params_; }

 private:
  AdmittanceParameters params_;
  AdmittanceState state_;
  long long steps_ = 0;
  Eigen::Matrix<double, 6, 6> transition_;  // (pose, velocity) -> next
  Eigen::Matrix<double, 6, 3> input_;       // u -> next (pose, velocity)
};

/// The assistive impedance law (eq. 4). Defaults: the seed's section VII.B
/// gains, Kp = 0 (drift-free with respect to the odometry) and
/// Kd = diag(30 N s/m, 30 N s/m, 0.1 N m s/rad).
struct AssistiveLaw {
  Matrix kp = Matrix::Zero();
  Matrix kd = Vector(30.0, 30.0, 0.1).asDiagonal();

  /// @throws InvalidArgument naming the gain: not finite, not symmetric (to
  /// 1e-12 relative) or not positive semi-definite.
  void Validate() const;

  /// u_r = Kp (x_pred - x) + Kd (xd_pred - xd). No yaw wrapping: the poses are
  /// unwrapped. @throws InvalidArgument if an input is not finite.
  Vector RobotInput(const AdmittanceState& prediction, const AdmittanceState& state) const;

  /// u = u_h + u_r, the input of the admittance. @throws InvalidArgument if
  /// an input is not finite.
  Vector TotalInput(const Vector& human, const AdmittanceState& prediction,
                    const AdmittanceState& state) const;
};

}  // namespace apprentice::assist
