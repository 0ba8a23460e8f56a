// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/pca.h"

#include <gtest/gtest.h>

#include <cmath>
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

// A fixture of tests/data/reference/pca/, written by
// tests/reference/make_pca_kmeans_fixtures.py from scikit-learn 1.2.1's
// PCA(svd_solver="full"), with the sign rule of pca.h applied to components_
// and transform().
FrameMatrix Fixture(const std::string& name) { return testing::ReadFixture("../pca/" + name); }

FrameMatrix AsRows(const Eigen::MatrixXd& m) { return m; }
FrameMatrix AsColumn(const Eigen::VectorXd& v) { return v; }

// Checks a fitted PCA against the fixtures `<prefix>_*.csv`, and its
// transform and inverse of `<set>_new.csv`.
void ExpectMatchesSklearn(const Pca& pca, const std::string& set, const std::string& prefix) {
  EXPECT_TRUE(Matches(AsColumn(pca.mean), Fixture(prefix + "_mean.csv"))) << prefix;
  EXPECT_TRUE(Matches(AsRows(pca.components), Fixture(prefix + "_components.csv"))) << prefix;
  EXPECT_TRUE(
      Matches(AsColumn(pca.explained_variance), Fixture(prefix + "_explained_variance.csv")))
      << prefix;
  EXPECT_TRUE(Matches(AsColumn(pca.explained_variance_ratio), Fixture(prefix + "_ratio.csv")))
      << prefix;
  const FrameMatrix fresh = Fixture(set + "_new.csv");
  const FrameMatrix scores = Project(pca, fresh);
  EXPECT_TRUE(Matches(scores, Fixture(prefix + "_transform.csv"))) << prefix;
  EXPECT_TRUE(Matches(Reproject(pca, scores), Fixture(prefix + "_inverse.csv"))) << prefix;
}

std::vector<TimeSeries> Split(const FrameMatrix& x, const std::vector<Eigen::Index>& lengths) {
  std::vector<TimeSeries> out;
  Eigen::Index begin = 0;
  for (Eigen::Index n : lengths) {
    std::vector<Channel> channels;
    for (Eigen::Index c = 0; c < x.cols(); ++c) channels.push_back({"c" + std::to_string(c), ""});
    out.push_back(TimeSeries::WithRate(x.middleRows(begin, n), channels, 10.0));
    begin += n;
  }
  EXPECT_EQ(begin, x.rows());
  return out;
}

TEST(Pca, MatchesSklearnForVarianceFractions) {
  const FrameMatrix x = Fixture("five_input.csv");
  const FrameMatrix n_components = Fixture("five_n_components.csv");
  const Pca p80 = FitPca(x, {.variance_fraction = 0.8});
  EXPECT_EQ(p80.num_components(), static_cast<Eigen::Index>(n_components(0, 0)));
  ExpectMatchesSklearn(p80, "five", "five_0.8");
  const Pca p95 = FitPca(x, {.variance_fraction = 0.95});
  EXPECT_EQ(p95.num_components(), static_cast<Eigen::Index>(n_components(0, 1)));
  ExpectMatchesSklearn(p95, "five", "five_0.95");
  // Fraction 1 keeps min(N, D) components: sklearn's n_components=None.
  const Pca all = FitPca(x, {.variance_fraction = 1.0});
  EXPECT_EQ(all.num_components(), 5);
  ExpectMatchesSklearn(all, "five", "five_None");
  EXPECT_NEAR(all.explained_variance_ratio.sum(), 1.0, 1e-12);
}

TEST(Pca, MatchesSklearnWhitened) {
  const Pca p = FitPca(Fixture("five_input.csv"), {.variance_fraction = 0.95, .whiten = true});
  EXPECT_TRUE(p.whiten);
  ExpectMatchesSklearn(p, "five", "five_0.95_whiten");
  // Whitened training scores have unit variance (ddof = 1) per component.
  const FrameMatrix s = Project(p, Fixture("five_input.csv"));
  for (Eigen::Index i = 0; i < s.cols(); ++i) {
    const double mean = s.col(i).mean();
    const double var = (s.col(i).array() - mean).square().sum() / static_cast<double>(s.rows() - 1);
    EXPECT_NEAR(mean, 0.0, 1e-12);
    EXPECT_NEAR(var, 1.0, 1e-12);
  }
}

