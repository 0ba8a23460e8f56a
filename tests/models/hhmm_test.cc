// SPDX-License-Identifier: Apache-2.0
// The two-level HHMM (seed 000 section 4) against a brute-force enumeration of
// the H-DBN's variables (activity, slot and production state per frame, and
// the termination flags F), against the flat chain of Flatten(), and at long
// lengths; structure checks; sampling.
#include "apprentice/models/hhmm.h"

#include <cmath>
#include <limits>
#include <random>

#include "test_util.h"
#include "two_branches.h"

namespace apprentice::models {
namespace {

using apprentice::testing::InvalidArgumentMessage;
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

StateChain TwoStateLeftToRight() {
  return StateChain(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 0.6, 0.4, 0.0, 0.5).finished(),
                    Eigen::Vector2d(0.0, 0.5));
}

// Three activities over four primitives: APPRH a free primitive (an activity
// of one slot with its name), GRASP shared by POUR and SHIFT, TILT a 2-state
// left-to-right sub-chain. Without `end`, the top level has no end and its
// rows sum to 1.
HhmmStructure TinyStructure(bool end) {
  std::vector<HhmmPrimitive> primitives = {{"APPRH", SingleStatePrimitiveChain()},
                                           {"GRASP", SingleStatePrimitiveChain()},
                                           {"TILT", TwoStateLeftToRight()},
                                           {"LIFT", SingleStatePrimitiveChain()}};
  std::vector<HhmmActivity> activities;
  activities.push_back({"APPRH",
                        {0},
                        Eigen::VectorXd::Ones(1),
                        Eigen::MatrixXd::Constant(1, 1, 0.5),
                        Eigen::VectorXd::Constant(1, 0.5)});
  activities.push_back({"POUR",
                        {1, 2},
                        Eigen::Vector2d(0.7, 0.3),
                        (Eigen::Matrix2d() << 0.3, 0.5, 0.2, 0.4).finished(),
                        Eigen::Vector2d(0.2, 0.4)});
  activities.push_back({"SHIFT",
                        {3, 1},
                        Eigen::Vector2d(0.6, 0.4),
                        (Eigen::Matrix2d() << 0.4, 0.3, 0.3, 0.3).finished(),
                        Eigen::Vector2d(0.3, 0.4)});
  NetworkGrammar top;
  top.initial = Eigen::Vector3d(0.5, 0.3, 0.2);
  if (end) {
    top.transitions = (Eigen::Matrix3d() << 0.2, 0.5, 0.2, 0.3, 0.2, 0.3, 0.4, 0.3, 0.1).finished();
    top.end = Eigen::Vector3d(0.1, 0.2, 0.2);
  } else {
    top.transitions = (Eigen::Matrix3d() << 0.2, 0.5, 0.3, 0.3, 0.3, 0.4, 0.4, 0.4, 0.2).finished();
  }
  return HhmmStructure(std::move(primitives), std::move(activities), std::move(top));
}

LogLikelihoodMatrix RandomProduction(std::mt19937_64& rng, Eigen::Index frames, Eigen::Index n,
                                     double mean = -2.0) {
  std::normal_distribution<double> normal(mean, 1.0);
  LogLikelihoodMatrix l(frames, n);
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index i = 0; i < n; ++i) l(t, i) = normal(rng);
  }
  return l;
}

// Everything the enumeration gives, unnormalised until the end.
struct Enumerated {
  double likelihood = 0.0;
  LogLikelihoodMatrix product, production, activities, primitives, activity_ends, primitive_ends;
  HhmmCounts counts;
  double best = 0.0;  // max over joint paths of p(x, path)
  std::vector<int32_t> best_states;
  std::vector<HhmmStep> best_steps;
};

// Every joint path of (activity, slot, production state, F) of the H-DBN:
//   t = 0: pi^2(k) pi^1_k(s) pi_p(q);
//   F_t = 0 (the primitive goes on): A_p(q, q');
//   F_t = 1 (it ends, the activity goes on): exit_p(q) A^1_k(s, s') pi_p'(q');
//   F_t = 2 (the activity ends too): exit_p(q) A^1_k(s, end) A^2(k, k') pi^1_k'(s') pi_p'(q');
//   after the last frame, with the top level's end: exit_p(q) A^1_k(s, end) end(k).
// Without it the last frame's ends are the model's termination probabilities
// (exit_p(q), times A^1_k(s, end) for the activity), as hhmm.cc defines them.
// Label constraints zero the paths that disagree.
class Enumerator {
 public:
  Enumerator(const HhmmStructure& s, const LogLikelihoodMatrix& l, HhmmLabels labels)
      : s_(s), l_(l), labels_(labels), frames_(l.rows()) {
    out_.product.setZero(frames_, s.num_product_states());
    out_.production.setZero(frames_, s.num_production_states());
    out_.activities.setZero(frames_, s.num_activities());
    out_.primitives.setZero(frames_, s.num_primitives());
    out_.activity_ends.setZero(frames_, s.num_activities());
    out_.primitive_ends.setZero(frames_, s.num_primitives());
    out_.counts = HhmmCounts::Zero(s);
  }

  Enumerated Run() {
    const auto n = static_cast<int32_t>(s_.num_product_states());
    for (int32_t j = 0; j < n; ++j) {
      const HhmmProductState& st = State(j);
      const double p = s_.top().initial(st.activity) * Activity(st).initial(st.slot) *
                       Chain(st).initial()(st.local_state);
      if (p == 0.0) continue;
      states_.assign(1, j);
      flags_.clear();
      Visit(p);
    }
    Enumerated& o = out_;
    const double z = o.likelihood;
    for (auto* m : {&o.product, &o.production, &o.activities, &o.primitives, &o.activity_ends,
                    &o.primitive_ends}) {
      *m /= z;
    }
    HhmmCounts& c = o.counts;
    for (auto* v : {&c.top_initial, &c.top_end}) *v /= z;
    c.top_transitions /= z;
    for (auto* list :
         {&c.activity_initial, &c.activity_end, &c.primitive_initial, &c.primitive_exit}) {
      for (auto& v : *list) v /= z;
    }
    for (auto& m : c.activity_transitions) m /= z;
    for (auto& m : c.primitive_transitions) m /= z;
    c.sequences = 1;
    c.log_likelihood = std::log(z);
    return o;
  }

 private:
  const HhmmProductState& State(int32_t j) const {
    return s_.product_states()[static_cast<size_t>(j)];
  }
  const HhmmActivity& Activity(const HhmmProductState& st) const {
    return s_.activities()[static_cast<size_t>(st.activity)];
  }
  const StateChain& Chain(const HhmmProductState& st) const {
    return s_.primitives()[static_cast<size_t>(st.primitive)].chain;
  }
  bool Agrees(Eigen::Index t, const HhmmProductState& st) const {
    const auto u = static_cast<size_t>(t);
    return (labels_.activities.empty() || labels_.activities[u] == kUnlabelled ||
            labels_.activities[u] == st.activity) &&
           (labels_.primitives.empty() || labels_.primitives[u] == kUnlabelled ||
            labels_.primitives[u] == st.primitive);
  }

