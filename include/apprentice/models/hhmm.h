// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The two-level hierarchical HMM of seed 000 section 4 (Fig. 3, eqs. 1-5), with
/// shared (tied) primitives and exact inference by a factored recursion.
///
/// Vocabulary (seed 000 sections 4-5):
/// - a *primitive* (an action primitive, AP) is a chain of production states
///   (one state in the seed's form, eq. 5; optionally its own left-to-right
///   sub-chain) with one emission per production state. Primitives are
///   *shared*: several activities may use the same primitive and then use the
///   same emission and internal transition parameters (tied, not copied);
/// - an *activity* (an abstract state at level 2) is a level-1 chain over
///   *slots*, each slot naming a primitive: pi^1_k (eq. 1), A^1_k (eq. 3) and
///   the termination A^1_k(i, end) (eq. 4). A primitive that belongs to no
///   activity (the seed's APPRH, RETRT) is an activity of one slot with the
///   primitive's name: it is inferred at both levels;
/// - the *top level* is pi^2 and A^2 over activities (eqs. 1-2) and optional
///   end probabilities (a NetworkGrammar over activities).
///
/// A *product state* is (activity k, slot s, production state q of the slot's
/// primitive). The flat chain over product states (Flatten) has dense
/// exit x entry blocks; the recursions here never build it. They pass through
/// two non-emitting junctions per frame instead:
///   X1_t(k, s) = Sigma_q alpha_t(k, s, q) exit_p(q)       (the primitive in slot s ends)
///   X2_t(k)    = Sigma_s X1_t(k, s) A^1_k(s, end)         (activity k ends)
///   alpha_{t+1}(k, s, q) = b_q(x_{t+1}) [ Sigma_q' alpha_t(k, s, q') A_p(q', q)
///        + pi_p(q) ( Sigma_s' X1_t(k, s') A^1_k(s', s)
///                    + pi^1_k(s) Sigma_k' X2_t(k') A^2(k', k) ) ]
/// so a frame costs O(Sigma_p nnz(A_p) * parents + Sigma_k slots_k^2 + K^2):
/// linear in the number of product states for a bounded number of slots per
/// activity. The backward pass and Viterbi (max for Sigma, with the junction
/// choices kept as back-pointers) run on the same junctions. Scaled
/// recursions (one scale per frame), so no length underflows.
///
/// The emission E covers the production states of all primitives stacked in
/// primitive order (production_offset(p) + q): it is evaluated once per frame
/// per production state, whatever the number of parents of the primitive.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/time_series.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/network.h"

namespace apprentice::models {

/// A primitive: a chain of production states that ends through its exit
/// probabilities. The seed's form is one state: SingleStatePrimitiveChain().
struct HhmmPrimitive {
  std::string name;
  /// Needs exit probabilities (row i of [transitions | exit] sums to 1).
  StateChain chain;
};

/// The chain of a primitive of one production state (seed 000 eq. 5): it
/// ends after every frame; how long the primitive lasts is the slot's
/// self-transition A^1_k(s, s) in each parent.
StateChain SingleStatePrimitiveChain();

/// An activity: the level-1 chain of seed 000 eqs. 1, 3, 4 over its slots.
struct HhmmActivity {
  std::string name;
  /// Slot s uses primitive slots[s]; a primitive may fill several slots.
  std::vector<int32_t> slots;
  Eigen::VectorXd initial;      ///< pi^1_k, one per slot; sums to 1.
  Eigen::MatrixXd transitions;  ///< A^1_k(s, s'), slots x slots.
  Eigen::VectorXd end;          ///< A^1_k(s, end); row s of [transitions | end] sums to 1.
};

/// Where a product state comes from.
struct HhmmProductState {
  int32_t activity = 0;
  int32_t slot = 0;
  int32_t primitive = 0;
  int32_t local_state = 0;  ///< Production state within the primitive.
  /// Column of the emission: production_offset(primitive) + local_state.
  int32_t production_state = 0;
  friend bool operator==(const HhmmProductState&, const HhmmProductState&) = default;
};

/// Options of the structure.
struct HhmmOptions {
  /// Kernel of the flat chain of Flatten() (automatic as StateChain). The
  /// recursions here run over the primitives' non-zero transitions.
  TransitionKernel kernel = TransitionKernel::kAuto;
};

/// The emission-independent part of the model: primitives, activities, top
/// level, and the map from product states to both levels.
class HhmmStructure {
 public:
  /// @throws InvalidArgument unless names are non-empty and unique at each
  ///   level, every primitive chain has exit probabilities, every activity has
  ///   at least one slot naming a primitive in range, its vectors and matrix
  ///   have one entry per slot and hold probabilities whose rows (with end)
  ///   sum to 1 within 1e-9, and `top` has one entry per activity and rows
  ///   that sum to 1 (with its end when given). Every primitive must fill at
  ///   least one slot.
  HhmmStructure(std::vector<HhmmPrimitive> primitives, std::vector<HhmmActivity> activities,
                NetworkGrammar top, HhmmOptions options = {});

