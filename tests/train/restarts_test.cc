// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/restarts.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <type_traits>
#include <vector>

#include "apprentice/models/online.h"
#include "apprentice/train/distributed_start.h"
#include "apprentice/train/sharding.h"
#include "test_util.h"
#include "thread_communicator.h"

namespace apprentice::train {
namespace {

using models::CategoricalEmission;
using models::ClassifierPosteriorEmission;
using models::ConstSymbolsView;
using models::GaussianDiagEmission;
using models::GaussianMixtureDiagEmission;
using models::Hmm;
using models::ProductCategoricalEmission;
using models::StateChain;
using models::SymbolMatrix;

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
  // and 0x6E789E6AA1B965F4 second: the states gamma and 2gamma, as restarts 1 and 2 of seed 0.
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
  // With no jitter, restart 1's segmentation (boundaries ceil(iT/n)) is the
  // uniform one (frame t to floor(tn/T)): the same moments to the last bit.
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
  // Ergodic restarts >= 1 perturb the rows (still stochastic), restart 0 does not.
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
  // It is exactly what Baum-Welch makes from that restart's start, and its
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

// --- product-categorical and classifier-posterior starts and fits ---------------

// Three sticky ergodic states observed through two channels (3 and 2 symbols),
// every probability >= 0.05 so that each is estimable from a few thousand frames.
Hmm<ProductCategoricalEmission> ProductTruth() {
  return Hmm<ProductCategoricalEmission>(
      StateChain(
          Eigen::Vector3d(0.4, 0.3, 0.3),
          (Eigen::Matrix3d() << 0.9, 0.05, 0.05, 0.05, 0.9, 0.05, 0.05, 0.05, 0.9).finished()),
      ProductCategoricalEmission(
          {(Eigen::MatrixXd(3, 3) << 0.8, 0.1, 0.1, 0.1, 0.8, 0.1, 0.1, 0.1, 0.8).finished(),
           (Eigen::MatrixXd(3, 2) << 0.9, 0.1, 0.5, 0.5, 0.1, 0.9).finished()}));
}

struct SampledSymbols {
  std::vector<SymbolMatrix> data;
  std::vector<ConstSymbolsView> views;
};

// Sequence k drawn with seed `seed` + k; the sampled frames hold the symbols as numbers.
SampledSymbols SampleProduct(const Hmm<ProductCategoricalEmission>& truth, int count,
                             int64_t frames, uint64_t seed) {
  SampledSymbols s;
  for (int k = 0; k < count; ++k) {
    s.data.push_back(
        models::Sample(truth, frames, seed + static_cast<uint64_t>(k)).frames.cast<int32_t>());
  }
  for (const auto& x : s.data) s.views.emplace_back(x.data(), x.rows(), x.cols());
  return s;
}

// Column c of every sequence as its own categorical sequences.
struct Column {
  std::vector<std::vector<int32_t>> data;
  std::vector<std::span<const int32_t>> views;
};

Column ColumnOf(const SampledSymbols& s, Eigen::Index c) {
  Column out;
  for (const auto& x : s.data) {
    std::vector<int32_t> v(static_cast<size_t>(x.rows()));
    for (Eigen::Index t = 0; t < x.rows(); ++t) v[static_cast<size_t>(t)] = x(t, c);
    out.data.push_back(std::move(v));
  }
  for (const auto& v : out.data) out.views.emplace_back(v);
  return out;
}

// A valid start: stochastic rows, and no zero probability (EM keeps zeros).
void ExpectValidRows(const Eigen::MatrixXd& p, const std::string& what) {
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    EXPECT_NEAR(p.row(i).sum(), 1.0, 1e-12) << what << " row " << i;
  }
  EXPECT_GT(p.minCoeff(), 0.0) << what;
}

// The state permutation (fitted state of true state i = perm[i]) with the
// smallest largest emission difference, and that difference.
template <class Probabilities>
std::pair<std::vector<int>, double> BestPermutation(const Probabilities& truth,
                                                    const Probabilities& fitted, Eigen::Index n) {
  std::vector<int> perm(static_cast<size_t>(n)), best;
  std::iota(perm.begin(), perm.end(), 0);
  double best_error = std::numeric_limits<double>::infinity();
  do {
    double error = 0.0;
    for (size_t c = 0; c < truth.size(); ++c) {
      for (Eigen::Index i = 0; i < n; ++i) {
        error = std::max(
            error,
            (truth[c].row(i) - fitted[c].row(perm[static_cast<size_t>(i)])).cwiseAbs().maxCoeff());
      }
    }
    if (error < best_error) best_error = error, best = perm;
  } while (std::next_permutation(perm.begin(), perm.end()));
  return {best, best_error};
}

TEST(StartModelTest, ProductIsTheCategoricalStartPerChannel) {
  const SampledSymbols s = SampleProduct(ProductTruth(), 4, 40, 70);
  const std::span<const ConstSymbolsView> x(s.views);
  const Column c0 = ColumnOf(s, 0), c1 = ColumnOf(s, 1);
  for (Topology topology : {Topology::kErgodic, Topology::kLeftToRight}) {
    StartOptions o{.topology = topology};
    o.init.seed = 11;
    std::vector<Eigen::MatrixXd> previous;
    for (int r = 0; r < 3; ++r) {
      const auto m = StartModel<ProductCategoricalEmission>(x, 3, o, r);
      const auto& p = m.emission().probabilities();
      ASSERT_EQ(p.size(), 2u);
      // Symbols per channel from the data: 3 and 2.
      EXPECT_EQ(p[0].cols(), 3);
      EXPECT_EQ(p[1].cols(), 2);
      ExpectValidRows(p[0], "channel 0");
      ExpectValidRows(p[1], "channel 1");
      // Channel c is bit for bit the categorical start of column c alone.
      const auto a = StartModel<CategoricalEmission>(
          std::span<const std::span<const int32_t>>(c0.views), 3, o, r);
      const auto b = StartModel<CategoricalEmission>(
          std::span<const std::span<const int32_t>>(c1.views), 3, o, r);
      EXPECT_EQ(p[0], a.emission().probabilities()) << r;
      EXPECT_EQ(p[1], b.emission().probabilities()) << r;
      EXPECT_EQ(m.chain().initial(), a.chain().initial());
      EXPECT_EQ(m.chain().transitions(), a.chain().transitions());
      // Deterministic per restart, and restarts >= 1 move the start.
      EXPECT_EQ(StartModel<ProductCategoricalEmission>(x, 3, o, r).emission().probabilities(), p);
      if (r > 0) {
        EXPECT_NE(p[0], previous[0]) << r;
      }
      previous = p;
    }
  }
  // Declared symbol counts: per channel, or `symbols` for all; unseen symbols keep the one count.
  StartOptions o{.topology = Topology::kLeftToRight};
  o.channel_symbols = {4, 0};
  auto m = StartModel<ProductCategoricalEmission>(x, 2, o, 0);
  EXPECT_EQ(m.emission().num_symbols(0), 4);
  EXPECT_EQ(m.emission().num_symbols(1), 2);
  EXPECT_GT(m.emission().probabilities()[0](0, 3), 0.0);
  o.channel_symbols.clear();
  o.symbols = 5;
  m = StartModel<ProductCategoricalEmission>(x, 2, o, 0);
  EXPECT_EQ(m.emission().num_symbols(0), 5);
  EXPECT_EQ(m.emission().num_symbols(1), 5);
  o.symbols = 0;
  o.channel_symbols = {3};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { StartModel<ProductCategoricalEmission>(x, 2, o, 0); }),
              ::testing::HasSubstr("1 channel symbol counts, expected 2 (one per channel)"));
  // Errors name the channel.
  o.channel_symbols = {3, 1};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { StartModel<ProductCategoricalEmission>(x, 2, o, 0); }),
              ::testing::HasSubstr("channel 1 has symbol 1, expected [-1, 1)"));
  SymbolMatrix missing = SymbolMatrix::Constant(3, 2, -1);
  missing(1, 0) = 2;
  SymbolMatrix three = SymbolMatrix::Zero(3, 3);
  const std::vector<ConstSymbolsView> mixed = {ConstSymbolsView(missing.data(), 3, 2),
                                               ConstSymbolsView(three.data(), 3, 3)};
  o.channel_symbols.clear();
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                StartModel<ProductCategoricalEmission>(std::span<const ConstSymbolsView>(mixed), 2,
                                                       o, 0);
              }),
              ::testing::HasSubstr("sequence 1 has 3 channels, expected 2"));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                StartModel<ProductCategoricalEmission>(
                    std::span<const ConstSymbolsView>(mixed.data(), 1), 2, o, 0);
              }),
              ::testing::HasSubstr("no observed symbol in channel 1, expected at least one"));
}

