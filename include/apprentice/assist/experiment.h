// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 section VII in simulation: the assisted co-manipulation
/// experiment. The LearningAssistant wraps the OnlineLearner
/// (online_learner.h) as the control loop's Assistant (comanipulation.h): it
/// turns the eq. 2 prediction into x_pred, xdot_pred of eq. 4 and answers the
/// learner's queries and label requests with a scripted partner (text in
/// place of speech, section V). RunExperiment runs the trials of MakeTrials
/// unassisted, assisted and with an oracle (the upper bound). The rules are
/// in docs/assist.md, "The simulation experiment".
///
/// @code
///   assist::ExperimentOptions options;  // 9 trials over 3 paths, the seed's gains
///   assist::ExperimentResult r = assist::RunExperiment(options);
///   bool holds = r.criterion.holds;  // last 3 trials: assisted effort below unassisted
/// @endcode

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/assist/comanipulation.h"
#include "apprentice/assist/online_learner.h"
#include "apprentice/core/reporter.h"

namespace apprentice::assist {

/// The update rate of the learner and of the frames (SimulationOptions:
/// 1 kHz / 50).
inline constexpr double kUpdateRateHz = 20.0;

/// When the LearningAssistant trusts a prediction (docs/assist.md: with
/// Kp = 0 a wrong prediction costs more than a right one saves).
struct ConfidenceRule {
  /// The recognised node holds at least this many segments (itself and its
  /// descendants), >= 1.
  int min_members = 2;
  /// The node has a label, or the partner answered a query in this segment.
  bool require_label_or_answer = false;
  /// sqrt of the larger position variance (x or y) of the prediction, m, > 0.
  double max_position_std_m = 0.5;
  /// Refuse a prediction whose velocity factor sits at a clamp bound.
  bool refuse_clamped_velocity = false;
  /// The prediction must agree with the motion the frames show: its position
  /// within this distance (m, > 0) of the linear extrapolation over the
  /// horizon of the last two frames' positions ...
  double max_extrapolation_gap_m = 0.1;
  /// ... and its velocity within this distance (m/s, > 0) of their velocity.
  double max_velocity_gap_m_s = 0.25;

  /// @throws InvalidArgument naming the member.
  void Validate() const;
};

/// Options of the LearningAssistant. `learner.scale` must be set (12 values).
struct LearningAssistantOptions {
  LearnerOptions learner;
  ConfidenceRule rule;
  /// False: predictions are made and logged but never applied (measures the
  /// learner without assistance).
  bool assist = true;
};

/// One 20 Hz update as the LearningAssistant saw it (for the report).
struct PredictionSample {
  double time_s = 0.0;
  bool predicted = false;  ///< The learner gave a prediction.
  bool active = false;     ///< It passed the confidence rule and was applied.
  int32_t node = -1;       ///< The recognised top-level node.
  /// The predicted position 0.3 s ahead and its standard deviations (m);
  /// NaN without a prediction.
  double x_m = 0.0, y_m = 0.0, std_x_m = 0.0, std_y_m = 0.0;
};

/// Counts of one trial's dialogue.
struct DialogueCounts {
  int queries = 0;         ///< kQuery events with a query (kReconfirm, kNeutral)
  int label_requests = 0;  ///< kLabelRequest events
  int answers = 0;         ///< queries the partner answered
  int labels = 0;          ///< label requests the partner answered
};

/// The partner's word for what it is doing at time_s of `script`: "start"
/// before the furcation (intended x < 1 m), the intended path's name
/// (PathName) between the furcation and the goal, "goal" within 0.1 m of the
/// goal. After a switch the new path's name.
std::string PartnerPhase(const TrialScript& script, double time_s);

/// The online learner as an Assistant.
class LearningAssistant : public Assistant {
 public:
  /// @throws InvalidArgument for invalid options (the learner's, the rule's).
  explicit LearningAssistant(const LearningAssistantOptions& options);

  /// Starts a trial; `partner` (may be null: nobody answers) is the script
  /// the partner follows and must outlive the trial.
  void BeginTrial(const TrialScript* partner);
  /// Ends a trial: OnlineLearner::Flush learns its last primitive.
  void EndTrial();

  /// Pushes the frame, answers its events and returns eq. 4's x_pred (x, y
  /// from the predicted position dims 0, 1; yaw 0: the frame has no yaw
  /// angle) and xdot_pred (the prediction's rate per sample times 20 Hz for
  /// x, y; the predicted angular velocity dim 5 for yaw), active only under
  /// the confidence rule.
  AssistOutput Update(const Eigen::VectorXd& frame, double time_s) override;