  Eigen::Index num_primitives() const;
  Eigen::Index num_activities() const;
  /// Sigma over primitives of their production states: the emission's state count.
  Eigen::Index num_production_states() const;
  /// Sigma over activities and slots of the slot's primitive's production states.
  Eigen::Index num_product_states() const;
  /// First emission column of primitive p (production_offset(P) = num_production_states()).
  Eigen::Index production_offset(Eigen::Index p) const;

  const std::vector<HhmmPrimitive>& primitives() const;
  const std::vector<HhmmActivity>& activities() const;
  const NetworkGrammar& top() const;
  HhmmOptions options() const;
  /// Label ids of level 1 (id p = primitive p) and level 2 (id k = activity k).
  const LabelVocabulary& primitive_vocabulary() const;
  const LabelVocabulary& activity_vocabulary() const;
  const std::vector<HhmmProductState>& product_states() const;
  /// The activities whose slots use primitive p (ascending, each once).
  const std::vector<int32_t>& parents(Eigen::Index p) const;
  /// True for an activity of one slot named as its primitive (APPRH, RETRT):
  /// a primitive that belongs to no activity.
  bool is_free_primitive(Eigen::Index k) const;

  /// The equivalent flat chain over product states (dense exit x entry
  /// blocks; for tests and for tools that need a plain StateChain). Its
  /// distribution over observations equals the HHMM's when the emission of
  /// product state j is the emission of product_states()[j].production_state.
  StateChain Flatten() const;
  /// The T x S per-product-state log-likelihoods from the T x P production ones
  /// (a column gather), for the flat chain of Flatten().
  LogLikelihoodMatrix GatherProductColumns(const LogLikelihoodMatrix& production) const;

  /// The recursions' layout of the structure (opaque here; defined in hhmm.cc).
  struct Data;
  const Data& data() const { return *data_; }

 private:
  std::shared_ptr<const Data> data_;
};

/// Per-frame label constraints for training and decoding given some labels:
/// entry t is a label id of that level or kUnlabelled (unknown). An empty
/// span means the level is unknown at every frame. With labels, the
/// recursions run over the product states that agree with them: the
/// likelihood is p(x, labels), and EM on it is the supervised (both levels)
/// or semi-supervised (activities only) training of seed 000 section 4.6.
struct HhmmLabels {
  std::span<const int32_t> activities;
  std::span<const int32_t> primitives;
};

/// Posteriors at both levels (scaled forward-backward over the junctions).
struct HhmmPosteriors {
  double log_likelihood = 0;
  LogLikelihoodMatrix product;     ///< T x S: P(product state j at t | x).
  LogLikelihoodMatrix production;  ///< T x P: Sigma of product over parents (emission statistics).
  LogLikelihoodMatrix activities;  ///< T x K: P(activity k at t | x).
  LogLikelihoodMatrix primitives;  ///< T x num_primitives: P(primitive p at t | x), all parents.
  LogLikelihoodMatrix activity_ends;   ///< T x K: P(activity k ends after frame t | x).
  LogLikelihoodMatrix primitive_ends;  ///< T x num_primitives: P(primitive p ends after t | x).
};

/// Expected sufficient statistics of the transition parameters (the E-step of
/// EM), summed over sequences. Shared primitives' statistics are summed over
/// all their parents (tied), so their shapes follow the primitives.
struct HhmmCounts {
  double log_likelihood = 0;  ///< Sigma over the sequences added.
  int64_t sequences = 0;
  Eigen::VectorXd top_initial;      ///< K: expected first activities.
  Eigen::MatrixXd top_transitions;  ///< K x K: expected activity k -> k' (after k ended).
  Eigen::VectorXd top_end;          ///< K: expected "k ended the sequence".
  std::vector<Eigen::VectorXd> activity_initial;       ///< Per activity, per slot: entries.
  std::vector<Eigen::MatrixXd> activity_transitions;   ///< Per activity: slot s -> s'.
  std::vector<Eigen::VectorXd> activity_end;           ///< Per activity, per slot: activity ended.
  std::vector<Eigen::VectorXd> primitive_initial;      ///< Per primitive, per state: entries.
  std::vector<Eigen::MatrixXd> primitive_transitions;  ///< Per primitive: q -> q' inside it.
  std::vector<Eigen::VectorXd> primitive_exit;         ///< Per primitive, per state: it ended.

