// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Start models for every emission kind, and Baum-Welch from several starts
/// keeping the best (EM finds a local optimum only; Rabiner 1989 section V.C: "good
/// initial estimates ... are essential in the continuous-distribution case").
///
/// Restart r = 0 is the deterministic start `hmm fit` has always used (k-means++
/// seeded with the seed itself, or the uniform segmentation); restarts r >= 1
/// use seeds derived from the one seed by RestartSeed, so every restart is
/// reproducible on its own and the whole run is identical for any thread count.

#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/hmm.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/initialize.h"

namespace apprentice::train {

/// The chain's shape: ergodic (every transition allowed) or left-to-right
/// with jumps of at most `max_jump` states (seed 002 section 3.2 uses both kinds of
/// data; the topology decides the start model, see StartModel).
enum class Topology { kErgodic, kLeftToRight };

/// How StartModel builds a start.
struct StartOptions {
  Topology topology = Topology::kErgodic;
  int max_jump = 1;          ///< For left-to-right.
  EmissionInitOptions init;  ///< Seed, variance floor, k-means iterations.
  /// Gaussians per state of mixture emissions (GaussianMixtureDiagEmission).
  Eigen::Index components = 2;
  /// Symbols of categorical emissions (classes of classifier-posterior ones);
  /// 0 = one more than the largest symbol in the data.
  Eigen::Index symbols = 0;
  /// Symbols per channel of product-categorical emissions; empty = `symbols`
  /// for every channel. An entry 0 = one more than the channel's largest
  /// symbol in the data.
  std::vector<Eigen::Index> channel_symbols;
  /// Restarts r >= 1 of segmentation starts move every inner boundary of a
  /// sequence's uniform segmentation by a uniform draw in +/-jitter * T/N frames.
  double jitter = 0.25;
  /// A user's structure on top of the topology (ConstrainChain): N x N of 0/1,
  /// 0 forbidding the transition (empty = none), and the states allowed to
  /// start (empty = the topology's). Kept through training (zeros stay zero).
  Eigen::MatrixXd transition_mask;
  std::vector<Eigen::Index> initial_states;
};

/// The seed of restart r: `seed` itself for r = 0 (so one restart is the
/// classic single fit), else SplitMix64(seed + r * 0x9E3779B97F4A7C15) -- the
/// SplitMix64 finaliser (Steele, Lea & Flood 2014) decorrelates neighbouring
/// seeds, so restart r of seed s is not restart r - 1 of seed s + 1.
uint64_t RestartSeed(uint64_t seed, int restart);

/// Start model number `restart` with n states for `sequences`:
/// - chain: ErgodicChain(n) or LeftToRightChain(n, max_jump), then
///   ConstrainChain with `transition_mask` and `initial_states` if given;
/// - GaussianDiagEmission: ergodic = KMeansGaussian with RestartSeed(seed, r);
///   left-to-right = UniformSegmentationGaussian for r = 0, a jittered
///   segmentation (seeded by RestartSeed) for r >= 1;
/// - GaussianMixtureDiagEmission: frames assigned to states as above (ergodic:
///   to the nearest k-means centre), then per state k-means++ into
///   `components` Gaussians (seeded by RestartSeed(seed, r) + state), equal weights;
/// - GaussianFullEmission / GaussianMixtureFullEmission: the diagonal start
///   of the same restart with its variances as diagonal covariances (EM learns
///   the correlations; the start is positive definite whatever the data's rank);
/// - CategoricalEmission: symbol counts of the (jittered) segmentation plus one
///   per symbol, normalised (a zero probability would stay zero under EM);
///   ergodic restarts r >= 1 also multiply every probability by a seeded
///   uniform factor in [0.5, 1.5) before normalising, to break the symmetry;
/// - ProductCategoricalEmission: per channel exactly the categorical start of
///   that channel alone (the same segmentation for every channel, and for
///   ergodic restarts >= 1 the same stream of factors restarted per channel),
///   so channel c's start equals StartModel<CategoricalEmission> on column c;
/// - ClassifierPosteriorEmission: the categorical start over the class labels
///   as a *trainable* confusion (N states x C classes). A fixed one would keep
///   the start's segmentation counts forever (Maximize returns a fixed
///   emission unchanged, seed 001 section 3.3), so only the chain would learn.
/// @throws InvalidArgument for n < 1, no sequences, or when a state would
///   receive no (or, for mixtures, fewer than `components`) complete frames;
///   for symbol emissions, for a symbol outside [-1, M) or a channel without
///   any observed symbol (when its count comes from the data), and for
///   product sequences whose channel counts differ.
template <models::EmissionModel E>
models::Hmm<E> StartModel(std::span<const typename E::Sequence> sequences, Eigen::Index n,
                          const StartOptions& options, int restart);

/// Options of FitWithRestarts.
struct RestartOptions {
  int restarts = 1;  ///< Starts to train from, >= 1.
  StartOptions start;
  BaumWelchOptions training;
};

/// The seed a model file's provenance records for a fit with `options`: the
/// seed only where randomness was involved -- k-means++ (ergodic continuous
/// starts, mixture components) or restarts > 1 -- else none. Shared by `hmm
/// fit` and the Python module so that their files are the same bytes.
template <models::EmissionModel E>
std::optional<uint64_t> RecordedSeed(const RestartOptions& options) {
  const bool continuous = std::is_same_v<typename E::Sequence, ConstFramesView>;
  const bool mixture = requires(const E& e) { e.num_components(); };
  const bool random = options.restarts > 1 || mixture ||
                      (continuous && options.start.topology == Topology::kErgodic);
  return random ? std::optional<uint64_t>(options.start.init.seed) : std::nullopt;
}

/// What one restart did.
struct RestartTrace {
  int restart = 0;
  uint64_t seed = 0;                    ///< RestartSeed(options.start.init.seed, restart).
  std::vector<double> log_likelihoods;  ///< The Baum-Welch trace.
  int updates = 0;
  bool converged = false;
  /// log p(sequences) under the model this restart returned (after its last
  /// update; the trace's last entry is that only when it converged).
  double final_log_likelihood = 0.0;
};

template <models::EmissionModel E>
struct RestartResult {
  /// The best restart's training result: highest final log-likelihood, ties
  /// to the lowest restart index.
  BaumWelchResult<E> best;
  int best_restart = 0;
  double log_likelihood = 0.0;         ///< best's final log-likelihood.
  std::vector<RestartTrace> restarts;  ///< All of them, in restart order.
};

/// Baum-Welch from StartModel(sequences, n, options.start, r) for r = 0 ...
/// restarts - 1, one after another (each E-step parallel with fixed chunking),
/// so the result is bit-identical for any thread count.
/// @throws InvalidArgument for restarts < 1 and whatever StartModel and
///   BaumWelch throw.
template <models::EmissionModel E>
RestartResult<E> FitWithRestarts(std::span<const typename E::Sequence> sequences, Eigen::Index n,
                                 const RestartOptions& options);

}  // namespace apprentice::train
