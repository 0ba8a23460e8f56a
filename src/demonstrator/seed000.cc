// SPDX-License-Identifier: Apache-2.0
// The seed-000 scenario (Patel et al.): six objects, six activities over 19
// action primitives, a hand-object tracker's Table 2 features at 30 Hz.
// docs/demonstrator.md "The seed-000 scenario" states every number below.
#include "apprentice/demonstrator/seed000.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/motion.h"
#include "apprentice/demonstrator/random.h"
#include "apprentice/demonstrator/sensors.h"
#include "apprentice/demonstrator/subject.h"

namespace apprentice::demonstrator {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRateHz = 30.0;  // section 7: video and depth at 30 frames per second
constexpr int kJoints = 4;        // Table 2: fgrJnt0_P, fgrJnt0_Y, fgrJnt1_P, fgrJnt2_P
constexpr int kMaxRepetitions = 100;
constexpr int kMaxChains = 1000;
constexpr int kMinChainLength = 2;

using Joints = std::array<double, kJoints>;

// ---------------------------------------------------------------------------
// The scene: where things are (table frame of pbd::Workbench: x along the
// table, y away from the user, z up, z = 0 on the table), and the tracker.

struct Scene {
  Eigen::Vector3d mouth{0.60, -0.10, 0.42};      // the user's mouth
  Eigen::Vector3d receiver{0.66, 0.72, 0.24};    // the other person's hand (HANDOVER)
  Eigen::Vector3d pour_target{-0.16, 0.0, 0.0};  // the receiving glass, from the object
  Eigen::Vector3d stir_cup{0.13, 0.05, 0.0};     // the cup stirred in, from the spoon
  double cup_rim_m = 0.09;
  double home_jitter_m = 0.03;                // objects stand within this of their home
  double target_jitter_m = 0.02;              // mouth, receiver, targets: within this
  double rest_s_min = 0.3, rest_s_max = 0.8;  // still hand before APPRH / after RETRT
  double tempo = 0.15;    // per-recording duration factor U(1 - t, 1 + t) (Fig. 5)
  double palm_m = 0.025;  // palm centre to the grasped surface
  // The final approach and the grasp's closing and holding times are the
  // demonstrator's (config.h ReachConfig, GraspConfig).
  double lift_s = 0.7, put_s = 0.8, open_s = 0.45;
  double release_back_m = 0.015;
  double pour_roll_min_deg = 80, pour_roll_max_deg = 110, pour_turn_s = 0.8;
  double pour_hold_min_s = 0.6, pour_hold_max_s = 1.4, pour_more_deg = 8, untilt_s = 0.8;
  double pour_side_m = 0.10, pour_up_m = 0.05;
  double drink_tilt_min_deg = 35, drink_tilt_max_deg = 60, drink_turn_s = 0.7;
  double drink_hold_min_s = 0.8, drink_hold_max_s = 1.6, drink_more_deg = 8;
  double shift_min_m = 0.18, shift_max_m = 0.30;
  double hold_min_s = 0.5, hold_max_s = 1.0, tug_m = 0.006;
  double dip_pitch_deg = 50, dip_depth_m = 0.05;
  double stir_radius_min_m = 0.012, stir_radius_max_m = 0.022;
  int stir_cycles_min = 3, stir_cycles_max = 5;
  double stir_period_min_s = 0.55, stir_period_max_s = 0.8, stir_wrist_deg = 6;
  double shake_min_m = 0.025, shake_max_m = 0.045;
  int shake_cycles_min = 4, shake_cycles_max = 7;
  double shake_hz_min = 2.5, shake_hz_max = 3.5, shake_wrist_deg = 10;
  // Per subject (s1 ... s4): grasp height above the grasp's nominal point.
  std::array<double, 4> grasp_shift_m{0.0, 0.012, -0.010, 0.006};
  // Finger postures (deg): MCP pitch, MCP yaw (spread), PIP pitch, DIP pitch.
  Joints rest_deg{20, 6, 25, 12};
  Joints open_deg{5, 14, 6, 3};
  Joints pinch_deg{30, 0, 35, 20};
  // A wrap grasp's flexion split over MCP, PIP, DIP (the glove flexion of
  // ContactFlexion is their sum); spread of side and top grasps.
  std::array<double, 3> wrap_share{0.45, 0.35, 0.20};
  double joint_gain = 2.5;  // joint angles summed / glove flexion
  double side_spread_deg = 3, top_spread_deg = 12, top_wrap_factor = 1.6;
};

// The tracker (Oikonomidis et al. 2011a/b on Kinect depth): what it reports
// besides the truth. Per recording a position offset; per frame a slow
// Gauss-Markov error and white jitter; more jitter on what the other hides
// (the fingers and the object while the object is held).
struct Tracker {
  double hand_bias_mm = 5, hand_wander_mm = 4, hand_wander_s = 0.5, hand_jitter_mm = 2;
  double hand_ori_deg = 3, hand_ori_s = 0.3, hand_ori_jitter_deg = 1;
  double finger_deg = 4, finger_s = 0.3, finger_jitter_deg = 2;
  double object_bias_mm = 3, object_wander_mm = 2, object_wander_s = 0.5, object_jitter_mm = 1.5;
  double object_ori_deg = 2, object_ori_s = 0.3, object_ori_jitter_deg = 0.7;
  double occluded_factor = 1.5;
};

// Per-trial variation of durations (the repetitions of Fig. 5 differ),
// amplitudes, placement and hand orientation.
VariationConfig Variation() {
  VariationConfig v;
  v.duration = 0.2;
  v.amplitude = 0.15;
  v.orientation_deg = 6;
  return v;
}

// ---------------------------------------------------------------------------
// Helpers.

std::string Join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? std::string(separator) : "") + items[i];
  return out;
}

