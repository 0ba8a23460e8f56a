// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/comanipulation.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/LU>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

// The scene (docs/assist.md): start (0, 0), goal (4 m, 0), both facing +x;
// the paths share the first metre and split at the furcation, pass the car
// (centred at y = +0.45 m) and the trolley (y = -0.45 m) at x = 2.5 m and
// meet again at the goal.
constexpr double kLength = 4.0;
constexpr double kFurcationX = 1.0;
constexpr std::array<double, kPathCount> kPathOffset = {1.0, 0.0, -1.0};
constexpr std::array<const char*, kPathCount> kPathNames = {
    "left of the car", "between the car and the trolley", "right of the trolley"};
// The partner's change of mind is blended over this time (s): a human turns,
// it does not teleport its target.
constexpr double kSwitchBlendS = 1.0;
// Step of the central differences of the lateral curve (m): its third
// derivative is below 100 /m^2, so the error is below 1e-6.
constexpr double kDiffStep = 1e-4;
// Longest simulated trial (s): the result keeps every 1 kHz step (about 130
// bytes each), so 600 s is some 80 MB; the seed's trials take 10-20 s.
constexpr double kMaxTrialS = 600.0;

// Minimum-jerk profile on [0, 1] and its derivative.
double MinJerk(double s) { return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s); }
double MinJerkRate(double s) { return 30.0 * s * s * (1.0 - s) * (1.0 - s); }

// A C2 bump on [0, 1], 0 outside, peak 1 at 0.5: 64 u^3 (1 - u)^3.
double Bump(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  const double v = u * (1.0 - u);
  return 64.0 * v * v * v;
}

// The lateral position y(x) of one path with the script's deviation.
double Lateral(const TrialScript& script, int path, double x) {
  const double furcation =
      kPathOffset[static_cast<size_t>(path)] * Bump((x - kFurcationX) / (kLength - kFurcationX));
  const double u = x / kLength;
  const double deviation =
      script.lateral_amplitude_m * Bump(u) *
      std::sin(2.0 * std::numbers::pi * script.lateral_cycles * u + script.lateral_phase_rad);
  return furcation + deviation;
}

void RequirePositive(const char* what, double value) {
  if (!(std::isfinite(value) && value > 0)) {
    throw InvalidArgument(fmt::format("{}: expected a finite value > 0, found {:g}", what, value));
  }
}

void RequireNonNegative(const char* what, double value) {
  if (!(std::isfinite(value) && value >= 0)) {
    throw InvalidArgument(fmt::format("{}: expected a finite value >= 0, found {:g}", what, value));
  }
}

void RequireFinite(const char* what, double value) {
  if (!std::isfinite(value)) {
    throw InvalidArgument(fmt::format("{}: expected a finite value, found {:g}", what, value));
  }
}

void RequirePath(const char* what, int path) {
  if (path < 0 || path >= kPathCount) {
    throw InvalidArgument(
        fmt::format("{}: expected a path in [0, {}), found {}", what, kPathCount, path));
  }
}

// Uniform and normal draws computed here from the raw mt19937_64 output,
// which the standard fixes (std::*_distribution algorithms differ between
// standard libraries); the stream is seeded through std::seed_seq, whose
// algorithm the standard fixes too.
class Stream {
 public:
  Stream(uint64_t seed, uint64_t index) {
    std::seed_seq sequence{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                           static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32)};
    engine_.seed(sequence);
  }
  uint64_t Bits() { return engine_(); }
  double Unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Between(double lo, double hi) { return lo + (hi - lo) * Unit(); }
  // Box-Muller, the cosine half only: every draw costs two uniforms.
  double Gauss() {
    const double radius = std::sqrt(-2.0 * std::log(1.0 - Unit()));
    return radius * std::cos(2.0 * std::numbers::pi * Unit());
  }

 private:
  std::mt19937_64 engine_;
};

// Stationary first-order low-pass noise: n <- a n + sqrt(1 - a^2) sd g.
class LowPassNoise {
 public:
  LowPassNoise(double sd, double dt, double tau)
      : a_(std::exp(-dt / tau)), gain_(sd * std::sqrt(1.0 - a_ * a_)) {}
  double Next(Stream& stream) {
    value_ = a_ * value_ + gain_ * stream.Gauss();
    return value_;
  }

 private:
  double a_, gain_, value_ = 0.0;
};