TEST(Pca, FixedComponentCountOverridesFraction) {
  const Pca p = FitPca(Fixture("five_input.csv"), {.variance_fraction = 0.8, .components = 5});
  ExpectMatchesSklearn(p, "five", "five_None");
}

TEST(Pca, FewerFramesThanChannels) {
  // 5 frames of 8 channels: rank 4 after centring; at most min(N, D) = 5 components.
  const FrameMatrix x = Fixture("few_input.csv");
  ExpectMatchesSklearn(FitPca(x, {.variance_fraction = 0.95}), "few", "few_0.95");
  ExpectMatchesSklearn(FitPca(x, {.components = 4}), "few", "few_4");
  // The fifth eigenvalue is exactly zero (rank 4), not round-off.
  const Pca all = FitPca(x, {.variance_fraction = 1.0});
  EXPECT_EQ(all.num_components(), 5);
  EXPECT_EQ(all.explained_variance(4), 0.0);
  EXPECT_EQ(all.explained_variance_ratio(4), 0.0);
  APPRENTICE_EXPECT_THROW_WITH(
      FitPca(x, {.components = 6}), InvalidArgument,
      "6 components requested, expected at most min(frames, channels) = 5");
}

TEST(Pca, OneChannel) {
  const FrameMatrix x = Fixture("one_input.csv");
  const Pca p = FitPca(x);
  ASSERT_EQ(p.num_components(), 1);
  EXPECT_EQ(p.components(0, 0), 1.0);
  EXPECT_EQ(p.explained_variance_ratio(0), 1.0);
  ExpectMatchesSklearn(p, "one", "one_0.8");
  ExpectMatchesSklearn(FitPca(x, {.whiten = true}), "one", "one_0.8_whiten");
}

TEST(Pca, SequencesAndMergeEqualOneMatrix) {
  const FrameMatrix x = Fixture("five_input.csv");
  // Uneven pieces, a one-frame piece and an empty one: the pairwise update is exact.
  const std::vector<TimeSeries> pieces = Split(x, {100, 1, 0, 139});
  const Pca p = FitPca(pieces, {.variance_fraction = 0.95});
  ExpectMatchesSklearn(p, "five", "five_0.95");

  PcaFitter a(5), b(5);
  a.Add(pieces[0].frames());
  a.Add(pieces[1].frames());
  b.Add(pieces[2].frames());
  b.Add(pieces[3].frames());
  a.Merge(b);
  EXPECT_EQ(a.num_frames(), 240);
  EXPECT_EQ(a.num_sequences(), 4);
  ExpectMatchesSklearn(a.Finish({.variance_fraction = 0.95}), "five", "five_0.95");

  // Deterministic: the same order gives bit-identical results.
  const Pca again = FitPca(pieces, {.variance_fraction = 0.95});
  EXPECT_EQ(again.components, p.components);
  EXPECT_EQ(again.explained_variance, p.explained_variance);
  EXPECT_EQ(again.mean, p.mean);
}

TEST(Pca, CovarianceIsStableUnderLargeOffsets) {
  // E[x^2] - mean^2 would lose every digit at an offset of 1e8 (x^2 ~ 1e16);
  // the centred two-pass plus Chan's update keeps the covariance. Reference:
  // the same data without the offset.
  const FrameMatrix x = RandomFrames(300, 3, 11);
  FrameMatrix shifted = x;
  shifted.array() += 1e8;
  const std::vector<TimeSeries> pieces = Split(shifted, {120, 180});
  PcaFitter near(3), far(3);
  near.Add(x);
  for (const auto& s : pieces) far.Add(s.frames());
  EXPECT_TRUE(Matches(far.Covariance(), near.Covariance(), 1e-7));
  EXPECT_NEAR(far.mean()(0) - 1e8, near.mean()(0), 1e-7);
}

TEST(Pca, ConstantDataKeepsOneZeroComponent) {
  FrameMatrix x(6, 3);
  for (Eigen::Index t = 0; t < 6; ++t) {
    x(t, 0) = 0.1;
    x(t, 1) = -7.3;
    x(t, 2) = 2.0;
  }
  for (bool whiten : {false, true}) {
    const Pca p = FitPca(x, {.variance_fraction = 0.8, .whiten = whiten});
    ASSERT_EQ(p.num_components(), 1);
    EXPECT_EQ(p.explained_variance(0), 0.0);
    EXPECT_EQ(p.explained_variance_ratio(0), 0.0);
    const FrameMatrix s = Project(p, x);
    EXPECT_TRUE(s.allFinite());
    EXPECT_TRUE(Matches(s, FrameMatrix::Zero(6, 1), 1e-15));
    EXPECT_TRUE(Matches(Reproject(p, s), x, 1e-15));
  }
  // A requested count is kept as asked.
  EXPECT_EQ(FitPca(x, {.components = 3}).num_components(), 3);
}

