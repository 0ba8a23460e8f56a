// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/online_learner.cc: three repeated primitives learned
// online (tree, graph, converging predictions), the query cases, Answer,
// label requests, incremental against batch, Flush, and bad frames.
#include "apprentice/assist/online_learner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr int kDims = 12;

// Primitive `kind` of `frames` frames: every dimension at its own level per
// kind (levels 2 apart) plus a smooth bump of amplitude 0.3 and noise 0.05.
FrameMatrix Primitive(int kind, int frames, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 0.05);
  FrameMatrix x(frames, kDims);
  for (int t = 0; t < frames; ++t) {
    const double s = static_cast<double>(t) / (frames - 1);
    for (int d = 0; d < kDims; ++d) {
      const double level = 2.0 * ((kind + d) % 3 - 1);
      x(t, d) = level + 0.3 * std::sin(M_PI * s + 0.4 * d + kind) + z(rng);
    }
  }
  return x;
}

// `kinds` in order, each 40 to 60 frames long.
FrameMatrix Stream(const std::vector<int>& kinds, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> length(40, 60);
  std::vector<FrameMatrix> parts;
  Eigen::Index rows = 0;
  for (const int k : kinds) {
    parts.push_back(Primitive(k, length(rng), rng));
    rows += parts.back().rows();
  }
  FrameMatrix x(rows, kDims);
  Eigen::Index at = 0;
  for (const FrameMatrix& p : parts) {
    x.middleRows(at, p.rows()) = p;
    at += p.rows();
  }
  return x;
}

std::vector<int> Rounds(const std::vector<int>& pattern, int rounds) {
  std::vector<int> kinds;
  for (int r = 0; r < rounds; ++r) kinds.insert(kinds.end(), pattern.begin(), pattern.end());
  return kinds;
}

LearnerOptions Options() {
  LearnerOptions o;
  o.scale = Eigen::VectorXd::Constant(kDims, 1.6);
  // Measured on these streams: 16 to 21 nats/frame between repetitions of a
  // primitive (a small bump over little noise), 29 000 and more between
  // different ones; the default cutoff (20) sits inside the first range.
  o.tree.cutoff = 200.0;
  return o;
}

// The top-level node holding most of the segments of kind `kind` in an
// A B C ... stream learned by `learner` from its first segment on.
int32_t NodeOfKind(const OnlineLearner& learner, int kind) {
  const PrimitiveTree& tree = learner.tree();
  std::vector<int> votes(tree.nodes().size(), 0);
  for (int32_t s = kind; s < tree.num_segments(); s += 3) {
    const int32_t n = tree.NodeOf(s);
    if (n >= 0) ++votes[tree.TopLevel(n)];
  }
  return static_cast<int32_t>(std::max_element(votes.begin(), votes.end()) - votes.begin());
}

TEST(OnlineLearner, ThreeRepeatedPrimitivesGiveTreeGraphAndConvergingPredictions) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 6), 1);
  OnlineLearner learner(Options());
  std::vector<double> late_errors;
  int64_t closed = 0;
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const LearnerUpdate u = learner.Push(x.row(t).transpose());
    EXPECT_EQ(u.frame, t);
    if (u.closed) ++closed;
    // Rounds 4 to 6: the error of the 6-frame prediction, per dimension.
    if (u.prediction && closed >= 9 && t + 6 < x.rows()) {
      late_errors.push_back((u.prediction->mean - x.row(t + 6).transpose()).norm() /
                            std::sqrt(kDims));
    }
  }
  learner.Flush();
  EXPECT_EQ(learner.tree().num_segments(), 18);
  std::vector<int32_t> top;
  for (const TreeNode& n : learner.tree().nodes()) {
    if (n.parent < 0) top.push_back(n.id);
  }
  ASSERT_EQ(top.size(), 3u);
  const int32_t a = NodeOfKind(learner, 0), b = NodeOfKind(learner, 1), c = NodeOfKind(learner, 2);
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
  EXPECT_NE(a, c);
  for (int32_t s = 0; s < 18; ++s) {
    ASSERT_GE(learner.tree().NodeOf(s), 0) << "segment " << s;
    EXPECT_EQ(learner.tree().TopLevel(learner.tree().NodeOf(s)), NodeOfKind(learner, s % 3))
        << "segment " << s;
  }
  EXPECT_EQ(learner.graph().Probability(a, b), 1.0);
  EXPECT_EQ(learner.graph().Probability(b, c), 1.0);
  EXPECT_EQ(learner.graph().Probability(c, a), 1.0);
  // The median error is a small fraction of the signal's scale (levels 2
  // apart, scale 1.6): the predictions follow the learned primitives.
  ASSERT_GT(late_errors.size(), 200u);
  std::nth_element(late_errors.begin(), late_errors.begin() + late_errors.size() / 2,
                   late_errors.end());
  EXPECT_LT(late_errors[late_errors.size() / 2], 0.2);
}

}  // namespace
}  // namespace apprentice::assist
