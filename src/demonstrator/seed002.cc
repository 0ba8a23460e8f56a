// SPDX-License-Identifier: Apache-2.0
// The seed-002 scenario (Calinon and Billard): eight subjects, six gestures,
// joint angles at 100 Hz and a hand path at 15 Hz from a 4-DOF arm.
// docs/demonstrator.md "The seed-002 scenario" states every number below.
#include "apprentice/demonstrator/seed002.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/demonstrator/motion.h"
#include "apprentice/demonstrator/random.h"
#include "apprentice/kinematics/ik.h"

namespace apprentice::demonstrator {

namespace {

using kinematics::JointVector;
using kinematics::Radians;

constexpr double kPi = std::numbers::pi;
constexpr int kMaxSubjects = 8;  // section 2: eight volunteers
constexpr int kMaxRepetitions = 100;
constexpr double kReferenceReachM = 0.57;  // the gestures below are sized for this arm
constexpr double kJointNoiseDeg = 1.5;     // section 2: x-sens, 1.5 deg
constexpr double kHandNoiseM = 0.010;      // section 2: stereo vision, 10 mm

// The subjects' ranges (uniform draws per subject).
struct SubjectRanges {
  double upper_arm_m[2] = {0.26, 0.32};
  double forearm_m[2] = {0.24, 0.30};
  double speed[2] = {0.8, 1.25};
  double amplitude[2] = {0.85, 1.15};
  double slant[2] = {-0.2, 0.2};
  double aspect[2] = {0.9, 1.1};
  double plane_deg = 10;               // yaw and tilt of the gesture plane, +/-
  double warp = 0.25;                  // each time-warp coefficient, +/-
  double abduction_deg[2] = {15, 45};  // preferred posture: elbow out
  double rotation_deg[2] = {-10, 20};
};

// Per repetition, around the subject.
struct TrialRanges {
  double duration = 0.08;   // x U(1 - d, 1 + d)
  double amplitude = 0.05;  // x U(1 - a, 1 + a)
  double offset_m = 0.01;   // per axis, +/-
  double warp = 0.08;       // added to each warp coefficient, +/-
};

// A gesture: its path in the gesture frame (a rightwards, b up, c towards the
// subject, metres for the reference arm) as a function of the warped phase u
// in [0, 1], where the gesture frame sits in the shoulder frame, and its
// duration for a subject of speed 1.
struct Gesture {
  std::string name;
  double duration_s = 1;
  Eigen::Vector3d origin;  // shoulder frame, for the reference arm
  std::function<Eigen::Vector3d(double)> path;
};

// Strokes drawn one after the other, each with a minimum-jerk phase (the
// pen stops at the corners of a letter), in time shares proportional to
// their lengths.
struct Stroke {
  std::function<Eigen::Vector2d(double)> at;  // s in [0, 1]
  double length = 1;
};

Eigen::Vector3d Strokes(const std::vector<Stroke>& strokes, double u) {
  double total = 0;
  for (const Stroke& s : strokes) total += s.length;
  double begin = 0;
  for (const Stroke& s : strokes) {
    const double end = begin + s.length / total;
    if (u <= end || &s == &strokes.back()) {
      const double tau = std::clamp((u - begin) / (end - begin), 0.0, 1.0);
      const Eigen::Vector2d p = s.at(MinimumJerk(tau));
      return {p.x(), p.y(), 0.0};
    }
    begin = end;
  }
  return Eigen::Vector3d::Zero();
}

Stroke Line(Eigen::Vector2d from, Eigen::Vector2d to) {
  return {[from, to](double s) { return Eigen::Vector2d(from + s * (to - from)); },
          (to - from).norm()};
}

// An elliptic arc about `centre` with semi-axes (ra, rb) from angle a0 to a1.
Stroke Arc(Eigen::Vector2d centre, double ra, double rb, double a0, double a1) {
  const double mean_radius = 0.5 * (ra + rb);
  return {[=](double s) {
            const double a = a0 + s * (a1 - a0);
            return Eigen::Vector2d(centre.x() + ra * std::cos(a), centre.y() + rb * std::sin(a));
          },
          mean_radius * std::abs(a1 - a0)};
}

// 0 -> 1 over the first `ramp` of the phase and 1 -> 0 over the last, with
// the minimum-jerk profile: oscillations start and end at rest.
double Envelope(double u, double ramp) {
  return MinimumJerk(u / ramp) * MinimumJerk((1.0 - u) / ramp);
}

// Letter strokes: 16 cm high, 12 cm wide, centred on the gesture origin.
constexpr double kLetterH = 0.16, kLetterW = 0.12;

const std::vector<Gesture>& Gestures() {
  static const std::vector<Gesture> gestures = [] {
    const double h = kLetterH / 2, w = kLetterW / 2;
    std::vector<Gesture> g;
    // A: up the left leg to the apex, down the right leg, back up half of it
    // and across the bar.
    const std::vector<Stroke> a{Line({-w, -h}, {0, h}), Line({0, h}, {w, -h}),
                                Line({w, -h}, {w / 2, 0}), Line({w / 2, 0}, {-w / 2, 0})};
    g.push_back({"A", 3.0, {0.38, -0.08, -0.02}, [a](double u) { return Strokes(a, u); }});
    // B: up the stem, the upper bowl (80 % of the width) down to the middle,
    // the lower bowl (the full width) down to the foot.
    const std::vector<Stroke> b{Line({-w, -h}, {-w, h}),
                                Arc({-w, h / 2}, 1.6 * w, h / 2, kPi / 2, -kPi / 2),
                                Arc({-w, -h / 2}, 2.0 * w, h / 2, kPi / 2, -kPi / 2)};
    g.push_back({"B", 4.0, {0.38, -0.08, -0.02}, [b](double u) { return Strokes(b, u); }});
    // C: one arc from the upper right, over the top and round the left, to
    // the lower right (270 deg).
    const std::vector<Stroke> c{Arc({0, 0}, w, h, kPi / 4, 7 * kPi / 4)};
    g.push_back({"C", 2.2, {0.38, -0.08, -0.02}, [c](double u) { return Strokes(c, u); }});
    // Waving goodbye: the hand raised beside the head swings left and right
    // about the elbow, +/- 20 deg of a 27 cm forearm, three cycles: a
    // horizontal arc sagging 1.6 cm at its ends.
    g.push_back({"wave", 2.5, {0.15, -0.22, 0.18}, [](double u) {
                   const double phi = Radians(20) * Envelope(u, 0.15) * std::sin(2 * kPi * 3 * u);
                   constexpr double r = 0.27;
                   return Eigen::Vector3d(r * std::sin(phi), r * (std::cos(phi) - 1.0), 0.0);
                 }});
    // Knocking on a door in front: three knocks, each 6 cm towards the door
    // and back on a small loop (2.5 cm up on the way back): a 2-D path in the
    // vertical plane of the knock.
    g.push_back({"knock", 1.8, {0.40, -0.10, 0.05}, [](double u) {
                   const double e = Envelope(u, 0.12);
                   const double phase = 2 * kPi * 3 * u;
                   return Eigen::Vector3d(0.0, 0.025 * e * std::sin(phase),
                                          -0.06 * e * 0.5 * (1.0 - std::cos(phase)));
                 }});
    // Drinking: from the table to the mouth (35 % of the time), drink (30 %:
    // a 1 cm tilt towards the mouth and back), back down to the table. The
    // gesture frame's a axis points from the table to the mouth here (the
    // placement below): a nearly straight 1-D path bowed 4 cm forward.
    g.push_back({"drink", 4.5, {0.30, -0.05, -0.30}, [](double u) {
                   double s = 0;
                   if (u < 0.35) {
                     s = MinimumJerk(u / 0.35);
                   } else if (u < 0.65) {
                     s = 1.0 + 0.02 * std::sin(kPi * (u - 0.35) / 0.30);
                   } else {
                     s = 1.0 - MinimumJerk((u - 0.65) / 0.35);
                   }
                   return Eigen::Vector3d(s, 0.0, 0.04 * std::sin(kPi * std::clamp(s, 0.0, 1.0)));
                 }});
    return g;
  }();
  return gestures;
}

// Where the drink goes: the hand holding the glass below the mouth.
const Eigen::Vector3d kMouth(0.15, 0.12, 0.08);

// The gesture frame's axes in the shoulder frame: letters, wave and knock
// are drawn facing the subject (a to the subject's right = -y, b up = z,
// c towards the subject = -x); the drink's a runs from the table to the
// mouth (its length included: the path's a goes 0 ... 1), c away from the
// body.
Eigen::Matrix3d Basis(const Gesture& g) {
  Eigen::Matrix3d m;
  if (g.name == "drink") {
    const Eigen::Vector3d along = kMouth - g.origin;
    const Eigen::Vector3d side = along.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d out = side.cross(along.normalized());
    m.col(0) = along;
    m.col(1) = side;
    m.col(2) = out.x() >= 0 ? out : Eigen::Vector3d(-out);  // bowed forward
    return m;
  }
  m.col(0) = -Eigen::Vector3d::UnitY();
  m.col(1) = Eigen::Vector3d::UnitZ();
  m.col(2) = -Eigen::Vector3d::UnitX();
  return m;
}

double In(Rng& rng, const double (&range)[2]) { return rng.Uniform(range[0], range[1]); }

Seed002Subject DrawSubject(uint64_t seed, int index) {
  const SubjectRanges r;
  Rng rng(DeriveSeed(seed, "subject", "seed002", static_cast<uint64_t>(index)));
  Seed002Subject s;
  s.name = fmt::format("s{}", index);
  s.arm.upper_arm_m = In(rng, r.upper_arm_m);
  s.arm.forearm_m = In(rng, r.forearm_m);
  s.speed = In(rng, r.speed);
  s.amplitude = In(rng, r.amplitude);
  s.slant = In(rng, r.slant);
  s.aspect = In(rng, r.aspect);
  s.plane_yaw_rad = Radians(rng.Uniform(-r.plane_deg, r.plane_deg));
  s.plane_tilt_rad = Radians(rng.Uniform(-r.plane_deg, r.plane_deg));
  s.warp1 = rng.Uniform(-r.warp, r.warp);
  s.warp2 = rng.Uniform(-r.warp, r.warp);
  s.preferred = JointVector(Radians(45), Radians(In(rng, r.abduction_deg)),
                            Radians(In(rng, r.rotation_deg)), Radians(70));
  return s;
}

// The warped phase u(tau) = tau + sum_k a_k sin(2 pi k tau) / (2 pi k): u(0) =
// 0, u(1) = 1, du/dtau = 1 + sum_k a_k cos(2 pi k tau) > 0 for |a_1| + |a_2|
// < 1, so the path is followed in order at a speed that varies along it.
double Warp(double tau, double a1, double a2) {
  return tau + a1 * std::sin(2 * kPi * tau) / (2 * kPi) + a2 * std::sin(4 * kPi * tau) / (4 * kPi);
}

struct Job {
  size_t gesture = 0;
  int subject = 0;  // 1-based
  int repetition = 0;
};

FrameMatrix ToFrames(const Eigen::MatrixXd& m) { return FrameMatrix(m); }

Demonstration Run(const Seed002Options& options, const Seed002Subject& subject, const Job& job) {
  const Gesture& g = Gestures()[job.gesture];
  const TrialRanges tr;
  const std::string kind = fmt::format("seed002 {}", subject.name);
  Rng rng(DeriveSeed(options.seed, g.name, kind, static_cast<uint64_t>(job.repetition)));
  const double scale = (subject.arm.upper_arm_m + subject.arm.forearm_m) / kReferenceReachM;
  const double duration =
      g.duration_s / subject.speed * rng.Uniform(1.0 - tr.duration, 1.0 + tr.duration);
  const double size =
      scale * subject.amplitude * rng.Uniform(1.0 - tr.amplitude, 1.0 + tr.amplitude);
  Eigen::Vector3d offset;
  for (int k = 0; k < 3; ++k) offset(k) = rng.Uniform(-tr.offset_m, tr.offset_m);
  const double a1 = subject.warp1 + rng.Uniform(-tr.warp, tr.warp);
  const double a2 = subject.warp2 + rng.Uniform(-tr.warp, tr.warp);

  // The subject's style in the gesture frame: slant and aspect, then the
  // plane turned by the subject's yaw (about z) and tilt (about the plane's
  // horizontal axis).
  Eigen::Matrix3d style = Eigen::Matrix3d::Identity();
  style(0, 1) = subject.slant;
  style(1, 1) = subject.aspect;
  const Eigen::Matrix3d basis = Basis(g);
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(subject.plane_yaw_rad, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(subject.plane_tilt_rad, basis.col(0).normalized()))
          .toRotationMatrix();
  const Eigen::Vector3d origin = scale * g.origin + offset;
  auto hand_at = [&](double t) -> Eigen::Vector3d {
    const double u = Warp(std::clamp(t / duration, 0.0, 1.0), a1, a2);
    Eigen::Vector3d local = g.path(u);
    if (g.name == "drink") {
      // The drink's a axis is the table-to-mouth vector itself (scaled with
      // the arm, not with the amplitude: the mouth is where it is).
      return origin + turn * (scale * (basis.col(0) * local(0)) + size * (basis.col(2) * local(2)));
    }
    return origin + turn * (size * (basis * (style * local)));
  };

  // The joints at 100 Hz from the inverse kinematics of the hand path.
  const auto joint_frames =
      static_cast<Eigen::Index>(std::floor(duration * kSeed002JointRateHz + 1e-9)) + 1;
  Eigen::MatrixXd targets(joint_frames, 3);
  for (Eigen::Index f = 0; f < joint_frames; ++f) {
    targets.row(f) = hand_at(static_cast<double>(f) / kSeed002JointRateHz).transpose();
  }
  const kinematics::IkOptions ik{.preferred = subject.preferred};
  const std::vector<kinematics::IkResult> solved =
      kinematics::SolvePositionPath(subject.arm, targets, subject.preferred, ik);
  Eigen::MatrixXd theta(joint_frames, kinematics::kArmJoints);
  for (Eigen::Index f = 0; f < joint_frames; ++f) {
    theta.row(f) = solved[static_cast<size_t>(f)].joints.transpose();
  }

  // The sensors. The hand at 15 Hz is the forward kinematics of the joints
  // linearly interpolated between their 100 Hz frames (at the instants the
  // two clocks share, every 0.2 s, it is exactly that of a joint frame).
  Rng sensor(
      DeriveSeed(options.seed, g.name, kind + " sensors", static_cast<uint64_t>(job.repetition)));
  const double joint_sd = options.noise ? kJointNoiseDeg : 0.0;
  const double hand_sd = options.noise ? kHandNoiseM : 0.0;
  Eigen::MatrixXd joints(joint_frames, kinematics::kArmJoints);
  for (Eigen::Index f = 0; f < joint_frames; ++f) {
    for (int k = 0; k < kinematics::kArmJoints; ++k) {
      joints(f, k) = theta(f, k) * 180.0 / kPi + joint_sd * sensor.Normal();
    }
  }
  const auto hand_frames =
      static_cast<Eigen::Index>(std::floor(duration * kSeed002HandRateHz + 1e-9)) + 1;
  Eigen::MatrixXd hand(hand_frames, 3);
  const auto rate_j = static_cast<int64_t>(kSeed002JointRateHz);
  const auto rate_h = static_cast<int64_t>(kSeed002HandRateHz);
  for (Eigen::Index j = 0; j < hand_frames; ++j) {
    const int64_t ticks = static_cast<int64_t>(j) * rate_j;  // in units of 1 / (15 x 100) s
    auto f = static_cast<Eigen::Index>(ticks / rate_h);
    double frac = static_cast<double>(ticks % rate_h) / static_cast<double>(rate_h);
    if (f >= joint_frames - 1) {
      f = joint_frames - 1;
      frac = 0;
    }
    JointVector q = theta.row(f).transpose();
    if (frac > 0) q += frac * (theta.row(f + 1).transpose() - q);
    const Eigen::Vector3d x = kinematics::HandPosition(subject.arm, q);
    for (int k = 0; k < 3; ++k) hand(j, k) = x(k) + hand_sd * sensor.Normal();
  }

  Demonstration d;
  d.id = fmt::format("{}-{}-r{}", g.name, subject.name, job.repetition);
  d.subject = subject.name;
  d.trial = job.repetition;
  d.metadata["scenario"] = "seed002";
  d.metadata["class"] = g.name;
  d.metadata["repetition"] = std::to_string(job.repetition);
  d.metadata["split"] = job.subject <= (options.subjects + 1) / 2 ? "train" : "test";
  d.metadata["upper_arm_m"] = fmt::format("{:.4f}", subject.arm.upper_arm_m);
  d.metadata["forearm_m"] = fmt::format("{:.4f}", subject.arm.forearm_m);
  d.metadata["generator"] = std::string(kSeed002Generator);
  d.metadata["seed"] = std::to_string(options.seed);
  d.streams.emplace_back(
      std::string(kSeed002JointStream),
      TimeSeries::WithRate(ToFrames(joints), Seed002JointChannels(), kSeed002JointRateHz));
  d.streams.emplace_back(
      std::string(kSeed002HandStream),
      TimeSeries::WithRate(ToFrames(hand), Seed002HandChannels(), kSeed002HandRateHz));
  return d;
}

void CheckRange(std::string_view name, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    throw InvalidArgument(
        fmt::format("seed002 {}: expected {} to {}, found {}", name, lo, hi, value));
  }
}

}  // namespace