TEST(Pca, ComponentsAreOrthonormalWithSignRule) {
  const Pca p = FitPca(RandomFrames(50, 6, 3), {.variance_fraction = 1.0});
  const Eigen::MatrixXd gram = p.components * p.components.transpose();
  EXPECT_TRUE(Matches(gram, Eigen::MatrixXd::Identity(6, 6), 1e-12));
  for (Eigen::Index i = 0; i < p.num_components(); ++i) {
    Eigen::Index arg = 0;
    p.components.row(i).cwiseAbs().maxCoeff(&arg);
    EXPECT_GT(p.components(i, arg), 0.0) << "component " << i;
    if (i > 0) {
      EXPECT_LE(p.explained_variance(i), p.explained_variance(i - 1));
    }
  }
}

TEST(Pca, StreamingIsBitIdenticalToBatch) {
  const FrameMatrix x = Fixture("five_input.csv");
  for (bool whiten : {false, true}) {
    const Pca p = FitPca(x, {.variance_fraction = 0.95, .whiten = whiten});
    const FrameMatrix scores = Project(p, x);
    const FrameMatrix back = Reproject(p, scores);
    std::vector<double> s(2), f(5);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      Project(p, std::span<const double>(x.row(t).data(), 5), s);
      for (Eigen::Index i = 0; i < 2; ++i) ASSERT_EQ(s[static_cast<size_t>(i)], scores(t, i));
      Reproject(p, s, f);
      for (Eigen::Index c = 0; c < 5; ++c) ASSERT_EQ(f[static_cast<size_t>(c)], back(t, c));
    }
    APPRENTICE_EXPECT_THROW_WITH(Project(p, std::span<const double>(f.data(), 4), s),
                                 InvalidArgument,
                                 "PCA projection input: expected 5 values, found 4");
    APPRENTICE_EXPECT_THROW_WITH(Reproject(p, s, std::span<double>(f.data(), 3)), InvalidArgument,
                                 "PCA reprojection output: expected 5 values, found 3");
  }
}

TEST(Pca, ReprojectionOfAllComponentsIsTheIdentity) {
  const FrameMatrix x = RandomFrames(40, 4, 5);
  const Pca p = FitPca(x, {.variance_fraction = 1.0, .whiten = true});
  EXPECT_TRUE(Matches(Reproject(p, Project(p, x)), x, 1e-12));
}

TEST(Pca, NanFramesGiveNanScores) {
  const Pca p = FitPca(Fixture("five_input.csv"), {.variance_fraction = 0.95});
  FrameMatrix x = Fixture("five_new.csv");
  x(2, 3) = kNaN;
  const FrameMatrix s = Project(p, x);
  EXPECT_TRUE(std::isnan(s(2, 0)) && std::isnan(s(2, 1)));
  EXPECT_TRUE(s.row(1).allFinite());
}

TEST(Pca, ProjectsSeriesWithNamedChannels) {
  const FrameMatrix x = Fixture("five_input.csv");
  const std::vector<TimeSeries> series = Split(x, {240});
  const Pca p = FitPca(series, {.variance_fraction = 0.95});
  const TimeSeries s = Project(p, series[0], "hand_pc");
  ASSERT_EQ(s.num_channels(), 2);
  EXPECT_EQ(s.channels()[0].name, "hand_pc0");
  EXPECT_EQ(s.channels()[1].name, "hand_pc1");
  EXPECT_EQ(s.rate_hz(), series[0].rate_hz());
  EXPECT_EQ(s.frames(), Project(p, x));
}

