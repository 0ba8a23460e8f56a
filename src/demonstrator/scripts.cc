// SPDX-License-Identifier: Apache-2.0
#include "apprentice/demonstrator/scripts.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/demonstrator/subject.h"

namespace apprentice::demonstrator {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr size_t kFingers = 5;

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

const pbd::LocationArea& FindArea(const pbd::Workbench& bench, const std::string& name) {
  std::vector<std::string> names;
  for (const auto& a : bench.areas) {
    if (a.name == name) return a;
    names.push_back(a.name);
  }
  throw InvalidArgument(
      fmt::format("demonstrator: no location area {} on the workbench, expected one of: {}",
                  QuoteFound(name), Joined(names)));
}

void CheckKnown(std::string_view code) {
  const auto& known = KnownOperations();
  if (std::find(known.begin(), known.end(), code) == known.end()) {
    throw InvalidArgument(
        fmt::format("demonstrator: operation {} has no motion script, expected one of: {}",
                    QuoteFound(code), Joined(known)));
  }
}

// The per-trial draws every script uses.
class Draw {
 public:
  explicit Draw(const ScriptContext& c) : c_(c) {}
  double Duration(double base_s) const {
    return TrialDuration(base_s, c_.subject, c_.config.variation, c_.rng);
  }
  double Amplitude(double base) const { return TrialAmplitude(base, c_.config.variation, c_.rng); }
  double In(const Interval& i) const { return c_.rng.Uniform(i.min, i.max); }
  int In(const CountInterval& i) const { return c_.rng.UniformInt(i.min, i.max); }
  double Pause() const { return In(c_.config.timing.pause_s) / c_.subject.speed; }
  // The canonical orientation turned by a heading error about world z and a
  // tilt about world x (seed 003 section 3.3: the calibration vectors hold for the
  // canonical approach; people approach a little differently every time).
  Eigen::Quaterniond Orientation(const Vec3& rpy_deg) const {
    const double o = c_.config.variation.orientation_deg * kDeg;
    const double heading = c_.rng.Uniform(-o, o);
    const double tilt = c_.rng.Uniform(-0.5 * o, 0.5 * o);
    return (AxisAngle(Eigen::Vector3d::UnitZ(), heading) *
            AxisAngle(Eigen::Vector3d::UnitX(), tilt) * FromRpyDeg(rpy_deg))
        .normalized();
  }
  // Where in `area` the object lands (or the glass, screw, nail, ... stands).
  Eigen::Vector3d PointIn(const pbd::LocationArea& area, double height_m) const {
    const Eigen::Vector2d d = PointInDisc(c_.config.variation.location * area.radius_m, c_.rng);
    return {area.centre.x() + d.x(), area.centre.y() + d.y(), height_m};
  }