TEST(StartModelTest, ClassifierPosteriorIsATrainableCategoricalStart) {
  std::vector<int32_t> seq = {0, 0, 1, 1, 2, 2, 3, -1};
  const std::span<const int32_t> view(seq);
  const std::span<const std::span<const int32_t>> x(&view, 1);
  for (Topology topology : {Topology::kErgodic, Topology::kLeftToRight}) {
    const StartOptions o{.topology = topology};
    for (int r = 0; r < 3; ++r) {
      const auto m = StartModel<ClassifierPosteriorEmission>(x, 2, o, r);
      // N states x C classes, trainable (a fixed start would never learn).
      EXPECT_EQ(m.emission().num_states(), 2);
      EXPECT_EQ(m.emission().num_classes(), 4);
      EXPECT_TRUE(m.emission().trainable());
      ExpectValidRows(m.emission().confusion(), "confusion");
      EXPECT_EQ(m.emission().confusion(),
                StartModel<CategoricalEmission>(x, 2, o, r).emission().probabilities());
    }
  }
}

TEST(FitWithRestartsTest, ProductCategoricalRecoversTheGeneratingModel) {
  const Hmm<ProductCategoricalEmission> truth = ProductTruth();
  const SampledSymbols s = SampleProduct(truth, 20, 200, 900);
  const std::span<const ConstSymbolsView> x(s.views);
  RestartOptions o;
  o.restarts = 4;
  o.start.init.seed = 5;
  o.training.max_iterations = 300;
  const auto fit = FitWithRestarts<ProductCategoricalEmission>(x, 3, o);
  ASSERT_EQ(fit.restarts.size(), 4u);
  // Maximum likelihood explains the sample at least as well as the truth.
  EXPECT_GE(fit.log_likelihood, Expectation(truth, x).log_likelihood);
  // Up to a permutation of the states, every emission probability within 0.05
  // and every transition within 0.03 of the truth (4000 frames: an emission
  // probability's standard error is below 0.015 per state; seeds 900..919 give
  // 0.026 and 0.012).
  const auto& e = fit.best.model.emission();
  const auto [perm, error] =
      BestPermutation(truth.emission().probabilities(), e.probabilities(), 3);
  EXPECT_LT(error, 0.05);
  for (Eigen::Index i = 0; i < 3; ++i) {
    for (Eigen::Index j = 0; j < 3; ++j) {
      EXPECT_NEAR(fit.best.model.chain().transitions()(perm[static_cast<size_t>(i)],
                                                       perm[static_cast<size_t>(j)]),
                  truth.chain().transitions()(i, j), 0.03)
          << i << " → " << j;
    }
  }
  // The whole run is reproducible.
  const auto again = FitWithRestarts<ProductCategoricalEmission>(x, 3, o);
  EXPECT_EQ(again.log_likelihood, fit.log_likelihood);
  EXPECT_EQ(again.best.model.emission().probabilities(), e.probabilities());
}

