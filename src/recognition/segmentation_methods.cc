// SPDX-License-Identifier: Apache-2.0
// Decoders over whole trials: the classifier HMM of seed 001 §3.2 (with
// duration models) and the per-action Gaussian HMM network baseline.
// Design notes and measured figures: docs/drafts/decoders.md.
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

namespace apprentice::recognition {

namespace {

// Self-loop of the start chains of the Gaussian submodels (LeftToRightChain's default).
constexpr double kStartStay = 0.9;
// Start exit probability of a Gaussian submodel's inner states: small, so
// Baum–Welch can keep it small, but non-zero, so a labelled segment shorter
// than the chain stays possible (JIGSAWS has segments of a few frames).
constexpr double kStartInnerExit = 0.01;

// What the labelled runs of the training trials say: the action-level
// grammar counts and each action's run lengths.
struct RunCounts {
  Eigen::VectorXd first;                        // K: first labelled run of a trial
  Eigen::MatrixXd pairs;                        // K × K: run i directly followed by run j (no gap)
  std::vector<std::vector<int64_t>> durations;  // per action: run lengths in frames
  Eigen::VectorXd frames;                       // K: labelled frames per action
};

void CheckTrack(const LabelTrack& track, size_t trial, int32_t num_actions) {
  for (int64_t t = 0; t < track.num_frames(); ++t) {
    if (track[t] >= num_actions) {
      throw InvalidArgument(
          fmt::format("trial {} frame {}: expected an action id in [0, {}) or unlabelled, found {}",
                      trial, t, num_actions, track[t]));
    }
  }
}

// Seed 001 §3.2: transitions "calculated directly from the training data" as
// counts. A run is a maximal stretch of one label; an unlabelled frame ends
// it, and runs on both sides of a gap are not counted as a transition (nobody
// says what happened in between). The first labelled run of a trial counts
// for the initial distribution (a trial whose first labelled frame follows a
// gap still counts it: the unlabelled lead-in of JIGSAWS is not an action).
RunCounts CountRuns(std::span<const LabelTrack> truth, int32_t num_actions) {
  RunCounts c{Eigen::VectorXd::Zero(num_actions), Eigen::MatrixXd::Zero(num_actions, num_actions),
              std::vector<std::vector<int64_t>>(static_cast<size_t>(num_actions)),
              Eigen::VectorXd::Zero(num_actions)};
  for (const LabelTrack& track : truth) {
    const Segments runs = Segments::FromTrack(track);
    for (size_t s = 0; s < runs.size(); ++s) {
      const Segment& r = runs[s];
      c.durations[static_cast<size_t>(r.label)].push_back(r.length());
      c.frames(r.label) += static_cast<double>(r.length());
      if (s > 0 && runs[s - 1].end == r.start) c.pairs(runs[s - 1].label, r.label) += 1.0;
    }
    if (!runs.empty()) c.first(runs[0].label) += 1.0;
  }
  return c;
}

// The action-level grammar with pseudo-counts (a Dirichlet prior) on every
// allowed entry: initial and every j ≠ i. The diagonal stays 0: a repetition
// of an action is indistinguishable from a longer run here, and the duration
// model accounts for run lengths. There are no end probabilities: a trial may
// stop in any state (recordings are cut off mid-action, and a trial shorter
// than one action's chain must still decode), as in seed 001 §3.2, which has
// none. A row never left (pseudo-count 0, or one action) repeats the action.
models::NetworkGrammar GrammarFromCounts(const RunCounts& c, double pseudo_count) {
  const Eigen::Index k = c.first.size();
  models::NetworkGrammar g;
  g.initial = (c.first.array() + pseudo_count).matrix();
  g.initial /= g.initial.sum();
  g.transitions = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index i = 0; i < k; ++i) {
    for (Eigen::Index j = 0; j < k; ++j) {
      if (j != i) g.transitions(i, j) = c.pairs(i, j) + pseudo_count;
    }
    const double total = g.transitions.row(i).sum();
    if (total > 0.0) {
      g.transitions.row(i) /= total;
    } else {
      g.transitions(i, i) = 1.0;
    }
  }
  return g;
}

io::Json GrammarJson(const models::NetworkGrammar& g) {
  io::Json j;
  j["initial"] = io::VectorToJson(g.initial, "grammar initial");
  j["transitions"] = io::MatrixToJson(g.transitions, "grammar transitions");
  return j;
}

// Mean and (population) variance of run lengths.
struct DurationMoments {
  double mean = 0.0;
  double variance = 0.0;
  int64_t runs = 0;
};

DurationMoments Moments(std::span<const int64_t> durations) {
  DurationMoments m;
  m.runs = static_cast<int64_t>(durations.size());
  if (durations.empty()) return m;
  double sum = 0.0;
  for (int64_t d : durations) sum += static_cast<double>(d);
  m.mean = sum / static_cast<double>(durations.size());
  double squares = 0.0;
  for (int64_t d : durations) {
    const double e = static_cast<double>(d) - m.mean;
    squares += e * e;
  }
  m.variance = squares / static_cast<double>(durations.size());
  return m;
}

// One action's chain: n states in a row, each with self-loop p, entered at
// state 0 and left from state n − 1. Its duration is the sum of n geometric
// durations on {1, 2, …}: a negative binomial shifted by n, with
// mean n / (1 − p) and variance n p / (1 − p)².
struct ActionDuration {
  int states = 1;
  double self_loop = 0.0;
};

// Moment matching of mean m and variance v (Rabiner 1989 §IV.D uses
// state durations; the sum of n geometric durations is the classical way to
// get a peaked duration out of a plain HMM, e.g. Ostendorf et al. 1996):
//   v / m = p / (1 − p)  ⇒  p = v / (m + v),  n = m (1 − p) = m² / (m + v).
// n is rounded and clamped, then p = 1 − n / m re-matches the mean exactly.
ActionDuration MatchDuration(const DurationMoments& m, const DurationOptions& options) {
  ActionDuration d;
  const double mean = std::max(m.mean, 1.0);
  if (options.model == DurationModel::kGeometric) {
    d.states = 1;  // seed 001 as published: one state, mean 1 / (1 − p).
  } else {
    const double wanted = options.model == DurationModel::kLeftToRight
                              ? static_cast<double>(options.states_per_action)
                              : std::round(mean * mean / (mean + m.variance));
    // At most ⌊m (1 − min_self_loop)⌋ states, so p ≥ min_self_loop (header).
    const double cap = std::floor(mean * (1.0 - options.min_self_loop));
    double n = std::min(wanted, cap);
    if (options.model == DurationModel::kFitted) {
      n = std::min(n, static_cast<double>(options.max_states));
    }
    d.states = static_cast<int>(std::max(n, 1.0));
  }
  d.self_loop = std::max(0.0, 1.0 - static_cast<double>(d.states) / mean);
  return d;
}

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

void CheckNumActions(int32_t num_actions) {
  if (num_actions < 1) {
    throw InvalidArgument(fmt::format("expected at least 1 action, found {}", num_actions));
  }
}

void CheckPseudoCount(double value, const char* what) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw InvalidArgument(fmt::format("{} is {}, expected a finite number ≥ 0", what, value));
  }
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

