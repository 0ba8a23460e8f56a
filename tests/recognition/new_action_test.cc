// SPDX-License-Identifier: Apache-2.0
#include "apprentice/recognition/new_action.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "apprentice/core/error.h"

namespace apprentice::recognition {
namespace {

// Uniform on [0, 1) from mt19937_64, whose output sequence the standard fixes
// (std::uniform_real_distribution's algorithm differs between libraries).
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

int32_t Draw(std::mt19937_64& rng, const Eigen::RowVectorXd& p) {
  const double u = Uniform(rng);
  double c = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    c += p(i);
    if (u < c) return static_cast<int32_t>(i);
  }
  return static_cast<int32_t>(p.size() - 1);
}

// K primitives; the classifier says the truth with probability `hit`, any
// other class evenly otherwise.
Eigen::MatrixXd EvenConfusion(Eigen::Index k, double hit) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Constant(k, k, (1.0 - hit) / static_cast<double>(k - 1));
  c.diagonal().setConstant(hit);
  return c;
}

// Per-frame truth of one demonstration of `path`: a geometric number of
// frames (>= 1) per primitive with self-loop stay[k].
std::vector<int32_t> SampleTruth(std::mt19937_64& rng, const std::vector<int32_t>& path,
                                 const std::vector<double>& stay) {
  std::vector<int32_t> truth;
  for (size_t k = 0; k < path.size(); ++k) {
    do {
      truth.push_back(path[k]);
    } while (Uniform(rng) < stay[k]);
  }
  return truth;
}

std::vector<int32_t> Observe(std::mt19937_64& rng, const std::vector<int32_t>& truth,
                             const Eigen::MatrixXd& confusion) {
  std::vector<int32_t> out;
  for (const int32_t i : truth) out.push_back(Draw(rng, confusion.row(i)));
  return out;
}

// 20 demonstrations of the path 0 -> 2 -> 3 -> 4 over 5 primitives, observed
// through a 70 %-correct classifier.
struct Synthetic {
  Eigen::MatrixXd confusion = EvenConfusion(5, 0.7);
  std::vector<int32_t> path = {0, 2, 3, 4};
  std::vector<double> stay = {0.9, 0.85, 0.9, 0.8};
  std::vector<std::vector<int32_t>> outputs;
  Synthetic() {
    std::mt19937_64 rng(11);
    for (int d = 0; d < 20; ++d)
      outputs.push_back(Observe(rng, SampleTruth(rng, path, stay), confusion));
  }
};

TEST(SearchActionStructure, RecoversTheGeneratingPathAndRanksItFirst) {
  const Synthetic s;
  const StructureSearchResult r =
      SearchActionStructure(s.confusion, s.outputs, {.first = 0, .last = 4});
  // Free middle primitives {1, 2, 3}: 3 paths of 3 states + 3 * 2 of 4 states.
  ASSERT_EQ(r.ranked.size(), 9u);
  EXPECT_EQ(r.ranked.front().path, s.path);
  for (size_t i = 1; i < r.ranked.size(); ++i) {
    EXPECT_GE(r.ranked[i - 1].log_likelihood, r.ranked[i].log_likelihood);
  }
  // The trained self-loops estimate the generating ones (~ 200 frames per
  // state: standard error ~ 0.02).
  const Eigen::MatrixXd& a = r.ranked.front().model.chain().transitions();
  for (Eigen::Index k = 0; k < 4; ++k) EXPECT_NEAR(a(k, k), s.stay[static_cast<size_t>(k)], 0.06);
}

TEST(SearchActionStructure, FreeSearchAlsoFindsThePath) {
  // No fixed ends: every path of 3 or 4 distinct primitives out of 4,
  // 4 * 3 * 2 + 4 * 3 * 2 * 1 = 48 paths; 12 demonstrations of 2 -> 0 -> 3 -> 1.
  const Eigen::MatrixXd c = EvenConfusion(4, 0.7);
  const std::vector<int32_t> path = {2, 0, 3, 1};
  std::mt19937_64 rng(5);
  std::vector<std::vector<int32_t>> outputs;
  for (int d = 0; d < 12; ++d) {
    outputs.push_back(Observe(rng, SampleTruth(rng, path, {0.85, 0.85, 0.85, 0.85}), c));
  }
  const StructureSearchResult r = SearchActionStructure(c, outputs, {});
  ASSERT_EQ(r.ranked.size(), 48u);
  EXPECT_EQ(r.ranked.front().path, path);
}