const std::vector<std::string>& Seed002Gestures() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Gesture& g : Gestures()) out.push_back(g.name);
    return out;
  }();
  return names;
}

const std::vector<Channel>& Seed002JointChannels() {
  static const std::vector<Channel> channels = [] {
    std::vector<Channel> out;
    for (const auto name : kinematics::JointNames()) {
      out.push_back({fmt::format("joint_{}", name), "deg"});
    }
    return out;
  }();
  return channels;
}

const std::vector<Channel>& Seed002HandChannels() {
  static const std::vector<Channel> channels{{"hand_x", "m"}, {"hand_y", "m"}, {"hand_z", "m"}};
  return channels;
}

std::vector<Seed002Subject> Seed002Subjects(uint64_t seed, int subjects) {
  CheckRange("subjects", subjects, 1, kMaxSubjects);
  std::vector<Seed002Subject> out;
  for (int s = 1; s <= subjects; ++s) out.push_back(DrawSubject(seed, s));
  return out;
}

Dataset GenerateSeed002(const Seed002Options& options) {
  CheckRange("repetitions", options.repetitions, 1, kMaxRepetitions);
  const std::vector<Seed002Subject> subjects = Seed002Subjects(options.seed, options.subjects);
  std::vector<Job> jobs;
  for (int s = 1; s <= options.subjects; ++s) {
    for (size_t g = 0; g < Gestures().size(); ++g) {
      for (int r = 1; r <= options.repetitions; ++r) jobs.push_back({g, s, r});
    }
  }
  std::vector<Demonstration> out(jobs.size());
  // Each recording has its own random streams and writes its own slot: the
  // thread count does not change a byte.
  ParallelFor(static_cast<int64_t>(jobs.size()), 0, [&](int64_t j) {
    const Job& job = jobs[static_cast<size_t>(j)];
    out[static_cast<size_t>(j)] = Run(options, subjects[static_cast<size_t>(job.subject - 1)], job);
  });
  std::vector<StreamDefinition> streams{
      {std::string(kSeed002JointStream), Seed002JointChannels(), kSeed002JointRateHz},
      {std::string(kSeed002HandStream), Seed002HandChannels(), kSeed002HandRateHz}};
  return Dataset("seed002", std::move(streams), {}, std::move(out));
}

}  // namespace apprentice::demonstrator
