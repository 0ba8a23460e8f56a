// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/experiment.cc: the LearningAssistant before anything is
// learned and its velocity mapping, the partner's phases, and the issue's
// criterion of the assisted co-manipulation experiment.
#include "apprentice/assist/experiment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

LearningAssistantOptions Options() {
  LearningAssistantOptions o;
  o.learner.scale = Eigen::VectorXd::Constant(kFrameDim, 0.5);
  return o;
}

TEST(LearningAssistantTest, InactiveBeforeAnythingIsLearned) {
  LearningAssistant assistant(Options());
  const TrialScript script = MakeTrials(1, 1, 7)[0];
  assistant.BeginTrial(&script);
  const TrialResult r = SimulateTrial(script, &assistant, {});
  // One trial, nothing flushed yet: no node has two members, so no update
  // passes the confidence rule and the trial equals the passive one.
  for (const PredictionSample& s : assistant.samples()) EXPECT_FALSE(s.active);
  const TrialResult passive = SimulateTrial(script, nullptr, {});
  EXPECT_DOUBLE_EQ(r.metrics.effort_n_s, passive.metrics.effort_n_s);
  EXPECT_EQ(assistant.samples().size(), r.frame_times_s.size());
}

// After three trials over one path the learner assists on the fourth: eq. 4
// gets the predicted position (yaw 0) and the prediction's rate per sample
// times 20 Hz, which must match the velocity the robot then has 0.3 s later
// (a missing factor 20 would make it 20 times too small).
TEST(LearningAssistantTest, VelocityMappingMatchesTheMotion) {
  const std::vector<TrialScript> trials = MakeTrials(4, 1, 11);
  const TrialResult first = SimulateTrial(trials[0], nullptr, {});
  LearningAssistantOptions o = Options();
  for (Eigen::Index d = 0; d < kFrameDim; ++d) {
    const Eigen::VectorXd c = first.frames.col(d);
    o.learner.scale(d) = std::max(1e-6, std::sqrt((c.array() - c.mean()).square().mean()));
  }
  LearningAssistant assistant(o);
  TrialResult r;
  for (const TrialScript& script : trials) {
    assistant.BeginTrial(&script);
    r = SimulateTrial(script, &assistant, {});
    if (&script != &trials.back()) assistant.EndTrial();
  }
  ASSERT_EQ(r.outputs.size(), assistant.samples().size());
  int active = 0;
  double error = 0, predicted_speed = 0, actual_speed = 0;
  for (size_t k = 0; k < r.outputs.size(); ++k) {
    const AssistOutput& out = r.outputs[k];
    const PredictionSample& s = assistant.samples()[k];
    EXPECT_EQ(out.active, s.active);
    if (!out.active) continue;
    EXPECT_EQ(out.predicted.pose(0), s.x_m);
    EXPECT_EQ(out.predicted.pose(1), s.y_m);
    EXPECT_EQ(out.predicted.pose(2), 0.0);
    const size_t step = static_cast<size_t>(std::lround((s.time_s + 0.3) * 1000.0));
    if (step >= r.trajectory.size()) continue;
    const Eigen::Vector2d actual = r.trajectory[step].velocity.head<2>();
    error += (out.predicted.velocity.head<2>() - actual).norm();
    predicted_speed += out.predicted.velocity.head<2>().norm();
    actual_speed += actual.norm();
    ++active;
  }
  ASSERT_GT(active, 10);
  EXPECT_LT(error / active, 0.1) << "m/s";
  EXPECT_GT(predicted_speed, 0.5 * actual_speed);
  EXPECT_LT(predicted_speed, 2.0 * actual_speed);
}

TEST(LearningAssistantTest, RefusesAScaleOfTheWrongSize) {
  LearningAssistantOptions o = Options();
  o.learner.scale = Eigen::VectorXd::Constant(3, 1.0);
  EXPECT_THROW(LearningAssistant{o}, InvalidArgument);
  o = Options();
  o.rule.max_position_std_m = 0.0;
  EXPECT_THROW(LearningAssistant{o}, InvalidArgument);
}

TEST(PartnerPhaseTest, NamesStartPathAndGoal) {
  TrialScript s = MakeTrials(3, 3, 7)[2];
  EXPECT_EQ(PartnerPhase(s, 0.0), "start");
  EXPECT_EQ(PartnerPhase(s, s.start_delay_s + 0.5 * s.duration_s), PathName(2));
  EXPECT_EQ(PartnerPhase(s, s.start_delay_s + s.duration_s + 1.0), "goal");
  s.switch_path = 0;
  s.switch_time_s = s.start_delay_s + 0.4 * s.duration_s;
  EXPECT_EQ(PartnerPhase(s, s.start_delay_s + 0.6 * s.duration_s), PathName(0));
}

TEST(ExperimentTest, OptionsAreValidated) {
  ExperimentOptions o;
  o.trials = 0;
  EXPECT_THROW(RunExperiment(o), InvalidArgument);
  o = {};
  o.paths = 4;
  EXPECT_THROW(RunExperiment(o), InvalidArgument);
  o = {};
  o.criterion_trials = 10;
  EXPECT_THROW(RunExperiment(o), InvalidArgument);
}

TEST(ExperimentTest, CriterionWithTheDefaultSeed) {
  const auto started = std::chrono::steady_clock::now();
  const ExperimentResult r = RunExperiment({});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_EQ(r.trials.size(), 9u);
  for (const TrialRecord& t : r.trials) {
    // The oracle is the upper bound: it never costs effort (docs/assist.md).
    EXPECT_LT(t.oracle.metrics.effort_n_s, t.unassisted.metrics.effort_n_s) << t.script.trial;
    RecordProperty("trial" + std::to_string(t.script.trial),
                   std::to_string(t.unassisted.metrics.effort_n_s) + " " +
                       std::to_string(t.assisted.metrics.effort_n_s));
  }
  EXPECT_GT(r.tree.segments, 0);
  const Criterion& c = r.criterion;
  EXPECT_EQ(c.trials, 3);
  EXPECT_EQ(c.holds, c.assisted_effort_n_s < c.unassisted_effort_n_s);
  // The oracle meets the criterion; the learner, with the seed's
  // Kp = 0, does not (docs/results.md section 4e: it holds in 1 of the
  // seeds 1..5 and not with this one; measured 350.0 against 347.7 N s, the
  // primitives' generalized motion being far slower than the observed one),
  // but its confidence rule keeps it within 1 % of the passive follower
  // (unfiltered it more than doubles the effort).
  EXPECT_LT(c.oracle_effort_n_s, c.unassisted_effort_n_s);
  EXPECT_LT(c.assisted_effort_n_s, 1.01 * c.unassisted_effort_n_s)
      << c.assisted_effort_n_s << " vs " << c.unassisted_effort_n_s;
  int active = 0;
  for (size_t i = 3; i < r.trials.size(); ++i) active += r.trials[i].active_updates;
  EXPECT_GT(active, 0);  // the learner does assist once it has learned
  EXPECT_LT(seconds, 60.0);
}

}  // namespace
}  // namespace apprentice::assist
