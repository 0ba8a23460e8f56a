// SPDX-License-Identifier: Apache-2.0
// Inverse kinematics of the seed-002 arm with joint limits: damped least
// squares with an adaptive damping and an active set (SolvePosition), and the
// weighted hand + joint target of seed 002 section 3.5 (SolveWeighted). Why
// these choices: ik.h.
#include "apprentice/kinematics/ik.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "apprentice/core/error.h"

namespace apprentice::kinematics {

namespace {

constexpr int kMaxIterations = 100000;
constexpr double kMaxInitialDamping = 1e6;
// The damping stays within these multiples of its starting scale: below, a
// step is a Gauss-Newton step to rounding; above, no step moves the joints
// any more (the iteration has stalled at a constrained optimum).
constexpr double kMinDamping = 1e-20;
constexpr double kMaxDampingFactor = 1e16;
// A singular value below this fraction of the largest is treated as zero in
// the null-space projector (the rank of J at a singular pose).
constexpr double kRankTolerance = 1e-9;
// Steps below this (rad, every joint) compare costs through their gradients.
constexpr double kSmallStep = 1e-4;

std::string Where(int frame) { return frame < 0 ? "" : fmt::format(" (frame {})", frame); }

template <typename Vector>
void CheckFinite(const Vector& v, std::string_view what, int frame) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) {
      throw InvalidArgument(
          fmt::format("inverse kinematics: {}{}: expected finite values, found {} "
                      "at component {}",
                      what, Where(frame), v(i), i));
    }
  }
}

// Joints held fixed this iteration: on a bound, with the descent direction
// `descent` pointing out of the box.
using Mask = Eigen::Array<bool, kArmJoints, 1>;
Mask Blocked(const ArmParameters& arm, const JointVector& theta, const JointVector& descent) {
  Mask m;
  for (int i = 0; i < kArmJoints; ++i) {
    m(i) = (theta(i) <= arm.lower_rad(i) && descent(i) < 0) ||
           (theta(i) >= arm.upper_rad(i) && descent(i) > 0);
  }
  return m;
}

ArmJacobian Free(ArmJacobian j, const Mask& blocked) {
  for (int i = 0; i < kArmJoints; ++i) {
    if (blocked(i)) j.col(i).setZero();
  }
  return j;
}

// The DLS step J^T (J J^T + mu I)^-1 e (a 3x3 SPD system for mu > 0).
JointVector DampedStep(const ArmJacobian& j, const Eigen::Vector3d& e, double mu) {
  const Eigen::Matrix3d a = j * j.transpose() + mu * Eigen::Matrix3d::Identity();
  return j.transpose() * a.ldlt().solve(e);
}

// The orthogonal projector on the null space of j: I - J^+ J from the SVD,
// singular values below kRankTolerance x the largest counting as zero.
Eigen::Matrix4d NullProjector(const ArmJacobian& j) {
  Eigen::JacobiSVD<ArmJacobian> svd(j, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  Eigen::Matrix4d p = Eigen::Matrix4d::Identity();
  const double cut = kRankTolerance * std::max(s(0), std::numeric_limits<double>::min());
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (s(k) > cut) p -= svd.matrixV().col(k) * svd.matrixV().col(k).transpose();
  }
  return p;
}

double StartDamping(double tau, double largest_diagonal) {
  return std::max(tau * largest_diagonal, kMinDamping);
}

bool AllFinite(const JointVector& v) { return v.allFinite(); }

