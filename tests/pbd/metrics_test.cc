// SPDX-License-Identifier: Apache-2.0
// Tests of seed 003 section 4.2's process metrics and the performance P, on
// hand-made outcomes whose every metric is counted by hand in the comments.

#include "apprentice/pbd/metrics.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::pbd {
namespace {

std::vector<ProcessStep> Steps(const std::vector<std::string>& codes,
                               const std::vector<std::string>& locations) {
  std::vector<ProcessStep> out;
  for (size_t i = 0; i < codes.size(); ++i) out.push_back({codes[i], locations[i]});
  return out;
}

// Five single demonstrations (o1 ... o5); per outcome: op_perfect, op_100,
// op_50, wrong/segmented, loc_perfect, loc_100, classified, perfect.
std::vector<ProcessOutcome> Singles() {
  return {
      // o1: perfect everywhere. 1 1 1 0/3 1 1 1 1.
      {"G-PW-P",
       Steps({"G", "PW", "P"}, {"L1", "L2", "L1"}),
       Steps({"G", "PW", "P"}, {"L1", "L2", "L1"}),
       "G-PW-P",
       {"L1", "L2", "L1"}},
      // o2: seed 003 section 3.2.4's example GT-P-PW-P for G-PW-P:  and  = {PW, P} = 2,
      // 2*2 >= 3; locations {L1,L2,L3}  subset of  {L1,L2,L2,L3}. 0 0 1 2/4 0 1 1 1.
      {"G-PW-P",
       Steps({"G", "PW", "P"}, {"L1", "L2", "L3"}),
       Steps({"GT", "P", "PW", "P"}, {"L1", "L2", "L2", "L3"}),
       "G-PW-P",
       {"L1", "L2", "L3"}},
      // o3: both found in the wrong order; rejected. 0 1 1 0/2 0 1 0 0.
      {"G-P", Steps({"G", "P"}, {"L4", "L1"}), Steps({"P", "G"}, {"L1", "L4"}), "", {}},
      // o4: nothing segmented, 2*0 < 2; classified right with a wrong
      // location. 0 0 0 0/0 0 0 1 0.
      {"G-P", Steps({"G", "P"}, {"L2", "L2"}), {}, "G-P", {"L2", "L3"}},
      // o5: a regrasp G-G-P segmented G-P-P:  and  = {G, P} = 2 (one G missing),
      // 2*2 >= 3; {L1,L1,L2}  not subset of  {L1,L2,L2}; wrong class. 0 0 1 1/3 0 0 0 0.
      {"G-G-P",
       Steps({"G", "G", "P"}, {"L1", "L1", "L2"}),
       Steps({"G", "P", "P"}, {"L1", "L2", "L2"}),
       "G-P",
       {"L1", "L2"}},
  };
}

// Three groups of five: g1 right with its locations, g2 right with a wrong
// location, g3 wrong.
std::vector<ProcessOutcome> Groups() {
  return {
      {"G-PW-P", Steps({"G", "PW", "P"}, {"L1", "L2", "L1"}), {}, "G-PW-P", {"L1", "L2", "L1"}},
      {"G-P", Steps({"G", "P"}, {"L1", "L2"}), {}, "G-P", {"L1", "L1"}},
      {"GT-PT", Steps({"GT", "PT"}, {"L3", "L3"}), {}, "G-P", {"L3", "L3"}},
  };
}

TEST(MetricsTest, EveryMetricByHand) {
  const auto singles = Singles();
  const auto groups = Groups();
  const ProcessMetrics m = ComputeMetrics(singles, groups);
  EXPECT_EQ(m.processes, 5);
  EXPECT_EQ(m.groups, 3);
  EXPECT_DOUBLE_EQ(m.op_perfect.value(), 1.0 / 5);   // o1
  EXPECT_DOUBLE_EQ(m.op_100.value(), 2.0 / 5);       // o1, o3
  EXPECT_DOUBLE_EQ(m.op_50.value(), 4.0 / 5);        // o1, o2, o3, o5
  EXPECT_DOUBLE_EQ(m.wrong_op.value(), 3.0 / 12);    // (0 + 2 + 0 + 0 + 1) / (3 + 4 + 2 + 0 + 3)
  EXPECT_DOUBLE_EQ(m.loc_perfect.value(), 1.0 / 5);  // o1
  EXPECT_DOUBLE_EQ(m.loc_100.value(), 3.0 / 5);      // o1, o2, o3
  EXPECT_DOUBLE_EQ(m.proc_classification.value(), 3.0 / 5);   // o1, o2, o4
  EXPECT_DOUBLE_EQ(m.proc_perfect.value(), 2.0 / 5);          // o1, o2
  EXPECT_DOUBLE_EQ(m.proc_classification5.value(), 2.0 / 3);  // g1, g2
  EXPECT_DOUBLE_EQ(m.proc_perfect5.value(), 1.0 / 3);         // g1
  // (3*0.2 + 2*0.4 + 0.8 - 2*0.25) / 6 = 1.7 / 6.
  EXPECT_NEAR(m.performance.value(), 1.7 / 6, 1e-15);
}

TEST(MetricsTest, PerformanceFormula) {
  EXPECT_DOUBLE_EQ(Performance(1, 1, 1, 0), 1.0);
  EXPECT_DOUBLE_EQ(Performance(0, 0, 0, 1), -1.0 / 3);
  EXPECT_DOUBLE_EQ(Performance(0, 0, 0, 0), 0.0);
  // Each term alone: weights 3, 2, 1, -2 over 6.
  EXPECT_DOUBLE_EQ(Performance(1, 0, 0, 0), 0.5);
  EXPECT_DOUBLE_EQ(Performance(0, 1, 0, 0), 1.0 / 3);
  EXPECT_DOUBLE_EQ(Performance(0, 0, 1, 0), 1.0 / 6);
  EXPECT_DOUBLE_EQ(Performance(0.5, 0.5, 0.5, 0.5), (1.5 + 1 + 0.5 - 1) / 6);
}

TEST(MetricsTest, OrderingImpliesTheInclusions) {
  // Property: op_perfect  subset of  op_100  subset of  op_50 per outcome, so the fractions are
  // ordered, and likewise loc_perfect <= loc_100, proc_perfect <=
  // proc_classification, for any subset of the outcomes.
  const auto all = Singles();
  for (unsigned mask = 1; mask < (1u << all.size()); ++mask) {
    std::vector<ProcessOutcome> subset;
    for (size_t i = 0; i < all.size(); ++i) {
      if (mask & (1u << i)) subset.push_back(all[i]);
    }
    const ProcessMetrics m = ComputeMetrics(subset);
    EXPECT_LE(m.op_perfect.value(), m.op_100.value()) << mask;
    EXPECT_LE(m.op_100.value(), m.op_50.value()) << mask;
    EXPECT_LE(m.loc_perfect.value(), m.loc_100.value()) << mask;
    EXPECT_LE(m.proc_perfect.value(), m.proc_classification.value()) << mask;
    // o4 alone segments nothing: wrong_op has no cases there.
    EXPECT_EQ(m.wrong_op.has_value(), m.segmented > 0) << mask;
    EXPECT_GE(m.wrong_op.value_or(0), 0);
    EXPECT_LE(m.wrong_op.value_or(0), 1);
    EXPECT_TRUE(m.performance.has_value()) << mask;
    EXPECT_EQ(m.groups, 0);
    EXPECT_EQ(m.proc_classification5, std::nullopt);
    EXPECT_EQ(m.proc_perfect5, std::nullopt);
  }
}

TEST(MetricsTest, MetricsWithoutCasesAreUndefined) {
  // No process and no group: every fraction is undefined, the counts 0.
  const ProcessMetrics m = ComputeMetrics({}, {});
  EXPECT_EQ(m, ProcessMetrics{});
  EXPECT_EQ(m.processes, 0);
  EXPECT_EQ(m.op_perfect, std::nullopt);
  EXPECT_EQ(m.proc_classification, std::nullopt);
  EXPECT_EQ(m.performance, std::nullopt);
  // Processes without groups of five: the "5" metrics alone are undefined,
  // the others exactly as with the groups.
  const ProcessMetrics singles = ComputeMetrics(Singles());
  const ProcessMetrics both = ComputeMetrics(Singles(), Groups());
  EXPECT_EQ(singles.groups, 0);
  EXPECT_EQ(singles.proc_classification5, std::nullopt);
  EXPECT_EQ(singles.proc_perfect5, std::nullopt);
  EXPECT_EQ(singles.op_perfect, both.op_perfect);
  EXPECT_EQ(singles.wrong_op, both.wrong_op);
  EXPECT_EQ(singles.performance, both.performance);
  // Groups without processes: only the "5" metrics are defined.
  const ProcessMetrics groups = ComputeMetrics({}, Groups());
  EXPECT_EQ(groups.processes, 0);
  EXPECT_EQ(groups.op_50, std::nullopt);
  EXPECT_EQ(groups.performance, std::nullopt);
  EXPECT_DOUBLE_EQ(groups.proc_classification5.value(), 2.0 / 3);
  // Nothing segmented at all: wrong_op has no cases (not 0/0, not 0); P is
  // defined with no wrong detection.
  const std::vector<ProcessOutcome> none = {{"G", Steps({"G"}, {"L1"}), {}, "", {}}};
  EXPECT_EQ(ComputeMetrics(none).segmented, 0);
  EXPECT_EQ(ComputeMetrics(none).wrong_op, std::nullopt);
  EXPECT_EQ(ComputeMetrics(none).performance, 0.0);
  // One operation: op_50 needs it found (2*0 < 1).
  EXPECT_EQ(ComputeMetrics(none).op_50, 0.0);
}

TEST(MetricsTest, OutcomesWithoutTruthAreRejected) {
  const std::vector<ProcessOutcome> bad = {{"G-P", {}, {}, "G-P", {}}};
  APPRENTICE_EXPECT_THROW_WITH(ComputeMetrics(bad), InvalidArgument,
                               "single outcome 0 (process \"G-P\"): expected at least one truth "
                               "step, found none");
  EXPECT_THROW(ComputeMetrics({}, bad), InvalidArgument);
}

TEST(MetricsTest, ByProcessName) {
  const auto by = ComputeMetricsByProcess(Singles(), Groups());
  ASSERT_EQ(by.size(), 4u);  // G-G-P, G-P, G-PW-P, GT-PT
  const ProcessMetrics& pw = by.at("G-PW-P");
  // o1, o2 and g1: op_perfect 1/2, op_100 1/2, op_50 1, wrong 2/7.
  EXPECT_EQ(pw.processes, 2);
  EXPECT_EQ(pw.groups, 1);
  EXPECT_DOUBLE_EQ(pw.op_perfect.value(), 0.5);
  EXPECT_DOUBLE_EQ(pw.op_100.value(), 0.5);
  EXPECT_DOUBLE_EQ(pw.op_50.value(), 1.0);
  EXPECT_DOUBLE_EQ(pw.wrong_op.value(), 2.0 / 7);
  EXPECT_DOUBLE_EQ(pw.loc_100.value(), 1.0);
  EXPECT_DOUBLE_EQ(pw.proc_perfect.value(), 1.0);
  EXPECT_DOUBLE_EQ(pw.proc_perfect5.value(), 1.0);
  EXPECT_NEAR(pw.performance.value(), (1.5 + 1 + 1 - 4.0 / 7) / 6, 1e-15);
  // o3, o4 and g2: op_100 1/2, op_50 1/2, nothing wrong: P = (1 + 0.5) / 6.
  const ProcessMetrics& gp = by.at("G-P");
  EXPECT_NEAR(gp.performance.value(), 0.25, 1e-15);
  EXPECT_DOUBLE_EQ(gp.proc_classification.value(), 0.5);
  EXPECT_DOUBLE_EQ(gp.proc_classification5.value(), 1.0);
  EXPECT_DOUBLE_EQ(gp.proc_perfect5.value(), 0.0);
  // GT-PT only as a group.
  EXPECT_EQ(by.at("GT-PT").processes, 0);
  EXPECT_EQ(by.at("GT-PT").groups, 1);
  EXPECT_EQ(by.at("GT-PT").proc_classification5, 0.0);
  EXPECT_EQ(by.at("GT-PT").op_perfect, std::nullopt);  // no single demonstration
}

TEST(MetricsTest, Json) {
  const ProcessMetrics m = ComputeMetrics(Singles(), Groups());
  const nlohmann::ordered_json j = ToJson(m);
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{
                      "processes", "groups", "segmented", "op_perfect", "op_100", "op_50",
                      "wrong_op", "loc_perfect", "loc_100", "proc_classification", "proc_perfect",
                      "proc_classification5", "proc_perfect5", "performance"}));
  EXPECT_EQ(j["processes"], 5);
  EXPECT_EQ(j["segmented"], 12);
  EXPECT_EQ(j["wrong_op"], 0.25);
  EXPECT_EQ(j["performance"].get<double>(), m.performance.value());
}

