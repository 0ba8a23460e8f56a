// SPDX-License-Identifier: Apache-2.0
#include "apprentice/primitives/live_streams.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::primitives {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int64_t kNoFrame = std::numeric_limits<int64_t>::max();
// Value layout of one frame: bend, pressure, position, quaternion (w, x, y, z).
constexpr size_t kBend = 0, kPressure = kNumFingers, kPosition = 2 * kNumFingers,
                 kQuaternion = 2 * kNumFingers + 3;

// SampleHand's rejection rule (norm below 1e-6, or NaN), on the same
// arithmetic: Eigen's norm of the (x, y, z, w) coefficients.
double QuaternionNorm(const double* q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).norm(); }

std::string ChannelName(const ChannelMap& m, size_t c) {
  if (c < kPressure) return m.bend[c - kBend];
  if (c < kPosition) return m.pressure[c - kPressure];
  if (c < kQuaternion) return m.position[c - kPosition];
  return m.quaternion[c - kQuaternion];
}

// The (stream, column) of a mapped channel: `STREAM:CHANNEL`, or a name that
// occurs in exactly one stream (SampleHand's lookup).
std::pair<size_t, Eigen::Index> FindChannel(const Demonstration& d, const std::string& name) {
  if (const auto colon = name.find(':'); colon != std::string::npos) {
    for (size_t s = 0; s < d.streams.size(); ++s) {
      if (d.streams[s].first != name.substr(0, colon)) continue;
      if (auto c = d.streams[s].second.FindChannel(name.substr(colon + 1))) return {s, *c};
    }
  }
  std::optional<std::pair<size_t, Eigen::Index>> found;
  for (size_t s = 0; s < d.streams.size(); ++s) {
    if (auto c = d.streams[s].second.FindChannel(name)) {
      if (found) {
        throw InvalidArgument(
            fmt::format("demonstration {}: channel {} is in streams {} and {}, expected it in one",
                        d.id, name, d.streams[found->first].first, d.streams[s].first));
      }
      found = std::pair{s, *c};
    }
  }
  if (!found) {
    throw InvalidArgument(
        fmt::format("demonstration {}: expected a channel {}, found none", d.id, QuoteFound(name)));
  }
  return *found;
}

}  // namespace

RawFrame RawFrameOf(const Demonstration& d, int64_t frame, const ChannelMap& channels,
                    const Sensors& sensors) {
  const TimeSeries& primary = d.primary_stream();
  if (frame < 0 || frame >= primary.num_frames()) {
    throw InvalidArgument(fmt::format("demonstration {}: expected a frame in [0, {}), found {}",
                                      d.id, primary.num_frames(), frame));
  }
  const double time = primary.Time(frame);
  auto value = [&](const std::string& name) {
    const auto [s, column] = FindChannel(d, name);
    const TimeSeries& series = d.streams[s].second;
    // Live mode reads both devices in one frame: a channel in another stream
    // must come at the primary stream's times.
    if (series.num_frames() != primary.num_frames() || series.Time(frame) != time) {
      throw InvalidArgument(fmt::format(
          "demonstration {}: channel {} is in stream {}, whose frames are not the primary "
          "stream's (expected {} frames at the same times, found {} frames)",
          d.id, name, d.streams[s].first, primary.num_frames(), series.num_frames()));
    }
    return series.frames()(frame, column);
  };
  RawFrame out{.time = time};
  for (size_t i = 0; sensors.glove && i < kNumFingers; ++i) {
    out.bend[i] = value(channels.bend[i]);
    out.pressure[i] = value(channels.pressure[i]);
  }
  for (size_t k = 0; sensors.position && k < 3; ++k) out.position[k] = value(channels.position[k]);
  for (size_t k = 0; sensors.orientation && k < 4; ++k) {
    out.quaternion[k] = value(channels.quaternion[k]);
  }
  return out;
}

