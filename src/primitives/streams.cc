// SPDX-License-Identifier: Apache-2.0
#include "apprentice/primitives/streams.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::primitives {

namespace {

constexpr std::array<std::string_view, 3> kWorldAxes = {"x", "y", "z"};
constexpr std::array<std::string_view, 3> kHandAxes = {"roll", "pitch", "yaw"};
// The order of AxisMotion values inside a compound id (kNone first, so id 0
// is "none").
constexpr int kBase = kNumAxisMotions;

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// 3-axis compound symbols: id = m_0*25 + m_1*5 + m_2 (m = AxisMotion value).
int32_t CompoundId(const AxisMotions& m) {
  return static_cast<int32_t>(static_cast<int>(m[0]) * kBase * kBase +
                              static_cast<int>(m[1]) * kBase + static_cast<int>(m[2]));
}

std::vector<std::string> CompoundNames(const std::array<std::string_view, 3>& axes) {
  std::vector<std::string> names;
  for (int id = 0; id < kBase * kBase * kBase; ++id) {
    const std::array<int, 3> m = {id / (kBase * kBase), (id / kBase) % kBase, id % kBase};
    std::string name;
    for (size_t k = 0; k < 3; ++k) {
      if (m[k] == 0) continue;
      name += (name.empty() ? "" : " ") + Name(static_cast<AxisMotion>(m[k]), axes[k]);
    }
    names.push_back(name.empty() ? "none" : name);
  }
  return names;
}

// Finger-count symbols: (a, b, 5 - a - b) for a = 5 ... 0, b = 5 - a ... 0.
std::vector<std::string> CountNames(std::string_view s0, std::string_view s1, std::string_view s2) {
  std::vector<std::string> names;
  for (int a = kNumFingers; a >= 0; --a) {
    for (int b = kNumFingers - a; b >= 0; --b) {
      names.push_back(fmt::format("{}{}_{}{}_{}{}", s0, a, s1, b, s2, kNumFingers - a - b));
    }
  }
  return names;
}

template <class State>
int32_t CountId(const std::array<State, kNumFingers>& states) {
  int a = 0, b = 0;
  for (State s : states) {
    if (static_cast<int>(s) == 0) ++a;
    if (static_cast<int>(s) == 1) ++b;
  }
  // Index of (a, b) in CountNames' order.
  int id = 0;
  for (int a2 = kNumFingers; a2 > a; --a2) id += kNumFingers - a2 + 1;
  return static_cast<int32_t>(id + (kNumFingers - a - b));
}

std::vector<std::string> HandZNames() {
  std::vector<std::string> names = {"none"};
  for (std::string_view sign : {"+", "-"}) {
    for (std::string_view speed : {"", "_fast"}) {
      for (std::string_view length : {"_short", "_long"}) {
        names.push_back(fmt::format("{}z{}{}", sign, speed, length));
      }
    }
  }
  return names;
}

std::vector<std::string> NamesOf(std::string_view variable) {
  if (variable == "hand_xyz") return CompoundNames(kWorldAxes);
  if (variable == "hand_rpy" || variable == "hand_rotation") return CompoundNames(kHandAxes);
  if (variable == "hand_z") return HandZNames();
  if (variable == "hand_orientation") {
    std::vector<std::string> names;
    for (int i = 0; i < kNumOrientations; ++i) {
      names.emplace_back(Name(static_cast<Orientation>(i)));
    }
    return names;
  }
  if (variable == "finger_bending") return CountNames("open", "half", "closed");
  if (variable == "finger_pressure") return CountNames("none", "contact", "strong");
  if (variable == "hand_gesture") return {"none", "opening", "closing"};
  if (variable == "hand_contact") return {"none", "contact"};
  if (variable == "demo_short") return {"none", "+z", "-z"};
  throw InvalidArgument(fmt::format("primitive variable {}: expected one of: {}, {}",
                                    QuoteFound(variable), JoinNames(VariableNames()), kDemoLong));
}

}  // namespace

