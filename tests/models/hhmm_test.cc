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

}  // namespace
}  // namespace apprentice::models
