// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/comanipulation.cc: the 1 kHz loop end to end against
// the closed-form velocity of a constant force, the unassisted trials of
// every path, the effort with an oracle, a null and a wrong-path assistant,
// the path switch, determinism, the 20 Hz frames and the validation.
#include "apprentice/assist/comanipulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr uint64_t kSeed = 20261224;

// Reads the partner's intended motion (oracle) or another path's (wrong),
// `horizon` ahead: what a perfect or a mistaken learner would predict.
class ScriptedAssistant : public Assistant {
 public:
  ScriptedAssistant(const TrialScript& script, int wrong_path, double horizon = 0.3)
      : script_(script), wrong_path_(wrong_path), horizon_(horizon) {}
  AssistOutput Update(const Eigen::VectorXd& frame, double time_s) override {
    EXPECT_EQ(frame.size(), kFrameDim);
    AssistOutput out;
    out.active = true;
    out.predicted = wrong_path_ < 0 ? IntendedState(script_, time_s + horizon_)
                                    : PathState(script_, wrong_path_, time_s + horizon_);
    return out;
  }

 private:
  TrialScript script_;
  int wrong_path_;
  double horizon_;
};

// Never predicts: must leave the trial exactly as unassisted.
class NullAssistant : public Assistant {
 public:
  AssistOutput Update(const Eigen::VectorXd&, double time_s) override {
    AssistOutput out;
    out.predicted.pose = Vector(1e3, -1e3, 5);  // ignored when inactive
    if (time_s == 0.0) out.events.push_back("hello");
    return out;
  }
};

// Predicts the first path until `recover_s`, then the intended motion: a
// learner that notices the partner's change of mind late.
class RecoveringAssistant : public Assistant {
 public:
  RecoveringAssistant(const TrialScript& script, double recover_s)
      : script_(script), recover_s_(recover_s) {}
  AssistOutput Update(const Eigen::VectorXd&, double time_s) override {
    AssistOutput out;
    out.active = true;
    out.predicted = time_s < recover_s_ ? PathState(script_, script_.path, time_s + 0.3)
                                        : IntendedState(script_, time_s + 0.3);
    if (time_s >= recover_s_ && time_s < recover_s_ + 0.05) out.events.push_back("recovered");
    return out;
  }

 private:
  TrialScript script_;
  double recover_s_;
};

// The integral of |F_y| over [from_s, from_s + span_s) (N s).
double LateralEffortAfter(const TrialResult& r, double from_s, double span_s = 4.0) {
  double sum = 0;
  for (size_t n = 0; n < r.human_wrench.size(); ++n) {
    const double t = static_cast<double>(n) * 1e-3;
    if (t >= from_s && t < from_s + span_s) sum += std::abs(r.human_wrench[n](1)) * 1e-3;
  }
  return sum;
}

struct Efforts {
  double unassisted, oracle, wrong;
};

Efforts Compare(const TrialScript& script) {
  const SimulationOptions options;
  ScriptedAssistant oracle(script, -1);
  ScriptedAssistant wrong(script, (script.path + 1) % kPathCount);
  return {SimulateTrial(script, nullptr, options).metrics.effort_n_s,
          SimulateTrial(script, &oracle, options).metrics.effort_n_s,
          SimulateTrial(script, &wrong, options).metrics.effort_n_s};
}

