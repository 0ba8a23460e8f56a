// SPDX-License-Identifier: Apache-2.0
// The recursions against brute force: on tiny models every state path is
// enumerated and likelihood, posteriors, expected transitions and the Viterbi
// path are computed by definition (p(x, s) = pi_{s0} Pi A_{s_{t-1} s_t} Pi b_{s_t}(x_t)
// [* exit_{s_{T-1}}]), then compared with the recursions to 1e-12 relative.
#include "apprentice/models/hmm.h"

#include <array>
#include <cmath>
#include <random>

#include "apprentice/models/emissions.h"
#include "random_chain.h"
#include "test_util.h"
#include "two_branches.h"

namespace apprentice::models {
namespace {

using apprentice::testing::InvalidArgumentMessage;

struct BruteForce {
  double log_likelihood;
  LogLikelihoodMatrix gamma;
  Eigen::MatrixXd xi;
  double best_log;
  std::vector<int32_t> best_path;
};

BruteForce Enumerate(const StateChain& chain, const LogLikelihoodMatrix& l) {
  const Eigen::Index n = chain.num_states(), frames = l.rows();
  BruteForce b{0, LogLikelihoodMatrix::Zero(frames, n), Eigen::MatrixXd::Zero(n, n), -INFINITY, {}};
  std::vector<int32_t> s(static_cast<size_t>(frames), 0);
  double total = 0;
  for (;;) {
    double p = chain.initial()(s[0]) * std::exp(l(0, s[0]));
    for (Eigen::Index t = 1; t < frames; ++t) {
      p *= chain.transitions()(s[t - 1], s[t]) * std::exp(l(t, s[t]));
    }
    if (chain.exit()) p *= (*chain.exit())(s.back());
    total += p;
    for (Eigen::Index t = 0; t < frames; ++t) b.gamma(t, s[t]) += p;
    for (Eigen::Index t = 1; t < frames; ++t) b.xi(s[t - 1], s[t]) += p;
    if (p > 0 && std::log(p) > b.best_log) {
      b.best_log = std::log(p);
      b.best_path = s;
    }
    Eigen::Index k = 0;  // Next path in lexicographic order.
    while (k < frames && ++s[k] == n) s[k++] = 0;
    if (k == frames) break;
  }
  b.log_likelihood = std::log(total);
  b.gamma /= total;
  b.xi /= total;
  return b;
}

Eigen::MatrixXd RandomStochastic(std::mt19937_64& rng, Eigen::Index rows, Eigen::Index cols,
                                 double zero_fraction) {
  std::uniform_real_distribution<double> u(0.05, 1.0);
  std::bernoulli_distribution zero(zero_fraction);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) m(r, c) = (c != r % cols && zero(rng)) ? 0.0 : u(rng);
    m.row(r) /= m.row(r).sum();
  }
  return m;
}

void ExpectRelative(double a, double b, double tol, const char* what) {
  EXPECT_LE(std::abs(a - b), tol * std::max(1.0, std::abs(b))) << what << ": " << a << " vs " << b;
}

class BruteForceTest : public ::testing::TestWithParam<int> {};

