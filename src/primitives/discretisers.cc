// SPDX-License-Identifier: Apache-2.0
#include "apprentice/primitives/discretisers.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::primitives {

const std::array<std::string_view, kNumFingers>& FingerNames() {
  static constexpr std::array<std::string_view, kNumFingers> kNames = {"thumb", "index", "middle",
                                                                       "ring", "little"};
  return kNames;
}

std::string_view Name(FingerBend s) {
  switch (s) {
    case FingerBend::kOpen:
      return "open";
    case FingerBend::kHalfClosed:
      return "half_closed";
    case FingerBend::kClosed:
      return "closed";
  }
  APPRENTICE_DEMAND(false);
  return "";
}

std::string_view Name(FingerContact s) {
  switch (s) {
    case FingerContact::kNone:
      return "none";
    case FingerContact::kContact:
      return "contact";
    case FingerContact::kStrong:
      return "strong";
  }
  APPRENTICE_DEMAND(false);
  return "";
}

std::string_view Name(Gesture s) {
  switch (s) {
    case Gesture::kNone:
      return "none";
    case Gesture::kOpening:
      return "opening";
    case Gesture::kClosing:
      return "closing";
  }
  APPRENTICE_DEMAND(false);
  return "";
}

std::string_view Name(Orientation s) {
  static constexpr std::array<std::string_view, kNumOrientations> kNames = {
      "random", "+roll", "-roll", "+pitch", "-pitch", "+yaw", "-yaw"};
  const auto i = static_cast<size_t>(s);
  APPRENTICE_DEMAND(i < kNames.size());
  return kNames[i];
}

std::string Name(AxisMotion s, std::string_view axis) {
  switch (s) {
    case AxisMotion::kNone:
      return "none";
    case AxisMotion::kPositive:
      return fmt::format("+{}", axis);
    case AxisMotion::kPositiveFast:
      return fmt::format("+{}_fast", axis);
    case AxisMotion::kNegative:
      return fmt::format("-{}", axis);
    case AxisMotion::kNegativeFast:
      return fmt::format("-{}_fast", axis);
  }
  APPRENTICE_DEMAND(false);
  return "";
}

int Sign(AxisMotion s) {
  if (s == AxisMotion::kPositive || s == AxisMotion::kPositiveFast) return 1;
  if (s == AxisMotion::kNegative || s == AxisMotion::kNegativeFast) return -1;
  return 0;
}

bool IsFast(AxisMotion s) {
  return s == AxisMotion::kPositiveFast || s == AxisMotion::kNegativeFast;
}