TEST(FitWithRestartsTest, ClassifierPosteriorLearnsTheConfusion) {
  // Seed 001 section 3.2: a left-to-right action (approach, rotate, remove) seen
  // through a frame classifier that is right about 80 % of the time. The
  // labels are drawn from the categorical HMM with B = the confusion (the
  // same generative model; classifier-posterior has no sampler).
  Eigen::MatrixXd confusion(3, 4);
  confusion << 0.8, 0.1, 0.05, 0.05, 0.05, 0.85, 0.05, 0.05, 0.05, 0.05, 0.8, 0.1;
  const StateChain chain(Eigen::Vector3d(1, 0, 0),
                         (Eigen::Matrix3d() << 0.95, 0.05, 0, 0, 0.95, 0.05, 0, 0, 1).finished());
  const Hmm<CategoricalEmission> truth(chain, CategoricalEmission(confusion));
  std::vector<std::vector<int32_t>> data;
  for (uint64_t k = 0; k < 30; ++k) {
    const FrameMatrix f = models::Sample(truth, 90, 40 + k).frames;
    std::vector<int32_t> v(static_cast<size_t>(f.rows()));
    for (Eigen::Index t = 0; t < f.rows(); ++t)
      v[static_cast<size_t>(t)] = static_cast<int>(f(t, 0));
    data.push_back(std::move(v));
  }
  std::vector<std::span<const int32_t>> views(data.begin(), data.end());
  const std::span<const std::span<const int32_t>> x(views);
  RestartOptions o;
  o.restarts = 3;
  o.start.topology = Topology::kLeftToRight;
  o.training.max_iterations = 200;
  const auto fit = FitWithRestarts<ClassifierPosteriorEmission>(x, 3, o);
  const auto& e = fit.best.model.emission();
  ASSERT_TRUE(e.trainable());
  // Left-to-right fixes the state order: the learned confusion is the true one
  // within 0.05 (2700 frames, about 600 in each of the first two states; seeds
  // 40..69 give 0.022), so clearly diagonal.
  EXPECT_LT((e.confusion() - confusion).cwiseAbs().maxCoeff(), 0.05) << e.confusion();
  for (Eigen::Index i = 0; i < 3; ++i) {
    Eigen::Index argmax = 0;
    e.confusion().row(i).maxCoeff(&argmax);
    EXPECT_EQ(argmax, i);
    EXPECT_GT(e.confusion()(i, i), 0.7);
  }
  // It moved away from its start (the segmentation's counts).
  const auto start = StartModel<ClassifierPosteriorEmission>(x, 3, o.start, fit.best_restart);
  EXPECT_GT((e.confusion() - start.emission().confusion()).cwiseAbs().maxCoeff(), 0.05);
}

