// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Inverse kinematics of the 4-DOF arm (arm.h) with joint-angle constraints,
/// as seed 002 section 3.5 asks for ("one can extend the inverse kinematics
/// solution to encapsulate constraints on the joint angles", its ref. [8]):
///
/// - SolvePosition: reach a hand target. Damped least squares (DLS,
///   Wampler 1986; Nakamura and Hanafusa 1986) dtheta = J^T (J J^T + mu I)^-1 e
///   with an adaptive damping mu (Levenberg-Marquardt: divided by 3 after a
///   step that reduced the error, multiplied by 4 after one that did not), so
///   the steps stay bounded near the singular poses (straight elbow, gimbal
///   lock) and become Gauss-Newton steps, with quadratic convergence, away
///   from them. The redundant fourth degree of freedom (the elbow's swivel
///   about the shoulder-hand line) moves towards a preferred posture by a
///   step projected on the exact null space of the free joints' Jacobian
///   (Liegeois 1977), so it does not disturb the hand to first order.
/// - SolveWeighted: per frame, minimise
///   w_x |FK(theta) - x*|^2 + w_theta |theta - theta*|^2 within the limits:
///   the combination of a hand-path target and a joint-angle target weighted
///   by the w_i of seed 002 eqs. 5-6 (Calinon's group's reproduction with both
///   controllers at once). Levenberg-Marquardt on the stacked residual
///   [sqrt(w_x)(FK - x*); sqrt(w_theta)(theta - theta*)] with the residual's
///   second-order term in the 4x4 matrix (a damped Newton step: the analytic
///   second derivatives of arm.h JointAxes), solved by Eigen's LDLT; the
///   damping grows until the matrix is positive definite. Plain Gauss-Newton
///   converged linearly, and in thousands of iterations, where a small
///   w_theta holds the arm's redundant swivel against a large hand residual.
/// - SolvePositionPath / SolveWeightedPath: a trajectory, each frame warm-
///   started from the previous frame's solution (the first from `start`).
///
/// Joint limits, chosen: projection with an active set (projected
/// Levenberg-Marquardt, Bertsekas 1982; Kanzow et al. 2004). Each candidate
/// step is clamped into the box; a joint that sits on a bound and whose
/// descent direction points out of the box is held fixed (its Jacobian column
/// removed) for that iteration, so the other joints take the whole step. Why
/// this and not plain clamping: clamping alone spends the step of a blocked
/// joint and can stall short of the constrained optimum (the clamped step is
/// not a descent step); why not a weighted or penalty limit (a joint-limit
/// gradient in the null space): that only keeps joints away from limits
/// when the arm is redundant for the task, and never guarantees them. With
/// the active set the limits hold exactly at every iterate, and the fixed
/// points are the constrained problem's first-order (KKT) points. This is a
/// small box-constrained least-squares iteration on a 4x4 (or 3x3) system,
/// not a general optimiser.
///
/// Every function refuses non-finite inputs (InvalidArgument naming the frame
/// and the value), never returns NaN, and reports the iterations, the final
/// residual and whether it converged; a target out of reach (too far, or
/// behind a joint limit) ends at the reachable point closest to it that the
/// solver's starts lead to (src/kinematics/ik.cc: the given start with the
/// elbow set from the target's distance, then, when that fails, the start,
/// the preferred posture or joint target and nine fixed postures), with
/// converged = false.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "apprentice/kinematics/arm.h"

namespace apprentice::kinematics {

/// Options of every solver; Validate() checks them (the solvers call it).
struct IkOptions {
  /// Iterations at most per frame (1-100000).
  int max_iterations = 500;
  /// SolvePosition: the hand is at its target when |FK - x*| <= this (m,
  /// > 0 and finite).
  double position_tolerance_m = 1e-10;
  /// SolveWeighted: converged when the projected gradient of the cost,
  /// divided by max(w_x, w_theta), is at most this in every joint (> 0).
  double gradient_tolerance = 1e-12;
  /// Initial damping relative to the largest diagonal entry of J^T J
  /// (Levenberg-Marquardt's tau, Nielsen 1999): in (0, 1e6].
  double initial_damping = 1e-3;
  /// SolvePosition: the fraction (0 ... 1) of the null-space step towards the
  /// preferred posture taken per iteration; 0 = no posture task (minimum-norm
  /// steps from `start`).
  double posture_gain = 0.5;
  /// The null-space posture task has converged when its step is at most this
  /// in every joint (rad, > 0).
  double posture_tolerance_rad = 1e-9;
  /// SolvePosition's preferred posture; absent = the middle of the joint
  /// limits (the classic joint-limit-avoidance choice). Must be finite.
  std::optional<JointVector> preferred;

  /// @throws InvalidArgument naming the member and its range.
  void Validate() const;
};

/// The result of one frame.
struct IkResult {
  JointVector joints = JointVector::Zero();  ///< Within the limits, finite.
  int iterations = 0;
  /// |FK(joints) - x*| (m): for SolveWeighted too (the hand's distance from
  /// its target, whatever the weights).
  double residual = 0;
  /// SolveWeighted: the cost w_x |FK - x*|^2 + w_theta |theta - theta*|^2.
  double cost = 0;
  /// SolvePosition: the target was reached within position_tolerance_m (and
  /// the posture task settled or could not improve); SolveWeighted: the
  /// first-order condition holds within gradient_tolerance.
  bool converged = false;
};

/// Reach `target` (shoulder frame, m) from `start` (clamped into the limits
/// first). @throws InvalidArgument for invalid arm or options, or a
/// non-finite target or start.
IkResult SolvePosition(const ArmParameters& arm, const Eigen::Vector3d& target,
                       const JointVector& start, const IkOptions& options = {});

/// The weights of SolveWeighted: finite, >= 0, not both 0.
struct IkWeights {
  double hand = 1.0;    ///< w_x (per m^2)
  double joints = 0.0;  ///< w_theta (per rad^2)
};

/// Minimise w_x |FK(theta) - hand_target|^2 + w_theta |theta - joint_target|^2
/// over theta within the limits, from `start` (clamped first). w_x = 0 gives
/// joint_target clamped into the limits; w_theta = 0 reaches hand_target
/// when it is reachable. @throws InvalidArgument for invalid arm, options or
/// weights, or non-finite targets or start.
IkResult SolveWeighted(const ArmParameters& arm, const Eigen::Vector3d& hand_target,
                       const JointVector& joint_target, const IkWeights& weights,
                       const JointVector& start, const IkOptions& options = {});

/// SolvePosition for each row of `hand_targets` (T x 3), warm-started from
/// the previous frame's joints (the first frame from `start`).
/// @throws InvalidArgument as SolvePosition, naming the frame.
std::vector<IkResult> SolvePositionPath(const ArmParameters& arm,
                                        const Eigen::Ref<const Eigen::MatrixXd>& hand_targets,
                                        const JointVector& start, const IkOptions& options = {});

/// SolveWeighted for each frame: row t of `hand_targets` (T x 3) and of
/// `joint_targets` (T x 4, rad), warm-started from the previous frame.
/// @throws InvalidArgument as SolveWeighted, naming the frame, or when the
/// row counts differ.
std::vector<IkResult> SolveWeightedPath(const ArmParameters& arm,
                                        const Eigen::Ref<const Eigen::MatrixXd>& hand_targets,
                                        const Eigen::Ref<const Eigen::MatrixXd>& joint_targets,
                                        const IkWeights& weights, const JointVector& start,
                                        const IkOptions& options = {});

}  // namespace apprentice::kinematics
