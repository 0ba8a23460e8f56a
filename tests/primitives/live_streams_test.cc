// SPDX-License-Identifier: Apache-2.0
// Tests of the streaming primitives (seed 003 section 3.3, read online): the
// events pushed frame by frame equal ExtractPrimitives' (frame, time and
// symbol, every stream) on realistic and random demonstrations, for any
// chunking of the frames into pushes; the steps equal SampleHand's; hand_z's
// latency; missing values; rejected frames leave the stream unchanged. And
// set-ups without a sensor group (issue 21 item 2), batch and live: the
// variables left out, the others unchanged, the absent channels never read.

#include "apprentice/primitives/live_streams.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/primitives/calibration.h"

namespace apprentice::primitives {

// Readable failures for the event vectors.
void PrintTo(const SymbolEvent& e, std::ostream* os) {
  *os << "{frame " << e.frame << ", time " << e.time << ", symbol " << e.symbol << "}";
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180;

// The 17 channels of ChannelMap's default names, in RawFrame's order.
std::vector<Channel> LiveChannels() {
  const ChannelMap m;
  std::vector<Channel> out;
  for (const auto& n : m.bend) out.push_back({n, "deg"});
  for (const auto& n : m.pressure) out.push_back({n, "N"});
  for (const auto& n : m.position) out.push_back({n, "m"});
  for (const auto& n : m.quaternion) out.push_back({n, ""});
  return out;
}

void SetRow(FrameMatrix& f, Eigen::Index t, const RawFrame& r) {
  for (Eigen::Index i = 0; i < kNumFingers; ++i) {
    f(t, i) = r.bend[static_cast<size_t>(i)];
    f(t, kNumFingers + i) = r.pressure[static_cast<size_t>(i)];
  }
  for (Eigen::Index k = 0; k < 3; ++k) f(t, 10 + k) = r.position[static_cast<size_t>(k)];
  for (Eigen::Index k = 0; k < 4; ++k) f(t, 13 + k) = r.quaternion[static_cast<size_t>(k)];
}

// A one-stream demonstration (the live layout) from raw frames; `rate` > 0
// makes a uniformly sampled series (the frames' times are then ignored).
Demonstration MakeDemo(const std::vector<RawFrame>& frames, double rate) {
  FrameMatrix f(static_cast<Eigen::Index>(frames.size()), 17);
  std::vector<double> times;
  for (size_t t = 0; t < frames.size(); ++t) {
    SetRow(f, static_cast<Eigen::Index>(t), frames[t]);
    times.push_back(frames[t].time);
  }
  Demonstration d;
  d.id = "live";
  d.streams.emplace_back("hand", rate > 0 ? TimeSeries::WithRate(f, LiveChannels(), rate)
                                          : TimeSeries::WithTimestamps(f, LiveChannels(), times));
  return d;
}

double Smooth(double t, double t0, double t1) {  // 0 before t0, 1 after t1, cosine between
  if (t <= t0) return 0;
  if (t >= t1) return 1;
  return 0.5 - 0.5 * std::cos(std::numbers::pi * (t - t0) / (t1 - t0));
}

// A realistic 12 s grasp-pour-place at `rate` Hz: reach down, close the grip
// (pressure rising to contact and, on thumb and index, strong), lift, roll
// the hand 100 deg and back, carry and lower, open, retreat; 1 mm / 0.5 deg noise
// and 2 % dropped frames per device (NaN rows), from `seed`.
std::vector<RawFrame> RealisticFrames(double rate, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  std::bernoulli_distribution drop(0.02);
  std::vector<RawFrame> out;
  const int n = static_cast<int>(12 * rate);
  for (int i = 0; i < n; ++i) {
    const double t = i / rate;
    RawFrame f{.time = t};
    const double grip = Smooth(t, 2.0, 3.0) - Smooth(t, 9.0, 10.0);
    for (size_t k = 0; k < kNumFingers; ++k) {
      // Fingers close one after the other (0.1 s apart).
      const double g = Smooth(t, 2.0 + 0.1 * static_cast<double>(k), 2.8 + 0.1 * k) -
                       Smooth(t, 9.0 + 0.1 * static_cast<double>(k), 9.8 + 0.1 * k);
      f.bend[k] = 10 + 65 * g + 0.5 * noise(rng);
      f.pressure[k] = std::max(0.0, (k < 2 ? 6.5 : 2.0) * grip + 0.05 * noise(rng));
    }
    f.position[0] = 0.2 + 0.3 * Smooth(t, 0.3, 2.0) + 0.3 * Smooth(t, 7.0, 9.0) + 1e-3 * noise(rng);
    f.position[1] = 0.3 + 0.05 * Smooth(t, 0.3, 2.0) + 1e-3 * noise(rng);
    f.position[2] = 0.25 - 0.15 * Smooth(t, 0.5, 2.0) + 0.2 * Smooth(t, 3.0, 4.5) -
                    0.2 * Smooth(t, 7.5, 9.0) + 0.2 * Smooth(t, 10.0, 11.5) + 1e-3 * noise(rng);
    const double roll =
        (100 * Smooth(t, 4.5, 5.8) - 100 * Smooth(t, 6.0, 7.0) + 0.5 * noise(rng)) * kDeg;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
    f.quaternion = {q.w(), q.x(), q.y(), q.z()};
    if (drop(rng)) {
      f.bend.fill(kNaN);
      f.pressure.fill(kNaN);
      f.quaternion.fill(kNaN);
    }
    if (drop(rng)) f.position.fill(kNaN);
    out.push_back(f);
  }
  return out;
}

// Random frames: irregular times (bursts, and gaps that put several steps on
// one frame), piecewise-constant velocities, jumps in bend and pressure, NaNs
// (including leading gaps).
std::vector<RawFrame> RandomFrames(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<RawFrame> out;
  double t = 10 * u(rng);
  Eigen::Vector3d p(0.5, 0.3, 0.2), v = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  FingerValues bend{}, press{};
  const int lead = static_cast<int>(6 * u(rng));  // leading frames without a glove value
  for (int i = 0; i < n; ++i) {
    RawFrame f;
    const double r = u(rng);
    const double dt = r < 0.05  ? 0.2 + 0.5 * u(rng)
                      : r < 0.2 ? 0.002 + 0.01 * u(rng)
                                : 0.01 + 0.05 * u(rng);
    t += dt;
    f.time = t;
    if (u(rng) < 0.08) {
      // New regime: still, slow or fast, along random axes.
      const double speed =
          std::vector<double>{0, 0, 0.05, 0.15, 0.6}[static_cast<size_t>(5 * u(rng))];
      v = speed * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      w = (u(rng) < 0.5 ? 0.0 : 3.0 * u(rng)) *
          Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    }
    p += v * dt;
    q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(
                 w.norm() * dt, w.norm() > 0 ? w.normalized() : Eigen::Vector3d::UnitX())))
            .normalized();
    for (size_t k = 0; k < kNumFingers; ++k) {
      if (u(rng) < 0.05) bend[k] = 90 * u(rng);
      if (u(rng) < 0.05) press[k] = u(rng) < 0.5 ? 0 : 8 * u(rng);
      f.bend[k] = bend[k];
      f.pressure[k] = press[k];
      if (u(rng) < 0.05 || i < lead) f.bend[k] = kNaN;
      if (u(rng) < 0.05) f.pressure[k] = kNaN;
    }
    f.position = {p.x(), p.y(), p.z()};
    // Not normalised: the stream normalises, as SampleHand does.
    const double scale = 0.5 + u(rng);
    f.quaternion = {scale * q.w(), scale * q.x(), scale * q.y(), scale * q.z()};
    if (u(rng) < 0.05) f.position[static_cast<size_t>(3 * u(rng))] = kNaN;
    if (u(rng) < 0.05) f.quaternion.fill(kNaN);
    out.push_back(f);
  }
  return out;
}

