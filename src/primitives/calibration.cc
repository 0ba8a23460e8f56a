// SPDX-License-Identifier: Apache-2.0
#include "apprentice/primitives/calibration.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"

namespace apprentice::primitives {

// ---------------------------------------------------------------------------
// JSON

namespace {

template <size_t N>
io::Json Numbers(const std::array<double, N>& values, std::string_view what) {
  io::Json out = io::Json::array();
  for (double v : values) out.push_back(io::FiniteNumber(v, what));
  return out;
}

template <size_t N>
io::Json Names(const std::array<std::string, N>& names) {
  io::Json out = io::Json::array();
  for (const auto& n : names) out.push_back(n);
  return out;
}

template <size_t N>
void ReadNumbers(const io::JsonValue& v, std::array<double, N>& into) {
  const Eigen::VectorXd x = v.Vector(static_cast<Eigen::Index>(N));
  for (size_t i = 0; i < N; ++i) into[i] = x(static_cast<Eigen::Index>(i));
}

template <size_t N>
void ReadNames(const io::JsonValue& v, std::array<std::string, N>& into) {
  const size_t n = v.ArraySize();
  if (n != N) v.Fail(fmt::format("expected {} channel names, found {}", N, n));
  for (size_t i = 0; i < N; ++i) into[i] = v.At(i).Name();
}

void ReadNumber(const io::JsonValue& object, std::string_view key, double& into) {
  if (auto v = object.Find(key)) into = v->Number();
}

// Turns a Validate message "a.b.finger: ..." into a failure at the JSON
// pointer of that member under `base`.
[[noreturn]] void FailAtMember(const io::JsonValue& root, std::string_view base,
                               const std::string& message) {
  const auto colon = message.find(':');
  std::string pointer(base);
  std::string member = message.substr(0, colon);
  size_t start = 0;
  while (start <= member.size()) {
    const size_t dot = std::min(member.find('.', start), member.size());
    std::string token = member.substr(start, dot - start);
    const auto& fingers = FingerNames();
    if (auto it = std::find(fingers.begin(), fingers.end(), token); it != fingers.end()) {
      token = std::to_string(it - fingers.begin());
    }
    pointer = io::JoinPointer(pointer, token);
    start = dot + 1;
  }
  ThrowInputError(Location{.file = root.file(), .json_pointer = pointer},
                  colon == std::string::npos ? message : message.substr(colon + 2));
}

}  // namespace

io::Json ConfigToJson(const PrimitiveConfig& c) {
  Validate(c.thresholds);
  Validate(c.streams);
  const Thresholds& t = c.thresholds;
  io::Json j;
  j["format"] = kConfigFormat;
  j["version"] = kConfigVersion;
  io::Json th;
  th["bending"] = {{"open_max", Numbers(t.bending.open_max, "bending.open_max")},
                   {"closed_min", Numbers(t.bending.closed_min, "bending.closed_min")}};
  th["pressure"] = {{"contact_min", Numbers(t.pressure.contact_min, "pressure.contact_min")},
                    {"strong_min", Numbers(t.pressure.strong_min, "pressure.strong_min")}};
  th["gesture"] = {{"threshold", t.gesture.threshold}};
  th["rotation"] = {{"threshold", t.rotation.threshold},
                    {"fast_threshold", t.rotation.fast_threshold}};
  th["orientation"] = {{"threshold", t.orientation.threshold}};
  th["motion"] = {{"threshold", t.motion.threshold},
                  {"level2_factor", t.motion.level2_factor},
                  {"level3_factor", t.motion.level3_factor},
                  {"fast_factor", t.motion.fast_factor}};
  j["thresholds"] = std::move(th);
  const ChannelMap& m = c.streams.channels;
  j["channels"] = {{"bend", Names(m.bend)},
                   {"pressure", Names(m.pressure)},
                   {"position", Names(m.position)},
                   {"quaternion", Names(m.quaternion)}};
  j["streams"] = {{"step_s", c.streams.step_s},
                  {"long_motion_steps", c.streams.long_motion_steps},
                  {"demo_long_variables", c.streams.demo_long_variables}};
  // Written only for a set-up without every sensor, so that the files of a
  // full set-up stay byte for byte what they were before sensor groups.
  if (!c.streams.sensors.all()) j["streams"]["sensors"] = SensorList(c.streams.sensors);
  return j;
}

PrimitiveConfig ParseConfig(std::string_view text, std::string file) {
  const io::JsonDocument doc = io::ParseJson(text, std::move(file));
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected an object (a primitive configuration)");
  root.CheckKeys({"format", "version", "thresholds", "channels", "streams"});
  io::CheckExactFormatHeader(root, kConfigFormat, kConfigVersion);
  PrimitiveConfig c;
  if (auto th = root.Find("thresholds")) {
    th->CheckKeys({"bending", "pressure", "gesture", "rotation", "orientation", "motion"});
    Thresholds& t = c.thresholds;
    if (auto b = th->Find("bending")) {
      b->CheckKeys({"open_max", "closed_min"});
      if (auto v = b->Find("open_max")) ReadNumbers(*v, t.bending.open_max);
      if (auto v = b->Find("closed_min")) ReadNumbers(*v, t.bending.closed_min);
    }
    if (auto p = th->Find("pressure")) {
      p->CheckKeys({"contact_min", "strong_min"});
      if (auto v = p->Find("contact_min")) ReadNumbers(*v, t.pressure.contact_min);
      if (auto v = p->Find("strong_min")) ReadNumbers(*v, t.pressure.strong_min);
    }
    if (auto g = th->Find("gesture")) {
      g->CheckKeys({"threshold"});
      ReadNumber(*g, "threshold", t.gesture.threshold);
    }
    if (auto r = th->Find("rotation")) {
      r->CheckKeys({"threshold", "fast_threshold"});
      ReadNumber(*r, "threshold", t.rotation.threshold);
      ReadNumber(*r, "fast_threshold", t.rotation.fast_threshold);
    }
    if (auto o = th->Find("orientation")) {
      o->CheckKeys({"threshold"});
      ReadNumber(*o, "threshold", t.orientation.threshold);
    }
    if (auto m = th->Find("motion")) {
      m->CheckKeys({"threshold", "level2_factor", "level3_factor", "fast_factor"});
      ReadNumber(*m, "threshold", t.motion.threshold);
      ReadNumber(*m, "level2_factor", t.motion.level2_factor);
      ReadNumber(*m, "level3_factor", t.motion.level3_factor);
      ReadNumber(*m, "fast_factor", t.motion.fast_factor);
    }
    try {
      Validate(t);
    } catch (const InvalidArgument& e) {
      FailAtMember(root, "/thresholds", e.what());
    }
  }
  if (auto ch = root.Find("channels")) {
    ch->CheckKeys({"bend", "pressure", "position", "quaternion"});
    ChannelMap& m = c.streams.channels;
    if (auto v = ch->Find("bend")) ReadNames(*v, m.bend);
    if (auto v = ch->Find("pressure")) ReadNames(*v, m.pressure);
    if (auto v = ch->Find("position")) ReadNames(*v, m.position);
    if (auto v = ch->Find("quaternion")) ReadNames(*v, m.quaternion);
  }
  if (auto s = root.Find("streams")) {
    s->CheckKeys({"step_s", "long_motion_steps", "demo_long_variables", "sensors"});
    ReadNumber(*s, "step_s", c.streams.step_s);
    if (auto v = s->Find("long_motion_steps")) c.streams.long_motion_steps = v->Int(1);
    if (auto v = s->Find("demo_long_variables")) c.streams.demo_long_variables = v->Strings();
    if (auto v = s->Find("sensors")) {
      try {
        c.streams.sensors = ParseSensors(v->Strings());
      } catch (const InvalidArgument& e) {
        FailAtMember(root, "/streams", e.what());
      }
    }
    try {
      Validate(c.streams);
    } catch (const InvalidArgument& e) {
      FailAtMember(root, "/streams", e.what());
    }
  }
  return c;
}

PrimitiveConfig ReadConfig(const std::string& path) {
  return ParseConfig(io::ReadInputFile(path, io::JsonReadLimits()), path);
}

void WriteConfig(const std::string& path, const PrimitiveConfig& config) {
  io::WriteFileAtomically(path, io::DumpJson(ConfigToJson(config)));
}

// ---------------------------------------------------------------------------
// Calibration

double Percentile(std::span<const double> values, double p) {
  if (values.empty()) throw InvalidArgument("percentile: expected at least one value, found none");
  if (!(p >= 0 && p <= 100)) {
    throw InvalidArgument(fmt::format("percentile: expected p in [0, 100], found {}", p));
  }
  std::vector<double> v(values.begin(), values.end());
  std::sort(v.begin(), v.end());
  // numpy "linear": position p/100*(n - 1) between order statistics.
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return v[lo] + (v[hi] - v[lo]) * frac;
}

void Validate(const CalibrationOptions& o) {
  auto require = [](bool ok, std::string_view what, std::string_view expected, double found) {
    if (!ok) {
      throw InvalidArgument(
          fmt::format("calibration {}: expected {}, found {}", what, expected, found));
    }
  };
  require(std::isfinite(o.rest_s) && o.rest_s > 0, "rest_s", "seconds > 0", o.rest_s);
  require(o.range_low_percentile >= 0 && o.range_low_percentile < o.range_high_percentile,
          "range_low_percentile", "a percentile in [0, range_high_percentile)",
          o.range_low_percentile);
  require(o.range_high_percentile <= 100, "range_high_percentile", "a percentile <= 100",
          o.range_high_percentile);
  require(o.open_fraction > 0 && o.open_fraction < o.closed_fraction, "open_fraction",
          "a fraction in (0, closed_fraction)", o.open_fraction);
  require(o.closed_fraction < 1, "closed_fraction", "a fraction < 1", o.closed_fraction);
  require(o.noise_percentile >= 0 && o.noise_percentile <= 100, "noise_percentile",
          "a percentile in [0, 100]", o.noise_percentile);
  require(std::isfinite(o.margin) && o.margin >= 1, "margin", "a finite number >= 1", o.margin);
  require(std::isfinite(o.min_contact_n) && o.min_contact_n > 0, "min_contact_n", "a number > 0",
          o.min_contact_n);
  require(std::isfinite(o.min_motion_m) && o.min_motion_m > 0, "min_motion_m", "a number > 0",
          o.min_motion_m);
  require(std::isfinite(o.min_rotation_rad) && o.min_rotation_rad > 0, "min_rotation_rad",
          "a number > 0", o.min_rotation_rad);
  require(std::isfinite(o.min_gesture_deg) && o.min_gesture_deg > 0, "min_gesture_deg",
          "a number > 0", o.min_gesture_deg);
  require(o.strong_percentile >= 0 && o.strong_percentile <= 100, "strong_percentile",
          "a percentile in [0, 100]", o.strong_percentile);
  require(o.min_strong_samples >= 1, "min_strong_samples", "a count >= 1",
          static_cast<double>(o.min_strong_samples));
}

namespace {

// The fault of one channel from all its samples (see ChannelFault), with the
// distinct values seen when it has one.
std::optional<ChannelFinding> Inspect(std::span<const double> samples, CalibratedChannel channel,
                                      size_t finger, double quantised_span) {
  std::vector<double> v(samples.begin(), samples.end());
  std::sort(v.begin(), v.end());
  const double span = v.back() - v.front();
  const double scale = std::max({1.0, std::abs(v.front()), std::abs(v.back())});
  ChannelFinding f{.channel = channel, .finger = finger};
  if (span <= kDeadTolerance * scale) {
    f.fault = ChannelFault::kDead;
    f.values = {v.front()};
    return f;
  }
  v.erase(std::unique(v.begin(), v.end()), v.end());
  if (v.size() > kQuantisedMaxLevels || !(span > quantised_span)) return std::nullopt;
  f.fault = ChannelFault::kQuantised;
  f.values = std::move(v);
  return f;
}

}  // namespace

std::string Describe(const ChannelFinding& f, const PrimitiveConfig& config) {
  const bool bending = f.channel == CalibratedChannel::kBending;
  const size_t i = f.finger;
  const Thresholds& t = config.thresholds;
  const std::string column =
      bending ? config.streams.channels.bend[i] : config.streams.channels.pressure[i];
  const std::string seen =
      f.fault == ChannelFault::kDead
          ? fmt::format("is dead (always {})", f.values.front())
          : fmt::format("is quantised (only the values {})", fmt::join(f.values, ", "));
  const std::string kept = bending
                               ? fmt::format("open_max {}, closed_min {}", t.bending.open_max[i],
                                             t.bending.closed_min[i])
                               : fmt::format("contact_min {}, strong_min {}",
                                             t.pressure.contact_min[i], t.pressure.strong_min[i]);
  return fmt::format("the {} channel of finger {} (column {}) {}: its thresholds are kept ({})",
                     bending ? "bending" : "pressure", FingerNames()[i], column, seen, kept);
}

PrimitiveConfig Calibrate(std::span<const Demonstration* const> recordings,
                          const PrimitiveConfig& config, const CalibrationOptions& options) {
  return CalibrateChannels(recordings, config, options).config;
}

CalibrationResult CalibrateChannels(std::span<const Demonstration* const> recordings,
                                    const PrimitiveConfig& config, const CalibrationOptions& o) {
  Validate(o);
  Validate(config.thresholds);
  if (recordings.empty()) {
    throw InvalidArgument("calibration: expected at least one recording, found none");
  }
  std::array<std::vector<double>, kNumFingers> flexion, pressure, rest_pressure;
  std::vector<double> rest_rotation, rest_gesture;
  std::array<std::vector<double>, 4> rest_motion;  // index n = 1, 2, 3
  const Thresholds& base = config.thresholds;
  int64_t done = 0;
  for (const Demonstration* d : recordings) {
    APPRENTICE_DEMAND(d != nullptr);
    const SampledHand s = SampleHand(*d, config.streams);
    const HandSamples& h = s.samples;
    const Eigen::Index steps = h.size();
    // The rest phase: steps within the first rest_s seconds.
    Eigen::Index rest = 0;
    while (rest < steps && s.times[static_cast<size_t>(rest)] - s.times[0] < o.rest_s) ++rest;
    if (rest < 4) {
      throw InvalidArgument(fmt::format(
          "calibration recording {}: the first {} s hold {} steps, expected at least 4 (a longer "
          "rest phase or a shorter step)",
          d->id, o.rest_s, rest));
    }
    for (Eigen::Index t = 0; t < steps; ++t) {
      for (size_t i = 0; i < kNumFingers; ++i) {
        flexion[i].push_back(h.flexion(t, static_cast<Eigen::Index>(i)));
        pressure[i].push_back(h.pressure(t, static_cast<Eigen::Index>(i)));
      }
    }
    for (Eigen::Index t = 0; t < rest; ++t) {
      for (size_t i = 0; i < kNumFingers; ++i) {
        rest_pressure[i].push_back(std::abs(h.pressure(t, static_cast<Eigen::Index>(i))));
      }
      const auto T = static_cast<size_t>(t);
      if (t >= 1) {
        const Eigen::Vector3d rpy =
            RollPitchYaw((h.orientation[T - 1].conjugate() * h.orientation[T]).toRotationMatrix());
        for (int j = 0; j < 3; ++j) rest_rotation.push_back(std::abs(rpy(j)));
      }
      if (t >= 3) {
        double change = 0;
        for (Eigen::Index i = 0; i < kNumFingers; ++i)
          change += h.flexion(t, i) - h.flexion(t - 3, i);
        rest_gesture.push_back(std::abs(change / kNumFingers));
      }
      for (int n = 1; n <= 3 && n <= t; ++n) {
        const Eigen::Vector3d dp = (h.position.row(t) - h.position.row(t - n)).transpose();
        const Eigen::Vector3d hand = h.orientation[T - static_cast<size_t>(n)].conjugate() * dp;
        for (int k = 0; k < 3; ++k) {
          rest_motion[static_cast<size_t>(n)].push_back(std::abs(dp(k)));
          rest_motion[static_cast<size_t>(n)].push_back(std::abs(hand(k)));
        }
      }
    }
    ProgressTo(o.reporter, "calibrating", ++done, static_cast<int64_t>(recordings.size()));
  }
  CalibrationResult result{.config = config, .findings = {}};
  Thresholds& t = result.config.thresholds;
  // A group absent from the set-up (StreamOptions::sensors) has no readings:
  // its thresholds keep their configured values.
  const Sensors& sensors = config.streams.sensors;
  std::array<bool, kNumFingers> bends{}, presses{};
  for (size_t i = 0; sensors.glove && i < kNumFingers; ++i) {
    // A bending channel is quantised at any span (it must sweep the hand's
    // range); a pressure channel only beyond the contact floor.
    auto bend = Inspect(flexion[i], CalibratedChannel::kBending, i, 0.0);
    auto press = Inspect(pressure[i], CalibratedChannel::kPressure, i, o.min_contact_n);
    bends[i] = !bend.has_value();
    presses[i] = !press.has_value();
    if (bend) result.findings.push_back(std::move(*bend));
    if (press) result.findings.push_back(std::move(*press));
  }
  const auto is_dead = [](const ChannelFinding& f) { return f.fault == ChannelFault::kDead; };
  if (std::ranges::all_of(result.findings, is_dead) &&
      result.findings.size() == 2 * static_cast<size_t>(kNumFingers)) {
    throw InvalidArgument(fmt::format(
        "calibration: every channel is dead (no finger bends and no pressure changes over {} "
        "recording{}), expected recordings that open and close the hand",
        recordings.size(), recordings.size() == 1 ? "" : "s"));
  }
  for (size_t i = 0; sensors.glove && i < kNumFingers; ++i) {
    if (bends[i]) {
      const double lo = Percentile(flexion[i], o.range_low_percentile);
      const double hi = Percentile(flexion[i], o.range_high_percentile);
      if (!(hi > lo)) {
        throw InvalidArgument(fmt::format(
            "calibration: finger {} does not bend (flexion percentiles {} and {} are both {}), "
            "expected recordings that open and close the hand",
            FingerNames()[i], o.range_low_percentile, o.range_high_percentile, lo));
      }
      t.bending.open_max[i] = lo + o.open_fraction * (hi - lo);
      t.bending.closed_min[i] = lo + o.closed_fraction * (hi - lo);
    }
    if (!presses[i]) continue;
    const double contact =
        std::max(o.min_contact_n, o.margin * Percentile(rest_pressure[i], o.noise_percentile));
    t.pressure.contact_min[i] = contact;
    std::vector<double> above;
    std::ranges::copy_if(pressure[i], std::back_inserter(above),
                         [contact](double p) { return p > contact; });
    if (std::cmp_greater_equal(above.size(), o.min_strong_samples)) {
      t.pressure.strong_min[i] = std::max(2 * contact, Percentile(above, o.strong_percentile));
    } else if (!(base.pressure.strong_min[i] > contact)) {
      t.pressure.strong_min[i] = 2 * contact;
    }
  }
  double motion = 0;
  const std::array<double, 4> factor = {0, 1, base.motion.level2_factor, base.motion.level3_factor};
  for (size_t n = 1; n <= 3; ++n) {
    motion = std::max(motion, Percentile(rest_motion[n], o.noise_percentile) / factor[n]);
  }
  if (sensors.position) t.motion.threshold = std::max(o.min_motion_m, o.margin * motion);
  if (sensors.orientation) {
    const double ratio = base.rotation.fast_threshold / base.rotation.threshold;
    t.rotation.threshold =
        std::max(o.min_rotation_rad, o.margin * Percentile(rest_rotation, o.noise_percentile));
    t.rotation.fast_threshold = ratio * t.rotation.threshold;
  }
  if (sensors.glove) {
    t.gesture.threshold =
        std::max(o.min_gesture_deg, o.margin * Percentile(rest_gesture, o.noise_percentile));
  }
  Validate(t);
  return result;
}

}  // namespace apprentice::primitives
