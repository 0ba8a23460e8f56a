// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/experiment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The partner's phases along a path (PartnerPhase): start, the path, goal.
constexpr double kFurcationX = 1.0;
constexpr double kGoalRadius = 0.1;

std::string PathOf(const TrialScript& script, double time_s) {
  const bool switched = script.switch_path >= 0 && time_s >= script.switch_time_s;
  return PathName(switched ? script.switch_path : script.path);
}

// What follows `phase` on the path intended at time_s ("" after the goal).
std::string NextPhase(const TrialScript& script, double time_s) {
  const std::string phase = PartnerPhase(script, time_s);
  if (phase == "start") return PathOf(script, time_s);
  if (phase == "goal") return "";
  return "goal";
}

int Members(const std::vector<TreeNode>& nodes, int32_t node) {
  int n = static_cast<int>(nodes[static_cast<size_t>(node)].members.size());
  for (int32_t c : nodes[static_cast<size_t>(node)].children) n += Members(nodes, c);
  return n;
}

double FurcationEffort(const TrialResult& r, double dt, double from_m, double to_m) {
  double sum = 0.0;
  const size_t n = std::min(r.trajectory.size(), r.human_wrench.size());
  for (size_t k = 0; k < n; ++k) {
    const double x = r.trajectory[k].pose(0);
    if (x >= from_m && x <= to_m) sum += std::abs(r.human_wrench[k](1)) * dt;
  }
  return sum;
}

// |(F_x, F_y)| of u_h over the step before each update (20 Hz traces).
std::vector<double> ForceAtUpdates(const TrialResult& r, int steps_per_update) {
  std::vector<double> out;
  for (size_t u = 0; u < r.frame_times_s.size(); ++u) {
    const size_t k = std::min(u * static_cast<size_t>(steps_per_update), r.human_wrench.size() - 1);
    out.push_back(r.human_wrench[k].head<2>().norm());
  }
  return out;
}

RunMetrics Measure(const TrialResult& r, const ExperimentOptions& o) {
  return {r.metrics,
          FurcationEffort(r, o.simulation.admittance.dt_s, o.furcation_from_m, o.furcation_to_m)};
}

// Per-dimension standard deviation of the frames, floored so that a constant
// channel (none in the simulation: every channel carries sensor noise) cannot
// give a zero scale.
Eigen::VectorXd FrameScale(const Eigen::MatrixXd& frames) {
  const Eigen::RowVectorXd mean = frames.colwise().mean();
  const Eigen::MatrixXd centred = frames.rowwise() - mean;
  Eigen::VectorXd scale =
      (centred.array().square().colwise().sum() / std::max<double>(1.0, frames.rows() - 1.0))
          .sqrt()
          .transpose();
  return scale.cwiseMax(1e-6);
}

}  // namespace

void ConfidenceRule::Validate() const {
  if (min_members < 1) {
    throw InvalidArgument(
        fmt::format("ConfidenceRule::min_members: expected >= 1, found {}", min_members));
  }
  if (!std::isfinite(max_position_std_m) || max_position_std_m <= 0.0) {
    throw InvalidArgument(
        fmt::format("ConfidenceRule::max_position_std_m: expected a finite value > 0, found {:g}",
                    max_position_std_m));
  }
  for (const auto& [name, value] : {std::pair{"max_extrapolation_gap_m", max_extrapolation_gap_m},
                                    std::pair{"max_velocity_gap_m_s", max_velocity_gap_m_s}}) {
    if (!std::isfinite(value) || value <= 0.0) {
      throw InvalidArgument(
          fmt::format("ConfidenceRule::{}: expected a finite value > 0, found {:g}", name, value));
    }
  }
}

std::string PartnerPhase(const TrialScript& script, double time_s) {
  const AdmittanceState intended = IntendedState(script, time_s);
  if (intended.pose(0) < kFurcationX) return "start";
  if ((intended.pose.head<2>() - PathGoal().head<2>()).norm() < kGoalRadius) return "goal";
  return PathOf(script, time_s);
}

LearningAssistant::LearningAssistant(const LearningAssistantOptions& options)
    : options_(options), learner_(options.learner) {
  options_.rule.Validate();
  if (options_.learner.scale.size() != kFrameDim) {
    throw InvalidArgument(
        fmt::format("LearningAssistantOptions::learner.scale: expected {} values, found {}",
                    kFrameDim, options_.learner.scale.size()));
  }
}

void LearningAssistant::BeginTrial(const TrialScript* partner) {
  partner_ = partner;
  samples_.clear();
  counts_ = {};
  answered_segment_node_ = -1;
  has_last_ = false;
}

void LearningAssistant::EndTrial() {
  learner_.Flush();
  partner_ = nullptr;
}