IkResult PositionAttempt(const ArmParameters& arm, const Eigen::Vector3d& target,
                         const JointVector& start, const IkOptions& o,
                         const JointVector& preferred) {
  IkResult r;
  JointVector theta = arm.Clamp(start);
  Eigen::Vector3d e = target - HandPosition(arm, theta);
  double err = e.norm();
  const ArmJacobian j0 = HandJacobian(arm, theta);
  double scale = (j0.transpose() * j0).diagonal().maxCoeff();
  if (!(scale > 0)) scale = arm.upper_arm_m * arm.upper_arm_m;
  double mu = StartDamping(o.initial_damping, scale);
  const double mu_max = kMaxDampingFactor * scale;
  bool settled = false;
  for (; r.iterations < o.max_iterations; ++r.iterations) {
    const ArmJacobian j = HandJacobian(arm, theta);
    const bool reached = err <= o.position_tolerance_m;
    // The descent direction of |e|^2 is +J^T e; once reached, the posture's.
    JointVector descent = j.transpose() * e;
    if (reached) descent = preferred - theta;
    const Mask blocked = Blocked(arm, theta, descent);
    const ArmJacobian jf = Free(j, blocked);
    const JointVector primary = DampedStep(jf, e, mu);
    JointVector posture = JointVector::Zero();
    if (o.posture_gain > 0) {
      posture = o.posture_gain * (NullProjector(jf) * (preferred - theta));
      for (int i = 0; i < kArmJoints; ++i) {
        if (blocked(i)) posture(i) = 0;
      }
    }
    if (reached && posture.cwiseAbs().maxCoeff() <= o.posture_tolerance_rad) {
      settled = true;
      break;
    }
    // The full step, then with less of the posture task, then none.
    bool accepted = false;
    for (const double share : {1.0, 0.25, 0.0}) {
      const JointVector candidate = arm.Clamp(theta + primary + share * posture);
      if (!AllFinite(candidate)) continue;
      const Eigen::Vector3d ec = target - HandPosition(arm, candidate);
      const double ce = ec.norm();
      const bool better = reached ? ce <= o.position_tolerance_m : ce < err;
      if (!better) continue;
      if (reached && share == 0.0) break;  // nothing left to improve
      accepted = (candidate - theta).cwiseAbs().maxCoeff() > 0;
      theta = candidate;
      e = ec;
      err = ce;
      break;
    }
    if (accepted) {
      mu = std::max(mu / 3.0, kMinDamping);
    } else if (reached) {
      settled = true;  // the posture cannot improve without losing the target
      break;
    } else {
      mu *= 4.0;
      if (mu > mu_max) break;  // stalled: a (constrained) closest point
    }
  }
  r.joints = theta;
  r.residual = err;
  r.converged = err <= o.position_tolerance_m && (settled || o.posture_gain == 0);
  return r;
}

struct Weighted {
  const ArmParameters& arm;
  const Eigen::Vector3d& x;
  const JointVector& q;
  double wx, wq;

  double Cost(const JointVector& theta) const {
    return wx * (HandPosition(arm, theta) - x).squaredNorm() + wq * (theta - q).squaredNorm();
  }
  // Half the gradient g = w_x J^T r + w_theta (theta - q), r = FK - x, and
  // half the Hessian: w_x (J^T J + sum_k r_k d^2 FK_k) + w_theta I, the
  // second derivatives a_i x J_j (i <= j) of arm.h. The residual term makes
  // these Newton steps: Gauss-Newton alone converges only linearly, and
  // slowly, where a redundant arm's null space is held by a small w_theta
  // against a large residual.
  void Linearise(const JointVector& theta, JointVector& g, Eigen::Matrix4d& h) const {
    const ArmJacobian j = HandJacobian(arm, theta);
    const ArmJacobian a = JointAxes(theta);
    const Eigen::Vector3d r = HandPosition(arm, theta) - x;
    g = wx * j.transpose() * r + wq * (theta - q);
    Eigen::Matrix4d second;
    for (int i = 0; i < kArmJoints; ++i) {
      for (int k = i; k < kArmJoints; ++k) {
        second(i, k) = second(k, i) = r.dot(a.col(i).cross(j.col(k)));
      }
    }
    h = wx * (j.transpose() * j + second) + wq * Eigen::Matrix4d::Identity();
  }
  // Cost(b) - Cost(a). For a small step, from the gradients at both ends
  // (the trapezoid rule, exact to the cube of the step): subtracting the
  // two costs, or even their residuals, loses the change to rounding once
  // it is below about 1e-17 of the cost, long before the gradient is small.
  double Change(const JointVector& a, const JointVector& ga, const JointVector& b,
                const JointVector& gb) const {
    if ((b - a).cwiseAbs().maxCoeff() < kSmallStep) return (ga + gb).dot(b - a);
    const Eigen::Vector3d pa = HandPosition(arm, a), pb = HandPosition(arm, b);
    return wx * (pb - pa).dot(pb + pa - 2 * x) + wq * (b - a).dot(b + a - 2 * q);
  }
  // max |P(theta - g) - theta| / max(wx, wq): the first-order condition.
  double ProjectedGradient(const JointVector& theta, const JointVector& g) const {
    return (arm.Clamp(theta - g) - theta).cwiseAbs().maxCoeff() / std::max(wx, wq);
  }
};

