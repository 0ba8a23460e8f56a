// SPDX-License-Identifier: Apache-2.0
// Composition of submodels into one network HMM (seed 001 section 3.2-3.3, seed 000
// section 4.2-4.4), decoding into segments, grammar estimation and embedding.
#include "apprentice/models/network.h"

#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::models {
namespace {

void CheckDistribution(const Eigen::Ref<const Eigen::VectorXd>& p, const std::string& what) {
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (!(p(i) >= 0.0 && p(i) <= 1.0)) {
      throw InvalidArgument(
          fmt::format("{} entry {} is {}, expected a probability in [0, 1]", what, i, p(i)));
    }
  }
}

}  // namespace

// The grammar's shapes, entries and row sums (tolerance as StateChain's).
void CheckGrammar(const NetworkGrammar& g, Eigen::Index k, const std::string& what) {
  if (g.initial.size() != k) {
    throw InvalidArgument(fmt::format("{} grammar has {} initial probabilities, expected {}", what,
                                      g.initial.size(), k));
  }
  if (g.transitions.rows() != k || g.transitions.cols() != k) {
    throw InvalidArgument(fmt::format("{} grammar transitions are {}×{}, expected {}×{}", what,
                                      g.transitions.rows(), g.transitions.cols(), k, k));
  }
  if (g.end && g.end->size() != k) {
    throw InvalidArgument(
        fmt::format("{} grammar has {} end probabilities, expected {}", what, g.end->size(), k));
  }
  CheckDistribution(g.initial, fmt::format("{} grammar initial", what));
  for (Eigen::Index i = 0; i < k; ++i) {
    CheckDistribution(g.transitions.row(i).transpose(),
                      fmt::format("{} grammar transition row {}", what, i));
  }
  if (g.end) CheckDistribution(*g.end, fmt::format("{} grammar end", what));
  if (std::abs(g.initial.sum() - 1.0) > 1e-9) {
    throw InvalidArgument(fmt::format("{} grammar initial probabilities sum to {:.12g}, expected 1",
                                      what, g.initial.sum()));
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    const double sum = g.transitions.row(i).sum() + (g.end ? (*g.end)(i) : 0.0);
    if (std::abs(sum - 1.0) > 1e-9) {
      throw InvalidArgument(fmt::format("{} grammar row {} sums to {:.12g}{}, expected 1", what, i,
                                        sum, g.end ? " with its end probability" : ""));
    }
  }
}

namespace {

std::vector<StateChain> CheckChains(std::vector<StateChain> chains) {
  if (chains.empty()) throw InvalidArgument("a network needs at least one submodel");
  for (size_t k = 0; k < chains.size(); ++k) {
    if (!chains[k].exit()) {
      throw InvalidArgument(fmt::format(
          "submodel {} has no exit probabilities, expected a chain with exits (it could never "
          "be left)",
          k));
    }
  }
  return chains;
}

std::vector<Eigen::Index> Offsets(const std::vector<StateChain>& chains) {
  std::vector<Eigen::Index> out{0};
  for (const auto& c : chains) out.push_back(out.back() + c.num_states());
  return out;
}

std::vector<StateOrigin> Origins(const std::vector<StateChain>& chains) {
  std::vector<StateOrigin> out;
  for (size_t k = 0; k < chains.size(); ++k) {
    for (Eigen::Index s = 0; s < chains[k].num_states(); ++s) {
      out.push_back({static_cast<int32_t>(k), static_cast<int32_t>(s)});
    }
  }
  return out;
}

// The flat chain of the header's composition formulas. Entries are written
// only where a product is non-zero, so the structural zeros of the parts and
// of the grammar stay exact zeros (and the sparse index stays small).
StateChain Compose(const std::vector<StateChain>& chains, const NetworkGrammar& g,
                   const std::vector<Eigen::Index>& offsets, TransitionKernel kernel) {
  const auto k = static_cast<Eigen::Index>(chains.size());
  const Eigen::Index n = offsets.back();
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < k; ++i) {
    const StateChain& ci = chains[static_cast<size_t>(i)];
    const Eigen::Index oi = offsets[static_cast<size_t>(i)], ni = ci.num_states();
    if (g.initial(i) > 0.0) initial.segment(oi, ni) = g.initial(i) * ci.initial();
    a.block(oi, oi, ni, ni) = ci.transitions();
    for (Eigen::Index s = 0; s < ni; ++s) {
      const double leave = (*ci.exit())(s);
      if (leave == 0.0) continue;
      for (Eigen::Index j = 0; j < k; ++j) {
        const double gij = g.transitions(i, j);
        if (gij == 0.0) continue;
        const StateChain& cj = chains[static_cast<size_t>(j)];
        const Eigen::Index oj = offsets[static_cast<size_t>(j)];
        for (Eigen::Index e = 0; e < cj.num_states(); ++e) {
          if (cj.initial()(e) > 0.0) a(oi + s, oj + e) += leave * gij * cj.initial()(e);
        }
      }
    }
  }
  std::optional<Eigen::VectorXd> exit;
  if (g.end) {
    exit = Eigen::VectorXd::Zero(n);
    for (Eigen::Index i = 0; i < k; ++i) {
      const StateChain& ci = chains[static_cast<size_t>(i)];
      exit->segment(offsets[static_cast<size_t>(i)], ci.num_states()) = (*g.end)(i) * *ci.exit();
    }
  }
  return StateChain(std::move(initial), std::move(a), std::move(exit), kernel);
}

}  // namespace