// What a live run produced.
struct LiveRun {
  std::vector<std::vector<SymbolEvent>> events;  // per stream
  std::vector<int64_t> emitted_after;            // per event of `all`: frames pushed when emitted
  std::vector<LiveEvent> all;
  std::vector<LiveStep> steps;
  // complete_until() before the call that emitted each event of `all`.
  std::vector<double> until_before;
  bool until_monotone = true;
};

// Pushes `frames` in chunks of random sizes (1 ... max_chunk, from `seed`),
// then Finish(end).
LiveRun RunLive(StreamingPrimitives& live, const std::vector<RawFrame>& frames, uint64_t seed,
                int max_chunk, std::optional<double> end) {
  LiveRun run;
  run.events.resize(live.stream_names().size());
  double until = live.complete_until();
  auto collect = [&](const LiveUpdate& u) {
    for (const LiveEvent& e : u.events) {
      run.events[static_cast<size_t>(e.stream)].push_back(e.event);
      run.all.push_back(e);
      run.emitted_after.push_back(live.frames());
      run.until_before.push_back(until);
    }
    run.steps.insert(run.steps.end(), u.steps.begin(), u.steps.end());
    run.until_monotone = run.until_monotone && live.complete_until() >= until;
    until = live.complete_until();
  };
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> chunk(1, max_chunk);
  for (size_t i = 0; i < frames.size();) {
    const size_t n = std::min(frames.size() - i, static_cast<size_t>(chunk(rng)));
    if (n == 1) {
      collect(live.Push(frames[i]));
    } else {
      collect(live.Push(std::span<const RawFrame>(frames.data() + i, n)));
    }
    i += n;
  }
  collect(live.Finish(end));
  return run;
}