StreamingPrimitives::StreamingPrimitives(const Thresholds& thresholds, const StreamOptions& options)
    : thresholds_(thresholds), options_(options), discretiser_(thresholds) {
  Validate(options_);
  // Every variable of VariableNames() is computed (groupers_ and the
  // discretiser are indexed by it); the streams are those of
  // ExtractedVariables, and an absent sensor group's channels read the
  // neutral value (SampledHand::samples), which only left-out variables see.
  const std::vector<std::string>& variables = VariableNames();
  const std::vector<std::string> extracted = ExtractedVariables(options_);
  const std::vector<std::string> merged = MergedVariables(options_);
  names_ = extracted;
  names_.emplace_back(kDemoLong);
  for (const auto& v : extracted) vocabularies_.push_back(VariableVocabulary(v));
  vocabularies_.push_back(DemoLongVocabulary(merged));
  for (const auto& v : variables) {
    const auto it = std::find(extracted.begin(), extracted.end(), v);
    stream_of_.push_back(it == extracted.end() ? -1 : static_cast<int32_t>(it - extracted.begin()));
  }
  for (size_t c = 0; c < kChannels; ++c) {
    const bool present = c < kPosition     ? options_.sensors.glove
                         : c < kQuaternion ? options_.sensors.position
                                           : options_.sensors.orientation;
    neutral_[c] = present ? kNaN : (c == kQuaternion ? 1.0 : 0.0);
  }
  merged_position_.assign(variables.size(), -1);
  int32_t offset = 0;
  for (const auto& v : merged) {
    const auto j =
        static_cast<size_t>(std::find(variables.begin(), variables.end(), v) - variables.begin());
    merged_position_[j] = static_cast<int32_t>(merged_.size());
    merged_.push_back(j);
    merged_offset_.push_back(offset);
    offset += VariableVocabulary(v).size();
  }
  hand_z_ = static_cast<size_t>(std::find(variables.begin(), variables.end(), "hand_z") -
                                variables.begin());
  APPRENTICE_DEMAND(hand_z_ < variables.size());
  // hand_z's ids by name in its fixed vocabulary (seed 003 section 4: sign, speed,
  // length), so that they cannot drift from StepSymbols'.
  const LabelVocabulary z = VariableVocabulary("hand_z");
  for (int m = 1; m < kNumAxisMotions; ++m) {
    const auto motion = static_cast<AxisMotion>(m);
    const std::string base = Name(motion, "z");
    z_short_[static_cast<size_t>(m)] = z.Id(base + "_short");
    z_long_[static_cast<size_t>(m)] = z.Id(base + "_long");
  }
  groupers_.resize(variables.size());
  merge_queues_.resize(merged_.size());
  one_step_.resize(1);
  Reset();
}

void StreamingPrimitives::Reset() {
  discretiser_.Reset();
  update_.clear();
  frames_ = 0;
  first_time_ = last_time_ = 0;
  last_.fill(kNaN);
  first_.fill(kNaN);
  known_count_ = 0;
  finished_ = false;
  complete_until_ = -kInfinity;
  next_step_ = 0;
  processed_steps_ = 0;
  held_.clear();
  z_in_run_ = false;
  z_motion_ = AxisMotion::kNone;
  z_length_ = 0;
  z_resolved_ = false;
  z_pending_.clear();
  std::fill(groupers_.begin(), groupers_.end(), Grouper{});
  for (auto& q : merge_queues_) q.clear();
}

int32_t StreamingPrimitives::StreamIndex(std::string_view name) const {
  for (size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<int32_t>(i);
  }
  std::string list;
  for (const auto& n : names_) list += (list.empty() ? "" : ", ") + n;
  throw InvalidArgument(fmt::format("stream {}: expected one of: {}", QuoteFound(name), list));
}

const LabelVocabulary& StreamingPrimitives::vocabulary(int32_t index) const {
  if (index < 0 || static_cast<size_t>(index) >= vocabularies_.size()) {
    throw InvalidArgument(
        fmt::format("stream index: expected 0 … {}, found {}", vocabularies_.size() - 1, index));
  }
  return vocabularies_[static_cast<size_t>(index)];
}

StreamingPrimitives::Values StreamingPrimitives::ToValues(const RawFrame& f) {
  Values v{};
  for (size_t i = 0; i < kNumFingers; ++i) {
    v[kBend + i] = f.bend[i];
    v[kPressure + i] = f.pressure[i];
  }
  for (size_t k = 0; k < 3; ++k) v[kPosition + k] = f.position[k];
  for (size_t k = 0; k < 4; ++k) v[kQuaternion + k] = f.quaternion[k];
  return v;
}

double StreamingPrimitives::StepTime(int64_t k) const {
  // SampleHand's arithmetic, so that step times match to the bit.
  return first_time_ + static_cast<double>(k) * options_.step_s;
}

const LiveUpdate& StreamingPrimitives::Push(double time, const FingerValues& bend,
                                            const FingerValues& pressure,
                                            const std::array<double, 3>& position,
                                            const std::array<double, 4>& quaternion_wxyz) {
  return Push(RawFrame{.time = time,
                       .bend = bend,
                       .pressure = pressure,
                       .position = position,
                       .quaternion = quaternion_wxyz});
}

