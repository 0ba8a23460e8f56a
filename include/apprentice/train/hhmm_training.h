// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Training of the two-level hierarchical HMM (models/hhmm.h; seed 000 section
/// 4.6): EM from unlabelled sequences, supervised (both levels labelled) and
/// semi-supervised (activity labels only) EM, maximum-likelihood estimation
/// from fully labelled frames, and stepwise online EM (seed 000 section 9.3 names
/// online EM, Cappe and Moulines 2009, as future work).
///
/// Tied parameters: a shared primitive has one emission and one internal
/// chain whatever its number of parents; its statistics are summed over the
/// parents before the M-step, so after any update its parameters are still
/// one set (HhmmCounts is shaped by primitives, not by slots).

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "apprentice/core/distributed.h"
#include "apprentice/core/reporter.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hhmm.h"

namespace apprentice::train {

/// One training sequence with optional labels (empty = unknown at every
/// frame; otherwise one id or kUnlabelled per frame).
template <models::EmissionModel E>
struct HhmmSequence {
  typename E::Sequence x;
  std::vector<int32_t> activities;
  std::vector<int32_t> primitives;
};

/// Which parameter groups EM updates.
struct HhmmUpdate {
  bool top = true;         ///< pi^2, A^2, top end.
  bool activities = true;  ///< pi^1_k, A^1_k, A^1_k(., end).
  bool primitives = true;  ///< The primitives' internal chains.
  bool emission = true;
};

/// Options of HhmmEm.
struct HhmmEmOptions {
  int max_iterations = 100;
  /// Stop when an update raises the objective (HhmmEmResult::objectives:
  /// the log-likelihood plus HhmmLogPrior) by less than
  /// tolerance * |objective|, or lowers it; negative: never early.
  double tolerance = 1e-6;
  /// true: the sequences' labels constrain the E-step (supervised or
  /// semi-supervised EM); false: labels are ignored (unsupervised EM).
  bool use_labels = true;
  HhmmUpdate update;
  /// Added to every structurally non-zero transition count (0 = maximum
  /// likelihood); structural zeros stay zero.
  double transition_pseudo_count = 0.0;
  /// The pseudo-count of the top level's initial, transition and end counts
  /// alone (unset = transition_pseudo_count): activity sequences are few and
  /// grammar-like, so a recogniser may estimate them from counts alone.
  std::optional<double> top_pseudo_count;
  models::EmissionTrainingOptions emission;
  Reporter* reporter = nullptr;  ///< Progress "hhmm-em", one unit per iteration.
  /// The processes of a distributed run: each E-step's chunks are spread
  /// over them (HhmmExpectationStep). Null = this process alone.
  Communicator* communicator = nullptr;
};

/// Sufficient statistics of one E-step over some sequences.
template <models::EmissionModel E>
struct HhmmStatistics {
  explicit HhmmStatistics(const models::Hhmm<E>& model)
      : counts(models::HhmmCounts::Zero(model.structure())),
        emission(model.emission().MakeAccumulator()) {}
  void Merge(const HhmmStatistics& other);
  /// Every statistic (counts, log-likelihood, emission) times `factor`.
  void Scale(double factor);

