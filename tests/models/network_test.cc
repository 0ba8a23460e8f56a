// SPDX-License-Identifier: Apache-2.0
// Networks of HMMs: the composition against closed forms and against an
// enumeration of the two-level hierarchical HMM's variables (seed 000 section 4),
// decoding into segments, the sparse path on a 20-model network, grammar
// estimation and embedding (seed 001 section 3.3), emission stacking, and embedded
// Baum-Welch training of a composed network.
#include "apprentice/models/network.h"

#include <cmath>
#include <random>

#include "apprentice/models/online.h"
#include "apprentice/train/baum_welch.h"
#include "test_util.h"

namespace apprentice::models {
namespace {

using apprentice::testing::InvalidArgumentMessage;

// A left-to-right chain of n states: stay with `stay`, else advance; the last
// state exits with 1 - stay (the only exit).
StateChain LeftToRight(Eigen::Index n, double stay) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd exit = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    a(i, i) = stay;
    if (i + 1 < n) {
      a(i, i + 1) = 1.0 - stay;
    } else {
      exit(i) = 1.0 - stay;
    }
  }
  Eigen::VectorXd pi = Eigen::VectorXd::Zero(n);
  pi(0) = 1.0;
  return StateChain(pi, a, exit);
}

Hmm<GaussianDiagEmission> GaussianLeftToRight(const Eigen::MatrixXd& means, double variance,
                                              double stay) {
  return Hmm<GaussianDiagEmission>(
      LeftToRight(means.rows(), stay),
      GaussianDiagEmission(means, Eigen::MatrixXd::Constant(means.rows(), means.cols(), variance)));
}

ConstFramesView View(const FrameMatrix& x) { return ConstFramesView(x.data(), x.rows(), x.cols()); }

