// SPDX-License-Identifier: Apache-2.0
// Tests of live segmentation (seed 003 section 3.3 online, seed 003 Algorithm 1 on a
// sliding window): the recording built live equals the batch one; committed
// operations are final, in order, old enough and never repeated; on complete
// processes live and batch segmentations agree within the decision lag.
// The object model is trained here from a small synthetic generator (grasp,
// pour, place of a bottle-like object with smooth motions, finger closing
// and a roll), so that the test depends on no other generator.

#include "apprentice/pbd/live.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::pbd {
namespace {

using primitives::RawFrame;

constexpr double kRate = 30;  // frames per second

double Smooth(double u) {  // 0 -> 1 over u  in  [0, 1], cosine-shaped
  u = std::clamp(u, 0.0, 1.0);
  return 0.5 - 0.5 * std::cos(std::numbers::pi * u);
}

// The hand's state, moved by the operations.
struct Hand {
  Eigen::Vector3d position{0.3, 0.3, 0.25};
  double roll_deg = 0;
  double grip = 0;  // 0 open ... 1 closed on the object
};

// One segment of motion: over `duration` seconds the hand goes smoothly from
// its state to `to`.
struct Move {
  double duration = 1;
  Hand to;
};

// Appends the frames of `moves` from `hand` (which ends at the last target);
// dropped frames (1 %) are NaN rows of one device.
void Perform(const std::vector<Move>& moves, Hand& hand, std::mt19937_64& rng,
             std::vector<RawFrame>& out) {
  std::normal_distribution<double> noise(0, 1);
  std::bernoulli_distribution drop(0.01);
  for (const Move& m : moves) {
    const Hand from = hand;
    const int n = std::max(1, static_cast<int>(std::lround(m.duration * kRate)));
    for (int i = 1; i <= n; ++i) {
      const double s = Smooth(static_cast<double>(i) / n);
      Hand h;
      h.position = from.position + s * (m.to.position - from.position);
      h.roll_deg = from.roll_deg + s * (m.to.roll_deg - from.roll_deg);
      h.grip = from.grip + s * (m.to.grip - from.grip);
      RawFrame f{.time = static_cast<double>(out.size()) / kRate};
      for (size_t k = 0; k < 5; ++k) {
        f.bend[k] = 10 + 65 * h.grip + 0.5 * noise(rng);
        f.pressure[k] = std::max(0.0, (k < 2 ? 6.5 : 2.0) * h.grip + 0.05 * noise(rng));
      }
      for (int k = 0; k < 3; ++k)
        f.position[static_cast<size_t>(k)] = h.position(k) + 1e-3 * noise(rng);
      const double roll = (h.roll_deg + 0.5 * noise(rng)) * std::numbers::pi / 180;
      const Eigen::Quaterniond q(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
      f.quaternion = {q.w(), q.x(), q.y(), q.z()};
      if (drop(rng)) f.bend.fill(std::numeric_limits<double>::quiet_NaN());
      if (drop(rng)) f.position.fill(std::numeric_limits<double>::quiet_NaN());
      out.push_back(f);
    }
    hand = m.to;
  }
}

// The operations of the test object, performed from `hand` towards area
// centre `at` (x, y), with durations and heights varied by `rng`: G = lower,
// close the grip, lift; W (pour) = carry to `at`, roll 100 deg, hold, roll back;
// P = carry to `at`, lower, open, lift.
std::vector<Move> Script(const std::string& op, const Hand& hand, const Eigen::Vector2d& at,
                         std::mt19937_64& rng) {
  std::uniform_real_distribution<double> v(0.85, 1.15);
  const double low = 0.08 * v(rng), high = 0.25 * v(rng);
  Hand h = hand;
  std::vector<Move> m;
  auto go = [&](double duration, const Hand& to) {
    m.push_back({duration * v(rng), to});
    h = to;
  };
  Hand t = h;
  if (op == "G" || op == "P") {
    t.position = {at.x(), at.y(), high};
    go(1.0, t);  // carry above the area
    t.position.z() = low;
    go(1.2, t);  // lower
    t.grip = op == "G" ? 1 : 0;
    go(0.8, t);  // close or open
    t.position.z() = high;
    go(1.0, t);  // lift
  } else {
    t.position = {at.x(), at.y(), high};
    go(1.0, t);
    t.roll_deg = 100 * v(rng);
    go(1.2, t);  // pour
    go(0.5, t);  // hold
    t.roll_deg = 0;
    go(1.0, t);
  }
  go(0.4, t);  // a short rest between operations
  return m;
}

struct Generated {
  std::vector<RawFrame> frames;
  std::vector<TruthSegment> truth;
};

const Workbench& Bench() {
  static const Workbench w{.areas = {{.name = "L1", .centre = {0.3, 0.3}},
                                     {.name = "L2", .centre = {0.6, 0.3}},
                                     {.name = "L3", .centre = {0.9, 0.3}},
                                     {.name = "L4", .centre = {0.6, 0.5}}}};
  return w;
}

const ObjectSpec& Bottle() {
  static const ObjectSpec o{.name = "bottle",
                            .length_m = 0.2,
                            .operations = {{.code = "G", .name = "grasp"},
                                           {.code = "W", .name = "pour water"},
                                           {.code = "P", .name = "place"}},
                            .processes = {{"G", "W", "P"}, {"G", "P"}}};
  return o;
}

// A process (or one operation) at the given areas, from a rest above L1
// (holding the object unless the first operation grasps it).
Generated Generate(const std::vector<std::string>& ops, const std::vector<std::string>& areas,
                   uint64_t seed) {
  std::mt19937_64 rng(seed);
  Generated g;
  Hand hand;
  hand.grip = ops.front() == "G" ? 0 : 1;       // pour and place start with the object held
  Perform({{0.5, hand}}, hand, rng, g.frames);  // still at the start
  for (size_t i = 0; i < ops.size(); ++i) {
    const double start = static_cast<double>(g.frames.size()) / kRate;
    Perform(Script(ops[i], hand, Bench().area(areas[i]).centre, rng), hand, rng, g.frames);
    g.truth.push_back({.operation = ops[i],
                       .location = areas[i],
                       .start_s = start,
                       .end_s = static_cast<double>(g.frames.size()) / kRate});
  }
  return g;
}

Demonstration ToDemonstration(const std::vector<RawFrame>& frames) {
  const primitives::ChannelMap m;
  std::vector<Channel> channels;
  for (const auto& n : m.bend) channels.push_back({n, "deg"});
  for (const auto& n : m.pressure) channels.push_back({n, "N"});
  for (const auto& n : m.position) channels.push_back({n, "m"});
  for (const auto& n : m.quaternion) channels.push_back({n, ""});
  FrameMatrix f(static_cast<Eigen::Index>(frames.size()), 17);
  for (size_t t = 0; t < frames.size(); ++t) {
    const auto T = static_cast<Eigen::Index>(t);
    for (Eigen::Index k = 0; k < 5; ++k) {
      f(T, k) = frames[t].bend[static_cast<size_t>(k)];
      f(T, 5 + k) = frames[t].pressure[static_cast<size_t>(k)];
    }
    for (Eigen::Index k = 0; k < 3; ++k) f(T, 10 + k) = frames[t].position[static_cast<size_t>(k)];
    for (Eigen::Index k = 0; k < 4; ++k)
      f(T, 13 + k) = frames[t].quaternion[static_cast<size_t>(k)];
  }
  Demonstration d;
  d.id = "generated";
  d.streams.emplace_back("hand", TimeSeries::WithRate(f, channels, kRate));
  return d;
}

PrimitiveRecording BatchRecording(const std::vector<RawFrame>& frames, const std::string& id) {
  const Demonstration d = ToDemonstration(frames);
  return ToRecording(id, "s1", primitives::ExtractPrimitives(d, {}), primitives::SampleHand(d, {}));
}

#ifndef LIVE_TEST_DEMOS
#define LIVE_TEST_DEMOS 10
#endif
constexpr int kDemosPerOperation = LIVE_TEST_DEMOS;

// Models of G, W, P from kDemosPerOperation single-operation demonstrations each.
const ObjectModel& Model() {
  static const ObjectModel model = [] {
    std::vector<std::vector<PrimitiveRecording>> demos(3);
    const std::vector<std::string> areas = {"L1", "L2", "L3", "L4"};
    uint64_t seed = 100;
    for (size_t op = 0; op < 3; ++op) {
      for (int i = 0; i < kDemosPerOperation; ++i, ++seed) {
        const std::string code = Bottle().operations[op].code;
        const Generated g = Generate({code}, {areas[static_cast<size_t>(i) % 4]}, seed);
        demos[op].push_back(BatchRecording(g.frames, code + std::to_string(i)));
      }
    }
    return ObjectModel::Train("bottle", {"G", "W", "P"}, demos);
  }();
  return model;
}

struct LiveResult {
  std::vector<SegmentedOperation> committed;
  // Per committed operation: complete_until() when it was committed.
  std::vector<double> committed_at;
  PrimitiveRecording recording;
};

LiveResult RunLive(LiveSegmenter& live, const std::vector<RawFrame>& frames) {
  LiveResult r;
  for (const RawFrame& f : frames) {
    for (const SegmentedOperation& op : live.Push(f)) {
      r.committed.push_back(op);
      r.committed_at.push_back(live.streams().complete_until());
    }
  }
  const double end = ToDemonstration(frames).primary_stream().end_time();
  for (const SegmentedOperation& op : live.Finish(end)) {
    r.committed.push_back(op);
    r.committed_at.push_back(std::numeric_limits<double>::infinity());
  }
  r.recording = live.recording();
  return r;
}

TEST(LiveOptions, Validate) {
  EXPECT_NO_THROW(Validate(LiveOptions{}));
  APPRENTICE_EXPECT_THROW_WITH(Validate(LiveOptions{.window_s = 0}), InvalidArgument,
                               "window_s: expected a finite number of seconds > 0, found 0");
  APPRENTICE_EXPECT_THROW_WITH(Validate(LiveOptions{.lag_s = -1}), InvalidArgument,
                               "lag_s: expected a finite number of seconds >= 0, found -1");
  APPRENTICE_EXPECT_THROW_WITH(Validate(LiveOptions{.edge_s = std::nan("")}), InvalidArgument,
                               "edge_s");
  APPRENTICE_EXPECT_THROW_WITH(Validate(LiveOptions{.window_s = 4, .lag_s = 3, .edge_s = 1}),
                               InvalidArgument,
                               "expected more than lag_s + edge_s = 4 s, found 4 s");
  APPRENTICE_EXPECT_THROW_WITH(Validate(LiveOptions{.every_steps = 0}), InvalidArgument,
                               "every_steps: expected an integer >= 1, found 0");
  APPRENTICE_EXPECT_THROW_WITH(Validate(LiveOptions{.streams = {.long_motion_steps = 0}}),
                               InvalidArgument, "long_motion_steps");
}

TEST(LiveSegmenter, RejectsAnObjectWithoutTheModelsOperations) {
  ObjectSpec other = Bottle();
  other.operations.pop_back();
  APPRENTICE_EXPECT_THROW_WITH(LiveSegmenter(Model(), other, Bench(), {}), InvalidArgument,
                               "has no operation \"P\"");
}

TEST(LiveSegmenter, VariantNamesTheRecordingsLength) {
  ObjectSpec sized = Bottle();
  sized.variants = {{.name = "big", .length_m = 0.3}, {.name = "small", .length_m = 0.1}};
  const Generated g = Generate({"G", "P"}, {"L1", "L2"}, 8);
  LiveSegmenter live(Model(), sized, Bench(), {}, {.variant = "small"});
  const LiveResult r = RunLive(live, g.frames);
  EXPECT_EQ(r.recording.variant, "small");
  EXPECT_EQ(live.last_segmentation().operations.empty(), false);
  live.Reset();
  EXPECT_EQ(live.recording().variant, "small");  // kept by Reset
  EXPECT_EQ(LiveSegmenter(Model(), sized, Bench(), {}).recording().variant, "");
  APPRENTICE_EXPECT_THROW_WITH(LiveSegmenter(Model(), sized, Bench(), {}, {.variant = "tiny"}),
                               InvalidArgument, "expected one of \"big\", \"small\"");
  APPRENTICE_EXPECT_THROW_WITH(LiveSegmenter(Model(), Bottle(), Bench(), {}, {.variant = "big"}),
                               InvalidArgument, "has no variants");
}

TEST(LiveSegmenter, RecordingEqualsTheBatchRecording) {
  const Generated g = Generate({"G", "W", "P"}, {"L1", "L2", "L3"}, 7);
  LiveSegmenter live(Model(), Bottle(), Bench(), {});
  const LiveResult r = RunLive(live, g.frames);
  const PrimitiveRecording batch = BatchRecording(g.frames, "b");
  EXPECT_EQ(r.recording.hand_times, batch.hand_times);
  EXPECT_EQ(r.recording.hand_positions, batch.hand_positions);
  EXPECT_EQ(r.recording.start_s, batch.start_s);
  EXPECT_EQ(r.recording.end_s, batch.end_s);
  ASSERT_EQ(r.recording.variables.size(), batch.variables.size());
  for (const auto& [name, seq] : batch.variables) {
    EXPECT_EQ(r.recording.variable(name).symbols, seq.symbols) << name;
    EXPECT_EQ(r.recording.variable(name).times, seq.times) << name;
  }
}

// Operation codes of a segmentation.
std::vector<std::string> Codes(const std::vector<SegmentedOperation>& ops) {
  std::vector<std::string> out;
  for (const auto& op : ops) out.push_back(Model().operations()[static_cast<size_t>(op.operation)]);
  return out;
}

// seed 003 Algorithm 1's operations as LiveSegmenter's commit rule keeps them: in
// start order, each later than the one before, and none the same operation
// as a kept one within lag_s / 2 (rules 4-5); each kept operation ends where
// the next kept one starts, the last with the recording.
std::vector<SegmentedOperation> CommitRule(const std::vector<SegmentedOperation>& ops,
                                           double lag_s) {
  std::vector<SegmentedOperation> kept;
  for (const SegmentedOperation& op : ops) {
    if (!kept.empty() && !(op.start_s > kept.back().start_s)) continue;
    const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const auto& k) {
      return k.operation == op.operation && std::abs(k.start_s - op.start_s) <= lag_s / 2;
    });
    if (duplicate) continue;
    if (!kept.empty()) kept.back().end_s = op.start_s;
    kept.push_back(op);
  }
  if (!kept.empty()) kept.back().end_s = ops.back().end_s;
  return kept;
}

