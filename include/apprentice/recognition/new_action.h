// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Learning a new composite action from known primitives (seed 001 section 3.3,
/// section 5.3, Figs. 3, 4, 13, 14).
///
/// Terminology: a *primitive* is one state of seed 001's HMM (one class of the
/// frame classifier: approach, grasp, push-side, ...); an *action* is a path of
/// distinct primitives (approach -> grasp -> rotate -> remove). The action network
/// is one HMM whose paths are the actions: each primitive a one-state submodel
/// (self-loop = its duration), the grammar between primitives estimated from
/// labelled demonstrations, emissions the classifier's confusion matrix
/// (models::ClassifierPosteriorEmission, seed 001 section 3.2).
///
/// A new action, demonstrated a few times but never labelled frame by frame,
/// is learnt in three steps:
/// 1. SearchActionStructure: every left-to-right path of 3 and 4 distinct
///    primitives (optionally with a fixed first and last one, as section 5.3 fixes
///    approach and remove) is trained on the demonstrations' classifier
///    outputs by Baum-Welch with the emissions frozen (transitions only) and
///    ranked by the total log-likelihood (Fig. 14, upper part).
/// 2. EmbedNewAction: the best path is merged into the network by the
///    weighted averaging of Fig. 4.
/// 3. RecognizeAction: Viterbi over the network; the action is the one whose
///    path the decoded primitive sequence follows (Fig. 14, lower part).
///
/// @code
///   ActionNetwork net = FitActionNetwork(primitives, confusion, actions, paths, truth);
///   StructureSearchResult s = SearchActionStructure(confusion, new_demos,
///                                                   {.first = approach, .last = remove});
///   ActionNetwork with_new = EmbedNewAction(net, "move-side", s.ranked.front());
///   ActionRecognition r = RecognizeAction(with_new, outputs);   // r.action
/// @endcode

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/labels.h"
#include "apprentice/core/reporter.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/network.h"