 private:
  const ScriptContext& c_;
};

// The hand's forward direction (its roll axis) in the bench plane.
Eigen::Vector3d Forward(const Eigen::Quaterniond& q) {
  Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  x.z() = 0;
  if (x.norm() < 1e-6) return Eigen::Vector3d::UnitY();
  return x.normalized();
}

Fingers Plus(const Fingers& a, double d) {
  Fingers out = a;
  for (double& v : out) v += d;
  return out;
}

void MoveFingers(HandPlan& plan, const Fingers& target, double duration) {
  for (size_t i = 0; i < kFingers; ++i) plan.flexion[i].MoveTo(target[i], duration);
}

// A minimum-jerk reach to `target` (seed 003's hand XYZ primitives come from
// these): duration from the distance, and past 0.1 m a via point lifted by
// the clearance and pushed sideways by the subject's curvature.
double Reach(const ScriptContext& c, HandPlan& plan, const Pose& target) {
  const Draw draw(c);
  const Eigen::Vector3d from = plan.pose.last_pose().position;
  const Eigen::Vector3d d = target.position - from;
  const double distance = d.norm();
  // The speed cap holds after the subject's and the trial's scaling too.
  const double duration = std::max(draw.Duration(ReachDuration(distance, c.config.reach)),
                                   1.875 * distance / c.config.reach.max_speed_m_s);
  std::optional<Eigen::Vector3d> via;
  if (distance > 0.1) {
    Eigen::Vector3d right(d.y(), -d.x(), 0.0);  // d x z: to the right of the motion
    right = right.norm() > 1e-6 ? right.normalized() : Eigen::Vector3d::Zero();
    // One draw per statement: the order of evaluation inside an expression
    // is the compiler's choice, and the random stream must not depend on it.
    const double lift = draw.Amplitude(c.config.reach.clearance_m);
    const double sideways = draw.Amplitude(c.subject.curvature_m);
    via = 0.5 * (from + target.position) + Eigen::Vector3d(0, 0, lift) + right * sideways;
  }
  plan.pose.MoveTo(target, duration, via);
  return duration;
}

// Small thumb / index / middle corrections while a tool is taken or set down
// (seed 003 section 4: the screwdriver's G and P resemble SL).
void Adjustments(const ScriptContext& c, HandPlan& plan, double t0, double duration) {
  const double amplitude = c.profile.adjust_deg;
  if (amplitude <= 0 || duration <= 0) return;
  const double period = c.config.operations.screw_light.period_s / c.subject.speed;
  for (size_t i = 0; i < kFingers; ++i) {
    const double w = c.config.operations.screw_light.finger_weights[i];
    if (w == 0) continue;
    const double phase = w < 0 ? std::numbers::pi : 0.0;
    const double a = amplitude * std::abs(w);
    plan.flexion[i].AddTerm(t0, t0 + duration, [=](double t) {
      return a * RampedSine(t, duration, period, 0.25 * period, phase);
    });
  }
}

// ---------------------------------------------------------------------------
// Operations

// G and GT: reach with the fingers pre-shaping, final approach (sideways for
// G with the thumb up; from above, palm down, for GT), close, hold, lift.
void Grasp(const ScriptContext& c, HandPlan& plan, WorldState& state, const pbd::LocationArea& area,
           bool top) {
  const Draw draw(c);
  const auto& g = c.config.operations.grasp;
  const auto& hand = c.config.hand;
  const std::string code = top ? "GT" : "G";
  const Eigen::Vector3d a =
      state.object_area == area.name ? state.object_point : draw.PointIn(area, 0);
  const Eigen::Quaterniond q = draw.Orientation(top ? hand.top_rpy_deg : hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, code);
  const double descent = draw.Amplitude(g.top_descent_m);
  const Eigen::Vector3d pre = top ? Eigen::Vector3d(wrist + Eigen::Vector3d(0, 0, descent))
                                  : Eigen::Vector3d(wrist - Forward(q) * c.config.reach.approach_m);
  const double reach = Reach(c, plan, {pre, q});
  MoveFingers(plan, hand.open_flexion_deg, 0.7 * reach);
  plan.Sync();
  plan.pose.MoveTo({wrist, q}, draw.Duration(top ? g.top_descent_s : c.config.reach.approach_s));
  plan.Sync();
  const double close = draw.Duration(g.close_s);
  const double hold = draw.Duration(g.hold_s);
  MoveFingers(plan, Plus(plan.contact_flexion, plan.squeeze_deg), close);
  Adjustments(c, plan, plan.end_time(), close + hold);
  plan.Sync();
  plan.HoldAll(hold);
  const double lift = top ? descent : draw.Amplitude(c.subject.lift_height_m);
  plan.pose.MoveTo({wrist + Eigen::Vector3d(0, 0, lift), q}, draw.Duration(g.lift_s));
  plan.Sync();
  state.grip = top ? Grip::kTop : Grip::kSide;
  state.object_area = area.name;
  state.grasp_wrist = {wrist, q};
}

// P and PT: carry above the place, lower (PT: descend exactly as GT does),
// open (PT: in GT's closing time), retract (PT: straight up, as GT lifts).
void Place(const ScriptContext& c, HandPlan& plan, WorldState& state, const pbd::LocationArea& area,
           bool top) {
  const Draw draw(c);
  const auto& g = c.config.operations.grasp;
  const auto& p = c.config.operations.place;
  const auto& hand = c.config.hand;
  const std::string code = top ? "PT" : "P";
  const Eigen::Vector3d a = draw.PointIn(area, 0);
  const Eigen::Quaterniond q = draw.Orientation(top ? hand.top_rpy_deg : hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, code);
  const double up = top ? draw.Amplitude(g.top_descent_m) : draw.Amplitude(c.subject.lift_height_m);
  const Eigen::Vector3d above = wrist + Eigen::Vector3d(0, 0, up);
  Reach(c, plan, {above, q});
  plan.Sync();
  const double down = draw.Duration(top ? g.top_descent_s : p.lower_s);
  plan.pose.MoveTo({wrist, q}, down);
  plan.grip.MoveTo(p.release_grip, down);  // the bench takes the weight
  Adjustments(c, plan, plan.end_time(), down);
  plan.Sync();
  MoveFingers(plan, hand.open_flexion_deg, draw.Duration(top ? g.close_s : p.open_s));
  plan.Sync();
  if (top) plan.HoldAll(draw.Duration(g.hold_s));
  const double back = draw.Duration(top ? g.top_descent_s : p.retract_s);
  const Eigen::Vector3d retract =
      top ? above
          : Eigen::Vector3d(wrist - Forward(q) * c.config.reach.approach_m +
                            Eigen::Vector3d(0, 0, p.retract_up_m));
  plan.pose.MoveTo({retract, q}, back);
  Fingers relaxed = hand.open_flexion_deg;
  for (size_t i = 0; i < kFingers; ++i) {
    relaxed[i] += hand.relax_fraction * (hand.rest_flexion_deg[i] - hand.open_flexion_deg[i]);
  }
  MoveFingers(plan, relaxed, back);
  plan.grip.MoveTo(1.0, back);
  plan.Sync();
  state.grip = Grip::kNone;
  state.object_point = a;
  state.object_area = area.name;
}

// PW: bring the bottle beside the glass, roll the wrist about its roll axis,
// hold while pouring (rolling a little further), roll back.
void Pour(const ScriptContext& c, HandPlan& plan, const pbd::LocationArea& area) {
  const Draw draw(c);
  const auto& w = c.config.operations.pour;
  const Eigen::Vector3d a = draw.PointIn(area, w.height_m);
  const Eigen::Quaterniond q = draw.Orientation(c.config.hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, "PW");
  Reach(c, plan, {wrist, q});
  plan.Sync();
  const double roll = draw.Amplitude(draw.In(w.roll_deg)) * c.subject.roll_factor * kDeg;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  plan.pose.MoveTo({wrist, q * AxisAngle(x, roll)}, draw.Duration(w.roll_s));
  plan.Sync();
  plan.pose.MoveTo({wrist, q * AxisAngle(x, roll + w.hold_roll_deg * kDeg)},
                   draw.In(w.hold_s) / c.subject.speed);
  plan.Sync();
  plan.pose.MoveTo({wrist, q}, draw.Duration(w.return_s));
  plan.Sync();
}

// The tool-first approach of SS, SL and C: reach to behind the work point,
// then straight in along the tool (the hand's roll axis).
double Engage(const ScriptContext& c, HandPlan& plan, const Eigen::Vector3d& wrist,
              const Eigen::Quaterniond& q) {
  const Draw draw(c);
  Reach(c, plan, {wrist - Forward(q) * c.config.reach.approach_m, q});
  plan.Sync();
  const double in = draw.Duration(c.config.reach.approach_s);
  plan.pose.MoveTo({wrist, q}, in);
  return in;
}

void Disengage(const ScriptContext& c, HandPlan& plan, const Eigen::Quaterniond& q) {
  const Draw draw(c);
  const double out = draw.Duration(c.config.reach.approach_s);
  const Eigen::Vector3d from = plan.pose.last_pose().position;
  plan.pose.MoveTo({from - Forward(q) * c.config.reach.approach_m, q}, out);
  plan.grip.MoveTo(1.0, out);
  plan.Sync();
}

// SS: the wrist turns the screwdriver (roll oscillation about the tool axis)
// with a strong grip, loosening the fingers a little on every return stroke.
void ScrewStrong(const ScriptContext& c, HandPlan& plan, const pbd::LocationArea& area) {
  const Draw draw(c);
  const auto& s = c.config.operations.screw_strong;
  const Eigen::Vector3d a = draw.PointIn(area, s.height_m);
  const Eigen::Quaterniond q = draw.Orientation(c.config.hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, "SS");
  const double in = Engage(c, plan, wrist, q);
  plan.grip.MoveTo(s.pressure_factor, in);
  plan.Sync();
  const int turns = draw.In(s.turns);
  const double amplitude = draw.Amplitude(draw.In(s.amplitude_deg)) * c.subject.roll_factor * kDeg;
  const double period = draw.Duration(s.period_s);
  const double duration = turns * period;
  const double ramp = 0.25 * period;
  const double t0 = plan.end_time();
  plan.pose.AddRotationTerm(t0, t0 + duration, Eigen::Vector3d::UnitX(), [=](double t) {
    return amplitude * RampedSine(t, duration, period, ramp);
  });
  const double squeeze = 0.2 * s.pressure_factor;
  plan.grip.AddTerm(t0, t0 + duration,
                    [=](double t) { return squeeze * RampedSine(t, duration, period, ramp); });
  const double regrip = s.regrip_deg;
  for (size_t i = 0; i < kFingers; ++i) {
    plan.flexion[i].AddTerm(t0, t0 + duration, [=](double t) {
      return -regrip * std::max(0.0, -RampedSine(t, duration, period, ramp));
    });
  }
  plan.pose.MoveTo({wrist + Forward(q) * (s.push_m * turns), q}, duration);
  plan.Sync();
  Disengage(c, plan, q);
}

// SL: thumb against index and middle roll the handle; the wrist holds still.
void ScrewLight(const ScriptContext& c, HandPlan& plan, const pbd::LocationArea& area) {
  const Draw draw(c);
  const auto& s = c.config.operations.screw_light;
  const Eigen::Vector3d a = draw.PointIn(area, s.height_m);
  const Eigen::Quaterniond q = draw.Orientation(c.config.hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, "SL");
  const double in = Engage(c, plan, wrist, q);
  plan.grip.MoveTo(s.pressure_factor, in);
  plan.Sync();
  const int cycles = draw.In(s.cycles);
  const double amplitude = draw.Amplitude(draw.In(s.amplitude_deg));
  const double period = draw.Duration(s.period_s);
  const double duration = cycles * period;
  const double ramp = 0.2 * period;
  const double t0 = plan.end_time();
  for (size_t i = 0; i < kFingers; ++i) {
    const double w = s.finger_weights[i];
    if (w == 0) continue;
    const double a_i = amplitude * std::abs(w);
    const double phase = w < 0 ? std::numbers::pi : 0.0;
    plan.flexion[i].AddTerm(t0, t0 + duration, [=](double t) {
      return a_i * RampedSine(t, duration, period, ramp, phase);
    });
  }
  const double modulation = 0.15 * s.pressure_factor;
  plan.grip.AddTerm(t0, t0 + duration,
                    [=](double t) { return modulation * RampedSine(t, duration, period, ramp); });
  plan.pose.Hold(duration);
  plan.Sync();
  Disengage(c, plan, q);
}

// H: aim at the nail, then strikes: backswing (raise and cock), fast
// downswing, impact (a grip-force spike), rebound, pause.
void Hammer(const ScriptContext& c, HandPlan& plan, const pbd::LocationArea& area) {
  const Draw draw(c);
  const auto& h = c.config.operations.hammer;
  const Eigen::Vector3d a = draw.PointIn(area, h.height_m);
  const Eigen::Quaterniond q = draw.Orientation(c.config.hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, "H");
  const double hover = 0.5 * h.raise_m.min;
  Reach(c, plan, {wrist + Eigen::Vector3d(0, 0, hover), q});
  plan.Sync();
  const double aim = draw.Duration(c.config.reach.approach_s);
  plan.pose.MoveTo({wrist, q}, aim);
  plan.grip.MoveTo(h.grip_factor, aim);
  plan.Sync();
  const Eigen::Vector3d axis = Eigen::Vector3d(h.axis[0], h.axis[1], h.axis[2]).normalized();
  const int strikes = draw.In(h.strikes);
  for (int k = 0; k < strikes; ++k) {
    const double raise = draw.Amplitude(draw.In(h.raise_m));
    const double cock = draw.Amplitude(h.cock_deg) * kDeg;
    const StrikeTiming timing{.backswing_s = draw.Duration(h.backswing_s),
                              .downswing_s = draw.Duration(h.downswing_s),
                              .rebound_s = draw.Duration(h.rebound_s),
                              .pause_s = draw.Duration(h.pause_s)};
    const double rebound = raise > 0 ? h.rebound_m / raise : 0.0;
    const double t0 = plan.end_time();
    const double duration = timing.duration();
    plan.pose.AddPositionTerm(t0, t0 + duration, [=](double t) {
      return Eigen::Vector3d(0, 0, raise * StrikeAt(t, timing, rebound).height);
    });
    plan.pose.AddRotationTerm(t0, t0 + duration, axis,
                              [=](double t) { return cock * StrikeAt(t, timing, rebound).angle; });
    const double impact = h.impact_factor;
    const double decay = h.impact_decay_s;
    plan.grip.AddTerm(t0 + timing.impact_s(), t0 + duration,
                      [=](double t) { return impact * std::exp(-t / decay); });
    plan.pose.Hold(duration);
    plan.Sync();
  }
  const double lift = draw.Duration(c.config.operations.grasp.lift_s);
  plan.pose.MoveTo({wrist + Eigen::Vector3d(0, 0, h.raise_m.min), q}, lift);
  plan.grip.MoveTo(1.0, lift);
  plan.Sync();
}

// T: press the roller down at the start, stroke along the surface, twist to
// cut the tape while lifting, turn back.
void Tape(const ScriptContext& c, HandPlan& plan, const pbd::LocationArea& area) {
  const Draw draw(c);
  const auto& s = c.config.operations.tape;
  const Eigen::Vector3d a = draw.PointIn(area, s.height_m);
  const Eigen::Quaterniond q = draw.Orientation(c.config.hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, "T");
  Eigen::Vector3d direction(s.direction[0], s.direction[1], s.direction[2]);
  direction.z() = 0;
  direction = direction.norm() > 1e-6 ? direction.normalized() : Eigen::Vector3d(0, -1, 0);
  Reach(c, plan, {wrist + Eigen::Vector3d(0, 0, s.hover_m), q});
  plan.Sync();
  const double press = draw.Duration(s.press_s);
  const Eigen::Vector3d pressed = wrist - Eigen::Vector3d(0, 0, s.press_down_m);
  plan.pose.MoveTo({pressed, q}, press);
  plan.grip.MoveTo(s.press_factor, press);
  plan.Sync();
  const double length = draw.Amplitude(draw.In(s.stroke_m));
  const Eigen::Vector3d end = pressed + direction * length;
  plan.pose.MoveTo({end, q}, draw.Duration(length / s.speed_m_s));
  plan.Sync();
  const Eigen::Vector3d axis =
      Eigen::Vector3d(s.twist_axis[0], s.twist_axis[1], s.twist_axis[2]).normalized();
  const double twist = draw.Amplitude(s.twist_deg) * c.subject.roll_factor * kDeg;
  const Eigen::Vector3d up = end + Eigen::Vector3d(0, 0, s.lift_m);
  const double cut = draw.Duration(s.twist_s);
  plan.pose.MoveTo({up, q * AxisAngle(axis, twist)}, cut);
  plan.grip.MoveTo(1.0, cut);
  plan.Sync();
  plan.pose.MoveTo({up, q}, draw.Duration(s.twist_s));
  plan.Sync();
}

// C: engage the wire with the jaws, squeeze the handles 1-3 times (flexion
// and grip-force peaks), back off.
void Cut(const ScriptContext& c, HandPlan& plan, const pbd::LocationArea& area) {
  const Draw draw(c);
  const auto& s = c.config.operations.cut;
  const Eigen::Vector3d a = draw.PointIn(area, s.height_m);
  const Eigen::Quaterniond q = draw.Orientation(c.config.hand.side_rpy_deg);
  const Eigen::Vector3d wrist = a - ActuationOffset(c.object, "C");
  Engage(c, plan, wrist, q);
  plan.Sync();
  const int squeezes = draw.In(s.squeezes);
  for (int k = 0; k < squeezes; ++k) {
    const double flex = draw.Amplitude(draw.In(s.flexion_deg));
    const double rise = draw.Duration(s.squeeze_s);
    const double fall = draw.Duration(s.release_s);
    const double total = rise + fall;
    const auto shape = [rise, fall](double t) {
      return t < rise ? MinimumJerk(t / rise) : MinimumJerk(1.0 - (t - rise) / fall);
    };
    const double t0 = plan.end_time();
    for (size_t i = 0; i < kFingers; ++i) {
      plan.flexion[i].AddTerm(t0, t0 + total, [=](double t) { return flex * shape(t); });
    }
    const double extra = s.pressure_factor - 1.0;
    plan.grip.AddTerm(t0, t0 + total, [=](double t) { return extra * shape(t); });
    plan.pose.Hold(total + draw.Duration(s.pause_s));
    plan.Sync();
  }
  Disengage(c, plan, q);
}

}  // namespace