NetworkTopology::NetworkTopology(std::vector<std::string> names, std::vector<StateChain> chains,
                                 NetworkGrammar grammar, NetworkOptions options)
    : vocabulary_(std::move(names)),
      chains_(CheckChains(std::move(chains))),
      grammar_(std::move(grammar)),
      offsets_(Offsets(chains_)),
      origins_(Origins(chains_)),
      chain_([&] {
        if (vocabulary_.size() != num_submodels()) {
          throw InvalidArgument(fmt::format("{} names for {} submodels, expected one each",
                                            vocabulary_.size(), num_submodels()));
        }
        CheckGrammar(grammar_, num_submodels(), "network");
        return Compose(chains_, grammar_, offsets_, options.kernel);
      }()) {}

Segments NetworkTopology::SegmentsOfPath(std::span<const int32_t> path) const {
  std::vector<Segment> out;
  const Eigen::Index n = num_states();
  for (size_t t = 0; t < path.size(); ++t) {
    if (path[t] < 0 || path[t] >= n) {
      throw InvalidArgument(
          fmt::format("frame {} has state {}, expected a state in [0, {})", t, path[t], n));
    }
    const StateOrigin o = origins_[static_cast<size_t>(path[t])];
    bool start = out.empty() || out.back().label != o.submodel;
    if (!start) {
      // Same submodel: a repeat when re-entering beats the internal step (seed
      // 000 section 4.4: F = 1 then a fresh pi^1; the flat chain sums both, max decides).
      const StateOrigin p = origins_[static_cast<size_t>(path[t - 1])];
      const StateChain& c = chains_[static_cast<size_t>(o.submodel)];
      const double internal = c.transitions()(p.local_state, o.local_state);
      const double repeat = (*c.exit())(p.local_state) *
                            grammar_.transitions(o.submodel, o.submodel) *
                            c.initial()(o.local_state);
      start = repeat > internal;
    }
    if (start) {
      out.push_back({static_cast<int64_t>(t), static_cast<int64_t>(t) + 1, o.submodel, {}});
    } else {
      out.back().end += 1;
    }
  }
  return Segments(std::move(out));
}

LogLikelihoodMatrix NetworkTopology::SubmodelPosteriors(const LogLikelihoodMatrix& gamma) const {
  if (gamma.cols() != num_states()) {
    throw InvalidArgument(fmt::format("posteriors have {} columns, expected {} (network states)",
                                      gamma.cols(), num_states()));
  }
  LogLikelihoodMatrix out(gamma.rows(), num_submodels());
  for (Eigen::Index k = 0; k < num_submodels(); ++k) {
    out.col(k) = gamma.middleCols(offset(k), offset(k + 1) - offset(k)).rowwise().sum();
  }
  return out;
}

NetworkGrammar EstimateGrammar(std::span<const std::vector<int32_t>> sequences,
                               Eigen::Index num_submodels, bool with_end) {
  if (sequences.empty()) throw InvalidArgument("no label sequences, expected at least one");
  if (num_submodels < 1) {
    throw InvalidArgument(fmt::format("{} submodels, expected at least 1", num_submodels));
  }
  Eigen::VectorXd first = Eigen::VectorXd::Zero(num_submodels);
  Eigen::VectorXd last = Eigen::VectorXd::Zero(num_submodels);
  Eigen::MatrixXd pairs = Eigen::MatrixXd::Zero(num_submodels, num_submodels);
  for (size_t q = 0; q < sequences.size(); ++q) {
    const auto& s = sequences[q];
    if (s.empty()) throw InvalidArgument(fmt::format("label sequence {} is empty", q));
    for (size_t t = 0; t < s.size(); ++t) {
      if (s[t] < 0 || s[t] >= num_submodels) {
        throw InvalidArgument(fmt::format("label sequence {} entry {} is {}, expected [0, {})", q,
                                          t, s[t], num_submodels));
      }
      if (t > 0) pairs(s[t - 1], s[t]) += 1.0;
    }
    first(s.front()) += 1.0;
    last(s.back()) += 1.0;
  }
  NetworkGrammar g{first / first.sum(), Eigen::MatrixXd::Zero(num_submodels, num_submodels),
                   std::nullopt};
  if (with_end) g.end = Eigen::VectorXd::Zero(num_submodels);
  for (Eigen::Index i = 0; i < num_submodels; ++i) {
    const double ends = with_end ? last(i) : 0.0;
    const double total = pairs.row(i).sum() + ends;
    if (total > 0.0) {
      g.transitions.row(i) = pairs.row(i) / total;
      if (with_end) (*g.end)(i) = ends / total;
    } else if (with_end) {
      (*g.end)(i) = 1.0;  // Never left in the data: ends (a valid, unused row).
    } else {
      g.transitions(i, i) = 1.0;  // Never left and no end: repeats (valid, unused).
    }
  }
  return g;
}