// Live equals batch: every stream's events, and the steps equal SampleHand's.
void ExpectSameAsBatch(const Demonstration& d, const LiveRun& run, const Thresholds& th,
                       const StreamOptions& o) {
  const PrimitiveStreams batch = ExtractPrimitives(d, th, o);
  const StreamingPrimitives names(th, o);
  ASSERT_EQ(batch.streams.size(), run.events.size());
  for (size_t s = 0; s < batch.streams.size(); ++s) {
    EXPECT_EQ(batch.streams[s].name, names.stream_names()[s]);
    EXPECT_EQ(run.events[s], batch.streams[s].events) << "stream " << batch.streams[s].name;
  }
  const SampledHand sampled = SampleHand(d, o);
  ASSERT_EQ(run.steps.size(), sampled.times.size());
  const std::vector<HandSymbols> symbols = Discretise(sampled.samples, th);
  for (size_t k = 0; k < run.steps.size(); ++k) {
    const auto K = static_cast<int64_t>(k);
    const LiveStep& s = run.steps[k];
    EXPECT_EQ(s.index, K);
    EXPECT_EQ(s.time, sampled.times[k]);
    EXPECT_EQ(s.frame, sampled.frames[k]);
    const HandSample b = sampled.samples.at(K);
    EXPECT_EQ(s.sample.flexion, b.flexion);
    EXPECT_EQ(s.sample.pressure, b.pressure);
    EXPECT_EQ(s.sample.position, b.position);
    EXPECT_EQ(s.sample.orientation.coeffs(), b.orientation.coeffs());
    EXPECT_EQ(s.symbols, symbols[k]);
  }
}

TEST(StreamingPrimitives, RealisticDemonstrationEqualsBatchForRandomChunkings) {
  const Thresholds th;
  const StreamOptions o;
  const std::vector<RawFrame> frames = RealisticFrames(30, 7);
  const Demonstration d = MakeDemo(frames, 30);
  // The raw frames must carry the series' times (start + t / rate).
  std::vector<RawFrame> timed = frames;
  for (size_t t = 0; t < timed.size(); ++t) {
    timed[t] = RawFrameOf(d, static_cast<int64_t>(t));
  }
  const PrimitiveStreams batch = ExtractPrimitives(d, th, o);
  // The demonstration exercises the streams: grip, pressure, z runs, roll.
  for (const char* v :
       {"finger_bending", "finger_pressure", "hand_gesture", "hand_rotation", "hand_orientation"}) {
    EXPECT_GE(batch.stream(v).events.size(), 3u) << v;
  }
  const LabelVocabulary z = VariableVocabulary("hand_z");
  std::vector<std::string> z_names;
  for (int32_t s : batch.stream("hand_z").Symbols()) z_names.push_back(z.Name(s));
  EXPECT_NE(std::find(z_names.begin(), z_names.end(), "+z_long"), z_names.end());
  EXPECT_NE(std::find(z_names.begin(), z_names.end(), "-z_long"), z_names.end());

  for (uint64_t seed = 1; seed <= 4; ++seed) {
    StreamingPrimitives live(th, o);
    const LiveRun run =
        RunLive(live, timed, seed, seed == 1 ? 1 : 12, d.primary_stream().end_time());
    ExpectSameAsBatch(d, run, th, o);
    EXPECT_EQ(live.frames(), static_cast<int64_t>(frames.size()));
    EXPECT_EQ(live.steps(), batch.steps);
  }
}

TEST(StreamingPrimitives, RandomDemonstrationsEqualBatch) {
  std::mt19937_64 rng(2024);
  const Thresholds th;
  // Step periods (0 = one step per frame), hand_z lengths, demo_long orders.
  const std::vector<StreamOptions> options = {
      {},
      {.step_s = 0.1, .long_motion_steps = 1},
      {.step_s = 0, .long_motion_steps = 3},
      {.step_s = 0.15,
       .long_motion_steps = 6,
       .demo_long_variables = {"hand_contact", "hand_z", "demo_short", "hand_xyz"}},
  };
  for (int trial = 0; trial < 24; ++trial) {
    const StreamOptions& o = options[static_cast<size_t>(trial) % options.size()];
    const std::vector<RawFrame> frames = RandomFrames(rng, 40 + static_cast<int>(rng() % 300));
    const Demonstration d = MakeDemo(frames, 0);
    StreamingPrimitives live(th, o);
    // Default end (the timestamps' end_time()) and an explicit one alternate.
    const std::optional<double> end =
        trial % 2 ? std::optional<double>(d.primary_stream().end_time()) : std::nullopt;
    const LiveRun run = RunLive(live, frames, static_cast<uint64_t>(trial), 1 + trial % 7, end);
    SCOPED_TRACE("trial " + std::to_string(trial));
    ExpectSameAsBatch(d, run, th, o);
    // complete_until() is a promise: nothing emitted later is earlier.
    EXPECT_TRUE(run.until_monotone);
    for (size_t i = 0; i < run.all.size(); ++i) {
      EXPECT_GE(run.all[i].event.time, run.until_before[i]);
    }
    EXPECT_EQ(live.complete_until(), std::numeric_limits<double>::infinity());
  }
}