  // states_ holds frames 0..t, flags_ the F of frames 0..t-1; p the path's
  // probability up to frame t's state (emission of t not yet included).
  void Visit(double p) {
    const auto t = static_cast<Eigen::Index>(states_.size()) - 1;
    const HhmmProductState& st = State(states_.back());
    if (!Agrees(t, st)) return;
    p *= std::exp(l_(t, st.production_state));
    const double exit = (*Chain(st).exit())(st.local_state);
    const double end1 = Activity(st).end(st.slot);
    if (t + 1 == frames_) {
      if (s_.top().end) p *= exit * end1 * (*s_.top().end)(st.activity);
      if (p > 0.0) Leaf(p, exit, end1);
      return;
    }
    const auto n = static_cast<int32_t>(s_.num_product_states());
    for (int32_t j = 0; j < n; ++j) {
      const HhmmProductState& to = State(j);
      const double enter = Chain(to).initial()(to.local_state);
      double f[3] = {0.0, 0.0, 0.0};
      if (to.activity == st.activity && to.slot == st.slot) {
        f[0] = Chain(st).transitions()(st.local_state, to.local_state);
      }
      if (to.activity == st.activity)
        f[1] = exit * Activity(st).transitions(st.slot, to.slot) * enter;
      f[2] = exit * end1 * s_.top().transitions(st.activity, to.activity) *
             Activity(to).initial(to.slot) * enter;
      for (int flag = 0; flag < 3; ++flag) {
        if (f[flag] == 0.0) continue;
        states_.push_back(j);
        flags_.push_back(flag);
        Visit(p * f[flag]);
        states_.pop_back();
        flags_.pop_back();
      }
    }
  }

  void Leaf(double p, double last_exit, double last_end1) {
    Enumerated& o = out_;
    HhmmCounts& c = o.counts;
    o.likelihood += p;
    for (Eigen::Index t = 0; t < frames_; ++t) {
      const int32_t j = states_[static_cast<size_t>(t)];
      const HhmmProductState& st = State(j);
      o.product(t, j) += p;
      o.production(t, st.production_state) += p;
      o.activities(t, st.activity) += p;
      o.primitives(t, st.primitive) += p;
      if (t == 0) {
        c.top_initial(st.activity) += p;
        c.activity_initial[static_cast<size_t>(st.activity)](st.slot) += p;
        c.primitive_initial[static_cast<size_t>(st.primitive)](st.local_state) += p;
      }
      if (t + 1 == frames_) {
        if (s_.top().end) {
          o.primitive_ends(t, st.primitive) += p;
          o.activity_ends(t, st.activity) += p;
          c.primitive_exit[static_cast<size_t>(st.primitive)](st.local_state) += p;
          c.activity_end[static_cast<size_t>(st.activity)](st.slot) += p;
          c.top_end(st.activity) += p;
        } else {
          o.primitive_ends(t, st.primitive) += p * last_exit;
          o.activity_ends(t, st.activity) += p * last_exit * last_end1;
        }
        continue;
      }
      const int flag = flags_[static_cast<size_t>(t)];
      const HhmmProductState& to = State(states_[static_cast<size_t>(t + 1)]);
      if (flag == 0) {
        c.primitive_transitions[static_cast<size_t>(st.primitive)](st.local_state,
                                                                   to.local_state) += p;
        continue;
      }
      o.primitive_ends(t, st.primitive) += p;
      c.primitive_exit[static_cast<size_t>(st.primitive)](st.local_state) += p;
      c.primitive_initial[static_cast<size_t>(to.primitive)](to.local_state) += p;
      if (flag == 1) {
        c.activity_transitions[static_cast<size_t>(st.activity)](st.slot, to.slot) += p;
      } else {
        o.activity_ends(t, st.activity) += p;
        c.activity_end[static_cast<size_t>(st.activity)](st.slot) += p;
        c.top_transitions(st.activity, to.activity) += p;
        c.activity_initial[static_cast<size_t>(to.activity)](to.slot) += p;
      }
    }
    if (p > o.best) {
      o.best = p;
      o.best_states = states_;
      o.best_steps.assign(1, HhmmStep::kStart);
      for (const int f : flags_) {
        o.best_steps.push_back(f == 0   ? HhmmStep::kWithinPrimitive
                               : f == 1 ? HhmmStep::kNextPrimitive
                                        : HhmmStep::kNextActivity);
      }
    }
  }

  const HhmmStructure& s_;
  const LogLikelihoodMatrix& l_;
  HhmmLabels labels_;
  Eigen::Index frames_;
  std::vector<int32_t> states_, flags_;
  Enumerated out_;
};

double MaxAbs(const Eigen::Ref<const Eigen::MatrixXd>& a,
              const Eigen::Ref<const Eigen::MatrixXd>& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return std::numeric_limits<double>::infinity();
  return a.size() == 0 ? 0.0 : (a - b).cwiseAbs().maxCoeff();
}

void ExpectCountsNear(const HhmmCounts& a, const HhmmCounts& b, double tol) {
  EXPECT_NEAR(a.log_likelihood, b.log_likelihood, tol);
  EXPECT_EQ(a.sequences, b.sequences);
  EXPECT_LE(MaxAbs(a.top_initial, b.top_initial), tol);
  EXPECT_LE(MaxAbs(a.top_transitions, b.top_transitions), tol);
  EXPECT_LE(MaxAbs(a.top_end, b.top_end), tol);
  ASSERT_EQ(a.activity_initial.size(), b.activity_initial.size());
  for (size_t k = 0; k < a.activity_initial.size(); ++k) {
    EXPECT_LE(MaxAbs(a.activity_initial[k], b.activity_initial[k]), tol) << k;
    EXPECT_LE(MaxAbs(a.activity_transitions[k], b.activity_transitions[k]), tol) << k;
    EXPECT_LE(MaxAbs(a.activity_end[k], b.activity_end[k]), tol) << k;
  }
  ASSERT_EQ(a.primitive_initial.size(), b.primitive_initial.size());
  for (size_t p = 0; p < a.primitive_initial.size(); ++p) {
    EXPECT_LE(MaxAbs(a.primitive_initial[p], b.primitive_initial[p]), tol) << p;
    EXPECT_LE(MaxAbs(a.primitive_transitions[p], b.primitive_transitions[p]), tol) << p;
    EXPECT_LE(MaxAbs(a.primitive_exit[p], b.primitive_exit[p]), tol) << p;
  }
}

