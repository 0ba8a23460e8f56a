// SPDX-License-Identifier: Apache-2.0
// The two-level hierarchical HMM of seed 000 section 4 (Fig. 3, eqs. 1-5): the
// structure and its checks, and exact inference through two non-emitting
// junctions per frame (the header's recursion), never the dense flat chain.
//
// Notation (hhmm.h): product state j = (activity k, slot s, production state q
// of the slot's primitive p); slots of all activities are numbered g = 0..G-1
// in activity order, product states in slot order. Per frame t:
//   X1_t(g) = Sigma_q alpha_t(g, q) exit_p(q)          the primitive of slot g ends
//   X2_t(k) = Sigma_{g in k} X1_t(g) A^1_k(s, end)       activity k ends
//   E2_{t+1}(k) = Sigma_k' X2_t(k') A^2(k', k)            activity k begins (pi^2 at t = 0)
//   E1_{t+1}(g) = Sigma_{g' in k} X1_t(g') A^1_k(s', s) + pi^1_k(s) E2_{t+1}(k)
//   pred_{t+1}(g, q) = Sigma_q' alpha_t(g, q') A_p(q', q) + pi_p(q) E1_{t+1}(g)
// and the backward pass runs the transposes (W = entry values, V = exit values):
//   W1(g) = Sigma_q pi_p(q) w(g, q)
//   W2(k) = Sigma_{g in k} pi^1_k(s) W1(g)
//   V2(k') = Sigma_k A^2(k', k) W2(k)
//   V1(g') = Sigma_{g in k} A^1_k(s', s) W1(g) + A^1_k(s', end) V2(k)
//   beta_t(g, q') = Sigma_q A_p(q', q) w_{t+1}(g, q) + exit_p(q') V1(g)
// with w_{t+1} = e_{t+1} .* beta_{t+1} (e = exp(L) / c: the scaling of hmm.cc,
// Rabiner 1989 section V.A). On the scaled quantities,
//   P(the primitive of slot g ends after t | x) = X1_t(g) V1_t(g),
//   P(activity k ends after t | x) = X2_t(k) V2_t(k).

#include "apprentice/models/hhmm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <unordered_map>

#include <fmt/format.h>

#include "forward_step.h"
#include "sampling.h"

namespace apprentice::models {

struct HhmmStructure::Data {
  std::vector<HhmmPrimitive> primitives;
  std::vector<HhmmActivity> activities;
  NetworkGrammar top;
  HhmmOptions options;
  LabelVocabulary primitive_vocabulary, activity_vocabulary;
  std::vector<Eigen::Index> production_offsets;  // P + 1
  std::vector<HhmmProductState> product_states;
  std::vector<std::vector<int32_t>> parents;
  std::vector<bool> free;
  // Layout of the recursions.
  std::vector<int32_t> activity_slots;  // K + 1: first global slot of activity k.
  std::vector<int32_t> slot_states;     // G + 1: first product state of slot g.
  std::vector<int32_t> slot_activity, slot_primitive;
  Eigen::VectorXd slot_initial, slot_end;  // G: pi^1_k(s), A^1_k(s, end).
  std::vector<int32_t> state_slot;         // S
  std::vector<int32_t> state_production;   // S: the emission column of each product state
  // Slot g as the recursions read it (pointers into primitives' chains).
  struct Slot {
    int32_t first = 0;  // first product state
    int32_t count = 0;  // production states of the primitive
    int32_t activity = 0, slot = 0, primitive = 0;
    int32_t production = 0;                     // first emission column of the primitive
    const double* initial = nullptr;            // pi_p
    const double* exit = nullptr;               // exit_p
    const SparseTransitions* sparse = nullptr;  // A_p's non-zeros; null when A_p = 0
  };
  std::vector<Slot> slots;
  // Per product state: exit_p(q), pi_p(q) and slot g, so that the junctions
  // are one pass over the product states; and the slots whose primitive has
  // internal transitions (the only ones with work inside the slot).
  Eigen::VectorXd state_exit, state_initial, log_state_exit, log_state_initial;
  std::vector<int32_t> internal_slots;
  // All activities' A^1_k as one block-diagonal G x G matrix's non-zeros, in
  // SparseTransitions' two layouts (row: s -> s' by s, col: by s').
  SparseTransitions level_one;
  // Viterbi's back-pointer columns: slot g's exit state (-1: one state, always
  // 0) and product state j's predecessor within its primitive (-1: none).
  std::vector<int32_t> multi_state_slot, internal_state;
  int32_t num_multi_state_slots = 0, num_internal_states = 0;
  // Logs for Viterbi (log 0 = -inf).
  Eigen::VectorXd log_slot_initial, log_slot_end, log_top_initial, log_top_end;
  Eigen::MatrixXd log_top_transitions;                    // K x K
  std::vector<Eigen::MatrixXd> log_activity_transitions;  // per activity
  std::vector<Eigen::VectorXd> log_primitive_initial, log_primitive_exit;
};

namespace {

using internal::kNegInf;
using Data = HhmmStructure::Data;

std::string Quoted(const std::string& name) { return fmt::format("'{}'", name); }

LabelVocabulary Names(const std::vector<std::string>& names, const char* level) {
  std::unordered_map<std::string, size_t> seen;
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty()) throw InvalidArgument(fmt::format("{} {} has an empty name", level, i));
    const auto [it, added] = seen.emplace(names[i], i);
    if (!added) {
      throw InvalidArgument(
          fmt::format("{} name {} is used by {}s {} and {}, expected unique names", level,
                      Quoted(names[i]), level, it->second, i));
    }
  }
  return LabelVocabulary(names);
}

// An activity's level-1 chain (eqs. 1, 3, 4) as a grammar over its slots, so
// that it takes the same checks as the top level.
void CheckActivity(const HhmmActivity& a, size_t k, Eigen::Index num_primitives) {
  const std::string what = fmt::format("activity {} ({})", Quoted(a.name), k);
  if (a.slots.empty()) throw InvalidArgument(what + " has no slots, expected at least one");
  for (size_t s = 0; s < a.slots.size(); ++s) {
    if (a.slots[s] < 0 || a.slots[s] >= num_primitives) {
      throw InvalidArgument(fmt::format("{} slot {} names primitive {}, expected one in [0, {})",
                                        what, s, a.slots[s], num_primitives));
    }
  }
  const auto n = static_cast<Eigen::Index>(a.slots.size());
  if (a.end.size() != n) {
    throw InvalidArgument(fmt::format("{} has {} end probabilities for {} slots, expected one each",
                                      what, a.end.size(), n));
  }
  CheckGrammar(NetworkGrammar{a.initial, a.transitions, a.end}, n, what + " level-1");
}