const std::vector<std::string>& KnownOperations() {
  static const std::vector<std::string> kCodes = {"G",  "P",  "GT", "PT", "PW",
                                                  "SS", "SL", "H",  "T",  "C"};
  return kCodes;
}

bool IsGrasp(std::string_view code) { return code == "G" || code == "GT"; }
bool IsTopGrip(std::string_view code) { return code == "GT" || code == "PT"; }
bool IsAction(std::string_view code) {
  return code == "PW" || code == "SS" || code == "SL" || code == "H" || code == "T" || code == "C";
}

Eigen::Vector3d ActuationOffset(const pbd::ObjectSpec& object, std::string_view code) {
  for (const auto& op : object.operations) {
    if (op.code == code) return op.calibration * object.length_m;
  }
  return Eigen::Vector3d::Zero();
}

// ---------------------------------------------------------------------------
// HandPlan

HandPlan::HandPlan(const Pose& start, const Fingers& start_flexion) : pose(start) {
  for (size_t i = 0; i < kFingers; ++i) flexion[i] = ScalarTrack(start_flexion[i]);
  max_flexion_deg.fill(180.0);
}

double HandPlan::end_time() const {
  double t = std::max(pose.end_time(), grip.end_time());
  for (const auto& f : flexion) t = std::max(t, f.end_time());
  return t;
}