bool IsGraspCode(std::string_view code) { return code.substr(0, 2) == "GR"; }

Pose Compose(const Pose& a, const Pose& b) {
  return {a.position + a.orientation * b.position, (a.orientation * b.orientation).normalized()};
}
Pose Inverse(const Pose& a) {
  const Eigen::Quaterniond qi = a.orientation.conjugate();
  return {-(qi * a.position), qi};
}

// Where an object is while nobody holds it (its centre).
struct ObjectState {
  Pose pose;
};

// One labelled stretch of the plan.
struct Boundary {
  double end_s = 0;
  int32_t primitive = 0;
  int32_t activity = 0;
  size_t object = 0;
};

// What one recording does.
struct Job {
  size_t subject = 0;
  int repetition = 0;                                 // 1-based
  std::vector<std::pair<size_t, std::string>> steps;  // (object, activity)
  std::string id, kind;
  uint64_t index = 0;
};

// The plan of one recording: the hand, the fingers, where the object is held,
// and the labels.
class Plan {
 public:
  Plan(const DemonstratorConfig& config, const SubjectProfile& subject, size_t subject_index,
       Rng& rng)
      : config_(config),
        variation_(Variation()),
        subject_(subject),
        subject_index_(subject_index),
        rng_(rng) {
    // One tempo per recording (BOTTLE 1 of Fig. 5 is quicker than the other
    // three), on top of each primitive's own variation.
    pace_ = subject;
    pace_.speed = subject.speed / rng_.Uniform(1.0 - scene_.tempo, 1.0 + scene_.tempo);
    const Vec3& r = config.hand.rest_position_m;
    rest_ = {Eigen::Vector3d(r[0], r[1], r[2]), FromRpyDeg(config.hand.rest_rpy_deg)};
    hand_ = PoseTrack({RestPosition(), rest_.orientation});
    for (size_t k = 0; k < fingers_.size(); ++k) fingers_[k] = ScalarTrack(scene_.rest_deg[k]);
  }

  const std::vector<Boundary>& boundaries() const { return boundaries_; }
  double end_time() const { return hand_.end_time(); }

  void Rest() { HoldAll(rng_.Uniform(scene_.rest_s_min, scene_.rest_s_max)); }

  // APPRH, the activity's primitives, RETRT.
  void Perform(const Seed000Object& object, size_t object_index, std::string_view activity,
               const std::vector<std::string>& sequence, int32_t activity_label,
               const LabelVocabulary& primitives, const LabelVocabulary& activities,
               ObjectState& state);

  Pose HandAt(double t) const { return hand_.At(t); }
  Joints FingersAt(double t) const {
    Joints out{};
    for (size_t k = 0; k < out.size(); ++k) out[k] = fingers_[k](t);
    return out;
  }

  // Where object `o` is at t given the true hand pose there.
  Pose ObjectAt(size_t o, double t, const Pose& hand) const {
    const auto& events = holds_.at(o);
    const Pose* free = &initial_.at(o);
    for (const Hold& h : events) {
      if (t < h.from) break;
      if (t < h.to) return Compose(hand, h.grip);
      free = &h.released;
    }
    return *free;
  }
  bool Held(size_t o, double t) const {
    for (const Hold& h : holds_.at(o)) {
      if (t >= h.from && t < h.to) return true;
    }
    return false;
  }
  void Place(size_t o, const Pose& pose) { initial_.emplace(o, pose); }

 private:
  struct Hold {
    double from = 0, to = 0;
    Pose grip;      // hand -> object
    Pose released;  // where it stays afterwards
  };

  double Duration(double base_s) { return TrialDuration(base_s, pace_, variation_, rng_); }
  double Amplitude(double base) { return TrialAmplitude(base, variation_, rng_); }
  double In(double lo, double hi) { return rng_.Uniform(lo, hi); }
  Eigen::Vector3d Jitter(double radius) {
    const Eigen::Vector2d d = PointInDisc(radius, rng_);
    return {d.x(), d.y(), 0.0};
  }
  // A canonical orientation turned by a heading error about world z and a
  // tilt about world x: nobody grasps exactly the same way twice.
  Eigen::Quaterniond Orientation(const Vec3& rpy_deg) {
    const double o = variation_.orientation_deg * kDeg;
    const double heading = rng_.Uniform(-o, o);
    const double tilt = rng_.Uniform(-0.5 * o, 0.5 * o);
    return (AxisAngle(Eigen::Vector3d::UnitZ(), heading) *
            AxisAngle(Eigen::Vector3d::UnitX(), tilt) * FromRpyDeg(rpy_deg))
        .normalized();
  }

