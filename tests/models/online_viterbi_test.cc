// SPDX-License-Identifier: Apache-2.0
// Streaming Viterbi against batch Viterbi: fixed-lag decisions with a lag of
// at least the stream's length are the batch path exactly; shorter lags decide
// frame t - lag by the best path of the prefix; the windowed decoder is batch
// Viterbi on its window with its prior.
#include "apprentice/models/online_viterbi.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "random_chain.h"
#include "test_util.h"

namespace apprentice::models {
namespace {

using apprentice::testing::InvalidArgumentMessage;

// Left to right: stay with `stay`, else the next state; the last state stays.
StateChain LeftToRight(Eigen::Index n, double stay) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i + 1 < n; ++i) {
    a(i, i) = stay;
    a(i, i + 1) = 1.0 - stay;
  }
  a(n - 1, n - 1) = 1.0;
  return StateChain(Eigen::VectorXd::Unit(n, 0), a);
}

// Normal log-likelihoods; with `levels` > 0 rounded to that many integers, so
// that equal scores (ties) are common.
LogLikelihoodMatrix Frames(std::mt19937_64& rng, Eigen::Index frames, Eigen::Index n,
                           int levels = 0) {
  std::normal_distribution<double> normal(-20.0, 5.0);
  std::uniform_int_distribution<int> level(0, levels > 0 ? levels - 1 : 0);
  LogLikelihoodMatrix l(frames, n);
  for (double& v : l.reshaped()) v = levels > 0 ? -static_cast<double>(level(rng)) : normal(rng);
  return l;
}

// The chains of the tests: ergodic (fixed-size N = 4, general dense N = 20),
// left to right (dense N = 5, sparse N = 40), ergodic with uniform rows (ties).
std::vector<StateChain> Chains(std::mt19937_64& rng) {
  std::vector<StateChain> out;
  out.push_back(RandomSparseChain(rng, 4, 1.0, false, TransitionKernel::kAuto));
  out.push_back(RandomSparseChain(rng, 20, 1.0, false, TransitionKernel::kAuto));
  out.push_back(LeftToRight(5, 0.8));
  out.push_back(LeftToRight(40, 0.7));
  out.push_back(
      StateChain(Eigen::VectorXd::Constant(3, 1.0 / 3), Eigen::MatrixXd::Constant(3, 3, 1.0 / 3)));
  return out;
}

std::vector<int32_t> RunFixedLag(const StateChain& chain, const LogLikelihoodMatrix& l,
                                 int64_t lag) {
  FixedLagViterbi decoder(chain, lag);
  std::vector<int32_t> path;
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    if (const auto s = decoder.Push(l.row(t).transpose())) path.push_back(*s);
  }
  const std::vector<int32_t> tail = decoder.Finish();
  path.insert(path.end(), tail.begin(), tail.end());
  return path;
}

TEST(FixedLagViterbiTest, EqualsBatchViterbiWhenTheLagCoversTheStream) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    std::mt19937_64 rng(seed);
    const std::vector<StateChain> chains = Chains(rng);
    for (size_t c = 0; c < chains.size(); ++c) {
      const StateChain& chain = chains[c];
      EXPECT_EQ(chain.uses_sparse_kernels(), c == 3);
      for (const Eigen::Index frames : {1, 2, 50, 500}) {
        const LogLikelihoodMatrix l = Frames(rng, frames, chain.num_states(), c == 4 ? 2 : 0);
        const ViterbiPath batch = Viterbi(chain, l);
        ASSERT_EQ(batch.states.size(), static_cast<size_t>(frames));
        for (const int64_t lag :
             {static_cast<int64_t>(frames), frames + int64_t{7}, int64_t{1} << 40}) {
          SCOPED_TRACE("seed " + std::to_string(seed) + " chain " + std::to_string(c) + " frames " +
                       std::to_string(frames) + " lag " + std::to_string(lag));
          FixedLagViterbi decoder(chain, lag);
          for (Eigen::Index t = 0; t < frames; ++t)
            EXPECT_FALSE(decoder.Push(l.row(t).transpose()));
          // The same sums in the same order: bit-identical score and path.
          EXPECT_EQ(decoder.log_probability(), batch.log_probability);
          EXPECT_EQ(decoder.Finish(), batch.states);
          EXPECT_EQ(decoder.frames(), 0);  // Finish resets.
        }
      }
    }
  }
}