const std::vector<std::string>& VariableNames() {
  static const std::vector<std::string> kNames = {
      "hand_xyz",        "hand_z",       "hand_rotation", "hand_orientation", "finger_bending",
      "finger_pressure", "hand_gesture", "hand_contact",  "hand_rpy",         "demo_short"};
  return kNames;
}

const std::vector<std::string>& SensorNames() {
  static const std::vector<std::string> kNames = {"glove", "orientation", "position"};
  return kNames;
}

std::vector<std::string> SensorList(const Sensors& sensors) {
  std::vector<std::string> out;
  if (sensors.glove) out.push_back("glove");
  if (sensors.orientation) out.push_back("orientation");
  if (sensors.position) out.push_back("position");
  return out;
}

Sensors ParseSensors(std::span<const std::string> names) {
  Sensors out{.glove = false, .orientation = false, .position = false};
  for (const std::string& n : names) {
    bool* group = n == "glove"         ? &out.glove
                  : n == "orientation" ? &out.orientation
                  : n == "position"    ? &out.position
                                       : nullptr;
    if (group == nullptr) {
      throw InvalidArgument(fmt::format("sensors: expected names among: {}, found {}",
                                        JoinNames(SensorNames()), QuoteFound(n)));
    }
    if (*group) {
      throw InvalidArgument(
          fmt::format("sensors: expected each sensor group at most once, found {} twice", n));
    }
    *group = true;
  }
  return out;
}

const std::vector<std::string>& VariablesNeeding(std::string_view sensor) {
  // Table 1: bending and pressure come from the glove's flex and force
  // sensors; rotation and orientation from the quaternion; the motions from
  // the tracker's position (hand_rpy, the motion in the hand frame, needs
  // both position and orientation).
  static const std::vector<std::string> kGlove = {"finger_bending", "finger_pressure",
                                                  "hand_gesture", "hand_contact"};
  static const std::vector<std::string> kOrientation = {"hand_rotation", "hand_orientation",
                                                        "hand_rpy"};
  static const std::vector<std::string> kPosition = {"hand_xyz", "hand_z", "hand_rpy",
                                                     "demo_short"};
  if (sensor == "glove") return kGlove;
  if (sensor == "orientation") return kOrientation;
  if (sensor == "position") return kPosition;
  throw InvalidArgument(fmt::format("sensor group {}: expected one of: {}", QuoteFound(sensor),
                                    JoinNames(SensorNames())));
}

bool HasSensorsFor(std::string_view variable, const Sensors& sensors) {
  if (variable == kDemoLong) {
    throw InvalidArgument(
        "primitive variable demo_long: expected a per-frame variable, found demo_long (it "
        "merges the others: MergedVariables)");
  }
  const auto& all = VariableNames();
  if (std::find(all.begin(), all.end(), variable) == all.end()) {
    NamesOf(variable);  // throws naming the variables
  }
  const auto needs = [&](std::string_view sensor) {
    const auto& v = VariablesNeeding(sensor);
    return std::find(v.begin(), v.end(), variable) != v.end();
  };
  return !(needs("glove") && !sensors.glove) && !(needs("orientation") && !sensors.orientation) &&
         !(needs("position") && !sensors.position);
}

std::vector<std::string> ExtractedVariables(const StreamOptions& options) {
  std::vector<std::string> out;
  for (const auto& v : VariableNames()) {
    if (HasSensorsFor(v, options.sensors)) out.push_back(v);
  }
  return out;
}

std::vector<std::string> MergedVariables(const StreamOptions& options) {
  std::vector<std::string> out;
  for (const auto& v : options.demo_long_variables) {
    if (HasSensorsFor(v, options.sensors)) out.push_back(v);
  }
  return out;
}

