// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Starting models for Baum-Welch: chain topologies and emission initialisers.

#include <cstdint>
#include <optional>
#include <span>

#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"

namespace apprentice::train {

/// Ergodic chain: uniform initial probabilities, self-transition `stay`, the
/// rest spread evenly over the other states (the harness's rule E: stay 0.5).
/// @throws InvalidArgument unless n >= 1 and 0 <= stay <= 1 (stay = 1 when n = 1).
models::StateChain ErgodicChain(Eigen::Index n, double stay = 0.5);

/// Left-to-right chain with jumps of at most `max_jump` states: start in state
/// 0; from state i stay with `stay`, move to each of i+1 ... i+max_jump with an
/// equal share of the rest; the last state is absorbing. Zeros elsewhere stay
/// zero under training.
/// @throws InvalidArgument unless n >= 1, max_jump >= 1 and 0 < stay < 1.
models::StateChain LeftToRightChain(Eigen::Index n, int max_jump = 1, double stay = 0.9);

/// `chain` restricted to a user's structure (issue 3: "any user mask;
/// initial-state constraints"): every transition where `mask(i, j)` is 0
/// becomes 0, and with `initial_states` not empty only those states may
/// start. Rows (with their exit probability) and pi are renormalised over what
/// is left; a row or pi left with nothing but allowed entries is spread evenly
/// over them. Baum-Welch keeps zeros zero, so the structure holds through
/// training. An empty `mask` (0 x 0) allows every transition.
/// @throws InvalidArgument unless the mask is N x N of 0s and 1s, every state
///   keeps a successor or an exit, and every initial state is in [0, N).
models::StateChain ConstrainChain(const models::StateChain& chain, const Eigen::MatrixXd& mask,
                                  std::span<const Eigen::Index> initial_states = {});

struct EmissionInitOptions {
  uint64_t seed = 0;             ///< k-means++ seeding.
  double variance_floor = 1e-3;  ///< Initial variances never below this.
  int kmeans_iterations = 25;    ///< Lloyd iterations after seeding.
};

/// Diagonal Gaussians from k-means over all frames (k-means++ seeding with an
/// explicit seed, then Lloyd iterations; each cluster's mean and variance).
/// Frames with any NaN are left out. For ergodic models.
/// @throws InvalidArgument with fewer complete frames than states.
models::GaussianDiagEmission KMeansGaussian(std::span<const ConstFramesView> sequences,
                                            Eigen::Index n,
                                            const EmissionInitOptions& options = {});

/// Diagonal Gaussians from cutting every sequence into n equal parts, part i
/// feeding state i (the harness's rule S). For left-to-right models.
/// @throws InvalidArgument when a state would receive no complete frame.
models::GaussianDiagEmission UniformSegmentationGaussian(std::span<const ConstFramesView> sequences,
                                                         Eigen::Index n,
                                                         const EmissionInitOptions& options = {});

/// Where the statistics of Gaussian training would overflow (issue 15: values
/// of 1e308 ended in "mean (0, 0) is inf" with no location).
struct Overflow {
  size_t sequence = 0;
  Eigen::Index frame = 0;
  Eigen::Index channel = 0;
  double value = 0;
};
/// The running sum of squares of a channel, over all sequences in order, may
/// not pass this (DBL_MAX / 64): the headroom keeps k-means distances,
/// weighted sums and variances finite as well.
inline constexpr double kMaxSumOfSquares = 0x1.fffffffffffffp1023 / 64;
/// The first value (NaN skipped as missing) at which the sum of squares of its
/// channel passes kMaxSumOfSquares (a single |value| above about 1.3e153
/// does), or nothing when the data can be fitted by a Gaussian.
std::optional<Overflow> FindOverflow(std::span<const ConstFramesView> sequences);
/// @throws InvalidArgument naming the sequence, frame and channel of
///   FindOverflow's value.
void CheckNoOverflow(std::span<const ConstFramesView> sequences);

}  // namespace apprentice::train