TEST(FixedLagViterbiTest, AppliesExitProbabilitiesAtTheEnd) {
  std::mt19937_64 rng(11);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const StateChain chain = RandomSparseChain(rng, 6, 0.5, true, TransitionKernel::kAuto);
    const LogLikelihoodMatrix l = Frames(rng, 30, 6);
    const ViterbiPath batch = Viterbi(chain, l);
    if (batch.states.empty()) {
      FixedLagViterbi decoder(chain, 30);
      for (Eigen::Index t = 0; t < l.rows(); ++t) decoder.Push(l.row(t).transpose());
      EXPECT_THAT(InvalidArgumentMessage([&] { decoder.Finish(); }),
                  ::testing::HasSubstr("no path ends at frame 29"));
      continue;
    }
    EXPECT_EQ(RunFixedLag(chain, l, 30), batch.states);
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

TEST(FixedLagViterbiTest, ShortLagsDecideByTheBestPathOfThePrefix) {
  std::mt19937_64 rng(4);
  const std::vector<StateChain> chains = Chains(rng);
  for (size_t c = 0; c < chains.size(); ++c) {
    const StateChain& chain = chains[c];
    const LogLikelihoodMatrix l = Frames(rng, 120, chain.num_states(), c == 4 ? 2 : 0);
    for (const int64_t lag : {0, 1, 5, 90}) {
      SCOPED_TRACE("chain " + std::to_string(c) + " lag " + std::to_string(lag));
      FixedLagViterbi decoder(chain, lag);
      std::vector<int32_t> decided;
      for (Eigen::Index t = 0; t < l.rows(); ++t) {
        const auto s = decoder.Push(l.row(t).transpose());
        ASSERT_EQ(s.has_value(), t >= lag);
        if (!s) continue;
        decided.push_back(*s);
        // Frame t - lag of batch Viterbi on frames 0..t.
        if (t % 7 == 0 || t + 1 == l.rows()) {
          EXPECT_EQ(*s, Viterbi(chain, l.topRows(t + 1)).states[static_cast<size_t>(t - lag)]);
        }
        EXPECT_LE(decoder.buffered_frames(), lag);
      }
      // Finish completes the stream: decided frames then the batch tail.
      const std::vector<int32_t> tail = decoder.Finish();
      ASSERT_EQ(decided.size() + tail.size(), static_cast<size_t>(l.rows()));
      const std::vector<int32_t> batch = Viterbi(chain, l).states;
      EXPECT_TRUE(
          std::equal(tail.begin(), tail.end(), batch.end() - static_cast<long>(tail.size())));
    }
  }
}

TEST(FixedLagViterbiTest, LongStreamsStayFiniteInBoundedMemory) {
  std::mt19937_64 rng(6);
  const StateChain chain = RandomSparseChain(rng, 4, 1.0, false, TransitionKernel::kAuto);
  const LogLikelihoodMatrix l = Frames(rng, 100000, 4);
  FixedLagViterbi decoder(chain, 90);
  int64_t decisions = 0;
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    const auto s = decoder.Push(l.row(t).transpose());
    if (s) {
      ASSERT_GE(*s, 0);
      ASSERT_LT(*s, 4);
      ++decisions;
    }
    ASSERT_LE(decoder.buffered_frames(), 90);
  }
  EXPECT_EQ(decisions, 100000 - 90);
  EXPECT_EQ(decoder.buffered_frames(), 90);  // The ring never grows past the lag.
  // About -20 nats a frame: far below exp's range, finite in logs.
  EXPECT_TRUE(std::isfinite(decoder.log_probability()));
  EXPECT_LT(decoder.log_probability(), -1e6);
  EXPECT_EQ(decoder.Finish().size(), 90u);
  // A lag covering the whole stream is the batch path there too.
  EXPECT_EQ(RunFixedLag(chain, l, 100000), Viterbi(chain, l).states);
}