  models::HhmmCounts counts;
  typename E::Accumulator emission;
};

/// The E-step over `sequences`, in a fixed number of contiguous chunks run in
/// parallel (core/parallel.h) and merged in chunk order: bit-identical for any
/// thread count. With a `communicator` of P > 1 processes the chunks are
/// spread over them and gathered in chunk order: the same bits for any P
/// (docs/distributed.md). @throws InvalidArgument if a sequence is empty, its labels
/// have another length or it is impossible under the model (with its labels).
template <models::EmissionModel E>
HhmmStatistics<E> HhmmExpectationStep(const models::Hhmm<E>& model,
                                      std::span<const HhmmSequence<E>> sequences, bool use_labels,
                                      Communicator* communicator = nullptr);

/// The M-step: new parameters from `stats`, frozen groups (HhmmUpdate) and
/// rows without data kept as they were; zeros stay zero. Each distribution is
/// its counts normalised: pi^2, rows of [A^2 | end], pi^1_k, rows of
/// [A^1_k | A^1_k(., end)], and each primitive's initial and rows of
/// [transitions | exit] from its counts summed over its parents (the tie);
/// the emission by its Maximize. transition_pseudo_count is added to the
/// counts of every structural non-zero (initials, transitions, ends, exits);
/// top_pseudo_count, when given, instead of it at the top level.
/// @throws InvalidArgument if a pseudo-count is negative or not finite.
template <models::EmissionModel E>
models::Hhmm<E> HhmmMaximizationStep(const models::Hhmm<E>& model, const HhmmStatistics<E>& stats,
                                     const HhmmUpdate& update, double transition_pseudo_count,
                                     const models::EmissionTrainingOptions& emission,
                                     std::optional<double> top_pseudo_count = std::nullopt);

/// The log-prior log p(theta) whose mode the pseudo-counts of
/// HhmmMaximizationStep make its update, without the prior's normalising
/// constant: each distribution the M-step re-estimates (the groups of
/// `update`) has a Dirichlet prior of parameters pseudo + 1 on the entries its
/// pseudo-count is added to, so
///   log p(theta) = Sigma_distributions Sigma_entries pseudo * log(prob).
/// The entries: pi^2 and the rows of [A^2 | end] with top_pseudo_count (unset
/// = transition_pseudo_count); pi^1_k, the rows of [A^1_k | A^1_k(., end)],
/// each primitive's initial and rows of [transitions | exit] with
/// transition_pseudo_count; in each only the structural non-zeros (zeros stay
/// zero, so they carry no prior). The emission (with update.emission): the
/// categorical kinds (CategoricalEmission, ProductCategoricalEmission, a
/// trainable ClassifierPosteriorEmission) add emission.pseudo_count to every
/// symbol of every state, so every entry counts (a zero entry gives -inf);
/// the Gaussian kinds and the fixed classifier emissions have no prior (0).
/// 0 when every pseudo-count is 0.
/// @throws InvalidArgument if a pseudo-count is negative or not finite.
template <models::EmissionModel E>
double HhmmLogPrior(const models::Hhmm<E>& model, const HhmmUpdate& update,
                    double transition_pseudo_count, const models::EmissionTrainingOptions& emission,
                    std::optional<double> top_pseudo_count = std::nullopt);

/// The trace of HhmmEm. With pseudo-counts EM is MAP-EM (Dempster, Laird and
/// Rubin 1977, section 3.1): each update never lowers the objective
/// log p(x) + log p(theta) (HhmmLogPrior), but may lower log p(x) alone, so
/// the stop rule watches the objective. With zero pseudo-counts both traces
/// are the same numbers and EM never lowers the log-likelihood.
template <models::EmissionModel E>
struct HhmmEmResult {
  models::Hhmm<E> model;
  /// log p (with labels: log p(x, labels)) after k updates, k = 0, 1, ...
  std::vector<double> log_likelihoods;
  /// log_likelihoods[k] + HhmmLogPrior of the model after k updates (-inf
  /// while the model gives 0 to a symbol the emission's pseudo-count is added
  /// to: a start model's zero, kept by a state without data).
  std::vector<double> objectives;
  int updates = 0;
  bool converged = false;
};

/// EM (Baum-Welch on the H-DBN), MAP-EM with pseudo-counts (see HhmmEmResult).
template <models::EmissionModel E>
HhmmEmResult<E> HhmmEm(const models::Hhmm<E>& start, std::span<const HhmmSequence<E>> sequences,
                       const HhmmEmOptions& options = {});

/// Stepwise online EM (Liang and Klein 2009; Cappe and Moulines 2009): after
/// sequence n the running statistics become
///   s_n = (1 - eta_n) s_{n-1} + eta_n * s(sequence n),  eta_n = (n + offset)^(-decay)
/// with decay in (0.5, 1] (Robbins-Monro conditions), n = 1, 2, ..., then one
/// M-step (HhmmMaximizationStep) on s_n.
///
/// The prior s_0 is the start model's own E-step on the first sequence,
/// weighted as `prior_weight` sequences: s_0 = prior_weight * s(sequence 1;
/// start). Why not the start parameters turned into expected counts: that
/// needs, for the emission, statistics whose M-step gives the start emission
/// back, which the Accumulator interface cannot express for the mixtures
/// (their responsibilities are recomputed from frames) and the classifier
/// emissions, and for the transitions an expected sequence length, which a
/// top level without end probabilities does not define. The E-step is
/// defined for every emission, and it makes the first update one batch EM
/// step on the first sequence (without pseudo-counts, whatever prior_weight):
/// the statistics start from
/// data, not from an arbitrary s_0. Parameters without data in sequence 1
/// keep the start values until a sequence brings data for them.
struct HhmmOnlineEmOptions {
  double decay = 0.7;
  double offset = 2.0;
  /// Sequences' worth of weight of the prior s_0 (see above).
  double prior_weight = 1.0;
  bool use_labels = true;
  HhmmUpdate update;
  double transition_pseudo_count = 0.0;
  std::optional<double> top_pseudo_count;  ///< As HhmmEmOptions'.
  models::EmissionTrainingOptions emission;
};

/// Online EM state: the model stays immutable; each Update returns the new one.
template <models::EmissionModel E>
class HhmmOnlineEm {
 public:
  /// @throws InvalidArgument unless 0.5 < decay <= 1, offset >= 0 (finite),
  ///   prior_weight > 0 (finite) and transition_pseudo_count >= 0.
  HhmmOnlineEm(models::Hhmm<E> start, HhmmOnlineEmOptions options);
  /// Adds one sequence; returns the updated model.
  /// @throws InvalidArgument as HhmmExpectationStep (the state is then unchanged).
  const models::Hhmm<E>& Update(const HhmmSequence<E>& sequence);
  const models::Hhmm<E>& model() const;
  int64_t updates() const;
  /// The step size the next Update will use.
  double next_step() const;
  /// The running statistics s_n (empty before the first Update).
  const std::optional<HhmmStatistics<E>>& statistics() const;