void ExpectMatchesEnumeration(const HhmmStructure& s, const LogLikelihoodMatrix& l,
                              HhmmLabels labels = {}) {
  const Enumerated e = Enumerator(s, l, labels).Run();
  const double ll = std::log(e.likelihood);
  EXPECT_NEAR(HhmmLogLikelihood(s, l, labels), ll, 1e-12);
  const HhmmPosteriors post = HhmmForwardBackward(s, l, labels);
  EXPECT_NEAR(post.log_likelihood, ll, 1e-12);
  EXPECT_LE(MaxAbs(post.product, e.product), 1e-12);
  EXPECT_LE(MaxAbs(post.production, e.production), 1e-12);
  EXPECT_LE(MaxAbs(post.activities, e.activities), 1e-12);
  EXPECT_LE(MaxAbs(post.primitives, e.primitives), 1e-12);
  EXPECT_LE(MaxAbs(post.activity_ends, e.activity_ends), 1e-12);
  EXPECT_LE(MaxAbs(post.primitive_ends, e.primitive_ends), 1e-12);
  HhmmCounts counts = HhmmCounts::Zero(s);
  const LogLikelihoodMatrix gamma = HhmmExpectation(s, l, labels, counts);
  EXPECT_LE(MaxAbs(gamma, e.production), 1e-12);
  ExpectCountsNear(counts, e.counts, 1e-12);
  const HhmmPath path = HhmmViterbi(s, l, labels);
  EXPECT_NEAR(path.log_probability, std::log(e.best), 1e-12);
  EXPECT_EQ(path.product_states, e.best_states);
  EXPECT_EQ(path.steps, e.best_steps);
}

TEST(HhmmStructureTest, MapsProductStatesToBothLevels) {
  const HhmmStructure s = TinyStructure(true);
  EXPECT_EQ(s.num_primitives(), 4);
  EXPECT_EQ(s.num_activities(), 3);
  EXPECT_EQ(s.num_production_states(), 5);  // 1 + 1 + 2 + 1
  EXPECT_EQ(s.num_product_states(), 6);     // APPRH 1, POUR 1 + 2, SHIFT 1 + 1
  EXPECT_EQ(s.production_offset(2), 2);
  EXPECT_EQ(s.production_offset(4), 5);
  EXPECT_EQ(s.product_states()[2], (HhmmProductState{1, 1, 2, 0, 2}));
  EXPECT_EQ(s.product_states()[5], (HhmmProductState{2, 1, 1, 0, 1}));
  EXPECT_EQ(s.parents(1), (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(s.parents(2), (std::vector<int32_t>{1}));
  EXPECT_TRUE(s.is_free_primitive(0));
  EXPECT_FALSE(s.is_free_primitive(1));
  EXPECT_EQ(s.activity_vocabulary().Name(2), "SHIFT");
  EXPECT_EQ(s.primitive_vocabulary().Id("TILT"), 2);
  LogLikelihoodMatrix production(2, 5);
  production << 0, 1, 2, 3, 4, 5, 6, 7, 8, 9;
  LogLikelihoodMatrix expected(2, 6);
  expected << 0, 1, 2, 3, 4, 1, 5, 6, 7, 8, 9, 6;
  EXPECT_TRUE(s.GatherProductColumns(production) == expected);
}

TEST(HhmmTest, MatchesTheEnumerationOfTheHdbn) {
  std::mt19937_64 rng(11);
  for (const bool end : {true, false}) {
    const HhmmStructure s = TinyStructure(end);
    for (Eigen::Index frames = 1; frames <= 5; ++frames) {
      SCOPED_TRACE(::testing::Message() << "end " << end << " T " << frames);
      ExpectMatchesEnumeration(s, RandomProduction(rng, frames, s.num_production_states()));
    }
  }
}

TEST(HhmmTest, MatchesTheEnumerationWithLabels) {
  std::mt19937_64 rng(12);
  for (const bool end : {true, false}) {
    const HhmmStructure s = TinyStructure(end);
    const LogLikelihoodMatrix l = RandomProduction(rng, 5, s.num_production_states());
    // Activities only (semi-supervised), primitives only, and both.
    const std::vector<int32_t> activities = {1, kUnlabelled, 1, kUnlabelled, 2};
    const std::vector<int32_t> primitives = {kUnlabelled, 2, kUnlabelled, 1, kUnlabelled};
    SCOPED_TRACE(::testing::Message() << "end " << end);
    ExpectMatchesEnumeration(s, l, {activities, {}});
    ExpectMatchesEnumeration(s, l, {{}, primitives});
    ExpectMatchesEnumeration(s, l, {activities, primitives});
  }
}

TEST(HhmmTest, FlattenedChainHasTheSameLikelihood) {
  std::mt19937_64 rng(13);
  for (const bool end : {true, false}) {
    const HhmmStructure s = TinyStructure(end);
    const StateChain flat = s.Flatten();
    EXPECT_EQ(flat.num_states(), s.num_product_states());
    EXPECT_EQ(flat.exit().has_value(), end);
    for (Eigen::Index frames : {1, 4, 200}) {
      const LogLikelihoodMatrix l = RandomProduction(rng, frames, s.num_production_states());
      EXPECT_NEAR(ForwardLogLikelihood(flat, s.GatherProductColumns(l)), HhmmLogLikelihood(s, l),
                  1e-12 * frames);
    }
  }
}

// A random model: `free` free primitives (activities of one slot named after
// them), the others in activities of 1-3 slots, every primitive used at least
// once and some shared; primitives of 1 to `max_states` production states
// (left-to-right with skips and exits); some transitions exactly 0.
HhmmStructure RandomStructure(std::mt19937_64& rng, int activities, int primitives, int free,
                              int max_states, bool end) {
  std::uniform_real_distribution<double> u(0.05, 1.0);
  std::uniform_int_distribution<int> states(1, max_states);
  auto normalised = [&](Eigen::Index n, double rest) {  // n entries + rest, summing to 1
    Eigen::VectorXd v(n + 1);
    for (Eigen::Index i = 0; i < n; ++i) v(i) = u(rng) < 0.15 ? 0.0 : u(rng);
    v(n) = rest;
    if (v.sum() == 0.0) v(0) = 1.0;
    return Eigen::VectorXd(v / v.sum());
  };
  std::vector<HhmmPrimitive> prims;
  for (int p = 0; p < primitives; ++p) {
    const int n = states(rng);
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd exit(n);
    for (int i = 0; i < n; ++i) {
      // Stay, next, skip, exit (only the last states exit).
      const Eigen::VectorXd r = normalised(3, 0.0);
      a(i, i) = r(0) + 0.05;
      if (i + 1 < n) a(i, i + 1) = r(1);
      if (i + 2 < n) a(i, i + 2) = r(2);
      exit(i) = i + 2 >= n ? u(rng) : 0.0;
      const double sum = a.row(i).sum() + exit(i);
      a.row(i) /= sum;
      exit(i) /= sum;
    }
    Eigen::VectorXd pi = Eigen::VectorXd::Zero(n);
    pi(0) = 1.0;
    prims.push_back({"p" + std::to_string(p), StateChain(pi, a, exit)});
  }
  std::vector<HhmmActivity> acts;
  std::uniform_int_distribution<int> slot_count(1, 3), any(free, primitives - 1);
  int unused = free;
  for (int k = 0; k < activities; ++k) {
    HhmmActivity a;
    if (k < free) {
      a.name = prims[static_cast<size_t>(k)].name;
      a.slots = {k};
    } else {
      a.name = "a" + std::to_string(k);
      const int n = slot_count(rng);
      for (int s = 0; s < n; ++s) a.slots.push_back(unused < primitives ? unused++ : any(rng));
    }
    const auto n = static_cast<Eigen::Index>(a.slots.size());
    a.initial = normalised(n, 0.0).head(n);
    a.initial /= a.initial.sum();
    a.transitions.resize(n, n);
    a.end.resize(n);
    for (Eigen::Index s = 0; s < n; ++s) {
      const Eigen::VectorXd r = normalised(n, u(rng));
      a.transitions.row(s) = r.head(n).transpose();
      a.end(s) = r(n);
    }
    acts.push_back(std::move(a));
  }
  // Primitives left over go into the last activity.
  while (unused < primitives) {
    HhmmActivity& a = acts.back();
    a.slots.push_back(unused++);
    const auto n = static_cast<Eigen::Index>(a.slots.size());
    a.initial = Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n));
    a.transitions = Eigen::MatrixXd::Constant(n, n, 0.5 / static_cast<double>(n));
    a.end = Eigen::VectorXd::Constant(n, 0.5);
  }
  NetworkGrammar top;
  const auto k = static_cast<Eigen::Index>(activities);
  top.initial = normalised(k, 0.0).head(k);
  top.initial /= top.initial.sum();
  top.transitions.resize(k, k);
  if (end) top.end = Eigen::VectorXd(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    const Eigen::VectorXd r = normalised(k, end ? 0.3 * u(rng) : 0.0);
    top.transitions.row(i) = r.head(k).transpose() / (end ? 1.0 : r.head(k).sum());
    if (end) (*top.end)(i) = r(k);
  }
  return HhmmStructure(std::move(prims), std::move(acts), std::move(top));
}