std::shared_ptr<Data> Build(std::vector<HhmmPrimitive> primitives,
                            std::vector<HhmmActivity> activities, NetworkGrammar top,
                            HhmmOptions options) {
  if (primitives.empty()) throw InvalidArgument("an HHMM needs at least one primitive");
  if (activities.empty()) throw InvalidArgument("an HHMM needs at least one activity");
  auto d = std::make_shared<Data>();
  const auto num_p = static_cast<Eigen::Index>(primitives.size());
  const auto num_k = static_cast<Eigen::Index>(activities.size());
  std::vector<std::string> names;
  for (const auto& p : primitives) names.push_back(p.name);
  d->primitive_vocabulary = Names(names, "primitive");
  names.clear();
  for (const auto& a : activities) names.push_back(a.name);
  d->activity_vocabulary = Names(names, "activity");
  d->production_offsets.push_back(0);
  for (size_t p = 0; p < primitives.size(); ++p) {
    if (!primitives[p].chain.exit()) {
      throw InvalidArgument(
          fmt::format("primitive {} ({}) has no exit probabilities, expected a chain that ends",
                      Quoted(primitives[p].name), p));
    }
    d->production_offsets.push_back(d->production_offsets.back() +
                                    primitives[p].chain.num_states());
  }
  for (size_t k = 0; k < activities.size(); ++k) CheckActivity(activities[k], k, num_p);
  CheckGrammar(top, num_k, "top-level");
  d->parents.resize(primitives.size());
  d->activity_slots.push_back(0);
  d->slot_states.push_back(0);
  std::vector<double> slot_initial, slot_end;
  for (size_t k = 0; k < activities.size(); ++k) {
    const HhmmActivity& a = activities[k];
    for (size_t s = 0; s < a.slots.size(); ++s) {
      const int32_t p = a.slots[s];
      auto& parents = d->parents[static_cast<size_t>(p)];
      if (parents.empty() || parents.back() != static_cast<int32_t>(k)) {
        parents.push_back(static_cast<int32_t>(k));
      }
      const auto g = static_cast<int32_t>(d->slot_activity.size());
      d->slot_activity.push_back(static_cast<int32_t>(k));
      d->slot_primitive.push_back(p);
      slot_initial.push_back(a.initial(static_cast<Eigen::Index>(s)));
      slot_end.push_back(a.end(static_cast<Eigen::Index>(s)));
      const Eigen::Index n = primitives[static_cast<size_t>(p)].chain.num_states();
      for (Eigen::Index q = 0; q < n; ++q) {
        d->product_states.push_back(
            {static_cast<int32_t>(k), static_cast<int32_t>(s), p, static_cast<int32_t>(q),
             static_cast<int32_t>(d->production_offsets[static_cast<size_t>(p)] + q)});
        d->state_slot.push_back(g);
      }
      d->slot_states.push_back(static_cast<int32_t>(d->product_states.size()));
    }
    d->activity_slots.push_back(static_cast<int32_t>(d->slot_activity.size()));
    d->free.push_back(a.slots.size() == 1 &&
                      primitives[static_cast<size_t>(a.slots[0])].name == a.name);
  }
  for (size_t p = 0; p < primitives.size(); ++p) {
    if (d->parents[p].empty()) {
      throw InvalidArgument(
          fmt::format("primitive {} ({}) fills no slot, expected at least one activity to use it "
                      "(a primitive of no activity is an activity of one slot with its name)",
                      Quoted(primitives[p].name), p));
    }
  }
  d->slot_initial = Eigen::Map<const Eigen::VectorXd>(
      slot_initial.data(), static_cast<Eigen::Index>(slot_initial.size()));
  d->slot_end = Eigen::Map<const Eigen::VectorXd>(slot_end.data(),
                                                  static_cast<Eigen::Index>(slot_end.size()));
  // std::log per entry: Eigen's vectorised log trips GCC 12's false
  // -Wuninitialized on the AVX-512 intrinsics (as lanes.h notes for exp).
  auto log = [](const auto& m) {
    return Eigen::MatrixXd(m.unaryExpr([](double v) { return std::log(v); }));
  };
  d->log_slot_initial = log(d->slot_initial);
  d->log_slot_end = log(d->slot_end);
  d->log_top_initial = log(top.initial);
  if (top.end) d->log_top_end = log(*top.end);
  d->log_top_transitions = log(top.transitions);
  for (const auto& a : activities) d->log_activity_transitions.push_back(log(a.transitions));
  for (const auto& p : primitives) {
    d->log_primitive_initial.push_back(log(p.chain.initial()));
    d->log_primitive_exit.push_back(log(*p.chain.exit()));
  }
  d->primitives = std::move(primitives);
  d->activities = std::move(activities);
  d->top = std::move(top);
  d->options = options;
  for (const HhmmProductState& st : d->product_states) {
    d->state_production.push_back(st.production_state);
  }
  for (size_t g = 0; g < d->slot_activity.size(); ++g) {
    const int32_t p = d->slot_primitive[g];
    const StateChain& c = d->primitives[static_cast<size_t>(p)].chain;
    Data::Slot v;
    v.first = d->slot_states[g];
    v.count = static_cast<int32_t>(c.num_states());
    v.activity = d->slot_activity[g];
    v.slot = d->product_states[static_cast<size_t>(v.first)].slot;
    v.primitive = p;
    v.production = static_cast<int32_t>(d->production_offsets[static_cast<size_t>(p)]);
    v.initial = c.initial().data();
    v.exit = c.exit()->data();
    v.sparse = c.num_nonzero_transitions() > 0 ? &c.sparse_transitions() : nullptr;
    d->slots.push_back(v);
    if (v.sparse != nullptr) d->internal_slots.push_back(static_cast<int32_t>(g));
  }
  SparseTransitions& l1 = d->level_one;
  const auto num_slots = static_cast<int32_t>(d->slots.size());
  l1.row_offsets.assign(1, 0);
  l1.col_offsets.assign(1, 0);
  for (int32_t g = 0; g < num_slots; ++g) {
    // Slot g = (k, s): its row A^1_k(s, .) and its column A^1_k(., s), in slot order.
    const int32_t k = d->slot_activity[static_cast<size_t>(g)];
    const int32_t first = d->activity_slots[static_cast<size_t>(k)];
    const int32_t n = d->activity_slots[static_cast<size_t>(k + 1)] - first;
    const Eigen::MatrixXd& a1 = d->activities[static_cast<size_t>(k)].transitions;
    for (int32_t u = 0; u < n; ++u) {
      if (a1(g - first, u) != 0.0) {
        l1.row_targets.push_back(first + u);
        l1.row_values.push_back(a1(g - first, u));
      }
      if (a1(u, g - first) != 0.0) {
        l1.col_sources.push_back(first + u);
        l1.col_values.push_back(a1(u, g - first));
        l1.col_log_values.push_back(std::log(a1(u, g - first)));
      }
    }
    l1.row_offsets.push_back(static_cast<int32_t>(l1.row_targets.size()));
    l1.col_offsets.push_back(static_cast<int32_t>(l1.col_sources.size()));
  }
  d->state_exit.resize(static_cast<Eigen::Index>(d->product_states.size()));
  d->state_initial.resize(d->state_exit.size());
  for (size_t j = 0; j < d->product_states.size(); ++j) {
    const HhmmProductState& st = d->product_states[j];
    const StateChain& c = d->primitives[static_cast<size_t>(st.primitive)].chain;
    d->state_exit(static_cast<Eigen::Index>(j)) = (*c.exit())(st.local_state);
    d->state_initial(static_cast<Eigen::Index>(j)) = c.initial()(st.local_state);
  }
  for (const Data::Slot& v : d->slots) {
    d->multi_state_slot.push_back(v.count > 1 ? d->num_multi_state_slots++ : -1);
    for (int32_t q = 0; q < v.count; ++q) {
      d->internal_state.push_back(v.sparse != nullptr ? d->num_internal_states++ : -1);
    }
  }
  d->log_state_exit = log(d->state_exit);
  d->log_state_initial = log(d->state_initial);
  return d;
}

}  // namespace

StateChain SingleStatePrimitiveChain() {
  return StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Zero(1, 1),
                    Eigen::VectorXd::Ones(1));
}

HhmmStructure::HhmmStructure(std::vector<HhmmPrimitive> primitives,
                             std::vector<HhmmActivity> activities, NetworkGrammar top,
                             HhmmOptions options)
    : data_(Build(std::move(primitives), std::move(activities), std::move(top), options)) {}

Eigen::Index HhmmStructure::num_primitives() const {
  return static_cast<Eigen::Index>(data_->primitives.size());
}
Eigen::Index HhmmStructure::num_activities() const {
  return static_cast<Eigen::Index>(data_->activities.size());
}
Eigen::Index HhmmStructure::num_production_states() const {
  return data_->production_offsets.back();
}
Eigen::Index HhmmStructure::num_product_states() const {
  return static_cast<Eigen::Index>(data_->product_states.size());
}
Eigen::Index HhmmStructure::production_offset(Eigen::Index p) const {
  if (p < 0 || p > num_primitives()) {
    throw InvalidArgument(
        fmt::format("primitive {}, expected one in [0, {}]", p, num_primitives()));
  }
  return data_->production_offsets[static_cast<size_t>(p)];
}
const std::vector<HhmmPrimitive>& HhmmStructure::primitives() const { return data_->primitives; }
const std::vector<HhmmActivity>& HhmmStructure::activities() const { return data_->activities; }
const NetworkGrammar& HhmmStructure::top() const { return data_->top; }
HhmmOptions HhmmStructure::options() const { return data_->options; }
const LabelVocabulary& HhmmStructure::primitive_vocabulary() const {
  return data_->primitive_vocabulary;
}
const LabelVocabulary& HhmmStructure::activity_vocabulary() const {
  return data_->activity_vocabulary;
}
const std::vector<HhmmProductState>& HhmmStructure::product_states() const {
  return data_->product_states;
}
const std::vector<int32_t>& HhmmStructure::parents(Eigen::Index p) const {
  if (p < 0 || p >= num_primitives()) {
    throw InvalidArgument(
        fmt::format("primitive {}, expected one in [0, {})", p, num_primitives()));
  }
  return data_->parents[static_cast<size_t>(p)];
}
bool HhmmStructure::is_free_primitive(Eigen::Index k) const {
  if (k < 0 || k >= num_activities()) {
    throw InvalidArgument(fmt::format("activity {}, expected one in [0, {})", k, num_activities()));
  }
  return data_->free[static_cast<size_t>(k)];
}

StateChain HhmmStructure::Flatten() const {
  // The flat transition (k, s, q) -> (k', s', q') of the header's recursion
  // with the junctions multiplied out:
  //   [k = k', s = s'] A_p(q, q') + exit_p(q) ([k = k'] A^1_k(s, s') pi_p'(q')
  //                                + A^1_k(s, end) A^2(k, k') pi^1_k'(s') pi_p'(q')).
  // Only non-zero products are written, so structural zeros stay exact.
  const Data& d = *data_;
  const Eigen::Index n = num_product_states();
  const auto& states = d.product_states;
  auto chain_of = [&](Eigen::Index j) -> const StateChain& {
    return d.primitives[static_cast<size_t>(states[static_cast<size_t>(j)].primitive)].chain;
  };
  Eigen::VectorXd initial(n);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const HhmmProductState& to = states[static_cast<size_t>(j)];
    const int32_t g = d.state_slot[static_cast<size_t>(j)];
    initial(j) =
        d.top.initial(to.activity) * d.slot_initial(g) * chain_of(j).initial()(to.local_state);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const HhmmProductState& from = states[static_cast<size_t>(i)];
    const StateChain& c = chain_of(i);
    const int32_t gi = d.state_slot[static_cast<size_t>(i)];
    const double leave = (*c.exit())(from.local_state);
    const HhmmActivity& ai = d.activities[static_cast<size_t>(from.activity)];
    for (Eigen::Index j = 0; j < n; ++j) {
      const HhmmProductState& to = states[static_cast<size_t>(j)];
      const int32_t gj = d.state_slot[static_cast<size_t>(j)];
      double v = gi == gj ? c.transitions()(from.local_state, to.local_state) : 0.0;
      const double enter = chain_of(j).initial()(to.local_state);
      if (leave > 0.0 && enter > 0.0) {
        double next = 0.0;
        if (to.activity == from.activity) next += ai.transitions(from.slot, to.slot);
        const double up =
            d.slot_end(gi) * d.top.transitions(from.activity, to.activity) * d.slot_initial(gj);
        v += leave * (next + up) * enter;
      }
      a(i, j) = v;
    }
  }
  std::optional<Eigen::VectorXd> exit;
  if (d.top.end) {
    exit = Eigen::VectorXd(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const HhmmProductState& from = states[static_cast<size_t>(i)];
      (*exit)(i) = (*chain_of(i).exit())(from.local_state) *
                   d.slot_end(d.state_slot[static_cast<size_t>(i)]) * (*d.top.end)(from.activity);
    }
  }
  return StateChain(std::move(initial), std::move(a), std::move(exit), d.options.kernel);
}

