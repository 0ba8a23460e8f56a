// SPDX-License-Identifier: Apache-2.0
#include "apprentice/demonstrator/subject.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::demonstrator {

namespace {
constexpr double kGravity = 9.81;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}  // namespace

Fingers ContactFlexion(const HandConfig& hand, double hand_length_m, double diameter_m) {
  if (!(hand_length_m > 0) || !(diameter_m > 0)) {
    throw InvalidArgument(
        fmt::format("contact flexion: expected a hand length and a diameter > 0, found {} and {}",
                    hand_length_m, diameter_m));
  }
  Fingers out{};
  for (size_t i = 0; i < out.size(); ++i) {
    const double length = hand.finger_length_fraction[i] * hand_length_m;
    const double wrap_rad = length / (0.5 * diameter_m + hand.finger_half_thickness_m);
    const double raw_deg = hand.wrap_gain[i] * wrap_rad * 180.0 / std::numbers::pi;
    // A finger cannot bend past its fist posture: a soft limit keeps the
    // order (bigger raw angle, more flexion) without a kink.
    out[i] = hand.max_flexion_deg[i] * std::tanh(raw_deg / hand.max_flexion_deg[i]);
  }
  return out;
}

Fingers GripForces(const HandConfig& hand, const SubjectProfile& subject,
                   const ObjectProfile& object) {
  // Two opposed contact sides hold the weight through friction: 2muN >= mg.
  const double slip_n = object.mass_kg * kGravity / (2.0 * object.friction);
  const double total =
      std::max(hand.min_grip_force_n, hand.grip_safety * slip_n) * subject.strength;
  Fingers out{};
  for (size_t i = 0; i < out.size(); ++i) out[i] = total * hand.force_share[i];
  return out;
}

double TrialDuration(double base_s, const SubjectProfile& subject, const VariationConfig& variation,
                     Rng& rng) {
  const double factor = rng.Uniform(1.0 - variation.duration, 1.0 + variation.duration);
  return base_s * factor / subject.speed;
}

double TrialAmplitude(double base, const VariationConfig& variation, Rng& rng) {
  return base * rng.Uniform(1.0 - variation.amplitude, 1.0 + variation.amplitude);
}

Eigen::Vector2d PointInDisc(double radius, Rng& rng) {
  // r = R*sqrtu makes the density uniform over the area.
  const double r = radius * std::sqrt(rng.Uniform());
  const double a = kTwoPi * rng.Uniform();
  return {r * std::cos(a), r * std::sin(a)};
}

std::vector<Eigen::Vector3d> InvoluntaryMotion(int64_t frames, double rate_hz,
                                               const SubjectProfile& subject, Rng& rng) {
  struct Component {
    double amplitude_m, frequency_hz, phase;
  };
  // Per axis: two tremor sinusoids and two sway sinusoids. A sum of two
  // independent unit-amplitude sinusoids has RMS 1, so the amplitude of each
  // equals the profile's RMS.
  std::array<std::array<Component, 4>, 3> axes{};
  for (auto& axis : axes) {
    // One draw per statement, so that the stream's order is fixed.
    for (size_t k = 0; k < 4; ++k) {
      const bool tremor = k < 2;
      const double centre = subject.tremor_hz + (k == 0 ? -1.0 : 1.0);
      axis[k].amplitude_m = (tremor ? subject.tremor_mm : subject.sway_mm) * 1e-3;
      axis[k].frequency_hz =
          tremor ? std::max(0.1, centre + rng.Uniform(-0.25, 0.25)) : rng.Uniform(0.3, 1.5);
      axis[k].phase = kTwoPi * rng.Uniform();
    }
  }
  std::vector<Eigen::Vector3d> out(static_cast<size_t>(std::max<int64_t>(frames, 0)));
  for (size_t f = 0; f < out.size(); ++f) {
    const double t = static_cast<double>(f) / rate_hz;
    for (size_t a = 0; a < 3; ++a) {
      double sum = 0;
      for (const Component& c : axes[a]) {
        sum += c.amplitude_m * std::sin(kTwoPi * c.frequency_hz * t + c.phase);
      }
      out[f](static_cast<Eigen::Index>(a)) = sum;
    }
  }
  return out;
}

}  // namespace apprentice::demonstrator