void LearningAssistant::Answer(const LearnerEvent& event, double time_s, AssistOutput* out) {
  const auto& nodes = learner_.tree().nodes();
  if (event.kind == LearnerEventKind::kLabelRequest) {
    ++counts_.label_requests;
    out->events.push_back("assistant: " + event.text);
    if (partner_ == nullptr || event.nodes.empty()) return;
    // The partner names what it is doing now: the node was recognised from
    // the frames of this very motion.
    const std::string label = PartnerPhase(*partner_, time_s);
    learner_.Label(event.nodes[0], label);
    ++counts_.labels;
    out->events.push_back(fmt::format("partner: node {} is '{}'", event.nodes[0], label));
    return;
  }
  if (event.query == QueryKind::kNone) return;
  ++counts_.queries;
  out->events.push_back("assistant: " + event.text);
  if (partner_ == nullptr) return;
  // The partner answers with the node it intends next: the top-level node
  // carrying the name of its next phase on the path it intends now.
  const std::string next = NextPhase(*partner_, time_s);
  for (const TreeNode& node : nodes) {
    if (node.parent == -1 && !next.empty() && node.label == next) {
      learner_.Answer(node.id);
      ++counts_.answers;
      answered_segment_node_ = event.nodes.empty() ? -1 : event.nodes[0];
      out->events.push_back(fmt::format("partner: next is node {} '{}'", node.id, next));
      return;
    }
  }
  out->events.push_back("partner: (no answer)");
}

AssistOutput LearningAssistant::Update(const Eigen::VectorXd& frame, double time_s) {
  AssistOutput out;
  const LearnerUpdate update = learner_.Push(frame);
  if (update.closed || update.current != answered_segment_node_) answered_segment_node_ = -1;
  for (const LearnerEvent& event : update.events) Answer(event, time_s, &out);

  PredictionSample sample{.time_s = time_s, .node = update.current};
  sample.x_m = sample.y_m = sample.std_x_m = sample.std_y_m = kNaN;
  if (update.prediction && update.current >= 0) {
    const Prediction& p = *update.prediction;
    sample.predicted = true;
    sample.x_m = p.mean(0);
    sample.y_m = p.mean(1);
    sample.std_x_m = std::sqrt(std::max(0.0, p.covariance(0, 0)));
    sample.std_y_m = std::sqrt(std::max(0.0, p.covariance(1, 1)));
    const ConfidenceRule& rule = options_.rule;
    const TreeNode& node = learner_.tree().nodes()[static_cast<size_t>(update.current)];
    const double vf_min = options_.learner.predict.min_velocity_factor;
    const double vf_max = options_.learner.predict.max_velocity_factor;
    const bool clamped =
        p.velocity_factor <= vf_min * (1 + 1e-9) || p.velocity_factor >= vf_max * (1 - 1e-9);
    const bool confirmed = !node.label.empty() || answered_segment_node_ == update.current;
    // The motion the frames show: the last two positions' velocity, and
    // where it leads over the prediction's horizon.
    const Eigen::Vector2d position = frame.head<2>();
    const Eigen::Vector2d velocity =
        has_last_ ? Eigen::Vector2d((position - last_position_) * kUpdateRateHz)
                  : Eigen::Vector2d::Zero();
    const double horizon_s = options_.learner.predict.horizon / kUpdateRateHz;
    const Eigen::Vector2d predicted_velocity = p.rate.head<2>() * kUpdateRateHz;
    // The gate tests where the model places the motion: with the observed
    // anchor the mean is the frame plus the model's displacement, which
    // agrees with the extrapolation by construction, so the gate reads the
    // model's own output mu(t_o) = mean - offset (docs/assist.md, "The
    // confidence rule"; the blend is read as it stands).
    const bool observed = options_.learner.predict.anchor == PredictionAnchor::kObserved;
    const Eigen::Vector2d placed =
        observed ? Eigen::Vector2d(p.mean.head<2>() - p.offset.head<2>()) : p.mean.head<2>();
    const bool agrees =
        has_last_ &&
        (placed - (position + velocity * horizon_s)).norm() <= rule.max_extrapolation_gap_m &&
        (predicted_velocity - velocity).norm() <= rule.max_velocity_gap_m_s;
    sample.active = options_.assist &&
                    Members(learner_.tree().nodes(), update.current) >= rule.min_members &&
                    (!rule.require_label_or_answer || confirmed) &&
                    std::max(sample.std_x_m, sample.std_y_m) <= rule.max_position_std_m &&
                    !(rule.refuse_clamped_velocity && clamped) && agrees;
    if (sample.active) {
      out.active = true;
      // Eq. 4 with Kp = 0 uses only the velocity; the pose matters only for
      // Kp > 0, and the frame has no yaw angle to predict (yaw 0).
      out.predicted.pose = Vector(p.mean(0), p.mean(1), 0.0);
      out.predicted.velocity = Vector(predicted_velocity(0), predicted_velocity(1), p.mean(5));
    }
  }
  last_position_ = frame.head<2>();
  has_last_ = true;
  samples_.push_back(sample);
  return out;
}

AssistOutput OracleAssistant::Update(const Eigen::VectorXd&, double time_s) {
  AssistOutput out;
  out.active = true;
  out.predicted = IntendedState(script_, time_s + horizon_s_);
  return out;
}

