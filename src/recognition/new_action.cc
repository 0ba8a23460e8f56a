// SPDX-License-Identifier: Apache-2.0
#include "apprentice/recognition/new_action.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/edit_distance.h"
#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/restarts.h"

namespace apprentice::recognition {

namespace {

using models::ClassifierPosteriorEmission;
using PathModel = models::Hmm<ClassifierPosteriorEmission>;

void CheckOutputs(std::span<const int32_t> x, Eigen::Index classes, size_t index) {
  if (x.empty()) throw InvalidArgument(fmt::format("demonstration {} is empty", index));
  for (size_t t = 0; t < x.size(); ++t) {
    if (x[t] < -1 || x[t] >= classes) {
      throw InvalidArgument(
          fmt::format("demonstration {} frame {}: expected a class in [-1, {}), found {}", index, t,
                      classes, x[t]));
    }
  }
}

void CheckPath(std::span<const int32_t> path, Eigen::Index primitives, const std::string& what) {
  if (path.empty()) throw InvalidArgument(fmt::format("{}: the path is empty", what));
  std::set<int32_t> seen;
  for (const int32_t p : path) {
    if (p < 0 || p >= primitives) {
      throw InvalidArgument(
          fmt::format("{}: expected primitives in [0, {}), found {}", what, primitives, p));
    }
    if (!seen.insert(p).second) {
      throw InvalidArgument(
          fmt::format("{}: expected distinct primitives, found {} twice", what, p));
    }
  }
}

// Paths of `length` distinct primitives, in lexicographic order of ids.
void EnumeratePaths(int32_t length, const StructureSearchOptions& o,
                    const std::vector<int32_t>& candidates,
                    std::vector<std::vector<int32_t>>& out) {
  if (length == 1) {
    if (o.first >= 0 && o.last >= 0) {
      if (o.first == o.last) out.push_back({o.first});
      return;
    }
    if (o.first >= 0 || o.last >= 0) {
      out.push_back({std::max(o.first, o.last)});
      return;
    }
    for (const int32_t c : candidates) out.push_back({c});
    return;
  }
  if (o.first >= 0 && o.first == o.last) return;  // A path of distinct primitives cannot.
  std::vector<int32_t> path(static_cast<size_t>(length), -1);
  const size_t free_begin = o.first >= 0 ? 1 : 0;
  const size_t free_end = static_cast<size_t>(length) - (o.last >= 0 ? 1 : 0);
  if (o.first >= 0) path.front() = o.first;
  if (o.last >= 0) path.back() = o.last;
  // Depth-first over the free positions.
  auto fill = [&](auto&& self, size_t pos) -> void {
    if (pos == free_end) {
      out.push_back(path);
      return;
    }
    for (const int32_t c : candidates) {
      if (std::find(path.begin(), path.end(), c) != path.end()) continue;
      path[pos] = c;
      self(self, pos + 1);
      path[pos] = -1;
    }
  };
  fill(fill, free_begin);
}

double TotalLogLikelihood(const PathModel& hmm, std::span<const std::vector<int32_t>> demos) {
  double total = 0.0;
  for (const auto& x : demos) total += hmm.LogLikelihood(std::span<const int32_t>(x));
  return total;
}

// Trains one path's transitions (seed 001 section 3.3: "by initializing the estimation
// with non-zero probabilities only along the desired path, the estimation
// process will find the locally optimal probabilities within the path"; the
// emissions are the classifier's confusion, known in advance, so only the
// transitions are re-estimated).
StructureCandidate TrainCandidate(std::vector<int32_t> path, const Eigen::MatrixXd& confusion,
                                  std::span<const std::vector<int32_t>> demos, double stay,
                                  const StructureSearchOptions& o) {
  const auto n = static_cast<Eigen::Index>(path.size());
  PathModel start = PathHmm(path, Eigen::VectorXd::Constant(n, stay), confusion);
  constexpr double kMinusInf = -std::numeric_limits<double>::infinity();
  // A demonstration shorter than the path, or one whose outputs the confusion
  // rules out, is impossible: Baum-Welch would throw, so rank the path last.
  for (const auto& x : demos) {
    if (static_cast<Eigen::Index>(x.size()) < n ||
        !std::isfinite(start.LogLikelihood(std::span<const int32_t>(x)))) {
      return StructureCandidate{std::move(path), kMinusInf, kMinusInf, 0, false, std::move(start)};
    }
  }
  std::vector<ClassifierPosteriorEmission::Sequence> sequences;
  sequences.reserve(demos.size());
  for (const auto& x : demos) sequences.emplace_back(x);
  train::BaumWelchOptions bw{.max_iterations = o.max_iterations,
                             .tolerance = o.tolerance,
                             .update_initial = false,
                             .update_transitions = true,
                             .update_emission = false};
  train::BaumWelchResult<ClassifierPosteriorEmission> fit = train::BaumWelch(
      start, std::span<const ClassifierPosteriorEmission::Sequence>(sequences), bw);
  // BaumWelch's last recorded value precedes the last update unless it
  // converged: evaluate the returned model itself.
  const double ll = TotalLogLikelihood(fit.model, demos);
  return StructureCandidate{std::move(path),         ll,
                            ll / std::numbers::ln10, fit.updates,
                            fit.converged,           std::move(fit.model)};
}

bool RankedBefore(const StructureCandidate& a, const StructureCandidate& b) {
  if (a.log_likelihood != b.log_likelihood) return a.log_likelihood > b.log_likelihood;
  if (a.path.size() != b.path.size()) return a.path.size() < b.path.size();
  return a.path < b.path;
}

// A one-state submodel: primitive k with self-loop `stay` and emission row k.
models::Submodel<ClassifierPosteriorEmission> PrimitiveSubmodel(std::string name, double stay,
                                                                const Eigen::MatrixXd& row) {
  models::StateChain chain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Constant(1, 1, stay),
                           Eigen::VectorXd::Constant(1, 1.0 - stay));
  return {std::move(name), PathModel(std::move(chain), ClassifierPosteriorEmission(row, false))};
}

void CheckActionNames(const std::vector<std::string>& names) {
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (n.empty()) throw InvalidArgument("action names: expected non-empty names, found \"\"");
    if (!seen.insert(n).second) {
      throw InvalidArgument(
          fmt::format("action names: expected unique names, found {} twice", QuoteFound(n)));
    }
  }
}

}  // namespace