LogLikelihoodMatrix HhmmStructure::GatherProductColumns(
    const LogLikelihoodMatrix& production) const {
  if (production.cols() != num_production_states()) {
    throw InvalidArgument(
        fmt::format("production log-likelihoods have {} columns, expected {} (production states)",
                    production.cols(), num_production_states()));
  }
  LogLikelihoodMatrix out(production.rows(), num_product_states());
  for (Eigen::Index j = 0; j < out.cols(); ++j) {
    out.col(j) = production.col(data_->product_states[static_cast<size_t>(j)].production_state);
  }
  return out;
}

// ------------------------------------------------------------------ counts

HhmmCounts HhmmCounts::Zero(const HhmmStructure& structure) {
  HhmmCounts c;
  const Eigen::Index k = structure.num_activities();
  c.top_initial.setZero(k);
  c.top_transitions.setZero(k, k);
  c.top_end.setZero(k);
  for (const HhmmActivity& a : structure.activities()) {
    const auto n = static_cast<Eigen::Index>(a.slots.size());
    c.activity_initial.push_back(Eigen::VectorXd::Zero(n));
    c.activity_transitions.push_back(Eigen::MatrixXd::Zero(n, n));
    c.activity_end.push_back(Eigen::VectorXd::Zero(n));
  }
  for (const HhmmPrimitive& p : structure.primitives()) {
    const Eigen::Index n = p.chain.num_states();
    c.primitive_initial.push_back(Eigen::VectorXd::Zero(n));
    c.primitive_transitions.push_back(Eigen::MatrixXd::Zero(n, n));
    c.primitive_exit.push_back(Eigen::VectorXd::Zero(n));
  }
  return c;
}

namespace {

// Calls f(mine, theirs, name) on every pair of statistics, after checking shapes.
template <class Counts, class F>
void ForEachStatistic(Counts& a, const HhmmCounts& b, F f) {
  auto same = [](const auto& x, const auto& y) {
    return x.rows() == y.rows() && x.cols() == y.cols();
  };
  auto lists = [&](auto& x, const auto& y, const char* name) {
    if (x.size() != y.size()) {
      throw InvalidArgument(fmt::format("HHMM counts have {} {} entries and {}, expected the same",
                                        x.size(), name, y.size()));
    }
    for (size_t i = 0; i < x.size(); ++i) {
      if (!same(x[i], y[i])) {
        throw InvalidArgument(
            fmt::format("HHMM counts {} entry {} is {}×{} and {}×{}, expected the same shape", name,
                        i, x[i].rows(), x[i].cols(), y[i].rows(), y[i].cols()));
      }
    }
  };
  auto one = [&](auto& x, const auto& y, const char* name) {
    if (!same(x, y)) {
      throw InvalidArgument(fmt::format("HHMM counts {} are {}×{} and {}×{}, expected the same",
                                        name, x.rows(), x.cols(), y.rows(), y.cols()));
    }
  };
  one(a.top_initial, b.top_initial, "top_initial");
  one(a.top_transitions, b.top_transitions, "top_transitions");
  one(a.top_end, b.top_end, "top_end");
  lists(a.activity_initial, b.activity_initial, "activity_initial");
  lists(a.activity_transitions, b.activity_transitions, "activity_transitions");
  lists(a.activity_end, b.activity_end, "activity_end");
  lists(a.primitive_initial, b.primitive_initial, "primitive_initial");
  lists(a.primitive_transitions, b.primitive_transitions, "primitive_transitions");
  lists(a.primitive_exit, b.primitive_exit, "primitive_exit");
  f(a.top_initial, b.top_initial);
  f(a.top_transitions, b.top_transitions);
  f(a.top_end, b.top_end);
  auto each = [&](auto& x, const auto& y) {
    for (size_t i = 0; i < x.size(); ++i) f(x[i], y[i]);
  };
  each(a.activity_initial, b.activity_initial);
  each(a.activity_transitions, b.activity_transitions);
  each(a.activity_end, b.activity_end);
  each(a.primitive_initial, b.primitive_initial);
  each(a.primitive_transitions, b.primitive_transitions);
  each(a.primitive_exit, b.primitive_exit);
}

}  // namespace

void HhmmCounts::Merge(const HhmmCounts& other) {
  ForEachStatistic(*this, other, [](auto& x, const auto& y) { x += y; });
  log_likelihood += other.log_likelihood;
  sequences += other.sequences;
}

void HhmmCounts::Interpolate(const HhmmCounts& other, double step) {
  if (!(step >= 0.0 && step <= 1.0)) {
    throw InvalidArgument(fmt::format("step {}, expected a value in [0, 1]", step));
  }
  ForEachStatistic(*this, other,
                   [step](auto& x, const auto& y) { x = (1.0 - step) * x + step * y; });
  log_likelihood = (1.0 - step) * log_likelihood + step * other.log_likelihood;
  sequences += other.sequences;
}

// ------------------------------------------------------------ the recursion

namespace {

// Frame t's labels (kUnlabelled: any).
struct FrameLabels {
  int32_t activity = kUnlabelled;
  int32_t primitive = kUnlabelled;
};

void CheckLabelSpan(std::span<const int32_t> labels, Eigen::Index frames, int32_t size,
                    const char* level) {
  if (labels.empty()) return;
  if (static_cast<Eigen::Index>(labels.size()) != frames) {
    throw InvalidArgument(fmt::format("{} {} labels for {} frames, expected one per frame",
                                      labels.size(), level, frames));
  }
  for (size_t t = 0; t < labels.size(); ++t) {
    if (labels[t] < kUnlabelled || labels[t] >= size) {
      throw InvalidArgument(
          fmt::format("{} label of frame {} is {}, expected an id in [0, {}) or {} (unlabelled)",
                      level, t, labels[t], size, kUnlabelled));
    }
  }
}

void CheckInput(const HhmmStructure& s, const LogLikelihoodMatrix& production,
                const HhmmLabels& labels) {
  if (production.cols() != s.num_production_states()) {
    throw InvalidArgument(
        fmt::format("production log-likelihoods have {} columns, expected {} (production states)",
                    production.cols(), s.num_production_states()));
  }
  if (production.rows() == 0) throw InvalidArgument("empty sequence, expected at least one frame");
  CheckLabelSpan(labels.activities, production.rows(), s.activity_vocabulary().size(), "activity");
  CheckLabelSpan(labels.primitives, production.rows(), s.primitive_vocabulary().size(),
                 "primitive");
}

FrameLabels LabelsAt(const HhmmLabels& labels, Eigen::Index t) {
  FrameLabels out;
  if (!labels.activities.empty()) out.activity = labels.activities[static_cast<size_t>(t)];
  if (!labels.primitives.empty()) out.primitive = labels.primitives[static_cast<size_t>(t)];
  return out;
}

// The junction arithmetic on one structure, with its per-frame buffers. All
// vectors are scaled as alpha^ (forward) or beta^ (backward).
class Recursion {
 public:
  using Slot = Data::Slot;

  explicit Recursion(const Data& d)
      : d_(d),
        num_slots_(static_cast<Eigen::Index>(d.slots.size())),
        num_activities_(static_cast<Eigen::Index>(d.activities.size())),
        num_states_(static_cast<Eigen::Index>(d.product_states.size())),
        num_production_(d.production_offsets.back()),
        x1_(num_slots_),
        x2_(num_activities_),
        e1_(num_slots_),
        e2_(num_activities_),
        w1_(num_slots_),
        w2_(num_activities_),
        v1_(num_slots_),
        v2_(num_activities_) {}

  Eigen::Index num_states() const { return num_states_; }
  Eigen::Index num_slots() const { return num_slots_; }
  Eigen::Index num_activities() const { return num_activities_; }
  Eigen::Index num_production() const { return num_production_; }
  const Data& data() const { return d_; }
  const Slot& slot(Eigen::Index g) const { return d_.slots[static_cast<size_t>(g)]; }

  // The exit junctions of alpha: X1 (per slot) and X2 (per activity).
  void Exits(const double* alpha) {
    x1_.setZero();
    const int32_t* slot_of = d_.state_slot.data();
    const double* exit = d_.state_exit.data();
    for (Eigen::Index j = 0; j < num_states_; ++j) x1_(slot_of[j]) += alpha[j] * exit[j];
    for (Eigen::Index k = 0; k < num_activities_; ++k) {
      double sum = 0.0;
      for (int32_t g = d_.activity_slots[static_cast<size_t>(k)];
           g < d_.activity_slots[static_cast<size_t>(k + 1)]; ++g) {
        sum += x1_(g) * d_.slot_end(g);
      }
      x2_(k) = sum;
    }
  }

