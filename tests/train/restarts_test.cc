// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/restarts.h"

#include <omp.h>

#include <vector>

#include "apprentice/models/online.h"
#include "test_util.h"

namespace apprentice::train {
namespace {

using models::CategoricalEmission;
using models::GaussianDiagEmission;
using models::GaussianMixtureDiagEmission;
using models::Hmm;
using models::StateChain;

// Three well-separated 2-D states, sampled (seeded) into `count` sequences.
struct Sampled {
  std::vector<FrameMatrix> data;
  std::vector<ConstFramesView> views;
};

Sampled ThreeStateData(int count, int64_t frames) {
  Hmm<GaussianDiagEmission> truth(
      StateChain(
          Eigen::Vector3d(0.4, 0.3, 0.3),
          (Eigen::Matrix3d() << 0.9, 0.05, 0.05, 0.05, 0.9, 0.05, 0.05, 0.05, 0.9).finished()),
      GaussianDiagEmission((Eigen::MatrixXd(3, 2) << -4, 0, 0, 4, 4, -4).finished(),
                           Eigen::MatrixXd::Ones(3, 2)));
  Sampled s;
  for (int k = 0; k < count; ++k) {
    s.data.push_back(models::Sample(truth, frames, 500 + static_cast<uint64_t>(k)).frames);
  }
  for (const auto& x : s.data) s.views.emplace_back(x.data(), x.rows(), x.cols());
  return s;
}

template <class E>
void ExpectSameChain(const Hmm<E>& a, const Hmm<E>& b) {
  EXPECT_EQ(a.chain().initial(), b.chain().initial());
  EXPECT_EQ(a.chain().transitions(), b.chain().transitions());
}

TEST(RestartSeedTest, RestartZeroIsTheSeedAndOthersAreSplitMix64) {
  EXPECT_EQ(RestartSeed(0, 0), 0u);
  EXPECT_EQ(RestartSeed(12345, 0), 12345u);
  // SplitMix64 seeded with 0 (Vigna, splitmix64.c) outputs 0xE220A8397B1DCDAF first
  // and 0x6E789E6AA1B965F4 second: the states γ and 2γ, as restarts 1 and 2 of seed 0.
  EXPECT_EQ(RestartSeed(0, 1), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(RestartSeed(0, 2), 0x6E789E6AA1B965F4ULL);
  // Neighbouring seeds give unrelated values.
  EXPECT_NE(RestartSeed(1, 1), RestartSeed(0, 1));
}

TEST(StartModelTest, RestartZeroIsTheClassicStart) {
  const Sampled s = ThreeStateData(4, 60);
  const std::span<const ConstFramesView> x(s.views);
  StartOptions ergodic;
  ergodic.init.seed = 9;
  const auto a = StartModel<GaussianDiagEmission>(x, 3, ergodic, 0);
  const GaussianDiagEmission k = KMeansGaussian(x, 3, ergodic.init);
  EXPECT_EQ(a.emission().means(), k.means());
  EXPECT_EQ(a.emission().variances(), k.variances());
  ExpectSameChain(a, Hmm<GaussianDiagEmission>(ErgodicChain(3), k));
  // Restart 1 uses k-means++ with RestartSeed(9, 1).
  EmissionInitOptions other = ergodic.init;
  other.seed = RestartSeed(9, 1);
  EXPECT_EQ(StartModel<GaussianDiagEmission>(x, 3, ergodic, 1).emission().means(),
            KMeansGaussian(x, 3, other).means());

  StartOptions lr{.topology = Topology::kLeftToRight, .max_jump = 2};
  const auto b = StartModel<GaussianDiagEmission>(x, 3, lr, 0);
  const GaussianDiagEmission u = UniformSegmentationGaussian(x, 3, lr.init);
  EXPECT_EQ(b.emission().means(), u.means());
  EXPECT_EQ(b.emission().variances(), u.variances());
  ExpectSameChain(b, Hmm<GaussianDiagEmission>(LeftToRightChain(3, 2), u));
}

TEST(StartModelTest, JitteredSegmentation) {
  const Sampled s = ThreeStateData(3, 50);
  const std::span<const ConstFramesView> x(s.views);
  StartOptions lr{.topology = Topology::kLeftToRight};
  // With no jitter, restart 1's segmentation (boundaries ⌈iT/n⌉) is the
  // uniform one (frame t to ⌊tn/T⌋): the same moments to the last bit.
  lr.jitter = 0.0;
  const auto u = StartModel<GaussianDiagEmission>(x, 4, lr, 0);
  const auto j0 = StartModel<GaussianDiagEmission>(x, 4, lr, 1);
  EXPECT_EQ(u.emission().means(), j0.emission().means());
  EXPECT_EQ(u.emission().variances(), j0.emission().variances());
  // With jitter the start moves, deterministically for a restart.
  lr.jitter = 0.25;
  const auto j1 = StartModel<GaussianDiagEmission>(x, 4, lr, 1);
  const auto j1b = StartModel<GaussianDiagEmission>(x, 4, lr, 1);
  const auto j2 = StartModel<GaussianDiagEmission>(x, 4, lr, 2);
  EXPECT_NE(u.emission().means(), j1.emission().means());
  EXPECT_EQ(j1.emission().means(), j1b.emission().means());
  EXPECT_NE(j1.emission().means(), j2.emission().means());
  // Jitter never empties a part: even 4 frames into 4 states works for every restart.
  FrameMatrix tiny(4, 1);
  tiny << 1, 2, 3, 4;
  const ConstFramesView t(tiny.data(), 4, 1);
  lr.jitter = 5.0;
  for (int r = 0; r < 5; ++r) {
    const auto m =
        StartModel<GaussianDiagEmission>(std::span<const ConstFramesView>(&t, 1), 4, lr, r);
    EXPECT_EQ(m.emission().means(), Eigen::MatrixXd(Eigen::Vector4d(1, 2, 3, 4))) << r;
  }
}

TEST(StartModelTest, CategoricalCountsPlusOne) {
  // 6 frames in 2 parts: {0, 0, 1} and {1, 2, 2}; add-one counts [3, 2, 1] / 6
  // and [1, 2, 3] / 6 (counted by hand).
  std::vector<int32_t> seq = {0, 0, 1, 1, 2, 2};
  const std::span<const int32_t> view(seq);
  const std::span<const std::span<const int32_t>> x(&view, 1);
  StartOptions lr{.topology = Topology::kLeftToRight};
  const auto m = StartModel<CategoricalEmission>(x, 2, lr, 0);
  Eigen::MatrixXd expected(2, 3);
  expected << 3, 2, 1, 1, 2, 3;
  expected /= 6.0;
  EXPECT_TRUE(m.emission().probabilities().isApprox(expected, 1e-15));
  EXPECT_EQ(m.chain().initial()(0), 1.0);
  // A declared alphabet larger than the data: unseen symbols get the one count.
  lr.symbols = 4;
  EXPECT_DOUBLE_EQ(StartModel<CategoricalEmission>(x, 2, lr, 0).emission().probabilities()(0, 3),
                   1.0 / 7.0);
  // Ergodic restarts ≥ 1 perturb the rows (still stochastic), restart 0 does not.
  StartOptions ergodic;
  const auto e0 = StartModel<CategoricalEmission>(x, 2, ergodic, 0);
  const auto e1 = StartModel<CategoricalEmission>(x, 2, ergodic, 1);
  EXPECT_TRUE(e0.emission().probabilities().isApprox(expected, 1e-15));
  EXPECT_FALSE(e1.emission().probabilities().isApprox(expected, 1e-3));
  EXPECT_NEAR(e1.emission().probabilities().row(1).sum(), 1.0, 1e-12);
  std::vector<int32_t> bad = {0, 5};
  lr.symbols = 3;
  const std::span<const int32_t> bad_view(bad);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                StartModel<CategoricalEmission>(
                    std::span<const std::span<const int32_t>>(&bad_view, 1), 2, lr, 0);
              }),
              ::testing::HasSubstr("frame 1 has symbol 5, expected [-1, 3)"));
}

