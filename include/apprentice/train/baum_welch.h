// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Baum-Welch (EM) training of an Hmm over many sequences of different lengths.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/distributed.h"
#include "apprentice/core/reporter.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"

namespace apprentice::train {

/// Options of BaumWelch.
struct BaumWelchOptions {
  int max_iterations = 100;  ///< Parameter updates at most.
  /// Stop when an update raises the log-likelihood by less than
  /// tolerance * |log-likelihood| (relative), or lowers it. A negative value
  /// never stops early (exactly max_iterations updates, as benchmarks need).
  double tolerance = 1e-6;
  bool update_initial = true;      ///< false = initial probabilities frozen.
  bool update_transitions = true;  ///< false = transitions (and exits) frozen.
  bool update_emission = true;     ///< false = emissions frozen (seed 001 section 3.3).
  models::EmissionTrainingOptions emission;
  Reporter* reporter = nullptr;  ///< Progress "baum-welch", one unit per iteration.
  /// The processes the E-steps are spread over (nullptr = this one alone;
  /// see Expectation). Every rank passes the same sequences and options.
  Communicator* communicator = nullptr;
};

/// Sufficient statistics of one E-step over some sequences: a mergeable sum,
/// so the same code reduces across threads (in a fixed order) or processes.
///
/// Sigmaxi is kept on the chain's non-zero transitions only (`transition_values`,
/// O(nnz)) when the chain uses the sparse kernels -- networks of many
/// submodels -- and as an N x N matrix (`transitions`) otherwise. Posteriors
/// given in the other layout are accepted (the missing one is then allocated
/// on first use) and the M-step sums both.
template <models::EmissionModel E>
struct Statistics {
  explicit Statistics(const models::Hmm<E>& hmm)
      : initial(Eigen::VectorXd::Zero(hmm.num_states())),
        transitions(hmm.chain().uses_sparse_kernels()
                        ? Eigen::MatrixXd()
                        : Eigen::MatrixXd::Zero(hmm.num_states(), hmm.num_states())),
        transition_values(hmm.chain().uses_sparse_kernels()
                              ? Eigen::VectorXd::Zero(hmm.chain().num_nonzero_transitions())
                              : Eigen::VectorXd()),
        exits(Eigen::VectorXd::Zero(hmm.num_states())),
        emission(hmm.emission().MakeAccumulator()) {}

  /// Adds one sequence's posteriors (and its log-likelihood).
  /// @throws InvalidArgument, naming the frame, if the log-likelihood, a
  ///   posterior or an expected transition count is not finite (nothing is added).
  void Add(typename E::Sequence x, const models::Posteriors& p);
  /// Add of posteriors that Hmm::Posterior computed with `workspace`: an
  /// emission with models::FrameTermsEmission reuses the terms it kept there
  /// (the same sums bit for bit; others ignore the workspace).
  void Add(typename E::Sequence x, const models::Posteriors& p,
           const typename models::Hmm<E>::Workspace& workspace);
  /// this += other.
  void Merge(const Statistics& other);
  /// Every member as bytes, exactly (the exchange of a distributed E-step).
  std::string Pack() const;
  /// Reads what Pack of statistics of the same model wrote.
  /// @throws Error if the bytes do not fit this model's statistics.
  void Unpack(std::string_view bytes);

  double log_likelihood = 0.0;
  int64_t sequences = 0;
  Eigen::VectorXd initial;      ///< Sigma gamma_0
  Eigen::MatrixXd transitions;  ///< Sigma xi, N x N (dense chains; 0 x 0 if unused)
  /// Sigma xi on the chain's non-zeros in SparseTransitions row order (sparse
  /// chains; empty if unused).
  Eigen::VectorXd transition_values;
  Eigen::VectorXd exits;  ///< Sigma gamma_{T-1}
  typename E::Accumulator emission;

 private:
  // Add's checks and sums, then add_emission() for the emission's.
  template <class AddEmission>
  void AddChecked(const models::Posteriors& p, AddEmission&& add_emission);
};

/// The E-step: statistics of `sequences` under `hmm`. Sequences are split
/// into a fixed number of contiguous chunks (min(sequences, 64)), run in
/// parallel (OpenMP) and merged in chunk order, so the result is
/// bit-identical for any thread count.
///
/// With a `communicator` of P > 1 processes (every rank passing the same
/// sequences), rank r computes only chunks [r C / P, (r + 1) C / P) of the C
/// chunks; the chunks' statistics (not their sums) are all-gathered and every
/// rank merges all C of them in chunk order, so the result is bit-identical
/// for any number of processes too (docs/distributed.md: why not
/// MPI_Allreduce). The seconds of the gather and of the merge are added to
/// the communicator's exchange and reduction times.
/// @throws InvalidArgument, naming the sequence ("sequence k: ..."), if a
///   sequence is empty or impossible under the model or its posteriors are not
///   finite (Statistics::Add); in a distributed run every rank throws the
///   error of the lowest chunk that failed.
template <models::EmissionModel E>
Statistics<E> Expectation(const models::Hmm<E>& hmm,
                          std::span<const typename E::Sequence> sequences,
                          Communicator* communicator = nullptr);

/// The M-step: the model that maximises the expected log-likelihood given
/// `stats`, keeping frozen groups (and rows without data) as they were. Zero
/// transitions stay zero, so masks, left-to-right structure and the grammar
/// of a network survive (embedded training of a composed network, network.h).
/// The chain keeps its requested TransitionKernel.
/// @throws InvalidArgument if `stats.transition_values` does not match the
///   chain's non-zeros.
template <models::EmissionModel E>
models::Hmm<E> Maximization(const models::Hmm<E>& hmm, const Statistics<E>& stats,
                            const BaumWelchOptions& options);

template <models::EmissionModel E>
struct BaumWelchResult {
  models::Hmm<E> model;
  /// log p(sequences) of the model after k updates, k = 0, 1, ...: one entry
  /// per E-step performed (EM never lowers it; tests check).
  std::vector<double> log_likelihoods;
  int updates = 0;         ///< Parameter updates applied.
  bool converged = false;  ///< Stopped by the tolerance, not the iteration limit.
  /// States that received no responsibility in the last E-step (their
  /// emission parameters were kept).
  std::vector<Eigen::Index> states_without_data;
};

/// Baum-Welch (Rabiner 1989 section III.C; multiple sequences section V.B, eqs. 109-110).
template <models::EmissionModel E>
BaumWelchResult<E> BaumWelch(const models::Hmm<E>& start,
                             std::span<const typename E::Sequence> sequences,
                             const BaumWelchOptions& options = {});

}  // namespace apprentice::train