  /// Zero counts shaped for `structure`.
  static HhmmCounts Zero(const HhmmStructure& structure);
  /// Adds another's counts (the caller fixes the order, for reproducibility).
  /// @throws InvalidArgument if the shapes differ.
  void Merge(const HhmmCounts& other);
  /// this * (1 - step) + other * step, for stepwise (online) EM (every
  /// statistic and log_likelihood; `sequences` adds other's).
  /// @throws InvalidArgument if the shapes differ or step is not in [0, 1].
  void Interpolate(const HhmmCounts& other, double step);
};

/// Buffers the forward-backward pass reuses between calls (training runs it
/// once per sequence per iteration; fresh T x S buffers cost page faults).
struct HhmmWorkspace {
  LogLikelihoodMatrix alpha, scaled;
};

/// log p(x) (p(x, labels) with labels) from T x P production log-likelihoods.
/// -inf if the sequence is impossible.
/// @throws InvalidArgument on a column count other than num_production_states(),
///   or labels of another length than T or outside the vocabularies.
double HhmmLogLikelihood(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                         HhmmLabels labels = {});

/// Posteriors at both levels. @throws InvalidArgument as HhmmLogLikelihood,
/// and if the sequence (with its labels) has probability 0.
HhmmPosteriors HhmmForwardBackward(const HhmmStructure& structure,
                                   const LogLikelihoodMatrix& production, HhmmLabels labels = {});
/// The same into `out`, reusing `out`'s and `workspace`'s memory.
void HhmmForwardBackward(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                         HhmmLabels labels, HhmmPosteriors& out, HhmmWorkspace& workspace);

/// The E-step of one sequence: its transition counts added to `counts` and
/// its T x P production-state posteriors (for the emission's Accumulator).
/// @throws InvalidArgument as HhmmForwardBackward.
LogLikelihoodMatrix HhmmExpectation(const HhmmStructure& structure,
                                    const LogLikelihoodMatrix& production, HhmmLabels labels,
                                    HhmmCounts& counts);
/// The same with the posteriors into `production_posteriors`, reusing its and
/// `workspace`'s memory.
void HhmmExpectation(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                     HhmmLabels labels, HhmmCounts& counts,
                     LogLikelihoodMatrix& production_posteriors, HhmmWorkspace& workspace);

/// How frame t was entered on a decoded path.
enum class HhmmStep : uint8_t {
  kStart,            ///< t = 0.
  kWithinPrimitive,  ///< An internal transition of the primitive.
  kNextPrimitive,    ///< The primitive ended; the activity went on (A^1_k).
  kNextActivity,     ///< The activity ended; the next began (A^2), maybe the same one again.
};

/// The most probable path (max-product over the junctions).
struct HhmmPath {
  double log_probability = 0;           ///< -inf when no path exists (then empty).
  std::vector<int32_t> product_states;  ///< One per frame.
  std::vector<HhmmStep> steps;          ///< One per frame.
  Segments activities;                  ///< Level 2: a segment per activity instance.
  Segments primitives;                  ///< Level 1: a segment per primitive instance.
};
/// @throws InvalidArgument as HhmmLogLikelihood.
HhmmPath HhmmViterbi(const HhmmStructure& structure, const LogLikelihoodMatrix& production,
                     HhmmLabels labels = {});

/// What the streaming filters give for one frame.
struct HhmmFrameBelief {
  int64_t frame = 0;               ///< The frame described.
  Eigen::VectorXd activities;      ///< K: P(activity at frame | frames seen).
  Eigen::VectorXd primitives;      ///< num_primitives.
  Eigen::VectorXd activity_ends;   ///< K: P(activity k ends after frame | frames seen).
  Eigen::VectorXd primitive_ends;  ///< num_primitives.
};

/// Fixed-lag smoothing at both levels: after frame t, the belief about frame
/// t - lag given frames 0..t (lag 0 = filtering), O(lag * cost of a frame) per
/// frame. Push treats the stream as going on (cut off after frame t: the
/// beliefs equal HhmmForwardBackward's on frames 0..t of a model without
/// top().end); Flush ends the stream (through top().end when the model has
/// it), and its beliefs equal HhmmForwardBackward's on the whole stream (same
/// arithmetic; tested to 1e-12). After Flush, Push throws until Reset().
/// Keeps a reference: `structure` must outlive it.
class HhmmFixedLagSmoother {
 public:
  /// @throws InvalidArgument if lag < 0.
  HhmmFixedLagSmoother(const HhmmStructure& structure, int64_t lag);
  /// Takes frame t's production log-likelihoods (P values); returns the belief
  /// about frame t - lag, or nullopt while fewer than lag + 1 frames arrived.
  /// @throws InvalidArgument on a wrong size or an impossible frame (the
  ///   smoother is then unchanged).
  std::optional<HhmmFrameBelief> Push(const Eigen::Ref<const Eigen::VectorXd>& production_loglik);
  /// At the end of a stream: the beliefs not yet returned, oldest first.
  /// @throws InvalidArgument if the model has top().end and no activity can
  ///   end after the last frame (the smoother is then unchanged).
  std::vector<HhmmFrameBelief> Flush();
  /// log p(frames so far); after Flush with top().end, including the end.
  double log_likelihood() const;
  int64_t frames() const;
  int64_t lag() const;
  void Reset();

