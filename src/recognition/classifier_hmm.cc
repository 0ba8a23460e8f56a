// SPDX-License-Identifier: Apache-2.0
// The classifier HMM of seed 001 section 3.2 over whole trials, with duration
// models. Design notes and measured figures: docs/recognition.md section 4.
#include "apprentice/recognition/segmentation_methods.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/network.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/restarts.h"
#include "apprentice/train/selection.h"

#include "action_grammar.h"
#include "classifier_hmm_state.h"

namespace apprentice::recognition {

using namespace internal;

namespace {

models::StateChain DurationChain(const ActionDuration& d) {
  const Eigen::Index n = d.states;
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(n);
  initial(0) = 1.0;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd exit = Eigen::VectorXd::Zero(n);
  for (Eigen::Index s = 0; s < n; ++s) {
    a(s, s) = d.self_loop;
    if (s + 1 < n) {
      a(s, s + 1) = 1.0 - d.self_loop;
    } else {
      exit(s) = 1.0 - d.self_loop;
    }
  }
  return models::StateChain(std::move(initial), std::move(a), std::move(exit));
}

std::vector<std::string> ActionNames(int32_t num_actions) {
  std::vector<std::string> names;
  for (int32_t k = 0; k < num_actions; ++k) names.push_back(fmt::format("action{}", k));
  return names;
}

const char* DurationName(DurationModel m) {
  switch (m) {
    case DurationModel::kGeometric:
      return "geometric";
    case DurationModel::kLeftToRight:
      return "left_to_right";
    case DurationModel::kFitted:
      return "fitted";
  }
  return "unknown";
}

}  // namespace

// ---------------------------------------------------------------------------
// ClassifierHmm

const char* DecodeRuleName(DecodeRule rule) {
  return rule == DecodeRule::kViterbi ? "viterbi" : "posterior";
}

ClassifierHmm::ClassifierHmm(std::shared_ptr<const State> state) : state_(std::move(state)) {}

namespace {

void CheckOutput(const FrameClassifierOutput& out, int64_t frames, int32_t num_actions,
                 ClassifierEmissionKind kind, const std::string& where) {
  const bool scaled = kind == ClassifierEmissionKind::kScaledLikelihood;
  if (!(scaled && out.decisions.empty()) && static_cast<int64_t>(out.decisions.size()) != frames) {
    throw InvalidArgument(
        fmt::format("{}: expected {} classifier decisions (one per frame), found {}", where, frames,
                    out.decisions.size()));
  }
  for (size_t t = 0; t < out.decisions.size(); ++t) {
    if (out.decisions[t] < -1 || out.decisions[t] >= num_actions) {
      throw InvalidArgument(
          fmt::format("{} frame {}: expected a decision in [0, {}) or −1, found {}", where, t,
                      num_actions, out.decisions[t]));
    }
  }
  if (scaled) {
    if (out.probabilities.rows() != frames || out.probabilities.cols() != num_actions) {
      throw InvalidArgument(fmt::format(
          "{}: the scaled-likelihood emission needs {}×{} class probabilities, found {}×{}", where,
          frames, num_actions, out.probabilities.rows(), out.probabilities.cols()));
    }
  }
}

}  // namespace

namespace {

// The decoder of fitted (or read) parameters: the duration chains composed by
// the grammar into one network, and the emission. Fit and FromParameters both
// build through here, so a decoder read back from a file is the fitted one.
std::shared_ptr<const ClassifierHmm::State> AssembleState(
    int32_t num_actions, const ClassifierHmmOptions& options, models::NetworkGrammar grammar,
    std::vector<DurationMoments> moments, std::vector<ActionDuration> durations,
    Eigen::MatrixXd confusion, Eigen::VectorXd priors) {
  auto state = std::make_shared<ClassifierHmm::State>();
  state->num_actions = num_actions;
  state->options = options;
  state->grammar = std::move(grammar);
  state->moments = std::move(moments);
  state->durations = std::move(durations);
  std::vector<models::StateChain> chains;
  for (int32_t k = 0; k < num_actions; ++k) {
    const ActionDuration& d = state->durations[static_cast<size_t>(k)];
    chains.push_back(DurationChain(d));
    for (int s = 0; s < d.states; ++s) state->state_action.push_back(k);
  }
  state->topology.emplace(ActionNames(num_actions), std::move(chains), state->grammar);
  if (options.emission == ClassifierEmissionKind::kConfusion) {
    state->confusion = std::move(confusion);
    state->confusion_emission.emplace(state->confusion);
  } else {
    std::vector<int32_t> classes(static_cast<size_t>(num_actions));
    for (int32_t k = 0; k < num_actions; ++k) classes[static_cast<size_t>(k)] = k;
    state->priors = std::move(priors);
    // The floor lives in the emission (its log max(q, floor)); the weight is
    // applied in StateLogLikelihoods to both kinds alike.
    state->scaled_emission.emplace(std::move(classes), state->priors, 1.0,
                                   options.probability_floor);
  }
  return state;
}

void CheckOptions(const ClassifierHmmOptions& options) {
  CheckPseudoCount(options.transition_pseudo_count, "transition pseudo-count");
  CheckPseudoCount(options.emission_pseudo_count, "emission pseudo-count");
  if (!(options.emission_weight > 0.0) || !std::isfinite(options.emission_weight)) {
    throw InvalidArgument(fmt::format("emission weight is {}, expected a finite number > 0",
                                      options.emission_weight));
  }
  if (!(options.probability_floor >= 0.0 && options.probability_floor < 1.0)) {
    throw InvalidArgument(fmt::format("probability floor is {}, expected a number in [0, 1)",
                                      options.probability_floor));
  }
  const DurationOptions& dur = options.duration;
  if (dur.states_per_action < 1 || dur.max_states < 1) {
    throw InvalidArgument(
        fmt::format("duration states per action {} and max states {}, expected both ≥ 1",
                    dur.states_per_action, dur.max_states));
  }
  if (!(dur.min_self_loop >= 0.0 && dur.min_self_loop < 1.0)) {
    throw InvalidArgument(
        fmt::format("minimum self-loop is {}, expected a number in [0, 1)", dur.min_self_loop));
  }
}

}  // namespace

ClassifierHmm ClassifierHmm::Fit(std::span<const LabelTrack> truth,
                                 std::span<const FrameClassifierOutput> outputs,
                                 int32_t num_actions, const ClassifierHmmOptions& options) {
  CheckNumActions(num_actions);
  if (truth.size() != outputs.size()) {
    throw InvalidArgument(
        fmt::format("expected as many classifier outputs as trials ({}), found {}", truth.size(),
                    outputs.size()));
  }
  CheckOptions(options);
  const DurationOptions& dur = options.duration;
  for (size_t i = 0; i < truth.size(); ++i) {
    CheckTrack(truth[i], i, num_actions);
    CheckOutput(outputs[i], truth[i].num_frames(), num_actions, options.emission,
                fmt::format("trial {}", i));
  }
  const RunCounts counts = CountRuns(truth, num_actions);
  if (counts.frames.sum() == 0.0) {
    throw InvalidArgument("no labelled frame in the training trials, expected at least one");
  }

  const models::NetworkGrammar grammar = GrammarFromCounts(counts, options.transition_pseudo_count);

  // Durations: an action without a run in the training trials gets the
  // moments of all runs pooled (there is nothing better to go on).
  std::vector<int64_t> pooled;
  for (const auto& d : counts.durations) pooled.insert(pooled.end(), d.begin(), d.end());
  const DurationMoments pooled_moments = Moments(pooled);
  std::vector<DurationMoments> moments;
  std::vector<ActionDuration> durations;
  for (int32_t k = 0; k < num_actions; ++k) {
    DurationMoments m = Moments(counts.durations[static_cast<size_t>(k)]);
    if (m.runs == 0) m = DurationMoments{pooled_moments.mean, pooled_moments.variance, 0};
    moments.push_back(m);
    durations.push_back(MatchDuration(m, dur));
  }

  const double pc = options.emission_pseudo_count;
  Eigen::MatrixXd confusion;
  Eigen::VectorXd priors;
  if (options.emission == ClassifierEmissionKind::kConfusion) {
    // seed 001 section 3.2: B = the classifier's confusion matrix, here counted on
    // out-of-fold decisions (labelled frames with a decision only).
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(num_actions, num_actions);
    for (size_t i = 0; i < truth.size(); ++i) {
      for (int64_t t = 0; t < truth[i].num_frames(); ++t) {
        const int32_t d = outputs[i].decisions[static_cast<size_t>(t)];
        if (truth[i][t] != kUnlabelled && d >= 0) c(truth[i][t], d) += 1.0;
      }
    }
    c.array() += pc;
    for (Eigen::Index k = 0; k < num_actions; ++k) {
      const double total = c.row(k).sum();
      if (total > 0.0) {
        c.row(k) /= total;
      } else {
        // No decision on a labelled frame of this action and no pseudo-count:
        // uniform (uninformative) rather than an invalid zero row.
        c.row(k).setConstant(1.0 / num_actions);
      }
    }
    confusion = std::move(c);
  } else {
    // Bourlard & Morgan 1994: priors = class frequencies of the labelled
    // training frames (the classifier's training data up to subsampling).
    priors = (counts.frames.array() + pc).matrix();
    for (Eigen::Index k = 0; k < num_actions; ++k) {
      if (!(priors(k) > 0.0)) {
        throw InvalidArgument(fmt::format(
            "action {} has no labelled training frame, expected some for its prior (or an "
            "emission pseudo-count > 0)",
            k));
      }
    }
    priors /= priors.sum();
  }
  return ClassifierHmm(AssembleState(num_actions, options, grammar, std::move(moments),
                                     std::move(durations), std::move(confusion),
                                     std::move(priors)));
}

namespace internal {

models::LogLikelihoodMatrix StateLogLikelihoods(const ClassifierHmm::State& s,
                                                const FrameClassifierOutput& output) {
  const int32_t k = s.num_actions;
  const bool scaled = s.options.emission == ClassifierEmissionKind::kScaledLikelihood;
  const int64_t frames =
      scaled ? output.probabilities.rows() : static_cast<int64_t>(output.decisions.size());
  CheckOutput(output, frames, k, s.options.emission, "decoded trial");
  const auto n = static_cast<Eigen::Index>(s.state_action.size());
  models::LogLikelihoodMatrix flat(frames, n);
  if (frames == 0) return flat;
  // T x K log-likelihoods per action, then one column per flat state.
  models::LogLikelihoodMatrix per_action;
  if (scaled) {
    const FrameMatrix& q = output.probabilities;
    s.scaled_emission->LogLikelihood(ConstFramesView(q.data(), q.rows(), q.cols()), per_action);
  } else {
    s.confusion_emission->LogLikelihood(output.decisions, per_action);
  }
  if (s.options.emission_weight != 1.0) per_action *= s.options.emission_weight;
  for (Eigen::Index j = 0; j < n; ++j) {
    flat.col(j) = per_action.col(s.state_action[static_cast<size_t>(j)]);
  }
  return flat;
}

}  // namespace internal

FrameMatrix ClassifierHmm::ActionPosteriors(const FrameClassifierOutput& output) const {
  const State& s = *state_;
  const models::LogLikelihoodMatrix flat = StateLogLikelihoods(s, output);
  const Eigen::Index frames = flat.rows(), n = flat.cols();
  FrameMatrix marginal = FrameMatrix::Zero(frames, s.num_actions);
  if (frames == 0) return marginal;
  // ForwardBackward throws InvalidArgument itself when no path exists.
  const models::Posteriors post = models::ForwardBackward(s.topology->chain(), flat);
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index j = 0; j < n; ++j) {
      marginal(t, s.state_action[static_cast<size_t>(j)]) += post.gamma(t, j);
    }
  }
  return marginal;
}

