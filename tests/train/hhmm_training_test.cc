// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/hhmm_training.h"

#include <omp.h>

#include <cmath>
#include <functional>
#include <limits>

#include "apprentice/models/emissions_full.h"
#include "apprentice/train/sharding.h"
#include "test_util.h"
#include "thread_communicator.h"

namespace apprentice::train {
namespace {

using models::GaussianDiagEmission;
using models::Hhmm;
using models::HhmmActivity;
using models::HhmmCounts;
using models::HhmmPrimitive;
using models::HhmmStructure;
using models::LogLikelihoodMatrix;
using models::NetworkGrammar;
using models::StateChain;
using testing::InvalidArgumentMessage;
using Model = Hhmm<GaussianDiagEmission>;
using Sequence = HhmmSequence<GaussianDiagEmission>;

// ------------------------------------------------------------------ models

HhmmActivity Activity(std::string name, std::vector<int32_t> slots, Eigen::VectorXd initial,
                      Eigen::MatrixXd transitions, Eigen::VectorXd end) {
  return {std::move(name), std::move(slots), std::move(initial), std::move(transitions),
          std::move(end)};
}

// A primitive of two production states, left to right: 0 -> 0 | 1, 1 -> 1 | exit.
StateChain TwoStateChain(double stay0, double stay1) {
  return StateChain(Eigen::Vector2d(1.0, 0.0),
                    (Eigen::Matrix2d() << stay0, 1.0 - stay0, 0.0, stay1).finished(),
                    Eigen::VectorXd(Eigen::Vector2d(0.0, 1.0 - stay1)));
}

// Two activities sharing primitive 1 (a two-state sub-chain, the tied one):
// A = [p0, p1], B = [p2, p1]; top with end probabilities. 1-D emissions.
HhmmStructure SmallStructure(double a_stay = 0.5, double shared_stay0 = 0.4) {
  std::vector<HhmmPrimitive> primitives = {{"p0", models::SingleStatePrimitiveChain()},
                                           {"p1", TwoStateChain(shared_stay0, 0.3)},
                                           {"p2", models::SingleStatePrimitiveChain()}};
  std::vector<HhmmActivity> activities = {
      Activity("A", {0, 1}, Eigen::Vector2d(0.7, 0.3),
               (Eigen::Matrix2d() << a_stay, 1.0 - a_stay - 0.1, 0.2, 0.3).finished(),
               Eigen::Vector2d(0.1, 0.5)),
      Activity("B", {2, 1}, Eigen::Vector2d(1.0, 0.0),
               (Eigen::Matrix2d() << 0.3, 0.6, 0.0, 0.0).finished(), Eigen::Vector2d(0.1, 1.0))};
  NetworkGrammar top{Eigen::Vector2d(0.6, 0.4),
                     (Eigen::Matrix2d() << 0.2, 0.5, 0.6, 0.1).finished(),
                     Eigen::VectorXd(Eigen::Vector2d(0.3, 0.3))};
  return HhmmStructure(std::move(primitives), std::move(activities), std::move(top));
}

Model SmallModel() {
  // Production states: p0 -> 0, p1 -> 1, 2; p2 -> 3.
  return Model(SmallStructure(),
               GaussianDiagEmission((Eigen::MatrixXd(4, 1) << -2.0, 0.0, 1.0, 2.5).finished(),
                                    (Eigen::MatrixXd(4, 1) << 0.5, 0.4, 0.6, 0.5).finished()));
}

// Sequences drawn from the model (models::SampleHhmm), with both levels' labels.
struct Sampled {
  FrameMatrix x;
  std::vector<int32_t> activities, primitives;
};

std::vector<Sampled> SampleMany(const Model& m, int count, int64_t max_frames, uint64_t seed) {
  std::vector<Sampled> out;
  for (int i = 0; i < count; ++i) {
    models::HhmmSample s =
        models::SampleHhmm(m, max_frames, seed * 100003 + static_cast<uint64_t>(i));
    out.push_back({std::move(s.frames), std::move(s.path.activity_labels),
                   std::move(s.path.primitive_labels)});
  }
  return out;
}

// Training sequences over `data` (which must outlive them) with the labels
// of the levels asked for.
std::vector<Sequence> Sequences(const std::vector<Sampled>& data, bool activities,
                                bool primitives) {
  std::vector<Sequence> out;
  for (const Sampled& s : data) {
    out.push_back({ConstFramesView(s.x.data(), s.x.rows(), s.x.cols()),
                   activities ? s.activities : std::vector<int32_t>{},
                   primitives ? s.primitives : std::vector<int32_t>{}});
  }
  return out;
}

double TotalLogLikelihood(const Model& m, const std::vector<Sequence>& seqs) {
  double ll = 0.0;
  for (const Sequence& s : seqs) ll += m.LogLikelihood(s.x);
  return ll;
}

// The same structure with other parameters at the non-zeros (a perturbed start).
HhmmStructure Flattened(const HhmmStructure& st) {
  auto flat = [](Eigen::MatrixXd m, Eigen::VectorXd* end) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      double n = 0;
      for (Eigen::Index j = 0; j < m.cols(); ++j) n += m(i, j) != 0.0 ? 1.0 : 0.0;
      if (end != nullptr && (*end)(i) != 0.0) n += 1.0;
      for (Eigen::Index j = 0; j < m.cols(); ++j) m(i, j) = m(i, j) != 0.0 ? 1.0 / n : 0.0;
      if (end != nullptr && (*end)(i) != 0.0) (*end)(i) = 1.0 / n;
    }
    return m;
  };
  std::vector<HhmmPrimitive> prims = st.primitives();
  for (HhmmPrimitive& p : prims) {
    Eigen::VectorXd exit = *p.chain.exit();
    Eigen::MatrixXd a = flat(p.chain.transitions(), &exit);
    p.chain = StateChain(p.chain.initial(), a, exit);
  }
  std::vector<HhmmActivity> acts = st.activities();
  for (HhmmActivity& a : acts) a.transitions = flat(a.transitions, &a.end);
  NetworkGrammar top = st.top();
  top.transitions = flat(top.transitions, top.end ? &*top.end : nullptr);
  return HhmmStructure(prims, acts, top);
}

// EM never lowers the likelihood (up to rounding, 1e-9 relative).
void ExpectMonotone(const std::vector<double>& ll) {
  ASSERT_GE(ll.size(), 2u);
  for (size_t k = 1; k < ll.size(); ++k)
    EXPECT_GE(ll[k], ll[k - 1] - 1e-9 * std::abs(ll[k - 1])) << "iteration " << k;
}

Model PerturbedSmall() {
  const Model truth = SmallModel();
  return Model(Flattened(truth.structure()),
               GaussianDiagEmission(truth.emission().means().array() + 0.4,
                                    Eigen::MatrixXd::Constant(4, 1, 1.0)));
}

// --------------------------------------------------------------- monotone EM

void ExpectMonotoneEm(bool use_labels, bool activities, bool primitives) {
  const auto data = SampleMany(SmallModel(), 30, 1000, 5);
  const auto seqs = Sequences(data, activities, primitives);
  HhmmEmOptions options;
  options.max_iterations = 12;
  options.tolerance = -1.0;
  options.use_labels = use_labels;
  const auto fit = HhmmEm(PerturbedSmall(), std::span<const Sequence>(seqs), options);
  EXPECT_EQ(fit.updates, 12);
  EXPECT_FALSE(fit.converged);
  ASSERT_EQ(fit.log_likelihoods.size(), 12u);
  ExpectMonotone(fit.log_likelihoods);
  // Without pseudo-counts the objective is the log-likelihood itself.
  EXPECT_EQ(fit.objectives, fit.log_likelihoods);
  EXPECT_GT(fit.log_likelihoods.back(), fit.log_likelihoods.front() + 1.0);
  // The trace is log p(x, labels) of the model before each update.
  std::span<const Sequence> one(seqs.data(), seqs.size());
  EXPECT_NEAR(HhmmExpectationStep(PerturbedSmall(), one, use_labels).counts.log_likelihood,
              fit.log_likelihoods.front(), 1e-9 * std::abs(fit.log_likelihoods.front()));
}