struct ClassifierHmm::State {
  int32_t num_actions = 0;
  ClassifierHmmOptions options;
  models::NetworkGrammar grammar;
  std::vector<DurationMoments> moments;
  std::vector<ActionDuration> durations;
  std::vector<int32_t> state_action;  // flat state → action
  std::optional<models::NetworkTopology> topology;
  Eigen::MatrixXd confusion;  // K × K (kConfusion)
  Eigen::VectorXd priors;     // K (kScaledLikelihood)
  std::optional<models::ClassifierPosteriorEmission> confusion_emission;
  std::optional<models::ScaledPosteriorEmission> scaled_emission;
};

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

ClassifierHmm ClassifierHmm::Fit(std::span<const LabelTrack> truth,
                                 std::span<const FrameClassifierOutput> outputs,
                                 int32_t num_actions, const ClassifierHmmOptions& options) {
  CheckNumActions(num_actions);
  if (truth.size() != outputs.size()) {
    throw InvalidArgument(
        fmt::format("expected as many classifier outputs as trials ({}), found {}", truth.size(),
                    outputs.size()));
  }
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
  for (size_t i = 0; i < truth.size(); ++i) {
    CheckTrack(truth[i], i, num_actions);
    CheckOutput(outputs[i], truth[i].num_frames(), num_actions, options.emission,
                fmt::format("trial {}", i));
  }
  const RunCounts counts = CountRuns(truth, num_actions);
  if (counts.frames.sum() == 0.0) {
    throw InvalidArgument("no labelled frame in the training trials, expected at least one");
  }

  auto state = std::make_shared<State>();
  state->num_actions = num_actions;
  state->options = options;
  state->grammar = GrammarFromCounts(counts, options.transition_pseudo_count);

  // Durations: an action without a run in the training trials gets the
  // moments of all runs pooled (there is nothing better to go on).
  std::vector<int64_t> pooled;
  for (const auto& d : counts.durations) pooled.insert(pooled.end(), d.begin(), d.end());
  const DurationMoments pooled_moments = Moments(pooled);
  std::vector<models::StateChain> chains;
  for (int32_t k = 0; k < num_actions; ++k) {
    DurationMoments m = Moments(counts.durations[static_cast<size_t>(k)]);
    if (m.runs == 0) m = DurationMoments{pooled_moments.mean, pooled_moments.variance, 0};
    state->moments.push_back(m);
    state->durations.push_back(MatchDuration(m, dur));
    chains.push_back(DurationChain(state->durations.back()));
    for (int s = 0; s < state->durations.back().states; ++s) state->state_action.push_back(k);
  }
  state->topology.emplace(ActionNames(num_actions), std::move(chains), state->grammar);

  const double pc = options.emission_pseudo_count;
  if (options.emission == ClassifierEmissionKind::kConfusion) {
    // seed 001 §3.2: B = the classifier's confusion matrix, here counted on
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
    state->confusion = c;
    state->confusion_emission.emplace(c);
  } else {
    // Bourlard & Morgan 1994: priors = class frequencies of the labelled
    // training frames (the classifier's training data up to subsampling).
    Eigen::VectorXd priors = (counts.frames.array() + pc).matrix();
    for (Eigen::Index k = 0; k < num_actions; ++k) {
      if (!(priors(k) > 0.0)) {
        throw InvalidArgument(fmt::format(
            "action {} has no labelled training frame, expected some for its prior (or an "
            "emission pseudo-count > 0)",
            k));
      }
    }
    priors /= priors.sum();
    std::vector<int32_t> classes(static_cast<size_t>(num_actions));
    for (int32_t k = 0; k < num_actions; ++k) classes[static_cast<size_t>(k)] = k;
    state->priors = priors;
    state->scaled_emission.emplace(std::move(classes), priors);
  }
  return ClassifierHmm(std::move(state));
}

