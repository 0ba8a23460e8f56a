// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Supervised estimation from labelled state sequences, and model selection
/// by BIC/AIC over a range of state counts (seed 002 §3.2: 1..20 states).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/initialize.h"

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

/// Free parameters of a diagonal-Gaussian HMM, as BIC counts them: for the
/// initial distribution and each transition row (with its exit probability),
/// the number of non-zero entries minus one — structural zeros stay zero under
/// training, so they are not parameters (an ergodic chain has N − 1 + N(N − 1));
/// plus N·D means and N·D variances.
int64_t FreeParameters(const models::Hmm<models::GaussianDiagEmission>& hmm);

/// BIC = −2 log L + k log(frames); AIC = −2 log L + 2k (lower is better).
double Bic(double log_likelihood, int64_t parameters, int64_t frames);
double Aic(double log_likelihood, int64_t parameters);

enum class Topology { kErgodic, kLeftToRight };

struct SelectionOptions {
  Topology topology = Topology::kErgodic;
  int max_jump = 1;  ///< For left-to-right.
  BaumWelchOptions training;
  EmissionInitOptions init;
};

struct SelectionRow {
  Eigen::Index states = 0;
  double log_likelihood = 0;
  int64_t parameters = 0;
  double bic = 0, aic = 0;
  int updates = 0;
  bool converged = false;
};

/// Fits one model per state count in [min_states, max_states] (ergodic:
/// k-means start; left-to-right: uniform segmentation) and scores each.
/// Models are fitted one after another, each with the parallel E-step.
/// @throws InvalidArgument for an empty or invalid range.
std::vector<SelectionRow> SelectStates(std::span<const ConstFramesView> sequences,
                                       Eigen::Index min_states, Eigen::Index max_states,
                                       const SelectionOptions& options = {});

}  // namespace apprentice::train
