// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/kmeans.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "signal_test_util.h"
#include "test_util.h"

namespace apprentice::signal {
namespace {

using testing::kNaN;
using testing::Matches;
using testing::RandomFrames;

// A fixture of tests/data/reference/kmeans/, written by
// tests/reference/make_pca_kmeans_fixtures.py from scikit-learn 1.2.1's
// KMeans(init=<given centres>, n_init=1, algorithm="lloyd").
FrameMatrix Fixture(const std::string& name) { return testing::ReadFixture("../kmeans/" + name); }

double SquaredDistance(const FrameMatrix& x, Eigen::Index t, const FrameMatrix& c, Eigen::Index k) {
  return (x.row(t) - c.row(k)).squaredNorm();
}

// Brute force: the inertia of an assignment, and that every point is at a
// nearest centre.
void ExpectConsistent(const FrameMatrix& x, const KMeansResult& r) {
  ASSERT_EQ(r.assignment.size(), static_cast<size_t>(x.rows()));
  double inertia = 0.0;
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const auto k = static_cast<Eigen::Index>(r.assignment[static_cast<size_t>(t)]);
    ASSERT_GE(k, 0);
    ASSERT_LT(k, r.centers.rows());
    const double d = SquaredDistance(x, t, r.centers, k);
    for (Eigen::Index j = 0; j < r.centers.rows(); ++j) {
      EXPECT_LE(d, SquaredDistance(x, t, r.centers, j) + 1e-12) << "point " << t;
    }
    inertia += d;
  }
  EXPECT_NEAR(r.inertia, inertia, 1e-10 * std::max(1.0, inertia));
}

void ExpectMatchesSklearn(const std::string& input, const std::string& prefix,
                          const KMeansOptions& options, bool converged) {
  const FrameMatrix x = Fixture(input + "_input.csv");
  const FrameMatrix init = Fixture(input + "_init.csv");
  const KMeansResult r = LloydKMeans(x, init, options);
  EXPECT_TRUE(Matches(r.centers, Fixture(prefix + "_centers.csv"))) << prefix;
  const FrameMatrix labels = Fixture(prefix + "_labels.csv");
  ASSERT_EQ(r.assignment.size(), static_cast<size_t>(labels.rows()));
  for (Eigen::Index t = 0; t < labels.rows(); ++t) {
    EXPECT_EQ(r.assignment[static_cast<size_t>(t)], static_cast<int32_t>(labels(t, 0)))
        << prefix << " point " << t;
  }
  const FrameMatrix stats = Fixture(prefix + "_stats.csv");
  EXPECT_NEAR(r.inertia, stats(0, 0), 1e-10 * stats(0, 0)) << prefix;
  EXPECT_EQ(r.iterations, static_cast<int>(stats(0, 1))) << prefix;
  EXPECT_EQ(r.converged, converged) << prefix;
  ExpectConsistent(x, r);
}

TEST(KMeans, LloydMatchesSklearnFromGivenCentres) {
  ExpectMatchesSklearn("blobs", "blobs", {}, true);
  ExpectMatchesSklearn("mix", "mix", {}, true);
  ExpectMatchesSklearn("mix", "mix_tol0.0", {.tolerance = 0.0}, true);
  // Stopped by the iteration limit: the assignment and inertia are still
  // those of the returned centres (sklearn's final E-step).
  ExpectMatchesSklearn("mix", "mix_max_iter3", {.max_iterations = 3}, false);
}

// train/initialize.cc's KMeansGaussian clustering, written out as it is there
// (plain k-means++ from Uniform01 draws, a fixed number of Lloyd updates, then
// a final assignment), as the reference that signal::KMeans reproduces with
// tolerance 0 and max_iterations = its kmeans_iterations.
struct Reference {
  FrameMatrix centers;
  std::vector<int32_t> assign;
};
Reference InitializeCcKMeans(const FrameMatrix& x, Eigen::Index n, uint64_t seed, int iterations) {
  auto uniform = [](std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; };
  const Eigen::Index m = x.rows(), dims = x.cols();
  std::mt19937_64 rng(seed);
  Reference r{FrameMatrix(n, dims), std::vector<int32_t>(static_cast<size_t>(m), 0)};
  std::vector<double> nearest(static_cast<size_t>(m), std::numeric_limits<double>::infinity());
  r.centers.row(0) = x.row(static_cast<Eigen::Index>(uniform(rng) * static_cast<double>(m)));
  for (Eigen::Index c = 1; c < n; ++c) {
    double total = 0.0;
    for (Eigen::Index f = 0; f < m; ++f) {
      auto& near = nearest[static_cast<size_t>(f)];
      near = std::min(near, (x.row(f) - r.centers.row(c - 1)).squaredNorm());
      total += near;
    }
    Eigen::Index pick = m - 1;
    double u = uniform(rng) * total;
    for (Eigen::Index f = 0; f < m; ++f) {
      u -= nearest[static_cast<size_t>(f)];
      if (u < 0.0) {
        pick = f;
        break;
      }
    }
    r.centers.row(c) = x.row(pick);
  }
  for (int it = 0; it <= iterations; ++it) {
    for (Eigen::Index f = 0; f < m; ++f) {
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index c = 0; c < n; ++c) {
        const double d = (x.row(f) - r.centers.row(c)).squaredNorm();
        if (d < best) {
          best = d;
          r.assign[static_cast<size_t>(f)] = static_cast<int32_t>(c);
        }
      }
    }
    if (it == iterations) break;
    FrameMatrix sum = FrameMatrix::Zero(n, dims);
    Eigen::VectorXd count = Eigen::VectorXd::Zero(n);
    for (Eigen::Index f = 0; f < m; ++f) {
      sum.row(r.assign[static_cast<size_t>(f)]) += x.row(f);
      count(r.assign[static_cast<size_t>(f)]) += 1.0;
    }
    for (Eigen::Index c = 0; c < n; ++c) {
      if (count(c) > 0.0) r.centers.row(c) = sum.row(c) / count(c);
    }
  }
  return r;
}