void HandPlan::Sync() {
  const double t = end_time();
  pose.HoldUntil(t);
  grip.HoldUntil(t);
  for (auto& f : flexion) f.HoldUntil(t);
}

void HandPlan::HoldAll(double duration) {
  Sync();
  const double t = end_time() + duration;
  pose.HoldUntil(t);
  grip.HoldUntil(t);
  for (auto& f : flexion) f.HoldUntil(t);
}

HandState HandPlan::At(double t) const {
  HandState h;
  const Pose p = pose.At(t);
  h.position = p.position;
  h.orientation = p.orientation;
  const double g = std::max(0.0, grip(t));
  for (size_t i = 0; i < kFingers; ++i) {
    const double base = flexion[i].Base(t);
    h.flexion[i] = std::clamp(base + flexion[i].Offset(t), 0.0, max_flexion_deg[i]);
    // Contact onset: no force until the closure reaches the object's surface.
    const double u = std::clamp((base - contact_flexion[i]) / squeeze_deg, 0.0, 1.0);
    h.pressure[i] = grip_force_n[i] * g * MinimumJerk(u);
  }
  return h;
}

// ---------------------------------------------------------------------------
// Entry points

HandPlan StartPlan(const ScriptContext& c, WorldState& state, std::string_view first,
                   const std::string& area_name, bool top_grip) {
  CheckKnown(first);
  const Draw draw(c);
  const auto& hand = c.config.hand;
  const pbd::LocationArea& area = FindArea(c.bench, area_name);
  const double diameter = top_grip && c.profile.top_grip_diameter_m > 0
                              ? c.profile.top_grip_diameter_m
                              : c.profile.grip_diameter_m;
  const Fingers contact = ContactFlexion(hand, c.subject.hand_length_m, diameter);
  const Eigen::Vector3d a = draw.PointIn(area, 0);
  state = WorldState{};
  state.object_point = a;
  state.object_area = area.name;
  Pose start;
  Fingers flexion = hand.rest_flexion_deg;
  if (IsGrasp(first)) {
    // At rest in front of the bench.
    const Vec3& j = c.config.variation.rest_position_m;
    for (int k = 0; k < 3; ++k) {
      const auto K = static_cast<size_t>(k);
      start.position(k) = hand.rest_position_m[K] + c.rng.Uniform(-j[K], j[K]);
    }
    start.orientation = draw.Orientation(hand.rest_rpy_deg);
  } else {
    // Right after the grasp that usually precedes it: the object taken at
    // `area` and lifted.
    const bool top = IsTopGrip(first);
    start.orientation = draw.Orientation(top ? hand.top_rpy_deg : hand.side_rpy_deg);
    const Eigen::Vector3d wrist = a - ActuationOffset(c.object, top ? "GT" : "G");
    const double lift = top ? draw.Amplitude(c.config.operations.grasp.top_descent_m)
                            : draw.Amplitude(c.subject.lift_height_m);
    start.position = wrist + Eigen::Vector3d(0, 0, lift);
    flexion = Plus(contact, hand.squeeze_deg);
    state.grip = top ? Grip::kTop : Grip::kSide;
    state.grasp_wrist = {wrist, start.orientation};
  }
  HandPlan plan(start, flexion);
  plan.contact_flexion = contact;
  plan.grip_force_n = GripForces(hand, c.subject, c.profile);
  plan.max_flexion_deg = hand.max_flexion_deg;
  plan.squeeze_deg = hand.squeeze_deg;
  return plan;
}

