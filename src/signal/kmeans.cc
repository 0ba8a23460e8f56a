// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/kmeans.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::signal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Uniform double in [0, 1) from the engine's raw bits, identical across
// standard libraries (std::uniform_real_distribution is implementation-defined).
// The same construction as train/initialize.cc, so its draws are reproduced.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double Distance2(const double* a, const double* b, Eigen::Index d) {
  double s = 0.0;
  for (Eigen::Index c = 0; c < d; ++c) s += (a[c] - b[c]) * (a[c] - b[c]);
  return s;
}

void CheckFinite(const Eigen::Ref<const FrameMatrix>& m, std::string_view what) {
  if (m.cols() < 1) {
    throw InvalidArgument(fmt::format("k-means {}: expected at least 1 channel, found 0", what));
  }
  for (Eigen::Index t = 0; t < m.rows(); ++t) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (!std::isfinite(m(t, c))) {
        throw InvalidArgument(
            fmt::format("k-means {}: row {} column {}: expected a finite value, found {}", what, t,
                        c, m(t, c)));
      }
    }
  }
}

void CheckCount(Eigen::Index clusters, Eigen::Index points) {
  if (clusters > points) {
    throw InvalidArgument(fmt::format(
        "k-means: {} clusters for {} points, expected at most as many clusters as points", clusters,
        points));
  }
}

// sklearn's _tolerance: tol x the mean over channels of the population variance.
double AbsoluteTolerance(const Eigen::Ref<const FrameMatrix>& x, double tolerance) {
  if (tolerance == 0) return 0.0;
  const Eigen::Index n = x.rows(), d = x.cols();
  double mean_variance = 0.0;
  for (Eigen::Index c = 0; c < d; ++c) {
    double sum = 0.0;
    for (Eigen::Index t = 0; t < n; ++t) sum += x(t, c);
    const double mean = sum / static_cast<double>(n);
    double squares = 0.0;
    for (Eigen::Index t = 0; t < n; ++t) squares += (x(t, c) - mean) * (x(t, c) - mean);
    mean_variance += squares / static_cast<double>(n);
  }
  return mean_variance / static_cast<double>(d) * tolerance;
}

// Draws one k-means++ candidate: a point with probability nearest[f] / total
// (uniformly when every point already coincides with a centre).
Eigen::Index DrawCandidate(const std::vector<double>& nearest, double total, std::mt19937_64& rng) {
  const auto m = static_cast<Eigen::Index>(nearest.size());
  if (!(total > 0.0)) {
    return std::min(m - 1, static_cast<Eigen::Index>(Uniform01(rng) * static_cast<double>(m)));
  }
  double r = Uniform01(rng) * total;
  for (Eigen::Index f = 0; f < m; ++f) {
    r -= nearest[static_cast<size_t>(f)];
    if (r < 0.0) return f;
  }
  return m - 1;  // Round-off left r >= 0 after the last point.
}

// Assigns every point to its nearest centre; returns whether any label changed.
bool Assign(const Eigen::Ref<const FrameMatrix>& x, const FrameMatrix& centers,
            std::vector<int32_t>& labels) {
  bool changed = false;
  for (Eigen::Index f = 0; f < x.rows(); ++f) {
    const auto c = static_cast<int32_t>(NearestCenter(centers, x.row(f).data()));
    auto& label = labels[static_cast<size_t>(f)];
    if (label != c) changed = true;
    label = c;
  }
  return changed;
}

