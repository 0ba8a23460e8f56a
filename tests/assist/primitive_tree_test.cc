// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/primitive_model.cc and primitive_tree.cc: the encoding
// of a segment (states ordered in time, a generalized output close to the
// signal), the symmetric KL rate (0 for identical models, symmetric, growing
// with separation), the tree and graph of three repeated primitives, the
// incremental tree against batch runs, labels, merging, the query cases, and
// the validation of inputs.
#include "apprentice/assist/primitive_tree.h"
#include "apprentice/assist/primitive_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "tree_compare.h"

namespace apprentice::assist {
namespace {

ConstFramesView View(const FrameMatrix& x) { return {x.data(), x.rows(), x.cols()}; }

// `phases` constant levels of `frames_per_phase` frames each in D dimensions
// (phase p, dimension d at level (p + 1) * (d + 1) * step) plus Gaussian noise.
FrameMatrix Phases(int phases, int frames_per_phase, int d, double step, double noise,
                   uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, noise);
  FrameMatrix x(phases * frames_per_phase, d);
  for (int t = 0; t < x.rows(); ++t) {
    const int p = t / frames_per_phase;
    for (int j = 0; j < d; ++j) x(t, j) = (p + 1) * (j + 1) * step + z(rng);
  }
  return x;
}

// Motion `kind` (0, 1, 2, ...): 40 frames of 12-D, each channel a sine of its
// own phase and frequency per kind, plus noise of standard deviation 0.05.
FrameMatrix Motion(int kind, uint64_t seed, int frames = 40) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 0.05);
  FrameMatrix x(frames, 12);
  for (int t = 0; t < frames; ++t) {
    const double s = static_cast<double>(t) / (frames - 1);
    for (int j = 0; j < 12; ++j) {
      x(t, j) = std::sin(2.0 * M_PI * (s * (1 + kind) + 0.3 * j + 0.7 * kind)) + z(rng);
    }
  }
  return x;
}

// The message of the InvalidArgument `f` throws ("no exception" if none).
template <typename F>
std::string Message(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "no exception";
}

PrimitiveModel EncodeOne(const FrameMatrix& x, const EncodeOptions& o = {}) {
  const ConstFramesView v = View(x);
  return EncodePrimitive(std::span(&v, 1), o);
}

TEST(EncodePrimitive, StatesOrderedInTimeAndGeneralizedOutputFollowsTheSignal) {
  const FrameMatrix x = Phases(5, 30, 3, 1.0, 0.05, 1);
  const PrimitiveModel m = EncodeOne(x);
  ASSERT_EQ(m.hmm.num_states(), 15);
  ASSERT_EQ(m.joint.means.size(), 15u);
  for (size_t i = 1; i < m.joint.means.size(); ++i) {
    EXPECT_GT(m.joint.means[i](0), m.joint.means[i - 1](0)) << "state " << i;
  }
  EXPECT_DOUBLE_EQ(m.duration, 150.0);
  ASSERT_EQ(m.generalized.rows(), 150);
  ASSERT_EQ(m.generalized.cols(), 3);
  // Away from the phase boundaries (where GMR blends two levels) the output
  // is the phase's level, within a tenth of the jump between phases.
  const FrameMatrix clean = Phases(5, 30, 3, 1.0, 0.0, 1);
  for (int t = 0; t < 150; ++t) {
    if (t % 30 < 8 || t % 30 >= 22) continue;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(m.generalized(t, j), clean(t, j), 0.1 * (j + 1)) << t;
  }
}

TEST(EncodePrimitive, ShortSequenceGetsFewerStatesAndMeanDuration) {
  const FrameMatrix a = Motion(0, 1, 9), b = Motion(0, 2, 12);
  const std::vector<ConstFramesView> views{View(a), View(b)};
  const PrimitiveModel m = EncodePrimitive(views);
  EXPECT_EQ(m.hmm.num_states(), 9);
  EXPECT_DOUBLE_EQ(m.duration, 10.5);
  EXPECT_EQ(m.generalized.rows(), 11);  // round(10.5) = 11
}

