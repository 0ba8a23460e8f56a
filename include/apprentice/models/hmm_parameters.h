// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The parameters of a hidden Markov model as a model file of kind "hmm"
/// holds them (the file itself is io/hmm_file.h): initial and transition
/// probabilities, optional exit (end-state) probabilities, and the emission
/// parameters of each state.
///
/// Conventions: states are indexed 0..N-1; `transitions(i, j)` is the
/// probability of moving from state i to state j (rows sum to 1, or to
/// 1 - exit(i) when exit probabilities are present); observations are rows.

#include <cstddef>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

namespace apprentice::models {

/// Categorical emission over M symbols: probabilities(i, m) = P(symbol m | state i).
struct CategoricalEmissionParameters {
  Eigen::MatrixXd probabilities;  ///< N x M, rows stochastic.
};

/// Gaussian emission with diagonal covariance.
struct GaussianDiagEmissionParameters {
  Eigen::MatrixXd means;      ///< N x D.
  Eigen::MatrixXd variances;  ///< N x D, all > 0.
};

/// Gaussian emission with a full covariance per state ("gaussian-full").
struct GaussianFullEmissionParameters {
  Eigen::MatrixXd means;                     ///< N x D.
  std::vector<Eigen::MatrixXd> covariances;  ///< N matrices D x D, symmetric positive definite.
};

/// A mixture of K diagonal Gaussians per state ("gmm-diag").
struct GaussianMixtureDiagEmissionParameters {
  Eigen::MatrixXd weights;                 ///< N x K, rows stochastic.
  std::vector<Eigen::MatrixXd> means;      ///< N matrices K x D.
  std::vector<Eigen::MatrixXd> variances;  ///< N matrices K x D, all > 0.
};

/// A mixture of K full-covariance Gaussians per state ("gmm-full").
struct GaussianMixtureFullEmissionParameters {
  Eigen::MatrixXd weights;             ///< N x K, rows stochastic.
  std::vector<Eigen::MatrixXd> means;  ///< N matrices K x D.
  /// N lists of K matrices D x D, symmetric positive definite.
  std::vector<std::vector<Eigen::MatrixXd>> covariances;
};

/// C independent categorical channels ("product-categorical").
struct ProductCategoricalEmissionParameters {
  /// Channel c: N x M_c, probabilities[c](i, m) = P(symbol m in channel c | state i).
  std::vector<Eigen::MatrixXd> probabilities;
};

/// The classifier-output emission of seed 001 section 3.2 ("classifier-posterior").
struct ClassifierPosteriorEmissionParameters {
  Eigen::MatrixXd confusion;  ///< N x C, confusion(i, c) = P(class c observed | state i).
  bool trainable = false;     ///< false = fixed under Baum-Welch.
};

/// The hybrid HMM/ANN scaled likelihood over a frame classifier's class
/// posteriors ("scaled-posterior", models::ScaledPosteriorEmission):
/// log p(x_t | i) = weight (log max(q_t(class(i)), floor) - log prior(class(i))).
struct ScaledPosteriorEmissionParameters {
  std::vector<int> state_classes;  ///< N: the class each state stands for, in [0, C).
  Eigen::VectorXd priors;          ///< C: the classes' training frequencies, summing to 1.
  double weight = 1.0;             ///< > 0.
  double floor = 0.0;              ///< In [0, 1).
};

/// Emission parameters of the kinds a model file can hold. A variant because
/// this is a file-format edge; the engine is generic over emission types.
/// New kinds are appended (the indices of the existing ones never change).
using EmissionParameters =
    std::variant<CategoricalEmissionParameters, GaussianDiagEmissionParameters,
                 GaussianFullEmissionParameters, GaussianMixtureDiagEmissionParameters,
                 GaussianMixtureFullEmissionParameters, ProductCategoricalEmissionParameters,
                 ClassifierPosteriorEmissionParameters, ScaledPosteriorEmissionParameters>;

/// The file's name of the emission kind: "categorical", "gaussian-diag",
/// "gaussian-full", "gmm-diag", "gmm-full", "product-categorical",
/// "classifier-posterior" or "scaled-posterior".
std::string EmissionTypeName(const EmissionParameters& emission);
/// The name of alternative `index` of EmissionParameters. @pre index < its size.
std::string EmissionKindName(size_t index);

/// A complete, validated HMM parameter set.
struct HmmParameters {
  Eigen::VectorXd initial;              ///< N, stochastic.
  Eigen::MatrixXd transitions;          ///< N x N, row i = from state i.
  std::optional<Eigen::VectorXd> exit;  ///< N; row i of [transitions | exit] sums to 1.
  EmissionParameters emission;
  std::vector<std::string> state_names;  ///< Empty, or one unique name per state.

  Eigen::Index num_states() const { return initial.size(); }
};

/// How far a stochastic row (initial, transitions, emission probabilities,
/// mixture weights, confusion) may sum from 1, here and in the model file.
inline constexpr double kStochasticTolerance = 1e-9;

/// Checks shapes, finiteness, probabilities in [0, 1], stochastic rows
/// (within kStochasticTolerance), positive variances, symmetric positive-definite
/// covariances and unique state names.
/// @throws InvalidArgument naming the offending entry.
void Validate(const HmmParameters& hmm);

}  // namespace apprentice::models
