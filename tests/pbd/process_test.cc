// SPDX-License-Identifier: Apache-2.0
// Tests of seed 003 Algorithm 2 (process.h): the worked example of section 3.2.4,
// padding, the 30 % rejection, the max_skip rule against a brute-force
// enumerator, the averaging over several demonstrations, and the errors.

#include "apprentice/pbd/process.h"

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::pbd {
namespace {

// The bottle of Table 2: GT, G, PT, P, PW (indices 0 ... 4) and its processes.
ObjectSpec Bottle() {
  ObjectSpec o;
  o.name = "bottle_big";
  for (const char* code : {"GT", "G", "PT", "P", "PW"}) o.operations.push_back({.code = code});
  o.processes = {{"G", "PW", "P"}, {"G", "P"}, {"GT", "PT"}};
  return o;
}
constexpr int32_t kGT = 0, kG = 1, kPT = 2, kP = 3, kPW = 4;

// Identity, except row G: max 1.0 (G) and 0.3 for GT, the example's values.
Eigen::MatrixXd ExampleConfusion() {
  Eigen::MatrixXd c = Eigen::MatrixXd::Identity(5, 5);
  c(kG, kGT) = 0.3;
  return c;
}

TEST(ClassifyProcess, WorkedExampleOfSection324) {
  // Segmentation GT-P-PW-P of a G-PW-P demonstration. The best choice for
  // G-PW-P is GT-PW-P (positions 0, 2, 3): (0.3 + 1 + 1 + 0 for the left-out
  // P) / 4 = 57.5 %. G-P: GT-P (0, 1): (0.3 + 1) / 4 = 32.5 %. GT-PT: GT and
  // a 0: 1 / 4 = 25 %.
  const std::vector<int32_t> segm = {kGT, kP, kPW, kP};
  const std::vector<std::string> locs = {"L1", "L2", "L3", "L4"};
  const ProcessClassification c = ClassifyProcess(segm, locs, Bottle(), ExampleConfusion());
  ASSERT_EQ(c.matches.size(), 3u);
  EXPECT_DOUBLE_EQ(c.matches[0].similarity, 0.575);
  EXPECT_EQ(c.matches[0].positions, (std::vector<int32_t>{0, 2, 3}));
  EXPECT_EQ(c.matches[0].locations, (std::vector<std::string>{"L1", "L3", "L4"}));
  EXPECT_DOUBLE_EQ(c.matches[1].similarity, 0.325);
  EXPECT_EQ(c.matches[1].positions, (std::vector<int32_t>{0, 1}));
  EXPECT_DOUBLE_EQ(c.matches[2].similarity, 0.25);
  EXPECT_EQ(c.best, 0);
  EXPECT_DOUBLE_EQ(c.confidence, 0.575);
  // Counts instead of rates: rows are divided by their maximum, same result.
  const ProcessClassification counts =
      ClassifyProcess(segm, locs, Bottle(), 40 * ExampleConfusion());
  EXPECT_DOUBLE_EQ(counts.matches[0].similarity, 0.575);
}

TEST(ClassifyProcess, PadsAMissedFirstOrLastOperation) {
  // G was not detected: X-PW-P, (0 + 1 + 1) / (3 + 2 - 2) = 2/3.
  const std::vector<int32_t> missed_first = {kPW, kP};
  const std::vector<std::string> locs = {"L3", "L2"};
  const ProcessClassification a = ClassifyProcess(missed_first, locs, Bottle(), ExampleConfusion());
  EXPECT_DOUBLE_EQ(a.matches[0].similarity, 2.0 / 3);
  EXPECT_EQ(a.matches[0].positions, (std::vector<int32_t>{-1, 0, 1}));
  EXPECT_EQ(a.matches[0].locations, (std::vector<std::string>{"", "L3", "L2"}));
  // P was not detected: G-PW-X, padding after the end is position m = 2.
  const std::vector<int32_t> missed_last = {kG, kPW};
  const ProcessClassification b = ClassifyProcess(missed_last, {}, Bottle(), ExampleConfusion());
  EXPECT_DOUBLE_EQ(b.matches[0].similarity, 2.0 / 3);
  EXPECT_EQ(b.matches[0].positions, (std::vector<int32_t>{0, 1, 2}));
  EXPECT_EQ(b.matches[0].locations, (std::vector<std::string>{"", "", ""}));
  // Without padding no three positions exist in a segmentation of two.
  const ProcessClassification none =
      ClassifyProcess(missed_first, locs, Bottle(), ExampleConfusion(), {.max_padding = 0});
  EXPECT_EQ(none.matches[0].similarity, 0);
  EXPECT_TRUE(none.matches[0].positions.empty());
  // G-P from PW-P: G against PW (0) and P against P, (0 + 1) / 2, beats the
  // padded X-P, (0 + 1) / (2 + 2 - 1).
  EXPECT_DOUBLE_EQ(a.matches[1].similarity, 0.5);
  EXPECT_EQ(a.matches[1].positions, (std::vector<int32_t>{0, 1}));
}

TEST(ClassifyProcess, RejectsBelowTheThreshold) {
  ObjectSpec o = Bottle();
  o.processes = {{"G"}};
  // G against a segmented GT: 0.3 / 1.0 = 0.3, which is not below 30 %.
  const std::vector<int32_t> segm = {kGT};
  const ProcessClassification at = ClassifyProcess(segm, {}, o, ExampleConfusion());
  EXPECT_DOUBLE_EQ(at.confidence, 0.3);
  EXPECT_EQ(at.best, 0);
  const ProcessClassification above =
      ClassifyProcess(segm, {}, o, ExampleConfusion(), {.threshold = 0.31});
  EXPECT_EQ(above.best, -1);
  EXPECT_DOUBLE_EQ(above.confidence, 0.3);  // reported when rejected too
  // Nothing segmented: every similarity 0, rejected.
  const ProcessClassification empty = ClassifyProcess({}, {}, Bottle(), ExampleConfusion());
  EXPECT_EQ(empty.best, -1);
  EXPECT_EQ(empty.confidence, 0);
  // No process at all.
  o.processes.clear();
  EXPECT_EQ(ClassifyProcess(segm, {}, o, ExampleConfusion()).best, -1);
}

TEST(ClassifyProcess, MaxSkipLimitsTheGaps) {
  // G, then four unrelated operations, then P: G-P needs a gap of 5.
  const std::vector<int32_t> segm = {kG, kPT, kPT, kPT, kPT, kP};
  ObjectSpec o = Bottle();
  o.processes = {{"G", "P"}};
  // max_skip 2: G with P impossible; the best is G with a PT next to it
  // (1 + 0) / (2 + 6 - 2) = 1/6, first in order (PT-P at 4, 5 ties); G with
  // padding after it would be 1 / 7.
  const ProcessClassification tight = ClassifyProcess(segm, {}, o, ExampleConfusion());
  EXPECT_DOUBLE_EQ(tight.matches[0].similarity, 1.0 / 6);
  EXPECT_EQ(tight.matches[0].positions, (std::vector<int32_t>{0, 1}));
  // max_skip 4 allows it: (1 + 1) / (2 + 6 - 2) = 1/3.
  const ProcessClassification loose =
      ClassifyProcess(segm, {}, o, ExampleConfusion(), {.max_skip = 4});
  EXPECT_DOUBLE_EQ(loose.matches[0].similarity, 1.0 / 3);
  EXPECT_EQ(loose.matches[0].positions, (std::vector<int32_t>{0, 5}));
}

// Brute force: every n-tuple of virtual positions in [-P, m + P), in
// lexicographic order, kept when strictly increasing with gaps <= max_skip + 1;
// the first best is kept.
std::pair<double, std::vector<int32_t>> BruteForce(const std::vector<int32_t>& segm,
                                                   const std::vector<int32_t>& proc,
                                                   const Eigen::MatrixXd& conf,
                                                   const ClassifyOptions& o) {
  const int m = static_cast<int>(segm.size()), n = static_cast<int>(proc.size());
  const int lo = -o.max_padding, hi = m + o.max_padding;  // [lo, hi)
  std::vector<int> v(static_cast<size_t>(n), lo);
  double best = 0;
  std::vector<int32_t> best_positions;
  if (hi <= lo) return {0, {}};
  while (true) {
    bool ok = true;
    for (int i = 1; i < n; ++i) {
      const int gap = v[static_cast<size_t>(i)] - v[static_cast<size_t>(i - 1)];
      if (gap < 1 || gap > o.max_skip + 1) ok = false;
    }
    if (ok) {
      double sum = 0;
      int real = 0;
      for (int i = 0; i < n; ++i) {
        const int p = v[static_cast<size_t>(i)];
        if (p < 0 || p >= m) continue;
        const auto row = proc[static_cast<size_t>(i)];
        const double max = conf.row(row).maxCoeff();
        sum += max > 0 ? conf(row, segm[static_cast<size_t>(p)]) / max : 0;
        ++real;
      }
      const double sim = sum / (n + m - real);
      if (best_positions.empty() || sim > best) {
        best = sim;
        best_positions.clear();
        for (int p : v) best_positions.push_back(p < 0 ? -1 : std::min(p, m));
      }
    }
    int i = n - 1;
    while (i >= 0 && ++v[static_cast<size_t>(i)] == hi) v[static_cast<size_t>(i--)] = lo;
    if (i < 0) break;
  }
  return {best, best_positions};
}

TEST(ClassifyProcess, MatchesABruteForceEnumerator) {
  std::mt19937_64 rng(45);
  std::uniform_int_distribution<int> count(0, 9);
  for (int trial = 0; trial < 400; ++trial) {
    const int ops = 2 + trial % 4;
    ObjectSpec o;
    o.name = "thing";
    for (int k = 0; k < ops; ++k) o.operations.push_back({.code = "O" + std::to_string(k)});
    std::uniform_int_distribution<int> op(0, ops - 1);
    const int processes = 1 + trial % 3;
    for (int p = 0; p < processes; ++p) {
      std::vector<std::string> steps;
      const int len = 1 + (trial / 3 + p) % 4;
      for (int s = 0; s < len; ++s) steps.push_back("O" + std::to_string(op(rng)));
      o.processes.push_back(steps);
    }
    Eigen::MatrixXd conf(ops, ops);
    for (auto& c : conf.reshaped()) c = count(rng);
    std::vector<int32_t> segm(static_cast<size_t>(trial % 8));
    for (auto& s : segm) s = op(rng);
    const ClassifyOptions options{.max_skip = trial % 4, .max_padding = (trial / 4) % 3};
    const ProcessClassification c = ClassifyProcess(segm, {}, o, conf, options);
    ASSERT_EQ(c.matches.size(), static_cast<size_t>(processes));
    int32_t best = 0;
    for (int p = 0; p < processes; ++p) {
      std::vector<int32_t> proc;
      for (const auto& code : o.processes[static_cast<size_t>(p)]) {
        proc.push_back(o.OperationIndex(code));
      }
      const auto [sim, positions] = BruteForce(segm, proc, conf, options);
      EXPECT_NEAR(c.matches[static_cast<size_t>(p)].similarity, sim, 1e-15) << "trial " << trial;
      EXPECT_EQ(c.matches[static_cast<size_t>(p)].positions, positions) << "trial " << trial;
      if (sim > c.matches[static_cast<size_t>(best)].similarity) best = p;
    }
    EXPECT_DOUBLE_EQ(c.confidence, c.matches[static_cast<size_t>(best)].similarity);
    EXPECT_EQ(c.best, c.confidence < options.threshold ? -1 : best);
  }
}

TEST(ClassifyProcess, HandlesTwelveSegmentedOperationsExactly) {
  // section 3.2.4's regrasp case at scale: 12 segmented operations (every operation
  // repeated), a 4-step process; the enumeration matches brute force.
  ObjectSpec o = Bottle();
  o.processes = {{"G", "PW", "P", "G"}};
  const std::vector<int32_t> segm = {kG, kG, kGT, kPW, kPT, kPW, kP, kP, kG, kGT, kP, kPW};
  Eigen::MatrixXd conf = ExampleConfusion();
  conf(kP, kPT) = 0.5;
  const ProcessClassification c = ClassifyProcess(segm, {}, o, conf);
  const std::vector<int32_t> proc = {kG, kPW, kP, kG};
  const auto [sim, positions] = BruteForce(segm, proc, conf, {});
  EXPECT_DOUBLE_EQ(c.matches[0].similarity, sim);
  EXPECT_EQ(c.matches[0].positions, positions);
  // By hand: G(0), PW(3), P(6), G(8) scores 4 / (4 + 12 - 4) = 1/3, the
  // largest possible with 12 segmented operations.
  EXPECT_DOUBLE_EQ(sim, 1.0 / 3);
  EXPECT_EQ(positions, (std::vector<int32_t>{0, 3, 6, 8}));
}

TEST(ClassifyProcessDemonstrations, AveragesAndVotesLocations) {
  auto Match = [](int32_t p, double sim, std::vector<std::string> locs) {
    ProcessMatch m;
    m.process = p;
    m.similarity = sim;
    m.locations = std::move(locs);
    m.positions.assign(m.locations.size(), 0);
    return m;
  };
  std::vector<ProcessClassification> each(3);
  each[0].matches = {Match(0, 0.8, {"L1", "L1", ""}), Match(1, 0.5, {"L4", "L4"})};
  each[1].matches = {Match(0, 0.2, {"L2", "", ""}), Match(1, 0.6, {"L4", "L3"})};
  each[2].matches = {Match(0, 0.7, {"L2", "L3", ""}), Match(1, 0.3, {"L4", "L3"})};
  const ProcessClassification c = ClassifyProcessDemonstrations(each);
  ASSERT_EQ(c.matches.size(), 2u);
  // (0.8 + 0.2 + 0.7) / 3 and (0.5 + 0.6 + 0.3) / 3: process 0 wins although
  // demonstration 1 alone prefers process 1.
  EXPECT_DOUBLE_EQ(c.matches[0].similarity, 1.7 / 3);
  EXPECT_DOUBLE_EQ(c.matches[1].similarity, 1.4 / 3);
  EXPECT_EQ(c.best, 0);
  EXPECT_DOUBLE_EQ(c.confidence, 1.7 / 3);
  // Step 0: L2 twice against L1 once. Step 1: L1 and L3 once each, "" does
  // not vote: L1, voted first. Step 2: nobody votes.
  EXPECT_EQ(c.matches[0].locations, (std::vector<std::string>{"L2", "L1", ""}));
  EXPECT_EQ(c.matches[1].locations, (std::vector<std::string>{"L4", "L3"}));
  EXPECT_TRUE(c.matches[0].positions.empty());
  // Below the threshold: rejected, confidence kept.
  const ProcessClassification high = ClassifyProcessDemonstrations(each, {.threshold = 0.6});
  EXPECT_EQ(high.best, -1);
  EXPECT_DOUBLE_EQ(high.confidence, 1.7 / 3);
}

TEST(ClassifyProcessDemonstrations, OneDemonstrationIsItsOwnAverage) {
  const std::vector<int32_t> segm = {kGT, kP, kPW, kP};
  const std::vector<std::string> locs = {"L1", "L2", "L3", "L4"};
  const ProcessClassification one = ClassifyProcess(segm, locs, Bottle(), ExampleConfusion());
  const ProcessClassification avg =
      ClassifyProcessDemonstrations(std::vector<ProcessClassification>{one});
  EXPECT_EQ(avg.best, one.best);
  for (size_t p = 0; p < one.matches.size(); ++p) {
    EXPECT_EQ(avg.matches[p].similarity, one.matches[p].similarity);
    EXPECT_EQ(avg.matches[p].locations, one.matches[p].locations);
  }
}

TEST(ClassifyProcess, RejectsBadInput) {
  const ObjectSpec o = Bottle();
  const Eigen::MatrixXd conf = ExampleConfusion();
  const std::vector<int32_t> segm = {kG, kP};
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(segm, {}, o, Eigen::MatrixXd::Identity(4, 4)),
                               InvalidArgument,
                               "confusion matrix: expected 5 × 5 (the operations of bottle_big), "
                               "found 4 × 4");
  Eigen::MatrixXd negative = conf;
  negative(1, 2) = -1;
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(segm, {}, o, negative), InvalidArgument,
                               "expected finite entries >= 0");
  const std::vector<int32_t> outside = {kG, 5};
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(outside, {}, o, conf), InvalidArgument,
                               "segmented operation 1: expected an index in [0, 5)");
  const std::vector<std::string> one_loc = {"L1"};
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(segm, one_loc, o, conf), InvalidArgument,
                               "expected one per segmented operation (2) or none, found 1");
  ObjectSpec unknown = o;
  unknown.processes.push_back({"G", "X"});
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(segm, {}, unknown, conf), InvalidArgument,
                               "object bottle_big, process 3: expected operation codes of the "
                               "object, found \"X\"");
  ObjectSpec empty_process = o;
  empty_process.processes.push_back({});
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(segm, {}, empty_process, conf), InvalidArgument,
                               "expected at least one operation");
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(segm, {}, o, conf, {.max_skip = -1}),
                               InvalidArgument, "classify max_skip: expected an integer >= 0");
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcess(segm, {}, o, conf, {.max_padding = -1}),
                               InvalidArgument, "classify max_padding");
  APPRENTICE_EXPECT_THROW_WITH(
      ClassifyProcess(segm, {}, o, conf, {.threshold = std::numeric_limits<double>::infinity()}),
      InvalidArgument, "classify threshold: expected a finite number");
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcessDemonstrations({}), InvalidArgument,
                               "expected at least one classification, found none");
  std::vector<ProcessClassification> mixed(2);
  mixed[0] = ClassifyProcess(segm, {}, o, conf);
  APPRENTICE_EXPECT_THROW_WITH(ClassifyProcessDemonstrations(mixed), InvalidArgument,
                               "process demonstration 1: expected matches of 3 processes");
}

}  // namespace
}  // namespace apprentice::pbd