TEST(EncodePrimitive, ChannelScaleFloorsEveryChannelInItsOwnUnit) {
  // Channel 0 in units a thousand times smaller than channels 1 and 2 (N
  // against m, say): one floor for all is then far above channel 1's
  // variances. With channel_scale the model is the one of the frames in
  // those units, mapped back.
  FrameMatrix x = Phases(5, 30, 3, 1.0, 0.05, 3);
  x.col(0) *= 1000.0;
  const Eigen::Vector3d scale(1000.0, 1.0, 1.0);
  const PrimitiveModel one_floor = EncodeOne(x);
  const PrimitiveModel own = EncodeOne(x, {.channel_scale = scale});
  FrameMatrix in_units = x;
  in_units.col(0) /= 1000.0;
  const PrimitiveModel reference = EncodeOne(in_units);
  const Eigen::MatrixXd& v = own.hmm.emission().variances();
  const Eigen::MatrixXd& r = reference.hmm.emission().variances();
  EXPECT_LT(v.col(1).maxCoeff(), one_floor.hmm.emission().variances().col(1).minCoeff() / 100);
  for (Eigen::Index i = 0; i < v.rows(); ++i) {
    EXPECT_NEAR(v(i, 0), 1e6 * r(i, 0), 1e-6 * v(i, 0)) << i;
    EXPECT_NEAR(v(i, 1), r(i, 1), 1e-6 * r(i, 1)) << i;
    EXPECT_NEAR(own.hmm.emission().means()(i, 0), 1000.0 * reference.hmm.emission().means()(i, 0),
                1e-6)
        << i;
  }
  EXPECT_NEAR(own.generalized(7, 0), 1000.0 * reference.generalized(7, 0), 1e-5);
  EXPECT_NE(Message([&] {
              EncodeOne(x, {.channel_scale = Eigen::Vector2d(1, 1)});
            }).find("options.channel_scale: expected 3 values"),
            std::string::npos);
  EXPECT_NE(Message([&] {
              EncodeOne(x, {.channel_scale = Eigen::Vector3d(1, 0, 1)});
            }).find("options.channel_scale(1)"),
            std::string::npos);
}

TEST(EncodePrimitive, IsDeterministic) {
  const FrameMatrix x = Motion(1, 3);
  const PrimitiveModel a = EncodeOne(x), b = EncodeOne(x);
  EXPECT_EQ(a.hmm.emission().means(), b.hmm.emission().means());
  EXPECT_EQ(a.generalized, b.generalized);
}

TEST(EncodePrimitive, BadInputThrowsNamingTheMember) {
  const auto message = [](auto&& f) { return Message(f); };
  EXPECT_NE(message([] { EncodePrimitive({}); }).find("sequences"), std::string::npos);
  FrameMatrix a = Motion(0, 1), b(10, 3);
  b.setZero();
  const std::vector<ConstFramesView> mixed{View(a), View(b)};
  EXPECT_NE(message([&] { EncodePrimitive(mixed); }).find("sequences[1]"), std::string::npos);
  a(3, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message([&] { EncodeOne(a); }).find("sequences[0]"), std::string::npos);
  EXPECT_NE(message([&] { EncodeOne(b, {.states = 0}); }).find("options.states"),
            std::string::npos);
  const PrimitiveModel m3 = EncodeOne(b);
  const PrimitiveModel m12 = EncodeOne(Motion(0, 1));
  EXPECT_NE(message([&] { SymmetricKl(m3, m12); }).find("dimensions"), std::string::npos);
  EXPECT_NE(message([&] { SymmetricKl(m12, m12, {.samples = 0}); }).find("options.samples"),
            std::string::npos);
}

TEST(SymmetricKl, ZeroForIdenticalModelsAndExactlySymmetric) {
  const PrimitiveModel a = EncodeOne(Motion(0, 1)), b = EncodeOne(Motion(1, 2));
  const PrimitiveModel a_again = EncodeOne(Motion(0, 1));
  EXPECT_EQ(SymmetricKl(a, a), 0.0);
  EXPECT_EQ(SymmetricKl(a, a_again), 0.0);
  const double ab = SymmetricKl(a, b), ba = SymmetricKl(b, a);
  EXPECT_EQ(ab, ba);
  EXPECT_GT(ab, 0.0);
  // Another seed and length: still symmetric.
  const KlOptions o{.samples = 3, .length = 25, .seed = 99};
  EXPECT_EQ(SymmetricKl(a, b, o), SymmetricKl(b, a, o));
}