TEST(Comanipulation, ConstantForceReachesClosedFormVelocity) {
  // A stiff, saturated partner pulling straight ahead at a far target gives
  // a constant 20 N along x from the second step on (at t = 0 the target is
  // still the start); the loop must then follow eq. 3 with the object's mass
  // added: v(t) = u/D (1 - e^{-D t / (M_r + m)}), t from the first push.
  TrialScript script{.path = 1, .duration_s = 1e-3, .start_delay_s = 0.0};
  SimulationOptions options;
  options.partner = {.kp_n_per_m = 1e4,
                     .kd_n_s_per_m = 0,
                     .kp_nm_per_rad = 0,
                     .kd_nm_s_per_rad = 0,
                     .max_force_n = 20,
                     .force_noise_n = 0,
                     .torque_noise_nm = 0};
  options.settle_s = 5.0;
  const TrialResult r = SimulateTrial(script, nullptr, options);
  ASSERT_EQ(r.trajectory.size(), 5001u);
  EXPECT_EQ(r.human_wrench[0], Vector::Zero());
  const double m = 15.0 + 1.9, d = 80.0;
  for (size_t n = 1; n < r.trajectory.size(); ++n) {
    const double t = static_cast<double>(n) * 1e-3;
    ASSERT_LT((r.human_wrench[n] - Vector(20, 0, 0)).norm(), 1e-12);  // saturation round-off
    ASSERT_NEAR(r.trajectory[n].velocity(0), 20 / d * (1 - std::exp(-d * t / m)), 1e-12);
    ASSERT_EQ(r.trajectory[n].pose(1), 0.0);
    ASSERT_EQ(r.trajectory[n].pose(2), 0.0);
  }
  EXPECT_NEAR(r.trajectory.back().velocity(0), 20 / d, 1e-6);
  EXPECT_NEAR(r.metrics.effort_n_s, 20 * 5.0, 1e-9);
  EXPECT_NEAR(r.metrics.peak_force_n, 20, 1e-12);
  EXPECT_FALSE(r.metrics.reached_goal);  // 0.25 m/s for 5 s: 1.2 m of 4
}

TEST(Comanipulation, UnassistedTrialsReachTheGoalOnEveryPath) {
  for (const TrialScript& script : MakeTrials(3, 3, kSeed)) {
    const TrialResult r = SimulateTrial(script, nullptr, {});
    SCOPED_TRACE(PathName(script.path));
    EXPECT_TRUE(r.metrics.reached_goal);
    EXPECT_LT(r.metrics.final_goal_error_m, 0.05);
    EXPECT_LT(r.metrics.tracking_max_m, 0.6);
    EXPECT_LT(r.metrics.tracking_rms_m, 0.35);
    EXPECT_GT(r.metrics.effort_n_s, 100);
    EXPECT_EQ(r.metrics.predictions, 0);
    // The paths are different: the largest lateral excursion tells them apart.
    double lateral = 0;
    for (const auto& s : r.trajectory) lateral = std::max(lateral, std::abs(s.pose(1)));
    EXPECT_NEAR(lateral, script.path == 1 ? 0.0 : 1.0, 0.2);
  }
}

TEST(Comanipulation, OracleLowersAndWrongPathRaisesTheEffort) {
  for (const TrialScript& script : MakeTrials(3, 3, kSeed)) {
    const Efforts e = Compare(script);
    SCOPED_TRACE(PathName(script.path));
    std::printf("path %d: effort unassisted %.1f, oracle %.1f, wrong %.1f N s\n", script.path,
                e.unassisted, e.oracle, e.wrong);
    EXPECT_LT(e.oracle, e.unassisted);
    EXPECT_GT(e.wrong, e.unassisted);
  }
}

TEST(Comanipulation, NullAssistantEqualsUnassisted) {
  const TrialScript script = MakeTrials(2, 3, kSeed)[1];
  NullAssistant null;
  const TrialResult a = SimulateTrial(script, nullptr, {});
  const TrialResult b = SimulateTrial(script, &null, {});
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  EXPECT_EQ(std::memcmp(a.trajectory.data(), b.trajectory.data(),
                        a.trajectory.size() * sizeof(AdmittanceState)),
            0);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.metrics.effort_n_s, b.metrics.effort_n_s);
  EXPECT_EQ(b.metrics.predictions, 0);
  ASSERT_EQ(b.events.size(), 1u);
  EXPECT_EQ(b.events[0].text, "hello");
}