TEST_P(BruteForceTest, RecursionsEqualEnumeration) {
  std::mt19937_64 rng(1000 + static_cast<uint64_t>(GetParam()));
  std::normal_distribution<double> normal(0.0, 2.0);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index n = 1 + trial % 3;
    const Eigen::Index frames = 1 + (trial / 3) % 7;
    const bool with_exit = trial % 2 == 1;
    Eigen::MatrixXd a = RandomStochastic(rng, n, n + (with_exit ? 1 : 0), 0.3);
    std::optional<Eigen::VectorXd> exit;
    if (with_exit) exit = a.col(n);
    const Eigen::VectorXd initial = RandomStochastic(rng, 1, n, 0.2).row(0).transpose();
    LogLikelihoodMatrix l(frames, n);
    for (Eigen::Index t = 0; t < frames; ++t) {
      for (Eigen::Index i = 0; i < n; ++i) l(t, i) = normal(rng) - 3.0;
    }
    // Both kernels, forced, against the same enumeration.
    for (const TransitionKernel kernel : {TransitionKernel::kDense, TransitionKernel::kSparse}) {
      StateChain chain(initial, a.leftCols(n), exit, kernel);
      EXPECT_EQ(chain.uses_sparse_kernels(), kernel == TransitionKernel::kSparse);
      const BruteForce b = Enumerate(chain, l);
      if (!std::isfinite(b.log_likelihood)) continue;  // An impossible sequence: tested elsewhere.
      ExpectRelative(ForwardLogLikelihood(chain, l), b.log_likelihood, 1e-12, "forward");
      const Posteriors p = ForwardBackward(chain, l);
      ExpectRelative(p.log_likelihood, b.log_likelihood, 1e-12, "forward-backward");
      for (Eigen::Index t = 0; t < frames; ++t) {
        for (Eigen::Index i = 0; i < n; ++i)
          ExpectRelative(p.gamma(t, i), b.gamma(t, i), 1e-12, "gamma");
        EXPECT_NEAR(p.gamma.row(t).sum(), 1.0, 1e-12);
      }
      const Eigen::MatrixXd xi = ExpectedTransitionMatrix(chain, p);
      for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index j = 0; j < n; ++j) ExpectRelative(xi(i, j), b.xi(i, j), 1e-12, "xi");
      }
      const ViterbiPath v = Viterbi(chain, l);
      ExpectRelative(v.log_probability, b.best_log, 1e-12, "viterbi");
      EXPECT_EQ(v.states, b.best_path);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, BruteForceTest, ::testing::Range(0, 5));

TEST(SparseKernelTest, SparseEqualsDenseOnRandomSparseChains) {
  // The two kernels compute the same sums in different orders: equal to
  // rounding (1e-12 relative) -- likelihood, gamma, Sigmaxi -- and the same Viterbi path
  // (identical tie rule), with and without exits, through log-domain frames.
  std::mt19937_64 rng(77);
  std::normal_distribution<double> normal(-30.0, 15.0);
  int possible = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const Eigen::Index n = 5 + 7 * (trial % 6);
    const Eigen::Index frames = 1 + (trial * 13) % 60;
    const bool with_exit = trial % 2 == 0;
    const double density = trial % 3 == 0 ? 0.05 : 0.2;
    std::mt19937_64 copy = rng;
    const StateChain dense =
        RandomSparseChain(rng, n, density, with_exit, TransitionKernel::kDense);
    const StateChain sparse =
        RandomSparseChain(copy, n, density, with_exit, TransitionKernel::kSparse);
    ASSERT_TRUE(dense.transitions() == sparse.transitions());
    ASSERT_FALSE(dense.uses_sparse_kernels());
    ASSERT_TRUE(sparse.uses_sparse_kernels());
    LogLikelihoodMatrix l(frames, n);
    for (Eigen::Index t = 0; t < frames; ++t) {
      for (Eigen::Index i = 0; i < n; ++i) l(t, i) = normal(rng);
    }
    const double fd = ForwardLogLikelihood(dense, l), fs = ForwardLogLikelihood(sparse, l);
    if (!std::isfinite(fd)) {
      EXPECT_EQ(fs, fd);
      EXPECT_EQ(Viterbi(sparse, l).states, Viterbi(dense, l).states);
      continue;
    }
    ExpectRelative(fs, fd, 1e-12, "forward");
    possible += 1;
    const Posteriors pd = ForwardBackward(dense, l), ps = ForwardBackward(sparse, l);
    EXPECT_EQ(ps.expected_transitions.size(), 0);  // O(nnz) only.
    EXPECT_EQ(ps.expected_transition_values.size(), sparse.num_nonzero_transitions());
    ExpectRelative(ps.log_likelihood, pd.log_likelihood, 1e-12, "forward-backward");
    EXPECT_LE((ps.gamma - pd.gamma).cwiseAbs().maxCoeff(), 1e-12);
    const Eigen::MatrixXd xd = ExpectedTransitionMatrix(dense, pd);
    const Eigen::MatrixXd xs = ExpectedTransitionMatrix(sparse, ps);
    EXPECT_LE((xs - xd).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, xd.cwiseAbs().maxCoeff()));
    const ViterbiPath vd = Viterbi(dense, l), vs = Viterbi(sparse, l);
    ExpectRelative(vs.log_probability, vd.log_probability, 1e-12, "viterbi");
    EXPECT_EQ(vs.states, vd.states);
  }
  EXPECT_GE(possible, 16);  // Most random sequences are possible: the comparison ran.
}

