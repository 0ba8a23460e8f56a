// SPDX-License-Identifier: Apache-2.0
// Tests of the primitive configuration file (JSON round trip, malformed
// files located by JSON pointer) and of calibration from synthetic
// recordings whose thresholds are known in closed form.

#include "apprentice/primitives/calibration.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/io/file.h"

namespace apprentice::primitives {
namespace {

using testing::MessageOf;
using testing::TempDir;

TEST(Percentile, MatchesNumpyLinear) {
  // numpy.percentile([3,1,4,1,5,9,2,6,5,3], p) for p = 0, 5, 25, 50, 90, 99, 100
  // (numpy 1.x, method "linear"): 1.0, 1.0, 2.25, 3.5, 6.299999999999999, 8.73, 9.0.
  const std::vector<double> v = {3, 1, 4, 1, 5, 9, 2, 6, 5, 3};
  EXPECT_NEAR(Percentile(v, 0), 1.0, 1e-12);
  EXPECT_NEAR(Percentile(v, 5), 1.0, 1e-12);
  EXPECT_NEAR(Percentile(v, 25), 2.25, 1e-12);
  EXPECT_NEAR(Percentile(v, 50), 3.5, 1e-12);
  EXPECT_NEAR(Percentile(v, 90), 6.299999999999999, 1e-12);
  EXPECT_NEAR(Percentile(v, 99), 8.73, 1e-12);
  EXPECT_NEAR(Percentile(v, 100), 9.0, 1e-12);
  EXPECT_EQ(Percentile(std::vector<double>{7}, 50), 7);
  APPRENTICE_EXPECT_THROW_WITH(Percentile(std::vector<double>{}, 50), InvalidArgument,
                               "expected at least one value");
  APPRENTICE_EXPECT_THROW_WITH(Percentile(v, 101), InvalidArgument, "expected p in [0, 100]");
}

// --- JSON ----------------------------------------------------------------------

PrimitiveConfig Custom() {
  PrimitiveConfig c;
  c.thresholds.bending.open_max = {11, 12, 13, 14, 15};
  c.thresholds.bending.closed_min = {51, 52, 53, 54, 55.5};
  c.thresholds.pressure.contact_min = {0.1, 0.2, 0.3, 0.4, 0.5};
  c.thresholds.pressure.strong_min = {1, 2, 3, 4, 5};
  c.thresholds.gesture.threshold = 7.25;
  c.thresholds.rotation = {.threshold = 0.05, .fast_threshold = 0.3};
  c.thresholds.orientation.threshold = 0.9;
  c.thresholds.motion = {
      .threshold = 0.004, .level2_factor = 1.4, .level3_factor = 1.8, .fast_factor = 6};
  c.streams.channels.bend = {"thumb_bend", "index_bend", "middle_bend", "ring_bend", "little_bend"};
  c.streams.channels.position = {"x", "y", "z"};
  c.streams.channels.quaternion = {"qw", "qx", "qy", "qz"};
  c.streams.step_s = 0.1;
  c.streams.long_motion_steps = 6;
  c.streams.demo_long_variables = {"hand_z", "finger_bending"};
  return c;
}

void ExpectSame(const PrimitiveConfig& a, const PrimitiveConfig& b) {
  const Thresholds &x = a.thresholds, &y = b.thresholds;
  EXPECT_EQ(x.bending.open_max, y.bending.open_max);
  EXPECT_EQ(x.bending.closed_min, y.bending.closed_min);
  EXPECT_EQ(x.pressure.contact_min, y.pressure.contact_min);
  EXPECT_EQ(x.pressure.strong_min, y.pressure.strong_min);
  EXPECT_EQ(x.gesture.threshold, y.gesture.threshold);
  EXPECT_EQ(x.rotation.threshold, y.rotation.threshold);
  EXPECT_EQ(x.rotation.fast_threshold, y.rotation.fast_threshold);
  EXPECT_EQ(x.orientation.threshold, y.orientation.threshold);
  EXPECT_EQ(x.motion.threshold, y.motion.threshold);
  EXPECT_EQ(x.motion.level2_factor, y.motion.level2_factor);
  EXPECT_EQ(x.motion.level3_factor, y.motion.level3_factor);
  EXPECT_EQ(x.motion.fast_factor, y.motion.fast_factor);
  EXPECT_EQ(a.streams.channels, b.streams.channels);
  EXPECT_EQ(a.streams.step_s, b.streams.step_s);
  EXPECT_EQ(a.streams.long_motion_steps, b.streams.long_motion_steps);
  EXPECT_EQ(a.streams.demo_long_variables, b.streams.demo_long_variables);
}

TEST(ConfigJson, RoundTripsBitExactly) {
  const TempDir dir;
  for (const PrimitiveConfig& c : {PrimitiveConfig{}, Custom()}) {
    WriteConfig(dir / "t.json", c);
    const PrimitiveConfig back = ReadConfig(dir / "t.json");
    ExpectSame(c, back);
    // Written again, the file is byte-identical.
    EXPECT_EQ(io::DumpJson(ConfigToJson(back)), io::ReadInputFile(dir / "t.json"));
  }
  const std::string text = io::ReadInputFile(dir / "t.json");
  EXPECT_EQ(text.rfind("{\n  \"format\": \"apprentice-primitive-config\",\n  \"version\": 1,", 0),
            0u);
}

TEST(ConfigJson, MissingMembersKeepTheirDefaults) {
  const PrimitiveConfig c = ParseConfig(
      R"({"format": "apprentice-primitive-config", "version": 1,
          "thresholds": {"motion": {"threshold": 0.02}},
          "channels": {"position": ["x", "y", "z"]}})",
      "t.json");
  PrimitiveConfig want;
  want.thresholds.motion.threshold = 0.02;
  want.streams.channels.position = {"x", "y", "z"};
  ExpectSame(c, want);
}