TEST(SymmetricKl, GrowsAsTheMeansSeparate) {
  // The same noisy phases shifted by a growing offset in every dimension.
  const FrameMatrix base = Phases(3, 20, 2, 1.0, 0.1, 5);
  const PrimitiveModel a = EncodeOne(base);
  double previous = -1.0;
  for (const double shift : {0.0, 0.1, 0.3, 1.0}) {
    FrameMatrix other = Phases(3, 20, 2, 1.0, 0.1, 6);
    other.array() += shift;
    const double kl = SymmetricKl(a, EncodeOne(other));
    EXPECT_GT(kl, previous) << "shift " << shift;
    EXPECT_GE(kl, 0.0);
    previous = kl;
  }
}

// A B C A B C A B C: segment k is motion k % 3 with its own noise.
std::vector<FrameMatrix> Abc(int repeats) {
  std::vector<FrameMatrix> out;
  for (int k = 0; k < 3 * repeats; ++k)
    out.push_back(Motion(k % 3, 100 + static_cast<uint64_t>(k)));
  return out;
}

std::vector<ConstFramesView> Views(const std::vector<FrameMatrix>& xs) {
  std::vector<ConstFramesView> out;
  for (const auto& x : xs) out.push_back(View(x));
  return out;
}

TEST(PrimitiveTree, ThreeRepeatedPrimitivesGiveThreeNodesAndACycle) {
  const auto segments = Abc(3);
  PrimitiveTree tree;
  std::vector<int32_t> joined;
  for (const auto& s : segments) joined.push_back(tree.Insert(View(s)));
  // The first A, B, C wait at the root; each second one forms its node.
  EXPECT_EQ(joined, (std::vector<int32_t>{-1, -1, -1, 0, 1, 2, 0, 1, 2}));
  ASSERT_EQ(tree.nodes().size(), 3u);
  EXPECT_TRUE(tree.root_members().empty());
  for (int32_t n = 0; n < 3; ++n) {
    const TreeNode& node = tree.nodes()[static_cast<size_t>(n)];
    EXPECT_EQ(node.parent, -1);
    EXPECT_TRUE(node.children.empty());
    EXPECT_EQ(node.members, (std::vector<int32_t>{n, n + 3, n + 6}));
    EXPECT_EQ(tree.Closest(tree.SegmentModel(n)), n);
  }
  const PrimitiveGraph& g = tree.graph();
  for (int32_t n = 0; n < 3; ++n) {
    EXPECT_EQ(g.Probability(n, (n + 1) % 3), 1.0) << n;
    EXPECT_EQ(g.MostLikelyNext(n), (n + 1) % 3);
  }
  EXPECT_EQ(g.Count(0, 1), 3);
  EXPECT_EQ(g.Count(2, 0), 2);
  EXPECT_EQ(g.Probability(0, 2), 0.0);
  EXPECT_EQ(ChooseQuery(g.Probability(0, 1)), QueryKind::kNone);
}

// The node structure of a tree: every node's members, in id order.
std::vector<std::vector<int32_t>> Members(const PrimitiveTree& tree) {
  std::vector<std::vector<int32_t>> out;
  for (const TreeNode& n : tree.nodes()) out.push_back(n.members);
  return out;
}

