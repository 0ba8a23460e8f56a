// SPDX-License-Identifier: Apache-2.0
// Tests of src/eval/assist_replay.cc: channel groups by name, the per-channel
// scale, the majority mapping of nodes to labels and the prediction error at
// the horizon against holding the last frame, on hand-made replays.
#include "apprentice/eval/assist_replay.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apprentice/core/error.h"

namespace apprentice::eval {
namespace {

TEST(ChannelGroupsTest, GroupsByTheNameBeforeTheLastUnderscore) {
  const std::vector<std::string> names = {"pos_x", "pos_y", "ang_vel_x", "w", "ang_vel_y"};
  const std::vector<ChannelGroup> g = ChannelGroups(names);
  ASSERT_EQ(g.size(), 3U);
  EXPECT_EQ(g[0].name, "pos");
  EXPECT_EQ(g[0].channels, (std::vector<Eigen::Index>{0, 1}));
  EXPECT_EQ(g[1].name, "ang_vel");
  EXPECT_EQ(g[1].channels, (std::vector<Eigen::Index>{2, 4}));
  EXPECT_EQ(g[2].name, "w");
}

TEST(ChannelScaleTest, IsThePooledStandardDeviationWithAFloor) {
  AssistRecording a{.id = "a", .frames = FrameMatrix(2, 2)};
  AssistRecording b{.id = "b", .frames = FrameMatrix(2, 2)};
  a.frames << 1000.0, 5.0, 1002.0, 5.0;
  b.frames << 1000.0, 5.0, 1002.0, 5.0;
  const Eigen::VectorXd s = ChannelScale(std::vector<AssistRecording>{a, b});
  EXPECT_DOUBLE_EQ(s(0), 1.0);
  EXPECT_DOUBLE_EQ(s(1), 1e-9);  // constant: 1e-9 of the largest
  EXPECT_THROW(ChannelScale({}), InvalidArgument);
}

TEST(ScoreReplaysTest, MapsNodesToTheirMajorityLabelAndMeasuresTheHorizon) {
  // Six frames of one channel x_t = t; labels 0 0 0 1 1 1; node 4 for the
  // first four frames, node 7 for the last two.
  AssistRecording r{.id = "r", .frames = FrameMatrix(6, 1), .rate_hz = 20};
  for (int t = 0; t < 6; ++t) r.frames(t, 0) = t;
  r.labels = LabelTrack(std::vector<int32_t>{0, 0, 0, 1, 1, 1});
  ReplayedRecording p{.id = "r",
                      .node = {4, 4, 4, 4, 7, 7},
                      .state = std::vector<int32_t>(6, 0),
                      .part = std::vector<int32_t>(6, 1),
                      .mean = FrameMatrix::Constant(6, 1, std::numeric_limits<double>::quiet_NaN()),
                      .variance = FrameMatrix::Zero(6, 1)};
  // Predictions 2 frames ahead at t = 0, 1, 2: x_{t+2} + 1 (error 1); none later.
  for (int t = 0; t < 3; ++t) p.mean(t, 0) = t + 3.0;
  const LabelVocabulary vocabulary({"A", "B"});
  const std::vector<ChannelGroup> groups = {{.name = "x", .channels = {0}}};
  const AssistScores s = ScoreReplays(std::vector<ReplayedRecording>{p},
                                      std::vector<AssistRecording>{r}, vocabulary, 2, groups);
  ASSERT_EQ(s.mapping.size(), 2U);
  EXPECT_EQ(s.mapping[0], (std::pair<int32_t, int32_t>{4, 0}));  // 3 frames of A, 1 of B
  EXPECT_EQ(s.mapping[1], (std::pair<int32_t, int32_t>{7, 1}));
  EXPECT_DOUBLE_EQ(s.frame_accuracy, 5.0 / 6.0);
  EXPECT_DOUBLE_EQ(s.edit_score, 1.0);
  EXPECT_EQ(s.predicted_frames, 3);
  EXPECT_DOUBLE_EQ(s.rmse[0], 1.0);
  EXPECT_DOUBLE_EQ(s.rmse_hold[0], 2.0);  // x_t against x_{t+2}

  AssistRecording unlabelled = r;
  unlabelled.labels.reset();
  EXPECT_THROW(ScoreReplays(std::vector<ReplayedRecording>{p},
                            std::vector<AssistRecording>{unlabelled}, vocabulary, 2, groups),
               InvalidArgument);
}

TEST(SetSeedTwistTest, DifferencesPositionsAndTakesAngularVelocityAsGiven) {
  const std::vector<std::string> seed004 = {"pos_x",    "pos_y",      "ang_vel_z",     "force_x",
                                            "torque_z", "left_pos_x", "left_ang_vel_x"};
  assist::PredictOptions o;
  SetSeedTwist(o, seed004, 20.0);
  EXPECT_EQ(o.twist_dimensions, (std::vector<Eigen::Index>{0, 1, 5}));
  EXPECT_EQ(o.twist_source, assist::TwistSource::kDifferenced);
  EXPECT_EQ(o.direct_twist_dimensions, (std::vector<Eigen::Index>{2, 6}));
  EXPECT_DOUBLE_EQ(o.direct_twist_scale, 0.05);
  EXPECT_THROW(SetSeedTwist(o, seed004, 0.0), InvalidArgument);

  // No position channel: the options stay as they are (all channels).
  assist::PredictOptions other;
  const std::vector<std::string> plain = {"x", "y", "ang_vel_z"};
  SetSeedTwist(other, plain, 20.0);
  EXPECT_TRUE(other.twist_dimensions.empty());
  EXPECT_TRUE(other.direct_twist_dimensions.empty());
}

}  // namespace
}  // namespace apprentice::eval