 private:
  // The start model on the heap: the running emission statistics are made
  // from its emission (they keep a pointer to it), whatever moves this object.
  std::shared_ptr<const models::Hhmm<E>> start_;
  models::Hhmm<E> model_;
  HhmmOnlineEmOptions options_;
  std::optional<HhmmStatistics<E>> statistics_;
  int64_t updates_ = 0;
};

/// Maximum-likelihood parameters from sequences labelled at both levels at
/// every frame (counts of the label runs; emissions from the frames of each
/// primitive, pooled over its parents), the start of supervised EM.
/// Structure (which primitives fill which slots) is taken from `structure`;
/// a primitive run is assigned to the first slot of its activity naming that
/// primitive. A frame labelled at one level only is completed when that
/// label names a free primitive (APPRH, RETRT: its activity of one slot).
/// The counts, per sequence: the first activity and its first slot; a change
/// of activity label ends the activity (from its slot) and the primitive,
/// and counts A^2; a change of slot within an activity counts A^1_k; a
/// single-state primitive lasting L frames in a slot counts L - 1 slot
/// self-transitions (seed 000 eq. 5); the last frame ends every level when
/// the top level has end probabilities (else the sequence is a cut-off
/// stream). A primitive of Q > 1 production states has latent internal
/// states: each of its runs is one instance cut into Q equal parts in order
/// (the flat start of a left-to-right sub-chain), internal counts where
/// `structure` has zeros being dropped. Rows without data keep the values of
/// `structure`; its zeros stay zero.
/// @throws InvalidArgument if a frame is unlabelled, a label pair names a
///   primitive that its activity has no slot for, the labels need a
///   transition (or start, or end) that `structure` gives probability 0, or
///   a primitive has no frames; errors name the sequence and the frame.
template <models::EmissionModel E>
models::Hhmm<E> EstimateHhmmFromLabels(const models::HhmmStructure& structure,
                                       std::span<const HhmmSequence<E>> sequences,
                                       const E& emission_start,
                                       const models::EmissionTrainingOptions& emission,
                                       double transition_pseudo_count = 0.0,
                                       std::optional<double> top_pseudo_count = std::nullopt);

/// Where the sequences of a per-chunk EstimateHhmmFromLabels lie: C fixed
/// chunks (the same on every rank), of which this process holds chunks
/// [first_chunk, first_chunk + ends.size()); its chunk first_chunk + j is
/// its sequences [ends[j - 1], ends[j]) (ends[-1] = 0). first_sequence is
/// the number of this process's first sequence among every rank's (errors
/// name it). With a communicator of P processes, rank r must hold chunks
/// [r C / P, (r + 1) C / P) (train/sharding.h ShardOf).
struct HhmmLabelChunks {
  size_t chunks = 1;
  size_t first_chunk = 0;
  std::vector<size_t> ends;
  size_t first_sequence = 0;
};

/// The options of the per-chunk EstimateHhmmFromLabels: those of the
/// estimate above, and the processes that hold the chunks (null = this
/// process alone).
struct HhmmLabelEstimateOptions {
  models::EmissionTrainingOptions emission;
  double transition_pseudo_count = 0.0;
  std::optional<double> top_pseudo_count;
  Communicator* communicator = nullptr;
};

/// EstimateHhmmFromLabels from per-chunk statistics: the label counts and
/// the emission statistics of each chunk (and its frames per primitive) are
/// taken apart, all-gathered over the communicator and merged in chunk
/// order (docs/distributed.md), so the estimate is the same bits for any
/// number of processes, 1 included. With one chunk it is the estimate above
/// bit for bit. @throws InvalidArgument as above, on every rank (the lowest
/// chunk's error).
template <models::EmissionModel E>
models::Hhmm<E> EstimateHhmmFromLabels(const models::HhmmStructure& structure,
                                       std::span<const HhmmSequence<E>> sequences,
                                       const HhmmLabelChunks& chunks, const E& emission_start,
                                       const HhmmLabelEstimateOptions& options);

}  // namespace apprentice::train