TEST(PrimitiveTree, RelativeCutoffFitsKlRatesOfAnyMagnitude) {
  // The variance floor sets the magnitude of every KL rate (the states'
  // variances sit at it): ten times the floor, about ten times smaller
  // rates, between motions (64-266 nats per frame, then 17-41) and between
  // repetitions (1.3-2.9, then 0.25-1.1) alike. The absolute cutoff of 20
  // then mixes A and B; the relative default finds A, B and C at both.
  const std::vector<std::vector<int32_t>> abc{{0, 3}, {1, 4}, {2, 5}};
  const auto segments = Abc(2);
  for (const double floor : {1e-2, 1e-1}) {
    SCOPED_TRACE(floor);
    TreeOptions o;
    o.encode.relative_variance_floor = floor;
    const PrimitiveTree relative = BuildTree(Views(segments), o);
    EXPECT_EQ(Members(relative), abc);
    o.relative_cutoff = 0;
    const PrimitiveTree absolute = BuildTree(Views(segments), o);
    if (floor == 1e-2) {
      EXPECT_EQ(Members(absolute), abc);
    } else {
      EXPECT_NE(Members(absolute), abc);
    }
    // The threshold in force: 0.1 times the median of the 15 pairwise
    // distances of the 6 segments (all within reference_segments = 16).
    std::vector<double> d;
    for (int32_t a = 0; a < 6; ++a) {
      for (int32_t b = a + 1; b < 6; ++b) {
        d.push_back(SymmetricKl(relative.SegmentModel(a), relative.SegmentModel(b), o.kl));
      }
    }
    std::sort(d.begin(), d.end());
    EXPECT_DOUBLE_EQ(relative.ThresholdIn(-1), 0.1 * d[7]);
    EXPECT_EQ(absolute.ThresholdIn(-1), 20.0);
    // Inside node 0 (A: segments 0 and 3), their distance; the absolute
    // rule's depth factor: 20 * 0.05.
    EXPECT_DOUBLE_EQ(relative.ThresholdIn(0),
                     0.1 * SymmetricKl(relative.SegmentModel(0), relative.SegmentModel(3), o.kl));
    EXPECT_DOUBLE_EQ(absolute.ThresholdIn(0), 20.0 * 0.05);
  }
  // Only the most recent reference_segments count: with 2, the threshold
  // is a tenth of the distance between the last two segments.
  const auto views = Views(segments);
  const PrimitiveTree two = BuildTree(std::span(views).first(6), {.reference_segments = 2});
  EXPECT_DOUBLE_EQ(two.ThresholdIn(-1),
                   0.1 * SymmetricKl(two.SegmentModel(4), two.SegmentModel(5)));
  // One segment: nothing is similar yet.
  EXPECT_EQ(BuildTree(std::span(views).first(1)).ThresholdIn(-1), 0.0);
}

TEST(PrimitiveTree, IncrementalEqualsBatchAfterEveryPrimitive) {
  const auto segments = Abc(3);
  const auto views = Views(segments);
  PrimitiveTree incremental;
  for (size_t n = 1; n <= views.size(); ++n) {
    incremental.Insert(views[n - 1]);
    SCOPED_TRACE(n);
    ExpectSameTree(incremental, BuildTree(std::span(views).first(n)));
  }
}

TEST(PrimitiveTree, LabelAndMerge) {
  const auto segments = Abc(2);
  PrimitiveTree tree = BuildTree(Views(segments));
  ASSERT_EQ(tree.nodes().size(), 3u);
  tree.Label(2, "wipe");
  EXPECT_EQ(tree.nodes()[2].label, "wipe");
  const std::vector<int32_t> sources{1, 0};
  const int32_t m = tree.Merge(sources, "approach");
  ASSERT_EQ(m, 3);
  const TreeNode& merged = tree.nodes()[3];
  EXPECT_EQ(merged.label, "approach");
  EXPECT_TRUE(merged.merged);
  EXPECT_EQ(merged.parent, -1);
  EXPECT_EQ(merged.children, (std::vector<int32_t>{0, 1}));
  EXPECT_TRUE(merged.members.empty());
  EXPECT_EQ(tree.nodes()[0].parent, 3);
  EXPECT_EQ(tree.nodes()[1].parent, 3);
  EXPECT_EQ(tree.TopLevel(0), 3);
  EXPECT_EQ(tree.TopLevel(2), 2);
  EXPECT_EQ(merged.model.generalized.rows(), 40);
  // Node 2 (C) is not under the merged node; the graph keeps member nodes.
  EXPECT_EQ(tree.TopLevel(tree.Closest(tree.SegmentModel(2))), 2);
  EXPECT_EQ(tree.graph().Probability(1, 2), 1.0);
  // A new A descends through the merged node to node 0 (a merged node adds
  // no depth and is as close as its closest source).
  const FrameMatrix a = Motion(0, 500);
  EXPECT_EQ(tree.Insert(View(a)), 0);
  EXPECT_EQ(tree.nodes()[0].members, (std::vector<int32_t>{0, 3, 6}));
  EXPECT_EQ(tree.graph().Probability(2, 0), 1.0);
  // Merging a node with its own child, and bad ids.
  const std::vector<int32_t> mixed{3, 0};
  EXPECT_NE(Message([&] { tree.Merge(mixed, "x"); }).find("nodes[1]"), std::string::npos);
  const std::vector<int32_t> twice{2, 2};
  EXPECT_NE(Message([&] { tree.Merge(twice, "x"); }).find("given twice"), std::string::npos);
  const std::vector<int32_t> one{2};
  EXPECT_NE(Message([&] { tree.Merge(one, "x"); }).find("at least 2"), std::string::npos);
  const std::vector<int32_t> outside{2, 9};
  EXPECT_NE(Message([&] { tree.Merge(outside, "x"); }).find("nodes[1]"), std::string::npos);
  EXPECT_NE(Message([&] { tree.Label(4, "x"); }).find("node"), std::string::npos);
}