TEST(SparseKernelTest, AutomaticRuleDependsOnTheStructureOnly) {
  // PrefersSparse: N >= 32 and nnz <= N^2/16.
  EXPECT_FALSE(StateChain::PrefersSparse(31, 31));
  EXPECT_TRUE(StateChain::PrefersSparse(32, 64));
  EXPECT_FALSE(StateChain::PrefersSparse(32, 65));
  // A 40-state left-to-right chain (stay or advance): 79 non-zeros, sparse.
  const Eigen::Index n = 40;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i + 1 < n; ++i) a(i, i) = a(i, i + 1) = 0.5;
  a(n - 1, n - 1) = 1.0;
  Eigen::VectorXd pi = Eigen::VectorXd::Zero(n);
  pi(0) = 1.0;
  const StateChain lr(pi, a);
  EXPECT_EQ(lr.num_nonzero_transitions(), 79);
  EXPECT_TRUE(lr.uses_sparse_kernels());
  EXPECT_EQ(lr.sparse_transitions().row_offsets.back(), 79);
  EXPECT_EQ(lr.sparse_transitions().col_offsets.back(), 79);
  // The same size, ergodic: dense.
  const StateChain ergodic(Eigen::VectorXd::Constant(n, 1.0 / n),
                           Eigen::MatrixXd::Constant(n, n, 1.0 / n));
  EXPECT_FALSE(ergodic.uses_sparse_kernels());
  EXPECT_TRUE(StateChain(pi, a, std::nullopt, TransitionKernel::kDense).uses_sparse_kernels() ==
              false);
  // Mismatched posteriors are rejected, not misread.
  Posteriors wrong;
  wrong.expected_transition_values = Eigen::VectorXd::Zero(3);
  EXPECT_THAT(InvalidArgumentMessage([&] { ExpectedTransitionMatrix(lr, wrong); }),
              ::testing::HasSubstr("3 expected transition values"));
}

TEST(HmmTest, MillionFramesWithTinyLikelihoodsDoNotUnderflow) {
  // Closed form: a left-to-right chain whose state 1 is never reached, so
  // log p(x) = Sigma_t L(t, 0) = -1000 * T exactly; the unreachable state's far
  // larger likelihood (-5) must not push the reachable one out of the sum.
  const Eigen::Index frames = 1'000'000;
  StateChain chain(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished());
  LogLikelihoodMatrix l(frames, 2);
  l.col(0).setConstant(-1000.0);
  l.col(1).setConstant(-5.0);
  EXPECT_DOUBLE_EQ(ForwardLogLikelihood(chain, l), -1000.0 * frames);
  const Posteriors p = ForwardBackward(chain, l);
  EXPECT_DOUBLE_EQ(p.log_likelihood, -1000.0 * frames);
  EXPECT_EQ(p.gamma(frames / 2, 0), 1.0);
  EXPECT_EQ(p.gamma(frames - 1, 1), 0.0);
  EXPECT_DOUBLE_EQ(p.expected_transitions(0, 0), frames - 1.0);
  const ViterbiPath v = Viterbi(chain, l);
  EXPECT_DOUBLE_EQ(v.log_probability, -1000.0 * frames);
  EXPECT_EQ(v.states[frames - 1], 0);
}