Eigen::MatrixXd EstimateConfusion(std::span<const std::vector<int32_t>> truth,
                                  std::span<const std::vector<int32_t>> outputs,
                                  Eigen::Index num_primitives, double pseudo_count) {
  if (num_primitives < 1) {
    throw InvalidArgument(fmt::format("expected at least 1 primitive, found {}", num_primitives));
  }
  if (!(pseudo_count >= 0.0) || !std::isfinite(pseudo_count)) {
    throw InvalidArgument(
        fmt::format("pseudo_count: expected a finite number >= 0, found {}", pseudo_count));
  }
  if (truth.size() != outputs.size()) {
    throw InvalidArgument(
        fmt::format("{} truth sequences and {} output sequences, expected as many", truth.size(),
                    outputs.size()));
  }
  Eigen::MatrixXd counts = Eigen::MatrixXd::Constant(num_primitives, num_primitives, pseudo_count);
  for (size_t s = 0; s < truth.size(); ++s) {
    if (truth[s].size() != outputs[s].size()) {
      throw InvalidArgument(
          fmt::format("sequence {}: {} truth frames and {} outputs, expected as many", s,
                      truth[s].size(), outputs[s].size()));
    }
    for (size_t t = 0; t < truth[s].size(); ++t) {
      const int32_t i = truth[s][t], c = outputs[s][t];
      if (i < -1 || i >= num_primitives || c < -1 || c >= num_primitives) {
        throw InvalidArgument(fmt::format(
            "sequence {} frame {}: expected ids in [-1, {}), found truth {} and output {}", s, t,
            num_primitives, i, c));
      }
      if (i >= 0 && c >= 0) counts(i, c) += 1.0;
    }
  }
  for (Eigen::Index i = 0; i < num_primitives; ++i) {
    const double total = counts.row(i).sum();
    if (!(total > 0.0)) {
      throw InvalidArgument(fmt::format(
          "primitive {} has no labelled frame with an output, expected some (or pseudo_count > 0)",
          i));
    }
    counts.row(i) /= total;
  }
  return counts;
}

