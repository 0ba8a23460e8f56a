// SPDX-License-Identifier: Apache-2.0
#include "apprentice/imitation/retrieval_eval.h"
#include "synthetic.h"
#include "test_util.h"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"

namespace apprentice::imitation {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::SyntheticDataset;
using ::testing::HasSubstr;

constexpr size_t kRetrieval = static_cast<size_t>(RetrievalMethod::kRetrieveRecognised);
constexpr size_t kTrue = static_cast<size_t>(RetrievalMethod::kRetrieveTrue);
constexpr size_t kMeanTrue = static_cast<size_t>(RetrievalMethod::kMeanTrue);
constexpr size_t kMeanRecognised = static_cast<size_t>(RetrievalMethod::kMeanRecognised);

RetrievalEvalOptions HandToJoints() {
  RetrievalEvalOptions o{.from = "hand", .to = "joints", .protocol = "louo"};
  o.groups = {{"first", "joint_1"}, {"others", "joint_2|joint_3"}};
  o.fit.frames = 50;
  o.fit.max_states = 8;
  return o;
}

const std::vector<ModalitySpec> kModalities = {{"hand", "hand_*"}, {"joints", "joint_*"}};

// Two master channels draw a gesture ("arc" or "hook") along a phase
// s = u^p of normalised time u, the warp p in [0.5, 2] drawn per
// demonstration; the three slave channels are an exactly known linear map of
// the master ones plus uniform noise of +-kNoise, all in one 30 Hz stream.
constexpr double kNoise = 0.02;  // standard deviation kNoise / sqrt(3) = 0.0115

Demonstration Warped(const std::string& gesture, int subject, int trial, uint64_t seed) {
  testing::Noise noise(seed);
  const double p = std::pow(2.0, noise.Uniform());
  const auto frames = static_cast<Eigen::Index>(90 + 30 * noise.Uniform());
  Eigen::Matrix<double, 3, 2> a;
  a << 1.5, -0.5, 0.3, 2.0, -1.0, 0.8;
  FrameMatrix x(frames, 5);
  for (Eigen::Index t = 0; t < frames; ++t) {
    const double s = std::pow(static_cast<double>(t) / static_cast<double>(frames - 1), p);
    const Eigen::Vector2d m = gesture == "arc" ? Eigen::Vector2d(std::sin(std::numbers::pi * s), s)
                                               : Eigen::Vector2d(s * s, std::cos(4 * s));
    x.block<1, 2>(t, 0) = m.transpose();
    const Eigen::Vector3d slave = a * m + Eigen::Vector3d(0.2, -0.1, 0.4);
    for (int c = 0; c < 3; ++c) x(t, 2 + c) = slave(c) + kNoise * noise.Uniform();
  }
  Demonstration d;
  d.id = fmt::format("{}_{}_{}", gesture, subject, trial);
  d.subject = fmt::format("s{}", subject);
  d.trial = trial;
  d.metadata["class"] = gesture;
  d.streams.emplace_back("arm", TimeSeries::WithRate(x,
                                                     {{"master_1", "m"},
                                                      {"master_2", "m"},
                                                      {"slave_1", "m"},
                                                      {"slave_2", "m"},
                                                      {"slave_3", "m"}},
                                                     30.0));
  return d;
}

Dataset WarpedDataset() {
  std::vector<Demonstration> demos;
  uint64_t seed = 5;
  for (const char* g : {"arc", "hook"}) {
    for (int s = 0; s < 3; ++s) {
      for (int t = 0; t < 5; ++t) demos.push_back(Warped(g, s, t, seed++));
    }
  }
  std::vector<Channel> channels = demos.front().streams.front().second.channels();
  return Dataset("warped", {{"arm", channels, 30.0}}, {}, std::move(demos));
}

// Retrieved through the states the master channels visit, the slave ones
// follow each demonstration's warp: their error stays near the noise, while
// the gesture's mean slave trajectory, blind to the warp, is far worse.
TEST(RetrievalEvalTest, RetrievesALinearMapOfTheObservedModalityNearTheNoiseLevel) {
  const Dataset d = WarpedDataset();
  RetrievalEvalOptions o{.from = "master", .to = "slave", .protocol = "louo"};
  o.groups = {{"first", "slave_1"}, {"others", "slave_2|slave_3"}};
  o.fit.frames = 60;
  o.fit.max_states = 12;
  o.fit.pca_variance = 0.999;
  const std::vector<ModalitySpec> modalities = {{"master", "master_*"}, {"slave", "slave_*"}};
  const RetrievalEvaluation r = EvaluateRetrieval(d, modalities, o);
  EXPECT_EQ(r.folds.size(), 3u);
  ASSERT_EQ(r.groups, (std::vector<std::string>{"all", "first", "others"}));
  EXPECT_EQ(r.group_channels[2], (std::vector<std::string>{"slave_2", "slave_3"}));
  ASSERT_EQ(r.gestures.size(), 2u);
  EXPECT_EQ(r.gestures[0].gesture, "arc");
  EXPECT_EQ(r.overall.segments, 30);
  EXPECT_EQ(r.overall.unmodelled, 0);
  EXPECT_EQ(r.overall.correct, 30);
  const RetrievalRmse& retrieval = r.overall.methods[kRetrieval];
  const RetrievalRmse& mean = r.overall.methods[kMeanTrue];
  const double noise = kNoise / std::sqrt(3.0);
  EXPECT_LT(retrieval.start_given[0], 4 * noise);
  EXPECT_LT(retrieval.absolute[0], 4 * noise);
  for (const RetrievalRow& row : r.gestures) {
    EXPECT_GT(row.methods[kMeanTrue].absolute[0], 3 * row.methods[kRetrieval].absolute[0])
        << row.gesture;
  }
  // Every demonstration recognised: the recognised and true gestures agree.
  EXPECT_DOUBLE_EQ(retrieval.absolute[0], r.overall.methods[kTrue].absolute[0]);
  EXPECT_DOUBLE_EQ(mean.absolute[0], r.overall.methods[kMeanRecognised].absolute[0]);
  // Pooled over frames and channels: "all" combines the groups' squares
  // (1 and 2 channels), and the overall RMSE the segments' (equal counts).
  for (size_t m = 0; m < kRetrievalMethods; ++m) {
    const auto& e = r.overall.methods[m].absolute;
    EXPECT_NEAR(e[0] * e[0], (e[1] * e[1] + 2 * e[2] * e[2]) / 3, 1e-9 * e[0] * e[0]);
    double squares = 0;
    for (const RetrievalSegment& s : r.segments) squares += s.absolute[m] * s.absolute[m];
    EXPECT_NEAR(e[0], std::sqrt(squares / 30), 1e-9 * e[0]);
  }
  ASSERT_EQ(r.segments.size(), d.size());
  EXPECT_EQ(r.segments[0].id, d[0].id);
  EXPECT_EQ(r.segments[0].fold, "subject s0");
}

TEST(RetrievalEvalTest, TheStartGivenRemovesTheStartError) {
  // The synthetic starts are the same point for every demonstration of a
  // gesture up to the noise, so both placements are close; the start given
  // can only remove an offset shared by every frame.
  const Dataset d = SyntheticDataset({"circle", "line"}, 3, 2);
  const RetrievalEvaluation r = EvaluateRetrieval(d, kModalities, HandToJoints());
  const RetrievalRmse& retrieval = r.overall.methods[kRetrieval];
  EXPECT_NEAR(retrieval.start_given[0], retrieval.absolute[0], 0.5);
  EXPECT_TRUE(std::isfinite(retrieval.start_given[1]));
}

TEST(RetrievalEvalTest, AGestureWithoutTrainingDemonstrationsIsUnmodelled) {
  // "wave" only by subject s0: in s0's fold nothing trains it.
  Dataset both = SyntheticDataset({"circle", "line"}, 3, 2);
  std::vector<Demonstration> demos = both.demonstrations();
  demos.push_back(testing::SyntheticDemo("wave", 0, 0, 99));
  const Dataset d("with-wave", both.streams(), {}, std::move(demos));
  const RetrievalEvaluation r = EvaluateRetrieval(d, kModalities, HandToJoints());
  ASSERT_EQ(r.gestures.size(), 3u);
  const RetrievalRow& wave = r.gestures[2];
  EXPECT_EQ(wave.gesture, "wave");
  EXPECT_EQ(wave.segments, 1);
  EXPECT_EQ(wave.unmodelled, 1);
  EXPECT_EQ(wave.correct, 0);
  EXPECT_TRUE(std::isnan(wave.methods[kRetrieval].absolute[0]));
  EXPECT_EQ(r.overall.unmodelled, 1);
  EXPECT_FALSE(r.segments.back().modelled);
  EXPECT_TRUE(std::isnan(r.segments.back().absolute[kRetrieval]));
}

TEST(RetrievalEvalTest, RefusesBadOptions) {
  const Dataset d = SyntheticDataset({"circle", "line"}, 2, 2);
  RetrievalEvalOptions o = HandToJoints();
  o.to = "hand";
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateRetrieval(d, kModalities, o); }),
              HasSubstr("--from and --to are both hand"));
  o = HandToJoints();
  o.to = "arm";
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateRetrieval(d, kModalities, o); }),
              HasSubstr("--to arm: expected one of the modalities (hand, joints)"));
  o = HandToJoints();
  o.groups = {{"speed", "joint_vel_*"}};
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateRetrieval(d, kModalities, o); }),
              HasSubstr("--groups over the channels of modality joints: modality speed: "
                        "'joint_vel_*' matches no channel"));
  o.groups = {{"a", "joint_1|joint_2"}, {"b", "joint_2"}};
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateRetrieval(d, kModalities, o); }),
              HasSubstr("channel joint_2 of stream joints is matched by modalities a and b"));
  o = HandToJoints();
  o.groups = {{"all", "joint_1"}};
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateRetrieval(d, kModalities, o); }),
              HasSubstr("group name all is reserved"));
  o = HandToJoints();
  o.fit.shift_start = false;
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateRetrieval(d, kModalities, o); }),
              HasSubstr("expected shift_start"));
  o = HandToJoints();
  o.protocol = "kfold:1";
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateRetrieval(d, kModalities, o); }),
              HasSubstr("kfold"));
}

}  // namespace
}  // namespace apprentice::imitation