Eigen::Vector2d Saturate(const Eigen::Vector2d& v, double limit) {
  const double norm = v.norm();
  return norm > limit ? Eigen::Vector2d(v * (limit / norm)) : v;
}

// The grasp point `distance` ahead of the contact point along the object's
// axis, and its velocity.
Eigen::Vector2d GraspOffset(double yaw, double distance) {
  return distance * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
}
Eigen::Vector2d GraspVelocity(const AdmittanceState& s, double distance) {
  const Eigen::Vector2d rate = s.velocity.head<2>();
  return rate +
         s.velocity(2) * distance * Eigen::Vector2d(-std::sin(s.pose(2)), std::cos(s.pose(2)));
}

}  // namespace

Assistant::~Assistant() = default;

std::string PathName(int path) {
  RequirePath("path", path);
  return kPathNames[static_cast<size_t>(path)];
}

Vector PathStart() { return Vector::Zero(); }
Vector PathGoal() { return Vector(kLength, 0.0, 0.0); }

void TrialScript::Validate() const {
  RequirePath("TrialScript.path", path);
  if (switch_path != -1) RequirePath("TrialScript.switch_path", switch_path);
  RequireNonNegative("TrialScript.switch_time_s", switch_time_s);
  RequirePositive("TrialScript.duration_s", duration_s);
  RequireNonNegative("TrialScript.start_delay_s", start_delay_s);
  RequireNonNegative("TrialScript.lateral_amplitude_m", lateral_amplitude_m);
  RequireNonNegative("TrialScript.lateral_cycles", lateral_cycles);
  RequireFinite("TrialScript.lateral_phase_rad", lateral_phase_rad);
}

void TrialVariation::Validate() const {
  RequirePositive("TrialVariation.min_duration_s", min_duration_s);
  RequireNonNegative("TrialVariation.min_start_delay_s", min_start_delay_s);
  RequireNonNegative("TrialVariation.max_lateral_amplitude_m", max_lateral_amplitude_m);
  RequireNonNegative("TrialVariation.min_lateral_cycles", min_lateral_cycles);
  const auto ordered = [](const char* what, double lo, double hi) {
    if (!(std::isfinite(hi) && hi >= lo)) {
      throw InvalidArgument(
          fmt::format("{}: expected a finite value >= the minimum {:g}, found {:g}", what, lo, hi));
    }
  };
  ordered("TrialVariation.max_duration_s", min_duration_s, max_duration_s);
  ordered("TrialVariation.max_start_delay_s", min_start_delay_s, max_start_delay_s);
  ordered("TrialVariation.max_lateral_cycles", min_lateral_cycles, max_lateral_cycles);
  if (!(switch_fraction >= 0.0 && switch_fraction <= 1.0)) {
    throw InvalidArgument(fmt::format(
        "TrialVariation.switch_fraction: expected a value in [0, 1], found {:g}", switch_fraction));
  }
}

std::vector<TrialScript> MakeTrials(int trials, int paths, uint64_t seed,
                                    const TrialVariation& variation) {
  if (trials < 1) throw InvalidArgument(fmt::format("trials: expected >= 1, found {}", trials));
  if (paths < 1 || paths > kPathCount) {
    throw InvalidArgument(
        fmt::format("paths: expected a count in [1, {}], found {}", kPathCount, paths));
  }
  variation.Validate();
  std::vector<TrialScript> scripts;
  scripts.reserve(static_cast<size_t>(trials));
  for (int i = 0; i < trials; ++i) {
    // One stream per trial: a trial's script does not depend on how many
    // trials come before or after it.
    Stream stream(seed, static_cast<uint64_t>(i));
    TrialScript s;
    s.trial = i;
    s.path = i % paths;
    s.duration_s = stream.Between(variation.min_duration_s, variation.max_duration_s);
    s.start_delay_s = stream.Between(variation.min_start_delay_s, variation.max_start_delay_s);
    s.lateral_amplitude_m = stream.Between(0.0, variation.max_lateral_amplitude_m);
    s.lateral_cycles = stream.Between(variation.min_lateral_cycles, variation.max_lateral_cycles);
    s.lateral_phase_rad = stream.Between(0.0, 2.0 * std::numbers::pi);
    s.noise_seed = stream.Bits();
    if (paths > 1 && std::find(variation.switch_trials.begin(), variation.switch_trials.end(), i) !=
                         variation.switch_trials.end()) {
      s.switch_path = (s.path + 1) % paths;
      s.switch_time_s = s.start_delay_s + variation.switch_fraction * s.duration_s;
    }
    scripts.push_back(s);
  }
  return scripts;
}