PathModel PathHmm(std::span<const int32_t> path, const Eigen::VectorXd& stay,
                  const Eigen::MatrixXd& confusion) {
  CheckPath(path, confusion.rows(), "path");
  const auto n = static_cast<Eigen::Index>(path.size());
  if (stay.size() != n) {
    throw InvalidArgument(
        fmt::format("{} self-loop probabilities for a path of {} states", stay.size(), n));
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!(stay(k) >= 0.0 && stay(k) < 1.0)) {
      throw InvalidArgument(
          fmt::format("self-loop {}: expected a probability in [0, 1), found {}", k, stay(k)));
    }
  }
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(n);
  initial(0) = 1.0;
  Eigen::MatrixXd transitions = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd exit = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd rows(n, confusion.cols());
  for (Eigen::Index k = 0; k < n; ++k) {
    transitions(k, k) = stay(k);
    if (k + 1 < n) {
      transitions(k, k + 1) = 1.0 - stay(k);
    } else {
      exit(k) = 1.0 - stay(k);  // Only the last primitive ends the action.
    }
    rows.row(k) = confusion.row(path[static_cast<size_t>(k)]);
  }
  return PathModel(models::StateChain(std::move(initial), std::move(transitions), std::move(exit),
                                      models::TransitionKernel::kDense),
                   ClassifierPosteriorEmission(std::move(rows), false));
}

StructureSearchResult SearchActionStructure(const Eigen::MatrixXd& confusion,
                                            std::span<const std::vector<int32_t>> demonstrations,
                                            const StructureSearchOptions& options) {
  const ClassifierPosteriorEmission check(confusion);  // Validates the matrix.
  const Eigen::Index k = confusion.rows();
  if (demonstrations.empty()) throw InvalidArgument("expected at least one demonstration, found 0");
  for (size_t d = 0; d < demonstrations.size(); ++d) {
    CheckOutputs(demonstrations[d], confusion.cols(), d);
  }
  if (options.state_counts.empty())
    throw InvalidArgument("state_counts: expected a length, found none");
  for (const int32_t n : options.state_counts) {
    if (n < 1)
      throw InvalidArgument(fmt::format("state_counts: expected lengths >= 1, found {}", n));
  }
  for (const int32_t fixed : {options.first, options.last}) {
    if (fixed < -1 || fixed >= k) {
      throw InvalidArgument(fmt::format(
          "first/last: expected a primitive in [0, {}) or -1 (free), found {}", k, fixed));
    }
  }
  if (options.max_iterations < 0) {
    throw InvalidArgument(
        fmt::format("max_iterations: expected >= 0, found {}", options.max_iterations));
  }
  std::vector<int32_t> candidates;
  if (options.candidates.empty()) {
    for (int32_t c = 0; c < k; ++c) {
      if (c != options.first && c != options.last) candidates.push_back(c);
    }
  } else {
    std::set<int32_t> sorted;
    for (const int32_t c : options.candidates) {
      if (c < 0 || c >= k) {
        throw InvalidArgument(
            fmt::format("candidates: expected primitives in [0, {}), found {}", k, c));
      }
      sorted.insert(c);
    }
    candidates.assign(sorted.begin(), sorted.end());
  }
  std::vector<std::vector<int32_t>> paths;
  for (const int32_t n :
       std::set<int32_t>(options.state_counts.begin(), options.state_counts.end())) {
    EnumeratePaths(n, options, candidates, paths);
  }
  if (paths.empty()) {
    throw InvalidArgument(
        "no path of distinct primitives fits the state counts, first/last and candidates");
  }
  double mean_length = 0.0;
  for (const auto& x : demonstrations) mean_length += static_cast<double>(x.size());
  mean_length /= static_cast<double>(demonstrations.size());

  // Each path is trained on its own, into its own slot: the ranking is the
  // same for any thread count.
  const auto count = static_cast<int64_t>(paths.size());
  std::vector<std::optional<StructureCandidate>> results(paths.size());
  ParallelFor(
      count, 0,
      [&](int64_t p) {
        const auto i = static_cast<size_t>(p);
        const double n = static_cast<double>(paths[i].size());
        const double stay = options.start_stay > 0.0
                                ? options.start_stay
                                : std::clamp(1.0 - n / mean_length, 0.5, 0.999);
        results[i] = TrainCandidate(paths[i], confusion, demonstrations, stay, options);
      },
      ProgressOf(options.reporter, "structure search", count));
  StructureSearchResult out;
  out.ranked.reserve(results.size());
  for (auto& r : results) out.ranked.push_back(std::move(*r));
  std::sort(out.ranked.begin(), out.ranked.end(), RankedBefore);
  return out;
}