std::vector<std::string> AbsentSensorMessages(const StreamOptions& options) {
  const std::array<std::pair<bool, const char*>, 3> groups = {
      {{options.sensors.glove, "glove (bending, pressure)"},
       {options.sensors.orientation, "orientation (quaternion)"},
       {options.sensors.position, "position (tracker)"}}};
  std::vector<std::string> out;
  for (size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].first) continue;
    const std::string& name = SensorNames()[g];
    out.push_back(fmt::format(
        "no {} sensor in this set-up (primitives.json streams.sensors: {}): variables {}{} are "
        "left out of extraction, demo_long and the models",
        groups[g].second, JoinNames(SensorList(options.sensors)), JoinNames(VariablesNeeding(name)),
        name == "position" ? " and the operations' locations (loc_ metrics undefined)" : ""));
  }
  return out;
}

void ReportAbsentSensors(const StreamOptions& options, Reporter* reporter) {
  for (const std::string& m : AbsentSensorMessages(options)) LogTo(reporter, LogLevel::kWarning, m);
}

const std::vector<std::string>& DefaultDemoLongVariables() {
  static const std::vector<std::string> kNames = {
      "hand_xyz",       "hand_z",          "hand_rotation", "hand_orientation",
      "finger_bending", "finger_pressure", "hand_gesture"};
  return kNames;
}

void Validate(const StreamOptions& o) {
  if (!std::isfinite(o.step_s) || o.step_s < 0) {
    throw InvalidArgument(
        fmt::format("step_s: expected a finite number of seconds >= 0, found {}", o.step_s));
  }
  if (o.long_motion_steps < 1) {
    throw InvalidArgument(
        fmt::format("long_motion_steps: expected an integer >= 1, found {}", o.long_motion_steps));
  }
  std::set<std::string> seen;
  for (const auto& v : o.demo_long_variables) {
    if (std::find(VariableNames().begin(), VariableNames().end(), v) == VariableNames().end()) {
      throw InvalidArgument(fmt::format("demo_long_variables: expected names among: {}, found {}",
                                        JoinNames(VariableNames()), QuoteFound(v)));
    }
    if (!seen.insert(v).second) {
      throw InvalidArgument(fmt::format(
          "demo_long_variables: expected each variable at most once, found {} twice", v));
    }
  }
  if (o.sensors.none()) {
    throw InvalidArgument(fmt::format(
        "sensors: expected at least one sensor group among: {}, found none (a recording needs "
        "the glove, its orientation or the position tracker)",
        JoinNames(SensorNames())));
  }
  if (MergedVariables(o).empty()) {
    throw InvalidArgument(fmt::format(
        "demo_long_variables: expected at least one variable whose sensors are present (sensors: "
        "{}), found only {}",
        JoinNames(SensorList(o.sensors)), JoinNames(o.demo_long_variables)));
  }
}

LabelVocabulary VariableVocabulary(std::string_view variable) {
  if (variable == kDemoLong) return DemoLongVocabulary(DefaultDemoLongVariables());
  return LabelVocabulary(NamesOf(variable));
}

LabelVocabulary DemoLongVocabulary(std::span<const std::string> variables) {
  std::vector<std::string> names;
  for (const auto& v : variables) {
    for (const auto& s : NamesOf(v)) names.push_back(v + ":" + s);
  }
  return LabelVocabulary(std::move(names));
}

std::vector<int32_t> PrimitiveStream::Symbols() const {
  std::vector<int32_t> out;
  out.reserve(events.size());
  for (const auto& e : events) out.push_back(e.symbol);
  return out;
}

const PrimitiveStream& PrimitiveStreams::stream(std::string_view name) const {
  std::vector<std::string> names;
  for (const auto& s : streams) {
    if (s.name == name) return s;
    names.push_back(s.name);
  }
  throw InvalidArgument(
      fmt::format("stream {}: expected one of: {}", QuoteFound(name), JoinNames(names)));
}

// ---------------------------------------------------------------------------
// Sampling