TEST(HmmTest, ErgodicLongSequenceMatchesSumOfFrameNormalisers) {
  // With identical emissions for all states the chain's mixing drops out:
  // log p(x) = Sigma_t L_t exactly (any stochastic A).
  const Eigen::Index frames = 200'000;
  StateChain chain(Eigen::Vector3d(0.2, 0.3, 0.5),
                   (Eigen::Matrix3d() << 0.8, 0.1, 0.1, 0.2, 0.7, 0.1, 0.3, 0.3, 0.4).finished());
  LogLikelihoodMatrix l(frames, 3);
  double expected = 0.0;
  for (Eigen::Index t = 0; t < frames; ++t) {
    l.row(t).setConstant(-700.0 - static_cast<double>(t % 7));
    expected += l(t, 0);
  }
  EXPECT_NEAR(ForwardLogLikelihood(chain, l), expected, 1e-9 * std::abs(expected));
}

TEST(HmmTest, ImpossibleSequences) {
  StateChain chain(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished(),
                   Eigen::Vector2d(0.0, 0.0));
  LogLikelihoodMatrix l = LogLikelihoodMatrix::Zero(3, 2);
  EXPECT_EQ(ForwardLogLikelihood(StateChain(Eigen::Vector2d(1.0, 0.0), Eigen::Matrix2d::Identity()),
                                 (LogLikelihoodMatrix(1, 2) << -INFINITY, 0.0).finished()),
            -INFINITY);
  // Rows of [A | exit] must sum to 1: an identity A plus zero exits is a valid chain that never
  // ends.
  EXPECT_EQ(ForwardLogLikelihood(chain, l), -INFINITY);
  EXPECT_THAT(InvalidArgumentMessage([&] { ForwardBackward(chain, l); }),
              ::testing::HasSubstr("probability 0"));
  EXPECT_EQ(Viterbi(chain, l).log_probability, -INFINITY);
}

// ---------------------------------------------------------------- dynamic range
//
// Emission log-likelihoods that differ by hundreds of nats between states (a
// Gaussian with a tiny variance, seed 000's demonstrator): the scaled pass's
// alpha^_t then spans more than a double's range, and a state it flushes to 0
// (or to a denormal) can be the one the future needs. Before the log-domain
// fallback this gave NaN posteriors (beta^ overflowed), a log-likelihood too
// low, or "probability 0" for a possible sequence.

// log(Sigma_k exp(v_k)), -inf for none.
double LogSum(const std::vector<double>& v) {
  double big = -INFINITY;
  for (double x : v) big = std::max(big, x);
  if (big == -INFINITY) return big;
  double sum = 0.0;
  for (double x : v) sum += std::exp(x - big);
  return big + std::log(sum);
}

// The posteriors by enumeration of every state path in the log domain (the
// brute force of Enumerate, which multiplies probabilities and so underflows here).
BruteForce EnumerateInLogs(const StateChain& chain, const LogLikelihoodMatrix& l) {
  const Eigen::Index n = chain.num_states(), frames = l.rows();
  std::vector<std::vector<int32_t>> paths;
  std::vector<double> logs;
  std::vector<int32_t> s(static_cast<size_t>(frames), 0);
  for (;;) {
    double lp = std::log(chain.initial()(s[0])) + l(0, s[0]);
    for (Eigen::Index t = 1; t < frames; ++t) {
      lp += std::log(chain.transitions()(s[t - 1], s[t])) + l(t, s[t]);
    }
    if (chain.exit()) lp += std::log((*chain.exit())(s.back()));
    paths.push_back(s);
    logs.push_back(lp);
    Eigen::Index k = 0;
    while (k < frames && ++s[k] == n) s[k++] = 0;
    if (k == frames) break;
  }
  BruteForce b{LogSum(logs),
               LogLikelihoodMatrix::Zero(frames, n),
               Eigen::MatrixXd::Zero(n, n),
               -INFINITY,
               {}};
  for (size_t k = 0; k < paths.size(); ++k) {
    const double p = std::exp(logs[k] - b.log_likelihood);
    for (Eigen::Index t = 0; t < frames; ++t) b.gamma(t, paths[k][t]) += p;
    for (Eigen::Index t = 1; t < frames; ++t) b.xi(paths[k][t - 1], paths[k][t]) += p;
  }
  return b;
}

