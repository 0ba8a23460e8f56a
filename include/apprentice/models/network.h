// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Networks of HMMs: one large HMM whose paths are actions (seed 001 section 3.2-3.3),
/// composed from submodels -- each an Hmm<E> with exit probabilities and a
/// name, the label of its path -- joined by a transition grammar over the
/// submodels. The same composition flattens the two-level hierarchical HMM
/// of seed 000 section 4 (top-level pi^2, A^2 and end probabilities over sub-HMMs with
/// pi^1_k, A^1_k and A^1_k(i, end)): the flat chain has exactly the HHMM's
/// distribution over observations (tested by enumerating the HHMM's
/// variables, termination flags included).
///
/// Composition (Sigma over submodels; o_k = first flat state of submodel k):
///   initial(o_k + s)          = grammar.initial(k) * pi_k(s)
///   A(o_i + s, o_j + e)       = [i = j] A_i(s, e) + exit_i(s) * grammar(i, j) * pi_j(e)
///   exit(o_i + s)             = exit_i(s) * grammar.end(i)      (only with grammar.end)
/// Entering submodel j uses its initial distribution; leaving i from state s
/// uses s's exit probability times the grammar row. The flat chain keeps only
/// the structural non-zeros, so decoding a network of many left-to-right
/// models runs the sparse kernels of hmm.h in O(T * nnz).
///
/// @code
///   std::vector<Submodel<GaussianDiagEmission>> parts = {{"reach", reach}, {"grasp", grasp}};
///   NetworkGrammar g{Eigen::Vector2d(1, 0), (Eigen::Matrix2d() << 0, 1, 0, 0).finished(),
///                    Eigen::Vector2d(0, 1)};
///   Network<GaussianDiagEmission> net(parts, g);
///   Segments s = net.DecodeSegments(frames);   // labels 0 = reach, 1 = grasp
/// @endcode

#include <concepts>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"

namespace apprentice::models {

/// Transition grammar over K submodels.
struct NetworkGrammar {
  Eigen::VectorXd initial;      ///< K: P(first submodel = k); sums to 1.
  Eigen::MatrixXd transitions;  ///< K x K: P(next = j | submodel i ended); diagonal = repeat.
  /// K: P(the sequence ends | submodel i ended); row i of [transitions | end]
  /// sums to 1. Without it rows of transitions sum to 1 and a sequence may
  /// stop in any state (as a stream that is cut off).
  std::optional<Eigen::VectorXd> end;
};

/// The checks NetworkTopology makes on a grammar over k submodels (shapes,
/// probabilities, rows summing to 1 within 1e-9, with `end` when given);
/// messages begin with `what` (e.g. "network", "top-level").
/// @throws InvalidArgument naming the first entry or row that fails.
void CheckGrammar(const NetworkGrammar& grammar, Eigen::Index k, const std::string& what);

/// Options of the composition.
struct NetworkOptions {
  /// Kernel of the flat chain (automatic: sparse when StateChain::PrefersSparse).
  TransitionKernel kernel = TransitionKernel::kAuto;
};

/// Where a flat state comes from.
struct StateOrigin {
  int32_t submodel = 0;
  int32_t local_state = 0;
  friend bool operator==(const StateOrigin&, const StateOrigin&) = default;
};

/// The emission-independent part of a network: names, grammar, the submodel
/// chains and the flat chain composed from them.
class NetworkTopology {
 public:
  /// @throws InvalidArgument unless names are non-empty and unique, every
  ///   chain has exit probabilities, and the grammar has K entries, holds
  ///   probabilities and its rows sum to 1 (with `end` when given).
  NetworkTopology(std::vector<std::string> names, std::vector<StateChain> chains,
                  NetworkGrammar grammar, NetworkOptions options = {});

