// SPDX-License-Identifier: Apache-2.0
#include "apprentice/demonstrator/motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "apprentice/core/error.h"

namespace apprentice::demonstrator {

double MinimumJerk(double tau) {
  if (tau <= 0) return 0;
  if (tau >= 1) return 1;
  const double t3 = tau * tau * tau;
  return t3 * (10.0 + tau * (-15.0 + 6.0 * tau));
}

double MinimumJerkVelocity(double tau) {
  if (tau <= 0 || tau >= 1) return 0;
  const double t2 = tau * tau;
  return t2 * (30.0 + tau * (-60.0 + 30.0 * tau));
}

double MinimumJerkAcceleration(double tau) {
  if (tau <= 0 || tau >= 1) return 0;
  return tau * (60.0 + tau * (-180.0 + 120.0 * tau));
}

double ReachDuration(double distance, const ReachConfig& reach) {
  const double d = std::max(distance, 0.0);
  // 1.875 = peak of ds/dtau: the minimum-jerk peak speed is 1.875*D/T.
  return std::max(reach.base_s + reach.per_m_s * d, 1.875 * d / reach.max_speed_m_s);
}

Eigen::Quaterniond FromRpyDeg(const Vec3& rpy) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const Eigen::Quaterniond q = Eigen::AngleAxisd(rpy[2] * kDeg, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rpy[1] * kDeg, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rpy[0] * kDeg, Eigen::Vector3d::UnitX());
  return q.normalized();
}

Eigen::Quaterniond AxisAngle(const Eigen::Vector3d& axis, double angle_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, axis));
}

// ---------------------------------------------------------------------------
// ScalarTrack

ScalarTrack::ScalarTrack(double value, double start_time) { keys_.push_back({start_time, value}); }

void ScalarTrack::MoveTo(double target, double duration) {
  APPRENTICE_DEMAND(duration >= 0);
  keys_.push_back({end_time() + std::max(duration, 0.0), target});
}

void ScalarTrack::Hold(double duration) { MoveTo(last_value(), duration); }

void ScalarTrack::HoldUntil(double time) {
  if (time > end_time()) Hold(time - end_time());
}

void ScalarTrack::AddTerm(double t0, double t1, std::function<double(double)> f) {
  terms_.push_back({t0, t1, std::move(f)});
}

double ScalarTrack::Base(double t) const {
  // The last key at or before t; a zero-length move (a step) is skipped.
  const auto it = std::upper_bound(keys_.begin(), keys_.end(), t,
                                   [](double time, const Key& k) { return time < k.t; });
  if (it == keys_.begin()) return keys_.front().v;
  if (it == keys_.end()) return keys_.back().v;
  const Key& a = *(it - 1);
  const Key& b = *it;
  return a.v + (b.v - a.v) * MinimumJerk((t - a.t) / (b.t - a.t));
}

double ScalarTrack::Offset(double t) const {
  double sum = 0;
  for (const Term& term : terms_) {
    if (t >= term.t0 && t <= term.t1) sum += term.f(t - term.t0);
  }
  return sum;
}

// ---------------------------------------------------------------------------
// PoseTrack

PoseTrack::PoseTrack(Pose start, double start_time) {
  start.orientation.normalize();
  keys_.push_back({start_time, start, std::nullopt});
}

void PoseTrack::MoveTo(const Pose& target, double duration,
                       const std::optional<Eigen::Vector3d>& via) {
  APPRENTICE_DEMAND(duration >= 0);
  std::optional<Eigen::Vector3d> control;
  if (via) {
    // Quadratic Bezier B(s) = (1-s)^2p_0 + 2s(1-s)c + s^2p_1 with B(1/2) = via.
    control = 2.0 * *via - 0.5 * (last_pose().position + target.position);
  }
  Pose p = target;
  // Keep consecutive keys in one hemisphere, so that the sign of the stored
  // quaternions is continuous (slerp itself takes the short way either way).
  if (p.orientation.dot(last_pose().orientation) < 0) p.orientation.coeffs() *= -1.0;
  p.orientation.normalize();
  keys_.push_back({end_time() + std::max(duration, 0.0), p, control});
}

void PoseTrack::Hold(double duration) { MoveTo(last_pose(), duration); }

void PoseTrack::HoldUntil(double time) {
  if (time > end_time()) Hold(time - end_time());
}

void PoseTrack::AddPositionTerm(double t0, double t1, std::function<Eigen::Vector3d(double)> f) {
  position_terms_.push_back({t0, t1, std::move(f)});
}

void PoseTrack::AddRotationTerm(double t0, double t1, const Eigen::Vector3d& axis,
                                std::function<double(double)> f) {
  rotation_terms_.push_back({t0, t1, axis.normalized(), std::move(f)});
}

Pose PoseTrack::Base(double t) const {
  const auto it = std::upper_bound(keys_.begin(), keys_.end(), t,
                                   [](double time, const Key& k) { return time < k.t; });
  if (it == keys_.begin()) return keys_.front().pose;
  if (it == keys_.end()) return keys_.back().pose;
  const Key& a = *(it - 1);
  const Key& b = *it;
  const double s = MinimumJerk((t - a.t) / (b.t - a.t));
  Pose out;
  if (b.control) {
    const double u = 1.0 - s;
    out.position = u * u * a.pose.position + 2.0 * s * u * *b.control + s * s * b.pose.position;
  } else {
    out.position = a.pose.position + s * (b.pose.position - a.pose.position);
  }
  out.orientation = a.pose.orientation.slerp(s, b.pose.orientation).normalized();
  return out;
}

Pose PoseTrack::At(double t) const {
  Pose p = Base(t);
  for (const PositionTerm& term : position_terms_) {
    if (t >= term.t0 && t <= term.t1) p.position += term.f(t - term.t0);
  }
  for (const RotationTerm& term : rotation_terms_) {
    if (t >= term.t0 && t <= term.t1)
      p.orientation = p.orientation * AxisAngle(term.axis, term.f(t - term.t0));
  }
  p.orientation.normalize();
  return p;
}

// ---------------------------------------------------------------------------
// Oscillations

double RampedSine(double t, double duration, double period, double ramp_s, double phase) {
  if (t <= 0 || t >= duration) return 0;
  double envelope = 1.0;
  if (ramp_s > 0)
    envelope = std::min(MinimumJerk(t / ramp_s), MinimumJerk((duration - t) / ramp_s));
  return envelope * std::sin(2.0 * std::numbers::pi * t / period + phase);
}

StrikeShape StrikeAt(double t, const StrikeTiming& timing, double rebound_fraction) {
  StrikeShape s;
  if (t <= 0) return s;
  if (t < timing.backswing_s) {
    s.height = MinimumJerk(t / timing.backswing_s);
    s.angle = s.height;
    return s;
  }
  if (t < timing.impact_s()) {
    const double u = (t - timing.backswing_s) / timing.downswing_s;
    s.height = 1.0 - u * u;
    s.angle = s.height;
    return s;
  }
  const double r = t - timing.impact_s();
  if (r < timing.rebound_s) {
    s.height = rebound_fraction * std::sin(std::numbers::pi * r / timing.rebound_s);
  }
  return s;
}

}  // namespace apprentice::demonstrator
