// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/admittance.h"

#include <fmt/format.h>

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

// Relative asymmetry accepted in a mass, damping or gain matrix: round-off of
// a matrix built as R diag R^T, far below any physical asymmetry.
constexpr double kSymmetryTolerance = 1e-12;
// Longest control period accepted (s): the seed runs at 1 kHz; a period over
// a second is a unit mistake (milliseconds given as seconds), not a controller.
constexpr double kMaxDtS = 1.0;

bool Finite(const Matrix& m) { return m.allFinite(); }

// Validates that `m` is finite and symmetric and returns its smallest
// eigenvalue, for the caller's definiteness test.
double SmallestEigenvalue(const char* what, const Matrix& m) {
  if (!Finite(m)) {
    throw InvalidArgument(
        fmt::format("{}: expected a finite 3x3 matrix, found a NaN or infinity", what));
  }
  const double asymmetry = (m - m.transpose()).norm();
  if (asymmetry > kSymmetryTolerance * m.norm()) {
    throw InvalidArgument(fmt::format(
        "{}: expected a symmetric 3x3 matrix, found |M - M^T| = {:g} against |M| = {:g}", what,
        asymmetry, m.norm()));
  }
  return Eigen::SelfAdjointEigenSolver<Matrix>(m, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
}

void RequirePositiveDefinite(const char* what, const Matrix& m) {
  const double smallest = SmallestEigenvalue(what, m);
  if (!(smallest > 0)) {
    throw InvalidArgument(
        fmt::format("{}: expected a positive definite matrix (a positive diagonal), found smallest "
                    "eigenvalue {:g}",
                    what, smallest));
  }
}

void RequirePositiveSemiDefinite(const char* what, const Matrix& m) {
  const double smallest = SmallestEigenvalue(what, m);
  if (smallest < -kSymmetryTolerance * m.norm()) {
    throw InvalidArgument(fmt::format(
        "{}: expected a positive semi-definite matrix (a diagonal >= 0), found smallest "
        "eigenvalue {:g}",
        what, smallest));
  }
}

void RequireFinite(const char* what, const Vector& v) {
  if (!v.allFinite()) {
    throw InvalidArgument(fmt::format("{}: expected finite values, found ({:g}, {:g}, {:g})", what,
                                      v(0), v(1), v(2)));
  }
}

void RequireFinite(const char* what, const AdmittanceState& s) {
  RequireFinite(fmt::format("{} pose", what).c_str(), s.pose);
  RequireFinite(fmt::format("{} velocity", what).c_str(), s.velocity);
}

// Largest rate of velocity decay, the largest eigenvalue of M^-1 D: the
// generalized problem D v = lambda M v, whose eigenvalues are real and
// positive for symmetric positive definite M and D.
double FastestRate(const AdmittanceParameters& p) {
  return Eigen::GeneralizedSelfAdjointEigenSolver<Matrix>(p.damping, p.mass, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .maxCoeff();
}

}  // namespace

void AdmittanceParameters::Validate() const {
  RequirePositiveDefinite("admittance mass (kg, kg m^2)", mass);
  RequirePositiveDefinite("admittance damping (N s/m, N m s/rad)", damping);
  if (!std::isfinite(dt_s) || dt_s <= 0 || dt_s > kMaxDtS) {
    throw InvalidArgument(
        fmt::format("admittance dt_s: expected a finite control period in (0, {:g}] s, found {:g}",
                    kMaxDtS, dt_s));
  }
  if (integrator == Integrator::kSemiImplicitEuler) {
    // The velocity update v <- (I - dt M^-1 D) v diverges once an eigenvalue
    // of dt M^-1 D reaches 2.
    const double bound = 2.0 / FastestRate(*this);
    if (dt_s >= bound) {
      throw InvalidArgument(fmt::format(
          "admittance dt_s: semi-implicit Euler is unstable for dt >= 2 / lambda_max(M^-1 D) = "
          "{:g} s, found {:g} s (use the exact integrator)",
          bound, dt_s));
    }
  }
}

AdmittanceSimulator::AdmittanceSimulator(const AdmittanceParameters& params,
                                         const AdmittanceState& initial)
    : params_(params) {
  params_.Validate();
  Reset(initial);
  const Matrix m_inv = params_.mass.llt().solve(Matrix::Identity());
  const Matrix a = m_inv * params_.damping;  // xdd = -A xd + M^-1 u
  const double dt = params_.dt_s;
  if (params_.integrator == Integrator::kExact) {
    // State z = (x, xd), zd = F z + G u with F = [0 I; 0 -A], G = [0; M^-1].
    // For u held over the step, exp([F G; 0 0] dt) = [Phi Gamma; 0 I] gives
    // z(t + dt) = Phi z(t) + Gamma u (Van Loan's block exponential), with no
    // inverse of A, so it also holds for any positive definite M and D.
    Eigen::Matrix<double, 9, 9> block = Eigen::Matrix<double, 9, 9>::Zero();
    block.block<3, 3>(0, 3) = Matrix::Identity();
    block.block<3, 3>(3, 3) = -a;
    block.block<3, 3>(3, 6) = m_inv;
    const Eigen::Matrix<double, 9, 9> e = (block * dt).exp();
    transition_ = e.block<6, 6>(0, 0);
    input_ = e.block<6, 3>(0, 6);
  } else {
    // xd' = (I - dt A) xd + dt M^-1 u, then x' = x + dt xd'.
    const Matrix decay = Matrix::Identity() - dt * a;
    transition_.setZero();
    transition_.block<3, 3>(0, 0) = Matrix::Identity();
    transition_.block<3, 3>(0, 3) = dt * decay;
    transition_.block<3, 3>(3, 3) = decay;
    input_.block<3, 3>(0, 0) = dt * dt * m_inv;
    input_.block<3, 3>(3, 0) = dt * m_inv;
  }
}

void AdmittanceSimulator::Reset(const AdmittanceState& state) {
  RequireFinite("admittance state", state);
  state_ = state;
  steps_ = 0;
}

void AdmittanceSimulator::Step(const Vector& u) {
  RequireFinite("admittance input wrench", u);
  Eigen::Matrix<double, 6, 1> z;
  z << state_.pose, state_.velocity;
  const Eigen::Matrix<double, 6, 1> next = transition_ * z + input_ * u;
  state_.pose = next.head<3>();
  state_.velocity = next.tail<3>();
  ++steps_;
}

void AssistiveLaw::Validate() const {
  RequirePositiveSemiDefinite("assistive gain kp (N/m, N m/rad)", kp);
  RequirePositiveSemiDefinite("assistive gain kd (N s/m, N m s/rad)", kd);
}

Vector AssistiveLaw::RobotInput(const AdmittanceState& prediction,
                                const AdmittanceState& state) const {
  RequireFinite("assistive prediction", prediction);
  RequireFinite("assistive state", state);
  return kp * (prediction.pose - state.pose) + kd * (prediction.velocity - state.velocity);
}

Vector AssistiveLaw::TotalInput(const Vector& human, const AdmittanceState& prediction,
                                const AdmittanceState& state) const {
  RequireFinite("assistive human wrench", human);
  return human + RobotInput(prediction, state);
}

}  // namespace apprentice::assist
