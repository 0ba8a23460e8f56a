// SPDX-License-Identifier: Apache-2.0
// The seed 001 section 5.3 experiment (Figs. 13, 14) over plain per-frame labels and
// classifier outputs, so that it needs neither the demonstrator nor a
// particular classifier.
#include <algorithm>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/recognition/new_action.h"

namespace apprentice::recognition {

namespace {

struct FoldResult {
  Eigen::MatrixXi before, after;
  std::vector<int32_t> best_path;
};

void CheckInput(const std::vector<std::string>& primitive_names,
                const std::vector<std::string>& action_names,
                const std::vector<std::vector<int32_t>>& action_paths,
                std::span<const ActionDemonstration> demos, const NewActionExperimentOptions& o) {
  const auto actions = static_cast<int32_t>(action_names.size());
  if (action_paths.size() != action_names.size()) {
    throw InvalidArgument(fmt::format("{} action names and {} paths, expected as many",
                                      action_names.size(), action_paths.size()));
  }
  if (actions < 2)
    throw InvalidArgument(fmt::format("expected at least 2 actions, found {}", actions));
  if (o.new_action < 0 || o.new_action >= actions) {
    throw InvalidArgument(
        fmt::format("new_action: expected an action in [0, {}), found {}", actions, o.new_action));
  }
  const auto k = static_cast<int32_t>(primitive_names.size());
  for (size_t d = 0; d < demos.size(); ++d) {
    const ActionDemonstration& x = demos[d];
    if (x.action < 0 || x.action >= actions) {
      throw InvalidArgument(fmt::format("demonstration {}: expected an action in [0, {}), found {}",
                                        d, actions, x.action));
    }
    if (x.truth.size() != x.outputs.size() || x.truth.empty()) {
      throw InvalidArgument(fmt::format(
          "demonstration {}: {} truth frames and {} outputs, expected as many and at least one", d,
          x.truth.size(), x.outputs.size()));
    }
    for (size_t t = 0; t < x.truth.size(); ++t) {
      if (x.truth[t] < -1 || x.truth[t] >= k || x.outputs[t] < -1 || x.outputs[t] >= k) {
        throw InvalidArgument(fmt::format(
            "demonstration {} frame {}: expected ids in [-1, {}), found truth {} and output {}", d,
            t, k, x.truth[t], x.outputs[t]));
      }
    }
  }
}

// Recognises `test` with `network` (whose action a is global action
// `global[a]`) into the rows of `confusion`.
void Recognise(const ActionNetwork& network, const std::vector<int32_t>& global,
               std::span<const ActionDemonstration* const> test, Eigen::MatrixXi& confusion) {
  for (const ActionDemonstration* x : test) {
    const ActionRecognition r = RecognizeAction(network, x->outputs);
    confusion(x->action, global[static_cast<size_t>(r.action)]) += 1;
  }
}

}  // namespace

NewActionExperimentResult RunNewActionExperiment(
    const std::vector<std::string>& primitive_names, const std::vector<std::string>& action_names,
    const std::vector<std::vector<int32_t>>& action_paths,
    std::span<const ActionDemonstration> demonstrations,
    const NewActionExperimentOptions& options) {
  CheckInput(primitive_names, action_names, action_paths, demonstrations, options);
  const auto actions = static_cast<Eigen::Index>(action_names.size());
  const auto k = static_cast<Eigen::Index>(primitive_names.size());
  std::set<int32_t> subject_set;
  for (const auto& d : demonstrations) subject_set.insert(d.subject);
  const std::vector<int32_t> subjects(subject_set.begin(), subject_set.end());
  if (subjects.size() < 2) {
    throw InvalidArgument(fmt::format("expected at least 2 subjects, found {}", subjects.size()));
  }
  // The network knows every action but the new one (seed 001 section 5.3: "the
  // system (without move side)"), in the input's order.
  std::vector<int32_t> known;
  std::vector<std::string> known_names;
  std::vector<std::vector<int32_t>> known_paths;
  for (int32_t a = 0; a < static_cast<int32_t>(actions); ++a) {
    if (a == options.new_action) continue;
    known.push_back(a);
    known_names.push_back(action_names[static_cast<size_t>(a)]);
    known_paths.push_back(action_paths[static_cast<size_t>(a)]);
  }
  std::vector<int32_t> global_after = known;
  global_after.push_back(options.new_action);

  auto split = [&](auto&& keep) {
    std::vector<std::vector<int32_t>> truth, outputs;
    for (const auto& d : demonstrations) {
      if (!keep(d)) continue;
      truth.push_back(d.truth);
      outputs.push_back(d.outputs);
    }
    return std::pair(std::move(truth), std::move(outputs));
  };

  NewActionExperimentResult result;
  {
    auto [truth, outputs] =
        split([&](const ActionDemonstration& d) { return d.action != options.new_action; });
    result.primitive_confusion =
        EstimateConfusion(truth, outputs, k, options.confusion_pseudo_count);
    auto [new_truth, new_outputs] =
        split([&](const ActionDemonstration& d) { return d.action == options.new_action; });
    if (new_outputs.empty()) throw InvalidArgument("the new action has no demonstration");
    // seed 001 section 5.3: the search "using all of the move side sequences".
    result.search_all =
        SearchActionStructure(result.primitive_confusion, new_outputs, options.search);
  }

  const auto folds = static_cast<int64_t>(subjects.size());
  std::vector<FoldResult> fold_results(subjects.size());
  // One held-out subject per job, into its own slot; summed in fold order below.
  ParallelFor(
      folds, 0,
      [&](int64_t f) {
        const auto fi = static_cast<size_t>(f);
        const int32_t held_out = subjects[fi];
        auto [truth, outputs] = split([&](const ActionDemonstration& d) {
          return d.subject != held_out && d.action != options.new_action;
        });
        auto [new_truth, new_outputs] = split([&](const ActionDemonstration& d) {
          return d.subject != held_out && d.action == options.new_action;
        });
        if (new_outputs.empty()) {
          throw InvalidArgument(fmt::format(
              "without subject {} the new action has no demonstration to learn from", held_out));
        }
        std::vector<const ActionDemonstration*> test;
        for (const auto& d : demonstrations) {
          if (d.subject == held_out) test.push_back(&d);
        }
        // Confusion and network from the training subjects only: the test
        // subject's frames are never seen.
        const Eigen::MatrixXd confusion =
            EstimateConfusion(truth, outputs, k, options.confusion_pseudo_count);
        const ActionNetwork before = FitActionNetwork(primitive_names, confusion, known_names,
                                                      known_paths, truth, options.network);
        FoldResult& r = fold_results[fi];
        r.before = Eigen::MatrixXi::Zero(actions, actions);
        r.after = Eigen::MatrixXi::Zero(actions, actions);
        Recognise(before, known, test, r.before);
        StructureSearchOptions search = options.search;
        search.reporter = nullptr;
        const StructureSearchResult s = SearchActionStructure(confusion, new_outputs, search);
        const ActionNetwork after = EmbedNewAction(
            before, action_names[static_cast<size_t>(options.new_action)], s.ranked.front());
        Recognise(after, global_after, test, r.after);
        r.best_path = s.ranked.front().path;
      },
      ProgressOf(options.reporter, "new-action folds", folds));
  result.before = Eigen::MatrixXi::Zero(actions, actions);
  result.after = Eigen::MatrixXi::Zero(actions, actions);
  for (size_t f = 0; f < fold_results.size(); ++f) {
    result.before += fold_results[f].before;
    result.after += fold_results[f].after;
    result.fold_subjects.push_back(subjects[f]);
    result.fold_best_paths.push_back(fold_results[f].best_path);
  }
  return result;
}

}  // namespace apprentice::recognition
