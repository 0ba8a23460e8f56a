// SPDX-License-Identifier: Apache-2.0
// The fixed-size kernels (chains of 2-32 states, src/models/forward_step.h,
// lanes.h) against the general ones: every N from 2 to 33 (33 runs the
// general dense code), forced-sparse kernels as the reference (their loops
// share nothing with the Lanes code), random dense and sparse chains with and
// without exits, emissions with a dynamic range wide enough to send frames to
// the log-domain fallback. Also the probability-space input (FrameLikelihoods)
// against the log-likelihood input, the streaming filter against the batch
// pass bit for bit, and the Gaussian emissions at every width of the lanes.
#include <cmath>
#include <random>

#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/online.h"
#include "random_chain.h"
#include "test_util.h"

namespace apprentice::models {
namespace {

using apprentice::testing::InvalidArgumentMessage;

// Log-likelihoods with, every `wide` frames, one state 800 nats above the
// rest (past exp's range: the fallback frames).
LogLikelihoodMatrix RandomLoglik(std::mt19937_64& rng, Eigen::Index frames, Eigen::Index n,
                                 int wide) {
  std::normal_distribution<double> normal(-25.0, 8.0);
  LogLikelihoodMatrix l(frames, n);
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index i = 0; i < n; ++i) l(t, i) = normal(rng);
    if (wide > 0 && t % wide == 3) l(t, t % n) += 800.0;
  }
  return l;
}

double Relative(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

// 19 sequences of standard normal frames, 1 to 40 frames long (lengths that
// are not a multiple of any group size), and views of them.
std::vector<FrameMatrix> NineteenFrameSequences(std::mt19937_64& rng, Eigen::Index d) {
  std::vector<FrameMatrix> frames;
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < 19; ++k) {
    frames.emplace_back(1 + k * 7 % 40, d);
    for (Eigen::Index i = 0; i < frames.back().size(); ++i) frames.back().data()[i] = normal(rng);
  }
  return frames;
}

std::vector<ConstFramesView> Views(const std::vector<FrameMatrix>& frames) {
  std::vector<ConstFramesView> views;
  for (const FrameMatrix& f : frames) views.emplace_back(f.data(), f.rows(), f.cols());
  return views;
}

TEST(FixedKernelTest, EveryStateCountEqualsTheGeneralKernels) {
  std::mt19937_64 rng(2026);
  int compared = 0, fallback_runs = 0;
  for (Eigen::Index n = 2; n <= 33; ++n) {
    for (int variant = 0; variant < 4; ++variant) {
      const bool with_exit = variant % 2 == 1;
      const double density = variant < 2 ? 1.0 : 0.3;
      const int wide = variant == 3 ? 7 : 0;
      std::mt19937_64 copy = rng;
      const StateChain fixed =
          RandomSparseChain(rng, n, density, with_exit, TransitionKernel::kDense);
      const StateChain general =
          RandomSparseChain(copy, n, density, with_exit, TransitionKernel::kSparse);
      ASSERT_TRUE(fixed.transitions() == general.transitions());
      ASSERT_EQ(fixed.lane_transitions().empty(), n > 32);
      const Eigen::Index frames = 1 + (n * 17 + variant * 29) % 90;
      const LogLikelihoodMatrix l = RandomLoglik(rng, frames, n, wide);
      const double ff = ForwardLogLikelihood(fixed, l), fg = ForwardLogLikelihood(general, l);
      const ViterbiPath vf = Viterbi(fixed, l), vg = Viterbi(general, l);
      EXPECT_EQ(vf.states, vg.states) << "n " << n << " variant " << variant;
      if (!std::isfinite(fg)) {
        EXPECT_EQ(ff, fg);
        continue;
      }
      EXPECT_LE(Relative(ff, fg), 1e-12) << "n " << n << " variant " << variant;
      EXPECT_LE(Relative(vf.log_probability, vg.log_probability), 1e-12);
      const Posteriors pf = ForwardBackward(fixed, l), pg = ForwardBackward(general, l);
      EXPECT_LE(Relative(pf.log_likelihood, pg.log_likelihood), 1e-12);
      EXPECT_LE(Relative(pf.log_likelihood, ff), 1e-12);
      EXPECT_LE((pf.gamma - pg.gamma).cwiseAbs().maxCoeff(), 1e-12) << "n " << n;
      const Eigen::MatrixXd xf = ExpectedTransitionMatrix(fixed, pf);
      const Eigen::MatrixXd xg = ExpectedTransitionMatrix(general, pg);
      EXPECT_LE((xf - xg).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, xg.cwiseAbs().maxCoeff()));
      EXPECT_LE(std::abs(pf.gamma.sum() - static_cast<double>(frames)), 1e-9);
      compared += 1;
      fallback_runs += wide > 0 && frames > 3 ? 1 : 0;
    }
  }
  EXPECT_GE(compared, 48);
  EXPECT_GE(fallback_runs, 8);
}