TEST(HhmmTrainingTest, UnsupervisedEmNeverLowersTheLikelihood) {
  ExpectMonotoneEm(false, true, true);  // labels present but ignored
}

TEST(HhmmTrainingTest, SupervisedEmNeverLowersTheLikelihood) { ExpectMonotoneEm(true, true, true); }

TEST(HhmmTrainingTest, SemiSupervisedEmNeverLowersTheLikelihood) {
  ExpectMonotoneEm(true, true, false);
}

// ------------------------------------------------------- MAP-EM's objective

// A categorical emission over 6 symbols for SmallStructure's 4 production
// states, and a start that is wrong about it.
Eigen::MatrixXd SymbolTable(double shift) {
  Eigen::MatrixXd p(4, 6);
  for (Eigen::Index i = 0; i < 4; ++i) {
    for (Eigen::Index m = 0; m < 6; ++m) {
      p(i, m) =
          std::exp(-std::pow(static_cast<double>(m) - 1.5 * static_cast<double>(i) - shift, 2.0));
    }
    p.row(i) /= p.row(i).sum();
  }
  return p;
}

// Maximum-likelihood EM (no pseudo-counts) run to its fixed point, then EM
// with pseudo-counts from there: the first MAP update moves off the
// likelihood's maximum, so log p(x) falls, while the objective rises at
// every update. `sequences` are unlabelled.
template <models::EmissionModel E>
void ExpectMapEmRaisesTheObjective(const Hhmm<E>& start,
                                   const std::vector<HhmmSequence<E>>& sequences,
                                   double transition_pseudo, double symbol_pseudo) {
  const std::span<const HhmmSequence<E>> seqs(sequences);
  HhmmEmOptions ml;
  ml.max_iterations = 60;
  ml.use_labels = false;
  const HhmmEmResult<E> fixed = HhmmEm(start, seqs, ml);
  HhmmEmOptions map = ml;
  map.max_iterations = 15;
  map.tolerance = -1.0;
  map.transition_pseudo_count = transition_pseudo;
  map.top_pseudo_count = transition_pseudo / 2.0;
  map.emission.pseudo_count = symbol_pseudo;
  const HhmmEmResult<E> fit = HhmmEm(fixed.model, seqs, map);
  const std::vector<double>& ll = fit.log_likelihoods;
  ASSERT_EQ(ll.size(), 15u);
  ASSERT_EQ(fit.objectives.size(), 15u);
  // The point: the log-likelihood falls (by far more than rounding) ...
  EXPECT_LT(ll[1], ll[0] - 1e-4 * std::abs(ll[0]));
  // ... the objective never does.
  ExpectMonotone(fit.objectives);
  EXPECT_GT(fit.objectives.back(), fit.objectives.front() + 1e-3);
  // Entry 0 is the start's log-likelihood plus its log-prior.
  EXPECT_NEAR(fit.objectives[0] - ll[0],
              HhmmLogPrior(fixed.model, map.update, map.transition_pseudo_count, map.emission,
                           map.top_pseudo_count),
              1e-9 * std::abs(fit.objectives[0]));
  // With the default tolerance EM does not stop at the fall: the stop rule
  // watches the objective.
  map.max_iterations = 15;
  map.tolerance = 1e-6;
  EXPECT_GT(HhmmEm(fixed.model, seqs, map).updates, 1);
}

TEST(HhmmTrainingTest, MapEmNeverLowersTheObjectiveThoughTheLikelihoodFalls) {
  const auto data = SampleMany(SmallModel(), 6, 60, 21);
  ExpectMapEmRaisesTheObjective(PerturbedSmall(), Sequences(data, false, false), 3.0, 0.0);
}

TEST(HhmmTrainingTest, MapEmWithSymbolPseudoCountsNeverLowersTheObjective) {
  using Categorical = models::CategoricalEmission;
  const Hhmm<Categorical> truth(SmallStructure(), Categorical(SymbolTable(0.0)));
  std::vector<std::vector<int32_t>> symbols;
  for (int i = 0; i < 6; ++i) {
    const models::HhmmSample s = models::SampleHhmm(truth, 60, 31 + static_cast<uint64_t>(i));
    std::vector<int32_t> x;
    for (Eigen::Index t = 0; t < s.frames.rows(); ++t)
      x.push_back(static_cast<int32_t>(s.frames(t, 0)));
    symbols.push_back(std::move(x));
  }
  std::vector<HhmmSequence<Categorical>> seqs;
  for (const auto& x : symbols) seqs.push_back({x, {}, {}});
  const Hhmm<Categorical> start(Flattened(SmallStructure()), Categorical(SymbolTable(0.7)));
  // The symbol pseudo-count alone: the fall comes from the emission's prior.
  ExpectMapEmRaisesTheObjective(start, seqs, 0.0, 2.0);
}

TEST(HhmmTrainingTest, LogPriorIsThePseudoCountsTimesTheLogsOfTheNonZeros) {
  // SmallStructure's values (see it above); p0 and p2 have one state (their
  // initial and exit are 1: log 1 = 0), B's second row is [0 0 | 1].
  const double a = 0.5, b = 2.0, c = 1.5;
  const double top = std::log(0.6) + std::log(0.4) +                    // pi^2
                     std::log(0.2) + std::log(0.5) + std::log(0.3) +    // [A^2 | end] row 0
                     std::log(0.6) + std::log(0.1) + std::log(0.3);     // row 1
  const double act_a = std::log(0.7) + std::log(0.3) +                  // pi^1_A
                       std::log(0.5) + std::log(0.4) + std::log(0.1) +  // row 0
                       std::log(0.2) + std::log(0.3) + std::log(0.5);   // row 1
  const double act_b = std::log(0.3) + std::log(0.6) + std::log(0.1);   // row 0 only
  const double shared = std::log(0.4) + std::log(0.6) + std::log(0.3) + std::log(0.7);  // p1
  const Model m = SmallModel();
  models::EmissionTrainingOptions emission;
  emission.pseudo_count = c;  // no prior on a Gaussian emission
  EXPECT_NEAR(HhmmLogPrior(m, HhmmUpdate{}, a, emission, b), b * top + a * (act_a + act_b + shared),
              1e-12);
  // Without top_pseudo_count the top level takes the transition pseudo-count.
  EXPECT_NEAR(HhmmLogPrior(m, HhmmUpdate{}, a, emission), a * (top + act_a + act_b + shared),
              1e-12);
  // Frozen groups carry no prior: the M-step adds nothing to them.
  HhmmUpdate frozen;
  frozen.top = false;
  frozen.primitives = false;
  EXPECT_NEAR(HhmmLogPrior(m, frozen, a, emission, b), a * (act_a + act_b), 1e-12);
  EXPECT_EQ(HhmmLogPrior(m, HhmmUpdate{}, 0.0, emission, 0.0), 0.0);
  // A categorical emission: every entry of the table gets the symbol pseudo-count.
  using Categorical = models::CategoricalEmission;
  Eigen::MatrixXd table(4, 2);
  table << 0.5, 0.5, 0.25, 0.75, 0.9, 0.1, 1.0 / 3.0, 2.0 / 3.0;
  const Hhmm<Categorical> cat(SmallStructure(), Categorical(table));
  const double symbols = 2.0 * std::log(0.5) + std::log(0.25) + std::log(0.75) + std::log(0.9) +
                         std::log(0.1) + std::log(1.0 / 3.0) + std::log(2.0 / 3.0);
  EXPECT_NEAR(HhmmLogPrior(cat, HhmmUpdate{}, 0.0, emission, 0.0), c * symbols, 1e-12);
  HhmmUpdate no_emission;
  no_emission.emission = false;
  EXPECT_EQ(HhmmLogPrior(cat, no_emission, 0.0, emission, 0.0), 0.0);
  // A zero symbol probability that the pseudo-count is added to: -inf.
  table.row(0) << 1.0, 0.0;
  const Hhmm<Categorical> zero(SmallStructure(), Categorical(table));
  EXPECT_EQ(HhmmLogPrior(zero, HhmmUpdate{}, 0.0, emission, 0.0),
            -std::numeric_limits<double>::infinity());
  emission.pseudo_count = -1.0;
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLogPrior(cat, HhmmUpdate{}, 0.0, emission, 0.0); }),
              ::testing::HasSubstr("symbol pseudo-count -1"));
}