TEST(HhmmTest, MatchesTheEnumerationOnRandomModels) {
  std::mt19937_64 rng(14);
  for (int trial = 0; trial < 6; ++trial) {
    const bool end = trial % 2 == 0;
    const HhmmStructure s = RandomStructure(rng, 3, 4, 1, 2, end);
    ASSERT_LE(s.num_product_states(), 10);
    for (Eigen::Index frames : {1, 3, 4}) {
      SCOPED_TRACE(::testing::Message() << "trial " << trial << " T " << frames);
      ExpectMatchesEnumeration(s, RandomProduction(rng, frames, s.num_production_states()));
    }
  }
}

TEST(HhmmTest, FlattenedChainMatchesOnRandomModels) {
  std::mt19937_64 rng(15);
  for (int trial = 0; trial < 8; ++trial) {
    const bool end = trial % 2 == 0;
    const HhmmStructure s = RandomStructure(rng, 6, 9, 2, 3, end);
    const StateChain flat = s.Flatten();
    const LogLikelihoodMatrix l = RandomProduction(rng, 200, s.num_production_states());
    const LogLikelihoodMatrix gathered = s.GatherProductColumns(l);
    const double ll = HhmmLogLikelihood(s, l);
    EXPECT_NEAR(ForwardLogLikelihood(flat, gathered), ll, 1e-12 * std::abs(ll)) << trial;
    // The posteriors too: the flat chain's gamma is the product posterior.
    const Posteriors fp = ForwardBackward(flat, gathered);
    const HhmmPosteriors hp = HhmmForwardBackward(s, l);
    EXPECT_LE(MaxAbs(fp.gamma, hp.product), 1e-12) << trial;
    EXPECT_NEAR(hp.log_likelihood, ll, 1e-12 * std::abs(ll));
  }
}

TEST(HhmmTest, PosteriorsAreConsistentAcrossLevels) {
  std::mt19937_64 rng(16);
  const HhmmStructure s = RandomStructure(rng, 5, 8, 2, 3, true);
  const LogLikelihoodMatrix l = RandomProduction(rng, 60, s.num_production_states());
  const HhmmPosteriors p = HhmmForwardBackward(s, l);
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    EXPECT_NEAR(p.product.row(t).sum(), 1.0, 1e-12);
    EXPECT_NEAR(p.activities.row(t).sum(), 1.0, 1e-12);
    EXPECT_NEAR(p.primitives.row(t).sum(), 1.0, 1e-12);
    EXPECT_NEAR(p.production.row(t).sum(), 1.0, 1e-12);
    for (Eigen::Index k = 0; k < s.num_activities(); ++k) {
      EXPECT_LE(p.activity_ends(t, k), p.activities(t, k) + 1e-12);
    }
  }
  // With the top level's end, everything ends after the last frame.
  EXPECT_LE(MaxAbs(p.activity_ends.bottomRows(1), p.activities.bottomRows(1)), 1e-12);
  EXPECT_LE(MaxAbs(p.primitive_ends.bottomRows(1), p.primitives.bottomRows(1)), 1e-12);
  // Counts: every activity that ends goes on to another or ends the sequence;
  // every slot entered is left; one first activity per sequence.
  HhmmCounts c = HhmmCounts::Zero(s);
  HhmmExpectation(s, l, {}, c);
  EXPECT_NEAR(c.top_initial.sum(), 1.0, 1e-12);
  EXPECT_NEAR(c.top_end.sum(), 1.0, 1e-12);
  for (Eigen::Index k = 0; k < s.num_activities(); ++k) {
    const auto u = static_cast<size_t>(k);
    EXPECT_NEAR(c.activity_end[u].sum(), c.top_transitions.row(k).sum() + c.top_end(k), 1e-9);
    EXPECT_NEAR(c.activity_initial[u].sum(), c.top_transitions.col(k).sum() + c.top_initial(k),
                1e-9);
    EXPECT_NEAR(c.activity_end[u].sum(), p.activity_ends.col(k).sum(), 1e-9);
  }
  double exits = 0.0;
  for (const auto& e : c.primitive_exit) exits += e.sum();
  EXPECT_NEAR(exits, p.primitive_ends.sum(), 1e-9);
}