TEST(StreamingPrimitives, SlowFramesPutSeveralStepsOnOneFrame) {
  // 5 Hz frames (every 0.2 s) and steps every 0.15 s: steps 0 (0 s) and 1
  // (0.15 s) both take frame 0, steps 4 (0.6 s) and 5 (0.75 s) frame 3, ...;
  // ExtractPrimitives keeps each frame's last step.
  std::mt19937_64 rng(5);
  const Thresholds th;
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<RawFrame> frames = RandomFrames(rng, 80);
    const Demonstration d = MakeDemo(frames, 5);
    for (size_t t = 0; t < frames.size(); ++t) frames[t].time = d.primary_stream().Time(t);
    StreamingPrimitives live(th);
    const LiveRun run = RunLive(live, frames, 3, 4, d.primary_stream().end_time());
    ExpectSameAsBatch(d, run, th, {});
    // Several steps on one frame happened.
    bool shared = false;
    for (size_t k = 1; k < run.steps.size(); ++k)
      shared |= run.steps[k].frame == run.steps[k - 1].frame;
    EXPECT_TRUE(shared);
  }
}

// Frames at 1 Hz*step with z positions `z` (one step per frame, step_s = 0).
std::vector<RawFrame> ZFrames(const std::vector<double>& z) {
  std::vector<RawFrame> out;
  for (size_t t = 0; t < z.size(); ++t) {
    out.push_back({.time = 0.15 * static_cast<double>(t), .position = {0.5, 0.3, z[t]}});
  }
  return out;
}

TEST(StreamingPrimitives, HandZIsEmittedOnceItsLengthIsKnown) {
  // One step per frame. z rises 2 cm per step over frames 1 ... 4; Table 1 with
  // phi_m = 1 cm: +z at frames 2 ... 4 (1-step difference 2 cm), frame 5 (2-step
  // difference 2 cm >= 1.5 phi_m), frame 6 (3-step difference 2 cm >= 1.75 phi_m),
  // none from frame 7: a run of 5 steps.
  const std::vector<double> z = {0.2, 0.2, 0.22, 0.24, 0.26, 0.26, 0.26, 0.26, 0.26, 0.26};
  const LabelVocabulary vz = VariableVocabulary("hand_z");
  for (const int64_t length : {4, 6}) {
    const StreamOptions o{.step_s = 0, .long_motion_steps = length};
    StreamingPrimitives live({}, o);
    const int32_t hz = live.StreamIndex("hand_z");
    std::vector<std::pair<int64_t, std::string>> seen;  // (frames pushed, "frame:symbol")
    for (const RawFrame& f : ZFrames(z)) {
      for (const LiveEvent& e : live.Push(f).events) {
        if (e.stream == hz) {
          seen.push_back(
              {live.frames(), std::to_string(e.event.frame) + ":" + vz.Name(e.event.symbol)});
        }
      }
    }
    for (const LiveEvent& e : live.Finish().events) {
      if (e.stream == hz)
        seen.push_back({-1, std::to_string(e.event.frame) + ":" + vz.Name(e.event.symbol)});
    }
    if (length == 4) {
      // With one step per frame a step is known with its frame (latency 0):
      // none at once; long once the run reaches 4 steps (frame 5, the 6th
      // frame pushed); none again with frame 7.
      EXPECT_EQ(seen, (std::vector<std::pair<int64_t, std::string>>{
                          {1, "0:none"}, {6, "2:+z_long"}, {8, "7:none"}}));
    } else {
      // Short only when the run ends, at frame 7.
      EXPECT_EQ(seen, (std::vector<std::pair<int64_t, std::string>>{
                          {1, "0:none"}, {8, "2:+z_short"}, {8, "7:none"}}));
    }
  }
}

TEST(StreamingPrimitives, LatencyIsOneFrameExceptHandZAndDemoLong) {
  std::mt19937_64 rng(11);
  const Thresholds th;
  const StreamOptions o;
  const std::vector<RawFrame> frames = RealisticFrames(30, 3);
  const Demonstration d = MakeDemo(frames, 30);
  std::vector<RawFrame> timed;
  for (size_t t = 0; t < frames.size(); ++t)
    timed.push_back(RawFrameOf(d, static_cast<int64_t>(t)));
  StreamingPrimitives live(th, o);
  const LiveRun run = RunLive(live, timed, 1, 1, d.primary_stream().end_time());
  const int32_t hz = live.StreamIndex("hand_z"), dl = live.StreamIndex("demo_long");
  // Frames per step at 30 Hz: 4.5; a step is sampled when the next frame
  // arrives, so an event of frame f is out after at most frame f + 1 ... except
  // hand_z (and demo_long, which waits for it), out within
  // long_motion_steps - 1 more steps: 3 x 4.5 frames, rounded up, + 1.
  const int64_t n = static_cast<int64_t>(timed.size());
  for (size_t i = 0; i < run.all.size(); ++i) {
    const LiveEvent& e = run.all[i];
    if (run.emitted_after[i] == n && e.event.frame >= n - 15) continue;  // flushed by Finish
    const int64_t delay = run.emitted_after[i] - 1 - e.event.frame;
    if (e.stream == hz || e.stream == dl) {
      EXPECT_LE(delay, 15) << live.stream_names()[static_cast<size_t>(e.stream)];
    } else {
      EXPECT_LE(delay, 1) << live.stream_names()[static_cast<size_t>(e.stream)];
    }
  }
}