// The same posteriors by the textbook recursions in the log domain, dense
// over all (i, j) with log 0 = -inf: a reference for long sequences.
BruteForce LogDomainReference(const StateChain& chain, const LogLikelihoodMatrix& l) {
  const Eigen::Index n = chain.num_states(), frames = l.rows();
  const Eigen::MatrixXd log_a = chain.transitions().array().log();
  Eigen::MatrixXd la(frames, n), lb(frames, n);
  std::vector<double> terms(static_cast<size_t>(n));
  for (Eigen::Index j = 0; j < n; ++j) la(0, j) = std::log(chain.initial()(j)) + l(0, j);
  for (Eigen::Index t = 1; t < frames; ++t) {
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = 0; i < n; ++i) terms[i] = la(t - 1, i) + log_a(i, j);
      la(t, j) = LogSum(terms) + l(t, j);
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    lb(frames - 1, i) = chain.exit() ? std::log((*chain.exit())(i)) : 0.0;
  }
  for (Eigen::Index t = frames - 2; t >= 0; --t) {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) terms[j] = log_a(i, j) + l(t + 1, j) + lb(t + 1, j);
      lb(t, i) = LogSum(terms);
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) terms[i] = la(frames - 1, i) + lb(frames - 1, i);
  BruteForce b{LogSum(terms),
               LogLikelihoodMatrix::Zero(frames, n),
               Eigen::MatrixXd::Zero(n, n),
               -INFINITY,
               {}};
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index i = 0; i < n; ++i) {
      b.gamma(t, i) = std::exp(la(t, i) + lb(t, i) - b.log_likelihood);
      if (t + 1 == frames) continue;
      for (Eigen::Index j = 0; j < n; ++j) {
        b.xi(i, j) +=
            std::exp(la(t, i) + log_a(i, j) + l(t + 1, j) + lb(t + 1, j) - b.log_likelihood);
      }
    }
  }
  return b;
}