namespace {

void Require(bool ok, std::string_view what, std::string_view expected, double found) {
  if (!ok) throw InvalidArgument(fmt::format("{}: expected {}, found {}", what, expected, found));
}

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

void Validate(const Thresholds& t) {
  for (int i = 0; i < kNumFingers; ++i) {
    const std::string finger(FingerNames()[static_cast<size_t>(i)]);
    const auto k = static_cast<size_t>(i);
    Require(Finite(t.bending.open_max[k]), "bending.open_max." + finger, "a finite number",
            t.bending.open_max[k]);
    Require(Finite(t.bending.closed_min[k]) && t.bending.closed_min[k] > t.bending.open_max[k],
            "bending.closed_min." + finger,
            fmt::format("a finite number > open_max ({})", t.bending.open_max[k]),
            t.bending.closed_min[k]);
    Require(Finite(t.pressure.contact_min[k]) && t.pressure.contact_min[k] > 0,
            "pressure.contact_min." + finger, "a finite number > 0", t.pressure.contact_min[k]);
    Require(
        Finite(t.pressure.strong_min[k]) && t.pressure.strong_min[k] > t.pressure.contact_min[k],
        "pressure.strong_min." + finger,
        fmt::format("a finite number > contact_min ({})", t.pressure.contact_min[k]),
        t.pressure.strong_min[k]);
  }
  Require(Finite(t.gesture.threshold) && t.gesture.threshold > 0, "gesture.threshold",
          "a finite number > 0", t.gesture.threshold);
  Require(Finite(t.rotation.threshold) && t.rotation.threshold > 0, "rotation.threshold",
          "a finite number > 0", t.rotation.threshold);
  Require(Finite(t.rotation.fast_threshold) && t.rotation.fast_threshold > t.rotation.threshold,
          "rotation.fast_threshold",
          fmt::format("a finite number > threshold ({})", t.rotation.threshold),
          t.rotation.fast_threshold);
  Require(Finite(t.orientation.threshold) && t.orientation.threshold > 0 &&
              t.orientation.threshold <= 1,
          "orientation.threshold", "a number in (0, 1]", t.orientation.threshold);
  const MotionThresholds& m = t.motion;
  Require(Finite(m.threshold) && m.threshold > 0, "motion.threshold", "a finite number > 0",
          m.threshold);
  Require(Finite(m.level2_factor) && m.level2_factor > 1, "motion.level2_factor",
          "a finite number > 1", m.level2_factor);
  Require(Finite(m.level3_factor) && m.level3_factor > 1, "motion.level3_factor",
          "a finite number > 1", m.level3_factor);
  Require(
      Finite(m.fast_factor) && m.fast_factor > std::max(m.level2_factor, m.level3_factor),
      "motion.fast_factor",
      fmt::format("a finite number > the level factors ({}, {})", m.level2_factor, m.level3_factor),
      m.fast_factor);
}

// ---------------------------------------------------------------------------
// Scalar rules. Seed 003 section 3.3, Table 1 (directions mirrored / thresholds read
// as documented in the header).

FingerBend ClassifyBending(double flexion, double open_max, double closed_min) {
  if (flexion <= open_max) return FingerBend::kOpen;
  if (flexion <= closed_min) return FingerBend::kHalfClosed;
  return FingerBend::kClosed;
}

FingerContact ClassifyPressure(double pressure, double contact_min, double strong_min) {
  if (pressure >= strong_min) return FingerContact::kStrong;
  if (pressure >= contact_min) return FingerContact::kContact;
  return FingerContact::kNone;
}

Gesture ClassifyGesture(double mean_change, double threshold) {
  // Flexion rises as the hand closes (Table 1 mirrored).
  if (mean_change > threshold) return Gesture::kClosing;
  if (mean_change < -threshold) return Gesture::kOpening;
  return Gesture::kNone;
}

namespace {

AxisMotion Signed(double d, bool fast) {
  if (d > 0) return fast ? AxisMotion::kPositiveFast : AxisMotion::kPositive;
  return fast ? AxisMotion::kNegativeFast : AxisMotion::kNegative;
}

}  // namespace

AxisMotion ClassifyMotion(std::optional<double> d1, std::optional<double> d2,
                          std::optional<double> d3, const MotionThresholds& m) {
  // Seed 003 section 3.3: phi_m on t-1->t; if nothing, 1.5 phi_m on t-2->t; then 1.75 phi_m
  // on t-3->t. Small isolated movements stay below every level, small
  // continued ones accumulate over 2 or 3 steps.
  if (d1 && std::abs(*d1) >= m.fast_factor * m.threshold) return Signed(*d1, true);
  if (d1 && std::abs(*d1) >= m.threshold) return Signed(*d1, false);
  if (d2 && std::abs(*d2) >= m.level2_factor * m.threshold) return Signed(*d2, false);
  if (d3 && std::abs(*d3) >= m.level3_factor * m.threshold) return Signed(*d3, false);
  return AxisMotion::kNone;
}

AxisMotion ClassifyRotation(double angle, const RotationThresholds& r) {
  if (angle >= r.fast_threshold) return AxisMotion::kPositiveFast;
  if (angle >= r.threshold) return AxisMotion::kPositive;
  if (angle <= -r.fast_threshold) return AxisMotion::kNegativeFast;
  if (angle <= -r.threshold) return AxisMotion::kNegative;
  return AxisMotion::kNone;
}

Orientation ClassifyOrientation(const Eigen::Matrix3d& hand_to_world,
                                const OrientationThresholds& o) {
  // Column j of R is hand axis j in world coordinates; R(2, j) is its world-Z
  // component. Table 1: the axis with the largest |R[Z, j]|, if aligned.
  Eigen::Index axis = 0;
  hand_to_world.row(2).cwiseAbs().maxCoeff(&axis);
  const double z = hand_to_world(2, axis);
  if (z >= o.threshold) return static_cast<Orientation>(1 + 2 * axis);
  if (z <= -o.threshold) return static_cast<Orientation>(2 + 2 * axis);
  return Orientation::kRandom;
}

Eigen::Vector3d RollPitchYaw(const Eigen::Matrix3d& r) {
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

// ---------------------------------------------------------------------------
// Batch forms

namespace {

void RequireColumns(const Eigen::Ref<const FrameMatrix>& m, Eigen::Index cols,
                    std::string_view what) {
  if (m.cols() != cols) {
    throw InvalidArgument(fmt::format("{}: expected {} columns, found {}", what, cols, m.cols()));
  }
}

// Table 1, HR: the relative rotation of step t in the hand frame of t-1.
Eigen::Vector3d StepRotation(const Eigen::Quaterniond& previous, const Eigen::Quaterniond& now) {
  return RollPitchYaw((previous.conjugate() * now).toRotationMatrix());
}

// Table 1, HG: Sigma_i (fb_i,t - fb_i,t-3) / 5, summed thumb first in both forms.
double MeanFlexionChange(const FingerValues& now, const FingerValues& before) {
  double sum = 0;
  for (size_t i = 0; i < kNumFingers; ++i) sum += now[i] - before[i];
  return sum / kNumFingers;
}

FingerValues RowValues(const Eigen::Ref<const FrameMatrix>& m, Eigen::Index row) {
  FingerValues v{};
  for (size_t i = 0; i < kNumFingers; ++i) v[i] = m(row, static_cast<Eigen::Index>(i));
  return v;
}

// Table 1, HM: translation of (H_{t-n})^-^1*H_t = R_{t-n}^T (p_t - p_{t-n}).
Eigen::Vector3d HandDisplacement(const Eigen::Quaterniond& before_orientation,
                                 const Eigen::Vector3d& now, const Eigen::Vector3d& before) {
  return before_orientation.conjugate() * (now - before);
}

}  // namespace

std::vector<FingerBends> DiscretiseBending(const Eigen::Ref<const FrameMatrix>& flexion,
                                           const BendingThresholds& t) {
  RequireColumns(flexion, kNumFingers, "finger flexion");
  std::vector<FingerBends> out(static_cast<size_t>(flexion.rows()));
  for (Eigen::Index s = 0; s < flexion.rows(); ++s) {
    for (size_t i = 0; i < kNumFingers; ++i) {
      out[static_cast<size_t>(s)][i] =
          ClassifyBending(flexion(s, static_cast<Eigen::Index>(i)), t.open_max[i], t.closed_min[i]);
    }
  }
  return out;
}

std::vector<FingerContacts> DiscretisePressure(const Eigen::Ref<const FrameMatrix>& pressure,
                                               const PressureThresholds& t) {
  RequireColumns(pressure, kNumFingers, "fingertip pressure");
  std::vector<FingerContacts> out(static_cast<size_t>(pressure.rows()));
  for (Eigen::Index s = 0; s < pressure.rows(); ++s) {
    for (size_t i = 0; i < kNumFingers; ++i) {
      out[static_cast<size_t>(s)][i] = ClassifyPressure(pressure(s, static_cast<Eigen::Index>(i)),
                                                        t.contact_min[i], t.strong_min[i]);
    }
  }
  return out;
}

std::vector<bool> DiscretiseHandContact(const std::vector<FingerContacts>& contacts) {
  std::vector<bool> out(contacts.size());
  for (size_t s = 0; s < contacts.size(); ++s) {
    out[s] = std::any_of(contacts[s].begin(), contacts[s].end(),
                         [](FingerContact c) { return c != FingerContact::kNone; });
  }
  return out;
}

std::vector<Gesture> DiscretiseGesture(const Eigen::Ref<const FrameMatrix>& flexion,
                                       const GestureThresholds& t) {
  RequireColumns(flexion, kNumFingers, "finger flexion");
  std::vector<Gesture> out(static_cast<size_t>(flexion.rows()), Gesture::kNone);
  for (Eigen::Index s = 3; s < flexion.rows(); ++s) {
    const double change = MeanFlexionChange(RowValues(flexion, s), RowValues(flexion, s - 3));
    out[static_cast<size_t>(s)] = ClassifyGesture(change, t.threshold);
  }
  return out;
}

namespace {

// Table 1, WM/HM: the n-step displacement of every step, computed by
// `displacement(t, n)`, classified per axis.
template <class Displacement>
std::vector<AxisMotions> MotionOf(Eigen::Index steps, const MotionThresholds& m,
                                  Displacement&& displacement) {
  std::vector<AxisMotions> out(static_cast<size_t>(steps));
  for (Eigen::Index t = 0; t < steps; ++t) {
    std::array<std::optional<Eigen::Vector3d>, 4> d;
    for (int n = 1; n <= 3; ++n) {
      if (t >= n) d[static_cast<size_t>(n)] = displacement(t, n);
    }
    for (int k = 0; k < 3; ++k) {
      auto component = [&](int n) -> std::optional<double> {
        const auto& v = d[static_cast<size_t>(n)];
        return v ? std::optional<double>((*v)(k)) : std::nullopt;
      };
      out[static_cast<size_t>(t)][static_cast<size_t>(k)] =
          ClassifyMotion(component(1), component(2), component(3), m);
    }
  }
  return out;
}

}  // namespace

std::vector<AxisMotions> DiscretiseWorldMotion(const Eigen::Ref<const FrameMatrix>& position,
                                               const MotionThresholds& m) {
  RequireColumns(position, 3, "hand position");
  return MotionOf(position.rows(), m, [&](Eigen::Index t, int n) -> Eigen::Vector3d {
    return (position.row(t) - position.row(t - n)).transpose();
  });
}

std::vector<AxisMotions> DiscretiseHandMotion(const Eigen::Ref<const FrameMatrix>& position,
                                              std::span<const Eigen::Quaterniond> orientation,
                                              const MotionThresholds& m) {
  RequireColumns(position, 3, "hand position");
  if (static_cast<size_t>(position.rows()) != orientation.size()) {
    throw InvalidArgument(
        fmt::format("hand orientation: expected {} steps (as positions), found {}", position.rows(),
                    orientation.size()));
  }
  return MotionOf(position.rows(), m, [&](Eigen::Index t, int n) -> Eigen::Vector3d {
    return HandDisplacement(orientation[static_cast<size_t>(t - n)], position.row(t).transpose(),
                            position.row(t - n).transpose());
  });
}

std::vector<AxisMotions> DiscretiseRotation(std::span<const Eigen::Quaterniond> orientation,
                                            const RotationThresholds& r) {
  std::vector<AxisMotions> out(orientation.size());
  for (size_t t = 1; t < orientation.size(); ++t) {
    const Eigen::Vector3d angles = StepRotation(orientation[t - 1], orientation[t]);
    for (int j = 0; j < 3; ++j) out[t][static_cast<size_t>(j)] = ClassifyRotation(angles(j), r);
  }
  return out;
}

std::vector<Orientation> DiscretiseOrientation(std::span<const Eigen::Quaterniond> orientation,
                                               const OrientationThresholds& o) {
  std::vector<Orientation> out(orientation.size());
  for (size_t t = 0; t < orientation.size(); ++t) {
    out[t] = ClassifyOrientation(orientation[t].toRotationMatrix(), o);
  }
  return out;
}

// ---------------------------------------------------------------------------
// All at once

HandSample HandSamples::at(int64_t t) const {
  HandSample s;
  for (size_t i = 0; i < kNumFingers; ++i) {
    s.flexion[i] = flexion(t, static_cast<Eigen::Index>(i));
    s.pressure[i] = pressure(t, static_cast<Eigen::Index>(i));
  }
  s.position = position.row(t).transpose();
  s.orientation = orientation[static_cast<size_t>(t)];
  return s;
}

std::vector<HandSymbols> Discretise(const HandSamples& samples, const Thresholds& thresholds) {
  Validate(thresholds);
  const Eigen::Index n = samples.size();
  if (samples.flexion.rows() != n || samples.pressure.rows() != n || samples.position.rows() != n) {
    throw InvalidArgument(fmt::format(
        "hand samples: expected {} steps in every channel group (as orientations), found flexion "
        "{}, pressure {}, position {}",
        n, samples.flexion.rows(), samples.pressure.rows(), samples.position.rows()));
  }
  const auto bending = DiscretiseBending(samples.flexion, thresholds.bending);
  const auto pressure = DiscretisePressure(samples.pressure, thresholds.pressure);
  const auto contact = DiscretiseHandContact(pressure);
  const auto gesture = DiscretiseGesture(samples.flexion, thresholds.gesture);
  const auto world = DiscretiseWorldMotion(samples.position, thresholds.motion);
  const auto hand = DiscretiseHandMotion(samples.position, samples.orientation, thresholds.motion);
  const auto rotation = DiscretiseRotation(samples.orientation, thresholds.rotation);
  const auto orientation = DiscretiseOrientation(samples.orientation, thresholds.orientation);
  std::vector<HandSymbols> out(static_cast<size_t>(n));
  for (size_t t = 0; t < out.size(); ++t) {
    out[t] = {.bending = bending[t],
              .pressure = pressure[t],
              .contact = contact[t],
              .gesture = gesture[t],
              .world_motion = world[t],
              .hand_motion = hand[t],
              .rotation = rotation[t],
              .orientation = orientation[t]};
  }
  return out;
}

StreamingDiscretiser::StreamingDiscretiser(const Thresholds& thresholds) : thresholds_(thresholds) {
  Validate(thresholds_);
}

void StreamingDiscretiser::Reset() { steps_ = 0; }

const HandSample& StreamingDiscretiser::Back(int n) const {
  APPRENTICE_DEMAND(n >= 0 && n < kHistory && n < steps_);
  return history_[static_cast<size_t>((steps_ - 1 - n) % kHistory)];
}

HandSymbols StreamingDiscretiser::Push(const HandSample& sample) {
  history_[static_cast<size_t>(steps_ % kHistory)] = sample;
  ++steps_;
  const Thresholds& th = thresholds_;
  const HandSample& now = Back(0);
  HandSymbols out;
  for (size_t i = 0; i < kNumFingers; ++i) {
    out.bending[i] =
        ClassifyBending(now.flexion[i], th.bending.open_max[i], th.bending.closed_min[i]);
    out.pressure[i] =
        ClassifyPressure(now.pressure[i], th.pressure.contact_min[i], th.pressure.strong_min[i]);
    out.contact = out.contact || out.pressure[i] != FingerContact::kNone;
  }
  if (steps_ > 3) {
    out.gesture =
        ClassifyGesture(MeanFlexionChange(now.flexion, Back(3).flexion), th.gesture.threshold);
  }
  std::array<std::optional<Eigen::Vector3d>, 4> world, hand;
  for (int n = 1; n <= 3 && n < steps_; ++n) {
    const HandSample& before = Back(n);
    const Eigen::Vector3d dp = now.position - before.position;
    world[static_cast<size_t>(n)] = dp;
    hand[static_cast<size_t>(n)] =
        HandDisplacement(before.orientation, now.position, before.position);
  }
  const auto component = [](const std::optional<Eigen::Vector3d>& v,
                            int k) -> std::optional<double> {
    return v ? std::optional<double>((*v)(k)) : std::nullopt;
  };
  for (int k = 0; k < 3; ++k) {
    const auto K = static_cast<size_t>(k);
    out.world_motion[K] = ClassifyMotion(component(world[1], k), component(world[2], k),
                                         component(world[3], k), th.motion);
    out.hand_motion[K] = ClassifyMotion(component(hand[1], k), component(hand[2], k),
                                        component(hand[3], k), th.motion);
  }
  if (steps_ > 1) {
    const Eigen::Vector3d angles = StepRotation(Back(1).orientation, now.orientation);
    for (int j = 0; j < 3; ++j) {
      out.rotation[static_cast<size_t>(j)] = ClassifyRotation(angles(j), th.rotation);
    }
  }
  out.orientation = ClassifyOrientation(now.orientation.toRotationMatrix(), th.orientation);
  return out;
}

}  // namespace apprentice::primitives