namespace apprentice::recognition {

/// P(classifier says c | true primitive i) from per-frame truth and classifier
/// outputs (seed 001 section 3.2: "the observation matrix B corresponds to the
/// confusion matrix of the classifier"): (count + pseudo_count) / row total.
/// Frames with truth or output -1 are skipped. The outputs must come from a
/// classifier that did not train on those frames.
/// @throws InvalidArgument on mismatched lengths, ids outside [-1, n), a
///   negative pseudo-count, or a row without data when pseudo_count is 0.
Eigen::MatrixXd EstimateConfusion(std::span<const std::vector<int32_t>> truth,
                                  std::span<const std::vector<int32_t>> outputs,
                                  Eigen::Index num_primitives, double pseudo_count = 1.0);

/// The left-to-right HMM of one path: state k is primitive path[k], it stays
/// with stay(k) and moves to state k + 1 otherwise; the sequence starts in
/// state 0 and can end only in the last state (exit = 1 - stay there). State
/// k emits row path[k] of `confusion`, frozen.
/// @throws InvalidArgument for an empty path, a primitive outside
///   [0, confusion.rows()), a primitive twice, stay outside [0, 1) or of
///   another size than the path, or an invalid confusion matrix.
models::Hmm<models::ClassifierPosteriorEmission> PathHmm(std::span<const int32_t> path,
                                                         const Eigen::VectorXd& stay,
                                                         const Eigen::MatrixXd& confusion);

/// Options of SearchActionStructure.
struct StructureSearchOptions {
  /// Path lengths to enumerate (seed 001 section 5.3: "all 3 and 4 state models").
  std::vector<int32_t> state_counts = {3, 4};
  int32_t first = -1;  ///< Primitive fixed as the first state; -1 = free.
  int32_t last = -1;   ///< Primitive fixed as the last state; -1 = free.
  /// Primitives allowed at the free positions; empty = every primitive not
  /// fixed as first or last.
  std::vector<int32_t> candidates;
  /// Starting self-loop of every state; <= 0 = from the mean demonstration
  /// length T_bar: 1 - L / T_bar (a state lasting T_bar / L frames on average),
  /// clamped to [0.5, 0.999].
  double start_stay = 0.0;
  int max_iterations = 100;      ///< Baum-Welch updates per path at most.
  double tolerance = 1e-6;       ///< Baum-Welch's relative stopping tolerance.
  Reporter* reporter = nullptr;  ///< Progress "structure search" (paths), when done.
};

/// One trained path.
struct StructureCandidate {
  std::vector<int32_t> path;  ///< Primitive ids, first to last.
  /// ln p(all demonstrations | trained path) by the forward algorithm
  /// (seed 001 section 5.3: "the joint probability of observing all the training
  /// sequences"); -inf when some demonstration is impossible under the path.
  double log_likelihood = 0.0;
  double log10_likelihood = 0.0;  ///< The same in log10, as Fig. 14 reports it.
  int updates = 0;                ///< Baum-Welch updates applied.
  bool converged = false;
  /// The trained path: transitions re-estimated, emissions the input's, bit for bit.
  models::Hmm<models::ClassifierPosteriorEmission> model;
};

/// Every candidate, best first (ties: shorter path, then lexicographically
/// smaller primitive ids, so the order is total and deterministic).
struct StructureSearchResult {
  std::vector<StructureCandidate> ranked;
};

/// The exhaustive structure search of seed 001 section 5.3 over paths of distinct
/// primitives (`demonstrations`: one classifier output per frame, -1 =
/// missing). Paths run in parallel (OpenMP), each trained independently, so
/// the result is bit-identical for any thread count.
/// @throws InvalidArgument for no demonstrations, an empty one, an output
///   outside [-1, confusion.cols()), an invalid confusion matrix, a state
///   count < 1, first/last/candidates outside [0, confusion.rows()), or when
///   no path can be formed.
StructureSearchResult SearchActionStructure(const Eigen::MatrixXd& confusion,
                                            std::span<const std::vector<int32_t>> demonstrations,
                                            const StructureSearchOptions& options = {});

using ActionNetworkModel = models::Network<models::ClassifierPosteriorEmission>;

/// The action network: primitives (submodels), known actions (paths) and the
/// composed HMM.
struct ActionNetwork {
  std::vector<std::string> action_names;
  std::vector<std::vector<int32_t>> action_paths;  ///< Distinct primitive ids per action.
  ActionNetworkModel network;                      ///< Submodel k = primitive k.
};

/// Options of FitActionNetwork.
struct ActionNetworkOptions {
  /// Added to both the stay and the leave count of every primitive's self-loop.
  double stay_pseudo_count = 1.0;
};

/// The network of seed 001 section 3.2 (upper model of Fig. 3) from labelled
/// demonstrations: per primitive, stay = (frames that stay + a) / (frames +
/// 2a); the grammar (initial, primitive -> primitive, end) from the counts of
/// the demonstrations' primitive sequences (models::EstimateGrammar);
/// emissions the rows of `confusion`. `truth` holds one primitive id per frame
/// of whole demonstrations (-1 frames are dropped).
/// @throws InvalidArgument on names that are empty or not unique, a confusion
///   matrix with another number of rows than primitives, action paths that
///   are empty, repeat a primitive or use one outside [0, num_primitives), no
///   demonstration, or a demonstration without a labelled frame.
ActionNetwork FitActionNetwork(std::vector<std::string> primitive_names,
                               const Eigen::MatrixXd& confusion,
                               std::vector<std::string> action_names,
                               std::vector<std::vector<int32_t>> action_paths,
                               std::span<const std::vector<int32_t>> truth,
                               const ActionNetworkOptions& options = {});

/// The network with a new action embedded (seed 001 section 3.3, Fig. 4): every
/// row of the flat per-primitive transition matrix (self-loop, moves to
/// other primitives, end) becomes the average of the network's row and the
/// trained path's row, weighted by the number of actions using that
/// primitive in each model (models::CountUsage); the initial distribution is
/// weighted by the number of actions. Implemented with models::EmbedGrammar,
/// whose grammar weights are scaled by each model's leave probability
/// (1 - stay) so that the composed flat chain is exactly that average.
/// @throws InvalidArgument if `name` is empty or already an action, or the
///   candidate's path uses a primitive outside the network.
ActionNetwork EmbedNewAction(const ActionNetwork& network, const std::string& name,
                             const StructureCandidate& action);

/// Result of RecognizeAction.
struct ActionRecognition {
  int32_t action = -1;  ///< The recognised action.
  /// Edit distance between the decoded primitive sequence and the action's
  /// path (0 = the decoding follows the path exactly).
  int32_t distance = 0;
  std::vector<int32_t> primitives;  ///< Decoded primitive sequence (runs collapsed).
  Segments segments;                ///< Decoded segments, label = primitive.
};

/// Viterbi over the network (seed 001 section 3.2), then the action whose path the
/// decoded primitive sequence follows: the smallest edit distance, ties to the
/// lower action index.
/// @throws InvalidArgument for an empty sequence, an output outside
///   [-1, C), or a sequence impossible under the network.
ActionRecognition RecognizeAction(const ActionNetwork& network, std::span<const int32_t> outputs);

// --- The seed 001 section 5.3 experiment -----------------------------------------

/// One demonstration of an action for the experiment.
struct ActionDemonstration {
  int32_t action = 0;            ///< Index into the action names.
  int32_t subject = 0;           ///< Group for leave-one-subject-out.
  std::vector<int32_t> truth;    ///< Primitive per frame (-1 = unlabelled).
  std::vector<int32_t> outputs;  ///< Frame classifier output per frame (-1 = none).
};

/// Options of RunNewActionExperiment.
struct NewActionExperimentOptions {
  int32_t new_action = 0;  ///< The held-out action (its path is not given to the learner).
  StructureSearchOptions search;
  ActionNetworkOptions network;
  double confusion_pseudo_count = 1.0;
  Reporter* reporter = nullptr;
};

/// Result: confusions over actions (rows = truth, columns = recognised),
/// pooled over leave-one-subject-out folds.
struct NewActionExperimentResult {
  /// Before the new action exists (Fig. 13): its column is all zero, its row
  /// shows which known actions its demonstrations are taken for.
  Eigen::MatrixXi before;
  /// After embedding the best path of each fold's search (Fig. 14, lower).
  Eigen::MatrixXi after;
  /// The primitive confusion of the classifier, pooled over all demonstrations
  /// of the known actions (Fig. 13, upper).
  Eigen::MatrixXd primitive_confusion;
  /// The search on every subject's demonstrations of the new action, with
  /// primitive_confusion as the emission (Fig. 14, upper).
  StructureSearchResult search_all;
  /// Per fold (subject in ascending order): the held-out subject and the best path.
  std::vector<int32_t> fold_subjects;
  std::vector<std::vector<int32_t>> fold_best_paths;
};

/// Seed 001 section 5.3's experiment shape, leave-one-subject-out: per held-out
/// subject, the confusion matrix and the network are estimated on the other
/// subjects' demonstrations of the known actions; the test subject's
/// demonstrations are recognised (before); the structure search runs on the
/// other subjects' demonstrations of the new action (outputs only, no
/// labels); the best path is embedded and the test subject's demonstrations
/// recognised again (after). Folds run in parallel, deterministic.
/// `action_paths[new_action]` is never read (the learner must not know it);
/// it may be empty.
/// @throws InvalidArgument on inconsistent input (sizes, ids, fewer than two
///   subjects, a new action without demonstrations in some training fold).
NewActionExperimentResult RunNewActionExperiment(
    const std::vector<std::string>& primitive_names, const std::vector<std::string>& action_names,
    const std::vector<std::vector<int32_t>>& action_paths,
    std::span<const ActionDemonstration> demonstrations, const NewActionExperimentOptions& options);

/// Development stand-in for a frame classifier: `truth` corrupted in runs.
/// Runs of frames start at each truth change and otherwise with probability
/// 1 / mean_run per frame; each run outputs one class drawn from row
/// truth[t] of `confusion` (a per-frame SVM's errors come in bursts, not
/// frame by frame). Seeded by SplitMix64 (train::RestartSeed) counters, so
/// the result depends only on (truth, confusion, mean_run, seed). -1 stays -1.
/// @throws InvalidArgument for an invalid confusion, mean_run < 1, or truth ids
///   outside [-1, rows).
std::vector<int32_t> CorruptLabels(std::span<const int32_t> truth, const Eigen::MatrixXd& confusion,
                                   double mean_run, uint64_t seed);

}  // namespace apprentice::recognition