TEST(HhmmTest, ReusedBuffersGiveTheSameResults) {
  // Sequences of different lengths through one workspace and one output.
  std::mt19937_64 rng(23);
  const HhmmStructure s = RandomStructure(rng, 4, 6, 1, 3, true);
  HhmmWorkspace workspace;
  HhmmPosteriors out;
  LogLikelihoodMatrix gamma;
  HhmmCounts reused = HhmmCounts::Zero(s), fresh = HhmmCounts::Zero(s);
  for (const Eigen::Index frames : {30, 7, 50, 1}) {
    const LogLikelihoodMatrix l = RandomProduction(rng, frames, s.num_production_states());
    HhmmForwardBackward(s, l, {}, out, workspace);
    const HhmmPosteriors once = HhmmForwardBackward(s, l);
    EXPECT_EQ(out.log_likelihood, once.log_likelihood);
    EXPECT_TRUE(out.product == once.product);
    EXPECT_TRUE(out.activities == once.activities);
    EXPECT_TRUE(out.primitive_ends == once.primitive_ends);
    HhmmExpectation(s, l, {}, reused, gamma, workspace);
    EXPECT_TRUE(gamma == HhmmExpectation(s, l, {}, fresh));
  }
  ExpectCountsNear(reused, fresh, 0.0);
}

TEST(HhmmTest, PosteriorsTheScalingCannotRepresentAreRefusedNamingTheFrame) {
  // TwoBranches (two_branches.h) as two activities that never switch: the
  // path (activity B throughout) is carried by the scaled forward pass as a
  // denormal, 741 nats behind A after frame 2; beta^ overflows. Before, the
  // posteriors were NaN and reached training; now the frame is named.
  std::vector<HhmmPrimitive> primitives = {{"a", SingleStatePrimitiveChain()},
                                           {"b", SingleStatePrimitiveChain()}};
  std::vector<HhmmActivity> activities;
  for (int32_t k = 0; k < 2; ++k) {
    activities.push_back({k == 0 ? "A" : "B",
                          {k},
                          Eigen::VectorXd::Ones(1),
                          Eigen::MatrixXd::Ones(1, 1),
                          Eigen::VectorXd::Zero(1)});
  }
  NetworkGrammar top;
  top.initial = Eigen::Vector2d(0.5, 0.5);
  top.transitions = Eigen::Matrix2d::Identity();
  const HhmmStructure s(std::move(primitives), std::move(activities), std::move(top));
  LogLikelihoodMatrix l = TwoBranches();
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmForwardBackward(s, l); }),
              ::testing::HasSubstr("the HHMM's scaled forward-backward"));
  HhmmCounts counts = HhmmCounts::Zero(s);
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmExpectation(s, l, {}, counts); }),
              ::testing::HasSubstr("frame "));
  EXPECT_EQ(counts.sequences, 0);  // Nothing was added.
  // 200 nats apart the scaling holds: the same model gives finite posteriors.
  for (Eigen::Index t = 0; t < 3; ++t) l(t, 1) = -60.0;
  const HhmmPosteriors p = HhmmForwardBackward(s, l);
  EXPECT_TRUE(p.activities.allFinite());
  EXPECT_NEAR(p.activities(0, 1), 1.0, 1e-9);
}

TEST(HhmmTest, ViterbiSegmentsBothLevels) {
  // Frames that are clearly APPRH, APPRH, GRASP, TILT, TILT, TILT, LIFT
  // (production columns APPRH 0, GRASP 1, TILT 2-3, LIFT 4). APPRH twice is one
  // activity of two primitive instances (A^1 repeat 0.5 beats ending and
  // re-entering, 0.5 * 0.2); GRASP then TILT is POUR; LIFT alone is SHIFT.
  const HhmmStructure s = TinyStructure(true);
  const std::vector<int32_t> columns = {0, 0, 1, 2, 3, 3, 4};
  LogLikelihoodMatrix l = LogLikelihoodMatrix::Constant(7, 5, -30.0);
  for (size_t t = 0; t < columns.size(); ++t) l(static_cast<Eigen::Index>(t), columns[t]) = 0.0;
  const HhmmPath path = HhmmViterbi(s, l);
  EXPECT_EQ(path.product_states, (std::vector<int32_t>{0, 0, 1, 2, 3, 3, 4}));
  EXPECT_EQ(path.steps, (std::vector<HhmmStep>{
                            HhmmStep::kStart, HhmmStep::kNextPrimitive, HhmmStep::kNextActivity,
                            HhmmStep::kNextPrimitive, HhmmStep::kWithinPrimitive,
                            HhmmStep::kWithinPrimitive, HhmmStep::kNextActivity}));
  EXPECT_EQ(path.activities, Segments({{0, 2, 0, {}}, {2, 6, 1, {}}, {6, 7, 2, {}}}));
  EXPECT_EQ(path.primitives,
            Segments({{0, 1, 0, {}}, {1, 2, 0, {}}, {2, 3, 1, {}}, {3, 6, 2, {}}, {6, 7, 3, {}}}));
  // With labels, the path keeps to them: all three frames in SHIFT, LIFT
  // GRASP LIFT is one SHIFT instance of three primitive instances.
  LogLikelihoodMatrix m = LogLikelihoodMatrix::Constant(3, 5, -30.0);
  m(0, 4) = m(1, 1) = m(2, 4) = 0.0;
  const std::vector<int32_t> shift = {2, 2, 2};
  const HhmmPath labelled = HhmmViterbi(s, m, {shift, {}});
  EXPECT_EQ(labelled.activities, Segments({{0, 3, 2, {}}}));
  EXPECT_EQ(labelled.primitives, Segments({{0, 1, 3, {}}, {1, 2, 1, {}}, {2, 3, 3, {}}}));
}

TEST(HhmmTest, TheSameActivityTwiceIsTwoSegments) {
  // APPRH cannot repeat its slot (A^1 = 0, end 1): APPRH APPRH is the activity
  // ending and beginning again (A^2(APPRH, APPRH) = 0.2), two segments.
  HhmmStructure tiny = TinyStructure(true);
  std::vector<HhmmActivity> activities = tiny.activities();
  activities[0].transitions.setZero();
  activities[0].end.setOnes();
  const HhmmStructure s(tiny.primitives(), activities, tiny.top());
  LogLikelihoodMatrix l = LogLikelihoodMatrix::Constant(3, 5, -30.0);
  l(0, 0) = l(1, 0) = l(2, 4) = 0.0;  // APPRH APPRH LIFT
  const HhmmPath path = HhmmViterbi(s, l);
  EXPECT_EQ(path.steps, (std::vector<HhmmStep>{HhmmStep::kStart, HhmmStep::kNextActivity,
                                               HhmmStep::kNextActivity}));
  EXPECT_EQ(path.activities, Segments({{0, 1, 0, {}}, {1, 2, 0, {}}, {2, 3, 2, {}}}));
  EXPECT_EQ(path.primitives, Segments({{0, 1, 0, {}}, {1, 2, 0, {}}, {2, 3, 3, {}}}));
  ExpectMatchesEnumeration(s, l);
}