LabelTrack ClassifierHmm::Decode(const FrameClassifierOutput& output) const {
  const State& s = *state_;
  const int32_t k = s.num_actions;
  const bool scaled = s.options.emission == ClassifierEmissionKind::kScaledLikelihood;
  const int64_t frames =
      scaled ? output.probabilities.rows() : static_cast<int64_t>(output.decisions.size());
  CheckOutput(output, frames, k, s.options.emission, "decoded trial");
  if (frames == 0) return LabelTrack();
  // T × K log-likelihoods per action, then one column per flat state.
  models::LogLikelihoodMatrix per_action;
  if (scaled) {
    FrameMatrix q = output.probabilities;
    const double floor = s.options.probability_floor;
    // std::max keeps NaN (a missing frame) as NaN: (NaN < floor) is false.
    for (Eigen::Index t = 0; t < q.rows(); ++t) {
      for (Eigen::Index c = 0; c < q.cols(); ++c) q(t, c) = q(t, c) < floor ? floor : q(t, c);
    }
    s.scaled_emission->LogLikelihood(ConstFramesView(q.data(), q.rows(), q.cols()), per_action);
  } else {
    s.confusion_emission->LogLikelihood(output.decisions, per_action);
  }
  if (s.options.emission_weight != 1.0) per_action *= s.options.emission_weight;
  const auto n = static_cast<Eigen::Index>(s.state_action.size());
  models::LogLikelihoodMatrix flat(frames, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    flat.col(j) = per_action.col(s.state_action[static_cast<size_t>(j)]);
  }
  std::vector<int32_t> labels(static_cast<size_t>(frames));
  if (s.options.decode == DecodeRule::kPosterior) {
    // Posterior marginal decoding: argmax over actions of Σ_{states of the
    // action} γ(t, s) minimises the expected number of wrong frames (the
    // quantity frame accuracy counts), where Viterbi maximises the whole
    // path's probability. Ties go to the lowest action id.
    // ForwardBackward throws InvalidArgument itself when no path exists.
    const models::Posteriors post = models::ForwardBackward(s.topology->chain(), flat);
    Eigen::VectorXd marginal(k);
    for (Eigen::Index t = 0; t < frames; ++t) {
      marginal.setZero();
      for (Eigen::Index j = 0; j < n; ++j) {
        marginal(s.state_action[static_cast<size_t>(j)]) += post.gamma(t, j);
      }
      Eigen::Index best = 0;
      for (Eigen::Index a = 1; a < k; ++a) {
        if (marginal(a) > marginal(best)) best = a;
      }
      labels[static_cast<size_t>(t)] = static_cast<int32_t>(best);
    }
    return LabelTrack(std::move(labels));
  }
  const models::ViterbiPath path = models::Viterbi(s.topology->chain(), flat);
  if (path.states.empty()) {
    throw InvalidArgument(
        "the classifier output has probability 0 under the decoder (no path); use an emission "
        "pseudo-count or probability floor > 0");
  }
  for (size_t t = 0; t < labels.size(); ++t) {
    labels[t] = s.state_action[static_cast<size_t>(path.states[t])];
  }
  return LabelTrack(std::move(labels));
}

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

