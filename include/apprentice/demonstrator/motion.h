// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Kinematics of the demonstrator's hand, all as functions of time:
/// minimum-jerk point-to-point moves (Flash & Hogan 1985) of the wrist
/// position, optionally through a via point, with the orientation slerped on
/// the same minimum-jerk phase; holds; and additive oscillations (wrist roll
/// of a screwdriver, hammer strikes, finger rolls).
///
/// Frames and conventions: positions in the workbench frame (metres, z up);
/// orientations are unit quaternions hand -> world, Eigen's (w, x, y, z); the
/// hand frame is x = roll axis (forearm -> middle finger), y = pitch axis
/// (thumb side), z = yaw axis (out of the back of the hand).
///
/// A track is built by appending moves and holds in time order, then
/// evaluated at any time (before the first key it holds its first value,
/// after the last key its last value).
///
/// @code
///   PoseTrack wrist(Pose{start, q0});
///   wrist.MoveTo(Pose{goal, q1}, 0.8, via);  // 0.8 s minimum-jerk reach
///   wrist.Hold(0.2);
///   Pose p = wrist.At(0.4);                  // at the via point (phase 0.5)
/// @endcode

#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apprentice/demonstrator/config.h"

namespace apprentice::demonstrator {

/// Minimum-jerk phase s(tau) = 10tau^3 - 15tau^4 + 6tau^5 of normalised time tau  in  [0, 1]
/// (0 before, 1 after): the position profile that minimises the integrated
/// squared jerk between two rests (Flash & Hogan 1985).
double MinimumJerk(double tau);
/// ds/dtau = 30tau^2 - 60tau^3 + 30tau^4 (0 outside [0, 1]); the peak, at tau = 1/2, is 1.875.
double MinimumJerkVelocity(double tau);
/// d^2s/dtau^2 = 60tau - 180tau^2 + 120tau^3 (0 outside [0, 1]).
double MinimumJerkAcceleration(double tau);

/// The duration of a reach over `distance` metres: base_s + per_m_s*distance
/// (a Fitts-like law), lengthened so the minimum-jerk peak speed
/// 1.875*distance / T stays <= max_speed_m_s. Before subject and trial scaling.
double ReachDuration(double distance, const ReachConfig& reach);

/// A rotation from roll-pitch-yaw in degrees: R = Rz(yaw)*Ry(pitch)*Rx(roll).
Eigen::Quaterniond FromRpyDeg(const Vec3& rpy_deg);
/// The rotation of `angle_rad` about the unit `axis`.
Eigen::Quaterniond AxisAngle(const Eigen::Vector3d& axis, double angle_rad);

/// A wrist pose.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

/// A scalar of time: minimum-jerk transitions between keys, plus additive
/// terms. The *base* is the keyed part, the *offset* the sum of the terms.
class ScalarTrack {
 public:
  explicit ScalarTrack(double value = 0.0, double start_time = 0.0);

  /// Minimum-jerk transition from the last value to `target` over `duration`
  /// seconds (0 = a step). @pre duration >= 0.
  void MoveTo(double target, double duration);
  /// Keeps the last value for `duration` seconds.
  void Hold(double duration);
  /// Holds until `time` (nothing when the track already ends later).
  void HoldUntil(double time);
  /// Adds f(t - t0) for t0 <= t <= t1 (f should be 0 at both ends for a
  /// continuous track, unless a jump is meant, as at an impact).
  void AddTerm(double t0, double t1, std::function<double(double)> f);

  double end_time() const { return keys_.back().t; }
  double last_value() const { return keys_.back().v; }
  double Base(double t) const;
  double Offset(double t) const;
  double operator()(double t) const { return Base(t) + Offset(t); }

 private:
  struct Key {
    double t;
    double v;
  };
  struct Term {
    double t0, t1;
    std::function<double(double)> f;
  };
  std::vector<Key> keys_;
  std::vector<Term> terms_;
};

/// The wrist pose over time: minimum-jerk moves (straight, or a quadratic
/// Bezier curve through a via point reached at phase 1/2), orientation by slerp
/// on the same phase, plus additive position offsets (workbench frame) and
/// rotation offsets about fixed hand-frame axes (q = q_base * Pi exp(theta_k a_k)).
class PoseTrack {
 public:
  explicit PoseTrack(Pose start = {}, double start_time = 0.0);

  /// Minimum-jerk move from the last pose to `target` over `duration` s.
  /// With `via`, the path passes `via` at the move's temporal midpoint.
  void MoveTo(const Pose& target, double duration,
              const std::optional<Eigen::Vector3d>& via = std::nullopt);
  void Hold(double duration);
  void HoldUntil(double time);
  /// Adds f(t - t0) to the position for t0 <= t <= t1.
  void AddPositionTerm(double t0, double t1, std::function<Eigen::Vector3d(double)> f);
  /// Rotates by f(t - t0) radians about the unit hand-frame `axis`.
  void AddRotationTerm(double t0, double t1, const Eigen::Vector3d& axis,
                       std::function<double(double)> f);

  double end_time() const { return keys_.back().t; }
  const Pose& last_pose() const { return keys_.back().pose; }
  /// The keyed pose (no terms).
  Pose Base(double t) const;
  /// The pose with every term.
  Pose At(double t) const;

 private:
  struct Key {
    double t;
    Pose pose;
    std::optional<Eigen::Vector3d> control;  // Bezier control point of the move ending here
  };
  struct PositionTerm {
    double t0, t1;
    std::function<Eigen::Vector3d(double)> f;
  };
  struct RotationTerm {
    double t0, t1;
    Eigen::Vector3d axis;
    std::function<double(double)> f;
  };
  std::vector<Key> keys_;
  std::vector<PositionTerm> position_terms_;
  std::vector<RotationTerm> rotation_terms_;
};

/// sin(2pi t / period + phase) under an envelope that rises over `ramp_s` with
/// the minimum-jerk profile, stays 1, and falls over the last `ramp_s`: 0 (and
/// flat) at t = 0 and t = duration, 0 outside [0, duration].
double RampedSine(double t, double duration, double period, double ramp_s, double phase = 0.0);

/// The timing of one hammer strike.
struct StrikeTiming {
  double backswing_s = 0.38;
  double downswing_s = 0.13;
  double rebound_s = 0.12;
  double pause_s = 0.12;

  double impact_s() const { return backswing_s + downswing_s; }
  double duration() const { return backswing_s + downswing_s + rebound_s + pause_s; }
};

/// One strike as fractions of its raise height and cock angle, at time t
/// from the start of the strike.
struct StrikeShape {
  double height = 0;  ///< 0 at the striking position, 1 at the top.
  double angle = 0;   ///< Cock angle fraction (follows the height until impact).
};

/// Backswing: minimum-jerk rise 0 -> 1; downswing: 1 - u^2 (accelerating, the
/// fastest at impact, speed 2/downswing_s of the raise per second); rebound:
/// a bump of `rebound_fraction` of the raise; pause at 0.
StrikeShape StrikeAt(double t, const StrikeTiming& timing, double rebound_fraction);

}  // namespace apprentice::demonstrator