ActionNetwork FitActionNetwork(std::vector<std::string> primitive_names,
                               const Eigen::MatrixXd& confusion,
                               std::vector<std::string> action_names,
                               std::vector<std::vector<int32_t>> action_paths,
                               std::span<const std::vector<int32_t>> truth,
                               const ActionNetworkOptions& options) {
  const auto k = static_cast<Eigen::Index>(primitive_names.size());
  if (k < 1) throw InvalidArgument("expected at least one primitive, found 0");
  if (confusion.rows() != k) {
    throw InvalidArgument(fmt::format("the confusion matrix has {} rows, expected {} (primitives)",
                                      confusion.rows(), k));
  }
  if (action_names.size() != action_paths.size()) {
    throw InvalidArgument(fmt::format("{} action names and {} paths, expected as many",
                                      action_names.size(), action_paths.size()));
  }
  CheckActionNames(action_names);
  for (size_t a = 0; a < action_paths.size(); ++a) {
    CheckPath(action_paths[a], k, fmt::format("action {}", QuoteFound(action_names[a])));
  }
  const double a = options.stay_pseudo_count;
  if (!(a >= 0.0) || !std::isfinite(a)) {
    throw InvalidArgument(
        fmt::format("stay_pseudo_count: expected a finite number >= 0, found {}", a));
  }
  if (truth.empty()) throw InvalidArgument("expected at least one labelled demonstration, found 0");
  // seed 001 section 3.2: transitions "calculated directly from the training data"
  // as labelled counts: frames that stay give the self-loops, the primitive
  // sequences the grammar.
  Eigen::VectorXd frames = Eigen::VectorXd::Zero(k), stays = Eigen::VectorXd::Zero(k);
  std::vector<std::vector<int32_t>> runs;
  for (size_t d = 0; d < truth.size(); ++d) {
    std::vector<int32_t> labelled;
    for (size_t t = 0; t < truth[d].size(); ++t) {
      const int32_t p = truth[d][t];
      if (p < -1 || p >= k) {
        throw InvalidArgument(fmt::format(
            "demonstration {} frame {}: expected a primitive in [-1, {}), found {}", d, t, k, p));
      }
      if (p >= 0) labelled.push_back(p);
    }
    if (labelled.empty()) {
      throw InvalidArgument(fmt::format("demonstration {} has no labelled frame", d));
    }
    std::vector<int32_t> run;
    for (size_t t = 0; t < labelled.size(); ++t) {
      frames(labelled[t]) += 1.0;
      if (t + 1 < labelled.size() && labelled[t + 1] == labelled[t]) stays(labelled[t]) += 1.0;
      if (run.empty() || run.back() != labelled[t]) run.push_back(labelled[t]);
    }
    runs.push_back(std::move(run));
  }
  models::NetworkGrammar grammar =
      models::EstimateGrammar(std::span<const std::vector<int32_t>>(runs), k, true);
  const ClassifierPosteriorEmission check(confusion);  // Validates the matrix.
  std::vector<models::Submodel<ClassifierPosteriorEmission>> parts;
  for (Eigen::Index i = 0; i < k; ++i) {
    const double total = frames(i) + 2.0 * a;
    // A primitive never seen (and no pseudo-count) gets an even self-loop.
    const double stay = total > 0.0 ? (stays(i) + a) / total : 0.5;
    parts.push_back(
        PrimitiveSubmodel(primitive_names[static_cast<size_t>(i)], stay, confusion.row(i)));
  }
  return ActionNetwork{std::move(action_names), std::move(action_paths),
                       ActionNetworkModel(std::move(parts), std::move(grammar))};
}