TEST(StartModelTest, MixturePerStateKMeans) {
  // Left-to-right, 2 states, 2 components: state 0 = frames 0..5 ({0, 0.1, 0.2}
  // and {10, 10.1, 10.2}), state 1 = frames 6..11. Per state, k-means over its
  // own frames: exactly KMeansGaussian on those 6 frames with seed + state.
  FrameMatrix f(12, 1);
  f << 0, 0.1, 0.2, 10, 10.1, 10.2, 50, 50.1, 50.2, 60, 60.1, 60.2;
  const ConstFramesView v(f.data(), 12, 1);
  StartOptions lr{.topology = Topology::kLeftToRight, .components = 2};
  lr.init.seed = 4;
  const auto m =
      StartModel<GaussianMixtureDiagEmission>(std::span<const ConstFramesView>(&v, 1), 2, lr, 0);
  EXPECT_EQ(m.emission().weights(), Eigen::MatrixXd::Constant(2, 2, 0.5));
  for (Eigen::Index i = 0; i < 2; ++i) {
    const ConstFramesView part(f.data() + 6 * i, 6, 1);
    EmissionInitOptions init = lr.init;
    init.seed = 4 + static_cast<uint64_t>(i);
    const GaussianDiagEmission k =
        KMeansGaussian(std::span<const ConstFramesView>(&part, 1), 2, init);
    EXPECT_EQ(Eigen::MatrixXd(m.emission().means()[static_cast<size_t>(i)]), k.means()) << i;
    EXPECT_EQ(Eigen::MatrixXd(m.emission().variances()[static_cast<size_t>(i)]), k.variances());
  }
  // The two clusters of state 0 are found: means 0.1 and 10.1 in some order.
  const Eigen::VectorXd c0 = m.emission().means()[0].col(0);
  EXPECT_NEAR(c0.minCoeff(), 0.1, 1e-12);
  EXPECT_NEAR(c0.maxCoeff(), 10.1, 1e-12);
  lr.components = 7;
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                StartModel<GaussianMixtureDiagEmission>(std::span<const ConstFramesView>(&v, 1), 2,
                                                        lr, 0);
              }),
              ::testing::HasSubstr("state 0 receives 6 complete frames for 7 mixture components"));
}