// ---------------------------------------------------------------------------
// GaussianHmmNetwork

namespace {

struct BicRow {
  int states = 0;
  double log_likelihood = 0.0;
  int64_t parameters = 0;
  double bic = 0.0;
  int updates = 0;
  bool converged = false;
};

template <class E>
struct ActionFit {
  std::vector<BicRow> rows;
  size_t best = 0;
  std::optional<models::Hmm<E>> model;
  int64_t segments = 0, frames = 0;
  std::string stopped;  // why the state range ended early ("" = it did not)
};

// The start chain of LeftToRightChain with exits added so the model composes
// (network.h): the last state leaves with 1 − stay instead of absorbing, and
// every inner state may leave with kStartInnerExit (taken from its forward
// share), so a segment shorter than the chain is possible. Zeros stay zeros
// under Baum–Welch, so the structure is kept.
models::StateChain WithExits(const models::StateChain& chain) {
  const Eigen::Index n = chain.num_states();
  Eigen::MatrixXd a = chain.transitions();
  Eigen::VectorXd exit = Eigen::VectorXd::Zero(n);
  for (Eigen::Index s = 0; s < n; ++s) {
    if (s + 1 == n) {
      a(s, s) = kStartStay;
      exit(s) = 1.0 - kStartStay;
    } else {
      const double forward = a.row(s).sum() - a(s, s);
      for (Eigen::Index e = s + 1; e < n; ++e) {
        a(s, e) *= (forward - kStartInnerExit) / forward;
      }
      exit(s) = kStartInnerExit;
    }
  }
  return models::StateChain(chain.initial(), std::move(a), std::move(exit));
}

// BIC over n ∈ [min_states, min(max_states, longest segment)] (seed 002
// §3.2 eq. 1, frames = the action's frames), each n from the uniform
// segmentation start (restart 0 of train::StartModel) and Baum–Welch. A state
// count whose start cannot be built (a state without frames, or fewer frames
// than mixture components) ends the range.
template <class E>
ActionFit<E> FitAction(std::span<const ConstFramesView> segments, int64_t longest,
                       const GaussianNetworkOptions& o, uint64_t seed) {
  ActionFit<E> fit;
  fit.segments = static_cast<int64_t>(segments.size());
  for (const auto& x : segments) fit.frames += x.rows();
  train::StartOptions start;
  start.topology = train::Topology::kLeftToRight;
  start.max_jump = o.max_jump;
  start.init.seed = seed;
  start.init.variance_floor = o.variance_floor;
  start.components = o.mixture_components;
  train::BaumWelchOptions bw;
  bw.max_iterations = o.iterations;
  bw.tolerance = o.tolerance;
  bw.emission.variance_floor = o.variance_floor;
  const int top = static_cast<int>(std::min<int64_t>(o.max_states, std::max<int64_t>(longest, 1)));
  std::vector<train::SelectionRow> selection;
  std::vector<models::Hmm<E>> models;
  for (int n = o.min_states; n <= std::max(top, o.min_states); ++n) {
    std::optional<models::Hmm<E>> initial;
    try {
      const models::Hmm<E> s = train::StartModel<E>(segments, n, start, 0);
      initial.emplace(WithExits(s.chain()), s.emission());
    } catch (const InvalidArgument& e) {
      if (n == o.min_states) throw;
      fit.stopped = fmt::format("{} states: {}", n, e.what());
      break;
    }
    train::BaumWelchResult<E> r = train::BaumWelch<E>(*initial, segments, bw);
    // The trace's last entry precedes the last update unless it converged.
    const double ll = train::Expectation<E>(r.model, segments).log_likelihood;
    BicRow row{n, ll, train::FreeParameters(r.model), 0.0, r.updates, r.converged};
    row.bic = train::Bic(ll, row.parameters, fit.frames);
    fit.rows.push_back(row);
    train::SelectionRow sel;
    sel.states = n;
    sel.log_likelihood = ll;
    sel.parameters = row.parameters;
    sel.bic = row.bic;
    sel.aic = train::Aic(ll, row.parameters);
    selection.push_back(sel);
    models.push_back(std::move(r.model));
  }
  fit.best = train::BestRow(selection, train::Criterion::kBic);
  fit.model.emplace(std::move(models[fit.best]));
  return fit;
}

}  // namespace