TEST(FixedKernelTest, LikelihoodsInProbabilitySpaceEqualTheirLogs) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Eigen::Index n : {3, 8, 15, 16, 20}) {
    const StateChain chain = RandomSparseChain(rng, n, 1.0, n % 2 == 0, TransitionKernel::kAuto);
    LogLikelihoodMatrix p(120, n);
    for (Eigen::Index t = 0; t < p.rows(); ++t) {
      for (Eigen::Index i = 0; i < n; ++i) {
        // Some frames far below the fast path's floor (1e-280 summed), some zeros.
        p(t, i) = t % 11 == 5 ? 1e-300 * u(rng) : (i == t % n && t % 5 == 0 ? 0.0 : u(rng));
      }
    }
    const LogLikelihoodMatrix l = p.array().log();
    const double linear = ForwardLogLikelihood(chain, FrameLikelihoods{p});
    EXPECT_LE(Relative(linear, ForwardLogLikelihood(chain, l)), 1e-12) << "n " << n;
    Posteriors a, b;
    ForwardBackwardWorkspace w1, w2;
    ForwardBackward(chain, FrameLikelihoods{p}, a, w1);
    ForwardBackward(chain, l, b, w2);
    EXPECT_LE(Relative(a.log_likelihood, b.log_likelihood), 1e-12);
    EXPECT_LE((a.gamma - b.gamma).cwiseAbs().maxCoeff(), 1e-12);
  }
  const StateChain chain = RandomSparseChain(rng, 4, 1.0, false, TransitionKernel::kAuto);
  LogLikelihoodMatrix bad = LogLikelihoodMatrix::Constant(3, 4, 0.5);
  bad(1, 2) = 1.5;
  EXPECT_THAT(InvalidArgumentMessage([&] { ForwardLogLikelihood(chain, FrameLikelihoods{bad}); }),
              ::testing::HasSubstr("likelihood (1, 2) is 1.5, expected a value in [0, 1]"));
}