const LiveUpdate& StreamingPrimitives::Push(const RawFrame& frame) {
  update_.clear();
  PushOne(frame);
  return update_;
}

const LiveUpdate& StreamingPrimitives::Push(std::span<const RawFrame> frames) {
  update_.clear();
  for (const RawFrame& f : frames) PushOne(f);
  return update_;
}

void StreamingPrimitives::PushOne(const RawFrame& frame) {
  // Every check comes before any change, so that a rejected frame leaves the
  // stream as it was and the caller may go on with the next one.
  if (finished_) {
    throw InvalidArgument(
        "StreamingPrimitives::Push: expected a stream not finished, found one "
        "after Finish() (call Reset() first)");
  }
  if (!std::isfinite(frame.time) || (frames_ > 0 && !(frame.time > last_time_))) {
    throw InvalidArgument(fmt::format(
        "frame {}: expected a finite time after the previous frame's ({}), found {}", frames_,
        frames_ > 0 ? fmt::format("{}", last_time_) : std::string("none"), frame.time));
  }
  Values v = ToValues(frame);
  for (size_t c = 0; c < kChannels; ++c) {
    if (!std::isnan(neutral_[c])) v[c] = neutral_[c];  // an absent group (constructor)
  }
  Values next = last_;
  int known = known_count_;
  for (size_t c = 0; c < kChannels; ++c) {
    if (std::isinf(v[c])) {
      throw InvalidArgument(
          fmt::format("frame {}: channel {}: expected a finite value or NaN "
                      "(missing), found {}",
                      frames_, ChannelName(options_.channels, c), v[c]));
    }
    if (std::isnan(v[c])) continue;
    if (std::isnan(next[c])) ++known;
    next[c] = v[c];
  }
  auto check_quaternion = [&](const Values& values, int64_t at) {
    const double norm = QuaternionNorm(&values[kQuaternion]);
    if (!(norm >= 1e-6)) {
      throw InvalidArgument(
          fmt::format("frame {}: quaternion ({}, {}, {}, {}) has norm {:.3g}, expected a rotation "
                      "(norm about 1)",
                      at, values[kQuaternion], values[kQuaternion + 1], values[kQuaternion + 2],
                      values[kQuaternion + 3], norm));
    }
  };
  // SampleHand fills first and checks every sampled quaternion; a pushed
  // frame is checked as soon as its quaternion is complete.
  if (std::none_of(next.begin() + kQuaternion, next.end(),
                   [](double x) { return std::isnan(x); })) {
    check_quaternion(next, frames_);
  }
  // Leading gaps take the channel's first value: when this frame brings the
  // last missing channel, the held steps' quaternions become known.
  const bool completes = known == kChannels && known_count_ < kChannels;
  if (completes) {
    Values first = first_;
    for (size_t c = 0; c < kChannels; ++c) {
      if (std::isnan(first[c])) first[c] = v[c];
    }
    auto backfilled = [&](Values values) {
      for (size_t c = 0; c < kChannels; ++c) {
        if (std::isnan(values[c])) values[c] = first[c];
      }
      return values;
    };
    for (const HeldStep& h : held_) check_quaternion(backfilled(h.values), h.frame);
    if (frames_ > 0) check_quaternion(backfilled(last_), frames_ - 1);
  }

  // Steps whose time precedes this frame take the previous frame (SampleHand:
  // the last frame at or before tau_k, with a tolerance of 1e-9 frame periods;
  // the period is estimated from the frames so far).
  if (options_.step_s > 0 && frames_ > 0) {
    const double tolerance = 1e-9 * (frame.time - first_time_) / static_cast<double>(frames_);
    while (StepTime(next_step_) + tolerance < frame.time) {
      SampleStep(next_step_, frames_ - 1, last_time_);
      ++next_step_;
    }
  }
  for (size_t c = 0; c < kChannels; ++c) {
    if (std::isnan(v[c])) continue;
    if (std::isnan(last_[c])) {
      first_[c] = v[c];
      ++known_count_;
    }
    last_[c] = v[c];
  }
  if (frames_ == 0) first_time_ = frame.time;
  last_time_ = frame.time;
  ++frames_;
  if (completes) {
    for (HeldStep& h : held_) {
      for (size_t c = 0; c < kChannels; ++c) {
        if (std::isnan(h.values[c])) h.values[c] = first_[c];
      }
      ProcessStep(h.index, h.time, h.frame, h.frame_time, h.values);
    }
    held_.clear();
  }
  if (options_.step_s == 0) {
    // One step per frame (StreamOptions::step_s = 0).
    SampleStep(frames_ - 1, frames_ - 1, frame.time);
    ++next_step_;
    Flush(frames_);
  } else {
    // Later steps are at or after this frame.
    Flush(frames_ - 1);
  }
}

