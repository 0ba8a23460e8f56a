// SPDX-License-Identifier: Apache-2.0
// Tests of the primitive-variable streams (seed 003 section 3.2.1, section 4): fixed
// vocabularies with stable ids, sampling onto 0.15 s steps, per-frame tracks
// with only the changes kept, hand_z's long/short runs, demo_short, the
// demo_long merge, and located errors for bad data.

#include "apprentice/primitives/streams.h"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::primitives {
namespace {

std::vector<Channel> Named(const std::vector<std::string>& names) {
  std::vector<Channel> out;
  for (const auto& n : names) out.push_back({n, ""});
  return out;
}

// A demonstration with a glove stream (bend, press, quat channels) and a
// tracker stream (pos channels), both at `rate` Hz; `fill(t, glove_row,
// tracker_row)` sets frame t.
template <class Fill>
Demonstration MakeDemo(int frames, double rate, Fill&& fill) {
  const ChannelMap m;
  std::vector<std::string> glove(m.bend.begin(), m.bend.end());
  glove.insert(glove.end(), m.pressure.begin(), m.pressure.end());
  glove.insert(glove.end(), m.quaternion.begin(), m.quaternion.end());
  FrameMatrix g = FrameMatrix::Zero(frames, 14), p = FrameMatrix::Zero(frames, 3);
  for (int t = 0; t < frames; ++t) {
    g(t, 10) = 1;  // identity quaternion
    fill(t, g.row(t), p.row(t));
  }
  Demonstration d;
  d.id = "d1";
  d.streams.emplace_back("glove", TimeSeries::WithRate(g, Named(glove), rate));
  d.streams.emplace_back("tracker",
                         TimeSeries::WithRate(p, Named({"pos_x", "pos_y", "pos_z"}), rate));
  return d;
}

// Event names of a stream, "frame:symbol".
std::vector<std::string> Events(const PrimitiveStream& s) {
  std::vector<std::string> out;
  for (const auto& e : s.events) {
    out.push_back(std::to_string(e.frame) + ":" + s.vocabulary.Name(e.symbol));
  }
  return out;
}

TEST(Vocabulary, IsFixedWithStableIds) {
  const LabelVocabulary xyz = VariableVocabulary("hand_xyz");
  EXPECT_EQ(xyz.size(), 125);
  EXPECT_EQ(xyz.Name(0), "none");
  // id = x*25 + y*5 + z with none, +, +fast, -, -fast = 0 ... 4.
  EXPECT_EQ(xyz.Id("+x"), 25);
  EXPECT_EQ(xyz.Id("-z_fast"), 4);
  EXPECT_EQ(xyz.Id("+x -y +z_fast"), 25 + 15 + 2);
  EXPECT_EQ(VariableVocabulary("hand_rotation").Id("-roll_fast +yaw"), 100 + 1);
  EXPECT_EQ(VariableVocabulary("hand_rpy").size(), 125);
  EXPECT_EQ(
      VariableVocabulary("hand_z").names(),
      (std::vector<std::string>{"none", "+z_short", "+z_long", "+z_fast_short", "+z_fast_long",
                                "-z_short", "-z_long", "-z_fast_short", "-z_fast_long"}));
  const LabelVocabulary bend = VariableVocabulary("finger_bending");
  EXPECT_EQ(bend.size(), 21);  // (a, b, c) with a + b + c = 5: C(7, 2)
  EXPECT_EQ(bend.Name(0), "open5_half0_closed0");
  EXPECT_EQ(bend.Name(1), "open4_half1_closed0");
  EXPECT_EQ(bend.Name(20), "open0_half0_closed5");
  EXPECT_EQ(VariableVocabulary("finger_pressure").Name(2), "none4_contact0_strong1");
  EXPECT_EQ(VariableVocabulary("hand_orientation").size(), 7);
  EXPECT_EQ(VariableVocabulary("hand_gesture").names(),
            (std::vector<std::string>{"none", "opening", "closing"}));
  EXPECT_EQ(VariableVocabulary("hand_contact").names(),
            (std::vector<std::string>{"none", "contact"}));
  EXPECT_EQ(VariableVocabulary("demo_short").names(),
            (std::vector<std::string>{"none", "+z", "-z"}));
  // demo_long: the merged variables' symbols, prefixed, in variable order.
  const LabelVocabulary dl = VariableVocabulary("demo_long");
  EXPECT_EQ(dl.size(), 125 + 9 + 125 + 7 + 21 + 21 + 3);
  EXPECT_EQ(dl.Name(0), "hand_xyz:none");
  EXPECT_EQ(dl.Name(125), "hand_z:none");
  EXPECT_EQ(dl.Name(dl.size() - 1), "hand_gesture:closing");
  APPRENTICE_EXPECT_THROW_WITH(VariableVocabulary("hand_q"), InvalidArgument,
                               "primitive variable \"hand_q\": expected one of: hand_xyz");
}

TEST(Sampling, StepsAtPointOneFiveSecondsTakeTheFrameAtOrBefore) {
  // 30 Hz: step k at 0.15*k s takes frame floor(4.5*k): 0, 4, 9, 13, 18.
  const Demonstration d = MakeDemo(20, 30.0, [](int t, auto g, auto) { g(0) = t; });
  const SampledHand s = SampleHand(d, {});
  EXPECT_EQ(s.frames, (std::vector<int64_t>{0, 4, 9, 13, 18}));
  ASSERT_EQ(s.samples.size(), 5);
  EXPECT_EQ(s.samples.flexion(2, 0), 9.0);
  EXPECT_EQ(s.samples.flexion(4, 0), 18.0);
  // step_s = 0: every frame is a step.
  EXPECT_EQ(SampleHand(d, {.step_s = 0}).frames.size(), 20u);
}

TEST(Sampling, OtherStreamsAreHeldAtTheirLastFrame) {
  // Tracker at 5 Hz beside a 20 Hz glove: the step at 0.3 s holds the tracker
  // frame at 0.2 s.
  Demonstration d = MakeDemo(20, 20.0, [](int, auto, auto) {});
  FrameMatrix p(4, 3);
  p << 0, 0, 0, 0, 0, 1, 0, 0, 2, 0, 0, 3;
  d.streams[1].second = TimeSeries::WithRate(p, Named({"pos_x", "pos_y", "pos_z"}), 5.0);
  const SampledHand s = SampleHand(d, {});
  // Steps 0, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9 -> tracker frames 0, 0, 1, 2, 3, 3, 3.
  std::vector<double> z;
  for (Eigen::Index k = 0; k < s.samples.position.rows(); ++k)
    z.push_back(s.samples.position(k, 2));
  EXPECT_EQ(z, (std::vector<double>{0, 0, 1, 2, 3, 3, 3}));
}

TEST(Sampling, MissingValuesTakeTheLastValueBefore) {
  Demonstration d = MakeDemo(4, 10.0, [](int t, auto g, auto) { g(1) = 10.0 * t; });
  FrameMatrix g = d.streams[0].second.frames();
  g(0, 1) = std::nan("");  // leading gap: the first value (10)
  g(2, 1) = std::nan("");  // gap: the value before (10)
  d.streams[0].second = TimeSeries::WithRate(g, d.streams[0].second.channels(), 10.0);
  const SampledHand s = SampleHand(d, {.step_s = 0});
  EXPECT_EQ(s.samples.flexion.col(1), Eigen::Vector4d(10, 10, 10, 30));
}

TEST(Sampling, ChannelMapErrors) {
  Demonstration d = MakeDemo(4, 10.0, [](int, auto, auto) {});
  StreamOptions o;
  o.channels.bend[2] = "middle_bend";
  APPRENTICE_EXPECT_THROW_WITH(SampleHand(d, o), InvalidArgument,
                               "no channel \"middle_bend\" (finger bending)");
  // A name in two streams is ambiguous; STREAM:CHANNEL resolves it.
  d.streams[1].second = TimeSeries::WithRate(FrameMatrix::Zero(4, 4),
                                             Named({"pos_x", "pos_y", "pos_z", "bend_thumb"}), 10);
  APPRENTICE_EXPECT_THROW_WITH(
      SampleHand(d, {}), InvalidArgument,
      "channel bend_thumb (finger bending) is in streams glove and tracker");
  o = {};
  o.channels.bend[0] = "glove:bend_thumb";
  EXPECT_NO_THROW(SampleHand(d, o));
  APPRENTICE_EXPECT_THROW_WITH(SampleHand(d, {.step_s = -1}), InvalidArgument,
                               "step_s: expected a finite number of seconds >= 0, found -1");
}

TEST(Sampling, BadDataIsLocatedInTheStreamFile) {
  // A zero quaternion at frame 2: line 4 of the CSV (header on line 1);
  // quat_w is channel 10, column 11 (no time column).
  Demonstration d = MakeDemo(4, 10.0, [](int t, auto g, auto) {
    if (t == 2) g(10) = 0;
  });
  StreamOptions o{.step_s = 0};
  o.stream_files = {{"glove", "rec/d1.glove.csv"}};
  const std::string m = testing::MessageOf<InputError>([&] { SampleHand(d, o); });
  EXPECT_THAT(m, ::testing::HasSubstr("rec/d1.glove.csv:4:11: quaternion (0, 0, 0, 0) has norm 0"));
  // Without the file: the demonstration and stream.
  const std::string m2 = testing::MessageOf<InputError>([&] { SampleHand(d, {.step_s = 0}); });
  EXPECT_THAT(m2, ::testing::HasSubstr("demonstration d1, stream glove:4"));
  // A channel with no value at all.
  Demonstration empty = MakeDemo(3, 10.0, [](int, auto, auto p) { p(1) = std::nan(""); });
  APPRENTICE_EXPECT_THROW_WITH(SampleHand(empty, {}), InputError,
                               "channel pos_y has no value (every frame is missing)");
}

// The hand rises 2 cm/step for `up` steps from step `from` (step_s = 0, 10 Hz).
Demonstration Rising(int frames, int from, int up, double per_step = 0.02) {
  return MakeDemo(frames, 10.0,
                  [=](int t, auto, auto p) { p(2) = per_step * std::clamp(t - from, 0, up); });
}

// Issue 15: a step finer than the frames only repeats them, and its grid grows
// without bound (1e-12 s asked for 8.4 GB).
TEST(Sampling, AStepShorterThanTheSamplePeriodIsRefused) {
  const Demonstration d = Rising(12, 2, 4);  // 10 Hz
  APPRENTICE_EXPECT_THROW_WITH(SampleHand(d, {.step_s = 1e-12}), InvalidArgument,
                               "step_s: expected at most 2147483647 steps in demonstration");
  APPRENTICE_EXPECT_THROW_WITH(CheckStep({.step_s = 1e-12}, d), InvalidArgument,
                               "step_s: expected a step of at least the sample period of "
                               "demonstration");
  APPRENTICE_EXPECT_THROW_WITH(CheckStep({.step_s = 0.05}, d), InvalidArgument,
                               "(0.1 s), found 0.05 s");
  EXPECT_NO_THROW(CheckStep({.step_s = 0.1}, d));
  EXPECT_NO_THROW(CheckStep({.step_s = 0}, d));
  EXPECT_FALSE(SampleHand(d, {.step_s = 0.1}).times.empty());
}

TEST(Streams, HandZRunsAreLongOrShort) {
  // Default long_motion_steps = 4. Rising 2 cm/step (>= phi_m) at frames 3-6:
  // frames 3-6 by the 1-step rule, then 7 (d2 = 2 cm >= 1.5 phi_m) and 8
  // (d3 = 2 cm >= 1.75 phi_m) by the multi-step rule, which still spans the
  // last movement: one run of 6 steps, long.
  auto s = ExtractPrimitives(Rising(12, 2, 4), {}, {.step_s = 0});
  EXPECT_EQ(Events(s.stream("hand_z")),
            (std::vector<std::string>{"0:none", "3:+z_long", "9:none"}));
  // One step of 2 cm: frames 3 (d1), 4 (d2), 5 (d3): 3 steps, short.
  s = ExtractPrimitives(Rising(12, 2, 1), {}, {.step_s = 0});
  EXPECT_EQ(Events(s.stream("hand_z")),
            (std::vector<std::string>{"0:none", "3:+z_short", "6:none"}));
  // Falling fast (6 cm/step) at frames 3-4: fast by d1 at 3-4, then slow by
  // d2 (frame 5) and d3 (frame 6): two short runs.
  s = ExtractPrimitives(Rising(12, 2, 2, -0.06), {}, {.step_s = 0});
  EXPECT_EQ(Events(s.stream("hand_z")),
            (std::vector<std::string>{"0:none", "3:-z_fast_short", "5:-z_short", "7:none"}));
  EXPECT_EQ(Events(s.stream("demo_short")), (std::vector<std::string>{"0:none", "3:-z", "7:none"}));
  // hand_xyz sees the same motion per step, without run lengths.
  EXPECT_EQ(Events(s.stream("hand_xyz")),
            (std::vector<std::string>{"0:none", "3:-z_fast", "5:-z", "7:none"}));
  EXPECT_EQ(s.steps, 12);
}

TEST(Streams, TracksCoverEveryFrameAndKeepOnlyChanges) {
  // 30 Hz, steps of 0.15 s. The hand rises 2 cm per step from 0.45 s to 0.9 s.
  const Demonstration d = MakeDemo(60, 30.0, [](int t, auto, auto p) {
    const double time = t / 30.0;
    p(2) = 0.02 / 0.15 * std::clamp(time - 0.45, 0.0, 0.45);
  });
  const PrimitiveStreams s = ExtractPrimitives(d, {}, {});
  const PrimitiveStream& xyz = s.stream("hand_xyz");
  ASSERT_EQ(xyz.track.num_frames(), 60);
  // Steps: k*0.15 s -> frames 0, 4, 9, 13, 18, 22, 27, 31, 36, 40, ...; z at
  // those frames: 0 up to frame 13, then 2, 3.78, 6, 6, 6, 6 cm. Steps 4-6
  // move by d1 >= 1 cm; step 7 (frame 31) by d2 = 2.2 cm >= 1.5 cm, step 8
  // (frame 36) by d3 = 2.2 cm >= 1.75 cm; step 9 (frame 40) is still.
  EXPECT_EQ(Events(xyz), (std::vector<std::string>{"0:none", "18:+z", "40:none"}));
  for (int64_t t = 0; t < 60; ++t) {
    EXPECT_EQ(xyz.track[t], (t >= 18 && t < 40) ? xyz.vocabulary.Id("+z") : 0) << t;
  }
  EXPECT_DOUBLE_EQ(xyz.events[1].time, 0.6);
  EXPECT_EQ(xyz.Symbols(), (std::vector<int32_t>{0, xyz.vocabulary.Id("+z"), 0}));
  // Every per-frame variable has a track; demo_long has only events.
  ASSERT_EQ(s.streams.size(), VariableNames().size() + 1);
  for (size_t i = 0; i < VariableNames().size(); ++i) {
    EXPECT_EQ(s.streams[i].name, VariableNames()[i]);
    EXPECT_EQ(s.streams[i].track.num_frames(), 60);
  }
  EXPECT_EQ(s.streams.back().name, "demo_long");
  EXPECT_EQ(s.streams.back().track.num_frames(), 0);
  // A track read back (e.g. from a dataset level) gives the same events.
  const PrimitiveStream back =
      StreamFromTrack("hand_xyz", xyz.track, xyz.vocabulary, d.primary_stream());
  EXPECT_EQ(back.events, xyz.events);
}

TEST(Streams, FingersGestureAndContact) {
  // 10 Hz, step_s = 0: all fingers close 10 deg/step from frame 2 to frame 8
  // (10 deg -> 70 deg); index touches from frame 5 (1 N), strongly from frame 7 (6 N).
  const Demonstration d = MakeDemo(10, 10.0, [](int t, auto g, auto) {
    for (int i = 0; i < 5; ++i) g(i) = 10 + 10.0 * std::clamp(t - 2, 0, 6);
    g(6) = t >= 7 ? 6 : t >= 5 ? 1 : 0;
  });
  const PrimitiveStreams s = ExtractPrimitives(d, {}, {.step_s = 0});
  // Flexion per frame: 10 10 10 20 30 40 50 60 70 70: open <= 30 < half <= 60 < closed.
  EXPECT_EQ(Events(s.stream("finger_bending")),
            (std::vector<std::string>{"0:open5_half0_closed0", "5:open0_half5_closed0",
                                      "8:open0_half0_closed5"}));
  // 3-step change: frame 3: 10, frame 4: 20, ... > 10 from frame 4; frame 9: 70 - 50 = 20.
  EXPECT_EQ(Events(s.stream("hand_gesture")), (std::vector<std::string>{"0:none", "4:closing"}));
  EXPECT_EQ(Events(s.stream("finger_pressure")),
            (std::vector<std::string>{"0:none5_contact0_strong0", "5:none4_contact1_strong0",
                                      "7:none4_contact0_strong1"}));
  EXPECT_EQ(Events(s.stream("hand_contact")), (std::vector<std::string>{"0:none", "5:contact"}));
  EXPECT_EQ(Events(s.stream("hand_orientation")), (std::vector<std::string>{"0:+yaw"}));
}

TEST(Streams, DemoLongMergesChangesInTimeWithTiesInVariableOrder) {
  const Demonstration d = Rising(12, 2, 4);
  const PrimitiveStreams s = ExtractPrimitives(d, {}, {.step_s = 0});
  const PrimitiveStream& dl = s.stream("demo_long");
  EXPECT_EQ(Events(dl),
            (std::vector<std::string>{
                "0:hand_xyz:none", "0:hand_z:none", "0:hand_rotation:none",
                "0:hand_orientation:+yaw", "0:finger_bending:open5_half0_closed0",
                "0:finger_pressure:none5_contact0_strong0", "0:hand_gesture:none", "3:hand_xyz:+z",
                "3:hand_z:+z_long", "9:hand_xyz:none", "9:hand_z:none"}));
  EXPECT_EQ(dl.vocabulary, VariableVocabulary("demo_long"));
  // A chosen subset and order.
  StreamOptions o{.step_s = 0};
  o.demo_long_variables = {"hand_z", "hand_contact"};
  const PrimitiveStreams chosen = ExtractPrimitives(d, {}, o);
  const PrimitiveStream& small = chosen.stream("demo_long");
  EXPECT_EQ(Events(small), (std::vector<std::string>{"0:hand_z:none", "0:hand_contact:none",
                                                     "3:hand_z:+z_long", "9:hand_z:none"}));
  EXPECT_EQ(small.vocabulary.size(), 9 + 2);
  o.demo_long_variables = {"hand_z", "hand_z"};
  APPRENTICE_EXPECT_THROW_WITH(ExtractPrimitives(d, {}, o), InvalidArgument,
                               "expected each variable at most once, found hand_z twice");
  o.demo_long_variables = {"demo_long"};
  APPRENTICE_EXPECT_THROW_WITH(ExtractPrimitives(d, {}, o), InvalidArgument,
                               "demo_long_variables: expected names among");
}

TEST(Streams, MergeChecksVocabularies) {
  PrimitiveStream bad{.name = "hand_z", .vocabulary = LabelVocabulary({"a", "b"})};
  const PrimitiveStream* list[] = {&bad};
  APPRENTICE_EXPECT_THROW_WITH(MergeStreams(list), InvalidArgument,
                               "expected the fixed vocabulary of variable hand_z (9 symbols)");
}

TEST(Streams, StreamFromTrackValidates) {
  const TimeSeries primary = TimeSeries::WithRate(FrameMatrix::Zero(3, 1), Named({"a"}), 10.0);
  APPRENTICE_EXPECT_THROW_WITH(
      StreamFromTrack("hand_contact", LabelTrack(std::vector<int32_t>{0, kUnlabelled, 1}),
                      VariableVocabulary("hand_contact"), primary),
      InvalidArgument, "frame 1 has no symbol");
  APPRENTICE_EXPECT_THROW_WITH(
      StreamFromTrack("hand_contact", LabelTrack(std::vector<int32_t>{0, 1}),
                      VariableVocabulary("hand_contact"), primary),
      InvalidArgument, "expected 3 frames");
}

TEST(Streams, StepSymbolsLongThresholdOption) {
  // A +z run of 3 steps (one 2 cm step and its multi-step tail) is long when
  // long_motion_steps = 3.
  const auto s = ExtractPrimitives(Rising(12, 2, 1), {}, {.step_s = 0, .long_motion_steps = 3});
  EXPECT_EQ(Events(s.stream("hand_z")),
            (std::vector<std::string>{"0:none", "3:+z_long", "6:none"}));
  APPRENTICE_EXPECT_THROW_WITH(
      ExtractPrimitives(Rising(12, 2, 3), {}, {.step_s = 0, .long_motion_steps = 0}),
      InvalidArgument, "long_motion_steps: expected an integer >= 1, found 0");
  APPRENTICE_EXPECT_THROW_WITH(StepSymbols("demo_long", {}, {}), InvalidArgument,
                               "expected a per-frame variable");
}

}  // namespace
}  // namespace apprentice::primitives
