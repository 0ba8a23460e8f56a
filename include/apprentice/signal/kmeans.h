// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// k-means clustering of frames: k-means++ seeding (Arthur & Vassilvitskii
/// 2007) and Lloyd iterations, as sklearn.cluster.KMeans(algorithm="lloyd").
/// It is the shared clustering step behind the vector quantizer (symbols for
/// discrete HMMs) and the k-means start of Gaussian HMM states.
///
/// - Seeding: the first centre is a uniformly drawn point; each next one is
///   drawn with probability proportional to its squared distance to the
///   nearest centre chosen so far ("plain" k-means++, `local_trials` = 1).
///   With `local_trials` = L > 1 it is the greedy variant (sklearn's, which
///   uses L = 2 + floor(ln K)): L candidates are drawn and the one giving the lowest
///   total squared distance is kept (first on ties). All randomness is one
///   std::mt19937_64 seeded with `seed`, turned into doubles from its raw bits
///   (identical on every standard library). When every point coincides with a
///   centre the next centre is drawn uniformly.
/// - Lloyd: assign each point to its nearest centre (squared Euclidean
///   distance, ties -> lowest index), move each centre to the mean of its
///   points. Stops when the assignment no longer changes, or when the summed
///   squared centre shift is <= `tolerance` x the mean per-channel variance of
///   the points (sklearn's tol), or after `max_iterations`. The returned
///   assignment and inertia are always those of the returned centres.
/// - Empty clusters (duplicate points, K close to N): each is moved onto one of
///   the points farthest from their centres (in decreasing distance, ties ->
///   lowest index; the empty clusters in increasing index), which leaves its
///   old cluster, as sklearn relocates them.
/// - Restarts: `restarts` seedings drawn in sequence from the one generator;
///   the run with the lowest inertia is kept (the first on ties).
///
/// Everything runs on one thread: the module is not linked with OpenMP, and a
/// serial loop is bit-identical for any machine load. N*K*D operations per
/// iteration are small for the frame counts of demonstrations.

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"

namespace apprentice::signal {

struct KMeansOptions {
  Eigen::Index clusters = 0;  ///< K >= 1, at most the number of points.
  uint64_t seed = 0;          ///< Seeds the std::mt19937_64 of the k-means++ draws.
  int max_iterations = 300;   ///< Lloyd iterations per restart, >= 1 (sklearn's default).
  /// >= 0, relative to the mean per-channel variance of the points (sklearn's
  /// default 1e-4). 0 = iterate until the assignment is stable.
  double tolerance = 1e-4;
  int restarts = 1;      ///< >= 1 seedings, the best kept (sklearn's n_init).
  int local_trials = 1;  ///< >= 1 candidates per k-means++ draw; 1 = plain k-means++.
};

/// @throws InvalidArgument for clusters < 1, max_iterations < 1, a negative or
///   non-finite tolerance, restarts < 1 or local_trials < 1.
void Validate(const KMeansOptions& options);

struct KMeansResult {
  FrameMatrix centers;              ///< K x D.
  std::vector<int32_t> assignment;  ///< Per point, the index of its nearest centre.
  double inertia = 0.0;             ///< Sigma squared distance of each point to its centre.
  int iterations = 0;               ///< Lloyd iterations run (of the kept restart).
  bool converged = false;           ///< Stopped by the tolerance or a stable assignment.
};

/// Clusters the rows of `points` (N x D, finite) into `options.clusters` groups.
/// @throws InvalidArgument for invalid options, D = 0, a non-finite value
///   (naming its row and column), or K > N.
KMeansResult KMeans(const Eigen::Ref<const FrameMatrix>& points, const KMeansOptions& options);

/// Lloyd iterations from given initial centres (K x D): one run, no seeding;
/// `options.clusters` must be 0 or K, and seed, restarts and local_trials are
/// unused. Equals sklearn KMeans(init=initial_centers, n_init=1, algorithm="lloyd").
/// @throws InvalidArgument as KMeans, and for centres that are not finite or
///   not of D columns.
KMeansResult LloydKMeans(const Eigen::Ref<const FrameMatrix>& points,
                         const Eigen::Ref<const FrameMatrix>& initial_centers,
                         const KMeansOptions& options);

/// The k-means++ seeding alone: K rows of `points`, drawn from `rng` (which is
/// advanced, so successive calls give the successive restarts of KMeans).
/// @throws InvalidArgument as KMeans.
FrameMatrix KMeansPlusPlus(const Eigen::Ref<const FrameMatrix>& points, Eigen::Index clusters,
                           std::mt19937_64& rng, int local_trials = 1);

/// Index of the nearest row of `centers` to `point` (squared Euclidean
/// distance, ties -> lowest index). No allocation; sizes are not checked.
Eigen::Index NearestCenter(const Eigen::Ref<const FrameMatrix>& centers, const double* point);

}  // namespace apprentice::signal