  void HoldAll(double duration) {
    hand_.Hold(duration);
    Sync();
  }
  // Every track holds until the latest one ends.
  void Sync() {
    double end = hand_.end_time();
    for (const auto& f : fingers_) end = std::max(end, f.end_time());
    hand_.HoldUntil(end);
    for (auto& f : fingers_) f.HoldUntil(end);
  }
  // Where the hand rests: the demonstrator's rest pose, jittered each time.
  Eigen::Vector3d RestPosition() {
    Eigen::Vector3d p = rest_.position;
    for (size_t k = 0; k < 3; ++k) {
      p(static_cast<Eigen::Index>(k)) +=
          rng_.Uniform(-0.5, 0.5) * config_.variation.rest_position_m[k];
    }
    return p;
  }
  void MoveFingers(const Joints& target, double duration) {
    for (size_t k = 0; k < fingers_.size(); ++k) fingers_[k].MoveTo(target[k], duration);
  }
  // A minimum-jerk move of the hand; past 0.1 m through a via point above the
  // midpoint pushed sideways by the subject's curvature (motion.h).
  void Reach(const Pose& target, bool via) {
    const Eigen::Vector3d from = hand_.last_pose().position;
    const Eigen::Vector3d d = target.position - from;
    const double distance = d.norm();
    const double duration = std::max(Duration(ReachDuration(distance, config_.reach)),
                                     1.875 * distance / config_.reach.max_speed_m_s);
    const double lift = Amplitude(config_.reach.clearance_m);
    const double sideways = Amplitude(subject_.curvature_m);
    std::optional<Eigen::Vector3d> point;
    if (via && distance > 0.1) {
      Eigen::Vector3d right(d.y(), -d.x(), 0.0);
      right = right.norm() > 1e-6 ? right.normalized() : Eigen::Vector3d::Zero();
      point = 0.5 * (from + target.position) + Eigen::Vector3d(0, 0, lift) + right * sideways;
    }
    hand_.MoveTo(target, duration, point);
  }
  void Mark(std::string_view primitive, int32_t activity, size_t object,
            const LabelVocabulary& primitives) {
    Sync();
    boundaries_.push_back({.end_s = hand_.end_time(),
                           .primitive = primitives.Id(primitive),
                           .activity = activity,
                           .object = object});
  }

  // The hand pose of `grasp` on `object` standing (or lying) at `pose`, and
  // the direction it comes from (unit, towards the object).
  std::pair<Pose, Eigen::Vector3d> GraspPose(const Seed000Object& object, const Pose& pose,
                                             std::string_view grasp);
  Joints GraspFingers(const Seed000Object& object, std::string_view grasp) const;

  const DemonstratorConfig& config_;
  Scene scene_;
  VariationConfig variation_;
  const SubjectProfile& subject_;
  SubjectProfile pace_;
  size_t subject_index_;
  Rng& rng_;
  Pose rest_;
  PoseTrack hand_;
  std::array<ScalarTrack, kJoints> fingers_;
  std::vector<Boundary> boundaries_;
  std::map<size_t, Pose> initial_;
  std::map<size_t, std::vector<Hold>> holds_;
};

std::pair<Pose, Eigen::Vector3d> Plan::GraspPose(const Seed000Object& object, const Pose& pose,
                                                 std::string_view grasp) {
  const auto& hand = config_.hand;
  const double shift = scene_.grasp_shift_m[subject_index_ % scene_.grasp_shift_m.size()];
  const double r = 0.5 * object.diameter_m;
  // The object's base centre (pose is its centre).
  const Eigen::Vector3d base =
      pose.position - Eigen::Vector3d(0, 0, object.lying ? 0 : 0.5 * object.height_m);
  if (grasp == "GRPIN") {
    // Thumb and fingertips on the handle's end nearest the user, from above,
    // fingertips pitched down.
    const Eigen::Vector3d axis = pose.orientation * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d end = pose.position - axis * (0.3 * object.height_m);
    const Eigen::Quaterniond q = Orientation({0, 30, 90});
    return {{end + Eigen::Vector3d(0, -0.02, 0.045 + 0.3 * shift), q}, -Eigen::Vector3d::UnitZ()};
  }
  if (grasp == "GRTOP") {
    // Palm down over the top (the rim, the cap, the lid).
    const Eigen::Quaterniond q = Orientation(hand.top_rpy_deg);
    const Eigen::Vector3d top = base + Eigen::Vector3d(0, -0.01, object.height_m + scene_.palm_m);
    return {{top, q}, -Eigen::Vector3d::UnitZ()};
  }
  // A side grasp from the user's side, thumb up, at the middle or near the
  // bottom of the body; the subject's grasp height moves it.
  const double fraction = grasp == "GRBOT" ? 0.22 : 0.5;
  const double h = std::clamp(fraction * object.height_m + shift, 0.02, object.height_m - 0.02);
  const Eigen::Quaterniond q = Orientation(hand.side_rpy_deg);
  Eigen::Vector3d forward = q * Eigen::Vector3d::UnitX();
  forward.z() = 0;
  forward.normalize();
  const Eigen::Vector3d palm = base + Eigen::Vector3d(0, 0, h) - forward * (r + scene_.palm_m);
  return {{palm, q}, forward};
}

Joints Plan::GraspFingers(const Seed000Object& object, std::string_view grasp) const {
  if (grasp == "GRPIN") return scene_.pinch_deg;
  const bool top = grasp == "GRTOP";
  // The glove flexion at first contact of index, middle and ring (the
  // fingers Table 2 tracks) around the grasped width, from the subject's
  // hand length (subject.h), plus the squeeze of a firm grip.
  const double width = top ? scene_.top_wrap_factor * object.diameter_m : object.diameter_m;
  const Fingers contact = ContactFlexion(config_.hand, subject_.hand_length_m, width);
  const double flexion =
      scene_.joint_gain * ((contact[1] + contact[2] + contact[3]) / 3.0 + config_.hand.squeeze_deg);
  return {scene_.wrap_share[0] * flexion, top ? scene_.top_spread_deg : scene_.side_spread_deg,
          scene_.wrap_share[1] * flexion, scene_.wrap_share[2] * flexion};
}