std::string ParseError(const std::string& text) {
  return MessageOf<InputError>([&] { ParseConfig(text, "t.json"); });
}

const std::string kHead = R"({"format": "apprentice-primitive-config", "version": 1, )";

TEST(ConfigJson, MalformedFilesAreLocated) {
  EXPECT_THAT(ParseError("{\"format\": \n  ,"), ::testing::HasSubstr("t.json:2:3"));
  EXPECT_THAT(ParseError("[]"), ::testing::HasSubstr("t.json:/: expected an object"));
  EXPECT_THAT(
      ParseError(R"({"format": "apprentice-dataset", "version": 1})"),
      ::testing::HasSubstr("t.json:/format: expected \"apprentice-primitive-config\", found "
                           "\"apprentice-dataset\""));
  EXPECT_THAT(ParseError(R"({"format": "apprentice-primitive-config", "version": 2})"),
              ::testing::HasSubstr("t.json:/version: this build reads version 1, found 2"));
  EXPECT_THAT(ParseError(R"({"format": "apprentice-primitive-config"})"),
              ::testing::HasSubstr("missing member \"version\""));
  EXPECT_THAT(ParseError(kHead + R"("threshold": {}})"), ::testing::HasSubstr("t.json:/"));
  EXPECT_THAT(ParseError(kHead + R"("thresholds": {"bendng": {}}})"),
              ::testing::HasSubstr("bendng"));
  EXPECT_THAT(ParseError(kHead + R"("thresholds": {"bending": {"open_max": [1, 2, 3]}}})"),
              ::testing::HasSubstr("t.json:/thresholds/bending/open_max"));
  EXPECT_THAT(ParseError(kHead + R"("thresholds": {"gesture": {"threshold": "high"}}})"),
              ::testing::HasSubstr("t.json:/thresholds/gesture/threshold"));
  // Consistency errors point at the member that breaks it (finger = index).
  EXPECT_THAT(
      ParseError(kHead + R"("thresholds": {"bending": {"closed_min": [60, 20, 60, 60, 60]}}})"),
      ::testing::HasSubstr(
          "t.json:/thresholds/bending/closed_min/1: expected a finite number > open_max (30)"));
  EXPECT_THAT(ParseError(kHead + R"("thresholds": {"motion": {"threshold": -1}}})"),
              ::testing::HasSubstr("t.json:/thresholds/motion/threshold: expected a finite "
                                   "number > 0, found -1"));
  EXPECT_THAT(ParseError(kHead + R"("thresholds": {"rotation": {"fast_threshold": 0.01}}})"),
              ::testing::HasSubstr("t.json:/thresholds/rotation/fast_threshold"));
  EXPECT_THAT(ParseError(kHead + R"("channels": {"position": ["x", "y"]}})"),
              ::testing::HasSubstr("t.json:/channels/position: expected 3 channel names, found 2"));
  EXPECT_THAT(ParseError(kHead + R"("channels": {"quaternion": ["w", "x", "", "z"]}})"),
              ::testing::HasSubstr("t.json:/channels/quaternion/2"));
  EXPECT_THAT(ParseError(kHead + R"("streams": {"step_s": -0.1}})"),
              ::testing::HasSubstr("t.json:/streams/step_s: expected a finite number of "
                                   "seconds >= 0, found -0.1"));
  EXPECT_THAT(ParseError(kHead + R"("streams": {"long_motion_steps": 0}})"),
              ::testing::HasSubstr("t.json:/streams/long_motion_steps"));
  EXPECT_THAT(ParseError(kHead + R"("streams": {"demo_long_variables": ["hand_q"]}})"),
              ::testing::HasSubstr("t.json:/streams/demo_long_variables: expected names among"));
  EXPECT_THAT(ParseError(kHead + R"("streams": {"step_s": 0.1, "step_s": 0.2}})"),
              ::testing::HasSubstr("step_s"));
}