TEST(Comanipulation, SameSeedSameBytes) {
  const TrialScript script = MakeTrials(1, 3, kSeed)[0];
  ScriptedAssistant oracle(script, -1);
  const TrialResult a = SimulateTrial(script, &oracle, {});
  const TrialResult b = SimulateTrial(script, &oracle, {});
  ASSERT_EQ(a.frames.size(), b.frames.size());
  EXPECT_EQ(std::memcmp(a.frames.data(), b.frames.data(), a.frames.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a.trajectory.data(), b.trajectory.data(),
                        a.trajectory.size() * sizeof(AdmittanceState)),
            0);
  const auto t1 = MakeTrials(9, 3, kSeed), t2 = MakeTrials(9, 3, kSeed), t3 = MakeTrials(9, 3, 7);
  for (size_t i = 0; i < t1.size(); ++i) {
    EXPECT_EQ(t1[i].duration_s, t2[i].duration_s);
    EXPECT_EQ(t1[i].noise_seed, t2[i].noise_seed);
    EXPECT_NE(t1[i].duration_s, t3[i].duration_s);
  }
  // A trial's script does not depend on the session's length.
  EXPECT_EQ(MakeTrials(3, 3, kSeed)[2].noise_seed, t1[2].noise_seed);
}

TEST(Comanipulation, FramesAre20HzTwelveDimensionalAndFinite) {
  const TrialScript script = MakeTrials(1, 3, kSeed)[0];
  const TrialResult r = SimulateTrial(script, nullptr, {});
  ASSERT_EQ(r.frames.cols(), kFrameDim);
  ASSERT_EQ(static_cast<size_t>(r.frames.rows()), r.frame_times_s.size());
  EXPECT_EQ(r.frames.rows(), static_cast<Eigen::Index>((r.trajectory.size() + 49) / 50));
  EXPECT_TRUE(r.frames.allFinite());
  for (size_t k = 0; k < r.frame_times_s.size(); ++k) {
    EXPECT_NEAR(r.frame_times_s[k], 0.05 * static_cast<double>(k), 1e-12);
  }
  // z is the carrying height, wx, wy and F_z are noise only, position
  // follows the trajectory to the sensor noise.
  EXPECT_NEAR(r.frames.col(2).mean(), 0.9, 1e-3);
  EXPECT_LT(r.frames.col(3).cwiseAbs().maxCoeff(), 0.06);
  EXPECT_LT(r.frames.col(8).cwiseAbs().maxCoeff(), 1.2);
  const auto& last = r.trajectory[r.trajectory.size() - 1 - (r.trajectory.size() - 1) % 50 - 1];
  EXPECT_NEAR(r.frames(r.frames.rows() - 1, 0), last.pose(0), 0.01);
}

TEST(Comanipulation, PathSwitchEndsOnTheSecondPath) {
  const std::vector<TrialScript> trials = MakeTrials(9, 3, kSeed);
  int switches = 0;
  for (const auto& s : trials) switches += s.switch_path >= 0 ? 1 : 0;
  EXPECT_EQ(switches, 1);
  const TrialScript& script = trials[4];
  ASSERT_EQ(script.path, 1);
  ASSERT_EQ(script.switch_path, 2);
  const TrialResult r = SimulateTrial(script, nullptr, {});
  EXPECT_TRUE(r.metrics.reached_goal);
  double lateral = 0;
  for (const auto& s : r.trajectory) lateral = std::min(lateral, s.pose(1));
  EXPECT_LT(lateral, -0.5);  // went right of the trolley after all
  // A learner that kept predicting the first path is the seed's provoked
  // false prediction (Fig. 12): more effort than the oracle.
  ScriptedAssistant stale(script, script.path), oracle(script, -1);
  RecoveringAssistant recovering(script, script.switch_time_s + 1.0);
  const TrialResult wrong = SimulateTrial(script, &stale, {});
  const TrialResult right = SimulateTrial(script, &oracle, {});
  const TrialResult late = SimulateTrial(script, &recovering, {});
  std::printf(
      "switch trial: effort unassisted %.1f, oracle %.1f, recovering %.1f, stale %.1f N s; "
      "lateral force after the switch unassisted %.1f, oracle %.1f, recovering %.1f, stale %.1f "
      "N s; prediction error oracle %.3f, recovering %.3f, stale %.3f m\n",
      r.metrics.effort_n_s, right.metrics.effort_n_s, late.metrics.effort_n_s,
      wrong.metrics.effort_n_s, LateralEffortAfter(r, script.switch_time_s),
      LateralEffortAfter(right, script.switch_time_s),
      LateralEffortAfter(late, script.switch_time_s),
      LateralEffortAfter(wrong, script.switch_time_s), right.metrics.prediction_error_m,
      late.metrics.prediction_error_m, wrong.metrics.prediction_error_m);
  EXPECT_GT(wrong.metrics.effort_n_s, right.metrics.effort_n_s);
  EXPECT_GT(wrong.metrics.prediction_error_m, right.metrics.prediction_error_m);
  // The spike of the false prediction: more lateral force than unassisted
  // while the prediction is wrong, less once it is corrected (Fig. 12).
  const double switch_s = script.switch_time_s;
  EXPECT_GT(LateralEffortAfter(late, switch_s, 1.0), LateralEffortAfter(r, switch_s, 1.0));
  EXPECT_GT(late.metrics.effort_n_s, right.metrics.effort_n_s);
  EXPECT_LT(late.metrics.effort_n_s, wrong.metrics.effort_n_s);
  EXPECT_GT(late.metrics.prediction_error_m, right.metrics.prediction_error_m);
  EXPECT_LT(late.metrics.prediction_error_m, wrong.metrics.prediction_error_m);
  std::printf("switch trial peak force unassisted %.1f, oracle %.1f, stale %.1f N\n",
              r.metrics.peak_force_n, right.metrics.peak_force_n, wrong.metrics.peak_force_n);
  std::printf(
      "first second after the switch: lateral force unassisted %.2f, oracle %.2f, "
      "recovering %.2f, stale %.2f N s\n",
      LateralEffortAfter(r, switch_s, 1.0), LateralEffortAfter(right, switch_s, 1.0),
      LateralEffortAfter(late, switch_s, 1.0), LateralEffortAfter(wrong, switch_s, 1.0));
}