void Plan::Perform(const Seed000Object& object, size_t o, std::string_view activity,
                   const std::vector<std::string>& sequence, int32_t label,
                   const LabelVocabulary& primitives, const LabelVocabulary& activities,
                   ObjectState& state) {
  const int32_t apprh = activities.Id("APPRH");
  const int32_t retrt = activities.Id("RETRT");
  const std::string& grasp = sequence.front();
  auto [grip_pose, approach] = GraspPose(object, state.pose, grasp);
  const Joints closed = GraspFingers(object, grasp);

  // APPRH: reach to the pre-grasp pose with the fingers pre-shaping, then
  // the final straight approach.
  const Pose pre{grip_pose.position - approach * Amplitude(config_.reach.approach_m),
                 grip_pose.orientation};
  const double t_reach = hand_.end_time();
  Reach(pre, true);
  MoveFingers(scene_.open_deg, 0.8 * (hand_.end_time() - t_reach));
  Sync();
  hand_.MoveTo(grip_pose, Duration(config_.reach.approach_s));
  Mark("APPRH", apprh, o, primitives);

  Pose carry;      // the hand pose the object is carried in
  Pose home_hand;  // the hand pose that puts the object back where it was
  Hold hold;
  for (const std::string& p : sequence) {
    const Pose now = hand_.last_pose();
    if (IsGraspCode(p)) {
      MoveFingers(closed, Duration(config_.operations.grasp.close_s));
      Sync();
      HoldAll(Duration(config_.operations.grasp.hold_s));
      hold.from = hand_.end_time();
      hold.grip = Compose(Inverse(hand_.last_pose()), state.pose);
      home_hand = hand_.last_pose();
    } else if (p == "LIFT") {
      Eigen::Vector3d up(0, 0, Amplitude(subject_.lift_height_m));
      if (activity == "POUR") {
        // Up and over towards the glass beside the object.
        const Eigen::Vector3d side =
            scene_.pour_target.normalized() * Amplitude(scene_.pour_side_m);
        up += side + Eigen::Vector3d(0, 0, Amplitude(scene_.pour_up_m));
      }
      hand_.MoveTo({now.position + up, now.orientation}, Duration(scene_.lift_s));
      carry = hand_.last_pose();
    } else if (p == "TILT") {
      // POUR: roll about the hand's roll axis (pronation, the top towards
      // the glass); DRINK: about the yaw axis (world x in a side grasp), the
      // top towards the mouth. Then hold while the liquid flows.
      const bool pour = activity == "POUR";
      const double angle = (pour ? -In(scene_.pour_roll_min_deg, scene_.pour_roll_max_deg)
                                 : In(scene_.drink_tilt_min_deg, scene_.drink_tilt_max_deg)) *
                           subject_.roll_factor * kDeg;
      const Eigen::Vector3d axis = pour ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
      const double more = (pour ? -scene_.pour_more_deg : scene_.drink_more_deg) * kDeg;
      const Eigen::Quaterniond tilted = (now.orientation * AxisAngle(axis, angle)).normalized();
      const Eigen::Quaterniond further = (tilted * AxisAngle(axis, more)).normalized();
      hand_.MoveTo({now.position, tilted},
                   Duration(pour ? scene_.pour_turn_s : scene_.drink_turn_s));
      const double flow = pour ? In(scene_.pour_hold_min_s, scene_.pour_hold_max_s)
                               : In(scene_.drink_hold_min_s, scene_.drink_hold_max_s);
      hand_.MoveTo({now.position, further}, flow / pace_.speed);
    } else if (p == "UNTLT") {
      hand_.MoveTo({now.position, carry.orientation}, Duration(scene_.untilt_s));
    } else if (p == "RAISE") {
      // To the mouth: the object's rim just below and in front of it.
      const Eigen::Vector3d lip = scene_.mouth + Jitter(scene_.target_jitter_m) +
                                  Eigen::Vector3d(0, 0.10, -0.08 - 0.3 * object.height_m);
      Reach({lip, now.orientation}, false);
    } else if (p == "LOWER") {
      Reach({carry.position + Jitter(scene_.target_jitter_m), carry.orientation}, false);
    } else if (p == "MOVE") {
      // Carry to another place on the table, keeping on the table.
      const double sign = state.pose.position.x() < 0.6 ? 1.0 : -1.0;
      const Eigen::Vector3d shift(sign * In(scene_.shift_min_m, scene_.shift_max_m),
                                  In(-0.05, 0.08), 0.0);
      home_hand.position += shift;
      Reach({carry.position + shift, carry.orientation}, true);
      carry = hand_.last_pose();
    } else if (p == "EXTND") {
      const Eigen::Vector3d to = scene_.receiver + Jitter(scene_.target_jitter_m);
      Reach({to, now.orientation}, true);
    } else if (p == "HOLD") {
      // The receiver takes hold: a small tug towards them near the end.
      const double d = In(scene_.hold_min_s, scene_.hold_max_s) / pace_.speed;
      const double tug = Amplitude(scene_.tug_m);
      hand_.AddPositionTerm(hand_.end_time(), hand_.end_time() + d, [=](double t) {
        const double u = std::clamp((t - 0.5 * d) / (0.5 * d), 0.0, 1.0);
        return Eigen::Vector3d(0, tug * std::sin(std::numbers::pi * u), 0);
      });
      hand_.Hold(d);
    } else if (p == "DIP") {
      // Over the cup, the spoon turned bowl down, into the liquid.
      const Eigen::Vector3d cup =
          state.pose.position + scene_.stir_cup + Jitter(scene_.target_jitter_m);
      const Eigen::Quaterniond down =
          (now.orientation * AxisAngle(Eigen::Vector3d::UnitY(), scene_.dip_pitch_deg * kDeg))
              .normalized();
      const Eigen::Vector3d in(cup.x(), cup.y() - 0.04,
                               scene_.cup_rim_m + 0.06 - Amplitude(scene_.dip_depth_m) * 0.5);
      Reach({in, down}, true);
    } else if (p == "SWIRL") {
      const double radius =
          In(scene_.stir_radius_min_m, scene_.stir_radius_max_m) * subject_.roll_factor;
      const int cycles = rng_.UniformInt(scene_.stir_cycles_min, scene_.stir_cycles_max);
      const double period = In(scene_.stir_period_min_s, scene_.stir_period_max_s) / pace_.speed;
      const double d = cycles * period;
      const double t0 = hand_.end_time();
      const double ramp = 0.4 * period;
      hand_.AddPositionTerm(t0, t0 + d, [=](double t) {
        return Eigen::Vector3d(radius * RampedSine(t, d, period, ramp, 0.0),
                               radius * RampedSine(t, d, period, ramp, 0.5 * std::numbers::pi), 0);
      });
      const double wrist = scene_.stir_wrist_deg * kDeg;
      hand_.AddRotationTerm(t0, t0 + d, Eigen::Vector3d::UnitX(),
                            [=](double t) { return wrist * RampedSine(t, d, period, ramp, 0.0); });
      hand_.Hold(d);
    } else if (p == "JIGGL") {
      const double amplitude = In(scene_.shake_min_m, scene_.shake_max_m) * subject_.roll_factor;
      const int cycles = rng_.UniformInt(scene_.shake_cycles_min, scene_.shake_cycles_max);
      const double period = 1.0 / (In(scene_.shake_hz_min, scene_.shake_hz_max) * pace_.speed);
      const double d = cycles * period;
      const double t0 = hand_.end_time();
      const double ramp = 0.5 * period;
      hand_.AddPositionTerm(t0, t0 + d, [=](double t) {
        return Eigen::Vector3d(0, 0, amplitude * RampedSine(t, d, period, ramp, 0.0));
      });
      const double wrist = scene_.shake_wrist_deg * kDeg;
      hand_.AddRotationTerm(t0, t0 + d, Eigen::Vector3d::UnitZ(),
                            [=](double t) { return wrist * RampedSine(t, d, period, ramp, 0.0); });
      hand_.Hold(d);
    } else if (p == "PUTBK") {
      // LIFT reversed: back over the place and down, the object upright (or
      // lying) again, a little off where it was.
      const Pose put{home_hand.position + Jitter(0.5 * scene_.target_jitter_m),
                     home_hand.orientation};
      if (activity == "STIR") {
        // Out of the cup already (LIFT): over the spoon's place first.
        Reach({put.position + Eigen::Vector3d(0, 0, Amplitude(subject_.lift_height_m)),
               put.orientation},
              true);
        Sync();
      }
      hand_.MoveTo(put, Duration(scene_.put_s));
    } else if (p == "RELSE") {
      hold.to = hand_.end_time();
      hold.released = Compose(hand_.last_pose(), hold.grip);
      MoveFingers(scene_.open_deg, Duration(scene_.open_s));
      const Eigen::Vector3d back = approach * scene_.release_back_m;
      hand_.MoveTo({now.position - back, now.orientation}, Duration(scene_.open_s));
    } else {
      throw InvalidArgument(fmt::format("seed000: no motion for primitive {}", QuoteFound(p)));
    }
    Mark(p, label, o, primitives);
  }
  holds_[o].push_back(hold);
  state.pose = hold.released;

  // RETRT: back off along the approach, then home to a rest pose, the
  // fingers relaxing half-way.
  const Pose now = hand_.last_pose();
  hand_.MoveTo({now.position - approach * Amplitude(config_.reach.approach_m), now.orientation},
               Duration(config_.reach.approach_s));
  Reach({RestPosition(), rest_.orientation}, true);
  Joints relaxed{};
  for (size_t k = 0; k < relaxed.size(); ++k)
    relaxed[k] = 0.5 * (scene_.open_deg[k] + scene_.rest_deg[k]);
  MoveFingers(relaxed, hand_.end_time() - boundaries_.back().end_s);
  Mark("RETRT", retrt, o, primitives);
}

}  // namespace