TEST(ConfigJson, ReadConfigNamesTheFile) {
  const TempDir dir;
  APPRENTICE_EXPECT_THROW_WITH(ReadConfig(dir / "missing.json"), InputError, "missing.json");
  dir.Write("bad.json", kHead + R"("thresholds": {"orientation": {"threshold": 2}}})");
  APPRENTICE_EXPECT_THROW_WITH(ReadConfig(dir / "bad.json"), InputError,
                               "bad.json:/thresholds/orientation/threshold: expected a number in "
                               "(0, 1], found 2");
}

TEST(ConfigJson, RefusesToWriteInvalidThresholds) {
  PrimitiveConfig c;
  c.thresholds.gesture.threshold = 0;
  APPRENTICE_EXPECT_THROW_WITH(ConfigToJson(c), InvalidArgument, "gesture.threshold");
}

// --- Calibration ---------------------------------------------------------------

std::vector<Channel> Named(const std::vector<std::string>& names) {
  std::vector<Channel> out;
  for (const auto& n : names) out.push_back({n, ""});
  return out;
}

// A 10 Hz calibration recording (step_s 0.1 = one step per frame): 20 rest
// frames (2 s) then 20 frames of range. `fill(t, row)` sets a frame of the
// single stream with every default channel (bend 0-4, press 5-9, pos 10-12,
// quat 13-16).
template <class Fill>
Demonstration Recording(std::string id, Fill&& fill) {
  const ChannelMap m;
  std::vector<std::string> names(m.bend.begin(), m.bend.end());
  names.insert(names.end(), m.pressure.begin(), m.pressure.end());
  names.insert(names.end(), m.position.begin(), m.position.end());
  names.insert(names.end(), m.quaternion.begin(), m.quaternion.end());
  FrameMatrix f = FrameMatrix::Zero(40, 17);
  for (int t = 0; t < 40; ++t) {
    f(t, 13) = 1;
    fill(t, f.row(t));
  }
  Demonstration d;
  d.id = std::move(id);
  d.streams.emplace_back("hand", TimeSeries::WithRate(f, Named(names), 10.0));
  return d;
}

// Rest (frames 0-19): fingers at 10 deg; pressure noise cycling through five
// levels 0 .. 0.2 N (thumb) and 0 .. 3 N (little), none on the other fingers;
// x jitters +/-1 mm; orientation fixed. Range (frames 20-39): finger i ramps
// from 10 deg to 10 + 20*(i + 1) deg.
void CalibrationFrame(int t, FrameMatrix::RowXpr row) {
  for (int i = 0; i < 5; ++i) {
    row(i) = t < 20 ? 10 : 10 + 20.0 * (i + 1) * (t - 20) / 19.0;
  }
  if (t < 20) {
    row(5) = 0.05 * (t % 5);
    row(9) = 0.75 * (t % 5);
  }
  row(10) = t < 20 ? (t % 2 == 0 ? 0.001 : -0.001) : 0.0;
}