// ------------------------------------------- brute force: the tied update by hand

// Every path of the H-DBN over T frames (event by event, so that a product
// state reached by different events counts each), with the counts it adds.
struct PathCounts {
  double probability = 1.0;              // P(path) without emissions
  std::vector<Eigen::Index> production;  // per frame
  HhmmCounts counts;
  // The same counts of the events inside each parent (activity).
  std::vector<HhmmCounts> per_parent;
};

void Enumerate(const HhmmStructure& st, int frames, std::vector<PathCounts>& out) {
  const auto& acts = st.activities();
  const auto& prims = st.primitives();
  const NetworkGrammar& top = st.top();
  std::function<void(PathCounts, Eigen::Index, Eigen::Index, Eigen::Index)> step;
  // Enters slot s2 of activity k2 (its primitive's entry states).
  auto enter = [&](const PathCounts& next, Eigen::Index k2, Eigen::Index s2) {
    const Eigen::Index p2 = acts[k2].slots[s2];
    for (Eigen::Index q2 = 0; q2 < prims[p2].chain.num_states(); ++q2) {
      const double pi = prims[p2].chain.initial()(q2);
      if (pi == 0) continue;
      PathCounts entered = next;
      entered.probability *= pi;
      entered.counts.primitive_initial[p2](q2) += 1;
      entered.per_parent[k2].primitive_initial[p2](q2) += 1;
      step(std::move(entered), k2, s2, q2);
    }
  };
  step = [&](PathCounts path, Eigen::Index k, Eigen::Index s, Eigen::Index q) {
    const Eigen::Index p = acts[k].slots[s];
    path.production.push_back(st.production_offset(p) + q);
    const StateChain& chain = prims[p].chain;
    if (static_cast<int>(path.production.size()) == frames) {
      // Every level ends after the last frame (the top has end probabilities).
      const double ends = acts[k].end(s) * (*top.end)(k);
      path.probability *= ends * chain.exit()->coeff(q);
      path.counts.primitive_exit[p](q) += 1;
      path.per_parent[k].primitive_exit[p](q) += 1;
      path.counts.activity_end[k](s) += 1;
      path.counts.top_end(k) += 1;
      if (path.probability > 0) out.push_back(std::move(path));
      return;
    }
    for (Eigen::Index q2 = 0; q2 < chain.num_states(); ++q2) {
      const double a = chain.transitions()(q, q2);
      if (a == 0) continue;
      PathCounts next = path;
      next.probability *= a;
      next.counts.primitive_transitions[p](q, q2) += 1;
      next.per_parent[k].primitive_transitions[p](q, q2) += 1;
      step(std::move(next), k, s, q2);
    }
    PathCounts exited = path;
    exited.probability *= (*chain.exit())(q);
    exited.counts.primitive_exit[p](q) += 1;
    exited.per_parent[k].primitive_exit[p](q) += 1;
    if (exited.probability == 0) return;
    for (Eigen::Index s2 = 0; s2 < static_cast<Eigen::Index>(acts[k].slots.size()); ++s2) {
      const double a = acts[k].transitions(s, s2);
      if (a == 0) continue;
      PathCounts next = exited;
      next.probability *= a;
      next.counts.activity_transitions[k](s, s2) += 1;
      enter(std::move(next), k, s2);
    }
    PathCounts ended = exited;
    ended.probability *= acts[k].end(s);
    ended.counts.activity_end[k](s) += 1;
    if (ended.probability == 0) return;
    for (Eigen::Index k2 = 0; k2 < st.num_activities(); ++k2) {
      const double a = top.transitions(k, k2);
      if (a == 0) continue;
      for (Eigen::Index s2 = 0; s2 < static_cast<Eigen::Index>(acts[k2].slots.size()); ++s2) {
        const double pi = acts[k2].initial(s2);
        if (pi == 0) continue;
        PathCounts next = ended;
        next.probability *= a * pi;
        next.counts.top_transitions(k, k2) += 1;
        next.counts.activity_initial[k2](s2) += 1;
        enter(std::move(next), k2, s2);
      }
    }
  };
  for (Eigen::Index k = 0; k < st.num_activities(); ++k) {
    for (Eigen::Index s = 0; s < static_cast<Eigen::Index>(acts[k].slots.size()); ++s) {
      const double pi = top.initial(k) * acts[k].initial(s);
      if (pi == 0) continue;
      PathCounts start;
      start.probability = pi;
      start.counts = HhmmCounts::Zero(st);
      start.per_parent.assign(static_cast<size_t>(st.num_activities()), HhmmCounts::Zero(st));
      start.counts.top_initial(k) += 1;
      start.counts.activity_initial[k](s) += 1;
      enter(start, k, s);
    }
  }
}

// Expected counts (posterior-weighted) by enumeration, in total and per
// parent activity, and P(production state j at t | x).
struct BruteForce {
  double log_likelihood = 0;
  HhmmCounts counts;
  std::vector<HhmmCounts> per_parent;
  Eigen::MatrixXd gamma;  // T x P
};

BruteForce Expected(const Model& m, const FrameMatrix& x) {
  const HhmmStructure& st = m.structure();
  std::vector<PathCounts> paths;
  Enumerate(st, static_cast<int>(x.rows()), paths);
  LogLikelihoodMatrix b;
  m.emission().LogLikelihood(ConstFramesView(x.data(), x.rows(), x.cols()), b);
  std::vector<double> joint(paths.size());
  double total = 0;
  for (size_t i = 0; i < paths.size(); ++i) {
    double lik = paths[i].probability;
    for (Eigen::Index t = 0; t < x.rows(); ++t) lik *= std::exp(b(t, paths[i].production[t]));
    joint[i] = lik;
    total += lik;
  }
  BruteForce out;
  out.log_likelihood = std::log(total);
  out.counts = HhmmCounts::Zero(st);
  out.per_parent.assign(static_cast<size_t>(st.num_activities()), HhmmCounts::Zero(st));
  out.gamma = Eigen::MatrixXd::Zero(x.rows(), st.num_production_states());
  for (size_t i = 0; i < paths.size(); ++i) {
    const double w = joint[i] / total;
    HhmmCounts scaled = HhmmCounts::Zero(st);
    scaled.Interpolate(paths[i].counts, w);  // = w * counts
    out.counts.Merge(scaled);
    for (size_t k = 0; k < out.per_parent.size(); ++k) {
      HhmmCounts own = HhmmCounts::Zero(st);
      own.Interpolate(paths[i].per_parent[k], w);
      out.per_parent[k].Merge(own);
    }
    for (Eigen::Index t = 0; t < x.rows(); ++t) out.gamma(t, paths[i].production[t]) += w;
  }
  return out;
}