ActionNetwork EmbedNewAction(const ActionNetwork& network, const std::string& name,
                             const StructureCandidate& action) {
  const ActionNetworkModel& net = network.network;
  const Eigen::Index k = net.num_submodels();
  if (name.empty()) throw InvalidArgument("the new action's name is empty");
  if (std::find(network.action_names.begin(), network.action_names.end(), name) !=
      network.action_names.end()) {
    throw InvalidArgument(fmt::format("action {} already exists", QuoteFound(name)));
  }
  CheckPath(action.path, k, fmt::format("action {}", QuoteFound(name)));
  const auto n = static_cast<Eigen::Index>(action.path.size());
  if (action.model.num_states() != n) {
    throw InvalidArgument(fmt::format("the candidate's model has {} states, expected {} (its path)",
                                      action.model.num_states(), n));
  }
  const models::NetworkGrammar& g_net = net.topology().grammar();
  if (!g_net.end) {
    throw InvalidArgument("the network's grammar has no end probabilities, expected them");
  }
  for (const auto& s : net.submodels()) {
    if (s.hmm.num_states() != 1) {
      throw InvalidArgument("expected a network of one-state primitives (FitActionNetwork)");
    }
  }
  Eigen::VectorXd stay_net(k), stay_act = Eigen::VectorXd::Zero(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    stay_net(i) = net.submodels()[static_cast<size_t>(i)].hmm.chain().transitions()(0, 0);
  }
  // The path as a grammar over the network's primitives: it enters its first
  // primitive, moves along the path, and ends after the last one.
  models::NetworkGrammar g_act{Eigen::VectorXd::Zero(k), Eigen::MatrixXd::Zero(k, k),
                               Eigen::VectorXd::Ones(k)};
  g_act.initial(action.path.front()) = 1.0;
  const Eigen::MatrixXd& trained = action.model.chain().transitions();
  for (Eigen::Index s = 0; s < n; ++s) {
    const int32_t p = action.path[static_cast<size_t>(s)];
    stay_act(p) = trained(s, s);
    if (s + 1 < n) {
      g_act.transitions(p, action.path[static_cast<size_t>(s + 1)]) = 1.0;
      (*g_act.end)(p) = 0.0;
    }
  }
  // seed 001 section 3.3, Fig. 4: weights = the number of actions using a primitive
  // in each model. The seed averages whole rows of the per-frame transition
  // matrix, self-loop included; EmbedGrammar averages the grammar (the rows
  // after leaving), so its weights carry each model's leave probability
  // 1 - stay, and the self-loops are averaged with the plain weights: then
  // stay' + (1 - stay') * grammar' is exactly the weighted row average.
  const models::GrammarUsage usage_net =
      models::CountUsage(std::span<const std::vector<int32_t>>(network.action_paths), k);
  models::GrammarUsage usage_act{1.0, Eigen::VectorXd::Zero(k)};
  for (const int32_t p : action.path) usage_act.submodels(p) = 1.0;
  models::GrammarUsage leave_net = usage_net, leave_act = usage_act;
  leave_net.submodels = usage_net.submodels.cwiseProduct((1.0 - stay_net.array()).matrix());
  leave_act.submodels = usage_act.submodels.cwiseProduct((1.0 - stay_act.array()).matrix());
  models::NetworkGrammar grammar = models::EmbedGrammar(g_net, leave_net, g_act, leave_act);
  std::vector<models::Submodel<ClassifierPosteriorEmission>> parts;
  for (Eigen::Index i = 0; i < k; ++i) {
    const double wn = usage_net.submodels(i), wa = usage_act.submodels(i);
    const double stay =
        wn + wa > 0.0 ? (wn * stay_net(i) + wa * stay_act(i)) / (wn + wa) : stay_net(i);
    const auto& old = net.submodels()[static_cast<size_t>(i)];
    parts.push_back(PrimitiveSubmodel(old.name, stay, old.hmm.emission().confusion()));
  }
  ActionNetwork out{network.action_names, network.action_paths,
                    ActionNetworkModel(std::move(parts), std::move(grammar))};
  out.action_names.push_back(name);
  out.action_paths.push_back(action.path);
  return out;
}