// Lloyd's iterations from `centers` (replaced by the result), as sklearn's
// _kmeans_single_lloyd: each iteration assigns with the current centres and
// moves each centre to the mean of its points; it stops on a stable
// assignment ("strict convergence") or when Sigma||shift||^2 <= the tolerance.
KMeansResult Lloyd(const Eigen::Ref<const FrameMatrix>& x, FrameMatrix centers,
                   const KMeansOptions& options) {
  const Eigen::Index n = x.rows(), d = x.cols(), k = centers.rows();
  const double tolerance = AbsoluteTolerance(x, options.tolerance);
  KMeansResult result;
  result.assignment.assign(static_cast<size_t>(n), -1);
  std::vector<int32_t>& labels = result.assignment;
  FrameMatrix sums(k, d);
  std::vector<Eigen::Index> counts(static_cast<size_t>(k));
  std::vector<double> distance(static_cast<size_t>(n));
  std::vector<Eigen::Index> order(static_cast<size_t>(n));
  for (int it = 0; it < options.max_iterations; ++it) {
    const bool changed = Assign(x, centers, labels);
    sums.setZero();
    std::fill(counts.begin(), counts.end(), 0);
    for (Eigen::Index f = 0; f < n; ++f) {
      const auto c = static_cast<Eigen::Index>(labels[static_cast<size_t>(f)]);
      sums.row(c) += x.row(f);
      ++counts[static_cast<size_t>(c)];
    }
    // Empty clusters: each takes one of the points farthest from their
    // centres (decreasing distance, ties -> lowest index), which leaves its old
    // cluster; a point whose cluster would become empty is skipped (there is
    // always another, since N >= K).
    if (std::find(counts.begin(), counts.end(), 0) != counts.end()) {
      for (Eigen::Index f = 0; f < n; ++f) {
        distance[static_cast<size_t>(f)] =
            Distance2(x.row(f).data(), centers.row(labels[static_cast<size_t>(f)]).data(), d);
      }
      std::iota(order.begin(), order.end(), Eigen::Index{0});
      std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
        return distance[static_cast<size_t>(a)] > distance[static_cast<size_t>(b)];
      });
      size_t next = 0;
      for (Eigen::Index c = 0; c < k; ++c) {
        if (counts[static_cast<size_t>(c)] != 0) continue;
        auto cluster_of = [&](size_t i) {
          return static_cast<size_t>(labels[static_cast<size_t>(order[i])]);
        };
        while (next < order.size() && counts[cluster_of(next)] < 2) ++next;
        APPRENTICE_DEMAND(next < order.size());
        const Eigen::Index f = order[next++];
        const auto old = static_cast<Eigen::Index>(labels[static_cast<size_t>(f)]);
        sums.row(old) -= x.row(f);
        --counts[static_cast<size_t>(old)];
        sums.row(c) = x.row(f);
        counts[static_cast<size_t>(c)] = 1;
      }
    }
    double shift = 0.0;
    for (Eigen::Index c = 0; c < k; ++c) {
      const double count = static_cast<double>(counts[static_cast<size_t>(c)]);
      for (Eigen::Index j = 0; j < d; ++j) {
        const double moved = sums(c, j) / count;
        shift += (moved - centers(c, j)) * (moved - centers(c, j));
        centers(c, j) = moved;
      }
    }
    result.iterations = it + 1;
    if (it > 0 && !changed) {
      result.converged = true;
      break;
    }
    if (shift <= tolerance) {
      result.converged = true;
      break;
    }
  }
  // The assignment (and inertia) of the returned centres.
  Assign(x, centers, labels);
  double inertia = 0.0;
  for (Eigen::Index f = 0; f < n; ++f) {
    inertia += Distance2(x.row(f).data(), centers.row(labels[static_cast<size_t>(f)]).data(), d);
  }
  result.inertia = inertia;
  result.centers = std::move(centers);
  return result;
}

}  // namespace

void Validate(const KMeansOptions& options) {
  if (options.clusters < 1 || options.clusters > std::numeric_limits<int32_t>::max()) {
    throw InvalidArgument(
        fmt::format("k-means clusters: expected a count in [1, 2^31), found {}", options.clusters));
  }
  if (options.max_iterations < 1) {
    throw InvalidArgument(fmt::format("k-means max_iterations: expected at least 1, found {}",
                                      options.max_iterations));
  }
  if (!(std::isfinite(options.tolerance) && options.tolerance >= 0)) {
    throw InvalidArgument(fmt::format("k-means tolerance: expected a finite number ≥ 0, found {}",
                                      options.tolerance));
  }
  if (options.restarts < 1) {
    throw InvalidArgument(
        fmt::format("k-means restarts: expected at least 1, found {}", options.restarts));
  }
  if (options.local_trials < 1) {
    throw InvalidArgument(
        fmt::format("k-means local_trials: expected at least 1, found {}", options.local_trials));
  }
}