  // The entry junctions of the next frame from X1, X2 (Exits first): E2, E1.
  void Entries() {
    e2_.noalias() = d_.top.transitions.transpose() * x2_;
    LevelOne(true, x1_, d_.slot_initial, e2_, e1_);
  }

  // The level-1 junction of every activity k over its slots g' in k:
  //   out(g) = Sigma_g' A^1_k(g', g) in(g') + weight(g) up(k)   (transposed: entries),
  //   out(g) = Sigma_g' A^1_k(g, g') in(g') + weight(g) up(k)   (else: exit values),
  // over the non-zeros of the block-diagonal A^1 of all activities.
  void LevelOne(bool transposed, const Eigen::VectorXd& in, const Eigen::VectorXd& weight,
                const Eigen::VectorXd& up, Eigen::VectorXd& out) const {
    for (Eigen::Index g = 0; g < num_slots_; ++g) out(g) = weight(g) * up(slot(g).activity);
    const SparseTransitions& l1 = d_.level_one;
    if (transposed) {
      AddSparse(l1.col_offsets.data(), l1.col_sources.data(), l1.col_values.data(),
                static_cast<int32_t>(num_slots_), in.data(), out.data());
    } else {
      AddSparse(l1.row_offsets.data(), l1.row_targets.data(), l1.row_values.data(),
                static_cast<int32_t>(num_slots_), in.data(), out.data());
    }
  }

  // The first frame's entries: E2 = pi^2, E1 = pi^1 pi^2.
  void FirstEntries() {
    e2_ = d_.top.initial;
    for (Eigen::Index g = 0; g < num_slots_; ++g)
      e1_(g) = d_.slot_initial(g) * e2_(slot(g).activity);
  }

  // pred_{t+1} from alpha^_t (null at t = 0): Exits, Entries, then within each slot.
  void Predict(const double* alpha, double* pred) {
    if (alpha == nullptr) {
      FirstEntries();
    } else {
      Exits(alpha);
      Entries();
    }
    const int32_t* slot_of = d_.state_slot.data();
    const double* pi = d_.state_initial.data();
    for (Eigen::Index j = 0; j < num_states_; ++j) pred[j] = pi[j] * e1_(slot_of[j]);
    if (alpha == nullptr) return;
    for (const int32_t g : d_.internal_slots) {
      const Slot& v = slot(g);
      const SparseTransitions& sp = *v.sparse;  // By target: the predecessors of q.
      AddSparse(sp.col_offsets.data(), sp.col_sources.data(), sp.col_values.data(), v.count,
                alpha + v.first, pred + v.first);
    }
  }

  // alpha^_t = pred .* exp(L_t) (allowed states only) / c_t, and the scaled
  // production emissions exp(L_t) / c_t (P values). Returns c_t as hmm.cc's
  // FrameScale; offset -inf when the frame is impossible.
  internal::FrameScale Emit(const double* pred, const double* l, FrameLabels labels, Eigen::Index t,
                            double* alpha, double* scaled) {
    Eigen::Map<const Eigen::ArrayXd> lv(l, num_production_);
    Eigen::Map<Eigen::ArrayXd> e(scaled, num_production_);
    const double m = lv.maxCoeff();
    if (std::isnan(lv.sum()) || m == std::numeric_limits<double>::infinity()) {
      throw InvalidArgument(
          fmt::format("production log-likelihoods of frame {} hold NaN or +inf", t));
    }
    if (m == kNegInf) return {kNegInf, 1.0};
    internal::ShiftedExp(l, num_production_, m, scaled);
    const bool constrained = labels.activity != kUnlabelled || labels.primitive != kUnlabelled;
    const int32_t* column = d_.state_production.data();
    double s = 0.0;
    for (Eigen::Index j = 0; j < num_states_; ++j) {
      const double v = pred[j] * scaled[column[j]];
      alpha[j] = v;
      s += v;
    }
    if (constrained) {
      s = 0.0;
      for (Eigen::Index j = 0; j < num_states_; ++j) {
        if (!Allowed(d_.product_states[static_cast<size_t>(j)], labels)) alpha[j] = 0.0;
        s += alpha[j];
      }
    }
    if (s > internal::kFastPathFloor) {
      const double inv = 1.0 / s;
      for (Eigen::Index j = 0; j < num_states_; ++j) alpha[j] *= inv;
      e *= inv;
      return {m, s};
    }
    // Log domain (a reachable state far below an unreachable one).
    double big = kNegInf;
    for (Eigen::Index j = 0; j < num_states_; ++j) {
      const bool on = pred[j] > 0.0 &&
                      (!constrained || Allowed(d_.product_states[static_cast<size_t>(j)], labels));
      alpha[j] = on ? std::log(pred[j]) + l[column[j]] : kNegInf;
      big = std::max(big, alpha[j]);
    }
    if (big == kNegInf) return {kNegInf, 1.0};
    s = 0.0;
    for (Eigen::Index j = 0; j < num_states_; ++j) {
      alpha[j] = std::exp(alpha[j] - big);
      s += alpha[j];
    }
    for (Eigen::Index j = 0; j < num_states_; ++j) alpha[j] /= s;
    const double log_scale = big + std::log(s);
    for (Eigen::Index p = 0; p < num_production_; ++p) {
      e(p) = std::exp(std::min(l[p] - log_scale, internal::kMaxLogScaled));
    }
    return {log_scale, 1.0};
  }

  // The end of a sequence after alpha^ (its last frame): with top().end, s =
  // Sigma_k X2(k) end(k) and beta^ = exit_p(q) A^1_k(s, end) end(k) / s, V1, V2
  // the same without exit_p; without, beta^ = V1 = V2 = 1 (cut off: the last
  // frame's ends are the model's termination probabilities). Returns s (1
  // without end); 0 when nothing can end.
  double End(const double* alpha, double* beta) {
    if (!d_.top.end) {
      CutOff(beta);
      return 1.0;
    }
    Exits(alpha);
    const double s = x2_.dot(*d_.top.end);
    if (!(s > 0.0)) return 0.0;
    v2_ = *d_.top.end / s;
    for (Eigen::Index g = 0; g < num_slots_; ++g) {
      const Slot& v = slot(g);
      v1_(g) = d_.slot_end(g) * v2_(v.activity);
      for (int32_t q = 0; q < v.count; ++q) beta[v.first + q] = v.exit[q] * v1_(g);
    }
    return s;
  }

  // The end of a sequence that is cut off (or of a stream that goes on):
  // beta^ = V1 = V2 = 1.
  void CutOff(double* beta) {
    std::fill(beta, beta + num_states_, 1.0);
    v1_.setOnes();
    v2_.setOnes();
  }

  // The entry values of w = e .* beta^ of a frame: W1 (per slot), W2 (per activity).
  void EntryValues(const double* w) {
    w1_.setZero();
    const int32_t* slot_of = d_.state_slot.data();
    const double* pi = d_.state_initial.data();
    for (Eigen::Index j = 0; j < num_states_; ++j) w1_(slot_of[j]) += pi[j] * w[j];
    for (Eigen::Index k = 0; k < num_activities_; ++k) {
      double sum = 0.0;
      for (int32_t g = d_.activity_slots[static_cast<size_t>(k)];
           g < d_.activity_slots[static_cast<size_t>(k + 1)]; ++g) {
        sum += d_.slot_initial(g) * w1_(g);
      }
      w2_(k) = sum;
    }
  }

  // beta^_t from w_{t+1}: EntryValues, the exit values V2, V1, then within each
  // slot. Zero where alpha^_t is (unreachable: beta^ may have overflowed; unused).
  void Back(const double* w, const double* alpha, double* beta) {
    EntryValues(w);
    v2_.noalias() = d_.top.transitions * w2_;
    LevelOne(false, w1_, d_.slot_end, v2_, v1_);
    const int32_t* slot_of = d_.state_slot.data();
    const double* exit = d_.state_exit.data();
    for (Eigen::Index j = 0; j < num_states_; ++j) beta[j] = exit[j] * v1_(slot_of[j]);
    for (const int32_t g : d_.internal_slots) {
      const Slot& v = slot(g);
      const SparseTransitions& sp = *v.sparse;  // By source: the successors of q.
      AddSparse(sp.row_offsets.data(), sp.row_targets.data(), sp.row_values.data(), v.count,
                w + v.first, beta + v.first);
    }
    // One select per state, not a branch: which states are unreachable changes
    // from frame to frame, so a branch mispredicts.
    for (Eigen::Index j = 0; j < num_states_; ++j) beta[j] = alpha[j] == 0.0 ? 0.0 : beta[j];
  }

  // w = e .* beta^ per product state from the scaled production emissions.
  void Weigh(const double* scaled, const double* beta, double* w) const {
    const int32_t* column = d_.state_production.data();
    for (Eigen::Index j = 0; j < num_states_; ++j) w[j] = scaled[column[j]] * beta[j];
  }

  // out[q] += Sigma_i value[i] x[index[i]] over i in [offsets[q], offsets[q + 1]): a
  // primitive's transitions in one of SparseTransitions' two layouts.
  static void AddSparse(const int32_t* offsets, const int32_t* index, const double* value,
                        int32_t n, const double* x, double* out) {
    for (int32_t q = 0; q < n; ++q) {
      double sum = 0.0;
      for (int32_t i = offsets[q]; i < offsets[q + 1]; ++i) sum += value[i] * x[index[i]];
      out[q] += sum;
    }
  }