TEST(FixedLagViterbiTest, RefusesBadOptionsAndFramesAndStaysUsable) {
  std::mt19937_64 rng(8);
  const StateChain chain = LeftToRight(5, 0.8);
  EXPECT_THAT(InvalidArgumentMessage([&] { FixedLagViterbi(chain, -1); }),
              ::testing::HasSubstr("lag -1, expected ≥ 0"));
  FixedLagViterbi decoder(chain, 100);
  EXPECT_THAT(InvalidArgumentMessage([&] { decoder.Finish(); }),
              ::testing::HasSubstr("no frame to decode"));
  EXPECT_THAT(InvalidArgumentMessage([&] { decoder.Push(Eigen::VectorXd::Zero(3)); }),
              ::testing::HasSubstr("frame has 3 log-likelihoods, expected 5"));
  const LogLikelihoodMatrix l = Frames(rng, 40, 5);
  for (Eigen::Index t = 0; t < 20; ++t) decoder.Push(l.row(t).transpose());
  Eigen::VectorXd bad = l.row(20).transpose();
  bad(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(InvalidArgumentMessage([&] { decoder.Push(bad); }),
              ::testing::HasSubstr("frame 20, state 2: log-likelihood nan"));
  const Eigen::VectorXd impossible =
      Eigen::VectorXd::Constant(5, -std::numeric_limits<double>::infinity());
  EXPECT_THAT(InvalidArgumentMessage([&] { decoder.Push(impossible); }),
              ::testing::HasSubstr("frame 20 has probability 0 under the model"));
  EXPECT_EQ(decoder.frames(), 20);
  for (Eigen::Index t = 20; t < 40; ++t) decoder.Push(l.row(t).transpose());
  EXPECT_EQ(decoder.Finish(), Viterbi(chain, l).states);
}

TEST(WindowedViterbiTest, IsBatchViterbiOnTheWindowWithTheFilteredPrior) {
  std::mt19937_64 rng(9);
  const std::vector<StateChain> chains = Chains(rng);
  for (size_t c = 0; c < chains.size(); ++c) {
    const StateChain& chain = chains[c];
    const Eigen::Index n = chain.num_states();
    const LogLikelihoodMatrix l = Frames(rng, 250, n, c == 4 ? 2 : 0);
    WindowedViterbi decoder(chain, 90);
    ForwardFilter filter(chain);  // Frames before the window.
    for (Eigen::Index t = 0; t < l.rows(); ++t) {
      SCOPED_TRACE("chain " + std::to_string(c) + " frame " + std::to_string(t));
      const ViterbiPath& path = decoder.Push(l.row(t).transpose());
      const Eigen::Index start = std::max<Eigen::Index>(0, t - 89);
      ASSERT_EQ(decoder.window_start(), start);
      ASSERT_EQ(path.states.size(), static_cast<size_t>(t - start + 1));
      EXPECT_EQ(decoder.state(), path.states.back());
      if (start > 0) filter.Push(l.row(start - 1).transpose());
      // The prior: the filter's one-step prediction (the initial distribution at first).
      Eigen::VectorXd prior = chain.initial();
      if (start > 0) {
        prior = chain.transitions().transpose() * filter.state_probabilities();
        prior /= prior.sum();
      }
      EXPECT_LT((decoder.prior() - prior).cwiseAbs().maxCoeff(), 1e-12);
      if (t % 10 != 0 && t + 1 != l.rows()) continue;
      const StateChain window_chain(decoder.prior(), chain.transitions());
      const ViterbiPath batch = Viterbi(window_chain, l.middleRows(start, t - start + 1));
      EXPECT_EQ(path.states, batch.states);
      EXPECT_EQ(path.log_probability, batch.log_probability);
      if (start == 0) {
        EXPECT_EQ(path.states, Viterbi(chain, l.topRows(t + 1)).states);
      }
    }
  }
}

// The windowed decoder's definition, rebuilt for every frame: a chain with
// the decoder's prior and a fresh fixed-lag decoder over the window's frames.
ViterbiPath RebuiltWindow(const StateChain& chain, const Eigen::VectorXd& prior,
                          const LogLikelihoodMatrix& l, Eigen::Index start, Eigen::Index t) {
  const StateChain window_chain(prior, chain.transitions(), std::nullopt, chain.kernel());
  FixedLagViterbi decoder(window_chain, t - start + 1);
  for (Eigen::Index k = start; k <= t; ++k) decoder.Push(l.row(k).transpose());
  ViterbiPath path;
  path.log_probability = decoder.log_probability();
  path.states = decoder.Finish();
  return path;
}

TEST(WindowedViterbiTest, EveryFrameIsTheRebuiltWindowBitForBitAndCopiesGoOnAlike) {
  // Before the window slides one decoder is pushed frame by frame (O(N^2) a
  // frame); it must give what rebuilding the window's run gives, at every
  // frame, and a copy taken mid-prefix must go on as the original.
  std::mt19937_64 rng(21);
  size_t c = 0;
  for (const StateChain& chain : Chains(rng)) {
    const LogLikelihoodMatrix l = Frames(rng, 70, chain.num_states(), c++ == 4 ? 2 : 0);
    WindowedViterbi decoder(chain, 25);
    std::optional<WindowedViterbi> copy;
    for (Eigen::Index t = 0; t < l.rows(); ++t) {
      SCOPED_TRACE("chain " + std::to_string(c - 1) + " frame " + std::to_string(t));
      const Eigen::VectorXd prior_before = decoder.prior();
      const ViterbiPath path = decoder.Push(l.row(t).transpose());
      const Eigen::Index start = std::max<Eigen::Index>(0, t - 24);
      const ViterbiPath rebuilt = RebuiltWindow(chain, decoder.prior(), l, start, t);
      EXPECT_EQ(path.states, rebuilt.states);
      EXPECT_EQ(path.log_probability, rebuilt.log_probability);
      if (start == 0) {
        EXPECT_EQ(decoder.prior(), prior_before);
      }
      if (copy) {
        const ViterbiPath& other = copy->Push(l.row(t).transpose());
        EXPECT_EQ(other.states, path.states);
        EXPECT_EQ(other.log_probability, path.log_probability);
      }
      if (t == 10) copy.emplace(decoder);
    }
    decoder.Reset();
    EXPECT_EQ(decoder.Push(l.row(0).transpose()).states,
              RebuiltWindow(chain, chain.initial(), l, 0, 0).states);
  }
}

TEST(FixedLagViterbiTest, BestPathIsFinishWithoutTheReset) {
  std::mt19937_64 rng(22);
  const StateChain chain = LeftToRight(5, 0.8);
  const LogLikelihoodMatrix l = Frames(rng, 30, 5);
  FixedLagViterbi decoder(chain, 40);
  EXPECT_THAT(InvalidArgumentMessage([&] { (void)decoder.BestPath(); }),
              ::testing::HasSubstr("no frame to decode"));
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    decoder.Push(l.row(t).transpose());
    EXPECT_EQ(decoder.BestPath(), Viterbi(chain, l.topRows(t + 1)).states);
    EXPECT_EQ(decoder.frames(), t + 1);
  }
  const std::vector<int32_t> path = decoder.BestPath();
  EXPECT_EQ(decoder.Finish(), path);
}