// Posteriors against a reference: log-likelihood to 1e-9 relative (also
// the forward pass's, alone and paired), gamma and xi to 1e-9 (xi relative to
// its largest count), every gamma finite and every row summing to 1.
void ExpectPosteriors(const StateChain& chain, const LogLikelihoodMatrix& l, const Posteriors& p,
                      const BruteForce& want) {
  ExpectRelative(p.log_likelihood, want.log_likelihood, 1e-9, "log-likelihood");
  ExpectRelative(ForwardLogLikelihood(chain, l), want.log_likelihood, 1e-9, "forward");
  const std::array<double, 2> pair = ForwardLogLikelihoodPair(chain, l, l.topRows(1));
  EXPECT_EQ(pair[0], ForwardLogLikelihood(chain, l));
  EXPECT_EQ(pair[1], ForwardLogLikelihood(chain, l.topRows(1)));
  ASSERT_TRUE(p.gamma.allFinite());
  EXPECT_LE((p.gamma - want.gamma).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((p.gamma.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-9);
  const Eigen::MatrixXd xi = ExpectedTransitionMatrix(chain, p);
  ASSERT_TRUE(xi.allFinite());
  EXPECT_LE((xi - want.xi).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, want.xi.maxCoeff()));
}

// A left-to-right chain 0 -> 1 -> 2 whose frames favour state 0 (first half)
// then state 2, state 1 being `gap` nats worse than the favoured state at
// every frame: every path crosses state 1 for one frame at least.
LogLikelihoodMatrix Crossing(Eigen::Index frames, double gap, double other) {
  LogLikelihoodMatrix l(frames, 3);
  for (Eigen::Index t = 0; t < frames; ++t) {
    const bool first = t < frames / 2;
    l.row(t) << (first ? 0.0 : other), -gap, (first ? other : 0.0);
  }
  return l;
}

TEST(HmmDynamicRangeTest, HundredsOfNatsBetweenStatesEqualEnumeration) {
  const Eigen::Matrix3d a = (Eigen::Matrix3d() << 0.9, 0.1, 0, 0, 0.9, 0.1, 0, 0, 0.5).finished();
  for (const double gap : {30.0, 700.0, 740.0, 800.0, 2000.0}) {
    for (const bool with_exit : {false, true}) {
      for (const TransitionKernel kernel : {TransitionKernel::kDense, TransitionKernel::kSparse}) {
        SCOPED_TRACE(::testing::Message() << "gap " << gap << " exit " << with_exit << " sparse "
                                          << (kernel == TransitionKernel::kSparse));
        Eigen::Matrix3d rows = a;
        if (!with_exit) rows(2, 2) = 1.0;
        const StateChain chain(
            Eigen::Vector3d(1, 0, 0), rows,
            with_exit ? std::optional<Eigen::VectorXd>(Eigen::Vector3d(0, 0, 0.5)) : std::nullopt,
            kernel);
        const LogLikelihoodMatrix l = Crossing(8, gap, -3 * gap);
        ExpectPosteriors(chain, l, ForwardBackward(chain, l), EnumerateInLogs(chain, l));
        // The likelihoods themselves (exp(-2400) underflows to 0: a state the
        // frame rules out), through the same fallback.
        const LogLikelihoodMatrix p = l.array().exp();
        Posteriors q;
        ForwardBackwardWorkspace w;
        ForwardBackward(chain, FrameLikelihoods{p}, q, w);
        ExpectPosteriors(chain, p.array().log(), q, EnumerateInLogs(chain, p.array().log()));
        ExpectRelative(ForwardLogLikelihood(chain, FrameLikelihoods{p}), q.log_likelihood, 1e-9,
                       "forward of the likelihoods");
      }
    }
  }
}

TEST(HmmDynamicRangeTest, DenormalForwardMassOfThePathGivesFinitePosteriors) {
  // The scaled backward variable of state 1 had to reach e^741: it overflowed
  // and gamma was inf * denormal, then NaN (seed 000's "mean (5, 0) is -nan").
  const LogLikelihoodMatrix l = TwoBranches();
  for (const TransitionKernel kernel : {TransitionKernel::kDense, TransitionKernel::kSparse}) {
    const StateChain chain(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Identity(), std::nullopt,
                           kernel);
    const Posteriors p = ForwardBackward(chain, l);
    ExpectPosteriors(chain, l, p, EnumerateInLogs(chain, l));
    EXPECT_NEAR(p.log_likelihood, std::log(0.5) - 741.0, 1e-12 * 741.0);
    EXPECT_DOUBLE_EQ(p.gamma(0, 1), 1.0);
  }
}

TEST(HmmDynamicRangeTest, PossibleSequenceThroughAFlushedStateIsNotImpossible) {
  // State 0 is impossible in the second half, state 2 in the first: the only
  // paths cross state 1, 800 nats down, which the scaled pass flushes to 0.
  const StateChain chain(Eigen::Vector3d(1, 0, 0),
                         (Eigen::Matrix3d() << 0.9, 0.1, 0, 0, 0.9, 0.1, 0, 0, 1).finished());
  const LogLikelihoodMatrix l = Crossing(8, 800.0, -INFINITY);
  ExpectPosteriors(chain, l, ForwardBackward(chain, l), EnumerateInLogs(chain, l));
}

TEST(HmmDynamicRangeTest, LongSequencesOnEveryKernelEqualTheLogDomain) {
  // A cycle i -> i (0.9), i -> i + 1 (0.1); blocks of 250 frames favour states
  // 0, 2, 4, ... in turn, every other state `gap` nats down (plus noise), so
  // the path crosses one disfavoured state between blocks: 5000 frames, on the
  // fixed-size (N = 3, 16), dynamic dense (N = 20) and sparse (N = 40) kernels.
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (const Eigen::Index n : {3, 16, 20, 40}) {
    for (const double gap : {300.0, 800.0}) {
      SCOPED_TRACE(::testing::Message() << "N " << n << " gap " << gap);
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
      for (Eigen::Index i = 0; i < n; ++i) {
        a(i, i) = 0.9;
        a(i, (i + 1) % n) = 0.1;
      }
      const StateChain chain(Eigen::VectorXd::Constant(n, 1.0 / n), a);
      EXPECT_EQ(chain.uses_sparse_kernels(), n == 40);
      const Eigen::Index frames = 5000;
      LogLikelihoodMatrix l(frames, n);
      for (Eigen::Index t = 0; t < frames; ++t) {
        const Eigen::Index favoured = (2 * (t / 250)) % n;
        for (Eigen::Index i = 0; i < n; ++i) l(t, i) = (i == favoured ? 0.0 : -gap) + noise(rng);
      }
      ExpectPosteriors(chain, l, ForwardBackward(chain, l), LogDomainReference(chain, l));
    }
  }
}

TEST(HmmDynamicRangeTest, InfiniteLogLikelihoodIsRefusedNamingTheFrame) {
  const StateChain chain(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Constant(0.5));
  LogLikelihoodMatrix l = LogLikelihoodMatrix::Zero(4, 2);
  l(2, 1) = INFINITY;
  EXPECT_THAT(InvalidArgumentMessage([&] { ForwardBackward(chain, l); }),
              ::testing::HasSubstr("log-likelihood (2, 1) is inf"));
}

TEST(HmmTest, ChainAndInputValidation) {
  EXPECT_THAT(InvalidArgumentMessage(
                  [] { StateChain(Eigen::Vector2d(0.5, 0.4), Eigen::Matrix2d::Identity()); }),
              ::testing::HasSubstr("initial probabilities sum to 0.9"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                StateChain(Eigen::Vector2d(1, 0),
                           (Eigen::Matrix2d() << 0.5, 0.5, 0.5, 0.4).finished());
              }),
              ::testing::HasSubstr("transition row 1 sums to 0.9"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                StateChain(Eigen::Vector2d(1, 0),
                           (Eigen::Matrix2d() << 0.5, 0.4, 0.5, 0.5).finished(),
                           Eigen::Vector2d(0.1, 0.1));
              }),
              ::testing::HasSubstr("transition row 1 sums to 1.1 with its exit probability"));
  StateChain chain(Eigen::Vector2d(1, 0), Eigen::Matrix2d::Identity());
  EXPECT_THAT(
      InvalidArgumentMessage([&] { ForwardLogLikelihood(chain, LogLikelihoodMatrix::Zero(4, 3)); }),
      ::testing::HasSubstr("3 columns, expected 2"));
  EXPECT_THAT(InvalidArgumentMessage([&] { Viterbi(chain, LogLikelihoodMatrix::Zero(0, 2)); }),
              ::testing::HasSubstr("empty sequence"));
}