struct GaussianHmmNetwork::State {
  int32_t num_actions = 0;
  Eigen::Index dimensions = 0;
  GaussianNetworkOptions options;
  models::NetworkGrammar grammar;
  std::vector<DurationMoments> moments;
  std::vector<std::vector<BicRow>> bic;
  std::vector<size_t> best;
  std::vector<int64_t> segments, frames;
  std::vector<std::string> stopped;
  /// Submodel → action id: the actions with labelled frames in the training
  /// trials. An action without any (a gesture only the held-out subject
  /// performed) has no submodel and is never decoded — there is nothing to
  /// fit it to, and leaving it out is what a per-action classifier does too.
  std::vector<int32_t> network_actions;
  std::optional<models::Network<models::GaussianDiagEmission>> diagonal;
  std::optional<models::Network<models::GaussianMixtureDiagEmission>> mixture;
};

GaussianHmmNetwork::GaussianHmmNetwork(std::shared_ptr<const State> state)
    : state_(std::move(state)) {}

namespace {

template <class E>
models::Network<E> FitNetwork(const std::vector<std::vector<ConstFramesView>>& per_action,
                              const std::vector<int64_t>& longest, GaussianHmmNetwork::State& s) {
  const auto k = static_cast<int64_t>(per_action.size());
  std::vector<std::optional<ActionFit<E>>> fits(static_cast<size_t>(k));
  std::vector<std::exception_ptr> errors(static_cast<size_t>(k));
  int64_t done = 0;
  // One action per iteration; every fit depends on its own data and seed
  // only (nested E-steps keep their fixed chunking), so the result is the
  // same for any thread count.
#pragma omp parallel for schedule(dynamic, 1) if (k > 1)
  for (int64_t a = 0; a < k; ++a) {
    try {
      const int32_t action = s.network_actions[static_cast<size_t>(a)];
      fits[static_cast<size_t>(a)] =
          FitAction<E>(per_action[static_cast<size_t>(a)], longest[static_cast<size_t>(a)],
                       s.options, train::RestartSeed(s.options.seed, action));
    } catch (...) {
      errors[static_cast<size_t>(a)] = std::current_exception();
    }
#pragma omp critical(apprentice_gaussian_network_progress)
    {
      done += 1;
      ProgressTo(s.options.reporter, "gaussian-network", done, k);
    }
  }
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  std::vector<models::Submodel<E>> parts;
  for (int64_t a = 0; a < k; ++a) {
    ActionFit<E>& f = *fits[static_cast<size_t>(a)];
    s.bic.push_back(f.rows);
    s.best.push_back(f.best);
    s.segments.push_back(f.segments);
    s.frames.push_back(f.frames);
    s.stopped.push_back(f.stopped);
    parts.push_back(models::Submodel<E>{
        fmt::format("action{}", s.network_actions[static_cast<size_t>(a)]), std::move(*f.model)});
  }
  return models::Network<E>(std::move(parts), s.grammar);
}

}  // namespace