TEST(Comanipulation, BadInputsThrow) {
  const TrialScript good = MakeTrials(1, 3, kSeed)[0];
  const auto bad_options = [&](auto edit) {
    SimulationOptions o;
    edit(o);
    EXPECT_THROW(SimulateTrial(good, nullptr, o), InvalidArgument);
  };
  bad_options([](SimulationOptions& o) { o.control_steps_per_update = 0; });
  bad_options([](SimulationOptions& o) { o.settle_s = 1e9; });  // over the 600 s limit
  bad_options([](SimulationOptions& o) { o.grasp_distance_m = 2.0; });
  bad_options([](SimulationOptions& o) { o.object_mass_kg = -1; });
  bad_options([](SimulationOptions& o) { o.partner.max_force_n = 0; });
  bad_options([](SimulationOptions& o) { o.partner.kp_n_per_m = std::nan(""); });
  bad_options([](SimulationOptions& o) { o.sensor.force_n = -0.1; });
  bad_options([](SimulationOptions& o) { o.admittance.dt_s = 0; });
  bad_options([](SimulationOptions& o) { o.law.kd(0, 0) = -1; });
  TrialScript bad = good;
  bad.path = 3;
  EXPECT_THROW(SimulateTrial(bad, nullptr, {}), InvalidArgument);
  bad = good;
  bad.duration_s = 0;
  EXPECT_THROW(SimulateTrial(bad, nullptr, {}), InvalidArgument);
  EXPECT_THROW(MakeTrials(0, 3, 1), InvalidArgument);
  EXPECT_THROW(MakeTrials(9, 4, 1), InvalidArgument);
  EXPECT_THROW(MakeTrials(9, 3, 1, {.min_duration_s = 5, .max_duration_s = 4}), InvalidArgument);
  EXPECT_THROW(PathName(-1), InvalidArgument);
  // A learner returning NaN is refused, not integrated.
  class NanAssistant : public Assistant {
    AssistOutput Update(const Eigen::VectorXd&, double) override {
      AssistOutput out;
      out.active = true;
      out.predicted.velocity(0) = std::numeric_limits<double>::quiet_NaN();
      return out;
    }
  } nan_assistant;
  EXPECT_THROW(SimulateTrial(good, &nan_assistant, {}), InvalidArgument);
}

}  // namespace
}  // namespace apprentice::assist