TEST(StreamingPrimitives, CompleteUntilTrailsTheLastFrameByAtMostTheHandZLatency) {
  // At 30 Hz with long_motion_steps 4: a step is sampled one frame after its
  // time, hand_z waits up to 3 more steps, its pending run starts on the
  // frame of a step: complete_until >= last time - (4 x 0.15 s + 2 frames).
  const std::vector<RawFrame> frames = RealisticFrames(30, 5);
  StreamingPrimitives live({});
  double worst = 0;
  for (const RawFrame& f : frames) {
    live.Push(f);
    if (f.time < 1) continue;
    EXPECT_LE(live.complete_until(), f.time);
    worst = std::max(worst, f.time - live.complete_until());
  }
  EXPECT_LE(worst, 4 * 0.15 + 2.0 / 30);
  EXPECT_GT(worst, 0.15);  // hand_z's runs did hold it back
}

TEST(StreamingPrimitives, LeadingGapsWaitForTheFirstValue) {
  // The thumb's bend is missing for the first 10 frames (1.5 s of steps):
  // SampleHand gives those steps its first value, so nothing is emitted
  // before it arrives, then everything at once, equal to the batch.
  std::vector<RawFrame> frames = ZFrames(std::vector<double>(20, 0.2));
  for (size_t t = 0; t < frames.size(); ++t) {
    frames[t].bend[0] = t < 10 ? kNaN : 80.0;  // first value: closed
  }
  const Demonstration d = MakeDemo(frames, 0);
  StreamingPrimitives live({});
  for (size_t t = 0; t < 10; ++t) {
    const LiveUpdate& u = live.Push(frames[t]);
    EXPECT_TRUE(u.events.empty());
    EXPECT_TRUE(u.steps.empty());
  }
  const LiveUpdate& u = live.Push(frames[10]);
  EXPECT_EQ(u.steps.size(), 10u);  // steps 0 ... 9 (tau <= 1.35 s < frame 10's 1.5 s)
  EXPECT_EQ(u.steps[0].sample.flexion[0], 80.0);
  live.Reset();
  ExpectSameAsBatch(d, RunLive(live, frames, 1, 1, std::nullopt), {}, {});
}

TEST(StreamingPrimitives, RejectedFramesLeaveTheStreamUnchanged) {
  std::mt19937_64 rng(17);
  std::vector<RawFrame> frames = RandomFrames(rng, 120);
  const Demonstration d = MakeDemo(frames, 0);
  StreamingPrimitives live({});
  LiveRun run;
  run.events.resize(live.stream_names().size());
  auto collect = [&](const LiveUpdate& u) {
    for (const LiveEvent& e : u.events)
      run.events[static_cast<size_t>(e.stream)].push_back(e.event);
    run.steps.insert(run.steps.end(), u.steps.begin(), u.steps.end());
  };
  for (size_t t = 0; t < frames.size(); ++t) {
    if (t == 50) {
      RawFrame bad = frames[t];
      bad.quaternion = {0, 0, 0, 0};
      APPRENTICE_EXPECT_THROW_WITH(live.Push(bad), InvalidArgument,
                                   "frame 50: quaternion (0, 0, 0, 0) has norm 0, expected a "
                                   "rotation");
      bad = frames[t];
      bad.time = frames[t - 1].time;
      APPRENTICE_EXPECT_THROW_WITH(live.Push(bad), InvalidArgument,
                                   "expected a finite time after the previous frame's");
      bad.time = kNaN;
      APPRENTICE_EXPECT_THROW_WITH(live.Push(bad), InvalidArgument, "found nan");
      bad = frames[t];
      bad.pressure[2] = std::numeric_limits<double>::infinity();
      APPRENTICE_EXPECT_THROW_WITH(live.Push(bad), InvalidArgument,
                                   "channel press_middle: expected a finite value or NaN "
                                   "(missing), found inf");
    }
    collect(live.Push(frames[t]));
  }
  collect(live.Finish());
  ExpectSameAsBatch(d, run, {}, {});
  APPRENTICE_EXPECT_THROW_WITH(live.Push(frames[0]), InvalidArgument, "after Finish()");
  APPRENTICE_EXPECT_THROW_WITH(live.Finish(), InvalidArgument, "found a second");
}

TEST(StreamingPrimitives, MalformedStreams) {
  // A quaternion component missing until the frame that completes it: the
  // held steps take the first values, here (w, x, y, z) = (0, 0, 0, 0).
  StreamingPrimitives live({});
  RawFrame f0{.time = 0, .quaternion = {0, kNaN, kNaN, kNaN}};
  live.Push(f0);
  RawFrame f1{.time = 0.2, .quaternion = {kNaN, 0, 0, 0}};
  APPRENTICE_EXPECT_THROW_WITH(live.Push(f1), InvalidArgument, "quaternion (0, 0, 0, 0)");
  // A channel that never has a value.
  RawFrame f2{.time = 0.2};
  f2.bend[4] = kNaN;
  live.Reset();
  RawFrame g0 = f2;
  g0.time = 0;
  live.Push(g0);
  live.Push(f2);
  APPRENTICE_EXPECT_THROW_WITH(live.Finish(), InvalidArgument,
                               "channel bend_little has no value (every frame is missing)");
  // An end before the last frame.
  live.Reset();
  live.Push(RawFrame{.time = 1});
  APPRENTICE_EXPECT_THROW_WITH(live.Finish(0.5), InvalidArgument,
                               "expected an end time at or after the last frame's (1), found 0.5");
  // Nothing pushed: nothing emitted.
  live.Reset();
  EXPECT_TRUE(live.Finish().events.empty());
  // Options are validated.
  APPRENTICE_EXPECT_THROW_WITH(StreamingPrimitives({}, {.long_motion_steps = 0}), InvalidArgument,
                               "long_motion_steps");
  APPRENTICE_EXPECT_THROW_WITH(live.StreamIndex("hand"), InvalidArgument, "expected one of");
}