LabelTrack ClassifierHmm::Decode(const FrameClassifierOutput& output) const {
  const State& s = *state_;
  const int32_t k = s.num_actions;
  if (s.options.decode == DecodeRule::kPosterior) {
    // Posterior marginal decoding: argmax over actions of Sigma_{states of the
    // action} gamma(t, s) minimises the expected number of wrong frames (the
    // quantity frame accuracy counts), where Viterbi maximises the whole
    // path's probability. Ties go to the lowest action id.
    const FrameMatrix marginal = ActionPosteriors(output);
    std::vector<int32_t> labels(static_cast<size_t>(marginal.rows()));
    for (Eigen::Index t = 0; t < marginal.rows(); ++t) {
      Eigen::Index best = 0;
      for (Eigen::Index a = 1; a < k; ++a) {
        if (marginal(t, a) > marginal(t, best)) best = a;
      }
      labels[static_cast<size_t>(t)] = static_cast<int32_t>(best);
    }
    return LabelTrack(std::move(labels));
  }
  const models::LogLikelihoodMatrix flat = StateLogLikelihoods(s, output);
  if (flat.rows() == 0) return LabelTrack();
  const models::ViterbiPath path = models::Viterbi(s.topology->chain(), flat);
  if (path.states.empty()) {
    throw InvalidArgument(
        "the classifier output has probability 0 under the decoder (no path); use an emission "
        "pseudo-count or probability floor > 0");
  }
  std::vector<int32_t> labels(static_cast<size_t>(flat.rows()));
  for (size_t t = 0; t < labels.size(); ++t) {
    labels[t] = s.state_action[static_cast<size_t>(path.states[t])];
  }
  return LabelTrack(std::move(labels));
}