TEST(KMeans, ReproducesTheInitializeCcClustering) {
  for (uint64_t seed : {0u, 1u, 7u, 12345u}) {
    const FrameMatrix x = RandomFrames(200, 3, static_cast<unsigned>(seed) + 100);
    const Reference ref = InitializeCcKMeans(x, 4, seed, 20);
    const KMeansResult r =
        KMeans(x, {.clusters = 4, .seed = seed, .max_iterations = 20, .tolerance = 0.0});
    EXPECT_TRUE(Matches(r.centers, ref.centers, 1e-12)) << "seed " << seed;
    EXPECT_EQ(r.assignment, ref.assign) << "seed " << seed;
  }
}

TEST(KMeans, PlusPlusIsDeterministicForASeed) {
  const FrameMatrix x = RandomFrames(150, 2, 9);
  for (int trials : {1, 3}) {
    const KMeansOptions options{.clusters = 5, .seed = 42, .restarts = 3, .local_trials = trials};
    const KMeansResult a = KMeans(x, options);
    const KMeansResult b = KMeans(x, options);
    EXPECT_EQ(a.centers, b.centers);
    EXPECT_EQ(a.assignment, b.assignment);
    EXPECT_EQ(a.inertia, b.inertia);
    EXPECT_EQ(a.iterations, b.iterations);
    ExpectConsistent(x, a);
  }
  // The seeding picks rows of the data, distinct here (no two rows coincide).
  std::mt19937_64 rng(3);
  const FrameMatrix c = KMeansPlusPlus(x, 5, rng);
  for (Eigen::Index k = 0; k < 5; ++k) {
    Eigen::Index matches = 0;
    for (Eigen::Index t = 0; t < x.rows(); ++t) matches += x.row(t) == c.row(k) ? 1 : 0;
    EXPECT_EQ(matches, 1) << "centre " << k;
    for (Eigen::Index j = 0; j < k; ++j) EXPECT_NE(c.row(j), c.row(k));
  }
}