TEST(HhmmTest, LongSequencesDoNotUnderflow) {
  std::mt19937_64 rng(17);
  const HhmmStructure s = TinyStructure(true);
  const Eigen::Index frames = 100000;
  const LogLikelihoodMatrix l = RandomProduction(rng, frames, 5, -1e4);
  const double ll = HhmmLogLikelihood(s, l);
  ASSERT_TRUE(std::isfinite(ll));
  EXPECT_NEAR(ll, ForwardLogLikelihood(s.Flatten(), s.GatherProductColumns(l)),
              1e-12 * std::abs(ll));
  // A constant per frame moves log p(x) by T times it and nothing else.
  const LogLikelihoodMatrix shifted = l.array() + 1e4;
  const HhmmPosteriors a = HhmmForwardBackward(s, l), b = HhmmForwardBackward(s, shifted);
  EXPECT_NEAR(a.log_likelihood + 1e4 * static_cast<double>(frames), b.log_likelihood,
              1e-9 * std::abs(b.log_likelihood));
  EXPECT_LE(MaxAbs(a.product, b.product), 1e-9);
  EXPECT_TRUE(a.activities.allFinite());
  EXPECT_NEAR(a.activities.bottomRows(1).sum(), 1.0, 1e-12);
  const HhmmPath path = HhmmViterbi(s, l);
  EXPECT_TRUE(std::isfinite(path.log_probability));
  EXPECT_EQ(path.product_states.size(), static_cast<size_t>(frames));
}

TEST(HhmmTest, FramesFarBelowTheBestUnlabelledStateUseTheLogDomain) {
  // A primitive label at a frame is the same as -inf for the other
  // primitives' columns. Here the labelled primitive is 800 below the others
  // (exp underflows): the recursion redoes those frames in the log domain.
  std::mt19937_64 rng(18);
  const HhmmStructure s = TinyStructure(true);
  LogLikelihoodMatrix l = RandomProduction(rng, 6, 5);
  const std::vector<int32_t> prims = {0, 1, 2, 2, 1, 3};  // APPRH GRASP TILT TILT GRASP LIFT
  LogLikelihoodMatrix masked = l;
  for (Eigen::Index t = 0; t < 6; ++t) {
    for (Eigen::Index c = 0; c < 5; ++c) {
      const int32_t p = c == 0 ? 0 : (c == 1 ? 1 : (c <= 3 ? 2 : 3));
      if (p == prims[static_cast<size_t>(t)]) {
        l(t, c) -= 800.0;
        masked(t, c) -= 800.0;
      } else {
        masked(t, c) = kNegInf;
      }
    }
  }
  const double expected = HhmmLogLikelihood(s, masked);
  ASSERT_TRUE(std::isfinite(expected));
  EXPECT_NEAR(HhmmLogLikelihood(s, l, {{}, prims}), expected, 1e-9);
  EXPECT_LE(MaxAbs(HhmmForwardBackward(s, l, {{}, prims}).product,
                   HhmmForwardBackward(s, masked).product),
            1e-12);
}

TEST(HhmmTest, ImpossibleSequences) {
  const HhmmStructure s = TinyStructure(true);
  std::mt19937_64 rng(19);
  const LogLikelihoodMatrix l = RandomProduction(rng, 3, 5);
  // APPRH (activity 0) holds only primitive APPRH: GRASP there is impossible.
  const std::vector<int32_t> acts = {0, 0, 0}, prims = {kUnlabelled, 1, kUnlabelled};
  EXPECT_EQ(HhmmLogLikelihood(s, l, {acts, prims}), kNegInf);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                HhmmForwardBackward(s, l, {acts, prims});
              }),
              ::testing::HasSubstr("probability 0 under the HHMM (frame 1 cannot be reached"));
  HhmmCounts c = HhmmCounts::Zero(s);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                HhmmExpectation(s, l, {acts, prims}, c);
              }),
              ::testing::HasSubstr("probability 0"));
  EXPECT_EQ(c.sequences, 0);
  const HhmmPath none = HhmmViterbi(s, l, {acts, prims});
  EXPECT_EQ(none.log_probability, kNegInf);
  EXPECT_TRUE(none.product_states.empty());
  EXPECT_TRUE(none.activities.empty());
  // TILT cannot end after its first state: a sequence ending there cannot end.
  const std::vector<int32_t> tilt = {2};
  EXPECT_EQ(HhmmLogLikelihood(s, RandomProduction(rng, 1, 5), {{}, tilt}), kNegInf);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                HhmmForwardBackward(s, RandomProduction(rng, 1, 5), {{}, tilt});
              }),
              ::testing::HasSubstr("no activity can end it"));
  // Inputs.
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLogLikelihood(s, LogLikelihoodMatrix(2, 4)); }),
              ::testing::HasSubstr("have 4 columns, expected 5 (production states)"));
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLogLikelihood(s, LogLikelihoodMatrix(0, 5)); }),
              ::testing::HasSubstr("empty sequence"));
  const std::vector<int32_t> short_labels = {0, 1};
  EXPECT_THAT(InvalidArgumentMessage([&] {
                HhmmViterbi(s, l, {short_labels, {}});
              }),
              ::testing::HasSubstr("2 activity labels for 3 frames"));
  const std::vector<int32_t> bad = {0, 4, 0};
  EXPECT_THAT(InvalidArgumentMessage([&] {
                HhmmLogLikelihood(s, l, {{}, bad});
              }),
              ::testing::HasSubstr("primitive label of frame 1 is 4, expected an id in [0, 4)"));
  LogLikelihoodMatrix nan = l;
  nan(2, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLogLikelihood(s, nan); }),
              ::testing::HasSubstr("frame 2 hold NaN"));
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmViterbi(s, nan); }),
              ::testing::HasSubstr("frame 2 hold NaN"));
}

// TinyStructure's parts, to break one at a time.
struct Parts {
  std::vector<HhmmPrimitive> primitives;
  std::vector<HhmmActivity> activities;
  NetworkGrammar top;
  Parts() {
    const HhmmStructure s = TinyStructure(true);
    primitives = s.primitives();
    activities = s.activities();
    top = s.top();
  }
  std::string Error() {
    return InvalidArgumentMessage([&] { HhmmStructure(primitives, activities, top); });
  }
};

