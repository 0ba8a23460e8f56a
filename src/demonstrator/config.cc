// SPDX-License-Identifier: Apache-2.0
#include "apprentice/demonstrator/config.h"

#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/archive.h"
#include "apprentice/io/file.h"

namespace apprentice::demonstrator {

std::vector<ObjectProfile> DefaultObjectProfiles() {
  // Handle / body diameters and masses of common workshop items: a 1.5 L and
  // a 0.5 L PET bottle (full), a 6 mm flat screwdriver, a 450 g and a 250 g
  // claw hammer (head + handle), a hand-held tape dispenser with its roll,
  // 160 mm diagonal cutting pliers. Friction: PET on dry skin ~ 0.45,
  // rubberised handles ~ 0.6.
  return {
      {.name = "bottle_big",
       .grip_diameter_m = 0.090,
       .top_grip_diameter_m = 0.045,
       .mass_kg = 1.60,
       .friction = 0.45},
      {.name = "bottle_small",
       .grip_diameter_m = 0.065,
       .top_grip_diameter_m = 0.040,
       .mass_kg = 0.55,
       .friction = 0.45},
      {.name = "screwdriver",
       .grip_diameter_m = 0.032,
       .mass_kg = 0.10,
       .friction = 0.6,
       .adjust_deg = 6},
      {.name = "hammer_big", .grip_diameter_m = 0.032, .mass_kg = 0.65, .friction = 0.6},
      {.name = "hammer_medium", .grip_diameter_m = 0.028, .mass_kg = 0.40, .friction = 0.6},
      {.name = "taping_gun", .grip_diameter_m = 0.035, .mass_kg = 0.55, .friction = 0.6},
      {.name = "cutting_pliers", .grip_diameter_m = 0.040, .mass_kg = 0.20, .friction = 0.6},
  };
}

std::vector<SubjectProfile> DefaultSubjects() {
  // Seed 003 section 4: four users, three men and a woman, with different hand and
  // arm sizes. Hand lengths around the adult means (~ 19 cm men, ~ 17.5 cm
  // women); speed factors within 0.8-1.25.
  return {
      {.name = "s1",
       .sex = "male",
       .hand_length_m = 0.194,
       .strength = 1.0,
       .speed = 1.0,
       .lift_height_m = 0.10,
       .roll_factor = 1.0,
       .curvature_m = 0.03,
       .tremor_mm = 0.03,
       .tremor_hz = 9.5,
       .sway_mm = 0.8},
      {.name = "s2",
       .sex = "male",
       .hand_length_m = 0.206,
       .strength = 1.15,
       .speed = 1.2,
       .lift_height_m = 0.08,
       .roll_factor = 1.1,
       .curvature_m = 0.02,
       .tremor_mm = 0.04,
       .tremor_hz = 10.5,
       .sway_mm = 1.2},
      {.name = "s3",
       .sex = "male",
       .hand_length_m = 0.183,
       .strength = 0.95,
       .speed = 0.85,
       .lift_height_m = 0.13,
       .roll_factor = 0.9,
       .curvature_m = 0.05,
       .tremor_mm = 0.025,
       .tremor_hz = 8.5,
       .sway_mm = 0.6},
      {.name = "s4",
       .sex = "female",
       .hand_length_m = 0.172,
       .strength = 0.75,
       .speed = 0.95,
       .lift_height_m = 0.11,
       .roll_factor = 1.05,
       .curvature_m = 0.04,
       .tremor_mm = 0.05,
       .tremor_hz = 9.0,
       .sway_mm = 1.5},
  };
}

DemonstratorConfig DefaultConfig() { return DemonstratorConfig{}; }

const ObjectProfile& DemonstratorConfig::object(std::string_view name) const {
  std::string names;
  for (const auto& o : objects) {
    if (o.name == name) return o;
    names += (names.empty() ? "" : ", ") + o.name;
  }
  throw InvalidArgument(
      fmt::format("demonstrator: no object profile {} in the configuration, expected one of: {}",
                  QuoteFound(name), names));
}

namespace {

// ---------------------------------------------------------------------------
// Field lists: one Describe per struct names every member with its limits.
// The JSON writer, the strict JSON reader and the validator (io/archive.h) all
// walk these lists, so a member cannot be written without being read and
// checked.

using io::Limits;

constexpr Limits kAny{};
constexpr Limits kPositive{.lo = 0, .text = "a number > 0"};
constexpr Limits kNonNegative{.lo = 0, .lo_open = false, .text = "a number >= 0"};
constexpr Limits kProbability{
    .lo = 0, .hi = 1, .lo_open = false, .hi_open = false, .text = "a probability in [0, 1]"};
constexpr Limits kFraction{.lo = 0, .hi = 1, .lo_open = false, .text = "a fraction in [0, 1)"};
constexpr Limits kAngle{.lo = -360,
                        .hi = 360,
                        .lo_open = false,
                        .hi_open = false,
                        .text = "an angle in [-360, 360] degrees"};
constexpr Limits kFlexion{.lo = 0,
                          .hi = 180,
                          .lo_open = false,
                          .hi_open = false,
                          .text = "a flexion in [0, 180] degrees"};
constexpr Limits kWeight{
    .lo = -1, .hi = 1, .lo_open = false, .hi_open = false, .text = "a weight in [-1, 1]"};
constexpr Limits kRate{
    .lo = 10, .hi = 1000, .lo_open = false, .hi_open = false, .text = "a rate in [10, 1000] Hz"};
constexpr Limits kBurst{.lo = 1, .lo_open = false, .text = "a mean burst length >= 1 frame"};
constexpr Limits kFactorAtLeastOne{.lo = 1, .lo_open = false, .text = "a factor >= 1"};

}  // namespace

// Found by argument-dependent lookup from the archive, so in the types' namespace.
template <class V>
void Describe(V& v, TimingConfig& c);
template <class V>
void Describe(V& v, ReachConfig& c);
template <class V>
void Describe(V& v, HandConfig& c);
template <class V>
void Describe(V& v, ObjectProfile& c);
template <class V>
void Describe(V& v, GraspConfig& c);
template <class V>
void Describe(V& v, PlaceConfig& c);
template <class V>
void Describe(V& v, RegraspConfig& c);
template <class V>
void Describe(V& v, PourConfig& c);
template <class V>
void Describe(V& v, ScrewStrongConfig& c);
template <class V>
void Describe(V& v, ScrewLightConfig& c);
template <class V>
void Describe(V& v, HammerConfig& c);
template <class V>
void Describe(V& v, TapeConfig& c);
template <class V>
void Describe(V& v, CutConfig& c);
template <class V>
void Describe(V& v, OperationsConfig& c);
template <class V>
void Describe(V& v, SubjectProfile& c);
template <class V>
void Describe(V& v, VariationConfig& c);
template <class V>
void Describe(V& v, DisturbanceConfig& c);
template <class V>
void Describe(V& v, FlexSensorConfig& c);
template <class V>
void Describe(V& v, PressureSensorConfig& c);
template <class V>
void Describe(V& v, ImuConfig& c);
template <class V>
void Describe(V& v, TrackerConfig& c);
template <class V>
void Describe(V& v, DropoutConfig& c);
template <class V>
void Describe(V& v, SensorConfig& c);
template <class V>
void Describe(V& v, DemonstratorConfig& c);

// ---------------------------------------------------------------------------
// The field lists

template <class V>
void Describe(V& v, TimingConfig& c) {
  v.Range("rest_s", c.rest_s, kNonNegative);
  v.Range("pause_s", c.pause_s, kNonNegative);
}

template <class V>
void Describe(V& v, ReachConfig& c) {
  v.Number("base_s", c.base_s, kPositive);
  v.Number("per_m_s", c.per_m_s, kNonNegative);
  v.Number("max_speed_m_s", c.max_speed_m_s, kPositive);
  v.Number("clearance_m", c.clearance_m, kNonNegative);
  v.Number("approach_m", c.approach_m, kNonNegative);
  v.Number("approach_s", c.approach_s, kPositive);
}

template <class V>
void Describe(V& v, HandConfig& c) {
  v.Array("rest_position_m", c.rest_position_m, kAny);
  v.Array("rest_rpy_deg", c.rest_rpy_deg, kAngle);
  v.Array("side_rpy_deg", c.side_rpy_deg, kAngle);
  v.Array("top_rpy_deg", c.top_rpy_deg, kAngle);
  v.Array("rest_flexion_deg", c.rest_flexion_deg, kFlexion);
  v.Array("open_flexion_deg", c.open_flexion_deg, kFlexion);
  v.Array("max_flexion_deg", c.max_flexion_deg, kFlexion);
  v.Array("finger_length_fraction", c.finger_length_fraction, kPositive);
  v.Array("wrap_gain", c.wrap_gain, kPositive);
  v.Number("finger_half_thickness_m", c.finger_half_thickness_m, kPositive);
  v.Number("squeeze_deg", c.squeeze_deg, kPositive);
  v.Number("relax_fraction", c.relax_fraction, kProbability);
  v.Array("force_share", c.force_share, kProbability);
  v.Number("min_grip_force_n", c.min_grip_force_n, kNonNegative);
  v.Number("grip_safety", c.grip_safety, kFactorAtLeastOne);
}

template <class V>
void Describe(V& v, ObjectProfile& c) {
  v.Text("name", c.name, {});
  v.Number("grip_diameter_m", c.grip_diameter_m, kPositive);
  v.Number("top_grip_diameter_m", c.top_grip_diameter_m, kNonNegative);
  v.Number("mass_kg", c.mass_kg, kPositive);
  v.Number("friction", c.friction, kPositive);
  v.Number("adjust_deg", c.adjust_deg, kNonNegative);
}

template <class V>
void Describe(V& v, GraspConfig& c) {
  v.Number("close_s", c.close_s, kPositive);
  v.Number("hold_s", c.hold_s, kNonNegative);
  v.Number("lift_s", c.lift_s, kPositive);
  v.Number("top_descent_m", c.top_descent_m, kNonNegative);
  v.Number("top_descent_s", c.top_descent_s, kPositive);
}

template <class V>
void Describe(V& v, PlaceConfig& c) {
  v.Number("lower_s", c.lower_s, kPositive);
  v.Number("release_grip", c.release_grip, kProbability);
  v.Number("open_s", c.open_s, kPositive);
  v.Number("retract_s", c.retract_s, kPositive);
  v.Number("retract_up_m", c.retract_up_m, kNonNegative);
}

template <class V>
void Describe(V& v, RegraspConfig& c) {
  v.Number("lower_m", c.lower_m, kNonNegative);
  v.Number("lower_s", c.lower_s, kPositive);
  v.Number("open_deg", c.open_deg, kNonNegative);
  v.Number("open_s", c.open_s, kPositive);
  v.Number("close_s", c.close_s, kPositive);
}

template <class V>
void Describe(V& v, PourConfig& c) {
  v.Range("roll_deg", c.roll_deg, kAngle);
  v.Number("roll_s", c.roll_s, kPositive);
  v.Range("hold_s", c.hold_s, kNonNegative);
  v.Number("hold_roll_deg", c.hold_roll_deg, kAngle);
  v.Number("return_s", c.return_s, kPositive);
  v.Number("height_m", c.height_m, kNonNegative);
}

template <class V>
void Describe(V& v, ScrewStrongConfig& c) {
  v.Counts("turns", c.turns, 1, 100);
  v.Range("amplitude_deg", c.amplitude_deg, kAngle);
  v.Number("period_s", c.period_s, kPositive);
  v.Number("pressure_factor", c.pressure_factor, kPositive);
  v.Number("regrip_deg", c.regrip_deg, kNonNegative);
  v.Number("push_m", c.push_m, kNonNegative);
  v.Number("height_m", c.height_m, kNonNegative);
}

template <class V>
void Describe(V& v, ScrewLightConfig& c) {
  v.Counts("cycles", c.cycles, 1, 100);
  v.Range("amplitude_deg", c.amplitude_deg, kFlexion);
  v.Number("period_s", c.period_s, kPositive);
  v.Array("finger_weights", c.finger_weights, kWeight);
  v.Number("pressure_factor", c.pressure_factor, kPositive);
  v.Number("height_m", c.height_m, kNonNegative);
}

template <class V>
void Describe(V& v, HammerConfig& c) {
  v.Counts("strikes", c.strikes, 1, 100);
  v.Range("raise_m", c.raise_m, kNonNegative);
  v.Number("cock_deg", c.cock_deg, kAngle);
  v.Array("axis", c.axis, kAny);
  v.Number("grip_factor", c.grip_factor, kPositive);
  v.Number("backswing_s", c.backswing_s, kPositive);
  v.Number("downswing_s", c.downswing_s, kPositive);
  v.Number("rebound_m", c.rebound_m, kNonNegative);
  v.Number("rebound_s", c.rebound_s, kPositive);
  v.Number("pause_s", c.pause_s, kNonNegative);
  v.Number("impact_factor", c.impact_factor, kNonNegative);
  v.Number("impact_decay_s", c.impact_decay_s, kPositive);
  v.Number("height_m", c.height_m, kNonNegative);
}

template <class V>
void Describe(V& v, TapeConfig& c) {
  v.Range("stroke_m", c.stroke_m, kNonNegative);
  v.Number("speed_m_s", c.speed_m_s, kPositive);
  v.Array("direction", c.direction, kAny);
  v.Number("hover_m", c.hover_m, kNonNegative);
  v.Number("press_s", c.press_s, kPositive);
  v.Number("press_down_m", c.press_down_m, kNonNegative);
  v.Number("press_factor", c.press_factor, kPositive);
  v.Number("twist_deg", c.twist_deg, kAngle);
  v.Array("twist_axis", c.twist_axis, kAny);
  v.Number("twist_s", c.twist_s, kPositive);
  v.Number("lift_m", c.lift_m, kNonNegative);
  v.Number("height_m", c.height_m, kNonNegative);
}

template <class V>
void Describe(V& v, CutConfig& c) {
  v.Counts("squeezes", c.squeezes, 1, 100);
  v.Range("flexion_deg", c.flexion_deg, kFlexion);
  v.Number("squeeze_s", c.squeeze_s, kPositive);
  v.Number("release_s", c.release_s, kPositive);
  v.Number("pause_s", c.pause_s, kNonNegative);
  v.Number("pressure_factor", c.pressure_factor, kPositive);
  v.Number("height_m", c.height_m, kNonNegative);
}

template <class V>
void Describe(V& v, OperationsConfig& c) {
  v.Object("grasp", c.grasp);
  v.Object("place", c.place);
  v.Object("regrasp", c.regrasp);
  v.Object("pour", c.pour);
  v.Object("screw_strong", c.screw_strong);
  v.Object("screw_light", c.screw_light);
  v.Object("hammer", c.hammer);
  v.Object("tape", c.tape);
  v.Object("cut", c.cut);
}

template <class V>
void Describe(V& v, SubjectProfile& c) {
  v.Text("name", c.name, {});
  v.Text("sex", c.sex, {"male", "female"});
  v.Number("hand_length_m", c.hand_length_m, kPositive);
  v.Number("strength", c.strength, kPositive);
  v.Number("speed", c.speed, kPositive);
  v.Number("lift_height_m", c.lift_height_m, kNonNegative);
  v.Number("roll_factor", c.roll_factor, kPositive);
  v.Number("curvature_m", c.curvature_m, kAny);
  v.Number("tremor_mm", c.tremor_mm, kNonNegative);
  v.Number("tremor_hz", c.tremor_hz, kPositive);
  v.Number("sway_mm", c.sway_mm, kNonNegative);
}

template <class V>
void Describe(V& v, VariationConfig& c) {
  v.Number("duration", c.duration, kFraction);
  v.Number("amplitude", c.amplitude, kFraction);
  v.Number("location", c.location, kProbability);
  v.Number("orientation_deg", c.orientation_deg, kNonNegative);
  v.Array("rest_position_m", c.rest_position_m, kNonNegative);
}

template <class V>
void Describe(V& v, DisturbanceConfig& c) {
  v.Number("regrasp_probability", c.regrasp_probability, kProbability);
  v.Number("superfluous_probability", c.superfluous_probability, kProbability);
}

template <class V>
void Describe(V& v, FlexSensorConfig& c) {
  v.Number("noise_deg", c.noise_deg, kNonNegative);
  v.Number("gain_sd", c.gain_sd, kNonNegative);
  v.Number("offset_sd_deg", c.offset_sd_deg, kNonNegative);
  v.Number("drift_sd_deg", c.drift_sd_deg, kNonNegative);
  v.Number("drift_time_s", c.drift_time_s, kPositive);
}

template <class V>
void Describe(V& v, PressureSensorConfig& c) {
  v.Number("floor_n", c.floor_n, kNonNegative);
  v.Number("saturation_n", c.saturation_n, kPositive);
  v.Number("noise_n", c.noise_n, kNonNegative);
  v.Number("noise_fraction", c.noise_fraction, kNonNegative);
  v.Number("bend_crosstalk_n_per_deg", c.bend_crosstalk_n_per_deg, kNonNegative);
  v.Number("neighbour_crosstalk", c.neighbour_crosstalk, kProbability);
}

template <class V>
void Describe(V& v, ImuConfig& c) {
  v.Number("noise_deg", c.noise_deg, kNonNegative);
  v.Number("noise_time_s", c.noise_time_s, kPositive);
  v.Number("alignment_sd_deg", c.alignment_sd_deg, kNonNegative);
  v.Number("yaw_drift_sd_deg_per_min", c.yaw_drift_sd_deg_per_min, kNonNegative);
}

template <class V>
void Describe(V& v, TrackerConfig& c) {
  v.Number("jitter_mm", c.jitter_mm, kNonNegative);
  v.Number("bias_sd_mm", c.bias_sd_mm, kNonNegative);
  v.Number("wander_mm", c.wander_mm, kNonNegative);
  v.Number("wander_time_s", c.wander_time_s, kPositive);
}

template <class V>
void Describe(V& v, DropoutConfig& c) {
  v.Number("rate", c.rate, kFraction);
  v.Number("burst_frames", c.burst_frames, kBurst);
}

template <class V>
void Describe(V& v, SensorConfig& c) {
  v.Object("flex", c.flex);
  v.Object("pressure", c.pressure);
  v.Object("imu", c.imu);
  v.Object("tracker", c.tracker);
  v.Object("glove_dropout", c.glove_dropout);
  v.Object("tracker_dropout", c.tracker_dropout);
}

template <class V>
void Describe(V& v, DemonstratorConfig& c) {
  v.Number("rate_hz", c.rate_hz, kRate);
  v.Object("timing", c.timing);
  v.Object("reach", c.reach);
  v.Object("hand", c.hand);
  v.List("objects", c.objects);
  v.Object("operations", c.operations);
  v.List("subjects", c.subjects);
  v.Object("variation", c.variation);
  v.Object("disturbances", c.disturbances);
  v.Object("sensors", c.sensors);
}

namespace {

// ---------------------------------------------------------------------------
// Requirements across members

struct Problem {
  std::vector<std::string> path;  // member names and indices
  std::string message;
};

std::optional<Problem> CrossCheck(const DemonstratorConfig& c) {
  double share = 0;
  for (double s : c.hand.force_share) share += s;
  if (std::abs(share - 1.0) > 1e-6) {
    return Problem{{"hand", "force_share"},
                   fmt::format("expected shares summing to 1, found a sum of {}", share)};
  }
  for (size_t i = 0; i < 5; ++i) {
    if (!(c.hand.open_flexion_deg[i] < c.hand.max_flexion_deg[i]) ||
        !(c.hand.rest_flexion_deg[i] < c.hand.max_flexion_deg[i])) {
      return Problem{{"hand", "max_flexion_deg", std::to_string(i)},
                     fmt::format("expected a fist flexion above the open and rest flexions "
                                 "({} and {}), found {}",
                                 c.hand.open_flexion_deg[i], c.hand.rest_flexion_deg[i],
                                 c.hand.max_flexion_deg[i])};
    }
  }
  auto nonzero = [](const Vec3& v) { return std::hypot(v[0], v[1], v[2]) >= 1e-6; };
  if (!nonzero(c.operations.hammer.axis)) {
    return Problem{{"operations", "hammer", "axis"}, "expected a non-zero axis, found [0, 0, 0]"};
  }
  if (!nonzero(c.operations.tape.twist_axis)) {
    return Problem{{"operations", "tape", "twist_axis"},
                   "expected a non-zero axis, found [0, 0, 0]"};
  }
  if (!nonzero(c.operations.tape.direction)) {
    return Problem{{"operations", "tape", "direction"},
                   "expected a non-zero direction, found [0, 0, 0]"};
  }
  if (!(c.sensors.pressure.floor_n < c.sensors.pressure.saturation_n)) {
    return Problem{{"sensors", "pressure", "saturation_n"},
                   fmt::format("expected a saturation above the floor ({} N), found {}",
                               c.sensors.pressure.floor_n, c.sensors.pressure.saturation_n)};
  }
  std::set<std::string> names;
  for (size_t i = 0; i < c.objects.size(); ++i) {
    if (!names.insert(c.objects[i].name).second) {
      return Problem{{"objects", std::to_string(i), "name"},
                     fmt::format("expected unique object names, found {} twice",
                                 QuoteFound(c.objects[i].name))};
    }
  }
  names.clear();
  for (size_t i = 0; i < c.subjects.size(); ++i) {
    if (!names.insert(c.subjects[i].name).second) {
      return Problem{{"subjects", std::to_string(i), "name"},
                     fmt::format("expected unique subject names, found {} twice",
                                 QuoteFound(c.subjects[i].name))};
    }
  }
  return std::nullopt;
}

}  // namespace

void Validate(const DemonstratorConfig& config) {
  DemonstratorConfig copy = config;  // the field lists take mutable references
  io::FieldChecker checker("");
  Describe(checker, copy);
  if (auto p = CrossCheck(config)) {
    std::string path;
    for (const auto& token : p->path) path += (path.empty() ? "" : ".") + token;
    throw InvalidArgument(fmt::format("{}: {}", path, p->message));
  }
}

io::Json ConfigToJson(const DemonstratorConfig& config) {
  Validate(config);
  DemonstratorConfig copy = config;
  io::Json j = io::Json::object();
  j["format"] = kConfigFormat;
  j["version"] = kConfigVersion;
  io::JsonWriter w(&j);
  Describe(w, copy);
  return j;
}

DemonstratorConfig ParseConfig(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected an object (a demonstrator configuration)");
  io::CheckExactFormatHeader(root, kConfigFormat, kConfigVersion);
  DemonstratorConfig c;
  io::JsonReader reader(root, io::Presence::kOptional);
  reader.Known("format");  // both checked above
  reader.Known("version");
  Describe(reader, c);
  reader.Finish();
  if (auto p = CrossCheck(c)) {
    std::string pointer;
    for (const auto& token : p->path) pointer = io::JoinPointer(pointer, token);
    ThrowInputError(Location{.file = file, .json_pointer = pointer}, p->message);
  }
  return c;
}

DemonstratorConfig ReadConfig(const std::string& path) {
  return ParseConfig(io::ReadInputFile(path, io::JsonReadLimits()), path);
}

void WriteConfig(const std::string& path, const DemonstratorConfig& config) {
  io::WriteFileAtomically(path, io::DumpJson(ConfigToJson(config)));
}

}  // namespace apprentice::demonstrator