TEST(Calibrate, KnownThresholdsFromSyntheticRecordings) {
  const Demonstration d = Recording("cal", CalibrationFrame);
  PrimitiveConfig config;
  config.streams.step_s = 0.1;
  const CalibrationOptions o{.range_low_percentile = 0, .range_high_percentile = 100};
  const Demonstration* recs[] = {&d};
  const CalibrationResult r = CalibrateChannels(recs, config, o);
  const PrimitiveConfig& c = r.config;
  const Thresholds& t = c.thresholds;
  for (size_t i = 0; i < 5; ++i) {
    // lo = 10, hi = 10 + 20(i + 1): open_max = lo + range/3, closed_min = lo + 2*range/3.
    const double range = 20.0 * static_cast<double>(i + 1);
    EXPECT_NEAR(t.bending.open_max[i], 10 + range / 3, 1e-12) << i;
    EXPECT_NEAR(t.bending.closed_min[i], 10 + 2 * range / 3, 1e-12) << i;
  }
  // Rest pressure P99: 0.2 N (thumb) -> contact 0.4 N; 3 N (little) ->
  // contact 6 N, above the default strong 5 N -> strong 12 N (no sample above
  // contact: strong is not from data). Index to ring never change: dead,
  // their configured thresholds kept and reported.
  EXPECT_NEAR(t.pressure.contact_min[0], 0.4, 1e-12);
  EXPECT_EQ(t.pressure.strong_min[0], 5);
  EXPECT_EQ(t.pressure.contact_min[1], config.thresholds.pressure.contact_min[1]);
  EXPECT_NEAR(t.pressure.contact_min[4], 6, 1e-12);
  EXPECT_NEAR(t.pressure.strong_min[4], 12, 1e-12);
  ASSERT_EQ(r.findings.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(r.findings[k].channel, CalibratedChannel::kPressure);
    EXPECT_EQ(r.findings[k].finger, k + 1);
    EXPECT_EQ(r.findings[k].fault, ChannelFault::kDead);
    EXPECT_EQ(r.findings[k].values, std::vector<double>{0});
  }
  // x jitter +/-1 mm: |d1| = 2 mm, |d2| = 0, |d3| = 2 mm; P99 over axes and
  // frames (world and hand) is 2 mm for n = 1 and 3: phi_m = 2 * max(2/1,
  // 2/1.75) mm = 4 mm.
  EXPECT_NEAR(t.motion.threshold, 0.004, 1e-12);
  // No rotation or flexion noise at rest: the floors; fast keeps its ratio 3.
  EXPECT_EQ(t.rotation.threshold, o.min_rotation_rad);
  EXPECT_NEAR(t.rotation.fast_threshold, 3 * o.min_rotation_rad, 1e-12);
  EXPECT_EQ(t.gesture.threshold, o.min_gesture_deg);
  // Geometric thresholds and the channel map are kept.
  EXPECT_EQ(t.orientation.threshold, Thresholds{}.orientation.threshold);
  EXPECT_EQ(t.motion.level2_factor, 1.5);
  EXPECT_EQ(c.streams.step_s, 0.1);
  // Deterministic.
  const PrimitiveConfig again = Calibrate(recs, config, o);
  EXPECT_EQ(io::DumpJson(ConfigToJson(again)), io::DumpJson(ConfigToJson(c)));
}

TEST(Calibrate, RecordingsArePooled) {
  // Two recordings: the little finger bends to 50 deg in one and 90 deg in the other.
  auto make = [](std::string id, double top) {
    return Recording(std::move(id), [top](int t, auto row) {
      for (int i = 0; i < 5; ++i) row(i) = t < 20 ? 0 : top * (t - 20) / 19.0;
    });
  };
  const Demonstration a = make("a", 50), b = make("b", 90);
  PrimitiveConfig config;
  config.streams.step_s = 0.1;
  const Demonstration* recs[] = {&a, &b};
  const PrimitiveConfig c =
      Calibrate(recs, config, {.range_low_percentile = 0, .range_high_percentile = 100});
  EXPECT_NEAR(c.thresholds.bending.open_max[4], 30, 1e-12);
  EXPECT_NEAR(c.thresholds.bending.closed_min[4], 60, 1e-12);
}