// Sequences of this rank's chunks, the others empty placeholders of the
// same width (what a sharded read gives a rank).
template <class View>
std::vector<View> Sharded(const std::vector<View>& all, const Communicator& c) {
  const Shard shard = ShardOf(all.size(), c.rank(), c.size());
  std::vector<View> mine;
  for (size_t k = 0; k < all.size(); ++k) {
    const bool held = k >= shard.begin && k < shard.end;
    if constexpr (std::is_same_v<View, std::span<const int32_t>>) {
      mine.push_back(held ? all[k] : View());
    } else {
      mine.push_back(held ? all[k] : View(nullptr, 0, all[k].cols()));
    }
  }
  return mine;
}

// A distributed start (train/distributed_start.h) on sharded input --
// each rank holding only its chunks' sequences, the others empty placeholders
// -- is the same bits as the one-process start, for 1 to 5 ranks: k-means++
// (ergodic), the uniform and the jittered segmentation (left-right restarts
// 0 and 1), with a missing value, and the overflow check.
TEST(RestartsTest, DistributedStartsOnShardedInputAreTheOneProcessStart) {
  Sampled s = ThreeStateData(7, 40);
  s.data[3](5, 1) = std::numeric_limits<double>::quiet_NaN();
  s.data[6](7, 0) = 1e200;  // Overflows (only) for the overflow check.
  std::vector<ConstFramesView> clean = s.views;
  clean.pop_back();
  for (const bool ergodic : {true, false}) {
    for (const int restart : {0, 1}) {
      StartOptions o;
      o.topology = ergodic ? Topology::kErgodic : Topology::kLeftToRight;
      o.init.seed = 17;
      const auto alone = StartModel<GaussianDiagEmission>(clean, 3, o, restart).emission();
      for (int ranks = 1; ranks <= 5; ++ranks) {
        const auto starts = OnRanks<std::vector<double>>(ranks, [&](Communicator& c) {
          const auto e =
              StartModel<GaussianDiagEmission>(Sharded(clean, c), 3, o, restart, &c).emission();
          std::vector<double> out(e.means().data(), e.means().data() + e.means().size());
          out.insert(out.end(), e.variances().data(), e.variances().data() + e.variances().size());
          return out;
        });
        for (const auto& start : starts) {
          ASSERT_EQ(start.size(), 12u);
          for (Eigen::Index i = 0; i < 6; ++i) {
            EXPECT_EQ(start[static_cast<size_t>(i)], alone.means().data()[i])
                << ergodic << restart << ranks;
            EXPECT_EQ(start[static_cast<size_t>(6 + i)], alone.variances().data()[i])
                << ergodic << restart << ranks;
          }
        }
      }
    }
  }
  for (int ranks = 1; ranks <= 4; ++ranks) {
    const auto found = OnRanks<std::vector<int64_t>>(ranks, [&](Communicator& c) {
      const auto o = FindOverflow(s.views, &c);
      return o ? std::vector<int64_t>{static_cast<int64_t>(o->sequence), o->frame, o->channel}
               : std::vector<int64_t>{};
    });
    for (const auto& f : found) EXPECT_EQ(f, (std::vector<int64_t>{6, 7, 0})) << ranks;
  }
}

