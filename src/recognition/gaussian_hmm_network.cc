// SPDX-License-Identifier: Apache-2.0
// The per-action Gaussian HMM network baseline over whole trials. Design
// notes and measured figures: docs/recognition.md section 4.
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
#include "apprentice/core/parallel.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/network.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/restarts.h"
#include "apprentice/train/selection.h"

#include "action_grammar.h"

namespace apprentice::recognition {

using namespace internal;

namespace {

// Self-loop of the start chains of the Gaussian submodels (LeftToRightChain's default).
constexpr double kStartStay = 0.9;
// Start exit probability of a Gaussian submodel's inner states: small, so
// Baum-Welch can keep it small, but non-zero, so a labelled segment shorter
// than the chain stays possible (JIGSAWS has segments of a few frames).
constexpr double kStartInnerExit = 0.01;

}  // namespace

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
// (network.h): the last state leaves with 1 - stay instead of absorbing, and
// every inner state may leave with kStartInnerExit (taken from its forward
// share), so a segment shorter than the chain is possible. Zeros stay zeros
// under Baum-Welch, so the structure is kept.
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

// BIC over n  in  [min_states, min(max_states, longest segment)] (seed 002
// section 3.2 eq. 1, frames = the action's frames), each n from the uniform
// segmentation start (restart 0 of train::StartModel) and Baum-Welch. A state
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
  /// Submodel -> action id: the actions with labelled frames in the training
  /// trials. An action without any (a gesture only the held-out subject
  /// performed) has no submodel and is never decoded -- there is nothing to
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
  // One action per iteration; every fit depends on its own data and seed
  // only (nested E-steps keep their fixed chunking), so the result is the
  // same for any thread count.
  ParallelFor(
      k, 0,
      [&](int64_t a) {
        const int32_t action = s.network_actions[static_cast<size_t>(a)];
        fits[static_cast<size_t>(a)] =
            FitAction<E>(per_action[static_cast<size_t>(a)], longest[static_cast<size_t>(a)],
                         s.options, train::RestartSeed(s.options.seed, action));
      },
      ProgressOf(s.options.reporter, "gaussian-network", k));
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