TEST(Calibrate, Errors) {
  PrimitiveConfig config;
  config.streams.step_s = 0.1;
  APPRENTICE_EXPECT_THROW_WITH(Calibrate({}, config), InvalidArgument,
                               "expected at least one recording");
  const Demonstration still = Recording("still", [](int, auto) {});
  const Demonstration* recs[] = {&still};
  APPRENTICE_EXPECT_THROW_WITH(
      Calibrate(recs, config), InvalidArgument,
      "calibration: every channel is dead (no finger bends and no pressure changes over 1 "
      "recording), expected recordings that open and close the hand");
  // A live thumb (many values) whose central percentiles coincide.
  const Demonstration flat = Recording("flat", [](int t, auto row) {
    CalibrationFrame(t, row);
    row(0) = t < 5 ? t + 1 : (t >= 35 ? 15 + t : 10);
  });
  const Demonstration* flats[] = {&flat};
  APPRENTICE_EXPECT_THROW_WITH(
      Calibrate(flats, config, {.range_low_percentile = 25, .range_high_percentile = 75}),
      InvalidArgument, "finger thumb does not bend (flexion percentiles 25 and 75 are both 10)");
  APPRENTICE_EXPECT_THROW_WITH(Calibrate(recs, config, {.rest_s = 0.25}), InvalidArgument,
                               "the first 0.25 s hold 3 steps, expected at least 4");
  APPRENTICE_EXPECT_THROW_WITH(Calibrate(recs, config, {.margin = 0.5}), InvalidArgument,
                               "calibration margin: expected a finite number >= 1, found 0.5");
  APPRENTICE_EXPECT_THROW_WITH(
      Calibrate(recs, config, {.open_fraction = 0.7, .closed_fraction = 0.6}), InvalidArgument,
      "open_fraction");
}

// Every default channel of CalibrationFrame live (five rest-noise levels on
// every pressure channel), then `change` applied to each frame.
template <class Change>
Demonstration LiveRecording(Change&& change) {
  return Recording("live", [&change](int t, auto row) {
    CalibrationFrame(t, row);
    for (int i = 6; i < 9; ++i) row(i) = t < 20 ? 0.01 * (t % 5) : 0.0;
    change(t, row);
  });
}

TEST(Calibrate, DeadChannelsKeepTheirThresholdsAndTheOthersCalibrateAsBefore) {
  PrimitiveConfig config;
  config.streams.step_s = 0.1;
  config.thresholds.bending.open_max[2] = 21;
  config.thresholds.bending.closed_min[2] = 71;
  config.thresholds.pressure.contact_min[0] = 0.7;
  config.thresholds.pressure.strong_min[0] = 7;
  const Demonstration live = LiveRecording([](int, auto) {});
  // The middle finger's bend sensor stuck at 10 deg, the thumb's pressure
  // sensor at 999 (a raw unloaded reading).
  const Demonstration dead = LiveRecording([](int, auto row) {
    row(2) = 10;
    row(5) = 999;
  });
  const Demonstration* lives[] = {&live};
  const Demonstration* deads[] = {&dead};
  const CalibrationResult before = CalibrateChannels(lives, config);
  const CalibrationResult after = CalibrateChannels(deads, config);
  EXPECT_TRUE(before.findings.empty());
  ASSERT_EQ(after.findings.size(), 2u);
  EXPECT_EQ(after.findings[0].channel, CalibratedChannel::kPressure);
  EXPECT_EQ(after.findings[0].finger, 0u);
  EXPECT_EQ(after.findings[0].fault, ChannelFault::kDead);
  EXPECT_EQ(after.findings[0].values, std::vector<double>{999});
  EXPECT_EQ(after.findings[1].channel, CalibratedChannel::kBending);
  EXPECT_EQ(after.findings[1].finger, 2u);
  EXPECT_EQ(after.findings[1].values, std::vector<double>{10});
  EXPECT_EQ(Describe(after.findings[0], after.config),
            "the pressure channel of finger thumb (column press_thumb) is dead (always 999): its "
            "thresholds are kept (contact_min 0.7, strong_min 7)");
  EXPECT_EQ(Describe(after.findings[1], after.config),
            "the bending channel of finger middle (column bend_middle) is dead (always 10): its "
            "thresholds are kept (open_max 21, closed_min 71)");
  // The dead channels keep their configured thresholds; everything else is
  // what the all-live recording gives.
  PrimitiveConfig expected = before.config;
  expected.thresholds.bending.open_max[2] = 21;
  expected.thresholds.bending.closed_min[2] = 71;
  expected.thresholds.pressure.contact_min[0] = 0.7;
  expected.thresholds.pressure.strong_min[0] = 7;
  EXPECT_NE(before.config.thresholds.bending.open_max[2], 21);
  EXPECT_NE(before.config.thresholds.pressure.contact_min[0], 0.7);
  EXPECT_EQ(io::DumpJson(ConfigToJson(after.config)), io::DumpJson(ConfigToJson(expected)));
  // The thin wrapper returns the same configuration.
  EXPECT_EQ(io::DumpJson(ConfigToJson(Calibrate(deads, config))),
            io::DumpJson(ConfigToJson(after.config)));
}