GrammarUsage CountUsage(std::span<const std::vector<int32_t>> actions, Eigen::Index num_submodels) {
  GrammarUsage u{static_cast<double>(actions.size()), Eigen::VectorXd::Zero(num_submodels)};
  for (size_t q = 0; q < actions.size(); ++q) {
    std::vector<bool> used(static_cast<size_t>(num_submodels), false);
    for (size_t t = 0; t < actions[q].size(); ++t) {
      const int32_t s = actions[q][t];
      if (s < 0 || s >= num_submodels) {
        throw InvalidArgument(
            fmt::format("action {} entry {} is {}, expected [0, {})", q, t, s, num_submodels));
      }
      used[static_cast<size_t>(s)] = true;
    }
    for (Eigen::Index k = 0; k < num_submodels; ++k) u.submodels(k) += used[static_cast<size_t>(k)];
  }
  return u;
}

NetworkGrammar EmbedGrammar(const NetworkGrammar& network, const GrammarUsage& network_usage,
                            const NetworkGrammar& action, const GrammarUsage& action_usage) {
  const Eigen::Index k = network.initial.size(), m = action.initial.size();
  CheckGrammar(network, k, "network");
  CheckGrammar(action, m, "action");
  if (m < k) {
    throw InvalidArgument(fmt::format(
        "the action grammar has {} submodels, expected at least the network's {}", m, k));
  }
  if (network.end.has_value() != action.end.has_value()) {
    throw InvalidArgument(
        "exactly one of the grammars has end probabilities, expected both or neither");
  }
  if (network_usage.submodels.size() != k || action_usage.submodels.size() != m) {
    throw InvalidArgument(
        fmt::format("usage weights for {} and {} submodels, expected {} (network) and {} (action)",
                    network_usage.submodels.size(), action_usage.submodels.size(), k, m));
  }
  if (!(network_usage.actions >= 0.0) || !(action_usage.actions >= 0.0) ||
      !(network_usage.submodels.array() >= 0.0).all() ||
      !(action_usage.submodels.array() >= 0.0).all()) {
    throw InvalidArgument("usage weights must be non-negative numbers");
  }
  // Both models as rows of [transitions | end] over the m submodels.
  const Eigen::Index cols = m + (action.end ? 1 : 0);
  auto rows_of = [&](const NetworkGrammar& g, Eigen::Index size) {
    Eigen::MatrixXd r = Eigen::MatrixXd::Zero(m, cols);
    r.topLeftCorner(size, size) = g.transitions;
    if (g.end) r.col(m).head(size) = *g.end;
    return r;
  };
  const Eigen::MatrixXd net_rows = rows_of(network, k), act_rows = rows_of(action, m);
  Eigen::MatrixXd rows(m, cols);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double wn = i < k ? network_usage.submodels(i) : 0.0;
    const double wa = action_usage.submodels(i);
    if (wn + wa > 0.0) {
      rows.row(i) = (wn * net_rows.row(i) + wa * act_rows.row(i)) / (wn + wa);
    } else {
      rows.row(i) = i < k ? net_rows.row(i) : act_rows.row(i);
    }
  }
  Eigen::VectorXd net_initial = Eigen::VectorXd::Zero(m);
  net_initial.head(k) = network.initial;
  const double wn = network_usage.actions, wa = action_usage.actions;
  NetworkGrammar out;
  out.initial = wn + wa > 0.0
                    ? Eigen::VectorXd((wn * net_initial + wa * action.initial) / (wn + wa))
                    : Eigen::VectorXd(net_initial);
  out.transitions = rows.leftCols(m);
  if (action.end) out.end = rows.col(m);
  return out;
}

}  // namespace apprentice::models