 private:
  struct State;
  const HhmmStructure* structure_;
  int64_t lag_;
  std::shared_ptr<State> state_;
};

/// A path drawn from the model (ancestral sampling of the H-DBN), for tests
/// and for recovery experiments; frames come from the emission (SampleHhmm).
struct HhmmSampledPath {
  std::vector<int32_t> product_states;
  std::vector<HhmmStep> steps;
  std::vector<int32_t> activity_labels;   ///< Per frame.
  std::vector<int32_t> primitive_labels;  ///< Per frame.
};
/// Draws until the top level ends (with top().end) or `max_frames` frames,
/// deterministic for a seed (std::mt19937_64, online.h's inverse-CDF draws):
/// the first activity, slot and production state, then after each frame the
/// primitive's next state or its exit; on exit the activity's next slot or its
/// end; on end the next activity or the top level's end.
/// @throws InvalidArgument if max_frames < 1.
HhmmSampledPath SampleHhmmPath(const HhmmStructure& structure, int64_t max_frames, uint64_t seed);

/// A two-level hierarchical HMM: the structure and one emission over its
/// production states. Immutable; training returns a new model.
template <EmissionModel E>
class Hhmm {
 public:
  /// @throws InvalidArgument if the emission's state count is not num_production_states().
  Hhmm(HhmmStructure structure, E emission)
      : structure_(std::move(structure)), emission_(std::move(emission)) {
    CheckSameStates(structure_.num_production_states(), emission_.num_states());
  }

  const HhmmStructure& structure() const { return structure_; }
  const E& emission() const { return emission_; }

  /// T x P: log p(x_t | production state), once per primitive state.
  LogLikelihoodMatrix ProductionLogLikelihoods(typename E::Sequence x) const {
    LogLikelihoodMatrix out;
    emission_.LogLikelihood(x, out);
    return out;
  }
  double LogLikelihood(typename E::Sequence x, HhmmLabels labels = {}) const {
    return HhmmLogLikelihood(structure_, ProductionLogLikelihoods(x), labels);
  }
  HhmmPosteriors Posterior(typename E::Sequence x, HhmmLabels labels = {}) const {
    return HhmmForwardBackward(structure_, ProductionLogLikelihoods(x), labels);
  }
  HhmmPath Decode(typename E::Sequence x, HhmmLabels labels = {}) const {
    return HhmmViterbi(structure_, ProductionLogLikelihoods(x), labels);
  }
  /// The same emission with new structure parameters (same shape), or the
  /// same structure with a new emission: what training builds.
  /// @throws InvalidArgument if the production state counts differ.
  Hhmm WithStructure(HhmmStructure structure) const {
    return Hhmm(std::move(structure), emission_);
  }
  Hhmm WithEmission(E emission) const { return Hhmm(structure_, std::move(emission)); }

 private:
  HhmmStructure structure_;
  E emission_;
};

/// A path and its frames (one row per frame).
struct HhmmSample {
  HhmmSampledPath path;
  FrameMatrix frames;
};
/// SampleHhmmPath(model.structure(), max_frames, seed)'s path (the same path
/// for the same seed) and a frame per step from the emission of its production
/// state, drawn as online.h's Sample draws frames, from a second generator
/// seeded with seed ^ 0x9E3779B97F4A7C15 (symbols as numbers).
/// @throws InvalidArgument if max_frames < 1.
HhmmSample SampleHhmm(const Hhmm<GaussianDiagEmission>& model, int64_t max_frames, uint64_t seed);
HhmmSample SampleHhmm(const Hhmm<GaussianMixtureDiagEmission>& model, int64_t max_frames,
                      uint64_t seed);
HhmmSample SampleHhmm(const Hhmm<GaussianFullEmission>& model, int64_t max_frames, uint64_t seed);
HhmmSample SampleHhmm(const Hhmm<GaussianMixtureFullEmission>& model, int64_t max_frames,
                      uint64_t seed);
HhmmSample SampleHhmm(const Hhmm<CategoricalEmission>& model, int64_t max_frames, uint64_t seed);
HhmmSample SampleHhmm(const Hhmm<ProductCategoricalEmission>& model, int64_t max_frames,
                      uint64_t seed);

}  // namespace apprentice::models
