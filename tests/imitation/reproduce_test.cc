// SPDX-License-Identifier: Apache-2.0
// Reproduction from an imitation model (src/imitation/reproduce.cc):
// cross-modal retrieval through an exactly known linear map, the retrieval
// of a known piecewise-linear trajectory from a hand-built model end to end,
// the generalised trajectory by GMR and its back-projected envelope, and the
// arm reproduction by SolveWeighted (limits held; with w_theta = 0 the hand
// follows the reproduced hand path).

#include "apprentice/imitation/reproduce.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/demonstrator/seed002.h"
#include "synthetic.h"
#include "test_util.h"

namespace apprentice::imitation {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using ::testing::HasSubstr;

Eigen::Vector3d Offset() { return {20.0, -5.0, 3.0}; }

// The synthetic dataset with the joints replaced by an exact affine map of
// the hand path at the hand's times: joints = M hand + c, frame by frame.
Dataset LinearMapDataset() {
  const Dataset base = apprentice::testing::SyntheticDataset({"circle", "line", "wave"}, 2, 2);
  std::vector<Demonstration> demos;
  for (size_t i = 0; i < base.size(); ++i) {
    Demonstration d = base[i];
    const TimeSeries& hand = d.stream("hand");
    FrameMatrix joints = hand.frames() * apprentice::testing::HandToJoints().transpose();
    joints.rowwise() += Offset().transpose();
    d.streams[1].second = TimeSeries::WithRate(
        std::move(joints), {{"joint_1", "deg"}, {"joint_2", "deg"}, {"joint_3", "deg"}}, 15.0);
    demos.push_back(std::move(d));
  }
  std::vector<StreamDefinition> streams = apprentice::testing::SyntheticStreams();
  streams[1].rate_hz = 15.0;
  return Dataset("linear-map", std::move(streams), {}, std::move(demos));
}

const ImitationModel& LinearMapModel() {
  static const ImitationModel model = [] {
    // Every PCA component kept: the back-projection is then exact, and the
    // map between the modalities' reconstructions is M itself.
    return Fit(LinearMapDataset(), ParseModalities("hand=hand_*,joints=joint_*"),
               {.frames = 40, .pca_variance = 1.0, .max_states = 5})
        .model;
  }();
  return model;
}

TEST(Reproduce, CrossModalThroughAnExactLinearMap) {
  const ImitationModel& model = LinearMapModel();
  const Dataset d = LinearMapDataset();
  const Subset hand = SubsetOf(model, std::vector<std::string>{"hand"});
  const Eigen::Matrix3d m = apprentice::testing::HandToJoints();
  for (size_t i : {size_t{0}, size_t{5}, size_t{10}}) {
    const Recognition rec = Recognize(model, Prepare(model, d[i], hand), hand);
    const Reproduction r = Reproduce(model, d[i], rec.best, hand);
    ASSERT_EQ(r.modalities.size(), 2u);
    const ReproducedModality& a = r.modalities[0];
    const ReproducedModality& b = r.modalities[1];
    EXPECT_TRUE(a.observed);
    EXPECT_FALSE(b.observed);
    // Each modality at its own stream's times (both 15 Hz here).
    ASSERT_EQ(a.values.rows(), d[i].stream("hand").num_frames());
    ASSERT_EQ(b.values.rows(), d[i].stream("joints").num_frames());
    // The observed first frame is added back to the observed modality, the
    // training mean start to the other: the same map holds between them.
    EXPECT_LT((a.offset - d[i].stream("hand").frames().row(0)).cwiseAbs().maxCoeff(), 1e-12);
    const GestureModel& gm = model.gestures[rec.best];
    const Eigen::Vector3d start_b = m * gm.start.head<3>() + Offset();
    EXPECT_LT((b.offset.transpose() - start_b).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((gm.start.tail<3>() - start_b).cwiseAbs().maxCoeff(), 1e-9);
    // Reproducing B from A gives M times the reproduction of A.
    const FrameMatrix shifted_a = a.values.rowwise() - a.offset;
    const FrameMatrix shifted_b = b.values.rowwise() - b.offset;
    const FrameMatrix expected = shifted_a * m.transpose();
    EXPECT_LT((shifted_b - expected).cwiseAbs().maxCoeff(), 1e-9) << d[i].id;
    EXPECT_LT(
        (b.keypoints.rowwise() - b.offset - (a.keypoints.rowwise() - a.offset) * m.transpose())
            .cwiseAbs()
            .maxCoeff(),
        1e-9);
  }
}

TEST(Reproduce, TheReverseDirectionAndTheObservedModalityIsClose) {
  const ImitationModel& model = LinearMapModel();
  const Dataset d = LinearMapDataset();
  const Subset joints = SubsetOf(model, std::vector<std::string>{"joints"});
  const Reproduction r = Reproduce(model, d[3], 0, joints);  // circle s1 t1
  EXPECT_FALSE(r.modalities[0].observed);
  EXPECT_TRUE(r.modalities[1].observed);
  const Eigen::Matrix3d m = apprentice::testing::HandToJoints();
  const FrameMatrix shifted_a = r.modalities[0].values.rowwise() - r.modalities[0].offset;
  const FrameMatrix shifted_b = r.modalities[1].values.rowwise() - r.modalities[1].offset;
  EXPECT_LT((shifted_b - shifted_a * m.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  // The generalisation stays near the demonstration it was decoded from
  // (a circle of radius 0.1 m, within a few centimetres).
  const FrameMatrix& truth = d[3].stream("hand").frames();
  EXPECT_LT((r.modalities[0].values - truth).cwiseAbs().maxCoeff(), 0.05);
}

// One modality of 2 channels, the second twice the first; three states with
// means 0, 1 and 3 on the first channel, and an 11-frame staircase.
ImitationModel StaircaseModel() {
  ImitationModel model;
  model.label_key = "class";
  model.frames = 11;
  model.shift_start = false;
  Modality mod;
  mod.name = "pen";
  mod.pattern = "pen_*";
  mod.stream = "pen";
  mod.channels = {"pen_x", "pen_y"};
  mod.sigma_min = 0.01;
  mod.sigma_max = 1.0;
  model.modalities = {mod};
  GestureModel g;
  g.name = "stairs";
  g.demonstrations = 1;
  signal::Pca pca;
  pca.mean = Eigen::Vector2d(0.0, 0.0);
  pca.components = Eigen::RowVector2d(1.0, 2.0) / std::sqrt(5.0);
  pca.explained_variance = Eigen::VectorXd::Constant(1, 1.0);
  pca.explained_variance_ratio = Eigen::VectorXd::Constant(1, 1.0);
  g.pca = {pca};
  // Scores are projections on (1, 2)/sqrt(5): the first channel's value v
  // is the score sqrt(5) v.
  Eigen::MatrixXd means(3, 1), variances(3, 1);
  means << 0.0, std::sqrt(5.0), 3 * std::sqrt(5.0);
  variances << 0.01, 0.01, 0.01;
  Eigen::MatrixXd a(3, 3);
  a << 0.75, 0.25, 0, 0, 0.75, 0.25, 0, 0, 1;
  g.hmm.initial = Eigen::Vector3d(1, 0, 0);
  g.hmm.transitions = a;
  g.hmm.emission = models::GaussianDiagEmissionParameters{means, variances};
  g.mean_scores = Eigen::MatrixXd::Zero(11, 1);
  g.start = Eigen::Vector2d(0, 0);
  g.time_means = Eigen::Vector3d(0.15, 0.55, 0.9);
  g.time_variances = Eigen::Vector3d(0.01, 0.01, 0.01);
  g.thresholds = {{.subset = 1, .log_likelihood = -10, .margin = 0}};
  model.gestures = {g};
  return model;
}

Demonstration StaircaseDemo() {
  FrameMatrix x(11, 2);
  for (Eigen::Index t = 0; t < 11; ++t) {
    const double v = t < 4 ? 0.0 : (t < 8 ? 1.0 : 3.0);
    x(t, 0) = v;
    x(t, 1) = 2 * v;
  }
  Demonstration d;
  d.id = "stairs-1";
  d.metadata["class"] = "stairs";
  // 10 Hz from 2 s: frame t at 2 + t/10 s.
  d.streams.emplace_back("pen",
                         TimeSeries::WithRate(x, {{"pen_x", "m"}, {"pen_y", "m"}}, 10.0, 2.0));
  return d;
}

// The piecewise-linear trajectory through the keypoints at frames 0, 1.5,
// 5.5, 9 and 10 (stays 0-3, 4-7, 8-10 and the anchors) with values 0, 0, 1,
// 3, 3.
double Staircase(double frame) {
  if (frame <= 1.5) return 0.0;
  if (frame <= 5.5) return (frame - 1.5) / 4.0;
  if (frame <= 9.0) return 1.0 + 2.0 * (frame - 5.5) / 3.5;
  return 3.0;
}

TEST(Reproduce, AKnownPiecewiseLinearTrajectoryEndToEnd) {
  const ImitationModel model = StaircaseModel();
  Validate(model);
  const Demonstration demo = StaircaseDemo();
  ReproduceOptions linear;
  linear.retrieval.method = signal::Interpolation::kLinear;
  const Reproduction r = Reproduce(model, demo, 0, 1, linear);
  EXPECT_EQ(r.path, (std::vector<int32_t>{0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2}));
  EXPECT_EQ(r.keypoints.frames, (std::vector<double>{0, 1.5, 5.5, 9, 10}));
  EXPECT_DOUBLE_EQ(r.start_seconds, 2.0);
  EXPECT_DOUBLE_EQ(r.duration_seconds, 1.0);
  ASSERT_EQ(r.keypoint_seconds.size(), 5u);
  EXPECT_NEAR(r.keypoint_seconds[2], 2.55, 1e-12);
  const ReproducedModality& pen = r.modalities[0];
  ASSERT_EQ(pen.values.rows(), 11);
  for (Eigen::Index t = 0; t < 11; ++t) {
    EXPECT_NEAR(pen.times[static_cast<size_t>(t)], 2.0 + 0.1 * static_cast<double>(t), 1e-12);
    EXPECT_NEAR(pen.values(t, 0), Staircase(static_cast<double>(t)), 1e-12) << t;
    EXPECT_NEAR(pen.values(t, 1), 2 * Staircase(static_cast<double>(t)), 1e-12) << t;
  }
  // Between frames, at any time on the demonstration's axis.
  const std::vector<double> seconds = {2.07, 2.33, 2.8, 2.95};
  const FrameMatrix v = EvaluateModality(r, 0, seconds, linear);
  for (size_t j = 0; j < seconds.size(); ++j) {
    EXPECT_NEAR(v(static_cast<Eigen::Index>(j), 0), Staircase((seconds[j] - 2.0) * 10.0), 1e-12);
  }
  // The default cubic spline passes through the same keypoints.
  const Reproduction c = Reproduce(model, demo, 0, 1);
  EXPECT_NEAR(EvaluateModality(c, 0, std::vector<double>{2.55})(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(c.modalities[0].values(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(c.modalities[0].values(10, 1), 6.0, 1e-12);
}

TEST(Reproduce, Errors) {
  const ImitationModel model = StaircaseModel();
  const Demonstration demo = StaircaseDemo();
  EXPECT_THAT(InvalidArgumentMessage([&] { Reproduce(model, demo, 1, 1); }),
              HasSubstr("expected an index below 1"));
  EXPECT_THAT(InvalidArgumentMessage([&] { Reproduce(model, demo, 0, 2); }),
              HasSubstr("expected a subset in 1 ... 1"));
  Demonstration other = demo;
  other.streams[0].first = "ink";
  EXPECT_THAT(InvalidArgumentMessage([&] { Reproduce(model, other, 0, 1); }),
              HasSubstr("no stream pen"));
}

TEST(Generate, GmrOverTimeBackProjected) {
  const ImitationModel model = StaircaseModel();
  const Generation g = Generate(model, 0, 21);
  ASSERT_EQ(g.times.size(), 21u);
  ASSERT_EQ(g.modalities.size(), 1u);
  const GeneratedModality& pen = g.modalities[0];
  const Eigen::Vector2d v = Eigen::Vector2d(1.0, 2.0) / std::sqrt(5.0);
  for (Eigen::Index t = 0; t < 21; ++t) {
    // The mean is the score mean along (1, 2)/sqrt(5); the covariance is
    // V^T S V: s v v^T for a scalar score variance s.
    const double score = g.scores.mean(t, 0);
    const double s = g.scores.covariances[static_cast<size_t>(t)](0, 0);
    EXPECT_NEAR(pen.mean(t, 0), score * v(0), 1e-12);
    EXPECT_NEAR(pen.mean(t, 1), score * v(1), 1e-12);
    EXPECT_LT(
        (pen.covariances[static_cast<size_t>(t)] - s * v * v.transpose()).cwiseAbs().maxCoeff(),
        1e-12);
    EXPECT_NEAR(pen.stddev(t, 1), std::sqrt(s) * v(1), 1e-12);
  }
  // Near each state's time its mean dominates (time variances 0.01).
  EXPECT_NEAR(pen.mean(0, 0), 0.0, 0.05);
  EXPECT_NEAR(pen.mean(20, 0), 3.0, 0.1);
  EXPECT_THAT(InvalidArgumentMessage([&] { Generate(model, 0, 0); }),
              HasSubstr("at least 1 frame"));
}

TEST(Fit, StoresStartsAndTimeStatistics) {
  const ImitationModel& model = LinearMapModel();
  for (const GestureModel& g : model.gestures) {
    EXPECT_EQ(g.start.size(), 6);
    EXPECT_EQ(g.time_means.size(), g.hmm.num_states());
    // A left-to-right chain visits its states in order.
    for (Eigen::Index i = 1; i < g.time_means.size(); ++i) {
      EXPECT_GT(g.time_means(i), g.time_means(i - 1));
    }
    EXPECT_TRUE((g.time_variances.array() > 0).all());
  }
  // The hand starts near (1, 1, 1) + the gesture's first point.
  EXPECT_NEAR(model.gestures[0].start(2), 1.0, 0.01);
}

// --- the arm -------------------------------------------------------------------------------

struct ArmCase {
  Dataset data;
  ImitationModel model;
};

const ArmCase& SeedArm() {
  static const ArmCase c = [] {
    ArmCase out{demonstrator::GenerateSeed002({.subjects = 2, .repetitions = 2}), {}};
    out.model = Fit(out.data, ParseModalities("hand=hand_*,joints=joint_*"),
                    {.frames = 40, .max_states = 4})
                    .model;
    return out;
  }();
  return c;
}

TEST(ReproduceArm, FindsTheArmModalitiesAndUnits) {
  const ArmCase& c = SeedArm();
  const ArmModalities a = FindArmModalities(c.model, c.data.streams());
  EXPECT_EQ(c.model.modalities[a.hand].name, "hand");
  EXPECT_EQ(c.model.modalities[a.joints].name, "joints");
  EXPECT_DOUBLE_EQ(a.hand_to_m, 1.0);
  EXPECT_NEAR(a.joints_to_rad, std::numbers::pi / 180, 1e-15);
  const ImitationModel& synthetic = LinearMapModel();
  EXPECT_THAT(
      InvalidArgumentMessage([&] { FindArmModalities(synthetic, LinearMapDataset().streams()); }),
      HasSubstr("exactly one modality of 3 channels"));
}

TEST(ReproduceArm, WithoutJointWeightTheHandFollowsThePath) {
  const ArmCase& c = SeedArm();
  ImitationModel model = c.model;
  // w_theta = f(sigma) = 0 (every joint state's sigma above sigma_max) and
  // w_x = 1 (below sigma_min).
  model.modalities[1].sigma_min = 0;
  model.modalities[1].sigma_max = 1e-9;
  model.modalities[0].sigma_min = 1.0;
  model.modalities[0].sigma_max = 2.0;
  const ArmModalities a = FindArmModalities(model, c.data.streams());
  const Subset hand = SubsetOf(model, std::vector<std::string>{"hand"});
  const Demonstration& demo = c.data[0];
  const Reproduction r = Reproduce(model, demo, 0, hand);
  const ArmReproduction arm = ReproduceArm(model, r, demo, a);
  EXPECT_EQ(arm.w_joints, 0.0);
  EXPECT_EQ(arm.w_hand, 1.0);
  EXPECT_EQ(arm.weights.joints, 0.0);
  EXPECT_EQ(arm.not_converged, 0);
  EXPECT_LT(arm.max_hand_residual_m, 1e-9);
  const FrameMatrix target = EvaluateModality(r, a.hand, arm.times);
  EXPECT_LT((arm.hand - target).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(arm.joints.rows(), demo.stream("joints").num_frames());
  EXPECT_TRUE(std::isfinite(arm.cost.j_tot));
}

TEST(ReproduceArm, RespectsTheJointLimits) {
  const ArmCase& c = SeedArm();
  const ArmModalities a = FindArmModalities(c.model, c.data.streams());
  ArmReproductionOptions o;
  // Limits the demonstrations cross: the elbow at most 40 deg, flexion at
  // most 30 deg.
  o.arm.upper_rad(3) = kinematics::Radians(40);
  o.arm.upper_rad(0) = kinematics::Radians(30);
  const Subset hand = SubsetOf(c.model, std::vector<std::string>{"hand"});
  bool bound = false;
  for (size_t i = 0; i < c.data.size(); i += 5) {
    const Reproduction r = Reproduce(c.model, c.data[i], 0, hand);
    const ArmReproduction arm = ReproduceArm(c.model, r, c.data[i], a, o);
    for (Eigen::Index t = 0; t < arm.joints.rows(); ++t) {
      const kinematics::JointVector q = arm.joints.row(t).transpose() * a.joints_to_rad;
      ASSERT_TRUE(o.arm.Within(q)) << c.data[i].id << " frame " << t;
      bound = bound || std::abs(q(3) - o.arm.upper_rad(3)) < 1e-12 ||
              std::abs(q(0) - o.arm.upper_rad(0)) < 1e-12;
    }
    EXPECT_GT(arm.weights.hand, 0.0);
    EXPECT_GT(arm.weights.joints, 0.0);
  }
  EXPECT_TRUE(bound) << "no frame reached a limit: the test would not test them";
}

}  // namespace
}  // namespace apprentice::imitation