TEST(NetworkTest, TwoOneStateModelsReduceToTheKnownTwoStateHmm) {
  // Closed form (header formulas with N_i = 1): submodel i stays with a_i and
  // exits with 1 - a_i; grammar g, end e:
  //   A = [[a0 + (1-a0)g00, (1-a0)g01], [(1-a1)g10, a1 + (1-a1)g11]],
  //   exit = [(1-a0)e0, (1-a1)e1], initial = grammar initial.
  const double a0 = 0.7, a1 = 0.6;
  auto one = [](double stay, double mean) {
    return Hmm<GaussianDiagEmission>(
        StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Constant(1, 1, stay),
                   Eigen::VectorXd::Constant(1, 1.0 - stay)),
        GaussianDiagEmission(Eigen::MatrixXd::Constant(1, 1, mean), Eigen::MatrixXd::Ones(1, 1)));
  };
  NetworkGrammar g{Eigen::Vector2d(0.4, 0.6), (Eigen::Matrix2d() << 0.2, 0.5, 0.7, 0.1).finished(),
                   Eigen::Vector2d(0.3, 0.2)};
  Network<GaussianDiagEmission> net({{"a", one(a0, -1.0)}, {"b", one(a1, 2.0)}}, g);
  const Eigen::Matrix2d expected_a = (Eigen::Matrix2d() << a0 + (1 - a0) * 0.2, (1 - a0) * 0.5,
                                      (1 - a1) * 0.7, a1 + (1 - a1) * 0.1)
                                         .finished();
  const StateChain& c = net.hmm().chain();
  EXPECT_LE((c.transitions() - expected_a).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LE((*c.exit() - Eigen::Vector2d((1 - a0) * 0.3, (1 - a1) * 0.2)).cwiseAbs().maxCoeff(),
            1e-15);
  EXPECT_TRUE(c.initial() == Eigen::Vector2d(0.4, 0.6));
  EXPECT_TRUE(net.hmm().emission().means() == (Eigen::MatrixXd(2, 1) << -1.0, 2.0).finished());
  // The same likelihood as the hand-built two-state HMM.
  Hmm<GaussianDiagEmission> direct(
      StateChain(Eigen::Vector2d(0.4, 0.6), expected_a,
                 Eigen::Vector2d((1 - a0) * 0.3, (1 - a1) * 0.2)),
      GaussianDiagEmission((Eigen::MatrixXd(2, 1) << -1.0, 2.0).finished(),
                           Eigen::MatrixXd::Ones(2, 1)));
  FrameMatrix x(5, 1);
  x << -1.2, -0.8, 1.9, 2.2, 0.3;
  EXPECT_NEAR(net.hmm().LogLikelihood(View(x)), direct.LogLikelihood(View(x)), 1e-12);
  EXPECT_EQ(net.names(), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(net.origin(1), (StateOrigin{1, 0}));
  EXPECT_FALSE(c.uses_sparse_kernels());  // 2 states: dense by the automatic rule.
}

// The two-level HHMM of seed 000 section 4.2-4.4, evaluated by enumerating its
// variables (top state k_t, bottom state i_t, termination flag F_t):
//   P(k_0 = k, i_0 = i) = pi^2(k) pi^1_k(i)                               (eq. 1)
//   F_t = 1 with A^1_k(i, end); then k_{t+1} ~ A^2(k, *), i_{t+1} ~ pi^1   (eqs. 2-4)
//   F_t = 0: k_{t+1} = k, i_{t+1} ~ A^1_k(i, *)
//   the sequence ends with F_{T-1} = 1 and the top level's end(k).
struct Hhmm {
  Eigen::VectorXd pi2, end2;
  Eigen::MatrixXd a2;
  std::vector<StateChain> subs;
  std::vector<CategoricalEmission> emissions;
};

struct Enumerated {
  double likelihood = 0.0;
  Eigen::MatrixXd top_posterior;  // T x K
};

Enumerated EnumerateHhmm(const Hhmm& h, const std::vector<int32_t>& x) {
  const auto frames = static_cast<Eigen::Index>(x.size());
  const auto k_top = static_cast<int32_t>(h.subs.size());
  std::vector<std::pair<int32_t, int32_t>> states;  // (k, i)
  for (int32_t k = 0; k < k_top; ++k) {
    for (int32_t i = 0; i < h.subs[static_cast<size_t>(k)].num_states(); ++i)
      states.push_back({k, i});
  }
  const auto s = static_cast<int32_t>(states.size());
  Enumerated out{0.0, Eigen::MatrixXd::Zero(frames, k_top)};
  // Odometer over (state_t, F_t) for t < T-1 (F_{T-1} = 1 is forced by the end).
  std::vector<int32_t> digit(static_cast<size_t>(2 * frames - 1), 0);
  for (;;) {
    double p = 1.0;
    for (Eigen::Index t = 0; t < frames && p > 0.0; ++t) {
      const auto [k, i] = states[static_cast<size_t>(digit[static_cast<size_t>(2 * t)])];
      const StateChain& c = h.subs[static_cast<size_t>(k)];
      if (t == 0) p *= h.pi2(k) * c.initial()(i);
      p *= h.emissions[static_cast<size_t>(k)].probabilities()(i, x[static_cast<size_t>(t)]);
      if (t + 1 == frames) {
        p *= (*c.exit())(i)*h.end2(k);
        break;
      }
      const int32_t f = digit[static_cast<size_t>(2 * t + 1)];
      const auto [k2, i2] = states[static_cast<size_t>(digit[static_cast<size_t>(2 * t + 2)])];
      if (f == 1) {
        p *= (*c.exit())(i)*h.a2(k, k2) * h.subs[static_cast<size_t>(k2)].initial()(i2);
      } else {
        p *= k2 == k ? c.transitions()(i, i2) : 0.0;
      }
    }
    out.likelihood += p;
    for (Eigen::Index t = 0; t < frames; ++t) {
      out.top_posterior(t, states[static_cast<size_t>(digit[static_cast<size_t>(2 * t)])].first) +=
          p;
    }
    size_t d = 0;
    for (; d < digit.size(); ++d) {
      const int32_t base = d % 2 == 0 ? s : 2;
      if (++digit[d] < base) break;
      digit[d] = 0;
    }
    if (d == digit.size()) break;
  }
  out.top_posterior /= out.likelihood;
  return out;
}

TEST(NetworkTest, HierarchicalHmmFlattensExactly) {
  // Top level over two sub-HMMs (2 and 3 states, categorical over 3 symbols),
  // with a self-loop at the top (the same activity twice) -- the flat network
  // sums over the termination flags the enumeration spells out.
  Hhmm h;
  h.pi2 = Eigen::Vector2d(0.7, 0.3);
  h.a2 = (Eigen::Matrix2d() << 0.3, 0.5, 0.6, 0.1).finished();
  h.end2 = Eigen::Vector2d(0.2, 0.3);
  h.subs.emplace_back(Eigen::Vector2d(0.8, 0.2),
                      (Eigen::Matrix2d() << 0.5, 0.3, 0.1, 0.4).finished(),
                      Eigen::Vector2d(0.2, 0.5));
  h.subs.emplace_back(Eigen::Vector3d(1.0, 0.0, 0.0),
                      (Eigen::Matrix3d() << 0.6, 0.4, 0.0, 0.0, 0.5, 0.3, 0.0, 0.0, 0.7).finished(),
                      Eigen::Vector3d(0.0, 0.2, 0.3));
  h.emissions.emplace_back((Eigen::MatrixXd(2, 3) << 0.7, 0.2, 0.1, 0.1, 0.6, 0.3).finished());
  h.emissions.emplace_back(
      (Eigen::MatrixXd(3, 3) << 0.2, 0.2, 0.6, 0.5, 0.4, 0.1, 0.3, 0.3, 0.4).finished());
  std::vector<Submodel<CategoricalEmission>> parts;
  parts.push_back({"drink", Hmm<CategoricalEmission>(h.subs[0], h.emissions[0])});
  parts.push_back({"pour", Hmm<CategoricalEmission>(h.subs[1], h.emissions[1])});
  for (const TransitionKernel kernel : {TransitionKernel::kDense, TransitionKernel::kSparse}) {
    Network<CategoricalEmission> net(parts, {h.pi2, h.a2, h.end2}, {.kernel = kernel});
    EXPECT_EQ(net.num_states(), 5);
    for (const std::vector<int32_t>& x :
         std::vector<std::vector<int32_t>>{{0}, {2, 1}, {0, 1, 2}, {2, 2, 0, 1}, {1, 0, 2, 2, 1}}) {
      const Enumerated e = EnumerateHhmm(h, x);
      EXPECT_NEAR(net.hmm().LogLikelihood(x), std::log(e.likelihood), 1e-12) << x.size();
      const LogLikelihoodMatrix post = net.SubmodelPosteriors(x);
      EXPECT_LE((post - e.top_posterior).cwiseAbs().maxCoeff(), 1e-12) << x.size();
    }
  }
}

TEST(NetworkTest, DecodesSegmentsWithKnownBoundaries) {
  // Three well-separated two-state submodels in a fixed order; the frames sit
  // on the means, so the boundaries are known exactly: [0, 10) [10, 25) [25, 33).
  std::vector<Submodel<GaussianDiagEmission>> parts = {
      {"reach", GaussianLeftToRight((Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished(), 0.05, 0.8)},
      {"grasp", GaussianLeftToRight((Eigen::MatrixXd(2, 1) << 5.0, 6.0).finished(), 0.05, 0.8)},
      {"lift", GaussianLeftToRight((Eigen::MatrixXd(2, 1) << 10.0, 11.0).finished(), 0.05, 0.8)}};
  NetworkGrammar g{Eigen::Vector3d(1, 0, 0),
                   (Eigen::Matrix3d() << 0, 1, 0, 0, 0, 1, 0, 0, 0).finished(),
                   Eigen::Vector3d(0, 0, 1)};
  Network<GaussianDiagEmission> net(parts, g);
  FrameMatrix x(33, 1);
  for (Eigen::Index t = 0; t < 33; ++t) {
    const int k = t < 10 ? 0 : (t < 25 ? 1 : 2);
    const Eigen::Index begin = k == 0 ? 0 : (k == 1 ? 10 : 25),
                       end = k == 0 ? 10 : (k == 1 ? 25 : 33);
    x(t, 0) = 5.0 * k + (t < (begin + end) / 2 ? 0.0 : 1.0);
  }
  const Segments s = net.DecodeSegments(View(x));
  EXPECT_EQ(s, Segments({{0, 10, 0, {}}, {10, 25, 1, {}}, {25, 33, 2, {}}}));
  EXPECT_EQ(net.topology().vocabulary().Name(s[1].label), "grasp");
  // Posterior per submodel: rows sum to 1, certain far from the boundaries.
  const LogLikelihoodMatrix post = net.SubmodelPosteriors(View(x));
  for (Eigen::Index t = 0; t < post.rows(); ++t) EXPECT_NEAR(post.row(t).sum(), 1.0, 1e-12);
  EXPECT_GT(post(15, 1), 0.999);
  // The same action twice: a self-loop in the grammar; the second "grasp"
  // re-enters at state 0 (internal 1 -> 0 is impossible), so it is a new segment.
  NetworkGrammar repeat = g;
  repeat.transitions.row(1) << 0, 0.5, 0.5;
  Network<GaussianDiagEmission> twice(parts, repeat);
  FrameMatrix y(20, 1);
  for (Eigen::Index t = 0; t < 20; ++t) {
    const Eigen::Index q = t / 4;  // reach, grasp, grasp, grasp, lift ... in blocks of 4 frames
    const int k = q == 0 ? 0 : (q < 4 ? 1 : 2);
    y(t, 0) = 5.0 * k + (t % 4 < 2 ? 0.0 : 1.0);
  }
  EXPECT_EQ(
      twice.DecodeSegments(View(y)),
      Segments({{0, 4, 0, {}}, {4, 8, 1, {}}, {8, 12, 1, {}}, {12, 16, 1, {}}, {16, 20, 2, {}}}));
  FrameMatrix one(1, 1);
  one << 0.0;  // A sequence starts in "reach" and ends after "lift": one frame has no path.
  EXPECT_THAT(InvalidArgumentMessage([&] { net.DecodeSegments(View(one)); }),
              ::testing::HasSubstr("probability 0 under the network"));
}

TEST(NetworkTest, TwentyLeftToRightModelsDecodeTheSampledActionOrder) {
  // 20 actions x 10 states (stay 0.8), grammar: any other action next, no end
  // (the stream is cut off). Sigma N_i = 200 states but only 19 * 20 internal +
  // 19 * 20 cross transitions (last state -> first state of another action):
  // the sparse kernels run (nnz = 760 of 40 000).
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int actions = 20, states = 10, dims = 4;
  std::vector<Submodel<GaussianDiagEmission>> parts;
  for (int k = 0; k < actions; ++k) {
    Eigen::MatrixXd means(states, dims);
    for (Eigen::Index i = 0; i < states; ++i) {
      for (Eigen::Index d = 0; d < dims; ++d) means(i, d) = 4.0 * normal(rng);
    }
    parts.push_back({"action" + std::to_string(k), GaussianLeftToRight(means, 0.25, 0.8)});
  }
  NetworkGrammar g{Eigen::VectorXd::Constant(actions, 1.0 / actions),
                   Eigen::MatrixXd::Constant(actions, actions, 1.0 / (actions - 1)), std::nullopt};
  g.transitions.diagonal().setZero();
  Network<GaussianDiagEmission> net(parts, g);
  const StateChain& c = net.hmm().chain();
  EXPECT_EQ(c.num_states(), 200);
  EXPECT_EQ(c.num_nonzero_transitions(), 760);
  EXPECT_TRUE(c.uses_sparse_kernels());
  const SampledSequence sample = Sample(net.hmm(), 1500, 7);
  std::vector<int32_t> truth;  // The order of actions the sampler went through.
  for (const int32_t s : sample.states) {
    const int32_t k = net.origin(s).submodel;
    if (truth.empty() || truth.back() != k) truth.push_back(k);
  }
  ASSERT_GT(truth.size(), 15u);
  const Segments segments = net.DecodeSegments(View(sample.frames));
  std::vector<int32_t> decoded;
  for (const Segment& s : segments) decoded.push_back(s.label);
  EXPECT_EQ(decoded, truth);
  // The dense kernels decode the same segments (exactly the same path).
  Network<GaussianDiagEmission> dense(parts, g, {.kernel = TransitionKernel::kDense});
  EXPECT_FALSE(dense.hmm().chain().uses_sparse_kernels());
  EXPECT_EQ(dense.DecodeSegments(View(sample.frames)), segments);
}

TEST(NetworkTest, EstimatesGrammarsFromLabelSequences) {
  // Counts: firsts {0, 0, 1}; pairs 0->1 x2, 1->2 x2, 1->1 x1; lasts {2, 2, 1}.
  const std::vector<std::vector<int32_t>> seqs = {{0, 1, 2}, {0, 1, 1, 2}, {1}};
  const NetworkGrammar g = EstimateGrammar(seqs, 4);
  EXPECT_TRUE(g.initial.isApprox(Eigen::Vector4d(2.0 / 3, 1.0 / 3, 0, 0)));
  EXPECT_DOUBLE_EQ(g.transitions(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(g.transitions(1, 1), 0.25);  // row 1: 1 repeat, 2 to state 2, 1 end
  EXPECT_DOUBLE_EQ(g.transitions(1, 2), 0.5);
  EXPECT_DOUBLE_EQ((*g.end)(1), 0.25);
  EXPECT_DOUBLE_EQ((*g.end)(2), 1.0);
  EXPECT_DOUBLE_EQ((*g.end)(3), 1.0);  // Unused: a valid row.
  const NetworkGrammar open = EstimateGrammar(seqs, 4, false);
  EXPECT_FALSE(open.end.has_value());
  EXPECT_DOUBLE_EQ(open.transitions(1, 1), 1.0 / 3);
  EXPECT_DOUBLE_EQ(open.transitions(2, 2), 1.0);  // Never left: repeats.
  EXPECT_THAT(InvalidArgumentMessage([&] {
                EstimateGrammar(std::vector<std::vector<int32_t>>{{0, 4}}, 4);
              }),
              ::testing::HasSubstr("entry 1 is 4, expected [0, 4)"));
}

TEST(NetworkTest, EmbedsANewActionByWeightedAveraging) {
  // Seed 001 section 3.3, Figs. 3-4: submodels approach 0, grasp 1, rotate 2,
  // move-side 3, retreat 4. The network knows A-G-R-T and A-G-M-T (grasp used
  // by 2 actions); the new action A-G-T uses grasp once, so grasp's row is
  // (2 * [1/2 rotate, 1/2 move] + 1 * [1 retreat]) / 3.
  const std::vector<std::vector<int32_t>> known = {{0, 1, 2, 4}, {0, 1, 3, 4}};
  const std::vector<std::vector<int32_t>> added = {{0, 1, 4}};
  const NetworkGrammar old_g = EstimateGrammar(known, 5), new_g = EstimateGrammar(added, 5);
  const GrammarUsage old_u = CountUsage(known, 5), new_u = CountUsage(added, 5);
  EXPECT_EQ(old_u.actions, 2.0);
  EXPECT_TRUE(old_u.submodels == (Eigen::VectorXd(5) << 2, 2, 1, 1, 2).finished());
  const NetworkGrammar e = EmbedGrammar(old_g, old_u, new_g, new_u);
  EXPECT_NEAR(e.transitions(1, 2), 1.0 / 3, 1e-15);
  EXPECT_NEAR(e.transitions(1, 3), 1.0 / 3, 1e-15);
  EXPECT_NEAR(e.transitions(1, 4), 1.0 / 3, 1e-15);
  EXPECT_DOUBLE_EQ(e.transitions(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(e.initial(0), 1.0);
  EXPECT_DOUBLE_EQ((*e.end)(4), 1.0);
  // Equal to the grammar estimated from all three actions' counts here (every
  // action visits each of its submodels once).
  const std::vector<std::vector<int32_t>> all = {{0, 1, 2, 4}, {0, 1, 3, 4}, {0, 1, 4}};
  EXPECT_LE((EstimateGrammar(all, 5).transitions - e.transitions).cwiseAbs().maxCoeff(), 1e-15);

  // A new submodel: the action grammar has one more; the network gains it.
  auto one = [](double mean) {
    return Hmm<GaussianDiagEmission>(
        StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Constant(1, 1, 0.5),
                   Eigen::VectorXd::Constant(1, 0.5)),
        GaussianDiagEmission(Eigen::MatrixXd::Constant(1, 1, mean), Eigen::MatrixXd::Ones(1, 1)));
  };
  std::vector<Submodel<GaussianDiagEmission>> parts;
  for (int k = 0; k < 5; ++k) parts.push_back({"p" + std::to_string(k), one(3.0 * k)});
  Network<GaussianDiagEmission> net(parts, old_g);
  const std::vector<std::vector<int32_t>> fresh = {{0, 5, 4}};
  const NetworkGrammar fresh_g = EstimateGrammar(fresh, 6);
  const Network<GaussianDiagEmission> bigger =
      EmbedAction(net, old_u, {{"push-side", one(20.0)}}, fresh_g, CountUsage(fresh, 6));
  EXPECT_EQ(bigger.num_submodels(), 6);
  EXPECT_EQ(bigger.names().back(), "push-side");
  // approach (2 actions -> 1, 1 action -> 5): [2/3 grasp, 1/3 push-side].
  EXPECT_NEAR(bigger.topology().grammar().transitions(0, 1), 2.0 / 3, 1e-15);
  EXPECT_NEAR(bigger.topology().grammar().transitions(0, 5), 1.0 / 3, 1e-15);
  EXPECT_NEAR((*bigger.topology().grammar().end)(5), 0.0, 1e-15);
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { EmbedGrammar(old_g, old_u, EstimateGrammar(added, 5, false), new_u); }),
              ::testing::HasSubstr("exactly one of the grammars has end probabilities"));
  EXPECT_THAT(
      InvalidArgumentMessage([&] { EmbedGrammar(fresh_g, CountUsage(fresh, 6), old_g, old_u); }),
      ::testing::HasSubstr("has 5 submodels, expected at least the network's 6"));
}

TEST(NetworkTest, ConcatenatesEmissionsByStackingStates) {
  // Stacked log-likelihood columns equal the parts' columns, for each type.
  FrameMatrix x(3, 2);
  x << 0.5, -1.0, NAN, 2.0, 1.0, 1.5;
  GaussianDiagEmission a((Eigen::MatrixXd(1, 2) << 0, 1).finished(),
                         (Eigen::MatrixXd(1, 2) << 1, 2).finished());
  GaussianDiagEmission b((Eigen::MatrixXd(2, 2) << 2, 3, -1, 0).finished(),
                         (Eigen::MatrixXd(2, 2) << 0.5, 1, 2, 3).finished());
  const std::vector<GaussianDiagEmission> gd = {a, b};
  LogLikelihoodMatrix la, lb, lab;
  const GaussianDiagEmission ab = Concatenate(std::span<const GaussianDiagEmission>(gd));
  a.LogLikelihood(View(x), la);
  b.LogLikelihood(View(x), lb);
  ab.LogLikelihood(View(x), lab);
  EXPECT_EQ(ab.num_states(), 3);
  EXPECT_TRUE(lab.col(0) == la.col(0));
  EXPECT_TRUE(lab.rightCols(2) == lb);

  using CM = GaussianMixtureDiagEmission::ComponentMatrix;
  GaussianMixtureDiagEmission ma((Eigen::MatrixXd(1, 2) << 0.3, 0.7).finished(),
                                 {(CM(2, 2) << 0, 0, 2, 1).finished()},
                                 {(CM(2, 2) << 1, 2, 0.5, 1).finished()});
  GaussianMixtureDiagEmission mb((Eigen::MatrixXd(1, 2) << 0.5, 0.5).finished(),
                                 {(CM(2, 2) << 1, 1, -2, 0).finished()},
                                 {(CM(2, 2) << 2, 1, 1, 3).finished()});
  const std::vector<GaussianMixtureDiagEmission> gm = {ma, mb};
  const GaussianMixtureDiagEmission mab =
      Concatenate(std::span<const GaussianMixtureDiagEmission>(gm));
  ma.LogLikelihood(View(x), la);
  mb.LogLikelihood(View(x), lb);
  mab.LogLikelihood(View(x), lab);
  EXPECT_LE((lab.col(0) - la.col(0)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LE((lab.col(1) - lb.col(0)).cwiseAbs().maxCoeff(), 1e-14);

  const std::vector<CategoricalEmission> cats = {
      CategoricalEmission((Eigen::MatrixXd(1, 2) << 0.25, 0.75).finished()),
      CategoricalEmission((Eigen::MatrixXd(2, 2) << 0.5, 0.5, 0.9, 0.1).finished())};
  const CategoricalEmission cab = Concatenate(std::span<const CategoricalEmission>(cats));
  EXPECT_TRUE(cab.probabilities() ==
              (Eigen::MatrixXd(3, 2) << 0.25, 0.75, 0.5, 0.5, 0.9, 0.1).finished());
  const std::vector<CategoricalEmission> mismatched = {
      cats[0], CategoricalEmission(Eigen::MatrixXd::Constant(1, 3, 1.0 / 3))};
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { Concatenate(std::span<const CategoricalEmission>(mismatched)); }),
              ::testing::HasSubstr("emission 1 has 3 symbols, expected 2 (as emission 0)"));
  EXPECT_THAT(InvalidArgumentMessage([] { Concatenate(std::span<const CategoricalEmission>()); }),
              ::testing::HasSubstr("no emissions to concatenate"));
  static_assert(ConcatenableEmission<CategoricalEmission>);
  static_assert(ConcatenableEmission<GaussianDiagEmission>);
  static_assert(ConcatenableEmission<GaussianMixtureDiagEmission>);
}

TEST(NetworkTest, RejectsMalformedNetworks) {
  auto sub = GaussianLeftToRight((Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished(), 1.0, 0.5);
  NetworkGrammar g{Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Constant(0.25),
                   Eigen::Vector2d(0.5, 0.5)};
  using Net = Network<GaussianDiagEmission>;
  EXPECT_THAT(InvalidArgumentMessage([&] {
                Net({{"a", sub}, {"a", sub}}, g);
              }),
              ::testing::HasSubstr("label \"a\" appears twice"));
  Hmm<GaussianDiagEmission> no_exit(
      StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1)),
      GaussianDiagEmission(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1)));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                Net({{"a", sub}, {"b", no_exit}}, g);
              }),
              ::testing::HasSubstr("submodel 1 has no exit probabilities"));
  NetworkGrammar bad = g;
  bad.end = Eigen::Vector2d(0.5, 0.4);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                Net({{"a", sub}, {"b", sub}}, bad);
              }),
              ::testing::HasSubstr("network grammar row 1 sums to 0.9 with its end probability"));
  bad = g;
  bad.initial = Eigen::Vector3d(1, 0, 0);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                Net({{"a", sub}, {"b", sub}}, bad);
              }),
              ::testing::HasSubstr("3 initial probabilities, expected 2"));
  Net net({{"a", sub}, {"b", sub}}, g);
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { net.topology().SubmodelPosteriors(LogLikelihoodMatrix::Zero(3, 5)); }),
              ::testing::HasSubstr("5 columns, expected 4"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                net.topology().SegmentsOfPath(std::vector<int32_t>{0, 4});
              }),
              ::testing::HasSubstr("frame 1 has state 4"));
  EXPECT_THAT(InvalidArgumentMessage([&] { net.WithHmm(sub); }),
              ::testing::HasSubstr("the chain has 4 states and the emission 2"));
}