TEST(SearchActionStructure, EnumeratesTheSeedsSixteenModels) {
  // seed 001 section 5.3 / Fig. 14: 7 primitives, approach (0) first, remove (5)
  // last, middles from grasp, rotate, push-forward, push-side (1-4):
  // 4 three-state and 4 * 3 four-state models.
  const Eigen::MatrixXd c = EvenConfusion(7, 0.6);
  const std::vector<std::vector<int32_t>> demos = {{0, 0, 1, 2, 5, 5}, {0, 3, 3, 4, 5}};
  const StructureSearchResult r = SearchActionStructure(
      c, demos, {.first = 0, .last = 5, .candidates = {1, 2, 3, 4}, .max_iterations = 0});
  ASSERT_EQ(r.ranked.size(), 16u);
  for (const auto& cand : r.ranked) {
    EXPECT_EQ(cand.path.front(), 0);
    EXPECT_EQ(cand.path.back(), 5);
    EXPECT_THAT(cand.path.size(), ::testing::AnyOf(3u, 4u));
  }
}

TEST(SearchActionStructure, TrainsTransitionsOnlyEmissionsStayBitIdentical) {
  const Synthetic s;
  const StructureSearchResult r =
      SearchActionStructure(s.confusion, s.outputs, {.first = 0, .last = 4});
  for (const auto& cand : r.ranked) {
    const Eigen::MatrixXd& e = cand.model.emission().confusion();
    ASSERT_EQ(e.rows(), static_cast<Eigen::Index>(cand.path.size()));
    for (size_t k = 0; k < cand.path.size(); ++k) {
      for (Eigen::Index c = 0; c < e.cols(); ++c) {
        EXPECT_EQ(e(static_cast<Eigen::Index>(k), c), s.confusion(cand.path[k], c));
      }
    }
    EXPECT_FALSE(cand.model.emission().trainable());
    EXPECT_EQ(cand.model.chain().initial()(0), 1.0);  // Starts in the first primitive.
    EXPECT_GT(cand.updates, 0);
    // The reported likelihood is the returned model's, in both bases.
    double total = 0.0;
    for (const auto& x : s.outputs) total += cand.model.LogLikelihood(x);
    EXPECT_DOUBLE_EQ(cand.log_likelihood, total);
    EXPECT_DOUBLE_EQ(cand.log10_likelihood, total / std::numbers::ln10);
    // Baum-Welch never lowers the likelihood of its start.
    const auto n = static_cast<Eigen::Index>(cand.path.size());
    double mean = 0.0;
    for (const auto& x : s.outputs) mean += static_cast<double>(x.size());
    mean /= static_cast<double>(s.outputs.size());
    const auto start =
        PathHmm(cand.path, Eigen::VectorXd::Constant(n, std::clamp(1.0 - n / mean, 0.5, 0.999)),
                s.confusion);
    double start_total = 0.0;
    for (const auto& x : s.outputs) start_total += start.LogLikelihood(x);
    EXPECT_GE(cand.log_likelihood, start_total - 1e-9);
  }
}