TEST(HhmmTrainingTest, TiedEmMatchesTheUpdateDerivedByHandFromEnumeratedPaths) {
  const Model model = SmallModel();
  // Short sequences (T = 4 and 5: a few thousand paths each) that make the
  // shared primitive p1 last long in B (after p2, near 2.5) and briefly in A
  // (after p0, near -2), so that each parent alone would give another update.
  std::vector<FrameMatrix> xs;
  for (const std::vector<double>& v : std::vector<std::vector<double>>{
           {2.5, 0.0, 0.1, -0.1, 1.0}, {-2.0, 0.0, 1.0, 1.1}, {-2.1, -1.9, 0.2, 0.9}}) {
    xs.push_back(Eigen::Map<const FrameMatrix>(v.data(), static_cast<Eigen::Index>(v.size()), 1));
  }
  std::vector<Sequence> seqs;
  for (const FrameMatrix& x : xs) seqs.push_back({ConstFramesView(x.data(), x.rows(), 1), {}, {}});
  const HhmmStatistics<GaussianDiagEmission> stats =
      HhmmExpectationStep(model, std::span<const Sequence>(seqs), false);

  HhmmCounts expected = HhmmCounts::Zero(model.structure());
  std::vector<HhmmCounts> parents(2, HhmmCounts::Zero(model.structure()));
  Eigen::VectorXd w = Eigen::VectorXd::Zero(4), wx = w, wxx = w;
  double ll = 0;
  for (const FrameMatrix& x : xs) {
    const BruteForce bf = Expected(model, x);
    ll += bf.log_likelihood;
    expected.Merge(bf.counts);
    for (size_t k = 0; k < 2; ++k) parents[k].Merge(bf.per_parent[k]);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      for (Eigen::Index j = 0; j < 4; ++j) {
        w(j) += bf.gamma(t, j);
        wx(j) += bf.gamma(t, j) * x(t, 0);
        wxx(j) += bf.gamma(t, j) * x(t, 0) * x(t, 0);
      }
    }
  }
  // The E-step against the enumeration.
  const HhmmCounts& c = stats.counts;
  EXPECT_NEAR(c.log_likelihood, ll, 1e-10 * std::abs(ll));
  EXPECT_TRUE(c.top_initial.isApprox(expected.top_initial, 1e-10));
  EXPECT_TRUE(c.top_transitions.isApprox(expected.top_transitions, 1e-10));
  EXPECT_TRUE(c.top_end.isApprox(expected.top_end, 1e-10));
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_TRUE(c.activity_initial[k].isApprox(expected.activity_initial[k], 1e-10)) << k;
    EXPECT_TRUE(c.activity_transitions[k].isApprox(expected.activity_transitions[k], 1e-10)) << k;
    EXPECT_TRUE(c.activity_end[k].isApprox(expected.activity_end[k], 1e-10)) << k;
  }
  for (size_t p = 0; p < 3; ++p) {
    EXPECT_TRUE(c.primitive_initial[p].isApprox(expected.primitive_initial[p], 1e-10)) << p;
    EXPECT_TRUE(c.primitive_transitions[p].isApprox(expected.primitive_transitions[p], 1e-10)) << p;
    EXPECT_TRUE(c.primitive_exit[p].isApprox(expected.primitive_exit[p], 1e-10)) << p;
  }

  // The M-step by hand. Shared primitive p1 (states 0, 1): its counts are the
  // sum over parents A and B; the left-to-right zeros stay zero.
  const Model next = HhmmMaximizationStep(model, stats, HhmmUpdate{}, 0.0, {});
  const Eigen::MatrixXd n01 =
      parents[0].primitive_transitions[1] + parents[1].primitive_transitions[1];
  const Eigen::VectorXd exit1 = parents[0].primitive_exit[1] + parents[1].primitive_exit[1];
  const StateChain& shared = next.structure().primitives()[1].chain;
  const double row0 = n01(0, 0) + n01(0, 1);
  const double row1 = n01(1, 1) + exit1(1);
  EXPECT_NEAR(shared.transitions()(0, 0), n01(0, 0) / row0, 1e-10);
  EXPECT_NEAR(shared.transitions()(0, 1), n01(0, 1) / row0, 1e-10);
  EXPECT_NEAR(shared.transitions()(1, 1), n01(1, 1) / row1, 1e-10);
  EXPECT_NEAR((*shared.exit())(1), exit1(1) / row1, 1e-10);
  EXPECT_EQ(shared.transitions()(1, 0), 0.0);
  EXPECT_EQ((*shared.exit())(0), 0.0);
  EXPECT_EQ(shared.initial()(1), 0.0);
  // Each parent alone would give another update: the tie is what is tested.
  for (size_t k = 0; k < 2; ++k) {
    const Eigen::MatrixXd& own = parents[k].primitive_transitions[1];
    EXPECT_GT(std::abs(own(0, 0) / (own(0, 0) + own(0, 1)) - shared.transitions()(0, 0)), 0.02)
        << k;
  }
  // Activity A: rows of [A^1 | end] together; B's structural zeros stay.
  const auto& a = next.structure().activities()[0];
  const double a0 = expected.activity_transitions[0].row(0).sum() + expected.activity_end[0](0);
  EXPECT_NEAR(a.transitions(0, 0), expected.activity_transitions[0](0, 0) / a0, 1e-10);
  EXPECT_NEAR(a.end(0), expected.activity_end[0](0) / a0, 1e-10);
  EXPECT_NEAR(a.initial(1), expected.activity_initial[0](1) / expected.activity_initial[0].sum(),
              1e-10);
  const auto& b = next.structure().activities()[1];
  EXPECT_EQ(b.transitions(1, 0), 0.0);
  EXPECT_EQ(b.initial(1), 0.0);
  EXPECT_EQ(b.end(1), 1.0);  // the only non-zero of its row
  // Top: [A^2 | end] rows.
  const NetworkGrammar& top = next.structure().top();
  const double t1 = expected.top_transitions.row(1).sum() + expected.top_end(1);
  EXPECT_NEAR(top.transitions(1, 0), expected.top_transitions(1, 0) / t1, 1e-10);
  EXPECT_NEAR((*top.end)(1), expected.top_end(1) / t1, 1e-10);
  EXPECT_NEAR(top.initial(0), expected.top_initial(0) / expected.top_initial.sum(), 1e-10);
  // Emission: the shared primitive's states pool their frames over both parents.
  for (Eigen::Index j = 0; j < 4; ++j) {
    const double mean = wx(j) / w(j);
    EXPECT_NEAR(next.emission().means()(j, 0), mean, 1e-10) << j;
    EXPECT_NEAR(next.emission().variances()(j, 0), wxx(j) / w(j) - mean * mean, 1e-10) << j;
  }
}

// ---------------------------------------------- recovery of a two-level model

// Seed 000's shape: 3 activities and 2 free primitives (APPRH, RETRT: activities
// of one slot), 6 single-state primitives of which GRASP and TILT are shared.
enum : int32_t { kApprh, kRetrt, kGrasp, kTilt, kPush, kSip };
enum : int32_t { kPour, kShift, kDrink, kApprhActivity, kRetrtActivity };

HhmmActivity TwoSlots(std::string name, int32_t a, int32_t b, double stay0, double stay1) {
  return Activity(std::move(name), {a, b}, Eigen::Vector2d(1.0, 0.0),
                  (Eigen::Matrix2d() << stay0, 1.0 - stay0, 0.0, stay1).finished(),
                  Eigen::Vector2d(0.0, 1.0 - stay1));
}

HhmmActivity Free(std::string name, int32_t p, double stay) {
  return Activity(std::move(name), {p}, Eigen::VectorXd::Ones(1),
                  Eigen::MatrixXd::Constant(1, 1, stay), Eigen::VectorXd::Constant(1, 1.0 - stay));
}