TEST(HhmmStructureTest, ChecksItsParts) {
  using ::testing::HasSubstr;
  {
    Parts p;
    p.primitives[3].name = "GRASP";
    EXPECT_THAT(p.Error(), HasSubstr("primitive name 'GRASP' is used by primitives 1 and 3"));
  }
  {
    Parts p;
    p.activities[2].name = "";
    EXPECT_THAT(p.Error(), HasSubstr("activity 2 has an empty name"));
  }
  {
    Parts p;
    p.primitives[2].chain = StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1));
    EXPECT_THAT(p.Error(), HasSubstr("primitive 'TILT' (2) has no exit probabilities"));
  }
  {
    Parts p;
    p.activities[1].slots[1] = 7;
    EXPECT_THAT(p.Error(),
                HasSubstr("activity 'POUR' (1) slot 1 names primitive 7, expected one in [0, 4)"));
  }
  {
    Parts p;
    p.activities[2].slots.clear();
    EXPECT_THAT(p.Error(), HasSubstr("activity 'SHIFT' (2) has no slots"));
  }
  {
    Parts p;
    p.activities[1].transitions(0, 1) = 0.6;
    EXPECT_THAT(p.Error(), HasSubstr("activity 'POUR' (1) level-1 grammar row 0 sums to 1.1"));
  }
  {
    Parts p;
    p.activities[1].end = Eigen::VectorXd::Constant(3, 0.1);
    EXPECT_THAT(p.Error(), HasSubstr("activity 'POUR' (1) has 3 end probabilities for 2 slots"));
  }
  {
    Parts p;
    p.activities[2].initial = Eigen::Vector2d(1.2, -0.2);
    EXPECT_THAT(p.Error(),
                HasSubstr("activity 'SHIFT' (2) level-1 grammar initial entry 0 is 1.2"));
  }
  {
    Parts p;
    p.top.initial = Eigen::Vector2d(0.5, 0.5);
    EXPECT_THAT(p.Error(), HasSubstr("top-level grammar has 2 initial probabilities, expected 3"));
  }
  {
    Parts p;
    (*p.top.end)(1) = 0.5;
    EXPECT_THAT(p.Error(),
                HasSubstr("top-level grammar row 1 sums to 1.3 with its end probability"));
  }
  {
    Parts p;
    p.activities[2].slots = {1, 1};  // LIFT no longer used
    EXPECT_THAT(p.Error(), HasSubstr("primitive 'LIFT' (3) fills no slot"));
  }
  {
    Parts p;
    p.primitives.clear();
    EXPECT_THAT(p.Error(), HasSubstr("at least one primitive"));
  }
}

TEST(HhmmCountsTest, MergeAndInterpolateCheckShapes) {
  const HhmmStructure s = TinyStructure(true);
  std::mt19937_64 rng(20);
  HhmmCounts a = HhmmCounts::Zero(s), b = HhmmCounts::Zero(s);
  HhmmExpectation(s, RandomProduction(rng, 5, 5), {}, a);
  HhmmExpectation(s, RandomProduction(rng, 7, 5), {}, b);
  HhmmCounts sum = a;
  sum.Merge(b);
  EXPECT_EQ(sum.sequences, 2);
  EXPECT_NEAR(sum.log_likelihood, a.log_likelihood + b.log_likelihood, 1e-12);
  EXPECT_LE(
      MaxAbs(sum.primitive_transitions[2], a.primitive_transitions[2] + b.primitive_transitions[2]),
      1e-15);
  HhmmCounts mix = a;
  mix.Interpolate(b, 0.25);
  EXPECT_LE(MaxAbs(mix.top_transitions, 0.75 * a.top_transitions + 0.25 * b.top_transitions),
            1e-15);
  EXPECT_THAT(InvalidArgumentMessage([&] { mix.Interpolate(b, 1.5); }),
              ::testing::HasSubstr("step 1.5, expected a value in [0, 1]"));
  const HhmmCounts other = HhmmCounts::Zero(RandomStructure(rng, 4, 5, 1, 2, true));
  EXPECT_THAT(InvalidArgumentMessage([&] { mix.Merge(other); }),
              ::testing::HasSubstr("HHMM counts top_initial are 3×1 and 4×1"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                HhmmCounts wrong = other;
                HhmmExpectation(s, RandomProduction(rng, 3, 5), {}, wrong);
              }),
              ::testing::HasSubstr("expected the same"));
}

// The beliefs of the smoother against a batch posterior row.
void ExpectBeliefEquals(const HhmmFrameBelief& b, const HhmmPosteriors& p, Eigen::Index t,
                        double tol) {
  EXPECT_LE(MaxAbs(b.activities.transpose(), p.activities.row(t)), tol) << t;
  EXPECT_LE(MaxAbs(b.primitives.transpose(), p.primitives.row(t)), tol) << t;
  EXPECT_LE(MaxAbs(b.activity_ends.transpose(), p.activity_ends.row(t)), tol) << t;
  EXPECT_LE(MaxAbs(b.primitive_ends.transpose(), p.primitive_ends.row(t)), tol) << t;
}

TEST(HhmmFixedLagSmootherTest, StreamingEqualsBatch) {
  std::mt19937_64 rng(21);
  for (const bool end : {true, false}) {
    const HhmmStructure s = RandomStructure(rng, 5, 8, 2, 3, end);
    const Eigen::Index frames = 40;
    const LogLikelihoodMatrix l = RandomProduction(rng, frames, s.num_production_states());
    const HhmmPosteriors batch = HhmmForwardBackward(s, l);
    for (const int64_t lag : {0, 3, 50}) {
      SCOPED_TRACE(::testing::Message() << "end " << end << " lag " << lag);
      HhmmFixedLagSmoother smoother(s, lag);
      EXPECT_EQ(smoother.lag(), lag);
      int64_t returned = 0;
      for (Eigen::Index t = 0; t < frames; ++t) {
        const std::optional<HhmmFrameBelief> b = smoother.Push(l.row(t).transpose());
        ASSERT_EQ(b.has_value(), t >= lag);
        if (!b) continue;
        EXPECT_EQ(b->frame, t - lag);
        returned += 1;
        if (!end && (t % 7 == 0 || t == frames - 1)) {
          // Cut off after frame t: the batch pass on the prefix.
          const HhmmPosteriors prefix = HhmmForwardBackward(s, l.topRows(t + 1));
          ExpectBeliefEquals(*b, prefix, t - lag, 1e-12);
        }
      }
      EXPECT_EQ(smoother.frames(), frames);
      const std::vector<HhmmFrameBelief> rest = smoother.Flush();
      ASSERT_EQ(static_cast<int64_t>(rest.size()), std::min<int64_t>(lag, frames));
      for (const HhmmFrameBelief& b : rest) ExpectBeliefEquals(b, batch, b.frame, 1e-12);
      EXPECT_EQ(returned + static_cast<int64_t>(rest.size()), frames);
      EXPECT_NEAR(smoother.log_likelihood(), batch.log_likelihood,
                  1e-12 * std::abs(batch.log_likelihood));
      EXPECT_THAT(InvalidArgumentMessage([&] { smoother.Push(l.row(0).transpose()); }),
                  ::testing::HasSubstr("flushed"));
      smoother.Reset();
      EXPECT_EQ(smoother.frames(), 0);
    }
  }
}