TEST(StreamingPrimitives, SingleFrame) {
  // One frame: step 0 only (a timestamped series of one frame ends where it
  // starts), each stream's first symbol at frame 0.
  StreamingPrimitives live({});
  EXPECT_TRUE(live.Push(RawFrame{.time = 3}).events.empty());
  const LiveUpdate& u = live.Finish();
  ASSERT_EQ(u.steps.size(), 1u);
  EXPECT_EQ(u.steps[0].time, 3.0);
  // One event per variable plus demo_long's seven merged variables.
  EXPECT_EQ(u.events.size(), VariableNames().size() + DefaultDemoLongVariables().size());
  for (const LiveEvent& e : u.events) EXPECT_EQ(e.event.frame, 0);
}

TEST(StreamingPrimitives, RawFrameOfReadsBothDevices) {
  // Two streams at the same times (the demonstrator's glove + tracker).
  const std::vector<RawFrame> frames = RealisticFrames(30, 1);
  const Demonstration one = MakeDemo(frames, 30);
  const FrameMatrix& all = one.primary_stream().frames();
  std::vector<Channel> ch = LiveChannels();
  Demonstration two;
  two.id = "two";
  two.streams.emplace_back(
      "glove", TimeSeries::WithRate(all.leftCols(10), {ch.begin(), ch.begin() + 10}, 30));
  two.streams.emplace_back("tracker",
                           TimeSeries::WithRate(all.rightCols(7), {ch.begin() + 10, ch.end()}, 30));
  for (int64_t t : {0, 17, 359}) {
    const RawFrame a = RawFrameOf(one, t), b = RawFrameOf(two, t);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.position[2], b.position[2]);
    EXPECT_EQ(a.bend[3], b.bend[3]);
  }
  Demonstration other = two;
  other.streams[1].second = TimeSeries::WithRate(all.rightCols(7), {ch.begin() + 10, ch.end()}, 60);
  APPRENTICE_EXPECT_THROW_WITH(RawFrameOf(other, 3), InvalidArgument,
                               "whose frames are not the primary stream's");
  APPRENTICE_EXPECT_THROW_WITH(RawFrameOf(one, 360), InvalidArgument,
                               "expected a frame in [0, 360), found 360");
}

// ---------------------------------------------------------------------------
// Sensor groups

// Every set-up with at least one sensor group, the full one first.
std::vector<Sensors> SetUps() {
  std::vector<Sensors> out;
  for (int mask = 7; mask >= 1; --mask) {
    out.push_back(
        {.glove = (mask & 1) != 0, .orientation = (mask & 2) != 0, .position = (mask & 4) != 0});
  }
  return out;
}

std::vector<std::string> Names(const PrimitiveStreams& p) {
  std::vector<std::string> out;
  for (const auto& s : p.streams) out.push_back(s.name);
  return out;
}

TEST(Sensors, VariablesNeedingEachGroup) {
  EXPECT_EQ(VariablesNeeding("glove"),
            (std::vector<std::string>{"finger_bending", "finger_pressure", "hand_gesture",
                                      "hand_contact"}));
  EXPECT_EQ(VariablesNeeding("orientation"),
            (std::vector<std::string>{"hand_rotation", "hand_orientation", "hand_rpy"}));
  EXPECT_EQ(VariablesNeeding("position"),
            (std::vector<std::string>{"hand_xyz", "hand_z", "hand_rpy", "demo_short"}));
  // Every variable needs some group, so no set-up keeps a variable of no sensor.
  for (const auto& v : VariableNames()) {
    EXPECT_FALSE(HasSensorsFor(v, {.glove = false, .orientation = false, .position = false})) << v;
  }
  StreamOptions glove;
  glove.sensors = {.glove = true, .orientation = false, .position = false};
  EXPECT_EQ(ExtractedVariables(glove), VariablesNeeding("glove"));
  EXPECT_EQ(MergedVariables(glove),
            (std::vector<std::string>{"finger_bending", "finger_pressure", "hand_gesture"}));
  APPRENTICE_EXPECT_THROW_WITH(VariablesNeeding("sonar"), InvalidArgument, "\"sonar\"");
  APPRENTICE_EXPECT_THROW_WITH(HasSensorsFor("hand_speed", {}), InvalidArgument, "\"hand_speed\"");
  APPRENTICE_EXPECT_THROW_WITH(HasSensorsFor(kDemoLong, {}), InvalidArgument, "found demo_long");
}