TEST(KMeans, RestartsKeepTheLowestInertia) {
  const FrameMatrix x = RandomFrames(120, 2, 21);
  const KMeansOptions options{.clusters = 6, .seed = 5, .restarts = 4};
  const KMeansResult best = KMeans(x, options);
  // The same restarts by hand: successive seedings from one generator.
  std::mt19937_64 rng(5);
  double lowest = std::numeric_limits<double>::infinity();
  FrameMatrix lowest_centers;
  for (int r = 0; r < 4; ++r) {
    const KMeansResult run = LloydKMeans(x, KMeansPlusPlus(x, 6, rng), options);
    if (run.inertia < lowest) {
      lowest = run.inertia;
      lowest_centers = run.centers;
    }
  }
  EXPECT_EQ(best.inertia, lowest);
  EXPECT_EQ(best.centers, lowest_centers);
}

TEST(KMeans, RecoversWellSeparatedBlobs) {
  const FrameMatrix x = Fixture("blobs_input.csv");
  const FrameMatrix truth = (FrameMatrix(3, 2) << 0.0, 0.0, 10.0, 2.0, 4.0, 9.0).finished();
  for (uint64_t seed = 0; seed < 8; ++seed) {
    const KMeansResult r = KMeans(x, {.clusters = 3, .seed = seed, .restarts = 3});
    EXPECT_TRUE(r.converged);
    // Each true centre has one fitted centre within 0.4 (50 points of sigma 0.8).
    std::vector<int> used(3, 0);
    for (Eigen::Index k = 0; k < 3; ++k) {
      Eigen::Index nearest = 0;
      const double d2 =
          (r.centers.rowwise() - truth.row(k)).rowwise().squaredNorm().minCoeff(&nearest);
      EXPECT_LT(std::sqrt(d2), 0.4) << "seed " << seed << " blob " << k;
      ++used[static_cast<size_t>(nearest)];
    }
    EXPECT_EQ(used, std::vector<int>({1, 1, 1})) << "seed " << seed;
    ExpectConsistent(x, r);
  }
}

TEST(KMeans, OneClusterIsTheMean) {
  const FrameMatrix x = RandomFrames(30, 3, 4);
  const KMeansResult r = KMeans(x, {.clusters = 1});
  EXPECT_TRUE(Matches(r.centers, x.colwise().mean(), 1e-14));
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 2);  // The second assignment equals the first.
  EXPECT_NEAR(r.inertia, (x.rowwise() - x.colwise().mean()).squaredNorm(), 1e-12);
}

TEST(KMeans, AsManyClustersAsPoints) {
  const FrameMatrix x = RandomFrames(7, 2, 6);
  const KMeansResult r = KMeans(x, {.clusters = 7, .seed = 3});
  EXPECT_EQ(r.inertia, 0.0);
  std::vector<int> hits(7, 0);
  for (Eigen::Index t = 0; t < 7; ++t) {
    EXPECT_EQ(r.centers.row(r.assignment[static_cast<size_t>(t)]), x.row(t));
    ++hits[static_cast<size_t>(r.assignment[static_cast<size_t>(t)])];
  }
  EXPECT_EQ(hits, std::vector<int>(7, 1));
}

TEST(KMeans, EmptyClusterMovesToTheFarthestPoint) {
  // Worked by hand (sklearn's relocation rule): from centres 1 and 100, every
  // point joins centre 0; centre 1 is empty and takes the farthest point 10,
  // which leaves cluster 0 -> centres mean(0, 1, 2) = 1 and 10, inertia 2.
  const FrameMatrix x = (FrameMatrix(4, 1) << 0.0, 1.0, 2.0, 10.0).finished();
  const FrameMatrix init = (FrameMatrix(2, 1) << 1.0, 100.0).finished();
  const KMeansResult r = LloydKMeans(x, init, {});
  EXPECT_EQ(r.centers, (FrameMatrix(2, 1) << 1.0, 10.0).finished());
  EXPECT_EQ(r.assignment, std::vector<int32_t>({0, 0, 0, 1}));
  EXPECT_EQ(r.inertia, 2.0);
  EXPECT_TRUE(r.converged);
}