  Eigen::Index num_submodels() const { return static_cast<Eigen::Index>(chains_.size()); }
  Eigen::Index num_states() const { return chain_.num_states(); }
  const std::vector<std::string>& names() const { return vocabulary_.names(); }
  /// Submodel names as label ids (id k = submodel k), for Segments and LabelTrack.
  const LabelVocabulary& vocabulary() const { return vocabulary_; }
  const NetworkGrammar& grammar() const { return grammar_; }
  const std::vector<StateChain>& submodel_chains() const { return chains_; }
  /// The composed chain.
  const StateChain& chain() const { return chain_; }
  /// First flat state of submodel k (offset(K) = num_states()).
  Eigen::Index offset(Eigen::Index k) const { return offsets_[static_cast<size_t>(k)]; }
  const std::vector<StateOrigin>& origins() const { return origins_; }

  /// Labelled segments of a flat state path: a new segment starts where the
  /// submodel changes, and where a path stays in submodel i but the step
  /// s -> e is more probable as "exit and re-enter" (exit_i(s) * grammar(i, i) *
  /// pi_i(e)) than as the internal transition A_i(s, e) -- the same action
  /// repeated. @throws InvalidArgument for a state outside the network.
  Segments SegmentsOfPath(std::span<const int32_t> path) const;
  /// T x K posteriors per submodel: Sigma of gamma over each submodel's states.
  /// @throws InvalidArgument if gamma has another number of columns than states.
  LogLikelihoodMatrix SubmodelPosteriors(const LogLikelihoodMatrix& gamma) const;

 private:
  LabelVocabulary vocabulary_;
  std::vector<StateChain> chains_;
  NetworkGrammar grammar_;
  std::vector<Eigen::Index> offsets_;
  std::vector<StateOrigin> origins_;
  StateChain chain_;
};

/// Emissions whose states can be stacked (emissions.h has Concatenate for
/// the shipped ones; a new emission type plugs in by providing its own
/// `Concatenate(std::span<const E>)` next to it, found by argument-dependent lookup).
template <class E>
concept ConcatenableEmission = EmissionModel<E> && requires(std::span<const E> parts) {
  { Concatenate(parts) } -> std::same_as<E>;
};

/// One submodel: the label of its path and its HMM (which needs exit probabilities).
template <EmissionModel E>
struct Submodel {
  std::string name;
  Hmm<E> hmm;
};

/// A network of submodels: the composed Hmm<E> plus the map back to submodels.
template <ConcatenableEmission E>
class Network {
 public:
  /// @throws InvalidArgument as NetworkTopology, or if the emissions cannot be stacked.
  Network(std::vector<Submodel<E>> submodels, NetworkGrammar grammar, NetworkOptions options = {});

  const Hmm<E>& hmm() const { return hmm_; }
  const NetworkTopology& topology() const { return topology_; }
  /// The parts the network was composed from (not updated by WithHmm).
  const std::vector<Submodel<E>>& submodels() const { return submodels_; }
  Eigen::Index num_submodels() const { return topology_.num_submodels(); }
  Eigen::Index num_states() const { return topology_.num_states(); }
  const std::vector<std::string>& names() const { return topology_.names(); }
  const StateOrigin& origin(Eigen::Index state) const {
    return topology_.origins()[static_cast<size_t>(state)];
  }

  /// Viterbi over the network (seed 001 section 3.2: "the most probable path through
  /// the HMM is sought"), as labelled segments; label k = submodel k.
  /// @throws InvalidArgument if the sequence is impossible under the network.
  Segments DecodeSegments(typename E::Sequence x) const {
    const ViterbiPath path = hmm_.Decode(x);
    if (path.states.empty()) {
      throw InvalidArgument("the sequence has probability 0 under the network (no path)");
    }
    return topology_.SegmentsOfPath(path.states);
  }
  /// T x K: P(submodel k at t | x), Sigma of gamma over its states.
  LogLikelihoodMatrix SubmodelPosteriors(typename E::Sequence x) const {
    return topology_.SubmodelPosteriors(hmm_.Posterior(x).gamma);
  }
  /// The same network with a retrained flat HMM (embedded Baum-Welch on
  /// hmm()); names, map and segment rules stay.
  /// @throws InvalidArgument if `trained` has another number of states.
  Network WithHmm(Hmm<E> trained) const {
    CheckSameStates(num_states(), trained.num_states());
    Network out = *this;
    out.hmm_ = std::move(trained);
    return out;
  }