TEST(FixedKernelTest, CategoricalHmmRunsOnProbabilitiesAndAgreesWithItsLogs) {
  // Hmm<CategoricalEmission> takes the probability-space path; the
  // log-likelihood matrix through the chain must give the same numbers.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  const Eigen::Index n = 8, m = 32;
  Eigen::MatrixXd b(n, m);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < m; ++k) b(i, k) = u(rng);
    b.row(i) /= b.row(i).sum();
  }
  const Hmm<CategoricalEmission> hmm(RandomSparseChain(rng, n, 1.0, false, TransitionKernel::kAuto),
                                     CategoricalEmission(b));
  std::uniform_int_distribution<int32_t> symbol(-1, static_cast<int32_t>(m) - 1);
  std::vector<int32_t> x(5000);
  for (auto& s : x) s = symbol(rng);
  const LogLikelihoodMatrix l = hmm.LogLikelihoods(x);
  EXPECT_LE(Relative(hmm.LogLikelihood(x), ForwardLogLikelihood(hmm.chain(), l)), 1e-12);
  const Posteriors p = hmm.Posterior(x);
  const Posteriors q = ForwardBackward(hmm.chain(), l);
  EXPECT_LE((p.gamma - q.gamma).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((p.expected_transitions - q.expected_transitions).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(FixedKernelTest, StreamingEqualsBatchBitForBitAtEveryStateCount) {
  std::mt19937_64 rng(8);
  for (Eigen::Index n = 2; n <= 33; ++n) {
    const StateChain chain = RandomSparseChain(rng, n, 1.0, false, TransitionKernel::kAuto);
    const LogLikelihoodMatrix l = RandomLoglik(rng, 400, n, n % 3 == 0 ? 9 : 0);
    ForwardFilter filter(chain);
    for (Eigen::Index t = 0; t < l.rows(); ++t) filter.Push(l.row(t).transpose());
    EXPECT_EQ(filter.log_likelihood(), ForwardLogLikelihood(chain, l)) << "n " << n;
    EXPECT_NEAR(filter.state_probabilities().sum(), 1.0, 1e-12);
  }
}

TEST(FixedKernelTest, GaussianEmissionsAtEveryLaneWidthMatchTheirDefinitions) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> var(0.2, 3.0);
  for (Eigen::Index n : {1, 7, 8, 9, 15, 16, 17, 33}) {
    const Eigen::Index d = 1 + n % 5;
    Eigen::MatrixXd mu(n, d), v(n, d);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index k = 0; k < d; ++k) {
        mu(i, k) = 3.0 * normal(rng);
        v(i, k) = var(rng);
      }
    }
    const GaussianDiagEmission e(mu, v);
    FrameMatrix x(9, d);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      for (Eigen::Index k = 0; k < d; ++k) x(t, k) = 3.0 * normal(rng);
    }
    LogLikelihoodMatrix l;
    e.LogLikelihood(ConstFramesView(x.data(), x.rows(), d), l);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      for (Eigen::Index i = 0; i < n; ++i) {
        double want = 0.0;  // Sigma_k log N(x_k; mu_ik, sigma^2_ik)
        for (Eigen::Index k = 0; k < d; ++k) {
          const double z = x(t, k) - mu(i, k);
          want += -0.5 * std::log(2.0 * M_PI * v(i, k)) - 0.5 * z * z / v(i, k);
        }
        EXPECT_NEAR(l(t, i), want, 1e-12 * std::max(1.0, std::abs(want))) << "n " << n;
      }
    }
  }
}

TEST(FixedKernelTest, GaussianStatisticsInTilesEqualTheFrameByFrameSumsBitForBit) {
  // The register tiles of GaussianDiagEmission::Accumulator::Add (states by 4
  // and 1, dimensions by 8 and a last 4; D = 3 and 6 run the frame-by-frame
  // loop) against the
  // definition's loop, exactly; a second sequence with a missing value takes
  // the per-dimension path, and the sums stay equal to the loop's after it.
  std::mt19937_64 rng(41);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Eigen::Index n : {1, 4, 5, 9}) {
    for (Eigen::Index d : {3, 4, 6, 8, 12, 16, 20, 24}) {
      const GaussianDiagEmission e(Eigen::MatrixXd::Zero(n, d), Eigen::MatrixXd::Ones(n, d));
      auto acc = e.MakeAccumulator();
      Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, d), s1 = w, s2 = w;
      for (int sequence = 0; sequence < 3; ++sequence) {
        FrameMatrix x(23, d);
        LogLikelihoodMatrix gamma(23, n);
        for (Eigen::Index t = 0; t < x.rows(); ++t) {
          for (Eigen::Index k = 0; k < d; ++k) x(t, k) = 4.0 * normal(rng);
          for (Eigen::Index i = 0; i < n; ++i) gamma(t, i) = t % 5 == i % 3 ? 0.0 : u(rng);
        }
        if (sequence == 1) x(3, d - 1) = std::nan("");
        acc.Add(ConstFramesView(x.data(), x.rows(), d), gamma);
        for (Eigen::Index t = 0; t < x.rows(); ++t) {
          for (Eigen::Index i = 0; i < n; ++i) {
            for (Eigen::Index k = 0; k < d; ++k) {
              if (std::isnan(x(t, k))) continue;
              const double g = gamma(t, i), gx = g * x(t, k);
              w(i, k) += g;
              s1(i, k) += gx;
              s2(i, k) += gx * x(t, k);
            }
          }
        }
      }
      const Eigen::MatrixXd* want[3] = {&w, &s1, &s2};
      int array = 0;
      acc.ForEachArray([&](const double* data, Eigen::Index size) {
        ASSERT_EQ(size, n * d);
        for (Eigen::Index i = 0; i < n; ++i) {
          for (Eigen::Index k = 0; k < d; ++k) {
            EXPECT_EQ(data[i * d + k], (*want[array])(i, k))
                << "array " << array << " n " << n << " d " << d << " (" << i << ", " << k << ")";
          }
        }
        array += 1;
      });
      EXPECT_EQ(array, 3);
    }
  }
}