TEST(SearchActionStructure, ImpossiblePathsRankLast) {
  // A demonstration of 3 frames cannot follow a 4-state path.
  const Eigen::MatrixXd c = EvenConfusion(4, 0.7);
  const std::vector<std::vector<int32_t>> demos = {{0, 1, 3}, {0, 0, 1, 1, 3}};
  const StructureSearchResult r = SearchActionStructure(c, demos, {.first = 0, .last = 3});
  ASSERT_EQ(r.ranked.size(), 4u);
  EXPECT_TRUE(std::isfinite(r.ranked[0].log_likelihood));
  EXPECT_TRUE(std::isfinite(r.ranked[1].log_likelihood));
  EXPECT_EQ(r.ranked[2].log_likelihood, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(r.ranked[3].path.size(), 4u);
}

TEST(SearchActionStructure, SameResultForAnyThreadCount) {
  const Synthetic s;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const StructureSearchResult one =
      SearchActionStructure(s.confusion, s.outputs, {.first = 0, .last = 4});
  omp_set_num_threads(3);
  const StructureSearchResult three =
      SearchActionStructure(s.confusion, s.outputs, {.first = 0, .last = 4});
  omp_set_num_threads(saved);
  ASSERT_EQ(one.ranked.size(), three.ranked.size());
  for (size_t i = 0; i < one.ranked.size(); ++i) {
    EXPECT_EQ(one.ranked[i].path, three.ranked[i].path);
    EXPECT_EQ(one.ranked[i].log_likelihood, three.ranked[i].log_likelihood);
    EXPECT_EQ(one.ranked[i].model.chain().transitions(),
              three.ranked[i].model.chain().transitions());
  }
}

TEST(SearchActionStructure, MalformedInputThrows) {
  const Eigen::MatrixXd c = EvenConfusion(4, 0.7);
  const std::vector<std::vector<int32_t>> ok = {{0, 1, 2, 3}};
  const std::vector<std::vector<int32_t>> none;
  const std::vector<std::vector<int32_t>> empty = {{}};
  const std::vector<std::vector<int32_t>> outside = {{0, 4, 1}};
  EXPECT_THROW(SearchActionStructure(c, none), InvalidArgument);
  EXPECT_THROW(SearchActionStructure(c, empty), InvalidArgument);
  EXPECT_THAT([&] { SearchActionStructure(c, outside); },
              ::testing::ThrowsMessage<InvalidArgument>(
                  ::testing::HasSubstr("frame 1: expected a class in [-1, 4), found 4")));
  Eigen::MatrixXd bad = c;
  bad(0, 0) = 0.9;  // Row 0 no longer sums to 1.
  EXPECT_THROW(SearchActionStructure(bad, ok), InvalidArgument);
  EXPECT_THROW(SearchActionStructure(c, ok, {.state_counts = {}}), InvalidArgument);
  EXPECT_THROW(SearchActionStructure(c, ok, {.state_counts = {0}}), InvalidArgument);
  EXPECT_THROW(SearchActionStructure(c, ok, {.first = 4}), InvalidArgument);
  EXPECT_THROW(SearchActionStructure(c, ok, {.last = -2}), InvalidArgument);
  EXPECT_THROW(SearchActionStructure(c, ok, {.candidates = {1, 7}}), InvalidArgument);
  // first = last cannot start and end a path of distinct primitives.
  EXPECT_THROW(SearchActionStructure(c, ok, {.first = 1, .last = 1}), InvalidArgument);
  EXPECT_THROW(SearchActionStructure(c, ok, {.max_iterations = -1}), InvalidArgument);
}

TEST(PathHmm, ForwardLikelihoodEqualsEnumeratedPaths) {
  // Brute force: sum over every left-to-right state path of 3 states over 5
  // frames (must start in state 0 and end in state 2) of Pi transitions *
  // Pi emissions * exit.
  const Eigen::MatrixXd c = EvenConfusion(4, 0.6);
  const std::vector<int32_t> path = {3, 0, 2};
  const Eigen::Vector3d stay(0.7, 0.5, 0.6);
  const auto hmm = PathHmm(path, stay, c);
  const std::vector<int32_t> x = {3, 1, 0, 2, 2};
  double brute = 0.0;
  // Durations d0, d1, d2 >= 1 with d0 + d1 + d2 = 5.
  for (int d0 = 1; d0 <= 3; ++d0) {
    for (int d1 = 1; d0 + d1 <= 4; ++d1) {
      const int d2 = 5 - d0 - d1;
      const int durations[3] = {d0, d1, d2};
      double p = 1.0;
      int t = 0;
      for (int s = 0; s < 3; ++s) {
        for (int f = 0; f < durations[s]; ++f, ++t) {
          p *= c(path[static_cast<size_t>(s)], x[static_cast<size_t>(t)]);
          if (f + 1 < durations[s]) p *= stay(s);
        }
        p *= 1.0 - stay(s);  // Leave to the next state, or exit after the last.
      }
      brute += p;
    }
  }
  EXPECT_NEAR(hmm.LogLikelihood(x), std::log(brute), 1e-12);
  EXPECT_THROW(PathHmm(std::vector<int32_t>{0, 0}, Eigen::Vector2d(0.5, 0.5), c), InvalidArgument);
  EXPECT_THROW(PathHmm(path, Eigen::Vector3d(0.5, 1.0, 0.5), c), InvalidArgument);
  EXPECT_THROW(PathHmm(path, Eigen::Vector2d(0.5, 0.5), c), InvalidArgument);
  EXPECT_THROW(PathHmm(std::vector<int32_t>{}, Eigen::VectorXd(), c), InvalidArgument);
}

TEST(EstimateConfusion, CountsPlusPseudoCountsPerRow) {
  const std::vector<std::vector<int32_t>> truth = {{0, 0, 0, 1, -1}, {1, 1}};
  const std::vector<std::vector<int32_t>> outputs = {{0, 1, 0, 1, 0}, {0, -1}};
  // Row 0: counts (2, 1) + 1 each = (3, 2) / 5; row 1: (1, 1) + 1 = (2, 2) / 4.
  const Eigen::MatrixXd m = EstimateConfusion(truth, outputs, 2, 1.0);
  EXPECT_DOUBLE_EQ(m(0, 0), 0.6);
  EXPECT_DOUBLE_EQ(m(0, 1), 0.4);
  EXPECT_DOUBLE_EQ(m(1, 0), 0.5);
  EXPECT_DOUBLE_EQ(m(1, 1), 0.5);
  const std::vector<std::vector<int32_t>> short_outputs = {{0, 1}, {0, 0}};
  EXPECT_THROW(EstimateConfusion(truth, short_outputs, 2), InvalidArgument);
  EXPECT_THROW(EstimateConfusion(truth, outputs, 2, -1.0), InvalidArgument);
  const std::vector<std::vector<int32_t>> only0 = {{0}};
  EXPECT_THROW(EstimateConfusion(only0, only0, 2, 0.0), InvalidArgument);  // Row 1 empty.
  const std::vector<std::vector<int32_t>> outside = {{2}};
  EXPECT_THROW(EstimateConfusion(outside, only0, 2), InvalidArgument);
}

// A network of primitives A, B, C, D (0-3) with actions x = A-B-D and
// y = A-C-D learnt from one labelled demonstration each.
ActionNetwork TinyNetwork(const Eigen::MatrixXd& confusion) {
  const std::vector<std::vector<int32_t>> truth = {{0, 0, 0, 1, 1, 1, 3}, {0, 0, 2, 2, 3, 3}};
  return FitActionNetwork({"A", "B", "C", "D"}, confusion, {"x", "y"}, {{0, 1, 3}, {0, 2, 3}},
                          truth);
}

TEST(FitActionNetwork, SelfLoopsAndGrammarFromLabelledCounts) {
  const ActionNetwork net = TinyNetwork(EvenConfusion(4, 0.7));
  const auto& flat = net.network.hmm().chain();
  // Self-loops (stays + 1) / (frames + 2): A (3 + 1) / (5 + 2), B (2 + 1) /
  // (3 + 2), C (1 + 1) / (2 + 2), D (1 + 1) / (3 + 2). Grammar: A -> B, A -> C
  // once each; B -> D, C -> D; D ends both.
  EXPECT_NEAR(flat.transitions()(0, 0), 4.0 / 7.0, 1e-12);
  EXPECT_NEAR(flat.transitions()(0, 1), 3.0 / 7.0 * 0.5, 1e-12);
  EXPECT_NEAR(flat.transitions()(0, 2), 3.0 / 7.0 * 0.5, 1e-12);
  EXPECT_NEAR(flat.transitions()(1, 1), 3.0 / 5.0, 1e-12);
  EXPECT_NEAR(flat.transitions()(1, 3), 2.0 / 5.0, 1e-12);
  EXPECT_NEAR(flat.transitions()(2, 2), 0.5, 1e-12);
  EXPECT_NEAR(flat.transitions()(3, 3), 2.0 / 5.0, 1e-12);
  EXPECT_NEAR((*flat.exit())(3), 3.0 / 5.0, 1e-12);
  EXPECT_EQ((*flat.exit())(0), 0.0);
  EXPECT_EQ(flat.initial()(0), 1.0);
}

TEST(FitActionNetwork, MalformedInputThrows) {
  const Eigen::MatrixXd c = EvenConfusion(3, 0.7);
  const std::vector<std::vector<int32_t>> truth = {{0, 1, 2}};
  const std::vector<std::vector<int32_t>> none;
  EXPECT_NO_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x"}, {{0, 1, 2}}, truth));
  EXPECT_THROW(FitActionNetwork({"a", "b"}, c, {"x"}, {{0, 1}}, truth), InvalidArgument);
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x", "x"}, {{0}, {1}}, truth),
               InvalidArgument);
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x"}, {{0, 1, 0}}, truth), InvalidArgument);
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x"}, {{0, 3}}, truth), InvalidArgument);
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x"}, {{}}, truth), InvalidArgument);
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x", "y"}, {{0}}, truth), InvalidArgument);
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x"}, {{0}}, none), InvalidArgument);
  const std::vector<std::vector<int32_t>> unlabelled = {{-1, -1}};
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x"}, {{0}}, unlabelled), InvalidArgument);
  const std::vector<std::vector<int32_t>> outside = {{0, 5}};
  EXPECT_THROW(FitActionNetwork({"a", "b", "c"}, c, {"x"}, {{0}}, outside), InvalidArgument);
  EXPECT_THROW(FitActionNetwork({"a", "a", "c"}, c, {"x"}, {{0}}, truth), InvalidArgument);
}