TEST(Sensors, ExtractionWithoutEachGroupKeepsTheOtherVariablesUnchanged) {
  const Thresholds th;
  const Demonstration d = MakeDemo(RealisticFrames(30, 7), 30);
  const PrimitiveStreams full = ExtractPrimitives(d, th, {});
  for (const Sensors& sensors : SetUps()) {
    StreamOptions o;
    o.sensors = sensors;
    SCOPED_TRACE(fmt::format("sensors {}", fmt::join(SensorList(sensors), ",")));
    // Without the absent groups' channels: they are never looked up.
    const Demonstration without = WithoutAbsentSensors(d, o);
    EXPECT_EQ(
        without.primary_stream().num_channels(),
        (sensors.glove ? 10 : 0) + (sensors.orientation ? 4 : 0) + (sensors.position ? 3 : 0));
    const PrimitiveStreams p = ExtractPrimitives(without, th, o);
    std::vector<std::string> expected = ExtractedVariables(o);
    expected.emplace_back(kDemoLong);
    EXPECT_EQ(Names(p), expected);
    EXPECT_EQ(p.steps, full.steps);
    for (const auto& s : p.streams) {
      if (s.name == kDemoLong) continue;
      const PrimitiveStream& f = full.stream(s.name);
      EXPECT_EQ(s.events, f.events) << s.name;
      EXPECT_TRUE(s.track == f.track) << s.name;
      EXPECT_TRUE(s.vocabulary == f.vocabulary) << s.name;
    }
    // demo_long is the merge of the full extraction's kept variables.
    std::vector<const PrimitiveStream*> kept;
    for (const auto& v : MergedVariables(o)) kept.push_back(&full.stream(v));
    const PrimitiveStream merged = MergeStreams(kept);
    EXPECT_EQ(p.stream(kDemoLong).events, merged.events);
    EXPECT_TRUE(p.stream(kDemoLong).vocabulary == merged.vocabulary);
    if (sensors.all()) {
      EXPECT_EQ(p.stream(kDemoLong).events, full.stream(kDemoLong).events);
    }
    // The sampled hand says which parts hold readings; the others are neutral.
    const SampledHand hand = SampleHand(without, o);
    EXPECT_EQ(hand.sensors, sensors);
    if (!sensors.position) {
      EXPECT_TRUE(hand.samples.position.isZero());
    }
  }
  // The full set-up needs every channel, as before.
  StreamOptions glove_only;
  glove_only.sensors = {.glove = true, .orientation = false, .position = false};
  APPRENTICE_EXPECT_THROW_WITH(ExtractPrimitives(WithoutAbsentSensors(d, glove_only), th, {}),
                               InvalidArgument, "no channel \"pos_x\"");
}

TEST(Sensors, MessagesNameTheGroupAndTheVariablesLeftOut) {
  StreamOptions o;
  EXPECT_TRUE(AbsentSensorMessages(o).empty());
  o.sensors = {.glove = true, .orientation = true, .position = false};
  const std::vector<std::string> one = AbsentSensorMessages(o);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_THAT(one[0], ::testing::HasSubstr("no position (tracker) sensor"));
  EXPECT_THAT(one[0], ::testing::HasSubstr("hand_xyz, hand_z, hand_rpy, demo_short"));
  EXPECT_THAT(one[0], ::testing::HasSubstr("locations"));
  o.sensors = {.glove = false, .orientation = false, .position = true};
  const std::vector<std::string> two = AbsentSensorMessages(o);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_THAT(two[0], ::testing::HasSubstr(
                          "no glove (bending, pressure) sensor in this set-up (primitives.json "
                          "streams.sensors: position): variables finger_bending, finger_pressure, "
                          "hand_gesture, hand_contact are left out"));
  EXPECT_THAT(two[1], ::testing::HasSubstr("hand_rotation, hand_orientation, hand_rpy"));
  // One warning per message through the reporter.
  struct Recorder : Reporter {
    std::vector<std::pair<LogLevel, std::string>> lines;
    void Log(LogLevel level, std::string_view m) override { lines.emplace_back(level, m); }
    void Progress(std::string_view, int64_t, int64_t) override {}
  } recorder;
  ReportAbsentSensors(o, &recorder);
  ASSERT_EQ(recorder.lines.size(), 2u);
  EXPECT_EQ(recorder.lines[0].first, LogLevel::kWarning);
  EXPECT_EQ(recorder.lines[1].second, two[1]);
  ReportAbsentSensors(o, nullptr);  // null-safe
}