void ExperimentOptions::Validate() const {
  if (trials < 1) {
    throw InvalidArgument(
        fmt::format("ExperimentOptions::trials: expected >= 1, found {}", trials));
  }
  if (paths < 1 || paths > kPathCount) {
    throw InvalidArgument(
        fmt::format("ExperimentOptions::paths: expected 1 to {}, found {}", kPathCount, paths));
  }
  if (criterion_trials < 1 || criterion_trials > trials) {
    throw InvalidArgument(
        fmt::format("ExperimentOptions::criterion_trials: expected 1 to trials = {}, found {}",
                    trials, criterion_trials));
  }
  if (!std::isfinite(furcation_from_m) || !std::isfinite(furcation_to_m) ||
      furcation_from_m >= furcation_to_m) {
    throw InvalidArgument(fmt::format(
        "ExperimentOptions::furcation_from_m, furcation_to_m: expected finite from < to, found "
        "{:g}, {:g}",
        furcation_from_m, furcation_to_m));
  }
  variation.Validate();
  simulation.Validate();
  assistant.rule.Validate();
}

ExperimentResult RunExperiment(const ExperimentOptions& options) {
  options.Validate();
  ExperimentResult result;
  result.options = options;
  result.options.reporter = nullptr;
  const std::vector<TrialScript> scripts =
      MakeTrials(options.trials, options.paths, options.seed, options.variation);
  const int steps = options.simulation.control_steps_per_update;

  std::vector<TrialResult> passive;
  passive.push_back(SimulateTrial(scripts[0], nullptr, options.simulation));
  LearningAssistantOptions assistant_options = options.assistant;
  // The scale comes from the partner's first, unassisted run: before any
  // assistance, as a calibration walk would give it.
  if (assistant_options.learner.scale.size() == 0) {
    assistant_options.learner.scale = FrameScale(passive[0].frames);
  }
  // Seed 004's twist (section IV): the linear velocity, the positions
  // differenced, and the angular velocity the frame carries, per update; the
  // wrench is no velocity (docs/assist.md, "Prediction": the diagnosis).
  PredictOptions& predict = assistant_options.learner.predict;
  if (predict.twist_dimensions.empty() && predict.direct_twist_dimensions.empty()) {
    predict.twist_dimensions = {0, 1, 2};
    predict.direct_twist_dimensions = {3, 4, 5};
    predict.direct_twist_scale = 1.0 / kUpdateRateHz;
  }
  result.scale = assistant_options.learner.scale;
  LearningAssistant assistant(assistant_options);

  for (size_t i = 0; i < scripts.size(); ++i) {
    const TrialScript& script = scripts[i];
    const TrialResult unassisted =
        i == 0 ? std::move(passive[0]) : SimulateTrial(script, nullptr, options.simulation);
    OracleAssistant oracle(script, options.simulation.prediction_horizon_s);
    const TrialResult oracle_run = SimulateTrial(script, &oracle, options.simulation);
    assistant.BeginTrial(&script);
    const TrialResult assisted = SimulateTrial(script, &assistant, options.simulation);

    TrialRecord record;
    record.script = script;
    record.unassisted = Measure(unassisted, options);
    record.assisted = Measure(assisted, options);
    record.oracle = Measure(oracle_run, options);
    record.dialogue = assistant.counts();
    record.predictions = assistant.samples();
    for (const PredictionSample& s : record.predictions) record.active_updates += s.active ? 1 : 0;
    record.time_s = assisted.frame_times_s;
    for (Eigen::Index r = 0; r < assisted.frames.rows(); ++r) {
      record.x_m.push_back(assisted.frames(r, 0));
      record.y_m.push_back(assisted.frames(r, 1));
    }
    record.force_unassisted_n = ForceAtUpdates(unassisted, steps);
    record.force_assisted_n = ForceAtUpdates(assisted, steps);
    record.force_oracle_n = ForceAtUpdates(oracle_run, steps);
    assistant.EndTrial();
    result.trials.push_back(std::move(record));
    ProgressTo(options.reporter, "assist simulate: trials", static_cast<int64_t>(i + 1),
               static_cast<int64_t>(scripts.size()));
  }

  const auto& tree = assistant.learner().tree();
  result.tree.segments = tree.num_segments();
  for (const TreeNode& node : tree.nodes()) {
    result.tree.nodes.push_back({node.id, node.parent, Members(tree.nodes(), node.id), node.label});
  }
  const PrimitiveGraph& graph = tree.graph();
  for (const auto& [edge, count] : graph.counts()) {
    result.tree.edges.push_back(
        {edge.first, edge.second, count, graph.Probability(edge.first, edge.second)});
  }

  Criterion& c = result.criterion;
  c.trials = options.criterion_trials;
  for (size_t i = scripts.size() - static_cast<size_t>(c.trials); i < scripts.size(); ++i) {
    c.assisted_effort_n_s += result.trials[i].assisted.metrics.effort_n_s / c.trials;
    c.unassisted_effort_n_s += result.trials[i].unassisted.metrics.effort_n_s / c.trials;
    c.oracle_effort_n_s += result.trials[i].oracle.metrics.effort_n_s / c.trials;
  }
  c.holds = c.assisted_effort_n_s < c.unassisted_effort_n_s;
  return result;
}

}  // namespace apprentice::assist