namespace {

struct ChannelRef {
  size_t stream = 0;
  Eigen::Index column = 0;
};

ChannelRef FindMapped(const Demonstration& d, const std::string& name, std::string_view role) {
  // `STREAM:CHANNEL` when the part before ':' is a stream of d.
  if (const auto colon = name.find(':'); colon != std::string::npos) {
    const std::string stream = name.substr(0, colon);
    for (size_t s = 0; s < d.streams.size(); ++s) {
      if (d.streams[s].first != stream) continue;
      if (auto c = d.streams[s].second.FindChannel(name.substr(colon + 1))) return {s, *c};
    }
  }
  std::optional<ChannelRef> found;
  std::vector<std::string> all;
  for (size_t s = 0; s < d.streams.size(); ++s) {
    for (const auto& ch : d.streams[s].second.channels()) {
      all.push_back(d.streams[s].first + ":" + ch.name);
    }
    if (auto c = d.streams[s].second.FindChannel(name)) {
      if (found) {
        throw InvalidArgument(fmt::format(
            "demonstration {}: channel {} ({}) is in streams {} and {}, expected it in one "
            "(write STREAM:CHANNEL in the channel map)",
            d.id, name, role, d.streams[found->stream].first, d.streams[s].first));
      }
      found = ChannelRef{s, *c};
    }
  }
  if (!found) {
    std::string list = JoinNames(all);
    if (list.size() > 400) list = list.substr(0, 400) + " …";
    // A set-up without that sensor says so (StreamOptions::sensors) rather
    // than filling the channel with a constant.
    throw InvalidArgument(fmt::format(
        "demonstration {}: no channel {} ({}), expected one of the channel map's names among: "
        "{} (a set-up without this sensor lists the others in streams.sensors or --sensors)",
        d.id, QuoteFound(name), role, list));
  }
  return *found;
}

Location Where(const Demonstration& d, const StreamOptions& o, size_t stream, int64_t frame,
               Eigen::Index column) {
  const std::string& name = d.streams[stream].first;
  const TimeSeries& series = d.streams[stream].second;
  if (auto it = o.stream_files.find(name); it != o.stream_files.end()) {
    // A series read with timestamps had a `time` column before the channels.
    return {.file = it->second,
            .line = frame >= 0 ? frame + 2 : 0,
            .column = frame >= 0 ? column + 1 + (series.has_timestamps() ? 1 : 0) : 0};
  }
  return {.file = fmt::format("demonstration {}, stream {}", d.id, name),
          .line = frame >= 0 ? frame + 2 : 0};
}

// The channel's values with missing values filled from the last value
// before them (the first value for a leading gap).
std::vector<double> Filled(const Demonstration& d, const StreamOptions& o, const ChannelRef& c,
                           const std::string& name) {
  const FrameMatrix& f = d.streams[c.stream].second.frames();
  std::vector<double> v(static_cast<size_t>(f.rows()));
  std::optional<double> first;
  for (Eigen::Index t = 0; t < f.rows(); ++t) {
    if (!std::isnan(f(t, c.column))) {
      first = f(t, c.column);
      break;
    }
  }
  if (!first) {
    ThrowInputError(Where(d, o, c.stream, -1, c.column),
                    fmt::format("channel {} has no value (every frame is missing), expected at "
                                "least one number",
                                name));
  }
  double last = *first;
  for (Eigen::Index t = 0; t < f.rows(); ++t) {
    if (!std::isnan(f(t, c.column))) last = f(t, c.column);
    v[static_cast<size_t>(t)] = last;
  }
  return v;
}

// The last frame of `series` whose time is <= tau (frame 0 when tau precedes it).
int64_t FrameAtOrBefore(const TimeSeries& series, double tau) {
  // Times written with few digits must not drop a frame: compare with a
  // tolerance of 1e-9 of the frame period.
  const int64_t n = series.num_frames();
  const double period =
      n > 1 ? (series.Time(n - 1) - series.Time(0)) / static_cast<double>(n - 1) : 1.0;
  const double limit = tau + 1e-9 * period;
  int64_t lo = 0, hi = n;  // first frame with time > limit is in [lo, hi]
  while (lo < hi) {
    const int64_t mid = lo + (hi - lo) / 2;
    if (series.Time(mid) <= limit) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return std::max<int64_t>(lo - 1, 0);
}

}  // namespace

Demonstration WithoutAbsentSensors(const Demonstration& d, const StreamOptions& o) {
  std::vector<std::string> absent;
  const ChannelMap& m = o.channels;
  if (!o.sensors.glove) {
    absent.insert(absent.end(), m.bend.begin(), m.bend.end());
    absent.insert(absent.end(), m.pressure.begin(), m.pressure.end());
  }
  if (!o.sensors.position) absent.insert(absent.end(), m.position.begin(), m.position.end());
  if (!o.sensors.orientation) {
    absent.insert(absent.end(), m.quaternion.begin(), m.quaternion.end());
  }
  std::vector<std::set<Eigen::Index>> drop(d.streams.size());
  for (const std::string& name : absent) {
    const auto colon = name.find(':');
    for (size_t s = 0; s < d.streams.size(); ++s) {
      const bool named = colon != std::string::npos && d.streams[s].first == name.substr(0, colon);
      if (auto c = d.streams[s].second.FindChannel(named ? name.substr(colon + 1) : name)) {
        drop[s].insert(static_cast<Eigen::Index>(*c));
      }
    }
  }
  Demonstration out = d;
  out.streams.clear();
  for (size_t s = 0; s < d.streams.size(); ++s) {
    const TimeSeries& series = d.streams[s].second;
    if (drop[s].empty()) {
      out.streams.push_back(d.streams[s]);
      continue;
    }
    std::vector<Eigen::Index> keep;
    std::vector<Channel> channels;
    for (Eigen::Index c = 0; c < series.num_channels(); ++c) {
      if (drop[s].contains(c)) continue;
      keep.push_back(c);
      channels.push_back(series.channels()[static_cast<size_t>(c)]);
    }
    if (keep.empty()) continue;
    FrameMatrix frames = series.ChannelSubset(keep);
    out.streams.emplace_back(
        d.streams[s].first, series.rate_hz()
                                ? TimeSeries::WithRate(std::move(frames), std::move(channels),
                                                       *series.rate_hz(), series.start_time())
                                : TimeSeries::WithTimestamps(std::move(frames), std::move(channels),
                                                             series.timestamps()));
  }
  if (out.streams.empty()) {
    throw InvalidArgument(fmt::format(
        "demonstration {}: expected a channel of the sensors {} in some stream, found none", d.id,
        JoinNames(SensorList(o.sensors))));
  }
  if (!d.labels.empty() && out.streams.front().first != d.streams.front().first &&
      out.primary_stream().num_frames() != d.primary_stream().num_frames()) {
    throw InvalidArgument(fmt::format(
        "demonstration {}: without the absent sensors the primary stream is {} ({} frames), "
        "expected the {} frames of {} that its label tracks are on",
        d.id, out.streams.front().first, out.primary_stream().num_frames(),
        d.primary_stream().num_frames(), d.streams.front().first));
  }
  return out;
}

void CheckStep(const StreamOptions& o, const Demonstration& d) {
  const TimeSeries& primary = d.primary_stream();
  const int64_t n = primary.num_frames();
  if (o.step_s == 0 || n < 2) return;
  const double period = primary.rate_hz()
                            ? 1.0 / *primary.rate_hz()
                            : (primary.Time(n - 1) - primary.Time(0)) / static_cast<double>(n - 1);
  // A relative tolerance: a step written as the period (0.01 at 100 Hz) passes.
  if (o.step_s < period * (1 - 1e-9)) {
    throw InvalidArgument(fmt::format(
        "step_s: expected a step of at least the sample period of demonstration {} ({:.6g} s), "
        "found {:.6g} s (0 samples every frame)",
        d.id, period, o.step_s));
  }
}

SampledHand SampleHand(const Demonstration& d, const StreamOptions& o) {
  Validate(o);
  const TimeSeries& primary = d.primary_stream();
  SampledHand out;
  const int64_t n = primary.num_frames();
  if (n == 0) throw InvalidArgument(fmt::format("demonstration {}: no frames", d.id));
  // Several steps may share a slow frame (the live form meets them after a
  // dropout), so the library bounds only the count; the commands also refuse
  // a step shorter than the sample period (CheckStep).
  if (o.step_s > 0) {
    const double steps = (primary.end_time() - primary.start_time()) / o.step_s + 1;
    if (!(steps <= static_cast<double>(INT32_MAX))) {
      throw InvalidArgument(fmt::format(
          "step_s: expected at most {} steps in demonstration {}, found {:.6g} ({:.6g} s in "
          "steps of {:.6g} s)",
          INT32_MAX, d.id, steps, primary.end_time() - primary.start_time(), o.step_s));
    }
  }
  // Seed 003 section 3.3: one reading every 0.15 s.
  if (o.step_s == 0) {
    for (int64_t t = 0; t < n; ++t) {
      out.frames.push_back(t);
      out.times.push_back(primary.Time(t));
    }
  } else {
    const double t0 = primary.start_time();
    const double end = primary.end_time();
    for (int64_t k = 0;; ++k) {
      const double tau = t0 + static_cast<double>(k) * o.step_s;
      if (k > 0 && tau >= end) break;
      out.frames.push_back(FrameAtOrBefore(primary, tau));
      out.times.push_back(tau);
    }
  }
  const auto steps = static_cast<Eigen::Index>(out.times.size());
  // Per stream, the frame of every step.
  std::vector<std::vector<int64_t>> stream_frames(d.streams.size());
  for (size_t s = 0; s < d.streams.size(); ++s) {
    auto& sf = stream_frames[s];
    sf.reserve(out.times.size());
    for (double tau : out.times) sf.push_back(FrameAtOrBefore(d.streams[s].second, tau));
  }
  auto sample = [&](const std::string& name, std::string_view role, FrameMatrix& into,
                    Eigen::Index col) {
    const ChannelRef c = FindMapped(d, name, role);
    const std::vector<double> v = Filled(d, o, c, name);
    for (Eigen::Index k = 0; k < steps; ++k) {
      into(k, col) = v[static_cast<size_t>(stream_frames[c.stream][static_cast<size_t>(k)])];
    }
  };
  // An absent group's part is the neutral reading (SampledHand::samples):
  // its channels are never looked up, and no kept variable reads it.
  out.sensors = o.sensors;
  out.samples.flexion.setZero(steps, kNumFingers);
  out.samples.pressure.setZero(steps, kNumFingers);
  out.samples.position.setZero(steps, 3);
  for (Eigen::Index i = 0; o.sensors.glove && i < kNumFingers; ++i) {
    const auto I = static_cast<size_t>(i);
    sample(o.channels.bend[I], "finger bending", out.samples.flexion, i);
    sample(o.channels.pressure[I], "fingertip pressure", out.samples.pressure, i);
  }
  for (Eigen::Index k = 0; o.sensors.position && k < 3; ++k) {
    sample(o.channels.position[static_cast<size_t>(k)], "hand position", out.samples.position, k);
  }
  out.samples.orientation.reserve(out.times.size());
  if (!o.sensors.orientation) {
    out.samples.orientation.assign(out.times.size(), Eigen::Quaterniond::Identity());
    return out;
  }
  FrameMatrix q(steps, 4);
  for (Eigen::Index k = 0; k < 4; ++k) {
    sample(o.channels.quaternion[static_cast<size_t>(k)], "hand orientation quaternion", q, k);
  }
  const ChannelRef qw = FindMapped(d, o.channels.quaternion[0], "hand orientation quaternion");
  for (Eigen::Index k = 0; k < steps; ++k) {
    Eigen::Quaterniond quat(q(k, 0), q(k, 1), q(k, 2), q(k, 3));
    const double norm = quat.norm();
    if (!(norm >= 1e-6)) {
      ThrowInputError(
          Where(d, o, qw.stream, stream_frames[qw.stream][static_cast<size_t>(k)], qw.column),
          fmt::format("quaternion ({}, {}, {}, {}) has norm {:.3g}, expected a rotation (norm "
                      "about 1)",
                      q(k, 0), q(k, 1), q(k, 2), q(k, 3), norm));
    }
    out.samples.orientation.push_back(Eigen::Quaterniond(quat.coeffs() / norm));
  }
  return out;
}

// ---------------------------------------------------------------------------
// Streams

std::vector<int32_t> StepSymbols(std::string_view variable, const std::vector<HandSymbols>& steps,
                                 const StreamOptions& options) {
  std::vector<int32_t> out(steps.size());
  auto each = [&](auto&& f) {
    for (size_t t = 0; t < steps.size(); ++t) out[t] = f(steps[t]);
  };
  if (variable == "hand_xyz") {
    each([](const HandSymbols& s) { return CompoundId(s.world_motion); });
  } else if (variable == "hand_rpy") {
    each([](const HandSymbols& s) { return CompoundId(s.hand_motion); });
  } else if (variable == "hand_rotation") {
    each([](const HandSymbols& s) { return CompoundId(s.rotation); });
  } else if (variable == "hand_orientation") {
    each([](const HandSymbols& s) { return static_cast<int32_t>(s.orientation); });
  } else if (variable == "finger_bending") {
    each([](const HandSymbols& s) { return CountId(s.bending); });
  } else if (variable == "finger_pressure") {
    each([](const HandSymbols& s) { return CountId(s.pressure); });
  } else if (variable == "hand_gesture") {
    each([](const HandSymbols& s) { return static_cast<int32_t>(s.gesture); });
  } else if (variable == "hand_contact") {
    each([](const HandSymbols& s) { return s.contact ? 1 : 0; });
  } else if (variable == "demo_short") {
    // Seed 003 section 4: a simplified sequence of the hand's Z motion (direction only).
    each([](const HandSymbols& s) {
      const int sign = Sign(s.world_motion[2]);
      return sign > 0 ? 1 : sign < 0 ? 2 : 0;
    });
  } else if (variable == "hand_z") {
    // Seed 003 section 4: Z motion "positive or negative, fast or slow, long or
    // short": runs of one per-step z motion, long when >= long_motion_steps.
    size_t start = 0;
    while (start < steps.size()) {
      const AxisMotion m = steps[start].world_motion[2];
      size_t end = start + 1;
      while (end < steps.size() && steps[end].world_motion[2] == m) ++end;
      int32_t id = 0;
      if (m != AxisMotion::kNone) {
        const bool is_long = static_cast<int64_t>(end - start) >= options.long_motion_steps;
        id = 1 + (Sign(m) < 0 ? 4 : 0) + (IsFast(m) ? 2 : 0) + (is_long ? 1 : 0);
      }
      std::fill(out.begin() + static_cast<std::ptrdiff_t>(start),
                out.begin() + static_cast<std::ptrdiff_t>(end), id);
      start = end;
    }
  } else {
    if (variable != kDemoLong) NamesOf(variable);  // throws for an unknown name
    throw InvalidArgument(fmt::format(
        "StepSymbols: {} is merged from other streams, expected a per-frame variable", variable));
  }
  return out;
}

PrimitiveStream StreamFromTrack(std::string name, LabelTrack track, LabelVocabulary vocabulary,
                                const TimeSeries& primary) {
  if (track.num_frames() != primary.num_frames()) {
    throw InvalidArgument(
        fmt::format("stream {}: expected {} frames (as the primary stream), found {}", name,
                    primary.num_frames(), track.num_frames()));
  }
  track.CheckIds(vocabulary.size());
  PrimitiveStream out{.name = std::move(name), .vocabulary = std::move(vocabulary)};
  for (int64_t t = 0; t < track.num_frames(); ++t) {
    if (track[t] == kUnlabelled) {
      throw InvalidArgument(fmt::format(
          "stream {}: frame {} has no symbol, expected one on every frame", out.name, t));
    }
    if (t == 0 || track[t] != track[t - 1]) {
      out.events.push_back({.frame = t, .time = primary.Time(t), .symbol = track[t]});
    }
  }
  out.track = std::move(track);
  return out;
}

PrimitiveStream MergeStreams(std::span<const PrimitiveStream* const> streams) {
  std::vector<std::string> names;
  std::vector<int32_t> offsets;
  int32_t offset = 0;
  for (const PrimitiveStream* s : streams) {
    APPRENTICE_DEMAND(s != nullptr);
    const LabelVocabulary expected = LabelVocabulary(NamesOf(s->name));
    if (!(s->vocabulary == expected)) {
      throw InvalidArgument(fmt::format(
          "stream {}: expected the fixed vocabulary of variable {} ({} symbols), found {} symbols",
          s->name, s->name, expected.size(), s->vocabulary.size()));
    }
    names.push_back(s->name);
    offsets.push_back(offset);
    offset += expected.size();
  }
  PrimitiveStream out{.name = std::string(kDemoLong), .vocabulary = DemoLongVocabulary(names)};
  // Seed 003 section 3.2.1: the sequence of all primitive variables in one file, to
  // keep the chronological dependency between variables. Stable merge by
  // frame; ties keep the variables' order.
  std::vector<std::pair<SymbolEvent, size_t>> all;
  for (size_t v = 0; v < streams.size(); ++v) {
    for (const SymbolEvent& e : streams[v]->events) all.push_back({e, v});
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& a, const auto& b) { return a.first.frame < b.first.frame; });
  for (auto& [e, v] : all) {
    out.events.push_back({.frame = e.frame, .time = e.time, .symbol = offsets[v] + e.symbol});
  }
  return out;
}

