// SPDX-License-Identifier: Apache-2.0
#include "apprentice/demonstrator/sensors.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/demonstrator/motion.h"

namespace apprentice::demonstrator {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr int kFingers = 5;
constexpr Eigen::Index kPressColumn = 5;
constexpr Eigen::Index kQuatColumn = 10;

}  // namespace

GaussMarkov::GaussMarkov(double sd, double tau, double dt, Rng& rng)
    : a_(std::exp(-dt / tau)), b_(sd * std::sqrt(1.0 - a_ * a_)), x_(sd * rng.Normal()) {}

Eigen::Quaterniond SmallRotation(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle < 1e-15) return Eigen::Quaterniond::Identity();
  return AxisAngle(rotation_vector / angle, angle);
}

void ContinueSign(Eigen::Quaterniond& q, const Eigen::Quaterniond* previous) {
  if (previous != nullptr ? q.dot(*previous) < 0 : q.w() < 0) q.coeffs() *= -1.0;
}

const std::vector<Channel>& GloveChannels() {
  static const std::vector<Channel> kChannels = {
      {"bend_thumb", "deg"},  {"bend_index", "deg"}, {"bend_middle", "deg"}, {"bend_ring", "deg"},
      {"bend_little", "deg"}, {"press_thumb", "N"},  {"press_index", "N"},   {"press_middle", "N"},
      {"press_ring", "N"},    {"press_little", "N"}, {"quat_w", ""},         {"quat_x", ""},
      {"quat_y", ""},         {"quat_z", ""}};
  return kChannels;
}

const std::vector<Channel>& TrackerChannels() {
  static const std::vector<Channel> kChannels = {{"pos_x", "m"}, {"pos_y", "m"}, {"pos_z", "m"}};
  return kChannels;
}

std::vector<bool> DropMask(int64_t frames, const DropoutConfig& dropout, Rng& rng) {
  std::vector<bool> mask(static_cast<size_t>(std::max<int64_t>(frames, 0)), false);
  if (dropout.rate <= 0) return mask;
  // Gilbert-Elliott: the stationary dropped fraction is p_in / (p_in + p_out).
  const double p_out = 1.0 / dropout.burst_frames;
  const double p_in = std::min(1.0, dropout.rate * p_out / (1.0 - dropout.rate));
  bool dropping = false;
  for (size_t f = 0; f < mask.size(); ++f) {
    dropping = dropping ? !rng.Bernoulli(p_out) : rng.Bernoulli(p_in);
    mask[f] = dropping;
  }
  return mask;
}