TEST(MetricsTest, JsonWritesNullWithoutCases) {
  const nlohmann::ordered_json none = ToJson(ComputeMetrics({}, {}));
  EXPECT_EQ(none["processes"], 0);
  EXPECT_EQ(none["groups"], 0);
  EXPECT_EQ(none["segmented"], 0);
  for (const char* key : {"op_perfect", "op_100", "op_50", "wrong_op", "loc_perfect", "loc_100",
                          "proc_classification", "proc_perfect", "proc_classification5",
                          "proc_perfect5", "performance"}) {
    EXPECT_TRUE(none[key].is_null()) << key;
  }
  const nlohmann::ordered_json singles = ToJson(ComputeMetrics(Singles()));
  EXPECT_TRUE(singles["proc_classification5"].is_null());
  EXPECT_TRUE(singles["proc_perfect5"].is_null());
  EXPECT_EQ(singles["groups"], 0);
  EXPECT_EQ(singles["op_perfect"], 0.2);
}

TEST(MetricsTest, UnlocatedOutcomesAreNoLocationCases) {
  // Without a position sensor no location is read: the location metrics are
  // undefined (null), not 0; the operation and classification ones stay.
  std::vector<ProcessOutcome> singles = Singles(), groups = Groups();
  for (auto& o : singles) o.located = false;
  for (auto& o : groups) o.located = false;
  const ProcessMetrics all = ComputeMetrics(Singles(), Groups());
  const ProcessMetrics m = ComputeMetrics(singles, groups);
  EXPECT_FALSE(m.loc_perfect.has_value());
  EXPECT_FALSE(m.loc_100.has_value());
  EXPECT_FALSE(m.proc_perfect.has_value());
  EXPECT_FALSE(m.proc_perfect5.has_value());
  EXPECT_EQ(m.op_perfect, all.op_perfect);
  EXPECT_EQ(m.wrong_op, all.wrong_op);
  EXPECT_EQ(m.proc_classification, all.proc_classification);
  EXPECT_EQ(m.proc_classification5, all.proc_classification5);
  EXPECT_EQ(m.performance, all.performance);
  EXPECT_TRUE(ToJson(m)["loc_perfect"].is_null());
  // Only the located outcomes count: o1 alone is located, and perfect.
  singles[0].located = true;
  const ProcessMetrics one = ComputeMetrics(singles);
  EXPECT_EQ(one.loc_perfect, 1.0);
  EXPECT_EQ(one.proc_perfect, 1.0);
}

}  // namespace
}  // namespace apprentice::pbd
