// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Cross-modal retrieval under an evaluation protocol (seed 002 sections 3.4
/// and 5 on real recordings; docs/imitation.md section 8): per fold, one
/// imitation model per gesture is fitted on the training demonstrations; each
/// test demonstration's gesture is recognised from one modality (`from`), the
/// other modality (`to`) is retrieved through the shared states
/// (imitation/reproduce.h Reproduce: Viterbi path of the observed modality's
/// marginal HMM, keypoints, PCA back-projection, cubic interpolation) and compared with the
/// held-out demonstration's own `to` trajectory, time-normalised to the same frames. JIGSAWS:
/// recognise from the master arms, retrieve the slave arms.
///
/// @code
///   auto specs = imitation::ParseModalities("master=master_*,slave=slave_*");
///   imitation::RetrievalEvaluation r = imitation::EvaluateRetrieval(
///       gestures, specs, {.from = "master", .to = "slave", .protocol = "louo"});
///   double rmse = r.overall.methods[0].absolute[0];  // retrieval, every channel
/// @endcode

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/imitation/reproduce.h"

namespace apprentice::imitation {

/// What predicts a test demonstration's `to` trajectory.
enum class RetrievalMethod {
  /// Seed 002: recognise from `from`, retrieve `to` through the recognised
  /// gesture's states.
  kRetrieveRecognised,
  /// The same through the true gesture's model (recognition taken out).
  kRetrieveTrue,
  /// Baseline: the training mean `to` trajectory of the true gesture (an
  /// oracle class, no use of the observed modality's course).
  kMeanTrue,
  /// Baseline: the training mean `to` trajectory of the recognised gesture.
  kMeanRecognised,
};
inline constexpr size_t kRetrievalMethods = 4;
/// "retrieval", "retrieval-true-gesture", "mean-true-gesture", "mean-recognised-gesture".
std::string_view ToString(RetrievalMethod method);

/// Options of EvaluateRetrieval.
struct RetrievalEvalOptions {
  std::string from;               ///< The observed modality.
  std::string to;                 ///< The retrieved modality (another one).
  std::string protocol = "louo";  ///< As MakeFolds.
  FoldOptions folds;              ///< As MakeFolds (kfold's seed and stratification).
  /// Channel groups of `to` scored separately (NAME=GLOB as --modalities,
  /// globs over `to`'s channel names); a group "all" of every channel is
  /// always first. Resolved as ResolveModalities does over `to`'s channels:
  /// every alternative matches some channel, no channel is in two groups.
  std::vector<ModalitySpec> groups;
  /// How the keypoints are interpolated (seed 002: cubic; imitation/reproduce.h).
  ReproduceOptions reproduce;
  /// The fit of each fold; shift_start must be true (the start is undone
  /// with the training start, below). Its threads also run the test folds.
  FitOptions fit;
};

/// @throws InvalidArgument for an empty or equal from/to, shift_start false,
///   a reserved group name "all", and as Validate(FitOptions).
void Validate(const RetrievalEvalOptions& options);
/// The same, and the options against a dataset's streams: from and to among
/// the resolved `modalities`, every group matching some of `to`'s channels.
/// @throws InvalidArgument as EvaluateRetrieval does before any fit.
void Validate(const RetrievalEvalOptions& options, std::span<const StreamDefinition> streams,
              std::span<const ModalitySpec> modalities);

/// Root-mean-square errors of one method over a set of test demonstrations,
/// pooled over their frames and the group's channels, one per group.
struct RetrievalRmse {
  /// The retrieved (shifted) trajectory plus the mean first `to` frame of
  /// the predicted gesture's training demonstrations: `to` is unobserved, so
  /// its start is the model's.
  std::vector<double> absolute;
  /// The same with the held-out demonstration's own first `to` frame added
  /// instead: the error of the course alone (an oracle start).
  std::vector<double> start_given;
};

/// One row of the result: one true gesture, or all of them.
struct RetrievalRow {
  std::string gesture;     ///< "overall" for all.
  int64_t segments = 0;    ///< Test demonstrations.
  int64_t unmodelled = 0;  ///< Of them, whose gesture no training demonstration of the fold had.
  int64_t correct = 0;     ///< Modelled ones recognised as their gesture from `from`.
  /// Per RetrievalMethod, over the modelled demonstrations (NaN when none).
  std::array<RetrievalRmse, kRetrievalMethods> methods;
};

/// One test demonstration.
struct RetrievalSegment {
  std::string id, fold, truth, recognised;
  bool modelled = false;
  /// Per RetrievalMethod: the RMSE over every channel, absolute and with the
  /// start given (NaN when not modelled).
  std::array<double, kRetrievalMethods> absolute{}, start_given{};
};

/// One fold's fit.
struct RetrievalFold {
  std::string name;
  int64_t train = 0, test = 0;
  std::vector<std::string> gestures;  ///< Modelled in this fold.
  std::vector<int64_t> states;        ///< BIC's state count per gesture.
};

struct RetrievalEvaluation {
  std::string from, to, protocol;
  std::vector<std::string> to_channels;
  std::vector<std::string> groups;                       ///< "all" first.
  std::vector<std::vector<std::string>> group_channels;  ///< Per group.
  std::vector<RetrievalFold> folds;
  std::vector<RetrievalRow> gestures;  ///< Per true gesture, sorted by name.
  RetrievalRow overall;
  std::vector<RetrievalSegment> segments;  ///< In dataset order.
};

/// Runs the protocol. Deterministic for the options' seeds and any thread
/// count. Progress: "imitate evaluate", one unit per fold.
/// @throws InvalidArgument for invalid options, from/to not among the
///   modalities, a group matching no channel, a demonstration without the
///   label key, and from MakeFolds, Fit and Prepare.
RetrievalEvaluation EvaluateRetrieval(const Dataset& dataset,
                                      std::span<const ModalitySpec> modalities,
                                      const RetrievalEvalOptions& options);

}  // namespace apprentice::imitation