// With a window and a lag covering the recording, nothing is old enough before
// Finish, whose window is then the whole recording: the live operations are
// SegmentProcess' after rules 4-5, operation for operation. Returns batch's
// operations and the live ones.
std::pair<std::vector<SegmentedOperation>, std::vector<SegmentedOperation>>
ExpectBatchAfterRules4To5(const Generated& g) {
  const LiveOptions options{.window_s = 1000, .lag_s = 100};
  const Segmentation batch =
      SegmentProcess(Model(), BatchRecording(g.frames, "b"), Bottle(), Bench(), options.segment);
  LiveSegmenter live(Model(), Bottle(), Bench(), {}, options);
  const LiveResult r = RunLive(live, g.frames);
  const std::vector<SegmentedOperation> expected = CommitRule(batch.operations, options.lag_s);
  EXPECT_EQ(r.committed.size(), expected.size());
  EXPECT_EQ(live.committed().size(), expected.size());
  EXPECT_FALSE(expected.empty());
  for (size_t k = 0; k < std::min(expected.size(), live.committed().size()); ++k) {
    EXPECT_TRUE(std::isinf(r.committed_at[k]));  // all at Finish
    EXPECT_EQ(r.committed[k].operation, expected[k].operation);
    EXPECT_EQ(r.committed[k].start_s, expected[k].start_s);
    EXPECT_EQ(live.committed()[k].end_s, expected[k].end_s);  // as final
    EXPECT_EQ(r.committed[k].score, expected[k].score);
    EXPECT_EQ(r.committed[k].location, expected[k].location);
  }
  return {batch.operations, r.committed};
}