TEST(PrimitiveTree, BadInputThrowsAndLeavesTheTreeUnchanged) {
  PrimitiveTree tree;
  const FrameMatrix a = Motion(0, 1);
  tree.Insert(View(a));
  FrameMatrix narrow(40, 3);
  narrow.setZero();
  EXPECT_NE(Message([&] { tree.Insert(View(narrow)); }).find("segment: expected 12 values"),
            std::string::npos);
  FrameMatrix bad = Motion(0, 2);
  bad(5, 5) = std::numeric_limits<double>::infinity();
  EXPECT_NE(Message([&] { tree.Insert(View(bad)); }).find("segment"), std::string::npos);
  const FrameMatrix empty(0, 12);
  EXPECT_NE(Message([&] { tree.Insert(View(empty)); }).find("segment"), std::string::npos);
  EXPECT_EQ(tree.num_segments(), 1);
  EXPECT_NE(Message([&] { tree.NodeOf(1); }).find("segment"), std::string::npos);
  EXPECT_NE(Message([] { PrimitiveTree t({.min_members = 1}); }).find("options.min_members"),
            std::string::npos);
  EXPECT_NE(Message([] { PrimitiveTree t({.cutoff = 0}); }).find("options.cutoff"),
            std::string::npos);
  EXPECT_NE(Message([] { PrimitiveTree t({.depth_factor = 1}); }).find("options.depth_factor"),
            std::string::npos);
  EXPECT_NE(
      Message([] { PrimitiveTree t({.relative_cutoff = 1}); }).find("options.relative_cutoff"),
      std::string::npos);
  EXPECT_NE(Message([] {
              PrimitiveTree t({.reference_segments = 1});
            }).find("options.reference_segments"),
            std::string::npos);
  PrimitiveGraph g;
  EXPECT_NE(Message([&] { g.Observe(-1, 0); }).find("from_node"), std::string::npos);
  EXPECT_FALSE(g.MostLikelyNext(0).has_value());
}

TEST(PrimitiveGraph, ProbabilitiesAndTies) {
  PrimitiveGraph g;
  g.Observe(0, 2);
  g.Observe(0, 1);
  g.Observe(0, 2);
  g.Observe(0, 1);
  g.Observe(0, 3);
  EXPECT_EQ(g.OutgoingCount(0), 5);
  EXPECT_DOUBLE_EQ(g.Probability(0, 2), 0.4);
  EXPECT_EQ(g.MostLikelyNext(0), 1);  // 1 and 2 tie: the lower id
  EXPECT_EQ(g.Probability(5, 0), 0.0);
}

TEST(ChooseQuery, ThreeCasesAndBoundaries) {
  EXPECT_EQ(ChooseQuery(1.0), QueryKind::kNone);
  EXPECT_EQ(ChooseQuery(0.99), QueryKind::kReconfirm);
  EXPECT_EQ(ChooseQuery(std::nextafter(kDefaultQueryEpsilon, 1.0)), QueryKind::kReconfirm);
  EXPECT_EQ(ChooseQuery(kDefaultQueryEpsilon), QueryKind::kNeutral);  // p <= epsilon
  EXPECT_EQ(ChooseQuery(0.0), QueryKind::kNeutral);
  EXPECT_EQ(ChooseQuery(0.2, 0.1), QueryKind::kReconfirm);
  EXPECT_EQ(ChooseQuery(1.0, 0.0), QueryKind::kNone);
  EXPECT_NE(Message([] { ChooseQuery(1.5); }).find("p_next"), std::string::npos);
  EXPECT_NE(Message([] { ChooseQuery(std::nan("")); }).find("p_next"), std::string::npos);
  EXPECT_NE(Message([] { ChooseQuery(0.5, 1.0); }).find("epsilon"), std::string::npos);
}

}  // namespace
}  // namespace apprentice::assist
