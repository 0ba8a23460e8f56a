// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The protocol runner of every evaluation: a method's per-fold work run on
/// every fold of a protocol (core/dataset.h MakeFolds: louo, loso, kfold:K;
/// SplitFold: an archive's own train/test split), the folds in parallel and
/// the per-fold outcomes combined in fold order into one result. The method
/// (training, decoding) is the caller's and is passed in; this module holds
/// only the protocol. Each fold writes its own slot, so the thread count never
/// changes a result (core/parallel.h).
///
/// @code
///   const std::vector<Fold> folds = MakeFolds(data, "louo");
///   std::vector<eval::SegmentationFoldOutcome> outcomes =
///       eval::RunFolds(folds, {.threads = 0, .reporter = reporter},
///                      [&](const Fold& fold) { return MyMethodOnFold(data, fold); });
///   eval::CombineFolds(std::move(outcomes), result);  // folds, trials, overall, seconds
/// @endcode

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <numeric>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/distributed.h"
#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/core/reporter.h"
#include "apprentice/eval/evaluation_result.h"

namespace apprentice::eval {

/// How RunFolds runs.
struct FoldRunOptions {
  int threads = 0;               ///< Folds in parallel; <= 0 = OpenMP's default.
  Reporter* reporter = nullptr;  ///< Progress of `task`, one unit per finished fold.
  /// The progress task's name; the string must outlive the call.
  std::string_view task = "fold";
  /// The processes of a distributed run (docs/distributed.md); null or one
  /// process = this process runs every fold. Used only by the RunFolds that
  /// takes an encoder and a decoder.
  Communicator* communicator = nullptr;
};

/// Runs `run_fold(folds[f])` for every fold, one fold per parallel job (each
/// fold sequential inside), and returns the outcomes in fold order. The folds
/// start largest training set first (ties: fold order), so that with more
/// folds than threads the longest ones do not start last; the order of
/// running changes nothing else. Progress goes to `options.reporter` from the
/// calling thread only. An exception of `run_fold` is rethrown after the
/// loop, the one of the lowest fold first.
template <class RunFold>
auto RunFolds(std::span<const Fold> folds, const FoldRunOptions& options, RunFold&& run_fold)
    -> std::vector<std::invoke_result_t<RunFold&, const Fold&>> {
  using Outcome = std::invoke_result_t<RunFold&, const Fold&>;
  const auto n = static_cast<int64_t>(folds.size());
  std::vector<Outcome> outcomes(folds.size());
  std::vector<size_t> order(folds.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return folds[a].train.size() > folds[b].train.size();
  });
  std::vector<std::exception_ptr> errors(folds.size());
  ParallelFor(
      n, options.threads,
      [&](int64_t job) {
        const size_t f = order[static_cast<size_t>(job)];
        try {
          outcomes[f] = run_fold(folds[f]);
        } catch (...) {
          errors[f] = std::current_exception();
        }
      },
      ProgressOf(options.reporter, options.task, n));
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return outcomes;
}

/// The folds [FoldBlockBegin(r), FoldBlockBegin(r + 1)) are rank r's of
/// `ranks`: consecutive blocks, as the chunks of hmm fit, so that the lowest
/// failing rank holds the lowest failing fold.
size_t FoldBlockBegin(size_t folds, int rank, int ranks);
/// Length-prefixed concatenation of `parts`, and its inverse.
/// @throws Error when `bytes` is not such a concatenation.
std::string PackFoldBytes(const std::vector<std::string>& parts);
std::vector<std::string> UnpackFoldBytes(std::string_view bytes);