TEST(LiveSegmenter, EqualsBatchWhenWindowAndLagCoverTheRecording) {
  for (uint64_t seed : {1, 2, 3}) {
    (void)ExpectBatchAfterRules4To5(Generate({"G", "W", "P"}, {"L1", "L2", "L3"}, seed));
  }
}

TEST(LiveSegmenter, DropsARegraspWithinHalfTheLagOfItsGrasp) {
  // A regrasp (G G) that batch segments as two grasps: live with a covering
  // window still equals batch after rules 4-5, so the second G, within
  // lag_s / 2 of the first, is dropped by rule 5 -- the price of removing
  // seed 003 Algorithm 1's own repeats (docs/pbd.md section 5.2).
  int repeated = 0, dropped = 0;
  for (uint64_t seed : {11, 12, 13, 14}) {
    const Generated g = Generate({"G", "G", "W", "P"}, {"L1", "L1", "L2", "L3"}, seed);
    const auto [batch, live] = ExpectBatchAfterRules4To5(g);
    for (size_t k = 1; k < batch.size(); ++k) {
      repeated += batch[k].operation == batch[k - 1].operation;
    }
    dropped += static_cast<int>(batch.size()) - static_cast<int>(live.size());
    for (size_t k = 1; k < live.size(); ++k) {
      EXPECT_NE(live[k].operation, live[k - 1].operation) << "seed " << seed;
    }
  }
  EXPECT_GT(repeated, 0) << "no batch segmentation holds a repeated operation";
  EXPECT_GE(dropped, repeated);
}