TEST(FixedKernelTest, MixtureLogSumExpAndAZeroWeightComponentThatStaysZero) {
  // GaussianMixtureDiagEmission at N*K = 3 ... 34 against the definition
  // log Sigma_k w_ik N(x; mu_ik, sigma^2_ik); a component of weight 0 contributes
  // nothing, gets no responsibility and keeps weight 0 after the M-step.
  std::mt19937_64 rng(31);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (Eigen::Index n : {1, 3, 5, 11}) {
    const Eigen::Index k = 3, d = 4;
    Eigen::MatrixXd w(n, k);
    std::vector<GaussianMixtureDiagEmission::ComponentMatrix> mu, v;
    for (Eigen::Index i = 0; i < n; ++i) {
      w.row(i) << 0.5, 0.5, 0.0;  // The third component of every state is off.
      GaussianMixtureDiagEmission::ComponentMatrix m(k, d), s(k, d);
      for (Eigen::Index c = 0; c < k; ++c) {
        for (Eigen::Index j = 0; j < d; ++j) {
          m(c, j) = 2.0 * normal(rng);
          s(c, j) = 0.5 + std::abs(normal(rng));
        }
      }
      mu.push_back(m);
      v.push_back(s);
    }
    const GaussianMixtureDiagEmission e(w, mu, v);
    FrameMatrix x(50, d);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      for (Eigen::Index j = 0; j < d; ++j) x(t, j) = 2.0 * normal(rng);
    }
    x(7, 1) = std::nan("");  // One frame with a missing value: the marginal.
    const ConstFramesView view(x.data(), x.rows(), d);
    LogLikelihoodMatrix l;
    e.LogLikelihood(view, l);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      for (Eigen::Index i = 0; i < n; ++i) {
        double p = 0.0;
        for (Eigen::Index c = 0; c < k; ++c) {
          double log_n = 0.0;
          for (Eigen::Index j = 0; j < d; ++j) {
            if (std::isnan(x(t, j))) continue;
            const double z = x(t, j) - mu[i](c, j);
            log_n += -0.5 * std::log(2.0 * M_PI * v[i](c, j)) - 0.5 * z * z / v[i](c, j);
          }
          p += w(i, c) * std::exp(log_n);
        }
        EXPECT_NEAR(l(t, i), std::log(p), 1e-11 * std::max(1.0, std::abs(std::log(p))));
      }
    }
    auto acc = e.MakeAccumulator();
    LogLikelihoodMatrix gamma = LogLikelihoodMatrix::Constant(x.rows(), n, 1.0 / n);
    acc.Add(view, gamma);
    const GaussianMixtureDiagEmission next = e.Maximize(acc, EmissionTrainingOptions{});
    for (Eigen::Index i = 0; i < n; ++i) {
      EXPECT_EQ(next.weights()(i, 2), 0.0);
      EXPECT_NEAR(next.weights().row(i).sum(), 1.0, 1e-12);
    }
    EXPECT_NEAR(acc.state_weights().sum(), static_cast<double>(x.rows()), 1e-9);
  }
}