GaussianHmmNetwork GaussianHmmNetwork::Fit(std::span<const FrameMatrix> features,
                                           std::span<const LabelTrack> truth, int32_t num_actions,
                                           const GaussianNetworkOptions& options) {
  CheckNumActions(num_actions);
  if (features.size() != truth.size()) {
    throw InvalidArgument(
        fmt::format("expected as many label tracks as feature trials ({}), found {}",
                    features.size(), truth.size()));
  }
  if (features.empty()) throw InvalidArgument("no training trials, expected at least one");
  const GaussianNetworkOptions& o = options;
  if (o.min_states < 1 || o.max_states < o.min_states || o.max_jump < 1 || o.iterations < 1 ||
      o.mixture_components < 1) {
    throw InvalidArgument(fmt::format(
        "states [{}, {}], max jump {}, iterations {}, mixture components {}: expected 1 ≤ min ≤ "
        "max and the others ≥ 1",
        o.min_states, o.max_states, o.max_jump, o.iterations, o.mixture_components));
  }
  if (!(o.variance_floor > 0.0) || !std::isfinite(o.variance_floor)) {
    throw InvalidArgument(
        fmt::format("variance floor is {}, expected a finite number > 0", o.variance_floor));
  }
  CheckPseudoCount(o.transition_pseudo_count, "transition pseudo-count");
  const Eigen::Index dims = features[0].cols();
  if (dims < 1) throw InvalidArgument("trial 0 has 0 feature columns, expected at least 1");
  for (size_t i = 0; i < features.size(); ++i) {
    if (features[i].cols() != dims) {
      throw InvalidArgument(
          fmt::format("trial {}: expected {} feature columns (as trial 0), found {}", i, dims,
                      features[i].cols()));
    }
    if (features[i].rows() != truth[i].num_frames()) {
      throw InvalidArgument(fmt::format("trial {}: expected {} labels (one per frame), found {}", i,
                                        features[i].rows(), truth[i].num_frames()));
    }
    CheckTrack(truth[i], i, num_actions);
  }
  const RunCounts counts = CountRuns(truth, num_actions);
  std::vector<std::vector<ConstFramesView>> per_action(static_cast<size_t>(num_actions));
  std::vector<int64_t> longest(static_cast<size_t>(num_actions), 0);
  for (size_t i = 0; i < truth.size(); ++i) {
    for (const Segment& r : Segments::FromTrack(truth[i])) {
      per_action[static_cast<size_t>(r.label)].emplace_back(features[i].row(r.start).data(),
                                                            r.length(), dims);
      longest[static_cast<size_t>(r.label)] =
          std::max(longest[static_cast<size_t>(r.label)], r.length());
    }
  }
  auto state = std::make_shared<State>();
  for (int32_t a = 0; a < num_actions; ++a) {
    if (!per_action[static_cast<size_t>(a)].empty()) state->network_actions.push_back(a);
  }
  if (state->network_actions.empty()) {
    throw InvalidArgument("the training trials have no labelled frame, expected at least one");
  }
  // The network over the present actions only: their runs, and the grammar
  // counted between them (a transition into an absent action cannot occur).
  const auto present = static_cast<Eigen::Index>(state->network_actions.size());
  std::vector<std::vector<ConstFramesView>> present_runs;
  std::vector<int64_t> present_longest;
  RunCounts present_counts;
  present_counts.first.resize(present);
  present_counts.pairs.resize(present, present);
  for (Eigen::Index i = 0; i < present; ++i) {
    const auto a = static_cast<size_t>(state->network_actions[static_cast<size_t>(i)]);
    present_runs.push_back(per_action[a]);
    present_longest.push_back(longest[a]);
    present_counts.first(i) = counts.first(static_cast<Eigen::Index>(a));
    for (Eigen::Index j = 0; j < present; ++j) {
      present_counts.pairs(i, j) =
          counts.pairs(static_cast<Eigen::Index>(a),
                       static_cast<Eigen::Index>(state->network_actions[static_cast<size_t>(j)]));
    }
    state->moments.push_back(Moments(counts.durations[a]));
  }
  state->num_actions = num_actions;
  state->dimensions = dims;
  state->options = options;  // the reporter is dropped after fitting
  state->grammar = GrammarFromCounts(present_counts, options.transition_pseudo_count);
  State& s = *state;
  if (options.emission == GaussianEmissionKind::kDiagonal) {
    s.diagonal.emplace(FitNetwork<models::GaussianDiagEmission>(present_runs, present_longest, s));
  } else {
    s.mixture.emplace(
        FitNetwork<models::GaussianMixtureDiagEmission>(present_runs, present_longest, s));
  }
  s.options.reporter = nullptr;  // not kept: the model outlives the call
  return GaussianHmmNetwork(std::move(state));
}

