// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/initialize.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "test_util.h"

namespace apprentice::train {
namespace {

using apprentice::testing::InvalidArgumentMessage;

ConstFramesView View(const FrameMatrix& m) { return ConstFramesView(m.data(), m.rows(), m.cols()); }

// --- ErgodicChain -----------------------------------------------------------

TEST(InitializeTest, ErgodicChainExactMatrices) {
  const models::StateChain c = ErgodicChain(4, 0.7);
  EXPECT_EQ(c.num_states(), 4);
  EXPECT_FALSE(c.exit().has_value());
  for (Eigen::Index i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(c.initial()(i), 0.25);
    for (Eigen::Index j = 0; j < 4; ++j)
      EXPECT_DOUBLE_EQ(c.transitions()(i, j), i == j ? 0.7 : 0.1) << i << j;
  }
  const models::StateChain half = ErgodicChain(3);  // Default stay 0.5: rest 0.25 each.
  Eigen::MatrixXd expected(3, 3);
  expected << 0.5, 0.25, 0.25, 0.25, 0.5, 0.25, 0.25, 0.25, 0.5;
  EXPECT_EQ(half.transitions(), expected);
}

TEST(InitializeTest, ErgodicChainEdgeCases) {
  const models::StateChain one = ErgodicChain(1, 0.3);  // stay is 1 for a single state.
  EXPECT_EQ(one.initial(), Eigen::VectorXd::Ones(1));
  EXPECT_EQ(one.transitions(), Eigen::MatrixXd::Ones(1, 1));
  const models::StateChain frozen = ErgodicChain(2, 1.0);
  EXPECT_EQ(frozen.transitions(), Eigen::MatrixXd::Identity(2, 2));
  const models::StateChain jumpy = ErgodicChain(2, 0.0);
  Eigen::MatrixXd swap(2, 2);
  swap << 0, 1, 1, 0;
  EXPECT_EQ(jumpy.transitions(), swap);
}

TEST(InitializeTest, ErgodicChainErrors) {
  EXPECT_EQ(InvalidArgumentMessage([] { ErgodicChain(0); }), "0 states, expected at least 1");
  EXPECT_EQ(InvalidArgumentMessage([] { ErgodicChain(-2); }), "-2 states, expected at least 1");
  EXPECT_EQ(InvalidArgumentMessage([] { ErgodicChain(3, 1.5); }),
            "stay probability 1.5, expected [0, 1]");
  EXPECT_EQ(InvalidArgumentMessage([] { ErgodicChain(3, -0.1); }),
            "stay probability -0.1, expected [0, 1]");
  EXPECT_EQ(InvalidArgumentMessage([] { ErgodicChain(3, std::nan("")); }),
            "stay probability nan, expected [0, 1]");
}

// --- LeftToRightChain -------------------------------------------------------

TEST(InitializeTest, LeftToRightChainExactMatrices) {
  const models::StateChain c = LeftToRightChain(4, 2, 0.6);
  Eigen::MatrixXd expected(4, 4);
  expected << 0.6, 0.2, 0.2, 0,  //
      0, 0.6, 0.2, 0.2,          //
      0, 0, 0.6, 0.4,            // Only one state ahead: it takes the whole rest.
      0, 0, 0, 1;                // Absorbing.
  for (Eigen::Index i = 0; i < 4; ++i) {
    for (Eigen::Index j = 0; j < 4; ++j)
      EXPECT_DOUBLE_EQ(c.transitions()(i, j), expected(i, j)) << i << j;
  }
  Eigen::VectorXd start = Eigen::VectorXd::Zero(4);
  start(0) = 1;
  EXPECT_EQ(c.initial(), start);
  EXPECT_FALSE(c.exit().has_value());

  // Defaults: max_jump 1, stay 0.9.
  const models::StateChain d = LeftToRightChain(3);
  Eigen::MatrixXd e(3, 3);
  e << 0.9, 0.1, 0, 0, 0.9, 0.1, 0, 0, 1;
  for (Eigen::Index i = 0; i < 3; ++i) {
    for (Eigen::Index j = 0; j < 3; ++j) EXPECT_DOUBLE_EQ(d.transitions()(i, j), e(i, j)) << i << j;
  }
  // A jump beyond the end is cut at the last state; one state is absorbing.
  const models::StateChain wide = LeftToRightChain(2, 5, 0.5);
  Eigen::MatrixXd w(2, 2);
  w << 0.5, 0.5, 0, 1;
  EXPECT_EQ(wide.transitions(), w);
  EXPECT_EQ(LeftToRightChain(1).transitions(), Eigen::MatrixXd::Ones(1, 1));
}

TEST(InitializeTest, LeftToRightChainErrors) {
  EXPECT_EQ(InvalidArgumentMessage([] { LeftToRightChain(0); }), "0 states, expected at least 1");
  EXPECT_EQ(InvalidArgumentMessage([] { LeftToRightChain(3, 0); }),
            "maximum jump 0, expected at least 1");
  EXPECT_EQ(InvalidArgumentMessage([] { LeftToRightChain(3, 1, 0.0); }),
            "stay probability 0, expected (0, 1)");
  EXPECT_EQ(InvalidArgumentMessage([] { LeftToRightChain(3, 1, 1.0); }),
            "stay probability 1, expected (0, 1)");
}

// --- UniformSegmentationGaussian --------------------------------------------

TEST(InitializeTest, UniformSegmentationClosedForm) {
  // Two sequences, 2 states, 1 dimension. Part of frame t is t*n/T:
  // a (T = 4): frames 0,1 -> state 0; 2,3 -> state 1.
  // b (T = 3): t*2/3 = 0, 0.67, 1.33, so frames 0,1 -> state 0; frame 2 -> state 1.
  FrameMatrix a(4, 2), b(3, 2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  a << 1, 5,    //
      3, 5,     //
      10, nan,  //
      14, 7;
  b << 2, 5,   //
      nan, 5,  //
      12, 9;
  const std::vector<ConstFramesView> x = {View(a), View(b)};
  const models::GaussianDiagEmission e = UniformSegmentationGaussian(x, 2, {.variance_floor = 0.5});
  ASSERT_EQ(e.num_states(), 2);
  ASSERT_EQ(e.num_dimensions(), 2);
  // State 0, dim 0: {1, 3, 2} (b's NaN skipped): mean 2, variance 2/3.
  EXPECT_DOUBLE_EQ(e.means()(0, 0), 2.0);
  EXPECT_NEAR(e.variances()(0, 0), 2.0 / 3.0, 1e-12);
  // State 0, dim 1: {5, 5, 5, 5}: variance 0 -> floor 0.5.
  EXPECT_DOUBLE_EQ(e.means()(0, 1), 5.0);
  EXPECT_DOUBLE_EQ(e.variances()(0, 1), 0.5);
  // State 1, dim 0: {10, 14, 12}: mean 12, variance 8/3.
  EXPECT_DOUBLE_EQ(e.means()(1, 0), 12.0);
  EXPECT_NEAR(e.variances()(1, 0), 8.0 / 3.0, 1e-12);
  // State 1, dim 1: {7, 9} (a's NaN skipped): mean 8, variance 1.
  EXPECT_DOUBLE_EQ(e.means()(1, 1), 8.0);
  EXPECT_NEAR(e.variances()(1, 1), 1.0, 1e-12);
}

TEST(InitializeTest, UniformSegmentationErrors) {
  FrameMatrix shortseq(2, 1);
  shortseq << 1, 2;
  const std::vector<ConstFramesView> x = {View(shortseq)};
  EXPECT_EQ(InvalidArgumentMessage([&] { UniformSegmentationGaussian(x, 3); }),
            "state 2 receives no observed value from uniform segmentation, expected sequences of "
            "at least 3 "
            "frames");
  // A part whose only frame is missing gets no observed value either.
  FrameMatrix gap(2, 1);
  gap << 1, std::numeric_limits<double>::quiet_NaN();
  const std::vector<ConstFramesView> g = {View(gap)};
  EXPECT_THAT(InvalidArgumentMessage([&] { UniformSegmentationGaussian(g, 2); }),
              ::testing::HasSubstr("state 1 receives no observed value"));
  EXPECT_EQ(InvalidArgumentMessage([&] { UniformSegmentationGaussian(x, 0); }),
            "0 states, expected at least 1");
  EXPECT_EQ(InvalidArgumentMessage([] { UniformSegmentationGaussian({}, 2); }),
            "no sequences, expected at least one");
  FrameMatrix wide(3, 2);
  wide.setZero();
  const std::vector<ConstFramesView> mixed = {View(shortseq), View(wide)};
  EXPECT_EQ(InvalidArgumentMessage([&] { UniformSegmentationGaussian(mixed, 1); }),
            "sequence 1 has 2 dimensions, expected 1");
}

// --- KMeansGaussian ---------------------------------------------------------

// Two tight, well-separated clusters around (0, 0) and (100, 50), split over
// two sequences, plus a frame with a NaN that must be left out.
std::vector<FrameMatrix> TwoClusters() {
  FrameMatrix a(6, 2), b(5, 2);
  a << 0, 0,    //
      100, 50,  //
      1, -1,    //
      101, 49,  //
      -1, 1,    //
      99, 51;
  b << 0, 0,                                           //
      100, 50,                                         //
      std::numeric_limits<double>::quiet_NaN(), 1000,  //
      1, 1,                                            //
      99, 50;
  return {a, b};
}

TEST(InitializeTest, KMeansRecoversTwoClusters) {
  const auto data = TwoClusters();
  const std::vector<ConstFramesView> x = {View(data[0]), View(data[1])};
  for (uint64_t seed : {0u, 1u, 2u, 3u, 42u}) {
    const models::GaussianDiagEmission e =
        KMeansGaussian(x, 2, {.seed = seed, .variance_floor = 1e-3});
    ASSERT_EQ(e.num_states(), 2);
    const Eigen::Index lo = e.means()(0, 0) < e.means()(1, 0) ? 0 : 1, hi = 1 - lo;
    // Cluster near 0: x {0, 1, -1, 0, 1} -> mean 0.2; y {0, -1, 1, 0, 1} -> mean 0.2.
    EXPECT_NEAR(e.means()(lo, 0), 0.2, 1e-12) << seed;
    EXPECT_NEAR(e.means()(lo, 1), 0.2, 1e-12) << seed;
    // E[x^2] - mean^2 = 3/5 - 0.04 = 0.56 in both dimensions.
    EXPECT_NEAR(e.variances()(lo, 0), 0.56, 1e-12) << seed;
    EXPECT_NEAR(e.variances()(lo, 1), 0.56, 1e-12) << seed;
    // Cluster near (100, 50): x {100, 101, 99, 100, 99} -> 99.8; y {50, 49, 51, 50, 50} -> 50.
    EXPECT_NEAR(e.means()(hi, 0), 99.8, 1e-9) << seed;
    EXPECT_NEAR(e.means()(hi, 1), 50.0, 1e-9) << seed;
    EXPECT_NEAR(e.variances()(hi, 0), 0.56, 1e-6) << seed;
    EXPECT_NEAR(e.variances()(hi, 1), 0.4, 1e-6) << seed;
  }
}

TEST(InitializeTest, KMeansIsDeterministicPerSeed) {
  // Random points in one blob: the clustering depends on the seeding.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  FrameMatrix blob(200, 3);
  for (Eigen::Index i = 0; i < blob.size(); ++i) blob.data()[i] = normal(rng);
  const std::vector<ConstFramesView> x = {View(blob)};
  const auto a = KMeansGaussian(x, 5, {.seed = 11, .kmeans_iterations = 2});
  const auto b = KMeansGaussian(x, 5, {.seed = 11, .kmeans_iterations = 2});
  EXPECT_EQ(a.means(), b.means());
  EXPECT_EQ(a.variances(), b.variances());
  bool some_differ = false;
  for (uint64_t seed = 12; seed < 20 && !some_differ; ++seed) {
    const auto c = KMeansGaussian(x, 5, {.seed = seed, .kmeans_iterations = 2});
    some_differ = c.means() != a.means();
  }
  EXPECT_TRUE(some_differ) << "eight other seeds all gave the same clustering";
}

TEST(InitializeTest, KMeansVarianceFloorAndDuplicates) {
  // Three identical frames, two clusters: variances are floored, the empty
  // cluster (if any) takes its centre.
  FrameMatrix same(3, 1);
  same << 4, 4, 4;
  const std::vector<ConstFramesView> x = {View(same)};
  const auto e = KMeansGaussian(x, 2, {.variance_floor = 0.25});
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_DOUBLE_EQ(e.means()(i, 0), 4.0);
    EXPECT_DOUBLE_EQ(e.variances()(i, 0), 0.25);
  }
}

TEST(InitializeTest, KMeansErrors) {
  FrameMatrix two(3, 1);
  two << 1, std::numeric_limits<double>::quiet_NaN(), 2;
  const std::vector<ConstFramesView> x = {View(two)};
  EXPECT_EQ(InvalidArgumentMessage([&] { KMeansGaussian(x, 3); }),
            "2 complete frames for 3 states, expected at least as many");
  EXPECT_EQ(InvalidArgumentMessage([&] { KMeansGaussian(x, 0); }), "0 states, expected at least 1");
  EXPECT_EQ(InvalidArgumentMessage([] { KMeansGaussian({}, 1); }),
            "no sequences, expected at least one");
}

// --- FindOverflow (issue 15: values of 1e308 gave "mean (0, 0) is inf") ---

TEST(InitializeTest, FindOverflowNamesTheFirstValueThatOverflows) {
  FrameMatrix a(3, 2), b(2, 2);
  a << 1, 2, std::nan(""), 3, 4, 5;
  b << 6, 1.5e153, 7, 1.5e153;
  const std::vector<ConstFramesView> fine = {View(a)};
  EXPECT_FALSE(FindOverflow(fine).has_value());
  EXPECT_NO_THROW(CheckNoOverflow(fine));
  // 1.5e153 squared is 2.25e306: below DBL_MAX / 64 once, above it twice.
  const std::vector<ConstFramesView> x = {View(a), View(b)};
  const auto o = FindOverflow(x);
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->sequence, 1u);
  EXPECT_EQ(o->frame, 1);
  EXPECT_EQ(o->channel, 1);
  EXPECT_EQ(o->value, 1.5e153);
  EXPECT_THAT(InvalidArgumentMessage([&] { CheckNoOverflow(x); }),
              ::testing::HasSubstr("sequence 1, frame 1, channel 1: the sum of squares of the "
                                   "channel overflows at 1.5e+153"));
  FrameMatrix huge(1, 1);
  huge << -1e308;
  const std::vector<ConstFramesView> h = {View(huge)};
  EXPECT_EQ(FindOverflow(h)->value, -1e308);
}

}  // namespace
}  // namespace apprentice::train