TEST(FixedKernelTest, PairsOfSequencesEqualOneAtATimeBitForBit) {
  // SequenceLogLikelihoods / ForwardLogLikelihoodPair run two recursions in
  // one loop; each must give exactly what it gives alone -- different lengths,
  // an impossible sequence, exits, fixed and general chains, log and
  // probability inputs.
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  for (Eigen::Index n : {2, 8, 15, 17, 30, 33}) {
    for (bool with_exit : {false, true}) {
      const StateChain chain = RandomSparseChain(rng, n, 0.6, with_exit, TransitionKernel::kAuto);
      Eigen::MatrixXd b(n, 6);
      for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index k = 0; k < 6; ++k) b(i, k) = u(rng);
        b.row(i) /= b.row(i).sum();
      }
      const Hmm<CategoricalEmission> hmm(chain, CategoricalEmission(b));
      std::vector<std::vector<int32_t>> data;
      std::uniform_int_distribution<int32_t> symbol(0, 5);
      for (int k = 0; k < 7; ++k) {
        data.emplace_back(static_cast<size_t>(1 + (k * 37 + n) % 90));
        for (auto& x : data.back()) x = symbol(rng);
      }
      std::vector<std::span<const int32_t>> seqs(data.begin(), data.end());
      const std::vector<double> all = hmm.SequenceLogLikelihoods(seqs);
      ASSERT_EQ(all.size(), seqs.size());
      for (size_t k = 0; k < seqs.size(); ++k) {
        EXPECT_EQ(all[k], hmm.LogLikelihood(seqs[k])) << "n " << n << " sequence " << k;
      }
      const LogLikelihoodMatrix l1 = RandomLoglik(rng, 33, n, 5), l2 = RandomLoglik(rng, 71, n, 0);
      const std::array<double, 2> pair = ForwardLogLikelihoodPair(chain, l1, l2);
      EXPECT_EQ(pair[0], ForwardLogLikelihood(chain, l1));
      EXPECT_EQ(pair[1], ForwardLogLikelihood(chain, l2));
      LogLikelihoodMatrix impossible = LogLikelihoodMatrix::Constant(9, n, -INFINITY);
      const std::array<double, 2> dead = ForwardLogLikelihoodPair(chain, impossible, l2);
      EXPECT_EQ(dead[0], -INFINITY);
      EXPECT_EQ(dead[1], ForwardLogLikelihood(chain, l2));
    }
  }
  const StateChain chain = RandomSparseChain(rng, 4, 1.0, false, TransitionKernel::kAuto);
  const LogLikelihoodMatrix ok = LogLikelihoodMatrix::Constant(3, 4, 0.5);
  LogLikelihoodMatrix bad = ok;
  bad(2, 1) = -0.5;
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { ForwardLogLikelihoodPair(chain, ok, bad, FrameValues::kLikelihoods); }),
              ::testing::HasSubstr("likelihood (2, 1) is -0.5, expected a value in [0, 1]"));
}

}  // namespace
}  // namespace apprentice::models

namespace apprentice::models {
namespace {

TEST(FixedKernelTest, EightSymbolSequencesPerVectorEqualOneAtATimeBitForBit) {
  // SymbolForwardLogLikelihoods runs eight sequences in the lanes of one
  // vector with the table looked up inside the pass; every sequence must get
  // exactly what LogLikelihood gives it alone, at every N: lengths that
  // differ (the lanes' tails), missing frames, a symbol of probability 1e-300
  // (frames below the fast path's floor: that lane's frame through Step's
  // fallback), one of 1e-140 (a lifted frame: the log domain), one of
  // probability 0 (an impossible sequence), exits, sparse rows; NaN marks what
  // the caller must score alone, including an empty sequence and a bad symbol.
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  int impossible = 0, handed_back = 0, scored = 0;
  for (Eigen::Index n = 2; n <= 33; ++n) {
    for (int variant = 0; variant < 2; ++variant) {
      const StateChain chain = RandomSparseChain(rng, n, variant == 0 ? 1.0 : 0.4, variant == 1,
                                                 TransitionKernel::kDense);
      const Eigen::Index m = 9;  // symbols 6, 7, 8: 1e-300, 1e-140, 0 in every state
      Eigen::MatrixXd b(n, m);
      for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index k = 0; k < 6; ++k) b(i, k) = u(rng);
        b(i, 6) = 1e-300 * u(rng);
        b(i, 7) = 1e-140 * u(rng);
        b(i, 8) = 0.0;
        b.row(i) /= b.row(i).sum();
      }
      const Hmm<CategoricalEmission> hmm(chain, CategoricalEmission(b));
      std::uniform_int_distribution<int32_t> common(-1, 5);
      std::vector<std::vector<int32_t>> data;
      for (int k = 0; k < 19; ++k) {
        data.emplace_back(static_cast<size_t>(1 + (k * 53 + n * 7) % 120));
        for (auto& x : data.back()) x = common(rng);
        const size_t at = data.back().size() / 2;
        if (k % 5 == 1) data.back()[at] = 6;
        if (k % 7 == 2) data.back()[at] = 7;
        if (k == 10) data.back()[at] = 8;
      }
      data.push_back({0, 1, 12});  // a symbol outside [-1, 9)
      data.emplace_back();         // empty
      std::vector<std::span<const int32_t>> seqs(data.begin(), data.end());
      std::vector<double> lanes(seqs.size());
      SymbolForwardLogLikelihoods(chain, b, seqs, lanes.data());
      for (size_t k = 0; k + 2 < seqs.size(); ++k) {
        const double alone = hmm.LogLikelihood(seqs[k]);
        if (std::isnan(lanes[k])) {
          handed_back += 1;
        } else {
          EXPECT_EQ(lanes[k], alone) << "n " << n << " variant " << variant << " sequence " << k;
          scored += 1;
        }
        impossible += alone == -INFINITY ? 1 : 0;
      }
      EXPECT_TRUE(std::isnan(lanes[seqs.size() - 2]));
      EXPECT_TRUE(std::isnan(lanes[seqs.size() - 1]));
      if (n > 16) {
        EXPECT_TRUE(std::isnan(lanes[0]));  // past two Lanes: all handed back (pairs)
      }
      const std::vector<std::span<const int32_t>> good(seqs.begin(), seqs.end() - 2);
      const std::vector<double> all = hmm.SequenceLogLikelihoods(good);
      for (size_t k = 0; k < good.size(); ++k) {
        EXPECT_EQ(all[k], hmm.LogLikelihood(good[k])) << "n " << n << " sequence " << k;
      }
      EXPECT_THAT(InvalidArgumentMessage([&] { hmm.SequenceLogLikelihoods(seqs); }),
                  ::testing::HasSubstr("frame 2 has symbol 12, expected a symbol in [0, 9)"));
    }
  }
  EXPECT_GE(impossible, 64);
  EXPECT_GE(handed_back, 64 + 2 * 19 * 2);
  EXPECT_GE(scored, 15 * 2 * 10);
}