// Embedded training: Baum-Welch on the composed HMM of a network.
std::vector<FrameMatrix> SampleMany(const Hmm<GaussianDiagEmission>& hmm, int count,
                                    uint64_t seed) {
  std::vector<FrameMatrix> out;
  for (int k = 0; k < count; ++k)
    out.push_back(Sample(hmm, 400, seed + static_cast<uint64_t>(k)).frames);
  return out;
}

TEST(NetworkTest, EmbeddedBaumWelchKeepsTheStructureAndNeverLowersTheLikelihood) {
  // 6 left-to-right submodels x 6 states (36 states, forced sparse), trained from a
  // perturbed start on sequences of the true network.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Submodel<GaussianDiagEmission>> truth, start;
  for (int k = 0; k < 6; ++k) {
    Eigen::MatrixXd means(6, 2);
    for (Eigen::Index i = 0; i < means.size(); ++i) means(i) = 3.0 * normal(rng);
    truth.push_back({"a" + std::to_string(k), GaussianLeftToRight(means, 0.5, 0.75)});
    start.push_back({"a" + std::to_string(k), GaussianLeftToRight(means.array() + 0.5, 1.0, 0.6)});
  }
  // Rows: 0.15 to each other action, end 0.25; action 0 may repeat (self-loop
  // instead of 0 -> 1); action 1 is always followed by 2 (or ends).
  NetworkGrammar g{Eigen::VectorXd::Constant(6, 1.0 / 6), Eigen::MatrixXd::Constant(6, 6, 0.15),
                   Eigen::VectorXd::Constant(6, 0.25)};
  g.transitions.diagonal().setZero();
  g.transitions(0, 0) = 0.15;
  g.transitions(0, 1) = 0.0;
  g.transitions.row(1).setZero();
  g.transitions(1, 2) = 0.75;
  const Network<GaussianDiagEmission> true_net(truth, g),
      start_net(start, g, {.kernel = TransitionKernel::kSparse});
  ASSERT_TRUE(start_net.hmm().chain().uses_sparse_kernels());
  const auto data = SampleMany(true_net.hmm(), 12, 100);
  std::vector<ConstFramesView> views;
  for (const auto& x : data) views.push_back(View(x));
  const std::span<const ConstFramesView> seqs(views);
  // Sigmaxi is stored on the non-zeros only.
  const auto stats = train::Expectation(start_net.hmm(), seqs);
  EXPECT_EQ(stats.transitions.size(), 0);
  EXPECT_EQ(stats.transition_values.size(), start_net.hmm().chain().num_nonzero_transitions());
  const auto r = train::BaumWelch(start_net.hmm(), seqs, {.max_iterations = 15, .tolerance = -1});
  ASSERT_EQ(r.log_likelihoods.size(), 15u);
  for (size_t k = 1; k < r.log_likelihoods.size(); ++k) {
    EXPECT_GE(r.log_likelihoods[k],
              r.log_likelihoods[k - 1] - 1e-9 * std::abs(r.log_likelihoods[k]))
        << k;
  }
  EXPECT_GT(r.log_likelihoods.back(), r.log_likelihoods.front());
  // Zeros stay zero: the trained chain's non-zeros are a subset of the start's.
  const Eigen::MatrixXd& a0 = start_net.hmm().chain().transitions();
  const Eigen::MatrixXd& a1 = r.model.chain().transitions();
  for (Eigen::Index i = 0; i < a0.rows(); ++i) {
    for (Eigen::Index j = 0; j < a0.cols(); ++j) {
      if (a0(i, j) == 0.0) {
        EXPECT_EQ(a1(i, j), 0.0) << i << " " << j;
      }
    }
  }
  EXPECT_TRUE(r.model.chain().uses_sparse_kernels());
  // The dense kernels train the same model (to rounding).
  const Network<GaussianDiagEmission> dense_net(start, g, {.kernel = TransitionKernel::kDense});
  const auto rd = train::BaumWelch(dense_net.hmm(), seqs, {.max_iterations = 15, .tolerance = -1});
  EXPECT_LE((rd.model.chain().transitions() - a1).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((rd.model.emission().means() - r.model.emission().means()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(rd.log_likelihoods.back(), r.log_likelihoods.back(),
              1e-10 * std::abs(r.log_likelihoods.back()));
  // The trained network decodes with the same names and map.
  const Network<GaussianDiagEmission> trained = start_net.WithHmm(r.model);
  EXPECT_EQ(trained.names(), start_net.names());
  EXPECT_FALSE(trained.DecodeSegments(views[0]).empty());
}

}  // namespace
}  // namespace apprentice::models