LabelTrack GaussianHmmNetwork::Decode(ConstFramesView features) const {
  const State& s = *state_;
  if (features.cols() != s.dimensions) {
    throw InvalidArgument(fmt::format("expected {} feature columns (as in training), found {}",
                                      s.dimensions, features.cols()));
  }
  if (features.rows() == 0) return LabelTrack();
  const models::ViterbiPath path =
      s.diagonal ? s.diagonal->hmm().Decode(features) : s.mixture->hmm().Decode(features);
  if (path.states.empty()) {
    throw InvalidArgument("the trial has probability 0 under the network (no path)");
  }
  const models::NetworkTopology& topology =
      s.diagonal ? s.diagonal->topology() : s.mixture->topology();
  std::vector<int32_t> labels(path.states.size());
  for (size_t t = 0; t < labels.size(); ++t) {
    const int32_t submodel = topology.origins()[static_cast<size_t>(path.states[t])].submodel;
    labels[t] = s.network_actions[static_cast<size_t>(submodel)];
  }
  return LabelTrack(std::move(labels));
}

io::Json GaussianHmmNetwork::Describe() const {
  const State& s = *state_;
  io::Json j;
  j["kind"] = "gaussian_hmm_network";
  j["emission"] = s.diagonal ? "diagonal" : "mixture_diagonal";
  if (s.mixture) j["mixture_components"] = s.options.mixture_components;
  j["dimensions"] = s.dimensions;
  j["max_jump"] = s.options.max_jump;
  j["seed"] = s.options.seed;
  j["grammar"] = GrammarJson(s.grammar);
  io::Json actions = io::Json::array();
  io::Json absent = io::Json::array();
  for (int32_t k = 0, i = 0; k < s.num_actions; ++k) {
    if (i < static_cast<int32_t>(s.network_actions.size()) &&
        s.network_actions[static_cast<size_t>(i)] == k) {
      ++i;
    } else {
      absent.push_back(k);
    }
  }
  for (size_t ku = 0; ku < s.network_actions.size(); ++ku) {
    io::Json a;
    a["id"] = s.network_actions[ku];
    a["segments"] = s.segments[ku];
    a["frames"] = s.frames[ku];
    a["mean_duration"] = io::FiniteNumber(s.moments[ku].mean, "mean duration");
    a["states"] = s.bic[ku][s.best[ku]].states;
    io::Json table = io::Json::array();
    for (const BicRow& r : s.bic[ku]) {
      io::Json row;
      row["states"] = r.states;
      row["log_likelihood"] = io::FiniteNumber(r.log_likelihood, "log-likelihood");
      row["parameters"] = r.parameters;
      row["bic"] = io::FiniteNumber(r.bic, "BIC");
      row["updates"] = r.updates;
      row["converged"] = r.converged;
      table.push_back(std::move(row));
    }
    a["bic"] = std::move(table);
    if (!s.stopped[ku].empty()) a["range_stopped"] = s.stopped[ku];
    actions.push_back(std::move(a));
  }
  j["actions"] = std::move(actions);
  if (!absent.empty()) j["absent_actions"] = std::move(absent);
  return j;
}

}  // namespace apprentice::recognition