TEST(Pca, RejectsIncompleteFramesNamingTheSequence) {
  FrameMatrix x = RandomFrames(10, 3, 1);
  x(7, 2) = kNaN;
  PcaFitter fitter(3);
  fitter.Add(RandomFrames(4, 3, 2));
  APPRENTICE_EXPECT_THROW_WITH(fitter.Add(x), InvalidArgument,
                               "PCA fit: sequence 1 frame 7 channel 2: expected a finite value");
  APPRENTICE_EXPECT_THROW_WITH(fitter.Add(x, "demo_04"), InvalidArgument,
                               "PCA fit: demo_04 frame 7 channel 2");
  x(7, 2) = std::numeric_limits<double>::infinity();
  APPRENTICE_EXPECT_THROW_WITH(fitter.Add(x), InvalidArgument, "found inf");
  EXPECT_EQ(fitter.num_sequences(), 1);  // Refused sequences are not counted.
  APPRENTICE_EXPECT_THROW_WITH(fitter.Add(RandomFrames(3, 2, 1)), InvalidArgument,
                               "PCA fit: sequence 1 has 2 channels, expected 3");
}

TEST(Pca, RejectsInvalidArguments) {
  APPRENTICE_EXPECT_THROW_WITH(PcaFitter(0), InvalidArgument, "expected at least 1 channel");
  PcaFitter one(2);
  one.Add(RandomFrames(1, 2, 1));
  APPRENTICE_EXPECT_THROW_WITH(one.Finish(), InvalidArgument,
                               "expected at least 2 frames (the covariance divides by N − 1), "
                               "found 1");
  const FrameMatrix x = RandomFrames(20, 3, 1);
  APPRENTICE_EXPECT_THROW_WITH(FitPca(x, {.variance_fraction = 0.0}), InvalidArgument,
                               "PCA variance fraction: expected a number in (0, 1], found 0");
  APPRENTICE_EXPECT_THROW_WITH(FitPca(x, {.variance_fraction = 1.5}), InvalidArgument, "found 1.5");
  APPRENTICE_EXPECT_THROW_WITH(FitPca(x, {.components = -1}), InvalidArgument,
                               "PCA components: expected ≥ 0");
  APPRENTICE_EXPECT_THROW_WITH(FitPca(std::span<const TimeSeries>()), InvalidArgument,
                               "expected at least one training sequence");
  std::vector<TimeSeries> mixed = Split(x, {20});
  mixed.push_back(TimeSeries::WithRate(RandomFrames(5, 2, 1), {{"a", ""}, {"b", ""}}, 1.0));
  APPRENTICE_EXPECT_THROW_WITH(FitPca(mixed), InvalidArgument,
                               "PCA fit: sequence 1 has 2 channels, expected 3 (as sequence 0)");
  PcaFitter other(2);
  PcaFitter three(3);
  APPRENTICE_EXPECT_THROW_WITH(three.Merge(other), InvalidArgument, "cannot merge 2 channels");
  const Pca p = FitPca(x);
  APPRENTICE_EXPECT_THROW_WITH(Project(p, RandomFrames(2, 4, 1)), InvalidArgument,
                               "PCA projection: expected 3 channels, found 4");
  APPRENTICE_EXPECT_THROW_WITH(Reproject(p, RandomFrames(2, p.num_components() + 1, 1)),
                               InvalidArgument, "PCA reprojection: expected");
}

TEST(Pca, ValidateNamesTheProblem) {
  const Pca good = FitPca(RandomFrames(30, 3, 4), {.variance_fraction = 1.0});
  Validate(good);
  Pca p = good;
  p.components(1, 0) += 0.1;
  APPRENTICE_EXPECT_THROW_WITH(Validate(p), InvalidArgument, "PCA components 1:");
  p = good;
  p.explained_variance(2) = p.explained_variance(0) * 2;
  APPRENTICE_EXPECT_THROW_WITH(Validate(p), InvalidArgument,
                               "PCA explained_variance 2: expected at most the previous");
  p = good;
  p.explained_variance_ratio(0) = 1.2;
  APPRENTICE_EXPECT_THROW_WITH(Validate(p), InvalidArgument,
                               "PCA explained_variance_ratio 0: expected a number in [0, 1]");
  p = good;
  p.mean(1) = kNaN;
  APPRENTICE_EXPECT_THROW_WITH(Validate(p), InvalidArgument, "PCA mean 1: expected a finite");
  p = good;
  p.explained_variance.resize(2);
  APPRENTICE_EXPECT_THROW_WITH(Validate(p), InvalidArgument,
                               "PCA explained_variance: expected 3 values");
  p = Pca{};
  APPRENTICE_EXPECT_THROW_WITH(Validate(p), InvalidArgument, "expected at least 1 channel");
}

}  // namespace
}  // namespace apprentice::signal