TEST(FixedKernelTest, SymbolSequencesDecodedTogetherEqualOneAtATime) {
  // SymbolViterbi runs four sequences through one loop (the last few alone)
  // with the log table looked up inside it; every path and score must be
  // Decode's: every N, lengths that differ, counts that are not a multiple
  // of four, missing frames, a symbol of probability 0 (no path through it),
  // exits, sparse rows; NaN for the general kernels, an empty sequence and a
  // bad symbol, which DecodeSequences then decodes alone.
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  int compared = 0, no_path = 0;
  for (Eigen::Index n = 2; n <= 33; ++n) {
    for (int variant = 0; variant < 2; ++variant) {
      const StateChain chain = RandomSparseChain(rng, n, variant == 0 ? 1.0 : 0.4, variant == 1,
                                                 TransitionKernel::kDense);
      const Eigen::Index m = 7;  // symbol 6 has probability 0 in every state
      Eigen::MatrixXd b(n, m);
      for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index k = 0; k < 6; ++k) b(i, k) = u(rng);
        b(i, 6) = 0.0;
        b.row(i) /= b.row(i).sum();
      }
      const Hmm<CategoricalEmission> hmm(chain, CategoricalEmission(b));
      std::uniform_int_distribution<int32_t> common(-1, 5);
      std::vector<std::vector<int32_t>> data;
      const int count = 5 + static_cast<int>(n % 7);
      for (int k = 0; k < count; ++k) {
        data.emplace_back(static_cast<size_t>(1 + (k * 41 + n * 5) % 110));
        for (auto& x : data.back()) x = common(rng);
        if (k == 3) data.back()[data.back().size() / 2] = 6;
      }
      data.push_back({0, 9, 1});  // a symbol outside [-1, 7)
      data.emplace_back();        // empty
      std::vector<std::span<const int32_t>> seqs(data.begin(), data.end());
      std::vector<ViterbiPath> together(seqs.size());
      SymbolViterbi(chain, hmm.emission().log_probabilities_by_symbol(), seqs, together.data());
      for (size_t k = 0; k < seqs.size(); ++k) {
        if (k + 2 >= seqs.size() || n > 32) {
          EXPECT_TRUE(std::isnan(together[k].log_probability)) << "n " << n << " sequence " << k;
          continue;
        }
        const ViterbiPath alone = hmm.Decode(seqs[k]);
        EXPECT_EQ(together[k].log_probability, alone.log_probability) << "n " << n << " " << k;
        EXPECT_EQ(together[k].states, alone.states) << "n " << n << " sequence " << k;
        compared += 1;
        no_path += alone.log_probability == -INFINITY ? 1 : 0;
      }
      const std::span<const std::span<const int32_t>> good(seqs.data(), seqs.size() - 2);
      const std::vector<ViterbiPath> decoded = hmm.DecodeSequences(good);
      for (size_t k = 0; k < good.size(); ++k) {
        const ViterbiPath alone = hmm.Decode(good[k]);
        EXPECT_EQ(decoded[k].log_probability, alone.log_probability);
        EXPECT_EQ(decoded[k].states, alone.states) << "n " << n << " sequence " << k;
      }
      EXPECT_THAT(InvalidArgumentMessage([&] { hmm.DecodeSequences(seqs); }),
                  ::testing::HasSubstr("frame 1 has symbol 9, expected a symbol in [0, 7)"));
    }
  }
  EXPECT_GE(compared, 31 * 2 * 5);
  EXPECT_GE(no_path, 62);
}