  static bool Allowed(const HhmmProductState& s, FrameLabels labels) {
    return (labels.activity == kUnlabelled || labels.activity == s.activity) &&
           (labels.primitive == kUnlabelled || labels.primitive == s.primitive);
  }

  const Eigen::VectorXd& x1() const { return x1_; }
  const Eigen::VectorXd& x2() const { return x2_; }
  const Eigen::VectorXd& e1() const { return e1_; }
  const Eigen::VectorXd& e2() const { return e2_; }
  const Eigen::VectorXd& w1() const { return w1_; }
  const Eigen::VectorXd& w2() const { return w2_; }
  const Eigen::VectorXd& v1() const { return v1_; }
  const Eigen::VectorXd& v2() const { return v2_; }

 private:
  const Data& d_;
  Eigen::Index num_slots_, num_activities_, num_states_, num_production_;
  Eigen::VectorXd x1_, x2_, e1_, e2_, w1_, w2_, v1_, v2_;
};

// What a frame's posteriors are, from alpha^_t, beta^_t and the frame's exit
// values V1, V2 (after r.Exits(alpha)): gamma = alpha^ .* beta^ per product
// state (`product`), summed per slot into `production`, `activities` and
// `primitives`, and the ends X1 V1 (summed per primitive) and X2 V2. The
// summed outputs must start at zero; null outputs are skipped (product,
// production). One function for the batch pass and the smoother, so that
// both sum in the same order.
struct FrameOutputs {
  double* product = nullptr;
  double* production = nullptr;
  double* activities = nullptr;
  double* primitives = nullptr;
  double* activity_ends = nullptr;
  double* primitive_ends = nullptr;
};
void Describe(const Recursion& r, const double* alpha, const double* beta,
              const Eigen::VectorXd& v1, const Eigen::VectorXd& v2, FrameOutputs out) {
  for (Eigen::Index g = 0; g < r.num_slots(); ++g) {
    const Recursion::Slot& v = r.slot(g);
    double sum = 0.0;
    for (int32_t q = 0; q < v.count; ++q) {
      const double gamma = alpha[v.first + q] * beta[v.first + q];
      sum += gamma;
      if (out.product != nullptr) out.product[v.first + q] = gamma;
      if (out.production != nullptr) out.production[v.production + q] += gamma;
    }
    if (out.activities == nullptr) continue;
    out.activities[v.activity] += sum;
    out.primitives[v.primitive] += sum;
    out.primitive_ends[v.primitive] += r.x1()(g) * v1(g);
  }
  if (out.activity_ends != nullptr) {
    for (Eigen::Index k = 0; k < r.num_activities(); ++k) out.activity_ends[k] = r.x2()(k) * v2(k);
  }
}

// The forward pass over a whole sequence: alpha^ (T x S) and the scaled
// production emissions (T x P) kept when `alpha` is given, else only the last
// frame (in `last`). Returns Sigma log c_t, or -inf with *failed = the frame.
double ForwardPass(Recursion& r, const LogLikelihoodMatrix& production, const HhmmLabels& labels,
                   LogLikelihoodMatrix* alpha, LogLikelihoodMatrix* scaled, Eigen::VectorXd* last,
                   Eigen::Index* failed) {
  const Eigen::Index frames = production.rows(), n = r.num_states();
  Eigen::VectorXd pred(n), cur(n), prev(n), e(r.num_production());
  if (alpha != nullptr) {
    alpha->resize(frames, n);
    scaled->resize(frames, r.num_production());
  }
  internal::LogScaleSum sum;
  for (Eigen::Index t = 0; t < frames; ++t) {
    const double* before =
        t == 0 ? nullptr : (alpha != nullptr ? alpha->row(t - 1).data() : prev.data());
    r.Predict(before, pred.data());
    double* out = alpha != nullptr ? alpha->row(t).data() : cur.data();
    double* em = scaled != nullptr ? scaled->row(t).data() : e.data();
    const internal::FrameScale c =
        r.Emit(pred.data(), production.row(t).data(), LabelsAt(labels, t), t, out, em);
    if (c.offset == kNegInf) {
      *failed = t;
      return kNegInf;
    }
    sum.Add(c);
    if (alpha == nullptr) prev.swap(cur);
  }
  *failed = -1;
  if (last != nullptr)
    *last = alpha != nullptr ? Eigen::VectorXd(alpha->row(frames - 1).transpose()) : prev;
  return sum.Total();
}

// What the forward-backward pass fills (each optional).
struct Outputs {
  HhmmPosteriors* posteriors = nullptr;
  LogLikelihoodMatrix* production = nullptr;
  HhmmCounts* counts = nullptr;
};

// The recursion is scaled as hmm.cc's ForwardBackward, and has the same
// limit: emissions hundreds of nats apart (seed 000's tiny variances) can
// flush the likely path's forward mass to 0 or a denormal, and then beta^
// overflows (NaN posteriors) or the posteriors are wrong. hmm.cc redoes such
// a sequence in the log domain; here it is refused, naming the frame, so
// that no NaN or wrong posterior reaches training. The check is hmm.cc's:
// every production-posterior row sums to 1 (within kMaxPosteriorDrift: a
// needed mass lost at frame u shows in every row before u) and all are finite,
// the counts too.
constexpr double kMaxPosteriorDrift = 1e-6;

void CheckScaledPosteriors(const LogLikelihoodMatrix& production, HhmmCounts* counts) {
  const Eigen::Index frames = production.rows();
  Eigen::Index lost = -1;
  for (Eigen::Index t = 0; t < frames; ++t) {
    const double sum = production.row(t).sum();
    if (!std::isfinite(sum)) {
      throw InvalidArgument(fmt::format(
          "frame {}: the HHMM's scaled forward-backward overflowed (posteriors sum to {}): the "
          "production log-likelihoods differ by too many nats between states for its scaling",
          t, sum));
    }
    if (std::abs(sum - 1.0) > kMaxPosteriorDrift) lost = t;
  }
  if (lost >= 0) {
    throw InvalidArgument(fmt::format(
        "frame {}: the HHMM's scaled forward-backward lost the likely path there (the posteriors "
        "of frame {} sum to {}): the production log-likelihoods differ by too many nats between "
        "states for its scaling",
        lost + 1, lost, production.row(lost).sum()));
  }
  if (counts == nullptr) return;
  bool finite = std::isfinite(counts->log_likelihood);
  ForEachStatistic(*counts, *counts,
                   [&](auto& x, const auto&) { finite = finite && x.allFinite(); });
  if (!finite) {
    throw InvalidArgument("the HHMM's expected counts are not finite (scaled forward-backward)");
  }
}

// The scaled forward-backward pass over the junctions, with the posteriors,
// the production posteriors and the counts as requested; returns log p(x).
double Smooth(const HhmmStructure& structure, const Data& d, const LogLikelihoodMatrix& production,
              const HhmmLabels& labels, Outputs out, HhmmWorkspace& workspace) {
  CheckInput(structure, production, labels);
  Recursion r(d);
  const Eigen::Index frames = production.rows(), n = r.num_states(), g_count = r.num_slots(),
                     k_count = r.num_activities();
  LogLikelihoodMatrix& alpha = workspace.alpha;
  LogLikelihoodMatrix& scaled = workspace.scaled;
  Eigen::Index failed = -1;
  double total = ForwardPass(r, production, labels, &alpha, &scaled, nullptr, &failed);
  if (failed >= 0) {
    throw InvalidArgument(fmt::format(
        "the sequence has probability 0 under the HHMM (frame {} cannot be reached{})", failed,
        labels.activities.empty() && labels.primitives.empty() ? "" : " with its labels"));
  }
  Eigen::VectorXd beta(n), w(n), prev_beta(n);
  const double s_end = r.End(alpha.row(frames - 1).data(), beta.data());
  if (!(s_end > 0.0)) {
    throw InvalidArgument(
        "the sequence has probability 0 under the HHMM (no activity can end it after its last "
        "frame)");
  }
  total += std::log(s_end);
  for (Eigen::Index j = 0; j < n; ++j) {
    if (alpha(frames - 1, j) == 0.0) beta(j) = 0.0;
  }
  HhmmPosteriors* post = out.posteriors;
  if (post != nullptr) {
    post->log_likelihood = total;
    post->product.resize(frames, n);
    post->activities.setZero(frames, k_count);
    post->primitives.setZero(frames, structure.num_primitives());
    post->activity_ends.setZero(frames, k_count);
    post->primitive_ends.setZero(frames, structure.num_primitives());
  }
  LogLikelihoodMatrix* prod =
      out.production != nullptr ? out.production : (post != nullptr ? &post->production : nullptr);
  if (prod != nullptr) prod->setZero(frames, r.num_production());
  HhmmCounts* counts = out.counts;
  // Sigma_t X2_t W2_{t+1}^T (.* A^2 at the end).
  Eigen::MatrixXd top_pairs = Eigen::MatrixXd::Zero(k_count, k_count);
  // v1_t, v2_t of the frame being processed (End for the last frame, Back after).
  Eigen::VectorXd v1 = r.v1(), v2 = r.v2();
  for (Eigen::Index t = frames - 1; t >= 0; --t) {
    const double* a = alpha.row(t).data();
    r.Exits(a);  // X1_t, X2_t
    if (post != nullptr) {
      Describe(r, a, beta.data(), v1, v2,
               {post->product.row(t).data(), prod->row(t).data(), post->activities.row(t).data(),
                post->primitives.row(t).data(), post->activity_ends.row(t).data(),
                post->primitive_ends.row(t).data()});
    } else if (prod != nullptr) {
      Describe(r, a, beta.data(), v1, v2, {.production = prod->row(t).data()});
    }
    const bool last = t == frames - 1;
    if (counts != nullptr && (!last || d.top.end)) {
      // Ends after frame t (the last frame's only with top().end).
      for (Eigen::Index g = 0; g < g_count; ++g) {
        const Recursion::Slot& v = r.slot(g);
        double* c = counts->primitive_exit[static_cast<size_t>(v.primitive)].data();
        for (int32_t q = 0; q < v.count; ++q) c[q] += a[v.first + q] * v.exit[q] * v1(g);
        counts->activity_end[static_cast<size_t>(v.activity)](v.slot) +=
            r.x1()(g) * d.slot_end(g) * v2(v.activity);
      }
      if (last) counts->top_end.array() += r.x2().array() * v2.array();
    }
    if (counts != nullptr && !last) {
      // Transitions t -> t + 1: w, W1, W2 of frame t + 1 are in w and r's entry values.
      top_pairs.noalias() += r.x2() * r.w2().transpose();
      r.Entries();  // E1_{t+1}, E2_{t+1} from X1_t, X2_t
      for (Eigen::Index k = 0; k < k_count; ++k) {
        const int32_t first = d.activity_slots[static_cast<size_t>(k)];
        const int32_t slots = d.activity_slots[static_cast<size_t>(k + 1)] - first;
        const Eigen::MatrixXd& a1 = d.activities[static_cast<size_t>(k)].transitions;
        Eigen::MatrixXd& ct = counts->activity_transitions[static_cast<size_t>(k)];
        Eigen::VectorXd& ci = counts->activity_initial[static_cast<size_t>(k)];
        for (int32_t u = 0; u < slots; ++u) {
          const double into = r.w1()(first + u);
          ci(u) += r.e2()(k) * d.slot_initial(first + u) * into;
          for (int32_t s = 0; s < slots; ++s) ct(s, u) += r.x1()(first + s) * a1(s, u) * into;
        }
      }
      for (Eigen::Index g = 0; g < g_count; ++g) {
        const Recursion::Slot& v = r.slot(g);
        const double* wg = w.data() + v.first;
        double* ci = counts->primitive_initial[static_cast<size_t>(v.primitive)].data();
        const double entry = r.e1()(g);
        for (int32_t q = 0; q < v.count; ++q) ci[q] += entry * v.initial[q] * wg[q];
        if (v.sparse == nullptr) continue;
        const SparseTransitions& sp = *v.sparse;
        Eigen::MatrixXd& ct = counts->primitive_transitions[static_cast<size_t>(v.primitive)];
        const double* ag = a + v.first;
        for (int32_t q = 0; q < v.count; ++q) {
          for (int32_t i = sp.row_offsets[static_cast<size_t>(q)];
               i < sp.row_offsets[static_cast<size_t>(q + 1)]; ++i) {
            const int32_t to = sp.row_targets[static_cast<size_t>(i)];
            ct(q, to) += ag[q] * sp.row_values[static_cast<size_t>(i)] * wg[to];
          }
        }
      }
    }
    // w_t = e_t .* beta^_t, then beta^_{t-1} (and W1_t, W2_t, V1_{t-1}, V2_{t-1}).
    r.Weigh(scaled.row(t).data(), beta.data(), w.data());
    if (t > 0) {
      r.Back(w.data(), alpha.row(t - 1).data(), prev_beta.data());
      beta.swap(prev_beta);
      v1 = r.v1();
      v2 = r.v2();
    } else if (counts != nullptr) {
      // The first frame's entries: E2_0 = pi^2, E1_0 = pi^1 pi^2.
      r.EntryValues(w.data());
      r.FirstEntries();
      counts->top_initial.array() += d.top.initial.array() * r.w2().array();
      for (Eigen::Index g = 0; g < g_count; ++g) {
        const Recursion::Slot& v = r.slot(g);
        counts->activity_initial[static_cast<size_t>(v.activity)](v.slot) +=
            d.top.initial(v.activity) * d.slot_initial(g) * r.w1()(g);
        double* ci = counts->primitive_initial[static_cast<size_t>(v.primitive)].data();
        for (int32_t q = 0; q < v.count; ++q) ci[q] += r.e1()(g) * v.initial[q] * w(v.first + q);
      }
    }
  }
  if (counts != nullptr) {
    counts->top_transitions.array() += top_pairs.array() * d.top.transitions.array();
    counts->log_likelihood += total;
    counts->sequences += 1;
  }
  if (prod != nullptr) CheckScaledPosteriors(*prod, counts);
  return total;
}

}  // namespace