PrimitiveStreams ExtractPrimitives(const Demonstration& d, const Thresholds& thresholds,
                                   const StreamOptions& options) {
  Validate(thresholds);
  const SampledHand sampled = SampleHand(d, options);
  const std::vector<HandSymbols> symbols = Discretise(sampled.samples, thresholds);
  const TimeSeries& primary = d.primary_stream();
  PrimitiveStreams out;
  out.steps = static_cast<int64_t>(symbols.size());
  for (const std::string& variable : ExtractedVariables(options)) {
    const std::vector<int32_t> per_step = StepSymbols(variable, symbols, options);
    // Every frame takes the symbol of the latest step at or before it.
    std::vector<int32_t> per_frame(static_cast<size_t>(primary.num_frames()));
    for (size_t k = 0; k < per_step.size(); ++k) {
      const auto begin = static_cast<size_t>(sampled.frames[k]);
      const size_t end =
          k + 1 < per_step.size() ? static_cast<size_t>(sampled.frames[k + 1]) : per_frame.size();
      std::fill(per_frame.begin() + static_cast<std::ptrdiff_t>(begin),
                per_frame.begin() + static_cast<std::ptrdiff_t>(std::max(begin, end)), per_step[k]);
    }
    out.streams.push_back(StreamFromTrack(variable, LabelTrack(std::move(per_frame)),
                                          VariableVocabulary(variable), primary));
  }
  std::vector<const PrimitiveStream*> merged;
  for (const std::string& v : MergedVariables(options)) {
    merged.push_back(&out.stream(v));
  }
  out.streams.push_back(MergeStreams(merged));
  return out;
}

}  // namespace apprentice::primitives