IkResult WeightedAttempt(const ArmParameters& arm, const Eigen::Vector3d& x, const JointVector& q,
                         const IkWeights& w, const JointVector& start, const IkOptions& o) {
  const Weighted f{arm, x, q, w.hand, w.joints};
  IkResult r;
  JointVector theta = arm.Clamp(start);
  JointVector g;
  Eigen::Matrix4d h;
  f.Linearise(theta, g, h);
  double scale = h.diagonal().cwiseAbs().maxCoeff();
  if (!(scale > 0)) scale = 1.0;
  double mu = StartDamping(o.initial_damping, scale);
  const double mu_max = kMaxDampingFactor * scale;
  for (; r.iterations < o.max_iterations; ++r.iterations) {
    if (f.ProjectedGradient(theta, g) <= o.gradient_tolerance) {
      r.converged = true;
      break;
    }
    const Mask blocked = Blocked(arm, theta, -g);
    Eigen::Matrix4d a = h + mu * Eigen::Matrix4d::Identity();
    JointVector b = -g;
    for (int i = 0; i < kArmJoints; ++i) {
      if (!blocked(i)) continue;
      a.row(i).setZero();
      a.col(i).setZero();
      a(i, i) = 1.0;
      b(i) = 0.0;
    }
    // The Hessian may be indefinite away from a minimum: more damping until
    // the system is positive definite (a trust region in effect).
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(a);
    const bool definite = ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0).all();
    const JointVector candidate = definite ? JointVector(arm.Clamp(theta + ldlt.solve(b))) : theta;
    JointVector gc;
    Eigen::Matrix4d hc;
    bool accepted = false;
    if (definite && AllFinite(candidate)) {
      f.Linearise(candidate, gc, hc);
      accepted = f.Change(theta, g, candidate, gc) < 0;
    }
    if (accepted) {
      theta = candidate;
      g = gc;
      h = hc;
      mu = std::max(mu / 3.0, kMinDamping);
    } else {
      mu *= 4.0;
      if (mu > mu_max) {
        // No step lowers the cost any more: a minimum to rounding.
        r.converged = f.ProjectedGradient(theta, g) <= o.gradient_tolerance;
        break;
      }
    }
  }
  r.joints = theta;
  r.cost = f.Cost(theta);
  r.residual = (HandPosition(arm, theta) - x).norm();
  return r;
}

// The starts of one solve. First the given start with the elbow angle that
// puts the hand at the target's distance from the shoulder (the law of
// cosines, |x|^2 = l1^2 + l2^2 + 2 l1 l2 cos theta_4, clamped into the
// limits): the elbow is the only joint that changes that distance, and a
// straight elbow on its limit is a saddle that first-order steps cannot leave
// (the hand cannot move towards the shoulder to first order). Then the start
// as given, the preferred posture (SolveWeighted: the joint target) and nine
// fixed postures (flexion 0, 90, 150 deg x abduction 0, 60, 150 deg) with the
// same elbow: the shoulder's limits leave local minima that a warm start can
// fall into (without the abducted ones, 10 in 20000 random reachable targets
// behind the body, reached with the arm raised sideways overhead, were
// missed). SolvePosition stops at the first start that reaches the target
// (else keeps the smallest residual); SolveWeighted, whose stationary points
// all count as converged, runs them all and keeps the lowest cost (the
// earliest on a tie, so a warm start wins when it is as good).
JointVector WithElbowFor(const ArmParameters& arm, const Eigen::Vector3d& target, JointVector q) {
  const double l1 = arm.upper_arm_m, l2 = arm.forearm_m;
  const double c = (target.squaredNorm() - l1 * l1 - l2 * l2) / (2 * l1 * l2);
  q(3) = std::acos(std::clamp(c, -1.0, 1.0));
  return arm.Clamp(q);
}