ClassifierHmmParameters ClassifierHmm::Parameters() const {
  const State& s = *state_;
  ClassifierHmmParameters p;
  p.num_actions = s.num_actions;
  p.options = s.options;
  p.initial = s.grammar.initial;
  p.transitions = s.grammar.transitions;
  for (int32_t k = 0; k < s.num_actions; ++k) {
    const auto& m = s.moments[static_cast<size_t>(k)];
    const auto& d = s.durations[static_cast<size_t>(k)];
    p.actions.push_back({.states = d.states,
                         .self_loop = d.self_loop,
                         .runs = m.runs,
                         .mean_duration = m.mean,
                         .duration_variance = m.variance});
  }
  p.confusion = s.confusion;
  p.priors = s.priors;
  return p;
}

ClassifierHmm ClassifierHmm::FromParameters(const ClassifierHmmParameters& p) {
  CheckNumActions(p.num_actions);
  CheckOptions(p.options);
  const Eigen::Index k = p.num_actions;
  if (p.actions.size() != static_cast<size_t>(k)) {
    throw InvalidArgument(
        fmt::format("actions: expected {} (one per action), found {}", k, p.actions.size()));
  }
  std::vector<DurationMoments> moments;
  std::vector<ActionDuration> durations;
  int64_t total_states = 0;
  for (size_t a = 0; a < p.actions.size(); ++a) {
    const auto& x = p.actions[a];
    if (x.states < 1 || x.states > kMaxClassifierHmmStates - total_states) {
      throw InvalidArgument(fmt::format(
          "action {}: expected at least 1 duration state and at most {} states in all, found {}", a,
          kMaxClassifierHmmStates, x.states));
    }
    total_states += x.states;
    if (!(x.self_loop >= 0.0 && x.self_loop < 1.0)) {
      throw InvalidArgument(
          fmt::format("action {}: expected a self-loop in [0, 1), found {}", a, x.self_loop));
    }
    if (x.runs < 0 || !std::isfinite(x.mean_duration) || !std::isfinite(x.duration_variance)) {
      throw InvalidArgument(fmt::format(
          "action {}: expected runs >= 0 and a finite mean and variance of the duration", a));
    }
    moments.push_back({x.mean_duration, x.duration_variance, x.runs});
    durations.push_back({x.states, x.self_loop});
  }
  models::NetworkGrammar grammar{.initial = p.initial, .transitions = p.transitions};
  models::CheckGrammar(grammar, k, "classifier HMM grammar");
  if (p.options.emission == ClassifierEmissionKind::kConfusion) {
    if (p.confusion.rows() != k || p.confusion.cols() != k) {
      throw InvalidArgument(fmt::format("confusion: expected {}x{}, found {}x{}", k, k,
                                        p.confusion.rows(), p.confusion.cols()));
    }
  } else {
    if (p.priors.size() != k || !(p.priors.array() > 0.0).all() ||
        !(std::abs(p.priors.sum() - 1.0) <= 1e-9)) {
      throw InvalidArgument(
          fmt::format("priors: expected {} positive probabilities summing to 1, found {} values", k,
                      p.priors.size()));
    }
  }
  // The emissions check the confusion rows (probability vectors within 1e-9).
  return ClassifierHmm(AssembleState(p.num_actions, p.options, std::move(grammar),
                                     std::move(moments), std::move(durations), p.confusion,
                                     p.priors));
}

