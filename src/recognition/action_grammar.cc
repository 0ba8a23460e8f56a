// SPDX-License-Identifier: Apache-2.0
// The action-level grammar of the whole-trial decoders (action_grammar.h).
#include "action_grammar.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::recognition::internal {

void CheckTrack(const LabelTrack& track, size_t trial, int32_t num_actions) {
  for (int64_t t = 0; t < track.num_frames(); ++t) {
    if (track[t] >= num_actions) {
      throw InvalidArgument(
          fmt::format("trial {} frame {}: expected an action id in [0, {}) or unlabelled, found {}",
                      trial, t, num_actions, track[t]));
    }
  }
}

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

// Moment matching of mean m and variance v (Rabiner 1989 section IV.D uses
// state durations; the sum of n geometric durations is the classical way to
// get a peaked duration out of a plain HMM, e.g. Ostendorf et al. 1996):
//   v / m = p / (1 - p)  =>  p = v / (m + v),  n = m (1 - p) = m^2 / (m + v).
// n is rounded and clamped, then p = 1 - n / m re-matches the mean exactly.
ActionDuration MatchDuration(const DurationMoments& m, const DurationOptions& options) {
  ActionDuration d;
  const double mean = std::max(m.mean, 1.0);
  if (options.model == DurationModel::kGeometric) {
    d.states = 1;  // seed 001 as published: one state, mean 1 / (1 - p).
  } else {
    const double wanted = options.model == DurationModel::kLeftToRight
                              ? static_cast<double>(options.states_per_action)
                              : std::round(mean * mean / (mean + m.variance));
    // At most floor(m (1 - min_self_loop)) states, so p >= min_self_loop (header).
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

}  // namespace apprentice::recognition::internal