TEST(LiveSegmenter, VariablesWithoutWeightAreIgnored) {
  // Only hand_z has a weight (the optimised settings of section 3.2.2 may zero
  // some): the windows are segmented on hand_z alone, mid-stream and at the
  // end, as the batch segmentation is.
  std::vector<VariableSetting> settings = Model().settings();
  for (VariableSetting& s : settings) s.weight = s.variable == "hand_z" ? 1.0 : 0.0;
  const ObjectModel model = Model().WithSettings(settings);
  const Generated g = Generate({"G", "P"}, {"L1", "L2"}, 9);
  LiveSegmenter streaming(model, Bottle(), Bench(), {});
  RunLive(streaming, g.frames);
  EXPECT_GT(streaming.segmentations(), 10);
  const LiveOptions covering{.window_s = 1000, .lag_s = 100};
  LiveSegmenter live(model, Bottle(), Bench(), {}, covering);
  const LiveResult r = RunLive(live, g.frames);
  const Segmentation batch =
      SegmentProcess(model, BatchRecording(g.frames, "b"), Bottle(), Bench(), covering.segment);
  EXPECT_EQ(Codes(r.committed), Codes(CommitRule(batch.operations, covering.lag_s)));
  EXPECT_FALSE(r.committed.empty());
}

TEST(LiveSegmenter, AgreesWithBatchWithinTheLag) {
  // With the default window and lag, operations are committed from partial
  // recordings, whose fits differ from the whole recording's: the agreement
  // is statistical. Live operations are matched in order to batch operations
  // (after the commit rule) of the same code starting within lag_s.
  const LiveOptions options;
  const std::vector<std::string> areas = {"L1", "L2", "L3", "L4"};
  int processes = 0, same = 0;
  size_t matched = 0, live_ops = 0, batch_ops = 0;
  for (uint64_t i = 0; i < 12; ++i) {
    const std::vector<std::string> ops =
        i % 3 == 2 ? std::vector<std::string>{"G", "P"} : std::vector<std::string>{"G", "W", "P"};
    std::vector<std::string> at;
    for (size_t k = 0; k < ops.size(); ++k) at.push_back(areas[(i + 3 * k) % 4]);
    const Generated g = Generate(ops, at, 1000 + i);
    const std::vector<SegmentedOperation> batch = CommitRule(
        SegmentProcess(Model(), BatchRecording(g.frames, "b"), Bottle(), Bench(), options.segment)
            .operations,
        options.lag_s);
    LiveSegmenter live(Model(), Bottle(), Bench(), {}, options);
    const LiveResult r = RunLive(live, g.frames);
    size_t next = 0, m = 0;
    for (const SegmentedOperation& op : r.committed) {
      for (size_t b = next; b < batch.size(); ++b) {
        if (batch[b].operation == op.operation &&
            std::abs(batch[b].start_s - op.start_s) <= options.lag_s) {
          ++m;
          next = b + 1;
          break;
        }
      }
    }
    ++processes;
    same += m == r.committed.size() && m == batch.size();
    matched += m;
    live_ops += r.committed.size();
    batch_ops += batch.size();
  }
  // Measured (this generator, 10 demonstrations per operation): 3 of the
  // 12 processes identical within the lag, precision 0.82, recall 0.90. The
  // batch segmentations themselves repeat operations (seed 003 Algorithm 1 accepts
  // every maximum of an operation's initial curve inside it), which leaves
  // room for disagreement; on the demonstrator's processes the same
  // comparison gives 82 % identical (docs/pbd.md section 5.2,
  // bench/pbd_live.sh).
  EXPECT_GE(same, 2);
  EXPECT_GE(static_cast<double>(matched) / static_cast<double>(live_ops), 0.75);
  EXPECT_GE(static_cast<double>(matched) / static_cast<double>(batch_ops), 0.85);
}