 private:
  static NetworkTopology MakeTopology(const std::vector<Submodel<E>>& parts, NetworkGrammar grammar,
                                      NetworkOptions options) {
    std::vector<std::string> names;
    std::vector<StateChain> chains;
    for (const auto& p : parts) {
      names.push_back(p.name);
      chains.push_back(p.hmm.chain());
    }
    return NetworkTopology(std::move(names), std::move(chains), std::move(grammar), options);
  }
  static E StackEmissions(const std::vector<Submodel<E>>& parts) {
    std::vector<E> emissions;
    emissions.reserve(parts.size());
    for (const auto& p : parts) emissions.push_back(p.hmm.emission());
    return Concatenate(std::span<const E>(emissions));
  }

  std::vector<Submodel<E>> submodels_;
  NetworkTopology topology_;
  Hmm<E> hmm_;
};

template <ConcatenableEmission E>
Network<E>::Network(std::vector<Submodel<E>> submodels, NetworkGrammar grammar,
                    NetworkOptions options)
    : submodels_(std::move(submodels)),
      topology_(MakeTopology(submodels_, std::move(grammar), options)),
      hmm_(topology_.chain(), StackEmissions(submodels_)) {}

/// Maximum-likelihood grammar from sequences of submodel labels (seed 001
/// section 3.2: transition probabilities "calculated directly from the training
/// data" as counts), e.g. the actions of a task as paths through primitives:
/// initial ~ first labels, transitions ~ successive pairs, end ~ last labels
/// (with `with_end`). Consecutive equal labels count as a repeat (diagonal).
/// A submodel that never ends a segment keeps a zero row (with_end: end = 1).
/// @throws InvalidArgument on an empty list, an empty sequence or a label
///   outside [0, num_submodels).
NetworkGrammar EstimateGrammar(std::span<const std::vector<int32_t>> sequences,
                               Eigen::Index num_submodels, bool with_end = true);

/// The weights of seed 001 section 3.3's averaging: how many actions (paths) use
/// each submodel, and how many actions there are (the weight of the initial
/// distribution, which every action uses).
struct GrammarUsage {
  double actions = 0.0;
  Eigen::VectorXd submodels;
};
/// Usage of actions given as paths of submodel indices (a submodel counts
/// once per action however often the path visits it).
/// @throws InvalidArgument for a label outside [0, num_submodels).
GrammarUsage CountUsage(std::span<const std::vector<int32_t>> actions, Eigen::Index num_submodels);

/// Embeds a new action into a network's grammar (seed 001 section 3.3, Fig. 4): each
/// row of [transitions | end] becomes the average of the network's row and the
/// action's row weighted by the number of actions using that submodel in each
/// model; the initial distribution is weighted by the number of actions.
/// The action's grammar may have more submodels than the network's (new
/// submodels appended; the network has zero rows and columns for them). A row
/// no model uses keeps the network's (or, for a new submodel, the action's).
/// @throws InvalidArgument on shapes, negative weights, or if exactly one of
///   the grammars has end probabilities.
NetworkGrammar EmbedGrammar(const NetworkGrammar& network, const GrammarUsage& network_usage,
                            const NetworkGrammar& action, const GrammarUsage& action_usage);

/// A network with a new action embedded: `new_submodels` appended to the
/// network's submodels, composed with EmbedGrammar's result.
template <ConcatenableEmission E>
Network<E> EmbedAction(const Network<E>& network, const GrammarUsage& network_usage,
                       std::vector<Submodel<E>> new_submodels, const NetworkGrammar& action,
                       const GrammarUsage& action_usage, NetworkOptions options = {}) {
  std::vector<Submodel<E>> parts = network.submodels();
  for (auto& s : new_submodels) parts.push_back(std::move(s));
  return Network<E>(std::move(parts),
                    EmbedGrammar(network.topology().grammar(), network_usage, action, action_usage),
                    options);
}

}  // namespace apprentice::models