SensorFrames MeasureHand(std::span<const HandState> truth, double rate_hz, const SensorConfig& s,
                         Rng& rng) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) {
    throw InvalidArgument(fmt::format("sensors: expected a rate > 0 Hz, found {}", rate_hz));
  }
  const auto n = static_cast<Eigen::Index>(truth.size());
  const double dt = 1.0 / rate_hz;
  SensorFrames out;
  out.glove.resize(n, 14);
  out.tracker.resize(n, 3);

  // Per-recording errors, drawn in a fixed order.
  std::array<double, kFingers> gain{}, offset{};
  for (int i = 0; i < kFingers; ++i) {
    gain[static_cast<size_t>(i)] = 1.0 + s.flex.gain_sd * rng.Normal();
    offset[static_cast<size_t>(i)] = s.flex.offset_sd_deg * rng.Normal();
  }
  std::vector<GaussMarkov> drift;
  for (int i = 0; i < kFingers; ++i)
    drift.emplace_back(s.flex.drift_sd_deg, s.flex.drift_time_s, dt, rng);
  // A rotation vector with independent components of sd sigma/sqrt3 has an RMS
  // angle of sigma.
  const double align_sd = s.imu.alignment_sd_deg * kDeg / std::sqrt(3.0);
  // One draw per statement (argument evaluation order is unspecified).
  Eigen::Vector3d misalignment;
  for (int k = 0; k < 3; ++k) misalignment(k) = rng.Normal() * align_sd;
  const Eigen::Quaterniond alignment = SmallRotation(misalignment);
  const double yaw_rate = s.imu.yaw_drift_sd_deg_per_min * kDeg / 60.0 * rng.Normal();  // rad/s
  const double imu_sd = s.imu.noise_deg * kDeg / std::sqrt(3.0);
  std::vector<GaussMarkov> imu_noise;
  for (int k = 0; k < 3; ++k) imu_noise.emplace_back(imu_sd, s.imu.noise_time_s, dt, rng);
  Eigen::Vector3d bias;
  for (int k = 0; k < 3; ++k) bias(k) = s.tracker.bias_sd_mm * 1e-3 * rng.Normal();
  std::vector<GaussMarkov> wander;
  for (int k = 0; k < 3; ++k)
    wander.emplace_back(s.tracker.wander_mm * 1e-3, s.tracker.wander_time_s, dt, rng);
  const std::vector<bool> glove_drop = DropMask(n, s.glove_dropout, rng);
  const std::vector<bool> tracker_drop = DropMask(n, s.tracker_dropout, rng);

  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  bool have_previous = false;
  for (Eigen::Index f = 0; f < n; ++f) {
    const HandState& h = truth[static_cast<size_t>(f)];
    const double t = static_cast<double>(f) * dt;
    // Flex sensors: gain and offset of the session, slow baseline drift, noise.
    for (int i = 0; i < kFingers; ++i) {
      const auto I = static_cast<size_t>(i);
      out.glove(f, i) =
          gain[I] * h.flexion[I] + offset[I] + drift[I].value() + s.flex.noise_deg * rng.Normal();
    }
    // Pressure: crosstalk from the neighbouring fingertips and from the
    // finger's own bending, noise growing with the force, then the sensor's
    // range: below its 100 g floor it reads 0, above 10 kg it saturates.
    for (int i = 0; i < kFingers; ++i) {
      const auto I = static_cast<size_t>(i);
      double p = h.pressure[I];
      if (i > 0) p += s.pressure.neighbour_crosstalk * h.pressure[I - 1];
      if (i + 1 < kFingers) p += s.pressure.neighbour_crosstalk * h.pressure[I + 1];
      p += s.pressure.bend_crosstalk_n_per_deg * std::max(h.flexion[I], 0.0);
      p += (s.pressure.noise_n + s.pressure.noise_fraction * std::abs(p)) * rng.Normal();
      if (p < s.pressure.floor_n) p = 0.0;
      p = std::min(p, s.pressure.saturation_n);
      out.glove(f, kPressColumn + i) = p;
    }
    // IMU: heading drift about world z, the glove's misalignment on the hand,
    // correlated attitude-filter noise.
    const Eigen::Vector3d noise(imu_noise[0].value(), imu_noise[1].value(), imu_noise[2].value());
    Eigen::Quaterniond q = AxisAngle(Eigen::Vector3d::UnitZ(), yaw_rate * t) * h.orientation *
                           alignment * SmallRotation(noise);
    q.normalize();
    ContinueSign(q, have_previous ? &previous : nullptr);
    previous = q;
    have_previous = true;
    out.glove(f, kQuatColumn + 0) = q.w();
    out.glove(f, kQuatColumn + 1) = q.x();
    out.glove(f, kQuatColumn + 2) = q.y();
    out.glove(f, kQuatColumn + 3) = q.z();
    // Tracker: session offset, slow wander, jitter.
    for (int k = 0; k < 3; ++k) {
      out.tracker(f, k) = h.position(k) + bias(k) + wander[static_cast<size_t>(k)].value() +
                          s.tracker.jitter_mm * 1e-3 * rng.Normal();
    }
    for (auto& d : drift) d.Step(rng);
    for (auto& g : imu_noise) g.Step(rng);
    for (auto& w : wander) w.Step(rng);
    if (glove_drop[static_cast<size_t>(f)]) {
      out.glove.row(f).setConstant(kNan);
      ++out.glove_dropped;
    }
    if (tracker_drop[static_cast<size_t>(f)]) {
      out.tracker.row(f).setConstant(kNan);
      ++out.tracker_dropped;
    }
  }
  return out;
}

}  // namespace apprentice::demonstrator