/// RunFolds spread over the processes of `options.communicator`: rank r runs
/// its block of folds (FoldBlockBegin, threads inside as RunFolds), encodes
/// each outcome with `encode(outcome) -> std::string`, and every rank
/// all-gathers every block and decodes it with `decode(bytes, fold) ->
/// Outcome`, so every rank returns every outcome in fold order. A fold's
/// exception becomes, on every rank, the error of the lowest failing fold
/// (core/distributed.h GatherOrThrow). Alone, it is RunFolds.
template <class RunFold, class Encode, class Decode>
auto RunFolds(std::span<const Fold> folds, const FoldRunOptions& options, RunFold&& run_fold,
              Encode&& encode, Decode&& decode)
    -> std::vector<std::invoke_result_t<RunFold&, const Fold&>> {
  Communicator* comm = options.communicator;
  if (comm == nullptr || comm->size() == 1) return RunFolds(folds, options, run_fold);
  using Outcome = std::invoke_result_t<RunFold&, const Fold&>;
  const size_t begin = FoldBlockBegin(folds.size(), comm->rank(), comm->size());
  const size_t end = FoldBlockBegin(folds.size(), comm->rank() + 1, comm->size());
  const std::vector<std::string> blocks = GatherOrThrow(*comm, [&] {
    const std::vector<Outcome> mine =
        RunFolds(folds.subspan(begin, end - begin), options, run_fold);
    std::vector<std::string> bytes;
    for (const Outcome& o : mine) bytes.push_back(encode(o));
    return PackFoldBytes(bytes);
  });
  std::vector<Outcome> outcomes;
  outcomes.reserve(folds.size());
  for (int r = 0; r < comm->size(); ++r) {
    const std::vector<std::string> parts = UnpackFoldBytes(blocks[static_cast<size_t>(r)]);
    const size_t first = FoldBlockBegin(folds.size(), r, comm->size());
    if (parts.size() != FoldBlockBegin(folds.size(), r + 1, comm->size()) - first) {
      throw Error(fmt::format("rank {} sent {} fold outcomes, expected its block of folds", r,
                              parts.size()));
    }
    for (size_t k = 0; k < parts.size(); ++k)
      outcomes.push_back(decode(parts[k], folds[first + k]));
  }
  return outcomes;
}

/// What one fold of a segmentation evaluation produced: its fold entry
/// (scores of its held-out trials) and its predictions, each with the index
/// of its demonstration in the evaluated dataset.
struct SegmentationFoldOutcome {
  SegmentationFold fold;
  std::vector<std::pair<size_t, TrialPrediction>> predictions;
  /// Two-level methods: the top level's fold scores and predictions (the
  /// same trials as `predictions`, in the same order).
  SegmentationScores top_scores;
  std::vector<std::pair<size_t, TrialPrediction>> top_predictions;
};

/// Appends the outcomes, in fold order, to `result`: result.folds, the
/// predictions to result.trials in dataset order (by index), and
/// result.overall scored on all trials with result.vocabulary. It leaves
/// result.seconds alone: that holds wall-clock times measured on the calling
/// thread (the folds' own stage times overlap in parallel, so their sum is
/// thread time, not wall time; the report sums them as "CPU time").
/// With result.top_level set (its level and vocabulary), the outcomes' top
/// scores and predictions fill it the same way.
void CombineFolds(std::vector<SegmentationFoldOutcome> outcomes, SegmentationResult& result);

/// Scores every fold's truth and predictions (ScoreClassification with
/// result.vocabulary), appends the folds in fold order to result.folds, and
/// scores result.overall on the predictions pooled in that order.
/// @throws InvalidArgument as ScoreClassification.
void CombineFolds(std::vector<ClassificationFold> folds, ClassificationResult& result);

/// The "split" protocol: one fold named "split" whose training and test sets
/// are the demonstrations with metadata "split" = "train" and "test" (an
/// archive's own split, e.g. UEA), in dataset order.
/// @throws InvalidArgument for a demonstration without "split" or with
///   another value, or an empty training or test set.
Fold SplitFold(const Dataset& dataset);

/// The folds of `protocol` on `dataset`: MakeFolds for louo, loso and
/// kfold:K, SplitFold for split. `supported` is what the calling method
/// evaluates with, in its order of preference ("kfold:K" stands for every
/// K >= 2). Whether the dataset can be split is decided here, once for every
/// method, by the same checks that build the folds.
/// @throws InvalidArgument for a protocol not in `supported` or a malformed
///   kfold:K (a usage error, naming the supported protocols).
/// @throws InputError when the dataset lacks what the protocol needs
///   (subjects for louo, two subjects, trial indices for loso, K <= the
///   demonstrations for kfold:K, a train/test split for split), at
///   `dataset "NAME"`, naming what is missing and the supported protocols
///   that can split this dataset.
std::vector<Fold> ProtocolFolds(const Dataset& dataset, std::string_view protocol,
                                std::span<const std::string> supported,
                                const FoldOptions& options = {});

/// The protocols of `supported` that can split `dataset`, kfold:K written as
/// "kfold:K (K <= N)" with N its demonstrations.
std::vector<std::string> ApplicableProtocols(const Dataset& dataset,
                                             std::span<const std::string> supported);

}  // namespace apprentice::eval