// ---------------------------------------------------------------------------

const std::vector<Seed000Primitive>& Seed000Primitives() {
  static const std::vector<Seed000Primitive> kPrimitives = {
      {"APPRH", "approach: the hand reaches from rest to the object, pre-shaping the fingers"},
      {"GRTOP", "grasp from the top: palm down over the rim, cap or lid"},
      {"GRMID", "grasp the middle: side grasp, thumb up, at half the object's height"},
      {"GRBOT", "grasp the bottom: side grasp near the base"},
      {"GRPIN", "pinch grasp: fingertips on a thin handle (the spoon)"},
      {"LIFT", "lift the object off the table (POUR: up and over towards the glass)"},
      {"MOVE", "carry the lifted object to another place on the table"},
      {"RAISE", "bring the object up to the mouth"},
      {"TILT", "tilt the object (POUR: roll over the glass; DRINK: towards the mouth) and hold"},
      {"UNTLT", "tilt back upright"},
      {"LOWER", "bring the object down from the mouth"},
      {"EXTND", "extend the arm towards the other person's hand"},
      {"HOLD", "hold still while the other person takes hold"},
      {"DIP", "move the spoon over the cup, bowl down, into the liquid"},
      {"SWIRL", "swirl: small circles in the cup (the stirring motion)"},
      {"JIGGL", "jiggle: fast up-and-down strokes (the shaking motion)"},
      {"PUTBK", "put back: down onto the table (LIFT reversed)"},
      {"RELSE", "release: open the fingers, the object stays"},
      {"RETRT", "retreat: the open hand returns to rest"}};
  return kPrimitives;
}