std::vector<JointVector> Restarts(const ArmParameters& arm, const Eigen::Vector3d& target,
                                  const JointVector& start, const JointVector& preferred) {
  std::vector<JointVector> out{arm.Clamp(start), WithElbowFor(arm, target, preferred)};
  for (const double flexion : {0.0, 90.0, 150.0}) {
    for (const double abduction : {0.0, 60.0, 150.0}) {
      out.push_back(
          WithElbowFor(arm, target, JointVector(Radians(flexion), Radians(abduction), 0, 0)));
    }
  }
  return out;
}

// Runs `attempt` from the starts above; `better(a, b)` says a beats b.
template <typename Attempt, typename Better>
IkResult BestOf(const ArmParameters& arm, const Eigen::Vector3d& target, const JointVector& start,
                const JointVector& preferred, bool stop_when_converged, Attempt&& attempt,
                Better&& better) {
  IkResult best = attempt(WithElbowFor(arm, target, start));
  if (best.converged && stop_when_converged) return best;
  int iterations = best.iterations;
  for (const JointVector& s : Restarts(arm, target, start, preferred)) {
    const IkResult r = attempt(s);
    iterations += r.iterations;
    if (stop_when_converged
            ? (r.converged && !best.converged) || (r.converged == best.converged && better(r, best))
            : better(r, best)) {
      best = r;
    }
    if (best.converged && stop_when_converged) break;
  }
  best.iterations = iterations;
  return best;
}

IkResult Position(const ArmParameters& arm, const Eigen::Vector3d& target, const JointVector& start,
                  const IkOptions& o, const JointVector& preferred) {
  return BestOf(
      arm, target, start, preferred, true,
      [&](const JointVector& s) { return PositionAttempt(arm, target, s, o, preferred); },
      [](const IkResult& a, const IkResult& b) { return a.residual < b.residual; });
}

IkResult WeightedSolve(const ArmParameters& arm, const Eigen::Vector3d& x, const JointVector& q,
                       const IkWeights& w, const JointVector& start, const IkOptions& o) {
  return BestOf(
      arm, x, start, q, false,
      [&](const JointVector& s) { return WeightedAttempt(arm, x, q, w, s, o); },
      [](const IkResult& a, const IkResult& b) { return a.cost < b.cost; });
}

void CheckWeights(const IkWeights& w) {
  for (const auto& [name, v] : {std::pair{"hand", w.hand}, {"joints", w.joints}}) {
    if (!std::isfinite(v) || v < 0) {
      throw InvalidArgument(fmt::format(
          "inverse kinematics weight {}: expected a finite number >= 0, found {}", name, v));
    }
  }
  if (w.hand == 0 && w.joints == 0) {
    throw InvalidArgument(
        "inverse kinematics weights: expected a hand or a joint weight above 0, found both 0");
  }
}

JointVector Preferred(const ArmParameters& arm, const IkOptions& o) {
  return o.preferred ? *o.preferred : JointVector(0.5 * (arm.lower_rad + arm.upper_rad));
}

void CheckPath(const Eigen::Ref<const Eigen::MatrixXd>& m, Eigen::Index columns,
               std::string_view what) {
  if (m.cols() != columns) {
    throw InvalidArgument(fmt::format("inverse kinematics: {}: expected {} columns, found {}", what,
                                      columns, m.cols()));
  }
}

}  // namespace

