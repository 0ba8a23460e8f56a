// SPDX-License-Identifier: Apache-2.0
// Tests of generate/retrieval (seed 002 section 3.4): keypoint times of
// hand-written paths, the ends, exact retrieval of a piecewise-linear
// trajectory from its keypoints, the HMM overload, and invalid input.

#include "apprentice/generate/retrieval.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "apprentice/core/error.h"
#include "test_util.h"

namespace apprentice::generate {
namespace {

Eigen::MatrixXd Means() {
  Eigen::MatrixXd m(3, 2);
  m << 0, 10, 4, -2, 1, 7;
  return m;
}

TEST(ExtractKeypoints, OnePerStayAtItsMiddleWithAnchoredOrHeldEnds) {
  // Stays: state 0 on frames 0-2, 1 on 3-4, 2 on 5-8, 1 on 9 (T = 10).
  const std::vector<int32_t> path = {0, 0, 0, 1, 1, 2, 2, 2, 2, 1};
  const Keypoints a = ExtractKeypoints(path, Means());
  EXPECT_EQ(a.frames, (std::vector<double>{0, 1, 3.5, 6.5, 9}));
  EXPECT_EQ(a.states, (std::vector<int32_t>{0, 0, 1, 2, 1}));
  ASSERT_EQ(a.times.size(), 5u);
  for (size_t k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(a.times[k], a.frames[k] / 9.0) << k;
  EXPECT_EQ(a.times.front(), 0.0);
  EXPECT_EQ(a.times.back(), 1.0);
  ASSERT_EQ(a.values.rows(), 5);
  for (Eigen::Index k = 0; k < 5; ++k) {
    EXPECT_EQ(a.values.row(k), Means().row(a.states[static_cast<size_t>(k)])) << k;
  }
  // Held ends: the stays' keypoints only (the last one is on frame T - 1 already).
  const Keypoints h = ExtractKeypoints(path, Means(), KeypointEnds::kHold);
  EXPECT_EQ(h.frames, (std::vector<double>{1, 3.5, 6.5, 9}));
  EXPECT_EQ(h.states, (std::vector<int32_t>{0, 1, 2, 1}));
  // A single stay: one keypoint, plus both anchors when anchored.
  const std::vector<int32_t> one = {2, 2, 2, 2};
  EXPECT_EQ(ExtractKeypoints(one, Means()).frames, (std::vector<double>{0, 1.5, 3}));
  EXPECT_EQ(ExtractKeypoints(one, Means(), KeypointEnds::kHold).frames, (std::vector<double>{1.5}));
  const std::vector<int32_t> single_frame = {1};
  const Keypoints s = ExtractKeypoints(single_frame, Means());
  EXPECT_EQ(s.frames, (std::vector<double>{0}));
  EXPECT_EQ(s.times, (std::vector<double>{0}));
}

TEST(RetrieveTrajectory, LinearGivesAPiecewiseLinearTrajectoryBackAtTheFrames) {
  // Stays of odd lengths put the keypoints on frames 0, 3, 7, 13 and 18.
  std::vector<int32_t> path;
  const std::vector<std::pair<int32_t, int>> stays = {{0, 1}, {1, 5}, {2, 3}, {3, 9}, {4, 1}};
  for (auto [state, length] : stays) path.insert(path.end(), static_cast<size_t>(length), state);
  ASSERT_EQ(path.size(), 19u);
  Eigen::MatrixXd means(5, 2);
  means << 0, 1, 3, -1, -2, 0.5, 5, 5, 1, 2;
  const std::vector<double> knots = {0, 3, 7, 13, 18};
  // The trajectory: straight lines between (knots[k], means[k]).
  auto g = [&](double t, Eigen::Index c) {
    size_t k = 0;
    while (k + 2 < knots.size() && knots[k + 1] <= t) ++k;
    const double f = (t - knots[k]) / (knots[k + 1] - knots[k]);
    return means(static_cast<Eigen::Index>(k), c) +
           f * (means(static_cast<Eigen::Index>(k + 1), c) -
                means(static_cast<Eigen::Index>(k), c));
  };
  const Retrieval r = RetrieveTrajectory(path, means, {.method = signal::Interpolation::kLinear});
  EXPECT_EQ(r.keypoints.frames, knots);
  ASSERT_EQ(r.series.rows(), 19);
  for (Eigen::Index t = 0; t < 19; ++t) {
    EXPECT_DOUBLE_EQ(r.times[static_cast<size_t>(t)], t / 18.0);
    for (Eigen::Index c = 0; c < 2; ++c) {
      EXPECT_NEAR(r.series(t, c), g(static_cast<double>(t), c), 1e-12) << t << " " << c;
    }
  }
  // Every method passes through the keypoints exactly.
  const Retrieval cubic = RetrieveTrajectory(path, means);
  for (size_t k = 0; k < knots.size(); ++k) {
    EXPECT_EQ(cubic.series.row(static_cast<Eigen::Index>(knots[k])),
              means.row(static_cast<Eigen::Index>(k)))
        << k;
  }
  // Another frame count resamples the same curve in normalised time.
  const Retrieval longer =
      RetrieveTrajectory(path, means, {.num_frames = 37, .method = signal::Interpolation::kLinear});
  ASSERT_EQ(longer.series.rows(), 37);
  for (Eigen::Index j = 0; j < 37; ++j) {
    EXPECT_NEAR(longer.series(j, 1), g(18.0 * j / 36.0, 1), 1e-12) << j;
  }
}

TEST(RetrieveTrajectory, FewKeypointsAndHeldEnds) {
  // One stay: constant.
  const std::vector<int32_t> one = {1, 1, 1, 1, 1};
  const Retrieval c = RetrieveTrajectory(one, Means(), {.ends = KeypointEnds::kHold});
  for (Eigen::Index t = 0; t < 5; ++t) EXPECT_EQ(c.series.row(t), Means().row(1));
  // Two stays held: before the first and after the last keypoint the values are held.
  const std::vector<int32_t> two = {0, 0, 0, 0, 0, 2, 2, 2, 2, 2, 2};
  const Retrieval h = RetrieveTrajectory(two, Means(), {.ends = KeypointEnds::kHold});
  EXPECT_EQ(h.keypoints.frames, (std::vector<double>{2, 7.5}));
  for (Eigen::Index t : {0, 1, 2}) EXPECT_EQ(h.series.row(t), Means().row(0)) << t;
  EXPECT_EQ(h.series.row(8), Means().row(2));
  EXPECT_EQ(h.series.row(10), Means().row(2));
  // Cubic through two keypoints is the straight line between them.
  EXPECT_NEAR(h.series(5, 1), 10 + (7 - 10) * (5 - 2) / 5.5, 1e-12);
}

TEST(RetrieveTrajectory, FromAnHmmDecodesTheObservation) {
  Eigen::MatrixXd a(2, 2);
  a << 0.9, 0.1, 0.0, 1.0;
  Eigen::MatrixXd means(2, 1), variances(2, 1);
  means << 0, 5;
  variances << 0.1, 0.1;
  const models::Hmm<models::GaussianDiagEmission> hmm(
      models::StateChain(Eigen::Vector2d(1.0, 0.0), a),
      models::GaussianDiagEmission(means, variances));
  FrameMatrix x(8, 1);
  x << 0.1, -0.1, 0.0, 0.2, 5.1, 4.9, 5.0, 5.2;
  const Retrieval r = RetrieveTrajectory(hmm, ConstFramesView(x.data(), 8, 1));
  EXPECT_EQ(r.keypoints.frames, (std::vector<double>{0, 1.5, 5.5, 7}));
  EXPECT_EQ(r.keypoints.states, (std::vector<int32_t>{0, 0, 1, 1}));
  EXPECT_EQ(r.series(0, 0), 0.0);
  EXPECT_EQ(r.series(7, 0), 5.0);
}

TEST(RetrieveTrajectory, RejectsInvalidInput) {
  const std::vector<int32_t> empty;
  APPRENTICE_EXPECT_THROW_WITH(ExtractKeypoints(empty, Means()), InvalidArgument,
                               "expected a state path of at least 1 frame, found 0");
  const std::vector<int32_t> bad = {0, 1, 3};
  APPRENTICE_EXPECT_THROW_WITH(ExtractKeypoints(bad, Means()), InvalidArgument,
                               "expected states in [0, 3) at frame 2 of the path, found 3");
  const std::vector<int32_t> ok = {0, 1};
  APPRENTICE_EXPECT_THROW_WITH(ExtractKeypoints(ok, Eigen::MatrixXd(0, 2)), InvalidArgument,
                               "found 0 x 2");
  Eigen::MatrixXd nan = Means();
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  APPRENTICE_EXPECT_THROW_WITH(ExtractKeypoints(ok, nan), InvalidArgument,
                               "expected finite state means");
  APPRENTICE_EXPECT_THROW_WITH(RetrieveTrajectory(ok, Means(), {.num_frames = -1}), InvalidArgument,
                               "expected 0 (the path's length) or more, found -1");
  APPRENTICE_EXPECT_THROW_WITH(
      RetrieveTrajectory(ok, Means(), {.method = signal::Interpolation::kPrevious}),
      InvalidArgument, "expected \"cubic\" or \"linear\", found \"previous\"");
}

}  // namespace
}  // namespace apprentice::generate