const ClassifierHmm::State& ClassifierHmm::state() const { return *state_; }
int32_t ClassifierHmm::num_actions() const { return state_->num_actions; }
const ClassifierHmmOptions& ClassifierHmm::options() const { return state_->options; }

io::Json ClassifierHmm::Describe() const {
  const State& s = *state_;
  io::Json j;
  j["kind"] = "classifier_hmm";
  j["emission"] =
      s.options.emission == ClassifierEmissionKind::kConfusion ? "confusion" : "scaled_likelihood";
  j["duration_model"] = DurationName(s.options.duration.model);
  j["decode"] = DecodeRuleName(s.options.decode);
  j["emission_weight"] = io::FiniteNumber(s.options.emission_weight, "emission weight");
  j["transition_pseudo_count"] =
      io::FiniteNumber(s.options.transition_pseudo_count, "transition pseudo-count");
  j["emission_pseudo_count"] =
      io::FiniteNumber(s.options.emission_pseudo_count, "emission pseudo-count");
  j["states"] = s.state_action.size();
  j["grammar"] = GrammarJson(s.grammar);
  io::Json actions = io::Json::array();
  for (int32_t k = 0; k < s.num_actions; ++k) {
    const auto& m = s.moments[static_cast<size_t>(k)];
    const auto& d = s.durations[static_cast<size_t>(k)];
    io::Json a;
    a["id"] = k;
    a["runs"] = m.runs;
    a["mean_duration"] = io::FiniteNumber(m.mean, "mean duration");
    a["duration_variance"] = io::FiniteNumber(m.variance, "duration variance");
    a["states"] = d.states;
    a["self_loop"] = io::FiniteNumber(d.self_loop, "self-loop");
    actions.push_back(std::move(a));
  }
  j["actions"] = std::move(actions);
  if (s.confusion_emission) {
    j["confusion"] = io::MatrixToJson(s.confusion, "confusion");
  } else {
    j["priors"] = io::VectorToJson(s.priors, "priors");
  }
  return j;
}

}  // namespace apprentice::recognition