std::vector<double> Flat(const GaussianMixtureDiagEmission& e) {
  std::vector<double> out(e.weights().data(), e.weights().data() + e.weights().size());
  for (size_t i = 0; i < e.means().size(); ++i) {
    out.insert(out.end(), e.means()[i].data(), e.means()[i].data() + e.means()[i].size());
    out.insert(out.end(), e.variances()[i].data(),
               e.variances()[i].data() + e.variances()[i].size());
  }
  return out;
}

// The mixtures' per-state k-means on sharded input (70 sequences: 64 chunks,
// some of two sequences) is the same bits as one process, for 1 to 5 ranks,
// ergodic and left-right, restarts 0 and 1; and it is the former start --
// one running k-means over each state's frames in sequence order -- up to
// the order of the floating sums (well within 1e-11 relative).
TEST(RestartsTest, MixtureStartsOnShardedInputAreTheOneProcessStart) {
  Sampled s = ThreeStateData(70, 30);
  s.data[3](5, 1) = std::numeric_limits<double>::quiet_NaN();
  for (const bool ergodic : {true, false}) {
    for (const int restart : {0, 1}) {
      StartOptions o;
      o.topology = ergodic ? Topology::kErgodic : Topology::kLeftToRight;
      o.init.seed = 23;
      o.components = 2;
      const std::vector<double> alone =
          Flat(StartModel<GaussianMixtureDiagEmission>(s.views, 3, o, restart).emission());
      for (int ranks = 1; ranks <= 5; ++ranks) {
        const auto starts = OnRanks<std::vector<double>>(ranks, [&](Communicator& c) {
          return Flat(
              StartModel<GaussianMixtureDiagEmission>(Sharded(s.views, c), 3, o, restart, &c)
                  .emission());
        });
        for (const auto& start : starts) EXPECT_EQ(start, alone) << ergodic << restart << ranks;
      }
      if (ergodic || restart != 0) continue;
      // Left-right restart 0: state i holds frames [i T / 3, (i + 1) T / 3)
      // of every sequence (T = 30); one k-means over them in order.
      for (Eigen::Index i = 0; i < 3; ++i) {
        FrameMatrix frames(0, 2);
        for (const auto& x : s.views) {
          for (Eigen::Index t = i * 10; t < (i + 1) * 10; ++t) {
            if (std::isnan(x(t, 0)) || std::isnan(x(t, 1))) continue;
            frames.conservativeResize(frames.rows() + 1, 2);
            frames.row(frames.rows() - 1) = x.row(t);
          }
        }
        const ConstFramesView one(frames.data(), frames.rows(), 2);
        EmissionInitOptions init = o.init;
        init.seed = 23 + static_cast<uint64_t>(i);
        const GaussianDiagEmission k =
            KMeansGaussian(std::span<const ConstFramesView>(&one, 1), 2, init);
        const auto e = StartModel<GaussianMixtureDiagEmission>(s.views, 3, o, 0).emission();
        const Eigen::MatrixXd means = e.means()[static_cast<size_t>(i)];
        const Eigen::MatrixXd variances = e.variances()[static_cast<size_t>(i)];
        EXPECT_LT(((means - k.means()).array().abs() / k.means().array().abs()).maxCoeff(), 1e-11);
        EXPECT_LT(((variances - k.variances()).array().abs() / k.variances().array()).maxCoeff(),
                  1e-11);
      }
    }
  }
}