TEST(LiveSegmenter, CommittedOperationsAreFinalOrderedOldEnoughAndDistinct) {
  const LiveOptions options;
  const Generated g = Generate({"G", "W", "P"}, {"L1", "L2", "L3"}, 21);
  LiveSegmenter live(Model(), Bottle(), Bench(), {}, options);
  const LiveResult r = RunLive(live, g.frames);
  ASSERT_FALSE(r.committed.empty());
  ASSERT_EQ(live.committed().size(), r.committed.size());
  for (size_t k = 0; k < r.committed.size(); ++k) {
    const SegmentedOperation& op = r.committed[k];
    // What was returned stays: same operation, start, score, location.
    EXPECT_EQ(live.committed()[k].operation, op.operation);
    EXPECT_EQ(live.committed()[k].start_s, op.start_s);
    EXPECT_EQ(live.committed()[k].score, op.score);
    EXPECT_EQ(live.committed()[k].location, op.location);
    // Committed during the stream only once older than the lag.
    if (std::isfinite(r.committed_at[k])) {
      EXPECT_LT(op.start_s, r.committed_at[k] - options.lag_s);
    }
    if (k > 0) {
      EXPECT_GT(op.start_s, r.committed[k - 1].start_s);
      EXPECT_EQ(live.committed()[k - 1].end_s, op.start_s);  // ends where the next starts
      if (op.operation == r.committed[k - 1].operation) {
        EXPECT_GT(op.start_s - r.committed[k - 1].start_s, options.lag_s / 2);
      }
    }
  }
  EXPECT_EQ(live.committed().back().end_s, live.recording().end_s);
  // The running plan names them with their locations.
  const std::vector<ProcessStep> plan = live.RunningPlan();
  ASSERT_EQ(plan.size(), r.committed.size());
  for (size_t k = 0; k < plan.size(); ++k) {
    EXPECT_EQ(plan[k].operation, Codes(r.committed)[k]);
    EXPECT_EQ(plan[k].location, r.committed[k].location);
  }
  EXPECT_GT(live.segmentations(), 10);
}