TEST(Calibrate, QuantisedChannelsAreReported) {
  PrimitiveConfig config;
  config.streams.step_s = 0.1;
  // Index pressure only ever reads 0, 512 or 1023; the ring finger's bend
  // sensor jumps between three levels; the middle pressure takes two levels
  // within the contact floor (0.1 N): rest noise at the sensor's resolution,
  // calibrated.
  const Demonstration d = LiveRecording([](int t, auto row) {
    const double levels[] = {0, 512, 1023};
    row(6) = levels[t % 3];
    row(3) = t < 20 ? 10 : (t < 30 ? 45 : 80);
    row(7) = t % 2 == 0 ? 0.05 : 0;
  });
  const Demonstration* recs[] = {&d};
  const CalibrationResult r = CalibrateChannels(recs, config);
  ASSERT_EQ(r.findings.size(), 2u);
  EXPECT_EQ(r.findings[0].channel, CalibratedChannel::kPressure);
  EXPECT_EQ(r.findings[0].finger, 1u);
  EXPECT_EQ(r.findings[0].fault, ChannelFault::kQuantised);
  EXPECT_EQ(r.findings[0].values, (std::vector<double>{0, 512, 1023}));
  EXPECT_EQ(Describe(r.findings[0], r.config),
            "the pressure channel of finger index (column press_index) is quantised (only the "
            "values 0, 512, 1023): its thresholds are kept (contact_min 0.5, strong_min 5)");
  EXPECT_EQ(r.findings[1].channel, CalibratedChannel::kBending);
  EXPECT_EQ(r.findings[1].finger, 3u);
  EXPECT_EQ(r.findings[1].fault, ChannelFault::kQuantised);
  EXPECT_EQ(r.findings[1].values, (std::vector<double>{10, 45, 80}));
  const Thresholds& t = r.config.thresholds;
  EXPECT_EQ(t.pressure.contact_min[1], 0.5);
  EXPECT_EQ(t.pressure.strong_min[1], 5);
  EXPECT_EQ(t.bending.open_max[3], 30);
  EXPECT_EQ(t.bending.closed_min[3], 60);
  // Middle: rest P99 0.05 N -> contact max(0.1, 0.1) = 0.1 N.
  EXPECT_NEAR(t.pressure.contact_min[2], 0.1, 1e-12);
}

TEST(Calibrate, StrongContactFromGrasps) {
  PrimitiveConfig config;
  config.streams.step_s = 0.1;
  // Thumb: no rest noise (contact = floor 0.1 N), a grasp over frames 20-39
  // pressing 1, 2, ..., 20 N: 20 samples above contact, median 10.5 N.
  // Index: the same grasp over frames 30-39 only (10 samples, fewer than
  // min_strong_samples): today's rule, the configured 5 N kept.
  // Little: rest noise up to 3 N (contact 6 N), then 6.05 .. 7.0 N: median
  // 6.525 N is below 2 x contact, so strong = 12 N.
  const Demonstration d = LiveRecording([](int t, auto row) {
    if (t < 20) {
      row(5) = 0;
      return;
    }
    row(5) = t - 19;
    if (t >= 30) row(6) = t - 29;
    row(9) = 6 + 0.05 * (t - 19);
  });
  const Demonstration* recs[] = {&d};
  const CalibrationResult r = CalibrateChannels(recs, config);
  EXPECT_TRUE(r.findings.empty());
  const Thresholds& t = r.config.thresholds;
  EXPECT_EQ(t.pressure.contact_min[0], 0.1);
  EXPECT_DOUBLE_EQ(t.pressure.strong_min[0], 10.5);
  EXPECT_EQ(t.pressure.strong_min[1], 5);
  EXPECT_NEAR(t.pressure.contact_min[4], 6, 1e-12);
  EXPECT_NEAR(t.pressure.strong_min[4], 12, 1e-12);
  // The statistic and the minimum count are options.
  const CalibrationResult q =
      CalibrateChannels(recs, config, {.strong_percentile = 100, .min_strong_samples = 10});
  EXPECT_DOUBLE_EQ(q.config.thresholds.pressure.strong_min[0], 20);
  EXPECT_DOUBLE_EQ(q.config.thresholds.pressure.strong_min[1], 10);
  APPRENTICE_EXPECT_THROW_WITH(CalibrateChannels(recs, config, {.min_strong_samples = 0}),
                               InvalidArgument, "min_strong_samples: expected a count >= 1");
}

}  // namespace
}  // namespace apprentice::primitives