double HhmmLogLikelihood(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                         HhmmLabels labels) {
  CheckInput(structure, production, labels);
  Recursion r(structure.data());
  Eigen::VectorXd last;
  Eigen::Index failed = -1;
  const double total = ForwardPass(r, production, labels, nullptr, nullptr, &last, &failed);
  if (failed >= 0) return kNegInf;
  Eigen::VectorXd beta(r.num_states());
  const double s = r.End(last.data(), beta.data());
  return s > 0.0 ? total + std::log(s) : kNegInf;
}

HhmmPosteriors HhmmForwardBackward(const HhmmStructure& structure,
                                   const LogLikelihoodMatrix& production, HhmmLabels labels) {
  HhmmPosteriors out;
  HhmmWorkspace workspace;
  HhmmForwardBackward(structure, production, labels, out, workspace);
  return out;
}

void HhmmForwardBackward(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                         HhmmLabels labels, HhmmPosteriors& out, HhmmWorkspace& workspace) {
  Smooth(structure, structure.data(), production, labels, {.posteriors = &out}, workspace);
}

LogLikelihoodMatrix HhmmExpectation(const HhmmStructure& structure,
                                    const LogLikelihoodMatrix& production, HhmmLabels labels,
                                    HhmmCounts& counts) {
  LogLikelihoodMatrix gamma;
  HhmmWorkspace workspace;
  HhmmExpectation(structure, production, labels, counts, gamma, workspace);
  return gamma;
}

void HhmmExpectation(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                     HhmmLabels labels, HhmmCounts& counts,
                     LogLikelihoodMatrix& production_posteriors, HhmmWorkspace& workspace) {
  // Shapes first, so that a mismatch throws before any count changes; the
  // sequence's counts are summed on their own, then added.
  HhmmCounts add = HhmmCounts::Zero(structure);
  ForEachStatistic(counts, add, [](auto&, const auto&) {});
  Smooth(structure, structure.data(), production, labels,
         {.production = &production_posteriors, .counts = &add}, workspace);
  counts.Merge(add);
}

// ------------------------------------------------------------------ Viterbi

namespace {

using Pointers = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void CheckFrameValues(const double* l, Eigen::Index n, Eigen::Index t) {
  for (Eigen::Index p = 0; p < n; ++p) {
    if (std::isnan(l[p]) || l[p] == std::numeric_limits<double>::infinity()) {
      throw InvalidArgument(
          fmt::format("production log-likelihoods of frame {} hold NaN or +inf", t));
    }
  }
}

// Segments of a decoded or sampled path: a new activity segment at t = 0 and
// at every kNextActivity (also when the same activity follows itself), a new
// primitive segment at every step but kWithinPrimitive.
void SegmentsOf(const Data& d, const std::vector<int32_t>& states,
                const std::vector<HhmmStep>& steps, Segments& activities, Segments& primitives) {
  std::vector<Segment> a, p;
  for (size_t t = 0; t < states.size(); ++t) {
    const HhmmProductState& st = d.product_states[static_cast<size_t>(states[t])];
    const auto frame = static_cast<int64_t>(t);
    if (steps[t] == HhmmStep::kStart || steps[t] == HhmmStep::kNextActivity) {
      a.push_back({frame, frame + 1, st.activity, {}});
    } else {
      a.back().end += 1;
    }
    if (steps[t] != HhmmStep::kWithinPrimitive) {
      p.push_back({frame, frame + 1, st.primitive, {}});
    } else {
      p.back().end += 1;
    }
  }
  activities = Segments(std::move(a));
  primitives = Segments(std::move(p));
}

}  // namespace