Model RecoveryTruth() {
  std::vector<HhmmPrimitive> primitives;
  for (const char* name : {"APPRH", "RETRT", "GRASP", "TILT", "PUSH", "SIP"})
    primitives.push_back({name, models::SingleStatePrimitiveChain()});
  std::vector<HhmmActivity> activities = {TwoSlots("POUR", kGrasp, kTilt, 0.8, 0.8),
                                          TwoSlots("SHIFT", kGrasp, kPush, 0.75, 0.85),
                                          TwoSlots("DRINK", kTilt, kSip, 0.85, 0.75),
                                          Free("APPRH", kApprh, 0.7), Free("RETRT", kRetrt, 0.65)};
  Eigen::MatrixXd a2 = Eigen::MatrixXd::Zero(5, 5);
  a2.row(kApprhActivity) << 0.4, 0.35, 0.25, 0.0, 0.0;
  a2(kPour, kRetrtActivity) = a2(kShift, kRetrtActivity) = a2(kDrink, kRetrtActivity) = 1.0;
  a2(kRetrtActivity, kApprhActivity) = 0.6;
  Eigen::VectorXd end = Eigen::VectorXd::Zero(5);
  end(kRetrtActivity) = 0.4;
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(5);
  initial(kApprhActivity) = 1.0;
  Eigen::MatrixXd means(6, 2);
  for (int p = 0; p < 6; ++p)
    means.row(p) << 2.0 * std::cos(p * M_PI / 3.0), 2.0 * std::sin(p * M_PI / 3.0);
  return Model(
      HhmmStructure(std::move(primitives), std::move(activities), NetworkGrammar{initial, a2, end}),
      GaussianDiagEmission(means, Eigen::MatrixXd::Constant(6, 2, 0.15)));
}

Model RecoveryStart(const Model& truth) {
  Eigen::MatrixXd means = truth.emission().means();
  means.col(0).array() += 0.5;
  means.col(1).array() -= 0.4;
  return Model(Flattened(truth.structure()),
               GaussianDiagEmission(means, Eigen::MatrixXd::Constant(6, 2, 0.5)));
}

// The largest difference of any structure parameter between two models of
// one shape.
double StructureDistance(const HhmmStructure& a, const HhmmStructure& b) {
  double d = (a.top().initial - b.top().initial).cwiseAbs().maxCoeff();
  d = std::max(d, (a.top().transitions - b.top().transitions).cwiseAbs().maxCoeff());
  d = std::max(d, (*a.top().end - *b.top().end).cwiseAbs().maxCoeff());
  for (size_t k = 0; k < a.activities().size(); ++k) {
    const HhmmActivity &x = a.activities()[k], &y = b.activities()[k];
    d = std::max(d, (x.initial - y.initial).cwiseAbs().maxCoeff());
    d = std::max(d, (x.transitions - y.transitions).cwiseAbs().maxCoeff());
    d = std::max(d, (x.end - y.end).cwiseAbs().maxCoeff());
  }
  return d;
}

double MeanDistance(const Model& a, const Model& b) {
  return (a.emission().means() - b.emission().means()).cwiseAbs().maxCoeff();
}

// Frame accuracy of the primitives decoded without labels (the most probable
// primitive of each frame).
double PrimitiveAccuracy(const Model& m, const std::vector<Sampled>& data) {
  int64_t right = 0, total = 0;
  for (const Sampled& s : data) {
    const models::HhmmPosteriors post =
        m.Posterior(ConstFramesView(s.x.data(), s.x.rows(), s.x.cols()));
    for (size_t t = 0; t < s.primitives.size(); ++t) {
      Eigen::Index best = 0;
      post.primitives.row(static_cast<Eigen::Index>(t)).maxCoeff(&best);
      right += best == s.primitives[t];
      total += 1;
    }
  }
  return static_cast<double>(right) / static_cast<double>(total);
}

TEST(HhmmTrainingTest, SupervisedEstimateRecoversTheGeneratingModel) {
  const Model truth = RecoveryTruth();
  const auto data = SampleMany(truth, 200, 400, 42);
  const auto seqs = Sequences(data, true, true);
  const Model start = RecoveryStart(truth);
  const Model fit = EstimateHhmmFromLabels(start.structure(), std::span<const Sequence>(seqs),
                                           start.emission(), {});
  EXPECT_LT(StructureDistance(fit.structure(), truth.structure()), 0.05);
  EXPECT_LT(MeanDistance(fit, truth), 0.05);
  EXPECT_LT((fit.emission().variances() - truth.emission().variances()).cwiseAbs().maxCoeff(),
            0.03);
  // Structural zeros of the template stay zero.
  EXPECT_EQ(fit.structure().top().transitions(kPour, kShift), 0.0);
  EXPECT_EQ(fit.structure().activities()[kPour].transitions(1, 0), 0.0);
  // Supervised EM from it (both levels labelled: the path is known) is a
  // fixed point up to rounding.
  HhmmEmOptions options;
  options.max_iterations = 2;
  options.tolerance = -1.0;
  const auto em = HhmmEm(fit, std::span<const Sequence>(seqs), options);
  EXPECT_LT(StructureDistance(em.model.structure(), fit.structure()), 1e-9);
  EXPECT_LT(MeanDistance(em.model, fit), 1e-9);
}

TEST(HhmmTrainingTest, SemiSupervisedEmRecoversThePrimitivesFromActivityLabels) {
  const Model truth = RecoveryTruth();
  const auto data = SampleMany(truth, 200, 400, 42);
  const auto seqs = Sequences(data, true, false);
  // A start whose means are turned by 40 degrees (of the 60 between
  // neighbours): most frames are nearer another primitive's mean.
  const Model flat = RecoveryStart(truth);
  const double c = std::cos(40.0 * M_PI / 180.0), s = std::sin(40.0 * M_PI / 180.0);
  Eigen::MatrixXd turned = truth.emission().means() * (Eigen::Matrix2d() << c, s, -s, c).finished();
  const Model start(flat.structure(), GaussianDiagEmission(turned, flat.emission().variances()));
  const auto held_out = SampleMany(truth, 40, 400, 44);
  HhmmEmOptions options;
  options.max_iterations = 30;
  const auto fit = HhmmEm(start, std::span<const Sequence>(seqs), options);
  ExpectMonotone(fit.log_likelihoods);
  EXPECT_LT(PrimitiveAccuracy(start, held_out), 0.7);  // the start is wrong enough to matter
  EXPECT_GE(PrimitiveAccuracy(fit.model, held_out), 0.95);
  EXPECT_LT(MeanDistance(fit.model, truth), 0.05);
  EXPECT_LT(StructureDistance(fit.model.structure(), truth.structure()), 0.05);
}

// ------------------------------------------------------------ thread count

TEST(HhmmTrainingTest, ThreadCountChangesNothing) {
  const auto data = SampleMany(SmallModel(), 150, 30, 8);
  const auto seqs = Sequences(data, true, false);
  auto run = [&](int threads) {
    const int saved = omp_get_max_threads();
    omp_set_num_threads(threads);
    HhmmEmOptions options;
    options.max_iterations = 3;
    options.tolerance = -1.0;
    auto fit = HhmmEm(PerturbedSmall(), std::span<const Sequence>(seqs), options);
    auto stats = HhmmExpectationStep(fit.model, std::span<const Sequence>(seqs), true);
    omp_set_num_threads(saved);
    return std::make_pair(std::move(fit), std::move(stats));
  };
  const auto [one, one_stats] = run(1);
  const auto [two, two_stats] = run(2);
  EXPECT_EQ(one.log_likelihoods, two.log_likelihoods);
  EXPECT_EQ(one_stats.counts.log_likelihood, two_stats.counts.log_likelihood);
  EXPECT_EQ(one_stats.counts.top_transitions, two_stats.counts.top_transitions);
  for (size_t k = 0; k < 2; ++k)
    EXPECT_EQ(one_stats.counts.activity_transitions[k], two_stats.counts.activity_transitions[k]);
  EXPECT_EQ(one_stats.counts.primitive_transitions[1], two_stats.counts.primitive_transitions[1]);
  EXPECT_EQ(one.model.emission().means(), two.model.emission().means());
  EXPECT_EQ(one.model.emission().variances(), two.model.emission().variances());
  EXPECT_EQ(one.model.structure().activities()[0].transitions,
            two.model.structure().activities()[0].transitions);
  EXPECT_EQ(one.model.structure().primitives()[1].chain.transitions(),
            two.model.structure().primitives()[1].chain.transitions());
}