const std::vector<Seed000Activity>& Seed000Activities() {
  static const std::vector<Seed000Activity> kActivities = {
      {"POUR",
       "pour from the object into a glass beside it (Fig. 1)",
       {{"GRMID", "GRBOT"}, {"LIFT"}, {"TILT"}, {"UNTLT"}, {"PUTBK"}, {"RELSE"}}},
      {"DRINK",
       "drink from the object",
       {{"GRMID", "GRBOT"},
        {"LIFT"},
        {"RAISE"},
        {"TILT"},
        {"UNTLT"},
        {"LOWER"},
        {"PUTBK"},
        {"RELSE"}}},
      {"SHIFT",
       "move the object to another place on the table (Fig. 5)",
       {{"GRTOP", "GRMID", "GRBOT", "GRPIN"}, {"LIFT"}, {"MOVE"}, {"PUTBK"}, {"RELSE"}}},
      {"HANDOVER",
       "hand the object to another person across the table",
       {{"GRTOP", "GRMID", "GRPIN"}, {"LIFT"}, {"EXTND"}, {"HOLD"}, {"RELSE"}}},
      {"STIR",
       "stir a cup with the spoon and put it back",
       {{"GRPIN"}, {"LIFT"}, {"DIP"}, {"SWIRL"}, {"LIFT"}, {"PUTBK"}, {"RELSE"}}},
      {"SHAKE",
       "shake the object and put it back",
       {{"GRTOP", "GRMID"}, {"LIFT"}, {"JIGGL"}, {"PUTBK"}, {"RELSE"}}}};
  return kActivities;
}

std::vector<std::string> Seed000ActivityLabels() {
  std::vector<std::string> out = {"APPRH"};
  for (const auto& a : Seed000Activities()) out.push_back(a.name);
  out.push_back("RETRT");
  return out;
}

const std::vector<Seed000Object>& Seed000Objects() {
  static const std::vector<Seed000Object> kObjects = {
      {"mug",
       "a 0.3 L mug",
       0.095,
       0.082,
       false,
       {{"DRINK", "GRMID"}, {"POUR", "GRMID"}, {"SHIFT", "GRTOP"}, {"HANDOVER", "GRTOP"}}},
      {"bottle",
       "a 0.5 L bottle",
       0.21,
       0.065,
       false,
       {{"POUR", "GRMID"}, {"DRINK", "GRMID"}, {"SHIFT", "GRBOT"}, {"SHAKE", "GRTOP"}}},
      {"glass",
       "a drinking glass",
       0.12,
       0.068,
       false,
       {{"DRINK", "GRBOT"}, {"POUR", "GRBOT"}, {"SHIFT", "GRMID"}}},
      {"spoon",
       "a 18 cm teaspoon, lying on the table",
       0.18,
       0.012,
       true,
       {{"STIR", "GRPIN"}, {"SHIFT", "GRPIN"}, {"HANDOVER", "GRPIN"}}},
      {"box",
       "a small box (tea bags)",
       0.07,
       0.10,
       false,
       {{"SHIFT", "GRTOP"}, {"HANDOVER", "GRMID"}, {"SHAKE", "GRMID"}}},
      {"shaker",
       "a salt shaker",
       0.10,
       0.045,
       false,
       {{"SHAKE", "GRMID"}, {"SHIFT", "GRTOP"}, {"HANDOVER", "GRMID"}}}};
  return kObjects;
}

const std::vector<Channel>& Seed000Channels() {
  static const std::vector<Channel> kChannels = [] {
    std::vector<Channel> c = {{"hnd_mot_x", "m"},    {"hnd_mot_y", "m"},    {"hnd_mot_z", "m"},
                              {"hnd_ori_w", ""},     {"hnd_ori_x", ""},     {"hnd_ori_y", ""},
                              {"hnd_ori_z", ""},     {"fgr_jnt0_p", "deg"}, {"fgr_jnt0_y", "deg"},
                              {"fgr_jnt1_p", "deg"}, {"fgr_jnt2_p", "deg"}, {"obj_mot_x", "m"},
                              {"obj_mot_y", "m"},    {"obj_mot_z", "m"},    {"obj_ori_w", ""},
                              {"obj_ori_x", ""},     {"obj_ori_y", ""},     {"obj_ori_z", ""}};
    for (const auto& o : Seed000Objects()) c.push_back({"obj_cls_" + o.name, ""});
    return c;
  }();
  return kChannels;
}

std::vector<std::string> Seed000Sequence(std::string_view activity, const Seed000Object& object) {
  for (const Seed000Use& use : object.uses) {
    if (use.activity != activity) continue;
    for (const Seed000Activity& a : Seed000Activities()) {
      if (a.name != activity) continue;
      std::vector<std::string> out;
      for (const auto& step : a.steps) {
        if (std::find(step.begin(), step.end(), use.grasp) != step.end()) {
          out.push_back(use.grasp);
        } else if (step.size() == 1) {
          out.push_back(step.front());
        } else {
          throw InvalidArgument(
              fmt::format("seed000: object {}: {} is not a grasp of {}, expected "
                          "one of: {}",
                          object.name, QuoteFound(use.grasp), activity, Join(step, ", ")));
        }
      }
      return out;
    }
  }
  std::vector<std::string> served;
  for (const Seed000Use& use : object.uses) served.push_back(use.activity);
  throw InvalidArgument(fmt::format("seed000: object {} serves no activity {}, expected one of: {}",
                                    object.name, QuoteFound(activity), Join(served, ", ")));
}