ActionRecognition RecognizeAction(const ActionNetwork& network, std::span<const int32_t> outputs) {
  if (network.action_paths.empty()) throw InvalidArgument("the network has no action");
  CheckOutputs(outputs, network.network.hmm().emission().num_classes(), 0);
  ActionRecognition r;
  r.segments = network.network.DecodeSegments(outputs);
  for (const Segment& s : r.segments) {
    if (r.primitives.empty() || r.primitives.back() != s.label) r.primitives.push_back(s.label);
  }
  r.distance = std::numeric_limits<int32_t>::max();
  for (size_t a = 0; a < network.action_paths.size(); ++a) {
    const auto d = static_cast<int32_t>(Levenshtein(r.primitives, network.action_paths[a]));
    if (d < r.distance) {
      r.distance = d;
      r.action = static_cast<int32_t>(a);
    }
  }
  return r;
}

std::vector<int32_t> CorruptLabels(std::span<const int32_t> truth, const Eigen::MatrixXd& confusion,
                                   double mean_run, uint64_t seed) {
  const ClassifierPosteriorEmission check(confusion);  // Validates the matrix.
  if (!(mean_run >= 1.0) || !std::isfinite(mean_run)) {
    throw InvalidArgument(
        fmt::format("mean_run: expected a finite number >= 1, found {}", mean_run));
  }
  // Counter-based draws: frame t uses SplitMix64 outputs 2t + 1 and 2t + 2.
  auto uniform = [seed](size_t counter) {
    return static_cast<double>(train::RestartSeed(seed, static_cast<int>(counter)) >> 11) *
           0x1.0p-53;
  };
  std::vector<int32_t> out(truth.size(), -1);
  int32_t current = -1;
  for (size_t t = 0; t < truth.size(); ++t) {
    const int32_t i = truth[t];
    if (i < -1 || i >= confusion.rows()) {
      throw InvalidArgument(
          fmt::format("frame {}: expected a class in [-1, {}), found {}", t, confusion.rows(), i));
    }
    if (i < 0) continue;
    const bool new_run =
        t == 0 || truth[t - 1] != i || current < 0 || uniform(2 * t + 1) < 1.0 / mean_run;
    if (new_run) {
      const double u = uniform(2 * t + 2);
      double cumulative = 0.0;
      current = static_cast<int32_t>(confusion.cols() - 1);
      for (Eigen::Index c = 0; c < confusion.cols(); ++c) {
        cumulative += confusion(i, c);
        if (u < cumulative) {
          current = static_cast<int32_t>(c);
          break;
        }
      }
    }
    out[t] = current;
  }
  return out;
}

}  // namespace apprentice::recognition