TEST(HhmmTrainingTest, ProcessCountChangesNothing) {
  // 70 sequences: 64 chunks of one or two, spread unevenly over the ranks
  // (docs/distributed.md); the EM is the same bits as one process.
  const auto data = SampleMany(SmallModel(), 70, 20, 8);
  const auto seqs = Sequences(data, true, false);
  const std::span<const Sequence> span(seqs);
  HhmmEmOptions options;
  options.max_iterations = 3;
  options.tolerance = -1.0;
  const auto alone = HhmmEm(PerturbedSmall(), span, options);
  for (int ranks : {2, 3, 5}) {
    const auto fits =
        OnRanks<std::optional<HhmmEmResult<GaussianDiagEmission>>>(ranks, [&](Communicator& c) {
          HhmmEmOptions o = options;
          o.communicator = &c;
          return std::optional(HhmmEm(PerturbedSmall(), span, o));
        });
    for (const auto& fit : fits) {
      EXPECT_EQ(fit->log_likelihoods, alone.log_likelihoods) << ranks;
      EXPECT_EQ(fit->model.emission().means(), alone.model.emission().means()) << ranks;
      EXPECT_EQ(fit->model.emission().variances(), alone.model.emission().variances()) << ranks;
      EXPECT_EQ(fit->model.structure().activities()[0].transitions,
                alone.model.structure().activities()[0].transitions)
          << ranks;
      EXPECT_EQ(fit->model.structure().primitives()[1].chain.transitions(),
                alone.model.structure().primitives()[1].chain.transitions())
          << ranks;
    }
  }
  // An empty sequence on rank 1 of 3: every rank throws the one-process error.
  std::vector<Sequence> bad;
  for (size_t i = 0; i < seqs.size(); ++i) {
    bad.push_back(i == 40 ? Sequence{ConstFramesView(nullptr, 0, 1), {}, {}} : seqs[i]);
  }
  std::string message;
  try {
    HhmmExpectationStep(PerturbedSmall(), std::span<const Sequence>(bad), true);
  } catch (const InvalidArgument& e) {
    message = e.what();
  }
  ASSERT_THAT(message, ::testing::StartsWith("sequence 40: "));
  const auto messages = OnRanks<std::string>(3, [&](Communicator& c) -> std::string {
    try {
      HhmmExpectationStep(PerturbedSmall(), std::span<const Sequence>(bad), true, &c);
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "no error";
  });
  for (const auto& m : messages) EXPECT_EQ(m, message);
}

// ----------------------------------------------------- frozen groups, errors

TEST(HhmmTrainingTest, FrozenGroupsStayFixedAndZerosStayZero) {
  const auto data = SampleMany(SmallModel(), 20, 40, 9);
  const auto seqs = Sequences(data, false, false);
  const Model start = PerturbedSmall();
  HhmmEmOptions options;
  options.max_iterations = 3;
  options.tolerance = -1.0;
  options.update.top = false;
  options.update.emission = false;
  options.transition_pseudo_count = 0.5;
  const auto fit = HhmmEm(start, std::span<const Sequence>(seqs), options);
  const HhmmStructure& a = fit.model.structure();
  const HhmmStructure& b = start.structure();
  EXPECT_EQ(a.top().transitions, b.top().transitions);
  EXPECT_EQ(*a.top().end, *b.top().end);
  EXPECT_EQ(fit.model.emission().means(), start.emission().means());
  EXPECT_NE(a.activities()[0].transitions, b.activities()[0].transitions);
  EXPECT_NE(a.primitives()[1].chain.transitions(), b.primitives()[1].chain.transitions());
  // Pseudo-counts only on structural non-zeros.
  EXPECT_EQ(a.activities()[1].transitions(1, 0), 0.0);
  EXPECT_EQ(a.activities()[1].initial(1), 0.0);
  EXPECT_EQ(a.primitives()[1].chain.transitions()(1, 0), 0.0);
  EXPECT_EQ((*a.primitives()[1].chain.exit())(0), 0.0);
  EXPECT_EQ((*a.primitives()[0].chain.exit())(0), 1.0);
}

TEST(HhmmTrainingTest, RowsWithoutDataKeepTheirValues) {
  // Only activity A's data (labels force it): B's rows keep their values.
  const auto data = SampleMany(SmallModel(), 20, 40, 10);
  std::vector<Sequence> seqs;
  for (const Sampled& s : data) {
    const auto x = ConstFramesView(s.x.data(), s.x.rows(), s.x.cols());
    seqs.push_back({x, std::vector<int32_t>(s.activities.size(), 0), {}});
  }
  const Model start = PerturbedSmall();
  const auto stats = HhmmExpectationStep(start, std::span<const Sequence>(seqs), true);
  EXPECT_EQ(stats.counts.activity_transitions[1].sum(), 0.0);
  const Model next = HhmmMaximizationStep(start, stats, {}, 0.0, {});
  EXPECT_EQ(next.structure().activities()[1].transitions,
            start.structure().activities()[1].transitions);
  EXPECT_EQ(next.structure().activities()[1].end, start.structure().activities()[1].end);
  EXPECT_EQ(next.emission().means()(3, 0), start.emission().means()(3, 0));  // p2: B only
  EXPECT_TRUE(next.emission().means().allFinite());
}

TEST(HhmmTrainingTest, InvalidInputIsRejectedNamingTheSequence) {
  const Model m = SmallModel();
  const auto data = SampleMany(m, 3, 20, 11);
  auto seqs = Sequences(data, true, true);
  EXPECT_THAT(
      InvalidArgumentMessage([&] { HhmmExpectationStep(m, std::span<const Sequence>(), false); }),
      ::testing::HasSubstr("no training sequences"));
  seqs[1].activities.pop_back();
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { HhmmExpectationStep(m, std::span<const Sequence>(seqs), true); }),
              ::testing::HasSubstr("sequence 1:"));
  const FrameMatrix empty(0, 1);
  std::vector<Sequence> with_empty;
  with_empty.push_back(seqs[0]);
  with_empty.push_back({ConstFramesView(empty.data(), 0, 1), {}, {}});
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { HhmmExpectationStep(m, std::span<const Sequence>(with_empty), false); }),
              ::testing::HasSubstr("sequence 1: empty sequence"));
  seqs = Sequences(data, true, true);
  HhmmEmOptions options;
  options.max_iterations = -1;
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmEm(m, std::span<const Sequence>(seqs), options); }),
              ::testing::HasSubstr("max_iterations -1"));
  options.max_iterations = 1;
  options.tolerance = std::nan("");
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmEm(m, std::span<const Sequence>(seqs), options); }),
              ::testing::HasSubstr("tolerance is NaN"));
  options.tolerance = 1e-6;
  options.transition_pseudo_count = -1.0;
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmEm(m, std::span<const Sequence>(seqs), options); }),
              ::testing::HasSubstr("pseudo-count -1"));
}

// ------------------------------------------------ estimation from labels