TEST(EmissionsTest, GaussianDiagClosedFormAndMissingValues) {
  // log N(x; mu, sigma^2) = -1/2 log(2pisigma^2) - (x - mu)^2 / (2sigma^2), summed over dimensions.
  GaussianDiagEmission e((Eigen::MatrixXd(2, 2) << 0, 1, 2, 3).finished(),
                         (Eigen::MatrixXd(2, 2) << 1, 4, 0.5, 2).finished());
  FrameMatrix x(3, 2);
  x << 0.5, -1, NAN, 2.5, NAN, NAN;
  LogLikelihoodMatrix l;
  e.LogLikelihood(ConstFramesView(x.data(), 3, 2), l);
  auto g = [](double v, double mu, double var) {
    return -0.5 * std::log(2 * M_PI * var) - (v - mu) * (v - mu) / (2 * var);
  };
  EXPECT_NEAR(l(0, 0), g(0.5, 0, 1) + g(-1, 1, 4), 1e-14);
  EXPECT_NEAR(l(0, 1), g(0.5, 2, 0.5) + g(-1, 3, 2), 1e-14);
  EXPECT_NEAR(l(1, 0), g(2.5, 1, 4), 1e-14);  // First dimension missing: marginalised out.
  EXPECT_NEAR(l(1, 1), g(2.5, 3, 2), 1e-14);
  EXPECT_EQ(l(2, 0), 0.0);  // Everything missing: likelihood 1.
  EXPECT_EQ(l(2, 1), 0.0);
  EXPECT_THAT(InvalidArgumentMessage([] {
                GaussianDiagEmission((Eigen::MatrixXd(1, 1) << 0).finished(),
                                     (Eigen::MatrixXd(1, 1) << 0).finished());
              }),
              ::testing::HasSubstr("variance (0, 0) is 0, expected a positive finite number"));
  FrameMatrix wrong(2, 3);
  EXPECT_THAT(
      InvalidArgumentMessage([&] { e.LogLikelihood(ConstFramesView(wrong.data(), 2, 3), l); }),
      ::testing::HasSubstr("3 dimensions, expected 2"));
}

