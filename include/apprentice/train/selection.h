// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Supervised estimation from labelled state sequences, and model selection
/// by BIC/AIC over a range of state counts (seed 002 section 3.2: 1..20 states).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/initialize.h"
#include "apprentice/train/restarts.h"

namespace apprentice::train {

struct SupervisedOptions {
  double initial_pseudo_count = 0.0;     ///< Added to every initial-state count.
  double transition_pseudo_count = 0.0;  ///< Added to every transition count.
  models::EmissionTrainingOptions emission;
};

/// Maximum-likelihood (with pseudo-counts, a MAP estimate under Dirichlet
/// priors) parameters from sequences whose state at every frame is known:
/// counted initial states and transitions, emission statistics with one-hot
/// posteriors. `shape` gives the number of states and the emission used for
/// states that never occur. Exit probabilities are estimated when `shape` has them.
/// @throws InvalidArgument if a state path's length differs from its
///   sequence's or holds a state outside [0, N).
template <models::EmissionModel E>
models::Hmm<E> SupervisedEstimate(const models::Hmm<E>& shape,
                                  std::span<const typename E::Sequence> sequences,
                                  std::span<const std::span<const int32_t>> states,
                                  const SupervisedOptions& options = {});

/// Free parameters of the chain, as BIC counts them: for the initial
/// distribution and each transition row (with its exit probability), the
/// number of non-zero entries minus one -- structural zeros stay zero under
/// training (Maximization), so they are not parameters. An ergodic chain has
/// N - 1 + N(N - 1); a left-to-right chain with jumps of at most J has
/// Sigma_i min(J, N - 1 - i) (the start is fixed, the last state absorbing).
int64_t ChainFreeParameters(const models::StateChain& chain);

/// Free parameters of an emission (docs: table per emission kind), with
/// N states, D dimensions, K components, M symbols:
/// - categorical N(M - 1);
/// - diagonal Gaussian 2ND (means and variances);
/// - full Gaussian N(D + D(D + 1)/2) (means and a symmetric covariance);
/// - mixture of K diagonal Gaussians N(K - 1 + 2KD);
/// - mixture of K full Gaussians N(K - 1 + K(D + D(D + 1)/2));
/// - product of C categorical channels N Sigma_c (M_c - 1);
/// - classifier confusion N(C - 1) when trainable, else 0 (fixed, not fitted);
/// - scaled classifier posteriors 0 (the classifier is fixed).
int64_t EmissionFreeParameters(const models::CategoricalEmission& e);
int64_t EmissionFreeParameters(const models::GaussianDiagEmission& e);
int64_t EmissionFreeParameters(const models::GaussianFullEmission& e);
int64_t EmissionFreeParameters(const models::GaussianMixtureDiagEmission& e);
int64_t EmissionFreeParameters(const models::GaussianMixtureFullEmission& e);
int64_t EmissionFreeParameters(const models::ProductCategoricalEmission& e);
int64_t EmissionFreeParameters(const models::ClassifierPosteriorEmission& e);
int64_t EmissionFreeParameters(const models::ScaledPosteriorEmission& e);

/// n_p of seed 002 section 3.2 eq. (1): chain plus emission parameters.
template <models::EmissionModel E>
int64_t FreeParameters(const models::Hmm<E>& hmm) {
  return ChainFreeParameters(hmm.chain()) + EmissionFreeParameters(hmm.emission());
}

/// BIC = -2 log L + k log(frames) (seed 002 section 3.2 eq. (1), T = frames);
/// AIC = -2 log L + 2k (Akaike 1974). Lower is better.
double Bic(double log_likelihood, int64_t parameters, int64_t frames);
double Aic(double log_likelihood, int64_t parameters);

enum class Criterion { kBic, kAic };

struct SelectionOptions {
  /// Topology, start options (seed, variance floor, mixture components),
  /// restarts per state count and the Baum-Welch options of every fit.
  RestartOptions fit;
  Criterion criterion = Criterion::kBic;  ///< Which score picks `best`.
};

struct SelectionRow {
  Eigen::Index states = 0;
  double log_likelihood = 0;  ///< Of the returned model (the best restart's).
  int64_t parameters = 0;
  double bic = 0, aic = 0;
  int updates = 0;  ///< Of the best restart.
  bool converged = false;
  int best_restart = 0;
  std::vector<double> restart_log_likelihoods;  ///< Final value of every restart.
};

template <models::EmissionModel E>
struct SelectionResult {
  std::vector<SelectionRow> rows;      ///< One per state count, increasing.
  std::vector<models::Hmm<E>> models;  ///< The fitted model of each row.
  size_t best = 0;                     ///< Row with the lowest criterion; ties to fewer states.
};

/// Fits one model per state count in [min_states, max_states] (seed 002 section 3.2:
/// "from one state to 20 states, and the model with the minimum score is
/// retained"), each by FitWithRestarts, and scores each by BIC and AIC.
/// The state counts run in parallel (OpenMP, dynamic schedule); every fit's
/// nested E-steps keep their fixed chunking, so every model is bit-identical
/// to a serial run with any thread count. Progress "select": one unit per count.
/// @throws InvalidArgument for an empty or invalid range, and whatever the
///   fits throw (the smallest failing state count's error).
template <models::EmissionModel E>
SelectionResult<E> SelectStates(std::span<const typename E::Sequence> sequences,
                                Eigen::Index min_states, Eigen::Index max_states,
                                const SelectionOptions& options = {});

/// The row with the lowest `criterion`, ties to the lowest index.
size_t BestRow(std::span<const SelectionRow> rows, Criterion criterion);

}  // namespace apprentice::train