pbd::TruthSegment PerformOperation(const ScriptContext& c, HandPlan& plan, WorldState& state,
                                   std::string_view code, const std::string& area_name) {
  CheckKnown(code);
  const pbd::LocationArea& area = FindArea(c.bench, area_name);
  plan.Sync();
  const double start = plan.end_time();
  plan.HoldAll(Draw(c).Pause());
  if (code == "G" || code == "GT") {
    Grasp(c, plan, state, area, code == "GT");
  } else if (code == "P" || code == "PT") {
    Place(c, plan, state, area, code == "PT");
  } else if (code == "PW") {
    Pour(c, plan, area);
  } else if (code == "SS") {
    ScrewStrong(c, plan, area);
  } else if (code == "SL") {
    ScrewLight(c, plan, area);
  } else if (code == "H") {
    Hammer(c, plan, area);
  } else if (code == "T") {
    Tape(c, plan, area);
  } else {
    Cut(c, plan, area);
  }
  if (IsAction(code)) state.last_action_area = area.name;
  state.last_operation = std::string(code);
  plan.Sync();
  return {.operation = std::string(code),
          .location = area.name,
          .start_s = start,
          .end_s = plan.end_time()};
}

pbd::TruthSegment PerformRegrasp(const ScriptContext& c, HandPlan& plan, WorldState& state) {
  APPRENTICE_DEMAND(state.grip != Grip::kNone);
  const Draw draw(c);
  const auto& r = c.config.operations.regrasp;
  const auto& g = c.config.operations.grasp;
  const bool top = state.grip == Grip::kTop;
  plan.Sync();
  const double start = plan.end_time();
  plan.HoldAll(draw.Pause());
  const Pose w = state.grasp_wrist;
  plan.pose.MoveTo({w.position + Eigen::Vector3d(0, 0, r.lower_m), w.orientation},
                   draw.Duration(r.lower_s));
  plan.Sync();
  // Partial opening: below the contact flexion, so the force drops to 0.
  Fingers partly = Plus(plan.contact_flexion, -r.open_deg);
  for (size_t i = 0; i < kFingers; ++i) {
    partly[i] = std::max(partly[i], c.config.hand.open_flexion_deg[i]);
  }
  MoveFingers(plan, partly, draw.Duration(r.open_s));
  plan.Sync();
  MoveFingers(plan, Plus(plan.contact_flexion, plan.squeeze_deg), draw.Duration(r.close_s));
  plan.Sync();
  plan.HoldAll(draw.Duration(g.hold_s));
  const double lift =
      top ? draw.Amplitude(g.top_descent_m) : draw.Amplitude(c.subject.lift_height_m);
  plan.pose.MoveTo({w.position + Eigen::Vector3d(0, 0, lift), w.orientation},
                   draw.Duration(g.lift_s));
  plan.Sync();
  const std::string code = top ? "GT" : "G";
  state.last_operation = code;
  return {
      .operation = code, .location = state.object_area, .start_s = start, .end_s = plan.end_time()};
}

}  // namespace apprentice::demonstrator