TEST(EmbedNewAction, FlatRowsAreHandComputedWeightedAverages) {
  const Eigen::MatrixXd c = EvenConfusion(4, 0.7);
  const ActionNetwork net = TinyNetwork(c);
  // The new action A-B-C-D with trained self-loops 0.8, 0.7, 0.6, 0.5.
  const std::vector<int32_t> path = {0, 1, 2, 3};
  StructureCandidate cand{path, 0.0,  0.0,
                          0,    true, PathHmm(path, Eigen::Vector4d(0.8, 0.7, 0.6, 0.5), c)};
  const ActionNetwork out = EmbedNewAction(net, "z", cand);
  // seed 001 section 3.3 / Fig. 4 by hand. Usage: A and D by 2 actions of the
  // network, B and C by 1; every primitive by the 1 new action. Rows of the
  // flat chain [A B C D | end] (network; action):
  //   A: [4/7, 3/14, 3/14, 0 | 0]; [0.8, 0.2, 0, 0 | 0]   weights 2 : 1
  //   B: [0, 3/5, 0, 2/5 | 0];     [0, 0.7, 0.3, 0 | 0]   weights 1 : 1
  //   C: [0, 0, 1/2, 1/2 | 0];     [0, 0, 0.6, 0.4 | 0]   weights 1 : 1
  //   D: [0, 0, 0, 2/5 | 3/5];     [0, 0, 0, 0.5 | 0.5]   weights 2 : 1
  Eigen::MatrixXd expected(4, 5);
  expected << (2 * 4.0 / 7 + 0.8) / 3, (2 * 3.0 / 14 + 0.2) / 3, 2 * 3.0 / 14 / 3, 0, 0,  //
      0, (0.6 + 0.7) / 2, 0.3 / 2, 0.4 / 2, 0,                                            //
      0, 0, (0.5 + 0.6) / 2, (0.5 + 0.4) / 2, 0,                                          //
      0, 0, 0, (2 * 0.4 + 0.5) / 3, (2 * 0.6 + 0.5) / 3;
  const auto& flat = out.network.hmm().chain();
  ASSERT_EQ(flat.num_states(), 4);
  for (Eigen::Index i = 0; i < 4; ++i) {
    for (Eigen::Index j = 0; j < 4; ++j)
      EXPECT_NEAR(flat.transitions()(i, j), expected(i, j), 1e-12);
    EXPECT_NEAR((*flat.exit())(i), expected(i, 4), 1e-12);
  }
  EXPECT_NEAR(flat.initial()(0), 1.0, 1e-15);  // Both models start in A.
  EXPECT_EQ(out.action_names, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(out.action_paths.back(), path);
  // Emissions unchanged.
  EXPECT_EQ(out.network.hmm().emission().confusion(), net.network.hmm().emission().confusion());

  EXPECT_THROW(EmbedNewAction(net, "x", cand), InvalidArgument);
  EXPECT_THROW(EmbedNewAction(net, "", cand), InvalidArgument);
  StructureCandidate outside{
      {0, 7}, 0.0, 0.0, 0, true, PathHmm(std::vector<int32_t>{0, 1}, Eigen::Vector2d(0.5, 0.5), c)};
  EXPECT_THROW(EmbedNewAction(net, "w", outside), InvalidArgument);
}

TEST(RecognizeAction, TheNewActionIsRecognisedOnlyAfterEmbedding) {
  const Eigen::MatrixXd c = EvenConfusion(4, 0.9);
  const ActionNetwork net = TinyNetwork(c);
  const std::vector<int32_t> path = {0, 1, 2, 3};
  StructureCandidate cand{path, 0.0,  0.0,
                          0,    true, PathHmm(path, Eigen::Vector4d(0.6, 0.6, 0.6, 0.6), c)};
  const ActionNetwork out = EmbedNewAction(net, "z", cand);
  const std::vector<int32_t> z = {0, 0, 1, 1, 1, 2, 2, 2, 3, 3};
  const ActionRecognition before = RecognizeAction(net, z);
  // The grammar only has the paths A-B-D and A-C-D: the decoding follows one.
  EXPECT_THAT(before.action, ::testing::AnyOf(0, 1));
  EXPECT_EQ(before.distance, 0);
  EXPECT_EQ(before.primitives.size(), 3u);
  const ActionRecognition after = RecognizeAction(out, z);
  EXPECT_EQ(after.action, 2);
  EXPECT_EQ(after.distance, 0);
  EXPECT_EQ(after.primitives, path);
  const std::vector<int32_t> y = {0, 0, 2, 2, 3, 3};
  EXPECT_EQ(RecognizeAction(out, y).action, 1);
  EXPECT_THROW(RecognizeAction(out, std::vector<int32_t>{}), InvalidArgument);
  EXPECT_THROW(RecognizeAction(out, std::vector<int32_t>{0, 4}), InvalidArgument);
}

TEST(CorruptLabels, DeterministicAndDistributedAsTheConfusion) {
  const Eigen::MatrixXd c = EvenConfusion(3, 0.6);
  std::vector<int32_t> truth(30000);
  for (size_t t = 0; t < truth.size(); ++t) truth[t] = static_cast<int32_t>(t / 10000);
  const std::vector<int32_t> a = CorruptLabels(truth, c, 1.0, 5);
  EXPECT_EQ(a, CorruptLabels(truth, c, 1.0, 5));
  EXPECT_NE(a, CorruptLabels(truth, c, 1.0, 6));
  // mean_run 1: every frame drawn afresh; 10 000 draws per row, standard
  // error ~ 0.005 per cell.
  const std::vector<std::vector<int32_t>> ts = {truth}, os = {a};
  const Eigen::MatrixXd m = EstimateConfusion(ts, os, 3, 0.0);
  EXPECT_LT((m - c).cwiseAbs().maxCoeff(), 0.025);
  // A huge mean run keeps one output per truth run.
  const std::vector<int32_t> runs = CorruptLabels(truth, c, 1e12, 5);
  for (size_t t = 1; t < truth.size(); ++t) {
    if (truth[t] == truth[t - 1]) {
      EXPECT_EQ(runs[t], runs[t - 1]);
    }
  }
  EXPECT_EQ(CorruptLabels(std::vector<int32_t>{-1, 2}, Eigen::MatrixXd::Identity(3, 3), 2.0, 1),
            (std::vector<int32_t>{-1, 2}));
  EXPECT_THROW(CorruptLabels(truth, c, 0.5, 1), InvalidArgument);
  EXPECT_THROW(CorruptLabels(std::vector<int32_t>{3}, c, 2.0, 1), InvalidArgument);
}

// The experiment on synthetic demonstrations: 5 primitives (0 = approach,
// 4 = remove), known actions 0-1-4, 0-2-4, 0-3-4, 0-1-3-4; the new action
// 0-1-2-4 by 3 subjects, 6 demonstrations of each action per subject.
std::vector<ActionDemonstration> ExperimentData(const Eigen::MatrixXd& confusion,
                                                const std::vector<std::vector<int32_t>>& paths) {
  std::mt19937_64 rng(3);
  std::vector<ActionDemonstration> demos;
  const std::vector<double> stay(4, 0.85);
  for (int32_t subject = 0; subject < 3; ++subject) {
    for (int32_t a = 0; a < static_cast<int32_t>(paths.size()); ++a) {
      for (int rep = 0; rep < 6; ++rep) {
        ActionDemonstration d{.action = a, .subject = subject};
        d.truth = SampleTruth(rng, paths[static_cast<size_t>(a)], stay);
        d.outputs = CorruptLabels(d.truth, confusion, 3.0, rng());
        demos.push_back(std::move(d));
      }
    }
  }
  return demos;
}

TEST(RunNewActionExperiment, LearnsTheHeldOutActionDeterministically) {
  const Eigen::MatrixXd c = EvenConfusion(5, 0.75);
  const std::vector<std::vector<int32_t>> paths = {
      {0, 1, 4}, {0, 2, 4}, {0, 3, 4}, {0, 1, 3, 4}, {0, 1, 2, 4}};
  const std::vector<std::string> primitives = {"approach", "p1", "p2", "p3", "remove"};
  const std::vector<std::string> actions = {"a", "b", "c", "d", "new"};
  const std::vector<ActionDemonstration> demos = ExperimentData(c, paths);
  NewActionExperimentOptions o{.new_action = 4, .search = {.first = 0, .last = 4}};
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const NewActionExperimentResult r1 = RunNewActionExperiment(primitives, actions, paths, demos, o);
  omp_set_num_threads(3);
  const NewActionExperimentResult r3 = RunNewActionExperiment(primitives, actions, paths, demos, o);
  omp_set_num_threads(saved);
  EXPECT_EQ(r1.before, r3.before);
  EXPECT_EQ(r1.after, r3.after);
  EXPECT_EQ(r1.fold_best_paths, r3.fold_best_paths);
  EXPECT_EQ(r1.primitive_confusion, r3.primitive_confusion);
  // 18 demonstrations per action, recognised once per table.
  EXPECT_EQ(r1.before.sum(), 90);
  EXPECT_EQ(r1.after.sum(), 90);
  EXPECT_EQ(r1.before.col(4).sum(), 0);  // Unknown before embedding.
  EXPECT_GE(r1.after(4, 4), 12);         // Mostly recognised after.
  EXPECT_EQ(r1.search_all.ranked.front().path, paths[4]);
  for (const auto& p : r1.fold_best_paths) EXPECT_EQ(p, paths[4]);
  EXPECT_EQ(r1.fold_subjects, (std::vector<int32_t>{0, 1, 2}));

  NewActionExperimentOptions bad = o;
  bad.new_action = 5;
  EXPECT_THROW(RunNewActionExperiment(primitives, actions, paths, demos, bad), InvalidArgument);
  std::vector<ActionDemonstration> one_subject(demos.begin(), demos.begin() + 30);
  EXPECT_THROW(RunNewActionExperiment(primitives, actions, paths, one_subject, o), InvalidArgument);
  std::vector<ActionDemonstration> ragged = demos;
  ragged[0].outputs.pop_back();
  EXPECT_THROW(RunNewActionExperiment(primitives, actions, paths, ragged, o), InvalidArgument);
}

}  // namespace
}  // namespace apprentice::recognition