// The symbol kinds' counting start on sharded input is the one-process
// start bit for bit (counts are whole numbers), for 1 to 5 ranks, with the
// symbol count found in the data; a bad symbol is the lowest one's error on
// every rank.
TEST(RestartsTest, SymbolStartsOnShardedInputAreTheOneProcessStart) {
  std::vector<std::vector<int32_t>> symbols;
  std::vector<SymbolMatrix> matrices;
  for (int k = 0; k < 70; ++k) {
    std::vector<int32_t> x;
    SymbolMatrix m(12 + k % 5, 2);
    for (Eigen::Index t = 0; t < m.rows(); ++t) {
      // Symbols 0 to 4, a missing one (-1) in every third sequence.
      x.push_back(t == 4 && k % 3 == 0 ? -1 : static_cast<int32_t>((k * 7 + t * 3 + t * t) % 5));
      m(t, 0) = x.back();
      m(t, 1) = static_cast<int32_t>((k + t) % 3);
    }
    symbols.push_back(std::move(x));
    matrices.push_back(std::move(m));
  }
  std::vector<std::span<const int32_t>> views(symbols.begin(), symbols.end());
  std::vector<ConstSymbolsView> matrix_views;
  for (const auto& m : matrices) matrix_views.emplace_back(m.data(), m.rows(), m.cols());
  for (const bool ergodic : {true, false}) {
    for (const int restart : {0, 1}) {
      StartOptions o;
      o.topology = ergodic ? Topology::kErgodic : Topology::kLeftToRight;
      o.init.seed = 5;
      const Eigen::MatrixXd alone =
          StartModel<CategoricalEmission>(views, 3, o, restart).emission().probabilities();
      const auto product = StartModel<ProductCategoricalEmission>(matrix_views, 3, o, restart);
      for (int ranks = 1; ranks <= 5; ++ranks) {
        const auto starts = OnRanks<Eigen::MatrixXd>(ranks, [&](Communicator& c) {
          return StartModel<CategoricalEmission>(Sharded(views, c), 3, o, restart, &c)
              .emission()
              .probabilities();
        });
        for (const auto& start : starts) EXPECT_EQ(start, alone) << ergodic << restart << ranks;
        const auto channels = OnRanks<std::vector<Eigen::MatrixXd>>(ranks, [&](Communicator& c) {
          return StartModel<ProductCategoricalEmission>(Sharded(matrix_views, c), 3, o, restart, &c)
              .emission()
              .probabilities();
        });
        for (const auto& start : channels) {
          EXPECT_EQ(start, product.emission().probabilities()) << ergodic << restart << ranks;
        }
      }
    }
  }
  symbols[40][2] = 9;  // Outside the 5 symbols, as is the later one.
  symbols[61][3] = 7;
  StartOptions o;
  o.topology = Topology::kLeftToRight;
  o.symbols = 5;
  const std::string alone = apprentice::testing::InvalidArgumentMessage(
      [&] { StartModel<CategoricalEmission>(views, 3, o, 0); });
  EXPECT_THAT(alone, ::testing::HasSubstr("sequence 40 frame 2 has symbol 9, expected [-1, 5)"));
  for (int ranks = 2; ranks <= 4; ++ranks) {
    const auto messages = OnRanks<std::string>(ranks, [&](Communicator& c) {
      return apprentice::testing::InvalidArgumentMessage(
          [&] { StartModel<CategoricalEmission>(Sharded(views, c), 3, o, 0, &c); });
    });
    for (const auto& m : messages) EXPECT_EQ(m, alone) << ranks;
  }
}

}  // namespace
}  // namespace apprentice::train