namespace {

void CheckOptions(const Seed000Options& o, int profiles) {
  auto range = [](std::string_view name, int value, int lo, int hi) {
    if (value < lo || value > hi) {
      throw InvalidArgument(
          fmt::format("seed000 {}: expected {} to {}, found {}", name, lo, hi, value));
    }
  };
  range("subjects", o.subjects, 1, profiles);
  range("repetitions", o.repetitions, 1, kMaxRepetitions);
  range("chains", o.chains, 0, kMaxChains);
  range("chain_length", o.chain_length, kMinChainLength, static_cast<int>(Seed000Objects().size()));
}

std::vector<Job> Jobs(const DemonstratorConfig& config, const Seed000Options& options) {
  const auto& objects = Seed000Objects();
  std::vector<Job> jobs;
  for (int s = 0; s < options.subjects; ++s) {
    const std::string& who = config.subjects[static_cast<size_t>(s)].name;
    for (size_t o = 0; o < objects.size(); ++o) {
      for (const Seed000Use& use : objects[o].uses) {
        for (int r = 1; r <= options.repetitions; ++r) {
          jobs.push_back({.subject = static_cast<size_t>(s),
                          .repetition = r,
                          .steps = {{o, use.activity}},
                          .id = fmt::format("{}-{}-{}-r{}", objects[o].name, use.activity, who, r),
                          .kind = fmt::format("seed000 {} {}", use.activity, who),
                          .index = static_cast<uint64_t>(r)});
        }
      }
    }
    // Chains: distinct objects in a random order, each with one of its
    // activities, from the chain's own stream.
    for (int c = 0; c < options.chains; ++c) {
      Job job{.subject = static_cast<size_t>(s),
              .repetition = c % options.repetitions + 1,
              .id = fmt::format("chain-{}-{:03d}", who, c + 1),
              .kind = "seed000 chain " + who,
              .index = static_cast<uint64_t>(c)};
      Rng pick(DeriveSeed(options.seed, "chain", job.kind + " order", job.index));
      std::vector<size_t> order(objects.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = k;
      for (size_t k = order.size() - 1; k > 0; --k) {  // Fisher-Yates
        std::swap(order[k], order[static_cast<size_t>(pick.UniformInt(0, static_cast<int>(k)))]);
      }
      for (int k = 0; k < options.chain_length; ++k) {
        const Seed000Object& object = objects[order[static_cast<size_t>(k)]];
        const auto u = pick.UniformInt(0, static_cast<int>(object.uses.size()) - 1);
        job.steps.emplace_back(order[static_cast<size_t>(k)],
                               object.uses[static_cast<size_t>(u)].activity);
      }
      jobs.push_back(std::move(job));
    }
  }
  return jobs;
}

// The object homes: side by side along the table, within reach.
Eigen::Vector3d Home(size_t object) {
  return {0.30 + 0.12 * static_cast<double>(object), 0.30, 0.0};
}

Demonstration Run(const DemonstratorConfig& config, const Seed000Options& options, const Job& job,
                  const LabelVocabulary& primitives, const LabelVocabulary& activities) {
  const auto& objects = Seed000Objects();
  const SubjectProfile& subject = config.subjects[job.subject];
  const std::string& first = objects[job.steps.front().first].name;
  Rng rng(DeriveSeed(options.seed, first, job.kind, job.index));
  Plan plan(config, subject, job.subject, rng);
  const Scene scene;

  std::map<size_t, ObjectState> states;
  for (const auto& [o, activity] : job.steps) {
    const Seed000Object& object = objects[o];
    Eigen::Vector3d centre = Home(o);
    const Eigen::Vector2d d = PointInDisc(scene.home_jitter_m, rng);
    centre += Eigen::Vector3d(d.x(), d.y(),
                              object.lying ? 0.5 * object.diameter_m : 0.5 * object.height_m);
    const double heading = rng.Uniform(-kDeg * 20, kDeg * 20);
    Eigen::Quaterniond q = AxisAngle(Eigen::Vector3d::UnitZ(), heading);
    // A lying object's long axis (its z) points away from the user.
    if (object.lying)
      q = (q * AxisAngle(Eigen::Vector3d::UnitX(), -0.5 * std::numbers::pi)).normalized();
    states[o].pose = {centre, q};
    plan.Place(o, states[o].pose);
  }
  plan.Rest();
  std::vector<std::string> performed, names, acts;
  for (const auto& [o, activity] : job.steps) {
    const std::vector<std::string> sequence = Seed000Sequence(activity, objects[o]);
    plan.Perform(objects[o], o, activity, sequence, activities.Id(activity), primitives, activities,
                 states[o]);
    performed.push_back(Join(sequence, "-"));
    names.push_back(objects[o].name);
    acts.push_back(activity);
  }
  plan.Rest();

  // Sample at 30 Hz; the subject's tremor and sway move the hand and what it
  // holds; then the tracker measures.
  const auto frames = static_cast<int64_t>(std::floor(plan.end_time() * kRateHz + 1e-9)) + 1;
  Rng body(DeriveSeed(options.seed, first, job.kind + " body", job.index));
  const std::vector<Eigen::Vector3d> involuntary =
      InvoluntaryMotion(frames, kRateHz, subject, body);
  Rng sensor(DeriveSeed(options.seed, first, job.kind + " sensors", job.index));
  const Tracker tr;
  const double dt = 1.0 / kRateHz;
  Eigen::Vector3d hand_bias, object_bias;
  for (int k = 0; k < 3; ++k) hand_bias(k) = tr.hand_bias_mm * 1e-3 * sensor.Normal();
  for (int k = 0; k < 3; ++k) object_bias(k) = tr.object_bias_mm * 1e-3 * sensor.Normal();
  std::vector<GaussMarkov> noise;  // hand xyz, hand rotation, fingers, object xyz, object rotation
  for (int k = 0; k < 3; ++k)
    noise.emplace_back(tr.hand_wander_mm * 1e-3, tr.hand_wander_s, dt, sensor);
  for (int k = 0; k < 3; ++k)
    noise.emplace_back(tr.hand_ori_deg * kDeg / std::sqrt(3.0), tr.hand_ori_s, dt, sensor);
  for (int k = 0; k < kJoints; ++k) noise.emplace_back(tr.finger_deg, tr.finger_s, dt, sensor);
  for (int k = 0; k < 3; ++k)
    noise.emplace_back(tr.object_wander_mm * 1e-3, tr.object_wander_s, dt, sensor);
  for (int k = 0; k < 3; ++k)
    noise.emplace_back(tr.object_ori_deg * kDeg / std::sqrt(3.0), tr.object_ori_s, dt, sensor);
  constexpr int kFingerNoise = 6, kObjectNoise = 10;  // indices into `noise`
  auto gm = [&](int k) { return noise[static_cast<size_t>(k)].value(); };

  const std::vector<Boundary>& bounds = plan.boundaries();
  FrameMatrix x(frames, static_cast<Eigen::Index>(Seed000Channels().size()));
  std::vector<int32_t> prim(static_cast<size_t>(frames)), act(static_cast<size_t>(frames));
  Eigen::Quaterniond prev_hand, prev_object;
  size_t b = 0;
  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) * dt;
    while (b + 1 < bounds.size() && t >= bounds[b].end_s) ++b;
    const Boundary& seg = bounds[b];
    prim[static_cast<size_t>(f)] = seg.primitive;
    act[static_cast<size_t>(f)] = seg.activity;
    Pose hand = plan.HandAt(t);
    hand.position += involuntary[static_cast<size_t>(f)];
    const Pose object = plan.ObjectAt(seg.object, t, hand);
    const double occluded = plan.Held(seg.object, t) ? tr.occluded_factor : 1.0;
    const auto row = static_cast<Eigen::Index>(f);
    // A pose's 7 columns: position (offset, slow error, jitter), then the
    // orientation turned by its slow error and jitter, sign-continuous.
    auto measure = [&](const Pose& truth, const Eigen::Vector3d& bias, int slow, double jitter_m,
                       double jitter_rad, Eigen::Index column, Eigen::Quaterniond& previous) {
      for (int k = 0; k < 3; ++k) {
        x(row, column + k) =
            truth.position(k) + bias(k) + gm(slow + k) + jitter_m * sensor.Normal();
      }
      Eigen::Vector3d rot;
      for (int k = 0; k < 3; ++k) rot(k) = gm(slow + 3 + k) + jitter_rad * sensor.Normal();
      Eigen::Quaterniond q = (truth.orientation * SmallRotation(rot)).normalized();
      ContinueSign(q, f > 0 ? &previous : nullptr);
      previous = q;
      x(row, column + 3) = q.w();
      x(row, column + 4) = q.x();
      x(row, column + 5) = q.y();
      x(row, column + 6) = q.z();
    };
    const double to_rad = kDeg / std::sqrt(3.0);  // per axis, for an RMS angle
    measure(hand, hand_bias, 0, tr.hand_jitter_mm * 1e-3, tr.hand_ori_jitter_deg * to_rad, 0,
            prev_hand);
    const Joints joints = plan.FingersAt(t);
    for (int k = 0; k < kJoints; ++k) {
      x(row, 7 + k) = joints[static_cast<size_t>(k)] + gm(kFingerNoise + k) +
                      occluded * tr.finger_jitter_deg * sensor.Normal();
    }
    measure(object, object_bias, kObjectNoise, occluded * tr.object_jitter_mm * 1e-3,
            tr.object_ori_jitter_deg * to_rad, 11, prev_object);
    for (size_t k = 0; k < objects.size(); ++k) {
      x(row, 18 + static_cast<Eigen::Index>(k)) = k == seg.object ? 1.0 : 0.0;
    }
    for (auto& n : noise) n.Step(sensor);
  }