TEST(KMeans, DuplicatePoints) {
  // Two distinct points, each repeated: the third cluster can only duplicate one.
  FrameMatrix x(10, 2);
  for (Eigen::Index t = 0; t < 10; ++t) {
    const bool even = t % 2 == 0;
    x(t, 0) = even ? 1.0 : -3.0;
    x(t, 1) = even ? 1.0 : 2.0;
  }
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const KMeansResult r = KMeans(x, {.clusters = 3, .seed = seed});
    EXPECT_EQ(r.inertia, 0.0) << "seed " << seed;
    ExpectConsistent(x, r);
    for (Eigen::Index k = 0; k < 3; ++k) {
      EXPECT_TRUE(r.centers.row(k) == x.row(0) || r.centers.row(k) == x.row(1));
    }
  }
  // All points identical: every centre is that point.
  const FrameMatrix same = FrameMatrix::Constant(5, 3, 0.25);
  const KMeansResult r = KMeans(same, {.clusters = 4, .restarts = 2});
  EXPECT_EQ(r.centers, FrameMatrix::Constant(4, 3, 0.25));
  EXPECT_EQ(r.inertia, 0.0);
  EXPECT_TRUE(r.converged);
}

TEST(KMeans, RejectsInvalidInput) {
  const FrameMatrix x = RandomFrames(5, 2, 1);
  APPRENTICE_EXPECT_THROW_WITH(KMeans(x, {.clusters = 6}), InvalidArgument,
                               "k-means: 6 clusters for 5 points, expected at most as many");
  APPRENTICE_EXPECT_THROW_WITH(KMeans(x, {}), InvalidArgument,
                               "k-means clusters: expected a count in [1, 2^31), found 0");
  APPRENTICE_EXPECT_THROW_WITH(KMeans(x, {.clusters = 2, .max_iterations = 0}), InvalidArgument,
                               "max_iterations: expected at least 1, found 0");
  APPRENTICE_EXPECT_THROW_WITH(KMeans(x, {.clusters = 2, .tolerance = -1}), InvalidArgument,
                               "tolerance: expected a finite number ≥ 0, found -1");
  APPRENTICE_EXPECT_THROW_WITH(KMeans(x, {.clusters = 2, .restarts = 0}), InvalidArgument,
                               "restarts: expected at least 1, found 0");
  APPRENTICE_EXPECT_THROW_WITH(KMeans(x, {.clusters = 2, .local_trials = 0}), InvalidArgument,
                               "local_trials: expected at least 1, found 0");
  FrameMatrix bad = x;
  bad(3, 1) = kNaN;
  APPRENTICE_EXPECT_THROW_WITH(
      KMeans(bad, {.clusters = 2}), InvalidArgument,
      "k-means points: row 3 column 1: expected a finite value, found nan");
  APPRENTICE_EXPECT_THROW_WITH(KMeans(FrameMatrix(4, 0), {.clusters = 1}), InvalidArgument,
                               "expected at least 1 channel");
  APPRENTICE_EXPECT_THROW_WITH(LloydKMeans(x, RandomFrames(2, 3, 1), {}), InvalidArgument,
                               "initial centres: expected 2 columns, found 3");
  APPRENTICE_EXPECT_THROW_WITH(LloydKMeans(x, RandomFrames(2, 2, 1), {.clusters = 3}),
                               InvalidArgument, "2 initial centres, expected options.clusters = 3");
  APPRENTICE_EXPECT_THROW_WITH(LloydKMeans(x, RandomFrames(6, 2, 1), {}), InvalidArgument,
                               "6 clusters for 5 points");
  std::mt19937_64 rng(1);
  APPRENTICE_EXPECT_THROW_WITH(KMeansPlusPlus(x, 0, rng), InvalidArgument, "clusters");
}

TEST(KMeans, NearestCenterBreaksTiesTowardsTheLowestIndex) {
  const FrameMatrix c = (FrameMatrix(3, 1) << 2.0, 0.0, 2.0).finished();
  const double p = 1.0;  // Equidistant from all three.
  EXPECT_EQ(NearestCenter(c, &p), 0);
  const double q = 1.5;
  EXPECT_EQ(NearestCenter(c, &q), 0);
  const double r = 0.5;
  EXPECT_EQ(NearestCenter(c, &r), 1);
}

}  // namespace
}  // namespace apprentice::signal