HhmmPath HhmmViterbi(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                     HhmmLabels labels) {
  CheckInput(structure, production, labels);
  const Data& d = structure.data();
  const Eigen::Index frames = production.rows();
  const auto n = static_cast<Eigen::Index>(d.product_states.size());
  const auto slots = static_cast<Eigen::Index>(d.slot_activity.size());
  const auto acts = static_cast<Eigen::Index>(d.activities.size());
  // Back-pointers: how each product state, slot entry and activity entry of
  // frame t was reached (-1: through the next junction up), and which state
  // or slot each exit junction of frame t came from.
  // (Only the slots of several states keep their exit state, only the states
  // of primitives with internal transitions their predecessor: seed 000's
  // single-state primitives need neither.)
  Pointers within(frames, d.num_internal_states), slot_from(frames, slots),
      activity_from(frames, acts);
  Pointers exit_state(frames, d.num_multi_state_slots), exit_slot(frames, acts);
  std::vector<int32_t> exit_arg(static_cast<size_t>(slots));
  auto exit_of = [&](Eigen::Index t, int32_t g) {
    const int32_t c = d.multi_state_slot[static_cast<size_t>(g)];
    return c < 0 ? 0 : exit_state(t, c);
  };
  auto within_of = [&](Eigen::Index t, int32_t j) {
    const int32_t c = d.internal_state[static_cast<size_t>(j)];
    return c < 0 ? -1 : within(t, c);
  };
  Eigen::VectorXd delta(n), next(n), x1(slots), x2(acts), e1(slots), e2(acts);
  const int32_t* slot_of = d.state_slot.data();
  const int32_t* column = d.state_production.data();
  // delta += L_t where the frame's labels allow, -inf elsewhere.
  auto emit = [&](Eigen::Index t, Eigen::VectorXd& v) {
    CheckFrameValues(production.row(t).data(), production.cols(), t);
    const double* l = production.row(t).data();
    const FrameLabels fl = LabelsAt(labels, t);
    const bool constrained = fl.activity != kUnlabelled || fl.primitive != kUnlabelled;
    for (Eigen::Index j = 0; j < n; ++j) {
      const bool on =
          !constrained || Recursion::Allowed(d.product_states[static_cast<size_t>(j)], fl);
      v(j) = on ? v(j) + l[column[j]] : kNegInf;
    }
  };
  for (Eigen::Index j = 0; j < n; ++j) {
    const int32_t g = slot_of[j];
    delta(j) = d.log_state_initial(j) + d.log_top_initial(d.slot_activity[static_cast<size_t>(g)]) +
               d.log_slot_initial(g);
  }
  emit(0, delta);
  const SparseTransitions& l1 = d.level_one;
  for (Eigen::Index t = 0;; ++t) {
    // Exit junctions of frame t (ties: the lowest state, the lowest slot).
    x1.setConstant(kNegInf);
    std::fill(exit_arg.begin(), exit_arg.end(), 0);
    for (Eigen::Index j = 0; j < n; ++j) {
      const double c = delta(j) + d.log_state_exit(j);
      const int32_t g = slot_of[j];
      if (c > x1(g)) {
        x1(g) = c;
        exit_arg[static_cast<size_t>(g)] =
            static_cast<int32_t>(j) - d.slot_states[static_cast<size_t>(g)];
      }
    }
    for (Eigen::Index g = 0; g < slots; ++g) {
      const int32_t c = d.multi_state_slot[static_cast<size_t>(g)];
      if (c >= 0) exit_state(t, c) = exit_arg[static_cast<size_t>(g)];
    }
    for (Eigen::Index k = 0; k < acts; ++k) {
      double best = kNegInf;
      int32_t arg = d.activity_slots[static_cast<size_t>(k)];
      for (int32_t g = d.activity_slots[static_cast<size_t>(k)];
           g < d.activity_slots[static_cast<size_t>(k + 1)]; ++g) {
        const double c = x1(g) + d.log_slot_end(g);
        if (c > best) {
          best = c;
          arg = g;
        }
      }
      x2(k) = best;
      exit_slot(t, k) = arg;
    }
    if (t + 1 == frames) break;
    // Entry junctions of frame t + 1 (ties: the lowest predecessor; the same
    // activity before a new one, the same primitive before a new one).
    for (Eigen::Index k = 0; k < acts; ++k) {
      double best = kNegInf;
      int32_t arg = 0;
      for (Eigen::Index from = 0; from < acts; ++from) {
        const double c = x2(from) + d.log_top_transitions(from, k);
        if (c > best) {
          best = c;
          arg = static_cast<int32_t>(from);
        }
      }
      e2(k) = best;
      activity_from(t + 1, k) = arg;
    }
    for (Eigen::Index g = 0; g < slots; ++g) {
      // The activity's previous slots (ascending), then the activity's start.
      double best = kNegInf;
      int32_t arg = -1;
      for (int32_t i = l1.col_offsets[static_cast<size_t>(g)];
           i < l1.col_offsets[static_cast<size_t>(g + 1)]; ++i) {
        const double c =
            x1(l1.col_sources[static_cast<size_t>(i)]) + l1.col_log_values[static_cast<size_t>(i)];
        if (c > best) {
          best = c;
          arg = l1.col_sources[static_cast<size_t>(i)];
        }
      }
      const double up = d.log_slot_initial(g) + e2(d.slot_activity[static_cast<size_t>(g)]);
      if (up > best) {
        best = up;
        arg = -1;
      }
      e1(g) = best;
      slot_from(t + 1, g) = arg;
    }
    // Entered through the slot's entry; then, inside primitives with internal
    // transitions, the best predecessor wins unless strictly worse (ties stay
    // within the primitive).
    for (Eigen::Index j = 0; j < n; ++j) next(j) = d.log_state_initial(j) + e1(slot_of[j]);
    for (const int32_t g : d.internal_slots) {
      const Data::Slot& v = d.slots[static_cast<size_t>(g)];
      const SparseTransitions& sp = *v.sparse;
      for (int32_t q = 0; q < v.count; ++q) {
        double best = kNegInf;
        int32_t arg = -1;
        for (int32_t i = sp.col_offsets[static_cast<size_t>(q)];
             i < sp.col_offsets[static_cast<size_t>(q + 1)]; ++i) {
          const double c = delta(v.first + sp.col_sources[static_cast<size_t>(i)]) +
                           sp.col_log_values[static_cast<size_t>(i)];
          if (c > best) {
            best = c;
            arg = sp.col_sources[static_cast<size_t>(i)];
          }
        }
        const int32_t c = d.internal_state[static_cast<size_t>(v.first + q)];
        within(t + 1, c) = -1;
        if (best > kNegInf && best >= next(v.first + q)) {
          next(v.first + q) = best;
          within(t + 1, c) = arg;
        }
      }
    }
    emit(t + 1, next);
    delta.swap(next);
  }
  HhmmPath out;
  Eigen::Index last = 0;
  if (d.top.end) {
    Eigen::Index k = 0;
    out.log_probability = (x2 + d.log_top_end).maxCoeff(&k);
    const int32_t g = exit_slot(frames - 1, k);
    last = d.slot_states[static_cast<size_t>(g)] + exit_of(frames - 1, g);
  } else {
    out.log_probability = delta.maxCoeff(&last);
  }
  if (out.log_probability == kNegInf) return out;
  out.product_states.assign(static_cast<size_t>(frames), 0);
  out.steps.assign(static_cast<size_t>(frames), HhmmStep::kStart);
  out.product_states.back() = static_cast<int32_t>(last);
  for (Eigen::Index t = frames - 1; t > 0; --t) {
    const int32_t j = out.product_states[static_cast<size_t>(t)];
    const int32_t g = d.state_slot[static_cast<size_t>(j)];
    int32_t prev = 0;
    HhmmStep step = HhmmStep::kWithinPrimitive;
    if (within_of(t, j) >= 0) {
      prev = d.slot_states[static_cast<size_t>(g)] + within_of(t, j);
    } else if (slot_from(t, g) >= 0) {
      step = HhmmStep::kNextPrimitive;
      const int32_t from = slot_from(t, g);
      prev = d.slot_states[static_cast<size_t>(from)] + exit_of(t - 1, from);
    } else {
      step = HhmmStep::kNextActivity;
      const int32_t k = activity_from(t, d.slot_activity[static_cast<size_t>(g)]);
      const int32_t from = exit_slot(t - 1, k);
      prev = d.slot_states[static_cast<size_t>(from)] + exit_of(t - 1, from);
    }
    out.steps[static_cast<size_t>(t)] = step;
    out.product_states[static_cast<size_t>(t - 1)] = prev;
  }
  SegmentsOf(d, out.product_states, out.steps, out.activities, out.primitives);
  return out;
}

// ------------------------------------------------------ fixed-lag smoothing

struct HhmmFixedLagSmoother::State {
  explicit State(const Data& d) : recursion(d) {}
  Recursion recursion;
  // The last frames not yet described: alpha^_t and the scaled production
  // emissions e_t (as the batch pass keeps them), and their frame indices.
  std::deque<Eigen::VectorXd> alpha, scaled;
  Eigen::VectorXd newest;  // alpha^ of the newest frame (kept after it leaves the window)
  internal::LogScaleSum sum;
  double end_log = 0.0;  // log s of the top level's end, added by Flush
  int64_t frames = 0;
  bool flushed = false;
};

namespace {

// Beliefs about the window's entries (all, oldest first, or only the oldest)
// from one backward sweep over the window: the batch pass's End and Back, cut
// off at the newest frame or, with `end`, through the top level's end.
std::vector<HhmmFrameBelief> WindowBeliefs(Recursion& r, const std::deque<Eigen::VectorXd>& alpha,
                                           const std::deque<Eigen::VectorXd>& scaled, bool all,
                                           int64_t first_frame, bool end) {
  const Data& d = r.data();
  const Eigen::Index n = r.num_states();
  const auto primitives = static_cast<Eigen::Index>(d.primitives.size());
  Eigen::VectorXd beta(n), w(n), prev(n);
  if (end) {
    r.End(alpha.back().data(), beta.data());
  } else {
    r.CutOff(beta.data());
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    if (alpha.back()(j) == 0.0) beta(j) = 0.0;
  }
  Eigen::VectorXd v1 = r.v1(), v2 = r.v2();
  std::vector<HhmmFrameBelief> out(all ? alpha.size() : 1);
  for (size_t k = alpha.size(); k-- > 0;) {
    if (all || k == 0) {
      r.Exits(alpha[k].data());
      HhmmFrameBelief& b = out[all ? k : 0];
      b.frame = first_frame + static_cast<int64_t>(k);
      b.activities.setZero(r.num_activities());
      b.primitives.setZero(primitives);
      b.activity_ends.setZero(r.num_activities());
      b.primitive_ends.setZero(primitives);
      Describe(r, alpha[k].data(), beta.data(), v1, v2,
               {.activities = b.activities.data(),
                .primitives = b.primitives.data(),
                .activity_ends = b.activity_ends.data(),
                .primitive_ends = b.primitive_ends.data()});
    }
    if (k == 0) break;
    r.Weigh(scaled[k].data(), beta.data(), w.data());
    r.Back(w.data(), alpha[k - 1].data(), prev.data());
    beta.swap(prev);
    v1 = r.v1();
    v2 = r.v2();
  }
  return out;
}

}  // namespace