AdmittanceState PathState(const TrialScript& script, int path, double time_s) {
  script.Validate();
  RequirePath("path", path);
  RequireFinite("time_s", time_s);
  const double s = std::clamp((time_s - script.start_delay_s) / script.duration_s, 0.0, 1.0);
  const double x = kLength * MinJerk(s);
  const double xd = kLength / script.duration_s * MinJerkRate(s);
  const double y = Lateral(script, path, x);
  const double ahead = Lateral(script, path, x + kDiffStep);
  const double behind = Lateral(script, path, x - kDiffStep);
  const double slope = (ahead - behind) / (2.0 * kDiffStep);
  const double curvature = (ahead - 2.0 * y + behind) / (kDiffStep * kDiffStep);
  AdmittanceState state;
  state.pose = Vector(x, y, std::atan(slope));
  state.velocity = Vector(xd, slope * xd, curvature / (1.0 + slope * slope) * xd);
  return state;
}

AdmittanceState IntendedState(const TrialScript& script, double time_s) {
  const AdmittanceState first = PathState(script, script.path, time_s);
  if (script.switch_path < 0 || time_s <= script.switch_time_s) return first;
  const AdmittanceState second = PathState(script, script.switch_path, time_s);
  const double s = std::min((time_s - script.switch_time_s) / kSwitchBlendS, 1.0);
  const double b = MinJerk(s), rate = MinJerkRate(s) / kSwitchBlendS;
  AdmittanceState blended;
  blended.pose = (1.0 - b) * first.pose + b * second.pose;
  blended.velocity =
      (1.0 - b) * first.velocity + b * second.velocity + rate * (second.pose - first.pose);
  return blended;
}

void PartnerParameters::Validate() const {
  RequireNonNegative("PartnerParameters.kp_n_per_m", kp_n_per_m);
  RequireNonNegative("PartnerParameters.kd_n_s_per_m", kd_n_s_per_m);
  RequireNonNegative("PartnerParameters.kp_nm_per_rad", kp_nm_per_rad);
  RequireNonNegative("PartnerParameters.kd_nm_s_per_rad", kd_nm_s_per_rad);
  RequirePositive("PartnerParameters.max_force_n", max_force_n);
  RequirePositive("PartnerParameters.max_torque_nm", max_torque_nm);
  RequireNonNegative("PartnerParameters.force_noise_n", force_noise_n);
  RequireNonNegative("PartnerParameters.torque_noise_nm", torque_noise_nm);
  RequirePositive("PartnerParameters.noise_time_constant_s", noise_time_constant_s);
}

void SensorNoise::Validate() const {
  RequireFinite("SensorNoise.height_m", height_m);
  RequireNonNegative("SensorNoise.position_m", position_m);
  RequireNonNegative("SensorNoise.angular_velocity_rad_s", angular_velocity_rad_s);
  RequireNonNegative("SensorNoise.force_n", force_n);
  RequireNonNegative("SensorNoise.torque_nm", torque_nm);
}

void SimulationOptions::Validate() const {
  admittance.Validate();
  law.Validate();
  partner.Validate();
  sensor.Validate();
  RequireNonNegative("SimulationOptions.object_mass_kg", object_mass_kg);
  RequirePositive("SimulationOptions.object_length_m", object_length_m);
  RequirePositive("SimulationOptions.grasp_distance_m", grasp_distance_m);
  if (grasp_distance_m > object_length_m) {
    throw InvalidArgument(fmt::format(
        "SimulationOptions.grasp_distance_m: expected at most the object length {:g} m, found {:g}",
        object_length_m, grasp_distance_m));
  }
  if (control_steps_per_update < 1) {
    throw InvalidArgument(
        fmt::format("SimulationOptions.control_steps_per_update: expected >= 1, found {}",
                    control_steps_per_update));
  }
  RequireNonNegative("SimulationOptions.prediction_horizon_s", prediction_horizon_s);
  RequireNonNegative("SimulationOptions.settle_s", settle_s);
  RequirePositive("SimulationOptions.goal_tolerance_m", goal_tolerance_m);
}