TEST(LiveSegmenter, IsDeterministicAndResettable) {
  const Generated g = Generate({"G", "W", "P"}, {"L2", "L3", "L1"}, 33);
  LiveSegmenter live(Model(), Bottle(), Bench(), {});
  const LiveResult a = RunLive(live, g.frames);
  live.Reset();
  EXPECT_TRUE(live.committed().empty());
  EXPECT_TRUE(live.recording().hand_times.empty());
  const LiveResult b = RunLive(live, g.frames);
  ASSERT_EQ(a.committed.size(), b.committed.size());
  for (size_t k = 0; k < a.committed.size(); ++k) {
    EXPECT_EQ(a.committed[k].operation, b.committed[k].operation);
    EXPECT_EQ(a.committed[k].start_s, b.committed[k].start_s);
    EXPECT_EQ(a.committed[k].score, b.committed[k].score);
    EXPECT_EQ(a.committed[k].location, b.committed[k].location);
  }
}

TEST(LiveSegmenter, EveryStepsSegmentsLessOften) {
  const Generated g = Generate({"G", "P"}, {"L1", "L3"}, 44);
  LiveSegmenter each(Model(), Bottle(), Bench(), {});
  LiveSegmenter fourth(Model(), Bottle(), Bench(), {}, {.every_steps = 4});
  RunLive(each, g.frames);
  RunLive(fourth, g.frames);
  // The streams become final a few steps at a time (hand_z's runs), so "each"
  // segments at most once per step and "fourth" at most once per 4 steps,
  // plus the final window.
  const auto steps = static_cast<int64_t>(each.recording().hand_times.size());
  EXPECT_LE(each.segmentations(), steps + 1);
  EXPECT_LE(fourth.segmentations(), steps / 4 + 1);
  EXPECT_LT(fourth.segmentations(), each.segmentations());
  EXPECT_GE(fourth.segmentations(), 3);
}

TEST(LiveSegmenter, EmptyAndRejectedInput) {
  LiveSegmenter live(Model(), Bottle(), Bench(), {});
  EXPECT_TRUE(live.Finish().empty());
  EXPECT_TRUE(live.RunningPlan().empty());
  live.Reset();
  const Generated g = Generate({"G"}, {"L1"}, 5);
  live.Push(g.frames[0]);
  RawFrame bad = g.frames[1];
  bad.time = g.frames[0].time;
  APPRENTICE_EXPECT_THROW_WITH(live.Push(bad), InvalidArgument,
                               "expected a finite time after the previous frame's");
  for (size_t t = 1; t < g.frames.size(); ++t) live.Push(g.frames[t]);
  live.Finish(ToDemonstration(g.frames).primary_stream().end_time());
  // The rejected frame changed nothing: the recording is the batch one.
  EXPECT_EQ(live.recording().hand_times, BatchRecording(g.frames, "b").hand_times);
  APPRENTICE_EXPECT_THROW_WITH(live.Finish(), InvalidArgument, "found a second");
}

}  // namespace
}  // namespace apprentice::pbd