HhmmFixedLagSmoother::HhmmFixedLagSmoother(const HhmmStructure& structure, int64_t lag)
    : structure_(&structure), lag_(lag) {
  if (lag < 0) throw InvalidArgument(fmt::format("lag {}, expected ≥ 0", lag));
  Reset();
}

void HhmmFixedLagSmoother::Reset() { state_ = std::make_shared<State>(structure_->data()); }

std::optional<HhmmFrameBelief> HhmmFixedLagSmoother::Push(
    const Eigen::Ref<const Eigen::VectorXd>& production_loglik) {
  State& st = *state_;
  Recursion& r = st.recursion;
  if (st.flushed) {
    throw InvalidArgument("the stream was flushed, expected Reset() before another frame");
  }
  if (production_loglik.size() != r.num_production()) {
    throw InvalidArgument(
        fmt::format("frame has {} production log-likelihoods, expected {} (production states)",
                    production_loglik.size(), r.num_production()));
  }
  const Eigen::VectorXd l = production_loglik;  // Contiguous (a Ref may be strided).
  Eigen::VectorXd pred(r.num_states()), alpha(r.num_states()), scaled(r.num_production());
  r.Predict(st.frames == 0 ? nullptr : st.newest.data(), pred.data());
  const internal::FrameScale c =
      r.Emit(pred.data(), l.data(), FrameLabels{}, st.frames, alpha.data(), scaled.data());
  if (c.offset == kNegInf) {
    throw InvalidArgument(fmt::format("frame {} has probability 0 under the HHMM", st.frames));
  }
  st.sum.Add(c);
  st.newest = alpha;
  st.alpha.push_back(std::move(alpha));
  st.scaled.push_back(std::move(scaled));
  st.frames += 1;
  if (static_cast<int64_t>(st.alpha.size()) <= lag_) return std::nullopt;
  std::vector<HhmmFrameBelief> b = WindowBeliefs(
      r, st.alpha, st.scaled, 0, st.frames - static_cast<int64_t>(st.alpha.size()), false);
  st.alpha.pop_front();
  st.scaled.pop_front();
  return std::move(b.front());
}

std::vector<HhmmFrameBelief> HhmmFixedLagSmoother::Flush() {
  State& st = *state_;
  if (st.flushed || st.frames == 0) return {};
  Recursion& r = st.recursion;
  const bool end = structure_->top().end.has_value();
  double end_log = 0.0;
  if (end) {
    // The stream ended: the top level's end after its last frame, as the batch pass.
    Eigen::VectorXd beta(r.num_states());
    const double s = r.End(st.newest.data(), beta.data());
    if (!(s > 0.0)) {
      throw InvalidArgument(fmt::format(
          "the stream cannot end after frame {} (no activity can end there)", st.frames - 1));
    }
    end_log = std::log(s);
  }
  std::vector<HhmmFrameBelief> out;
  if (!st.alpha.empty()) {
    out = WindowBeliefs(r, st.alpha, st.scaled, true,
                        st.frames - static_cast<int64_t>(st.alpha.size()), end);
  }
  st.end_log = end_log;
  st.alpha.clear();
  st.scaled.clear();
  st.flushed = true;
  return out;
}

double HhmmFixedLagSmoother::log_likelihood() const {
  return state_->sum.Total() + state_->end_log;
}
int64_t HhmmFixedLagSmoother::frames() const { return state_->frames; }
int64_t HhmmFixedLagSmoother::lag() const { return lag_; }

// ------------------------------------------------------------------ sampling

namespace {

// The path of SampleHhmmPath; `emit(state, t)` is called once per frame.
template <class Emit>
HhmmSampledPath SamplePathImpl(const HhmmStructure& structure, int64_t max_frames, uint64_t seed,
                               Emit&& emit) {
  if (max_frames < 1) {
    throw InvalidArgument(fmt::format("{} frames, expected at least 1", max_frames));
  }
  const Data& d = structure.data();
  std::mt19937_64 rng(seed);
  using internal::Draw;
  using internal::DrawIndex;
  const NetworkGrammar& top = d.top;
  auto chain = [&](int32_t g) -> const StateChain& {
    return d.primitives[static_cast<size_t>(d.slot_primitive[static_cast<size_t>(g)])].chain;
  };
  auto slot_of = [&](Eigen::Index k) {
    const HhmmActivity& a = d.activities[static_cast<size_t>(k)];
    return d.activity_slots[static_cast<size_t>(k)] +
           static_cast<int32_t>(DrawIndex(rng, a.initial));
  };
  auto k = static_cast<int32_t>(DrawIndex(rng, top.initial));
  int32_t g = slot_of(k);
  auto q = static_cast<int32_t>(DrawIndex(rng, chain(g).initial()));
  HhmmStep step = HhmmStep::kStart;
  HhmmSampledPath out;
  for (int64_t t = 0; t < max_frames; ++t) {
    const int32_t j = d.slot_states[static_cast<size_t>(g)] + q;
    out.product_states.push_back(j);
    out.steps.push_back(step);
    out.activity_labels.push_back(k);
    out.primitive_labels.push_back(d.slot_primitive[static_cast<size_t>(g)]);
    emit(j, t);
    if (t + 1 == max_frames) break;
    const StateChain& c = chain(g);
    const Eigen::Index within = Draw(rng, c.transitions().row(q).transpose());
    if (within < c.num_states()) {
      q = static_cast<int32_t>(within);
      step = HhmmStep::kWithinPrimitive;
      continue;
    }
    const HhmmActivity& a = d.activities[static_cast<size_t>(k)];
    const int32_t s = g - d.activity_slots[static_cast<size_t>(k)];
    const Eigen::Index next_slot = Draw(rng, a.transitions.row(s).transpose());
    if (next_slot < static_cast<Eigen::Index>(a.slots.size())) {
      g = d.activity_slots[static_cast<size_t>(k)] + static_cast<int32_t>(next_slot);
      q = static_cast<int32_t>(DrawIndex(rng, chain(g).initial()));
      step = HhmmStep::kNextPrimitive;
      continue;
    }
    Eigen::Index next = 0;
    if (top.end) {
      next = Draw(rng, top.transitions.row(k).transpose());
      if (next == top.transitions.cols()) break;  // The top level ends: so does the sequence.
    } else {
      next = DrawIndex(rng, top.transitions.row(k).transpose());
    }
    k = static_cast<int32_t>(next);
    g = slot_of(k);
    q = static_cast<int32_t>(DrawIndex(rng, chain(g).initial()));
    step = HhmmStep::kNextActivity;
  }
  return out;
}

template <class E>
HhmmSample SampleWithFrames(const Hhmm<E>& model, int64_t max_frames, uint64_t seed) {
  const E& e = model.emission();
  const Data& d = model.structure().data();
  std::mt19937_64 rng(seed ^ 0x9E3779B97F4A7C15ULL);
  HhmmSample out;
  const Eigen::Index columns = internal::FrameColumns(e);
  out.frames.resize(max_frames < 1 ? 0 : std::min<int64_t>(max_frames, 1024), columns);
  out.path = SamplePathImpl(model.structure(), max_frames, seed, [&](int32_t j, int64_t t) {
    if (t >= out.frames.rows()) {
      out.frames.conservativeResize(std::min<int64_t>(2 * out.frames.rows(), max_frames), columns);
    }
    internal::DrawFrame(e, d.product_states[static_cast<size_t>(j)].production_state, rng,
                        out.frames.row(t));
  });
  out.frames.conservativeResize(static_cast<Eigen::Index>(out.path.product_states.size()), columns);
  return out;
}

}  // namespace

HhmmSampledPath SampleHhmmPath(const HhmmStructure& structure, int64_t max_frames, uint64_t seed) {
  return SamplePathImpl(structure, max_frames, seed, [](int32_t, int64_t) {});
}

HhmmSample SampleHhmm(const Hhmm<GaussianDiagEmission>& model, int64_t max_frames, uint64_t seed) {
  return SampleWithFrames(model, max_frames, seed);
}
HhmmSample SampleHhmm(const Hhmm<GaussianMixtureDiagEmission>& model, int64_t max_frames,
                      uint64_t seed) {
  return SampleWithFrames(model, max_frames, seed);
}
HhmmSample SampleHhmm(const Hhmm<GaussianFullEmission>& model, int64_t max_frames, uint64_t seed) {
  return SampleWithFrames(model, max_frames, seed);
}
HhmmSample SampleHhmm(const Hhmm<GaussianMixtureFullEmission>& model, int64_t max_frames,
                      uint64_t seed) {
  return SampleWithFrames(model, max_frames, seed);
}
HhmmSample SampleHhmm(const Hhmm<CategoricalEmission>& model, int64_t max_frames, uint64_t seed) {
  return SampleWithFrames(model, max_frames, seed);
}
HhmmSample SampleHhmm(const Hhmm<ProductCategoricalEmission>& model, int64_t max_frames,
                      uint64_t seed) {
  return SampleWithFrames(model, max_frames, seed);
}

}  // namespace apprentice::models