namespace {

// The robot plus the rigid object it holds: the object's mass and its yaw
// inertia about the robot's contact point (a uniform rod whose grasp points
// are symmetric about its centre, grasp_distance / 2 from it) add to the
// rendered M_r. The coupling of translation and rotation through the
// object's off-centre mass (m c = 1.05 kg m for the seed's bumper) is
// neglected (docs/assist.md).
AdmittanceParameters CarriedPlant(const SimulationOptions& o) {
  AdmittanceParameters p = o.admittance;
  const double half = 0.5 * o.grasp_distance_m;
  const double inertia =
      o.object_mass_kg * (o.object_length_m * o.object_length_m / 12.0 + half * half);
  p.mass += Vector(o.object_mass_kg, o.object_mass_kg, inertia).asDiagonal();
  return p;
}

void RequireFiniteOutput(const AssistOutput& out, double time_s) {
  if (!out.predicted.pose.allFinite() || !out.predicted.velocity.allFinite()) {
    throw InvalidArgument(fmt::format(
        "assistant update at t = {:g} s: expected a finite prediction, found a NaN or infinity",
        time_s));
  }
}

}  // namespace

TrialResult SimulateTrial(const TrialScript& script, Assistant* assistant,
                          const SimulationOptions& options) {
  script.Validate();
  options.Validate();
  const AdmittanceParameters plant = CarriedPlant(options);
  const Matrix object_mass = plant.mass - options.admittance.mass;
  const Matrix plant_mass_inverse = plant.mass.inverse();
  const double dt = plant.dt_s;
  const double d = options.grasp_distance_m;
  const PartnerParameters& h = options.partner;
  const SensorNoise& sn = options.sensor;

  AdmittanceSimulator robot(plant, {.pose = PathStart()});
  Stream force_stream(script.noise_seed, 0), sensor_stream(script.noise_seed, 1);
  LowPassNoise noise_x(h.force_noise_n, dt, h.noise_time_constant_s);
  LowPassNoise noise_y(h.force_noise_n, dt, h.noise_time_constant_s);
  LowPassNoise noise_t(h.torque_noise_nm, dt, h.noise_time_constant_s);

  // Both paths of a switch end at the goal at the same time, so the
  // motion ends at start delay + duration either way.
  const double end_s = script.start_delay_s + script.duration_s + options.settle_s;
  if (end_s > kMaxTrialS) {
    throw InvalidArgument(fmt::format(
        "trial {}: start delay + duration + settle time = {:g} s, expected at most {:g} s",
        script.trial, end_s, kMaxTrialS));
  }
  const auto steps = static_cast<long long>(std::ceil(end_s / dt - 1e-9));
  TrialResult result;
  result.trajectory.reserve(static_cast<size_t>(steps));
  result.human_wrench.reserve(static_cast<size_t>(steps));
  result.robot_wrench.reserve(static_cast<size_t>(steps));
  std::vector<Eigen::VectorXd> frames;
  AssistOutput held;
  TrialMetrics& m = result.metrics;
  double tracking_sq = 0.0;

  for (long long n = 0; n < steps; ++n) {
    const double t = static_cast<double>(n) * dt;
    const AdmittanceState& s = robot.state();
    const AdmittanceState want = IntendedState(script, t);

    // The partner's arm at its grasp point (docs/assist.md): PD towards the
    // intended grasp point, PD of the wrist towards the intended yaw.
    const Eigen::Vector2d offset = GraspOffset(s.pose(2), d);
    const Eigen::Vector2d grasp = s.pose.head<2>() + offset;
    const Eigen::Vector2d grasp_want = want.pose.head<2>() + GraspOffset(want.pose(2), d);
    Eigen::Vector2d force = h.kp_n_per_m * (grasp_want - grasp) +
                            h.kd_n_s_per_m * (GraspVelocity(want, d) - GraspVelocity(s, d));
    force += Eigen::Vector2d(noise_x.Next(force_stream), noise_y.Next(force_stream));
    force = Saturate(force, h.max_force_n);
    const double wrist = std::clamp(h.kp_nm_per_rad * (want.pose(2) - s.pose(2)) +
                                        h.kd_nm_s_per_rad * (want.velocity(2) - s.velocity(2)) +
                                        noise_t.Next(force_stream),
                                    -h.max_torque_nm, h.max_torque_nm);
    // The same force at the robot's contact point, with the moment r x F of
    // the 1.1 m lever.
    const Vector human(force(0), force(1), wrist + offset(0) * force(1) - offset(1) * force(0));

    if (n % options.control_steps_per_update == 0) {
      // The wrench sensor sits between the robot and the object: it reads
      // u_h less the object's inertial wrench M_obj xdd.
      const Vector acceleration =
          plant_mass_inverse *
          (human + (held.active ? options.law.RobotInput(held.predicted, s) : Vector::Zero()) -
           plant.damping * s.velocity);
      const Vector sensed = human - object_mass * acceleration;
      Eigen::VectorXd frame(kFrameDim);
      frame << s.pose(0) + sn.position_m * sensor_stream.Gauss(),
          s.pose(1) + sn.position_m * sensor_stream.Gauss(),
          sn.height_m + sn.position_m * sensor_stream.Gauss(),
          sn.angular_velocity_rad_s * sensor_stream.Gauss(),
          sn.angular_velocity_rad_s * sensor_stream.Gauss(),
          s.velocity(2) + sn.angular_velocity_rad_s * sensor_stream.Gauss(),
          sensed(0) + sn.force_n * sensor_stream.Gauss(),
          sensed(1) + sn.force_n * sensor_stream.Gauss(), sn.force_n * sensor_stream.Gauss(),
          sn.torque_nm * sensor_stream.Gauss(), sn.torque_nm * sensor_stream.Gauss(),
          sensed(2) + sn.torque_nm * sensor_stream.Gauss();
      if (assistant != nullptr) {
        held = assistant->Update(frame, t);
        RequireFiniteOutput(held, t);
        for (const std::string& e : held.events) result.events.push_back({t, e});
        m.events += static_cast<int>(held.events.size());
      }
      frames.push_back(std::move(frame));
      result.frame_times_s.push_back(t);
      result.outputs.push_back(held);
    }

    const Vector assist = held.active ? options.law.RobotInput(held.predicted, s) : Vector::Zero();
    const double tracking = (s.pose.head<2>() - want.pose.head<2>()).norm();
    tracking_sq += tracking * tracking;
    m.tracking_max_m = std::max(m.tracking_max_m, tracking);
    const double force_norm = force.norm();
    m.effort_n_s += force_norm * dt;
    m.torque_effort_nm_s += std::abs(human(2)) * dt;
    m.peak_force_n = std::max(m.peak_force_n, force_norm);
    robot.Step(human + assist);
    result.trajectory.push_back(robot.state());
    result.human_wrench.push_back(human);
    result.robot_wrench.push_back(assist);
  }

  result.frames.resize(static_cast<Eigen::Index>(frames.size()), kFrameDim);
  for (size_t k = 0; k < frames.size(); ++k) {
    result.frames.row(static_cast<Eigen::Index>(k)) = frames[k].transpose();
  }
  m.tracking_rms_m = std::sqrt(tracking_sq / static_cast<double>(steps));

  // Settling: the first time after which the object stays near the goal.
  const Eigen::Vector2d goal = PathGoal().head<2>();
  long long last_out = -1;
  for (long long n = 0; n < steps; ++n) {
    const auto& pose = result.trajectory[static_cast<size_t>(n)].pose;
    if ((pose.head<2>() - goal).norm() > options.goal_tolerance_m) last_out = n;
  }
  m.final_goal_error_m = (result.trajectory.back().pose.head<2>() - goal).norm();
  m.reached_goal = last_out < steps - 1;
  m.duration_s = static_cast<double>(m.reached_goal ? last_out + 2 : steps) * dt;

  // Prediction error against the path actually taken, horizon ahead.
  double error_sum = 0.0;
  for (size_t k = 0; k < result.outputs.size(); ++k) {
    if (!result.outputs[k].active) continue;
    const auto index = std::llround((result.frame_times_s[k] + options.prediction_horizon_s) / dt);
    if (index < 1 || index > steps) continue;
    const auto& actual = result.trajectory[static_cast<size_t>(index - 1)].pose;
    error_sum += (result.outputs[k].predicted.pose.head<2>() - actual.head<2>()).norm();
    ++m.predictions;
  }
  if (m.predictions > 0) m.prediction_error_m = error_sum / m.predictions;
  return result;
}

}  // namespace apprentice::assist