Eigen::Index NearestCenter(const Eigen::Ref<const FrameMatrix>& centers, const double* point) {
  const Eigen::Index d = centers.cols();
  Eigen::Index best = 0;
  double best_distance = kInf;
  for (Eigen::Index c = 0; c < centers.rows(); ++c) {
    const double dist = Distance2(point, centers.row(c).data(), d);
    if (dist < best_distance) {
      best_distance = dist;
      best = c;
    }
  }
  return best;
}

FrameMatrix KMeansPlusPlus(const Eigen::Ref<const FrameMatrix>& points, Eigen::Index clusters,
                           std::mt19937_64& rng, int local_trials) {
  Validate(KMeansOptions{.clusters = clusters, .local_trials = local_trials});
  CheckFinite(points, "points");
  const Eigen::Index m = points.rows(), d = points.cols();
  CheckCount(clusters, m);
  // Arthur & Vassilvitskii (2007): the first centre uniformly, each next one
  // with probability proportional to D(x)^2, the squared distance of x to its
  // nearest centre so far.
  FrameMatrix centers(clusters, d);
  const Eigen::Index first =
      std::min(m - 1, static_cast<Eigen::Index>(Uniform01(rng) * static_cast<double>(m)));
  centers.row(0) = points.row(first);
  std::vector<double> nearest(static_cast<size_t>(m), kInf);
  std::vector<double> trial(static_cast<size_t>(m));
  for (Eigen::Index c = 1; c < clusters; ++c) {
    double total = 0.0;
    for (Eigen::Index f = 0; f < m; ++f) {
      auto& near = nearest[static_cast<size_t>(f)];
      near = std::min(near, Distance2(points.row(f).data(), centers.row(c - 1).data(), d));
      total += near;
    }
    Eigen::Index pick = DrawCandidate(nearest, total, rng);
    if (local_trials > 1) {
      // Greedy variant (sklearn's _kmeans_plusplus): of L draws, the candidate
      // that leaves the smallest potential Sigma min(D(x)^2, ||x - candidate||^2).
      double best = kInf;
      for (int l = 0; l < local_trials; ++l) {
        const Eigen::Index candidate = l == 0 ? pick : DrawCandidate(nearest, total, rng);
        double potential = 0.0;
        for (Eigen::Index f = 0; f < m; ++f) {
          potential += std::min(nearest[static_cast<size_t>(f)],
                                Distance2(points.row(f).data(), points.row(candidate).data(), d));
        }
        if (potential < best) {
          best = potential;
          pick = candidate;
        }
      }
    }
    centers.row(c) = points.row(pick);
  }
  return centers;
}

KMeansResult KMeans(const Eigen::Ref<const FrameMatrix>& points, const KMeansOptions& options) {
  Validate(options);
  CheckFinite(points, "points");
  CheckCount(options.clusters, points.rows());
  std::mt19937_64 rng(options.seed);
  KMeansResult best;
  for (int r = 0; r < options.restarts; ++r) {
    FrameMatrix init = KMeansPlusPlus(points, options.clusters, rng, options.local_trials);
    KMeansResult run = Lloyd(points, std::move(init), options);
    if (r == 0 || run.inertia < best.inertia) best = std::move(run);
  }
  return best;
}

KMeansResult LloydKMeans(const Eigen::Ref<const FrameMatrix>& points,
                         const Eigen::Ref<const FrameMatrix>& initial_centers,
                         const KMeansOptions& options) {
  const Eigen::Index k = initial_centers.rows();
  if (options.clusters != 0 && options.clusters != k) {
    throw InvalidArgument(fmt::format(
        "k-means: {} initial centres, expected options.clusters = {} of them (or clusters = 0)", k,
        options.clusters));
  }
  KMeansOptions checked = options;
  checked.clusters = k;
  Validate(checked);
  CheckFinite(points, "points");
  CheckFinite(initial_centers, "initial centres");
  if (initial_centers.cols() != points.cols()) {
    throw InvalidArgument(fmt::format("k-means initial centres: expected {} columns, found {}",
                                      points.cols(), initial_centers.cols()));
  }
  CheckCount(k, points.rows());
  return Lloyd(points, FrameMatrix(initial_centers), checked);
}

}  // namespace apprentice::signal