TEST(FixedKernelTest, MatricesDecodedTogetherEqualOneAtATime) {
  // ViterbiGroup runs four (up to 16 states) or two matrices through one
  // loop, frame by frame, reading rows in place but for the last few (which
  // would run past a matrix whose N does not fill whole lanes): every path
  // and score must be Viterbi's alone, at every N, for lengths that differ
  // (1 frame, fewer frames than the copied tail), group sizes that are not a
  // multiple of the kernel's, -inf entries (a frame no state explains: no
  // path), exits, sparse rows, the general kernels past 32 states; and a
  // workspace reused across groups of other lengths changes nothing.
  std::mt19937_64 rng(4242);
  int compared = 0, no_path = 0;
  ViterbiWorkspace workspace;
  for (Eigen::Index n = 2; n <= 34; ++n) {
    for (int variant = 0; variant < 2; ++variant) {
      const StateChain chain = RandomSparseChain(rng, n, variant == 0 ? 1.0 : 0.4, variant == 1,
                                                 TransitionKernel::kDense);
      std::vector<LogLikelihoodMatrix> logs;
      for (int q = 0; q < 11; ++q) {
        logs.push_back(RandomLoglik(rng, 1 + (q * 37 + n * 5) % 90, n, q % 3 == 0 ? 5 : 0));
      }
      logs[2].row(logs[2].rows() / 2).setConstant(-INFINITY);
      logs[7].col(0).setConstant(-INFINITY);
      std::vector<const LogLikelihoodMatrix*> group;
      for (const LogLikelihoodMatrix& m : logs) group.push_back(&m);
      for (size_t size : {size_t{11}, size_t{4}, size_t{3}, size_t{1}}) {
        std::vector<ViterbiPath> together(size);
        ViterbiGroup(chain, std::span(group.data(), size), together.data(), workspace);
        for (size_t q = 0; q < size; ++q) {
          const ViterbiPath alone = Viterbi(chain, *group[q]);
          EXPECT_EQ(together[q].log_probability, alone.log_probability)
              << "n " << n << " variant " << variant << " sequence " << q << " of " << size;
          EXPECT_EQ(together[q].states, alone.states)
              << "n " << n << " variant " << variant << " sequence " << q << " of " << size;
          compared += 1;
          no_path += alone.log_probability == -INFINITY ? 1 : 0;
        }
      }
    }
  }
  EXPECT_GE(compared, 33 * 2 * 19);
  EXPECT_GE(no_path, 33 * 2 * 3);
  // Bad input is refused before any path is decoded, as Viterbi refuses it.
  const StateChain chain = RandomSparseChain(rng, 5, 1.0, false, TransitionKernel::kDense);
  const LogLikelihoodMatrix good = RandomLoglik(rng, 9, 5, 0), empty(0, 5), narrow(4, 3);
  for (const LogLikelihoodMatrix* bad : {&empty, &narrow}) {
    const LogLikelihoodMatrix* pair[2] = {&good, bad};
    ViterbiPath out[2];
    EXPECT_THROW(ViterbiGroup(chain, std::span(pair, 2), out, workspace), InvalidArgument);
    EXPECT_TRUE(out[0].states.empty());
  }
  // A Gaussian HMM decodes through the groups (DecodeSequences, with and
  // without a kept workspace): the same as Decode on each.
  const Eigen::Index d = 3;
  for (Eigen::Index states : {Eigen::Index{5}, Eigen::Index{15}, Eigen::Index{30}}) {
    const GaussianDiagEmission emission(Eigen::MatrixXd::Random(states, d),
                                        Eigen::MatrixXd::Constant(states, d, 0.7));
    const Hmm<GaussianDiagEmission> hmm(
        RandomSparseChain(rng, states, 1.0, false, TransitionKernel::kAuto), emission);
    const std::vector<FrameMatrix> frames = NineteenFrameSequences(rng, d);
    const std::vector<ConstFramesView> views = Views(frames);
    Hmm<GaussianDiagEmission>::DecodeWorkspace kept;
    for (int pass = 0; pass < 2; ++pass) {
      const std::vector<ViterbiPath> all =
          pass == 0 ? hmm.DecodeSequences(views) : hmm.DecodeSequences(views, kept);
      for (size_t k = 0; k < views.size(); ++k) {
        const ViterbiPath alone = hmm.Decode(views[k]);
        EXPECT_EQ(all[k].log_probability, alone.log_probability) << states << " " << k;
        EXPECT_EQ(all[k].states, alone.states) << states << " " << k;
      }
    }
  }
}