  Demonstration d;
  d.id = job.id;
  d.subject = subject.name;
  d.trial = job.repetition;
  d.metadata["scenario"] = "seed000";
  d.metadata["object"] = Join(names, "+");
  d.metadata["activity"] = Join(acts, "+");
  d.metadata["primitives"] = Join(performed, "+");
  d.metadata["repetition"] = std::to_string(job.repetition);
  d.metadata["split"] = job.repetition <= (options.repetitions + 1) / 2 ? "train" : "test";
  if (job.steps.size() > 1) d.metadata["chain"] = std::to_string(job.index + 1);
  d.metadata["generator"] = std::string(kSeed000Generator);
  d.metadata["seed"] = std::to_string(options.seed);
  d.streams.emplace_back(std::string(kSeed000Stream),
                         TimeSeries::WithRate(std::move(x), Seed000Channels(), kRateHz));
  d.labels.emplace(std::string(kSeed000PrimitiveLevel), LabelTrack(std::move(prim)));
  d.labels.emplace(std::string(kSeed000ActivityLevel), LabelTrack(std::move(act)));
  return d;
}

}  // namespace

Dataset GenerateSeed000(const Seed000Options& options) {
  const DemonstratorConfig config = DefaultConfig();
  CheckOptions(options, static_cast<int>(config.subjects.size()));
  std::vector<std::string> codes;
  for (const auto& p : Seed000Primitives()) codes.push_back(p.code);
  const LabelVocabulary primitives(codes);
  const LabelVocabulary activities(Seed000ActivityLabels());
  const std::vector<Job> jobs = Jobs(config, options);
  std::vector<Demonstration> out(jobs.size());
  // Each recording has its own random streams and writes its own slot: the
  // thread count does not change a byte.
  ParallelFor(static_cast<int64_t>(jobs.size()), 0, [&](int64_t j) {
    out[static_cast<size_t>(j)] =
        Run(config, options, jobs[static_cast<size_t>(j)], primitives, activities);
  });
  StreamDefinition def{std::string(kSeed000Stream), Seed000Channels(), kRateHz};
  return Dataset("seed000", {std::move(def)},
                 {{std::string(kSeed000PrimitiveLevel), primitives},
                  {std::string(kSeed000ActivityLevel), activities}},
                 std::move(out));
}

}  // namespace apprentice::demonstrator