const LiveUpdate& StreamingPrimitives::Finish(std::optional<double> end_s) {
  update_.clear();
  if (finished_) {
    throw InvalidArgument(
        "StreamingPrimitives::Finish: expected one call, found a second "
        "(call Reset() first)");
  }
  if (frames_ == 0) {
    finished_ = true;
    return update_;
  }
  if (!Complete()) {
    for (size_t c = 0; c < kChannels; ++c) {
      if (!std::isnan(last_[c])) continue;
      throw InvalidArgument(
          fmt::format("channel {} has no value (every frame is missing), "
                      "expected at least one number",
                      ChannelName(options_.channels, c)));
    }
  }
  // TimeSeries::end_time() of timestamps: the last time plus the mean spacing.
  const double end = end_s ? *end_s
                           : (frames_ > 1 ? last_time_ + (last_time_ - first_time_) /
                                                             static_cast<double>(frames_ - 1)
                                          : first_time_);
  if (!std::isfinite(end) || end < last_time_) {
    throw InvalidArgument(
        fmt::format("Finish: expected an end time at or after the last frame's ({}), found {}",
                    last_time_, end));
  }
  if (options_.step_s > 0) {
    // SampleHand: every step tau_k < end (and step 0) takes the last frame.
    while (next_step_ == 0 || StepTime(next_step_) < end) {
      SampleStep(next_step_, frames_ - 1, last_time_);
      ++next_step_;
    }
  }
  // The last hand_z run ends with the recording.
  if (z_in_run_ && !z_resolved_) {
    for (const PendingZ& p : z_pending_) {
      Feed(hand_z_, p.frame, p.frame_time, z_short_[static_cast<size_t>(z_motion_)]);
    }
    z_pending_.clear();
    z_resolved_ = true;
  }
  Flush(kNoFrame);
  finished_ = true;
  return update_;
}

void StreamingPrimitives::SampleStep(int64_t index, int64_t frame, double frame_time) {
  const double time = options_.step_s > 0 ? StepTime(index) : frame_time;
  if (!Complete()) {
    held_.push_back(
        {.index = index, .time = time, .frame = frame, .frame_time = frame_time, .values = last_});
    return;
  }
  ProcessStep(index, time, frame, frame_time, last_);
}

void StreamingPrimitives::ProcessStep(int64_t index, double time, int64_t frame, double frame_time,
                                      const Values& v) {
  HandSample sample;
  for (size_t i = 0; i < kNumFingers; ++i) {
    sample.flexion[i] = v[kBend + i];
    sample.pressure[i] = v[kPressure + i];
  }
  sample.position = Eigen::Vector3d(v[kPosition], v[kPosition + 1], v[kPosition + 2]);
  // SampleHand's normalisation, operation for operation.
  const Eigen::Quaterniond quat(v[kQuaternion], v[kQuaternion + 1], v[kQuaternion + 2],
                                v[kQuaternion + 3]);
  const double norm = quat.norm();
  APPRENTICE_DEMAND(norm >= 1e-6);  // checked in Push
  sample.orientation = Eigen::Quaterniond(quat.coeffs() / norm);
  const HandSymbols symbols = discretiser_.Push(sample);
  ++processed_steps_;
  update_.steps.push_back(
      {.index = index, .time = time, .frame = frame, .sample = sample, .symbols = symbols});
  const std::vector<std::string>& variables = VariableNames();
  one_step_[0] = symbols;
  for (size_t j = 0; j < variables.size(); ++j) {
    if (j == hand_z_) {
      FeedZ(frame, frame_time, symbols.world_motion[2]);
    } else {
      // The batch mapping itself, one step at a time (latency 0 for every
      // variable but hand_z).
      Feed(j, frame, frame_time, StepSymbols(variables[j], one_step_, options_)[0]);
    }
  }
}

