// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The start models spread over the processes of a distributed run
/// (docs/distributed.md, "What is spread"). Every function here takes the
/// full list of sequences, of which rank r of the communicator needs only
/// the sequences of its chunks (train/sharding.h ShardOf): the others may be
/// empty placeholders (0 frames, the right number of columns), so a rank
/// reads only its own files. Every rank passes the same sequence count and
/// options and gets the same result, which is the one-process result bit for
/// bit: the one-process functions of train/initialize.h and restarts.h take
/// the same per-chunk sums (a null communicator = this process alone).

#include <optional>
#include <span>

#include "apprentice/core/distributed.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "apprentice/train/initialize.h"
#include "apprentice/train/restarts.h"

namespace apprentice::train {

/// KMeansGaussian over the chunks of every rank. Every sum is taken per fixed
/// chunk and the chunks' sums merged in chunk order: a k-means++ draw first
/// picks the chunk from the chunks' D^2 totals (added in chunk order), then
/// the owning rank picks the frame within it and sends it; the Lloyd means
/// are the chunks' sums merged in chunk order. 2 N + K + 1 exchanges
/// for N states and K Lloyd iterations.
/// @throws InvalidArgument as KMeansGaussian, on every rank.
models::GaussianDiagEmission KMeansGaussian(std::span<const ConstFramesView> sequences,
                                            Eigen::Index n, const EmissionInitOptions& options,
                                            Communicator* communicator);

/// UniformSegmentationGaussian from the chunks' sums merged in chunk order.
models::GaussianDiagEmission UniformSegmentationGaussian(std::span<const ConstFramesView> sequences,
                                                         Eigen::Index n,
                                                         const EmissionInitOptions& options,
                                                         Communicator* communicator);

/// FindOverflow over every rank's chunks: the running sum of squares of a
/// channel runs per chunk from the merged totals of the chunks before it.
/// Every rank gets the first overflow in sequence order.
std::optional<Overflow> FindOverflow(std::span<const ConstFramesView> sequences,
                                     Communicator* communicator);
/// @throws InvalidArgument as CheckNoOverflow, on every rank.
void CheckNoOverflow(std::span<const ConstFramesView> sequences, Communicator* communicator);

/// StartModel with its sums over every rank's chunks, for every kind: the
/// Gaussian kinds' starts (k-means++, uniform and jittered segmentations;
/// full covariances start from them), the mixtures' per-state k-means (over
/// the state's frames kept per chunk, each chunk one sequence of
/// KMeansGaussian above) and the symbol kinds' counts (the largest symbol
/// gathered, the counts summed per chunk and merged in chunk order).
template <models::EmissionModel E>
models::Hmm<E> StartModel(std::span<const typename E::Sequence> sequences, Eigen::Index n,
                          const StartOptions& options, int restart, Communicator* communicator);

}  // namespace apprentice::train