TEST(FixedKernelTest, EightMatricesPerVectorEqualOneAtATimeBitForBit) {
  // ForwardLogLikelihoodGroup runs eight matrices in the lanes of one
  // vector: each must give exactly ForwardLogLikelihood's value, at every N,
  // for log-likelihoods (frames 800 nats apart: Step's fallback in a lane)
  // and likelihoods (some far below the floor, some zero), lengths that
  // differ, exits, an impossible sequence; smaller groups go in pairs.
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Eigen::Index n = 2; n <= 33; ++n) {
    for (int variant = 0; variant < 2; ++variant) {
      const StateChain chain = RandomSparseChain(rng, n, variant == 0 ? 1.0 : 0.5, variant == 1,
                                                 TransitionKernel::kDense);
      std::vector<LogLikelihoodMatrix> logs, probabilities;
      for (int q = 0; q < 8; ++q) {
        logs.push_back(RandomLoglik(rng, 1 + (q * 31 + n * 3) % 70, n, q % 3 == 0 ? 5 : 0));
        LogLikelihoodMatrix p(1 + (q * 17 + n) % 60, n);
        for (Eigen::Index t = 0; t < p.rows(); ++t) {
          for (Eigen::Index i = 0; i < n; ++i) {
            p(t, i) = t % 13 == 4 ? 1e-300 * u(rng) : (i == t % n && t % 4 == 0 ? 0.0 : u(rng));
          }
        }
        probabilities.push_back(p);
      }
      logs[5] = LogLikelihoodMatrix::Constant(7, n, -INFINITY);
      for (const auto* set : {&logs, &probabilities}) {
        const bool linear = set == &probabilities;
        std::vector<const LogLikelihoodMatrix*> group;
        for (const LogLikelihoodMatrix& m : *set) group.push_back(&m);
        for (size_t size : {size_t{8}, size_t{5}}) {
          double out[8];
          ForwardLogLikelihoodGroup(
              chain, std::span(group.data(), size),
              linear ? FrameValues::kLikelihoods : FrameValues::kLogLikelihoods, out);
          for (size_t q = 0; q < size; ++q) {
            const double alone = linear ? ForwardLogLikelihood(chain, FrameLikelihoods{*group[q]})
                                        : ForwardLogLikelihood(chain, *group[q]);
            EXPECT_EQ(out[q], alone) << "n " << n << " variant " << variant << " linear " << linear
                                     << " sequence " << q << " of " << size;
          }
        }
      }
    }
  }
  // A Gaussian HMM scores through the groups: the same as one at a time.
  const Eigen::Index n = 5, d = 3;
  const GaussianDiagEmission emission(Eigen::MatrixXd::Random(n, d),
                                      Eigen::MatrixXd::Constant(n, d, 0.7));
  const Hmm<GaussianDiagEmission> hmm(
      RandomSparseChain(rng, n, 1.0, false, TransitionKernel::kAuto), emission);
  const std::vector<FrameMatrix> frames = NineteenFrameSequences(rng, d);
  const std::vector<ConstFramesView> views = Views(frames);
  const std::vector<double> all = hmm.SequenceLogLikelihoods(views);
  for (size_t k = 0; k < views.size(); ++k) EXPECT_EQ(all[k], hmm.LogLikelihood(views[k])) << k;
}

}  // namespace
}  // namespace apprentice::models