void StreamingPrimitives::FeedZ(int64_t frame, double frame_time, AxisMotion motion) {
  // Seed 003 section 4: a run of one z motion is long from long_motion_steps steps
  // on. Its symbol is known when the run ends or reaches that length; until
  // then its steps wait.
  if (!z_in_run_ || motion != z_motion_) {
    if (z_in_run_ && !z_resolved_) {
      for (const PendingZ& p : z_pending_) {
        Feed(hand_z_, p.frame, p.frame_time, z_short_[static_cast<size_t>(z_motion_)]);
      }
      z_pending_.clear();
    }
    z_in_run_ = true;
    z_motion_ = motion;
    z_length_ = 0;
    z_resolved_ = motion == AxisMotion::kNone;
  }
  ++z_length_;
  const auto m = static_cast<size_t>(motion);
  if (z_resolved_) {
    Feed(hand_z_, frame, frame_time, motion == AxisMotion::kNone ? 0 : z_long_[m]);
    return;
  }
  z_pending_.push_back({.frame = frame, .frame_time = frame_time});
  if (z_length_ >= options_.long_motion_steps) {
    for (const PendingZ& p : z_pending_) Feed(hand_z_, p.frame, p.frame_time, z_long_[m]);
    z_pending_.clear();
    z_resolved_ = true;
  }
}

void StreamingPrimitives::Feed(size_t variable, int64_t frame, double frame_time, int32_t symbol) {
  Grouper& g = groupers_[variable];
  if (g.has_pending && g.frame != frame) Emit(variable);
  g.has_pending = true;
  g.frame = frame;
  g.time = frame_time;
  g.symbol = symbol;
}

void StreamingPrimitives::Emit(size_t variable) {
  // ExtractPrimitives gives every frame the symbol of the last step at or
  // before it and keeps the changes: a frame's last step decides, and an
  // event is kept when it differs from the previous one.
  Grouper& g = groupers_[variable];
  APPRENTICE_DEMAND(g.has_pending);
  g.has_pending = false;
  if (g.has_emitted && g.symbol == g.last_emitted) return;
  g.has_emitted = true;
  g.last_emitted = g.symbol;
  const SymbolEvent event{.frame = g.frame, .time = g.time, .symbol = g.symbol};
  if (stream_of_[variable] >= 0)
    update_.events.push_back({.stream = stream_of_[variable], .event = event});
  if (const int32_t p = merged_position_[variable]; p >= 0) {
    merge_queues_[static_cast<size_t>(p)].push_back(event);
  }
}

void StreamingPrimitives::Flush(int64_t future_frame) {
  // The smallest frame a step not yet fed to a variable can have, and its time
  // (a future frame's time is after the last one; at Finish there is none).
  struct Bound {
    int64_t frame;
    double time;
  };
  const double future_time = future_frame == kNoFrame  ? kInfinity
                             : future_frame == frames_ ? std::nextafter(last_time_, kInfinity)
                                                       : last_time_;
  Bound held{future_frame, future_time};
  if (!held_.empty() && held_.front().frame < held.frame) {
    held = {held_.front().frame, held_.front().frame_time};
  }
  auto frontier = [&](size_t variable) {
    if (variable == hand_z_ && !z_pending_.empty() && z_pending_.front().frame < held.frame) {
      return Bound{z_pending_.front().frame, z_pending_.front().frame_time};
    }
    return held;
  };
  for (size_t j = 0; j < groupers_.size(); ++j) {
    if (groupers_[j].has_pending && groupers_[j].frame < frontier(j).frame) Emit(j);
  }
  // demo_long: MergeStreams orders by frame, ties in variable order; an
  // event is released once no merged variable can still produce an event at
  // or before its frame.
  int64_t limit = kNoFrame;
  complete_until_ = kInfinity;
  for (size_t j = 0; j < groupers_.size(); ++j) {
    const Grouper& g = groupers_[j];
    const Bound b = g.has_pending ? Bound{g.frame, g.time} : frontier(j);
    if (merged_position_[j] >= 0) limit = std::min(limit, b.frame);
    complete_until_ = std::min(complete_until_, b.time);
  }
  const auto demo_long = static_cast<int32_t>(names_.size() - 1);
  for (;;) {
    size_t best = merge_queues_.size();
    for (size_t p = 0; p < merge_queues_.size(); ++p) {
      if (merge_queues_[p].empty()) continue;
      if (best == merge_queues_.size() ||
          merge_queues_[p].front().frame < merge_queues_[best].front().frame) {
        best = p;
      }
    }
    if (best == merge_queues_.size()) break;
    const SymbolEvent e = merge_queues_[best].front();
    if (limit != kNoFrame && e.frame >= limit) break;
    merge_queues_[best].pop_front();
    update_.events.push_back(
        {.stream = demo_long,
         .event = {.frame = e.frame, .time = e.time, .symbol = merged_offset_[best] + e.symbol}});
  }
}

}  // namespace apprentice::primitives