TEST(FitWithRestartsTest, KeepsTheBestAndMatchesASingleFit) {
  const Sampled s = ThreeStateData(6, 80);
  const std::span<const ConstFramesView> x(s.views);
  RestartOptions o;
  o.restarts = 4;
  o.start.init.seed = 2;
  o.training.max_iterations = 30;
  const auto result = FitWithRestarts<GaussianDiagEmission>(x, 3, o);
  ASSERT_EQ(result.restarts.size(), 4u);
  for (const auto& r : result.restarts) {
    EXPECT_LE(r.final_log_likelihood, result.log_likelihood);
    EXPECT_EQ(r.seed, RestartSeed(2, r.restart));
    EXPECT_EQ(static_cast<int>(r.log_likelihoods.size()), r.updates + (r.converged ? 1 : 0));
  }
  // The winner is the first restart reaching the maximum.
  for (int r = 0; r < result.best_restart; ++r) {
    EXPECT_LT(result.restarts[static_cast<size_t>(r)].final_log_likelihood, result.log_likelihood);
  }
  // It is exactly what Baum–Welch makes from that restart's start, and its
  // final log-likelihood is that model's E-step value.
  const auto direct = BaumWelch(
      StartModel<GaussianDiagEmission>(x, 3, o.start, result.best_restart), x, o.training);
  EXPECT_EQ(direct.model.emission().means(), result.best.model.emission().means());
  EXPECT_EQ(direct.model.chain().transitions(), result.best.model.chain().transitions());
  EXPECT_EQ(Expectation(result.best.model, x).log_likelihood, result.log_likelihood);
  // One restart is the classic single fit.
  o.restarts = 1;
  const auto one = FitWithRestarts<GaussianDiagEmission>(x, 3, o);
  const auto classic =
      BaumWelch(Hmm<GaussianDiagEmission>(ErgodicChain(3), KMeansGaussian(x, 3, o.start.init)), x,
                o.training);
  EXPECT_EQ(one.best.model.emission().means(), classic.model.emission().means());
  EXPECT_EQ(one.best.log_likelihoods, classic.log_likelihoods);
  o.restarts = 0;
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { FitWithRestarts<GaussianDiagEmission>(x, 3, o); }),
              ::testing::HasSubstr("0 restarts, expected at least 1"));
}