TEST(HhmmTrainingTest, EstimateFromLabelsCountsTheLabelRuns) {
  const Model truth = RecoveryTruth();
  // APPRH x2 | POUR: GRASP x3, TILT x2 | RETRT | APPRH | SHIFT: GRASP, PUSH x2 |
  // RETRT x2 | APPRH | DRINK: TILT, SIP | RETRT (end). The APPRH/RETRT frames'
  // activity labels are left out: free primitives complete them.
  const std::vector<int32_t> primitives = {kApprh, kApprh, kGrasp, kGrasp, kGrasp, kTilt,
                                           kTilt,  kRetrt, kApprh, kGrasp, kPush,  kPush,
                                           kRetrt, kRetrt, kApprh, kTilt,  kSip,   kRetrt};
  const int32_t u = kUnlabelled;
  const std::vector<int32_t> activities = {u,     u, kPour, kPour,  kPour,  kPour,
                                           kPour, u, u,     kShift, kShift, kShift,
                                           u,     u, u,     kDrink, kDrink, u};
  FrameMatrix x(18, 2);
  for (Eigen::Index t = 0; t < 18; ++t) x.row(t) << static_cast<double>(t), 0.5 * t;
  const std::vector<Sequence> seqs = {{ConstFramesView(x.data(), 18, 2), activities, primitives}};
  const Model fit = EstimateHhmmFromLabels(truth.structure(), std::span<const Sequence>(seqs),
                                           truth.emission(), {});
  const HhmmStructure& st = fit.structure();
  EXPECT_DOUBLE_EQ(st.activities()[kApprhActivity].transitions(0, 0), 1.0 / 4.0);  // 1 stay, 3 ends
  EXPECT_DOUBLE_EQ(st.activities()[kRetrtActivity].end(0), 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(st.activities()[kPour].transitions(0, 0), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(st.activities()[kPour].transitions(1, 1), 1.0 / 2.0);
  EXPECT_DOUBLE_EQ(st.activities()[kShift].transitions(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(st.top().transitions(kApprhActivity, kPour), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(st.top().transitions(kRetrtActivity, kApprhActivity), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ((*st.top().end)(kRetrtActivity), 1.0 / 3.0);
  // GRASP is shared by POUR and SHIFT: its frames 2, 3, 4 and 9 pool.
  EXPECT_DOUBLE_EQ(fit.emission().means()(kGrasp, 0), (2.0 + 3.0 + 4.0 + 9.0) / 4.0);
  EXPECT_DOUBLE_EQ(fit.emission().means()(kSip, 1), 0.5 * 16.0);

  auto with = [&](std::vector<int32_t> acts, std::vector<int32_t> prims) {
    const std::vector<Sequence> one = {{ConstFramesView(x.data(), 18, 2), acts, prims}};
    return InvalidArgumentMessage([&] {
      EstimateHhmmFromLabels(truth.structure(), std::span<const Sequence>(one), truth.emission(),
                             {});
    });
  };
  std::vector<int32_t> bad = activities;
  bad[3] = u;
  EXPECT_THAT(with(bad, primitives), ::testing::HasSubstr("sequence 0: frame 3 is unlabelled"));
  bad = primitives;
  bad[3] = kSip;
  EXPECT_THAT(with(activities, bad), ::testing::HasSubstr("no slot for it"));
  bad = primitives;
  bad[7] = kApprh;  // POUR -> APPRH: the grammar forbids it
  EXPECT_THAT(with(activities, bad), ::testing::HasSubstr("forbids"));
  // The first cycle only (APPRH, POUR, RETRT): PUSH and SIP have no frames.
  const std::vector<Sequence> first = {{ConstFramesView(x.data(), 8, 2),
                                        {activities.begin(), activities.begin() + 8},
                                        {primitives.begin(), primitives.begin() + 8}}};
  EXPECT_THAT(InvalidArgumentMessage([&] {
                EstimateHhmmFromLabels(truth.structure(), std::span<const Sequence>(first),
                                       truth.emission(), {});
              }),
              ::testing::HasSubstr("primitive 'PUSH' has no labelled frames"));
}

TEST(HhmmTrainingTest, PerChunkEstimateMergesToTheWholeDataEstimateForAnyProcessCount) {
  // 70 labelled sequences in 8 fixed chunks: the chunks' counts and emission
  // sums merged in chunk order are the one running estimate (the counts
  // exactly, the sums up to the order of additions), and the same bits for
  // 1 to 5 ranks, each holding only its chunks' sequences (docs/distributed.md).
  const Model truth = RecoveryTruth();
  const Model start = RecoveryStart(truth);
  const auto data = SampleMany(truth, 70, 400, 11);
  const auto seqs = Sequences(data, true, true);
  const std::span<const Sequence> all(seqs);
  constexpr size_t kChunks = 8;
  auto estimate = [&](std::span<const Sequence> sequences, int rank, int ranks, Communicator* c) {
    HhmmLabelChunks chunks{
        .chunks = kChunks,
        .first_chunk = static_cast<size_t>(rank) * kChunks / static_cast<size_t>(ranks)};
    const size_t last = static_cast<size_t>(rank + 1) * kChunks / static_cast<size_t>(ranks);
    chunks.first_sequence = ChunkBegin(chunks.first_chunk, seqs.size(), kChunks);
    for (size_t k = chunks.first_chunk; k < last; ++k) {
      chunks.ends.push_back(ChunkBegin(k + 1, seqs.size(), kChunks) - chunks.first_sequence);
    }
    return EstimateHhmmFromLabels(
        start.structure(),
        sequences.subspan(chunks.first_sequence, chunks.ends.empty() ? 0 : chunks.ends.back()),
        chunks, start.emission(), {.transition_pseudo_count = 0.5, .communicator = c});
  };
  const Model whole = EstimateHhmmFromLabels(start.structure(), all, start.emission(), {}, 0.5);
  const Model merged = estimate(all, 0, 1, nullptr);
  const HhmmStructure& a = whole.structure();
  const HhmmStructure& b = merged.structure();
  EXPECT_EQ(a.top().initial, b.top().initial);
  EXPECT_EQ(a.top().transitions, b.top().transitions);
  for (size_t k = 0; k < a.activities().size(); ++k) {
    EXPECT_EQ(a.activities()[k].transitions, b.activities()[k].transitions);
    EXPECT_EQ(a.activities()[k].end, b.activities()[k].end);
  }
  EXPECT_TRUE(merged.emission().means().isApprox(whole.emission().means(), 1e-13));
  EXPECT_TRUE(merged.emission().variances().isApprox(whole.emission().variances(), 1e-13));
  EXPECT_LT(MeanDistance(merged, truth), 0.2);
  for (int ranks = 1; ranks <= 5; ++ranks) {
    const auto fits = OnRanks<std::optional<Model>>(
        ranks, [&](Communicator& c) { return std::optional(estimate(all, c.rank(), ranks, &c)); });
    for (const auto& fit : fits) {
      EXPECT_EQ(fit->emission().means(), merged.emission().means()) << ranks;
      EXPECT_EQ(fit->emission().variances(), merged.emission().variances()) << ranks;
      EXPECT_EQ(fit->structure().top().transitions, b.top().transitions) << ranks;
      EXPECT_EQ(fit->structure().primitives()[1].chain.transitions(),
                b.primitives()[1].chain.transitions())
          << ranks;
    }
  }
  // An unlabelled frame in sequence 40: every rank throws the one-process
  // error, which names it among all sequences.
  std::vector<Sequence> bad = seqs;
  bad[40].primitives[0] = kUnlabelled;
  bad[40].activities[0] = kUnlabelled;
  const std::string message =
      InvalidArgumentMessage([&] { estimate(std::span<const Sequence>(bad), 0, 1, nullptr); });
  ASSERT_THAT(message, ::testing::StartsWith("sequence 40: frame 0 is unlabelled"));
  const auto messages = OnRanks<std::string>(3, [&](Communicator& c) {
    return InvalidArgumentMessage(
        [&] { estimate(std::span<const Sequence>(bad), c.rank(), 3, &c); });
  });
  for (const auto& m : messages) EXPECT_EQ(m, message);
}

// ------------------------------------------------------------- online EM

TEST(HhmmTrainingTest, OnlineEmStepsFollowTheScheduleAndInterpolateTheStatistics) {
  const Model m = SmallModel();
  const auto data = SampleMany(m, 6, 30, 12);
  const auto seqs = Sequences(data, false, false);
  HhmmOnlineEmOptions options;
  options.decay = 0.6;
  options.offset = 1.5;
  options.prior_weight = 2.5;
  options.update = {false, false, false, false};  // the model stays: s(x_n) under m
  HhmmOnlineEm<GaussianDiagEmission> online(m, options);
  HhmmCounts hand = HhmmCounts::Zero(m.structure());
  for (size_t n = 0; n < seqs.size(); ++n) {
    const double eta = std::pow(static_cast<double>(n + 1) + 1.5, -0.6);
    EXPECT_EQ(online.next_step(), eta);
    const HhmmCounts fresh =
        HhmmExpectationStep(m, std::span<const Sequence>(&seqs[n], 1), false).counts;
    if (n == 0) {
      // s_0 = 2.5 s(x_1), so s_1 = 2.5 s(x_1) (1 - eta) + s(x_1) eta.
      hand.top_transitions = fresh.top_transitions * (2.5 * (1.0 - eta) + eta);
      hand.activity_transitions[0] = fresh.activity_transitions[0] * (2.5 * (1.0 - eta) + eta);
      hand.primitive_transitions[1] = fresh.primitive_transitions[1] * (2.5 * (1.0 - eta) + eta);
    } else {
      hand.top_transitions = (1.0 - eta) * hand.top_transitions + eta * fresh.top_transitions;
      hand.activity_transitions[0] =
          (1.0 - eta) * hand.activity_transitions[0] + eta * fresh.activity_transitions[0];
      hand.primitive_transitions[1] =
          (1.0 - eta) * hand.primitive_transitions[1] + eta * fresh.primitive_transitions[1];
    }
    online.Update(seqs[n]);
    EXPECT_EQ(online.updates(), static_cast<int64_t>(n + 1));
    const HhmmCounts& running = online.statistics()->counts;
    EXPECT_TRUE(running.top_transitions.isApprox(hand.top_transitions, 1e-12)) << n;
    EXPECT_TRUE(running.activity_transitions[0].isApprox(hand.activity_transitions[0], 1e-12)) << n;
    EXPECT_TRUE(running.primitive_transitions[1].isApprox(hand.primitive_transitions[1], 1e-12))
        << n;
    EXPECT_EQ(online.model().emission().means(), m.emission().means());
  }
}

TEST(HhmmTrainingTest, OnlineEmLearnsFromOnePass) {
  const Model truth = RecoveryTruth();
  const auto data = SampleMany(truth, 200, 400, 45);
  const auto held = SampleMany(truth, 40, 400, 46);
  const auto seqs = Sequences(data, false, false);
  const auto held_seqs = Sequences(held, false, false);
  const Model start = RecoveryStart(truth);
  HhmmOnlineEm<GaussianDiagEmission> online(start, {});
  for (const Sequence& s : seqs) online.Update(s);
  const Model& fit = online.model();
  EXPECT_GT(TotalLogLikelihood(fit, held_seqs), TotalLogLikelihood(start, held_seqs) + 100.0);
  EXPECT_LT(TotalLogLikelihood(truth, held_seqs) - TotalLogLikelihood(fit, held_seqs),
            0.02 * std::abs(TotalLogLikelihood(truth, held_seqs)));
  EXPECT_LT(MeanDistance(fit, truth), 0.1);
  EXPECT_LT(StructureDistance(fit.structure(), truth.structure()),
            0.5 * StructureDistance(start.structure(), truth.structure()));
}

TEST(HhmmTrainingTest, OnlineEmRejectsInvalidOptionsAndKeepsItsStateOnErrors) {
  const Model m = SmallModel();
  auto message = [&](HhmmOnlineEmOptions o) {
    return InvalidArgumentMessage([&] { HhmmOnlineEm<GaussianDiagEmission>(m, o); });
  };
  for (double decay : {0.5, 1.01, std::nan("")})
    EXPECT_THAT(message({.decay = decay}), ::testing::HasSubstr("decay"));
  EXPECT_THAT(message({.offset = -1.0}), ::testing::HasSubstr("offset -1"));
  EXPECT_THAT(message({.prior_weight = 0.0}), ::testing::HasSubstr("prior weight 0"));
  EXPECT_THAT(message({.prior_weight = INFINITY}), ::testing::HasSubstr("prior weight"));
  EXPECT_THAT(message({.transition_pseudo_count = -2.0}), ::testing::HasSubstr("pseudo-count"));
  HhmmOnlineEm<GaussianDiagEmission> online(m, {.decay = 1.0, .offset = 0.0});
  EXPECT_EQ(online.next_step(), 1.0);
  const FrameMatrix empty(0, 1);
  APPRENTICE_EXPECT_THROW_WITH(online.Update({ConstFramesView(empty.data(), 0, 1), {}, {}}),
                               InvalidArgument, "empty sequence");
  EXPECT_EQ(online.updates(), 0);
  EXPECT_FALSE(online.statistics().has_value());
  EXPECT_EQ(online.next_step(), 1.0);
}

// Full covariances: the running statistics live on the start emission's
// accumulator, which takes those of later models re-centred; the result
// equals the diagonal emission's on 1-D data.
TEST(HhmmTrainingTest, OnlineEmWithFullCovariancesEqualsTheDiagonalOneIn1D) {
  using Full = models::GaussianFullEmission;
  const Model diag = PerturbedSmall();
  std::vector<Eigen::MatrixXd> covariances;
  for (Eigen::Index j = 0; j < 4; ++j)
    covariances.push_back(Eigen::MatrixXd::Constant(1, 1, diag.emission().variances()(j, 0)));
  const Hhmm<Full> full(diag.structure(), Full(diag.emission().means(), covariances));
  const auto data = SampleMany(SmallModel(), 15, 30, 13);
  const auto seqs = Sequences(data, false, false);
  HhmmOnlineEm<GaussianDiagEmission> a(diag, {});
  HhmmOnlineEm<Full> b(full, {});
  for (const Sequence& s : seqs) {
    a.Update(s);
    b.Update({s.x, {}, {}});
  }
  EXPECT_TRUE(a.model().emission().means().isApprox(b.model().emission().means(), 1e-9));
  for (Eigen::Index j = 0; j < 4; ++j) {
    EXPECT_NEAR(a.model().emission().variances()(j, 0),
                b.model().emission().covariances()[static_cast<size_t>(j)](0, 0), 1e-9);
  }
}

// What online EM needs of the emissions: Scale, and the full-covariance
// accumulator merging statistics centred on another emission's means (2-D,
// so the cross terms of the re-centring count).
TEST(HhmmTrainingTest, FullCovarianceStatisticsOfAnotherEmissionMergeRecentred) {
  using Full = models::GaussianFullEmission;
  const Eigen::Matrix2d sigma = (Eigen::Matrix2d() << 1.0, 0.3, 0.3, 0.5).finished();
  const Full a((Eigen::MatrixXd(2, 2) << 0.0, 0.0, 3.0, 1.0).finished(), {sigma, sigma});
  const Full b((Eigen::MatrixXd(2, 2) << 1.5, -2.0, 2.0, 4.0).finished(), {sigma, sigma});
  FrameMatrix x(6, 2);
  x << 0.1, 0.2, -0.4, 1.0, 2.9, 1.3, 3.3, 0.7, 0.5, -0.2, 2.5, 1.1;
  LogLikelihoodMatrix gamma(6, 2);
  gamma << 0.9, 0.1, 0.8, 0.2, 0.1, 0.9, 0.3, 0.7, 0.6, 0.4, 0.0, 1.0;
  const ConstFramesView first(x.data(), 3, 2), second(x.data() + 6, 3, 2);
  Full::Accumulator together = a.MakeAccumulator();
  together.Add(ConstFramesView(x.data(), 6, 2), gamma);
  Full::Accumulator merged = a.MakeAccumulator(), other = b.MakeAccumulator();
  merged.Add(first, gamma.topRows(3));
  other.Add(second, gamma.bottomRows(3));
  merged.Merge(other);
  merged.Scale(0.25);  // a common factor changes no estimate
  const Full expected = a.Maximize(together, {});
  const Full got = a.Maximize(merged, {});
  EXPECT_TRUE(got.means().isApprox(expected.means(), 1e-12));
  for (size_t i = 0; i < 2; ++i)
    EXPECT_TRUE(got.covariances()[i].isApprox(expected.covariances()[i], 1e-12)) << i;
  EXPECT_TRUE((merged.state_weights() * 4.0).isApprox(together.state_weights(), 1e-15));
}

}  // namespace
}  // namespace apprentice::train