void IkOptions::Validate() const {
  if (max_iterations < 1 || max_iterations > kMaxIterations) {
    throw InvalidArgument(
        fmt::format("inverse kinematics max_iterations: expected 1 to {}, found {}", kMaxIterations,
                    max_iterations));
  }
  auto positive = [](std::string_view name, double v) {
    if (!std::isfinite(v) || v <= 0) {
      throw InvalidArgument(
          fmt::format("inverse kinematics {}: expected a finite number > 0, found {}", name, v));
    }
  };
  positive("position_tolerance_m", position_tolerance_m);
  positive("gradient_tolerance", gradient_tolerance);
  positive("posture_tolerance_rad", posture_tolerance_rad);
  if (!std::isfinite(initial_damping) || initial_damping <= 0 ||
      initial_damping > kMaxInitialDamping) {
    throw InvalidArgument(
        fmt::format("inverse kinematics initial_damping: expected a number in (0, {}], found {}",
                    kMaxInitialDamping, initial_damping));
  }
  if (!std::isfinite(posture_gain) || posture_gain < 0 || posture_gain > 1) {
    throw InvalidArgument(fmt::format(
        "inverse kinematics posture_gain: expected a number in [0, 1], found {}", posture_gain));
  }
  if (preferred) CheckFinite(*preferred, "preferred posture", -1);
}

IkResult SolvePosition(const ArmParameters& arm, const Eigen::Vector3d& target,
                       const JointVector& start, const IkOptions& options) {
  arm.Validate();
  options.Validate();
  CheckFinite(target, "hand target", -1);
  CheckFinite(start, "start joints", -1);
  return Position(arm, target, start, options, Preferred(arm, options));
}

IkResult SolveWeighted(const ArmParameters& arm, const Eigen::Vector3d& hand_target,
                       const JointVector& joint_target, const IkWeights& weights,
                       const JointVector& start, const IkOptions& options) {
  arm.Validate();
  options.Validate();
  CheckWeights(weights);
  CheckFinite(hand_target, "hand target", -1);
  CheckFinite(joint_target, "joint target", -1);
  CheckFinite(start, "start joints", -1);
  return WeightedSolve(arm, hand_target, joint_target, weights, start, options);
}

std::vector<IkResult> SolvePositionPath(const ArmParameters& arm,
                                        const Eigen::Ref<const Eigen::MatrixXd>& hand_targets,
                                        const JointVector& start, const IkOptions& options) {
  arm.Validate();
  options.Validate();
  CheckPath(hand_targets, 3, "hand targets");
  CheckFinite(start, "start joints", -1);
  const JointVector preferred = Preferred(arm, options);
  std::vector<IkResult> out;
  out.reserve(static_cast<size_t>(hand_targets.rows()));
  JointVector theta = start;
  for (Eigen::Index t = 0; t < hand_targets.rows(); ++t) {
    const Eigen::Vector3d x = hand_targets.row(t).transpose();
    CheckFinite(x, "hand target", static_cast<int>(t));
    out.push_back(Position(arm, x, theta, options, preferred));
    theta = out.back().joints;
  }
  return out;
}

std::vector<IkResult> SolveWeightedPath(const ArmParameters& arm,
                                        const Eigen::Ref<const Eigen::MatrixXd>& hand_targets,
                                        const Eigen::Ref<const Eigen::MatrixXd>& joint_targets,
                                        const IkWeights& weights, const JointVector& start,
                                        const IkOptions& options) {
  arm.Validate();
  options.Validate();
  CheckWeights(weights);
  CheckPath(hand_targets, 3, "hand targets");
  CheckPath(joint_targets, kArmJoints, "joint targets");
  if (hand_targets.rows() != joint_targets.rows()) {
    throw InvalidArgument(fmt::format(
        "inverse kinematics: expected as many joint targets as hand targets ({}), found {}",
        hand_targets.rows(), joint_targets.rows()));
  }
  CheckFinite(start, "start joints", -1);
  std::vector<IkResult> out;
  out.reserve(static_cast<size_t>(hand_targets.rows()));
  JointVector theta = start;
  for (Eigen::Index t = 0; t < hand_targets.rows(); ++t) {
    const Eigen::Vector3d x = hand_targets.row(t).transpose();
    const JointVector q = joint_targets.row(t).transpose();
    CheckFinite(x, "hand target", static_cast<int>(t));
    CheckFinite(q, "joint target", static_cast<int>(t));
    out.push_back(WeightedSolve(arm, x, q, weights, theta, options));
    theta = out.back().joints;
  }
  return out;
}

}  // namespace apprentice::kinematics