TEST(HhmmFixedLagSmootherTest, ImpossibleFramesLeaveTheSmootherUnchanged) {
  std::mt19937_64 rng(22);
  const HhmmStructure s = TinyStructure(false);
  const LogLikelihoodMatrix l = RandomProduction(rng, 10, 5);
  HhmmFixedLagSmoother smoother(s, 2), reference(s, 2);
  std::vector<HhmmFrameBelief> got, want;
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    if (t == 4) {
      const Eigen::VectorXd impossible = Eigen::VectorXd::Constant(5, kNegInf);
      EXPECT_THAT(InvalidArgumentMessage([&] { smoother.Push(impossible); }),
                  ::testing::HasSubstr("frame 4 has probability 0 under the HHMM"));
      EXPECT_THAT(InvalidArgumentMessage([&] { smoother.Push(Eigen::VectorXd::Zero(4)); }),
                  ::testing::HasSubstr("frame has 4 production log-likelihoods, expected 5"));
    }
    if (auto b = smoother.Push(l.row(t).transpose())) got.push_back(*b);
    if (auto b = reference.Push(l.row(t).transpose())) want.push_back(*b);
  }
  for (auto& b : smoother.Flush()) got.push_back(b);
  for (auto& b : reference.Flush()) want.push_back(b);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].frame, want[i].frame);
    EXPECT_TRUE(got[i].activities == want[i].activities);
    EXPECT_TRUE(got[i].primitive_ends == want[i].primitive_ends);
  }
  EXPECT_EQ(smoother.log_likelihood(), reference.log_likelihood());
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmFixedLagSmoother(s, -1); }),
              ::testing::HasSubstr("lag -1"));
  // With the top level's end, a stream that cannot end there cannot be flushed.
  const HhmmStructure ending = TinyStructure(true);
  HhmmFixedLagSmoother tilt(ending, 1);
  Eigen::VectorXd frame = Eigen::VectorXd::Constant(5, kNegInf);
  frame(2) = 0.0;  // TILT's first state, which cannot exit
  tilt.Push(frame);
  const double before = tilt.log_likelihood();
  EXPECT_THAT(InvalidArgumentMessage([&] { tilt.Flush(); }),
              ::testing::HasSubstr("the stream cannot end after frame 0"));
  EXPECT_EQ(tilt.log_likelihood(), before);
  frame(2) = kNegInf;
  frame(3) = 0.0;  // then its second, which can
  EXPECT_EQ(tilt.Push(frame)->frame, 0);
  EXPECT_EQ(tilt.Flush().size(), 1u);
}

TEST(HhmmSampleTest, FrequenciesAndDurationsMatchTheParameters) {
  const HhmmStructure s = TinyStructure(true);
  // First activities over 4000 sequences: pi^2 = (0.5, 0.3, 0.2), 3 sigma < 0.025.
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  double length = 0.0;
  const int sequences = 4000;
  for (int q = 0; q < sequences; ++q) {
    const HhmmSampledPath p = SampleHhmmPath(s, 100000, static_cast<uint64_t>(q));
    first(p.activity_labels.front()) += 1.0;
    length += static_cast<double>(p.product_states.size());
    EXPECT_EQ(p.steps.front(), HhmmStep::kStart);
  }
  first /= sequences;
  EXPECT_LE((first - s.top().initial).cwiseAbs().maxCoeff(), 0.025) << first.transpose();
  EXPECT_GT(length / sequences, 2.0);
  // Durations in one long stream (no top end): APPRH activities last
  // 1 / (1 - 0.5) = 2 frames (its slot repeats with 0.5); TILT instances
  // 1 / 0.4 + 1 / 0.5 = 4.5 frames (two geometric stays); within 0.05 and 0.15
  // (over 3 standard errors at these counts).
  const HhmmStructure open = TinyStructure(false);
  const HhmmSampledPath p = SampleHhmmPath(open, 200000, 5);
  ASSERT_EQ(p.product_states.size(), 200000u);
  double apprh = 0.0, apprh_count = 0.0, tilt = 0.0, tilt_count = 0.0;
  for (size_t t = 0; t < p.steps.size(); ++t) {
    const bool new_activity =
        p.steps[t] == HhmmStep::kStart || p.steps[t] == HhmmStep::kNextActivity;
    const bool new_primitive = p.steps[t] != HhmmStep::kWithinPrimitive;
    if (p.activity_labels[t] == 0) {
      apprh += 1.0;
      apprh_count += new_activity;
    }
    if (p.primitive_labels[t] == 2) {
      tilt += 1.0;
      tilt_count += new_primitive;
    }
    if (t > 0 && !new_activity) {
      EXPECT_EQ(p.activity_labels[t], p.activity_labels[t - 1]);
    }
    if (t > 0 && !new_primitive) {
      EXPECT_EQ(p.primitive_labels[t], p.primitive_labels[t - 1]);
    }
  }
  EXPECT_NEAR(apprh / apprh_count, 2.0, 0.05);
  EXPECT_NEAR(tilt / tilt_count, 4.5, 0.15);
  // Deterministic for a seed; another seed, another path.
  EXPECT_EQ(SampleHhmmPath(open, 500, 5).product_states,
            std::vector<int32_t>(p.product_states.begin(), p.product_states.begin() + 500));
  EXPECT_NE(SampleHhmmPath(open, 500, 6).product_states,
            SampleHhmmPath(open, 500, 5).product_states);
  EXPECT_THAT(InvalidArgumentMessage([&] { SampleHhmmPath(open, 0, 1); }),
              ::testing::HasSubstr("0 frames, expected at least 1"));
}

TEST(HhmmSampleTest, FramesComeFromTheProductionStatesEmissions) {
  const HhmmStructure s = TinyStructure(false);
  Eigen::MatrixXd means(5, 2);
  for (Eigen::Index i = 0; i < 5; ++i) means.row(i) << 10.0 * static_cast<double>(i), -3.0;
  const Hhmm<GaussianDiagEmission> model(s,
                                         GaussianDiagEmission(means, Eigen::MatrixXd::Ones(5, 2)));
  const HhmmSample sample = SampleHhmm(model, 50000, 9);
  EXPECT_EQ(sample.path.product_states, SampleHhmmPath(s, 50000, 9).product_states);
  ASSERT_EQ(sample.frames.rows(), 50000);
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(5, 2);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(5);
  for (Eigen::Index t = 0; t < sample.frames.rows(); ++t) {
    const int32_t q =
        s.product_states()[static_cast<size_t>(sample.path.product_states[static_cast<size_t>(t)])]
            .production_state;
    sum.row(q) += sample.frames.row(t);
    count(q) += 1.0;
  }
  for (Eigen::Index q = 0; q < 5; ++q) {
    ASSERT_GT(count(q), 1000.0);
    EXPECT_LE((sum.row(q) / count(q) - means.row(q)).cwiseAbs().maxCoeff(), 0.1) << q;
  }
  // The model scores its own samples: the decoded activities mostly agree.
  const HhmmPath path = model.Decode(ConstFramesView(sample.frames.data(), 2000, 2));
  int agree = 0;
  for (size_t t = 0; t < 2000; ++t) {
    agree += s.product_states()[static_cast<size_t>(path.product_states[t])].activity ==
             sample.path.activity_labels[t];
  }
  EXPECT_GT(agree, 1700);
}

}  // namespace
}  // namespace apprentice::models