TEST(Sensors, ASetUpNeedsASensorAndADemoLongVariable) {
  StreamOptions o;
  o.sensors = ParseSensors(std::vector<std::string>{});
  EXPECT_TRUE(o.sensors.none());
  APPRENTICE_EXPECT_THROW_WITH(Validate(o), InvalidArgument,
                               "sensors: expected at least one sensor group among: glove, "
                               "orientation, position, found none");
  APPRENTICE_EXPECT_THROW_WITH(ParseSensors(std::vector<std::string>{"glove", "sonar"}),
                               InvalidArgument, "found \"sonar\"");
  APPRENTICE_EXPECT_THROW_WITH(ParseSensors(std::vector<std::string>{"glove", "glove"}),
                               InvalidArgument, "found glove twice");
  o.sensors = ParseSensors(std::vector<std::string>{"position"});
  o.demo_long_variables = {"finger_bending", "hand_rotation"};
  APPRENTICE_EXPECT_THROW_WITH(Validate(o), InvalidArgument,
                               "demo_long_variables: expected at least one variable whose sensors "
                               "are present (sensors: position)");
  // Every channel of a removed group gone and no stream left: refused.
  const Demonstration d = MakeDemo(RealisticFrames(30, 7), 30);
  StreamOptions nothing;
  nothing.sensors = {.glove = false, .orientation = false, .position = false};
  APPRENTICE_EXPECT_THROW_WITH(WithoutAbsentSensors(d, nothing), InvalidArgument,
                               "expected a channel of the sensors");
}

TEST(Sensors, ConfigRecordsTheSetUpOnlyWhenAGroupIsAbsent) {
  PrimitiveConfig c;
  const std::string full = io::DumpJson(ConfigToJson(c));
  EXPECT_EQ(full.find("sensors"), std::string::npos);  // a full set-up's file is unchanged
  EXPECT_TRUE(ParseConfig(full, "c.json").streams.sensors.all());
  c.streams.sensors = {.glove = true, .orientation = true, .position = false};
  const std::string glove = io::DumpJson(ConfigToJson(c));
  EXPECT_NE(glove.find("\"sensors\""), std::string::npos);
  EXPECT_EQ(ParseConfig(glove, "c.json").streams.sensors, c.streams.sensors);
  const std::string head = R"({"format": "apprentice-primitive-config", "version": 1, )";
  APPRENTICE_EXPECT_THROW_WITH(ParseConfig(head + R"("streams": {"sensors": []}})", "c.json"),
                               InputError, "c.json:/streams/sensors: expected at least one");
  APPRENTICE_EXPECT_THROW_WITH(
      ParseConfig(head + R"("streams": {"sensors": ["glove", "tracker"]}})", "c.json"), InputError,
      "/streams/sensors: expected names among: glove, orientation, position, found \"tracker\"");
}

TEST(Sensors, LiveWithoutAGroupEqualsBatchAndIgnoresItsChannels) {
  const Thresholds th;
  for (const Sensors& sensors : SetUps()) {
    StreamOptions o;
    o.sensors = sensors;
    SCOPED_TRACE(fmt::format("sensors {}", fmt::join(SensorList(sensors), ",")));
    std::vector<RawFrame> frames = RealisticFrames(30, 11);
    // An absent group's columns hold anything (here garbage and gaps): unread.
    for (size_t i = 0; i < frames.size(); ++i) {
      const double junk = i % 7 == 0 ? kNaN : 1e3 * static_cast<double>(i);
      if (!sensors.glove) frames[i].bend.fill(junk), frames[i].pressure.fill(junk);
      if (!sensors.position) frames[i].position.fill(junk);
      if (!sensors.orientation) frames[i].quaternion.fill(i % 7 == 0 ? kNaN : 0.0);
    }
    StreamingPrimitives live(th, o);
    std::vector<std::string> expected = ExtractedVariables(o);
    expected.emplace_back(kDemoLong);
    EXPECT_EQ(live.stream_names(), expected);
    const LiveRun run =
        RunLive(live, frames, 3, 5, MakeDemo(frames, 30).primary_stream().end_time());
    ExpectSameAsBatch(WithoutAbsentSensors(MakeDemo(frames, 30), o), run, th, o);
    // RawFrameOf reads only the set-up's groups.
    const RawFrame f = RawFrameOf(WithoutAbsentSensors(MakeDemo(frames, 30), o), 4, {}, sensors);
    if (!sensors.position) {
      EXPECT_EQ(f.position, (std::array<double, 3>{0, 0, 0}));
    }
  }
}

TEST(Sensors, CalibrationKeepsTheThresholdsOfAnAbsentGroup) {
  PrimitiveConfig config;
  config.streams.sensors = {.glove = false, .orientation = true, .position = true};
  config.thresholds.bending.open_max[2] = 12;
  config.thresholds.gesture.threshold = 7;
  const Demonstration d =
      WithoutAbsentSensors(MakeDemo(RealisticFrames(30, 5), 30), config.streams);
  const std::vector<const Demonstration*> recordings = {&d};
  const CalibrationResult r = CalibrateChannels(recordings, config, {.rest_s = 0.6});
  EXPECT_TRUE(r.findings.empty());  // no glove channel is inspected
  EXPECT_EQ(r.config.thresholds.bending.open_max, config.thresholds.bending.open_max);
  EXPECT_EQ(r.config.thresholds.pressure.contact_min, config.thresholds.pressure.contact_min);
  EXPECT_EQ(r.config.thresholds.gesture.threshold, 7);
  EXPECT_NE(r.config.thresholds.motion.threshold, config.thresholds.motion.threshold);
}

}  // namespace
}  // namespace apprentice::primitives