TEST(WindowedViterbiTest, RefusesBadOptionsAndFrames) {
  const StateChain chain = LeftToRight(3, 0.5);
  EXPECT_THAT(InvalidArgumentMessage([&] { WindowedViterbi(chain, 0); }),
              ::testing::HasSubstr("window 0, expected ≥ 1"));
  WindowedViterbi decoder(chain, 2);
  EXPECT_TRUE(decoder.path().states.empty());
  EXPECT_THAT(InvalidArgumentMessage([&] { decoder.Push(Eigen::VectorXd::Zero(4)); }),
              ::testing::HasSubstr("frame has 4 log-likelihoods, expected 3"));
  decoder.Push(Eigen::Vector3d(0.0, -1.0, -1.0));
  // Only state 0 can start; a frame that only state 2 explains is two steps away.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_THAT(InvalidArgumentMessage([&] { decoder.Push(Eigen::Vector3d(-kInf, -kInf, 0.0)); }),
              ::testing::HasSubstr("has probability 0 under the model"));
  EXPECT_EQ(decoder.frames(), 1);
  decoder.Push(Eigen::Vector3d(-kInf, 0.0, -kInf));
  decoder.Push(Eigen::Vector3d(-kInf, -kInf, 0.0));
  EXPECT_EQ(decoder.path().states, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(decoder.window_start(), 1);
  EXPECT_EQ(decoder.state(), 2);
}

}  // namespace
}  // namespace apprentice::models