  const OnlineLearner& learner() const { return learner_; }
  /// This trial's updates and dialogue.
  const std::vector<PredictionSample>& samples() const { return samples_; }
  const DialogueCounts& counts() const { return counts_; }

 private:
  void Answer(const LearnerEvent& event, double time_s, AssistOutput* out);

  LearningAssistantOptions options_;
  OnlineLearner learner_;
  const TrialScript* partner_ = nullptr;
  std::vector<PredictionSample> samples_;
  DialogueCounts counts_;
  int32_t answered_segment_node_ = -1;  // lambda* when the partner last answered
  Eigen::Vector2d last_position_ = Eigen::Vector2d::Zero();
  bool has_last_ = false;
};

/// Predicts the intended motion `horizon_s` ahead: the upper bound of any
/// learner (it reads the script the learner never sees).
class OracleAssistant : public Assistant {
 public:
  OracleAssistant(const TrialScript& script, double horizon_s)
      : script_(script), horizon_s_(horizon_s) {}
  AssistOutput Update(const Eigen::VectorXd& frame, double time_s) override;

 private:
  TrialScript script_;
  double horizon_s_;
};

/// Options of RunExperiment (defaults in docs/assist.md).
struct ExperimentOptions {
  int trials = 9;  ///< >= 1
  int paths = 3;   ///< in [1, kPathCount]
  uint64_t seed = 20261224;
  TrialVariation variation;
  SimulationOptions simulation;  ///< the seed's gains
  /// The learner; its `scale` is filled from the first trial's unassisted
  /// frames when left empty.
  LearningAssistantOptions assistant;
  /// The window of the furcation effort: the robot's x in [from, to] m.
  double furcation_from_m = 1.0, furcation_to_m = 2.5;
  /// How many of the last trials the criterion averages over, in [1, trials].
  int criterion_trials = 3;
  Reporter* reporter = nullptr;  ///< Progress per trial; may be null.

  /// @throws InvalidArgument naming the member.
  void Validate() const;
};

/// One run of a trial.
struct RunMetrics {
  TrialMetrics metrics;
  /// Integral of |F_y| of u_h while the robot's x is in the furcation window, N s.
  double furcation_effort_n_s = 0.0;
};

/// One trial: the three runs and 20 Hz traces for the report.
struct TrialRecord {
  TrialScript script;
  RunMetrics unassisted, assisted, oracle;
  DialogueCounts dialogue;  ///< of the assisted run
  int active_updates = 0;   ///< updates whose prediction was applied
  /// At every 20 Hz update: its time, the assisted robot's x, y (m), |(F_x,
  /// F_y)| of u_h in the three runs (N), and the learner's prediction.
  std::vector<double> time_s, x_m, y_m, force_unassisted_n, force_assisted_n, force_oracle_n;
  std::vector<PredictionSample> predictions;
};

/// The learner's tree at the end: top-level and child nodes and the graph.
struct TreeSummary {
  struct Node {
    int32_t id = 0, parent = -1;
    int members = 0;  ///< segments of the node and its descendants
    std::string label;
  };
  struct Edge {
    int32_t from = 0, to = 0;
    int64_t count = 0;
    double probability = 0.0;
  };
  std::vector<Node> nodes;
  std::vector<Edge> edges;
  int segments = 0;
};

/// The criterion: over the last `trials` trials the mean assisted
/// effort is below the mean unassisted one.
struct Criterion {
  int trials = 0;
  double assisted_effort_n_s = 0.0, unassisted_effort_n_s = 0.0, oracle_effort_n_s = 0.0;
  bool holds = false;
};

struct ExperimentResult {
  ExperimentOptions options;
  Eigen::VectorXd scale;  ///< the learner's frame scale as used
  std::vector<TrialRecord> trials;
  TreeSummary tree;
  Criterion criterion;
};

/// Runs the experiment: per trial, the script unassisted (passive
/// follower), with the oracle, and assisted by the LearningAssistant as it
/// stands after the previous trials; the learner learns online from the
/// assisted run (it sees only the frames it assists) and is flushed at the
/// end of each trial. Deterministic for the options.
/// @throws InvalidArgument for invalid options.
ExperimentResult RunExperiment(const ExperimentOptions& options);

}  // namespace apprentice::assist