TEST(FitWithRestartsTest, TiesGoToTheLowestRestart) {
  // A one-state model has a single optimum: every restart ends at the same
  // log-likelihood (the start is the data's moments), so restart 0 wins.
  const Sampled s = ThreeStateData(2, 40);
  RestartOptions o;
  o.restarts = 3;
  o.start.topology = Topology::kLeftToRight;
  const auto result =
      FitWithRestarts<GaussianDiagEmission>(std::span<const ConstFramesView>(s.views), 1, o);
  EXPECT_EQ(result.best_restart, 0);
  EXPECT_EQ(result.restarts[1].final_log_likelihood, result.restarts[0].final_log_likelihood);
}

TEST(FitWithRestartsTest, IdenticalForOneAndTwoThreads) {
  // 70 sequences > the E-step's 64 chunks, so chunks hold different counts.
  const Sampled s = ThreeStateData(70, 30);
  const std::span<const ConstFramesView> x(s.views);
  const int saved = omp_get_max_threads();
  for (Topology topology : {Topology::kErgodic, Topology::kLeftToRight}) {
    RestartOptions o;
    o.restarts = 2;
    o.start.topology = topology;
    o.start.components = 2;
    o.training.max_iterations = 4;
    omp_set_num_threads(1);
    const auto a = FitWithRestarts<GaussianMixtureDiagEmission>(x, 3, o);
    omp_set_num_threads(2);
    const auto b = FitWithRestarts<GaussianMixtureDiagEmission>(x, 3, o);
    EXPECT_EQ(a.best_restart, b.best_restart);
    EXPECT_EQ(a.log_likelihood, b.log_likelihood);
    ExpectSameChain(a.best.model, b.best.model);
    EXPECT_EQ(a.best.model.emission().weights(), b.best.model.emission().weights());
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(a.best.model.emission().means()[i], b.best.model.emission().means()[i]);
      EXPECT_EQ(a.best.model.emission().variances()[i], b.best.model.emission().variances()[i]);
    }
    for (size_t r = 0; r < 2; ++r) {
      EXPECT_EQ(a.restarts[r].log_likelihoods, b.restarts[r].log_likelihoods);
    }
  }
  omp_set_num_threads(saved);
}

TEST(FitWithRestartsTest, CategoricalRecoversTheGeneratingLikelihood) {
  // Symbols drawn from two sticky states with distinct symbol sets; the fitted
  // model explains the data at least as well as the generating one (EM from
  // several starts reaches the maximum-likelihood region).
  std::mt19937_64 rng(3);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<std::vector<int32_t>> data(8);
  for (auto& x : data) {
    int state = u() < 0.5 ? 0 : 1;
    for (int t = 0; t < 60; ++t) {
      if (u() < 0.1) state = 1 - state;
      x.push_back(static_cast<int32_t>(2 * state + (u() < 0.7 ? 0 : 1)));
    }
  }
  std::vector<std::span<const int32_t>> views(data.begin(), data.end());
  const std::span<const std::span<const int32_t>> x(views);
  Hmm<CategoricalEmission> truth(
      StateChain(Eigen::Vector2d(0.5, 0.5), (Eigen::Matrix2d() << 0.9, 0.1, 0.1, 0.9).finished()),
      CategoricalEmission((Eigen::MatrixXd(2, 4) << 0.7, 0.3, 0, 0, 0, 0, 0.7, 0.3).finished()));
  RestartOptions o;
  o.restarts = 3;
  o.training.max_iterations = 40;
  const auto fit = FitWithRestarts<CategoricalEmission>(x, 2, o);
  EXPECT_GE(fit.log_likelihood, Expectation(truth, x).log_likelihood);
}

}  // namespace
}  // namespace apprentice::train