TEST(EmissionsTest, CategoricalLookupAndMissingSymbol) {
  CategoricalEmission e((Eigen::MatrixXd(2, 3) << 0.5, 0.25, 0.25, 0.1, 0.0, 0.9).finished());
  std::vector<int32_t> x = {2, -1, 1};
  LogLikelihoodMatrix l;
  e.LogLikelihood(x, l);
  EXPECT_DOUBLE_EQ(l(0, 0), std::log(0.25));
  EXPECT_DOUBLE_EQ(l(0, 1), std::log(0.9));
  EXPECT_EQ(l(1, 0), 0.0);
  EXPECT_EQ(l(2, 1), -INFINITY);
  std::vector<int32_t> bad = {3};
  EXPECT_THAT(
      InvalidArgumentMessage([&] { e.LogLikelihood(bad, l); }),
      ::testing::HasSubstr("frame 0 has symbol 3, expected a symbol in [0, 3) or -1 (missing)"));
}

}  // namespace
}  // namespace apprentice::models

namespace apprentice::models {
namespace {

TEST(EmissionsTest, GaussianMixtureClosedForm) {
  // p(x | i) = Sigma_k w_ik N(x; mu_ik, sigma^2_ik), evaluated by hand for one state.
  using CM = GaussianMixtureDiagEmission::ComponentMatrix;
  GaussianMixtureDiagEmission e((Eigen::MatrixXd(1, 2) << 0.3, 0.7).finished(),
                                {(CM(2, 2) << 0, 0, 2, 1).finished()},
                                {(CM(2, 2) << 1, 2, 0.5, 1).finished()});
  FrameMatrix x(2, 2);
  x << 1.0, 0.5, NAN, 0.5;
  LogLikelihoodMatrix l;
  e.LogLikelihood(ConstFramesView(x.data(), 2, 2), l);
  auto g = [](double v, double mu, double var) {
    return std::exp(-(v - mu) * (v - mu) / (2 * var)) / std::sqrt(2 * M_PI * var);
  };
  EXPECT_NEAR(l(0, 0),
              std::log(0.3 * g(1, 0, 1) * g(0.5, 0, 2) + 0.7 * g(1, 2, 0.5) * g(0.5, 1, 1)), 1e-13);
  EXPECT_NEAR(l(1, 0), std::log(0.3 * g(0.5, 0, 2) + 0.7 * g(0.5, 1, 1)),
              1e-13);  // First dimension marginalised.
  // One component: the same as the plain diagonal Gaussian.
  GaussianMixtureDiagEmission one(Eigen::MatrixXd::Ones(1, 1), {(CM(1, 2) << 0, 1).finished()},
                                  {(CM(1, 2) << 1, 4).finished()});
  GaussianDiagEmission plain((Eigen::MatrixXd(1, 2) << 0, 1).finished(),
                             (Eigen::MatrixXd(1, 2) << 1, 4).finished());
  LogLikelihoodMatrix a, b;
  one.LogLikelihood(ConstFramesView(x.data(), 2, 2), a);
  plain.LogLikelihood(ConstFramesView(x.data(), 2, 2), b);
  EXPECT_NEAR(a(0, 0), b(0, 0), 1e-13);
  EXPECT_NEAR(a(1, 0), b(1, 0), 1e-13);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([] {
                GaussianMixtureDiagEmission((Eigen::MatrixXd(1, 2) << 0.5, 0.6).finished(),
                                            {CM::Zero(2, 1)}, {CM::Ones(2, 1)});
              }),
              ::testing::HasSubstr("weights of state 0 sum to 1.1, expected 1"));
}

}  // namespace
}  // namespace apprentice::models
