// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Isolated classification: one class per whole series (the UEA/UCR archive's
/// task, and the per-segment "which action is this?" question of seed 001
/// section 3.1 asked of a whole demonstration). Two methods, evaluated on the same
/// folds so that users can choose between them:
///
/// - `svm-summary`: a fixed-length vector of summary features per series
///   (SummaryFeatures), z-scored on the training series, then an RBF SVM
///   (classify::GridSearch over the (C, gamma) grid with inner folds stratified by
///   class, classify::TrainSvm on all training series);
/// - `hmm-class`: one diagonal-Gaussian HMM per class (seed 001 section 3.2's
///   per-action models; state count by BIC with train::SelectStates, or
///   fixed), on z-scored channels, a series classified by the class whose
///   model gives it the highest log-likelihood;
/// - `imitation`: seed 002's per-gesture PCA + HMM over named modalities
///   (imitation::Fit on the training series), a series recognised by
///   imitation::Recognize from the observed modalities only (`from`: seed 002
///   section 4 trains on both modalities and tests from the hand path).
///
/// Protocols: `split` (metadata `split` = "train" / "test", the archive's own
/// split), `kfold:K` (core MakeFolds, stratified by the class key, seeded),
/// `louo` or `loso` (core MakeFolds, by subject or trial index).
/// The folds run in parallel; every fold's result depends only on its
/// training and test series and the seed, so the result is bit-identical for
/// any thread count.
///
/// @code
///   Dataset d = io::LoadDataset("basic_motions/");
///   eval::ClassificationResult r =
///       recognition::EvaluateClassification(d, {.method = "svm-summary", .protocol = "split"});
///   eval::WriteResultJson("result.json", r);
/// @endcode

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/classify/svm.h"
#include "apprentice/core/dataset.h"
#include "apprentice/core/distributed.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/train/restarts.h"

namespace apprentice::recognition {

/// Options of SummaryFeatures.
struct SummaryFeatureOptions {
  /// Also append each channel, and its first difference, resampled by linear
  /// interpolation to this many points (signal::NormalizeLength); 0 = off.
  Eigen::Index resample_points = 0;
};

/// Summary statistics per channel, in this order (kSummaryStatistics):
/// mean, population standard deviation, minimum, maximum, the 25 %, 50 % and
/// 75 % quantiles (numpy's default linear interpolation), mean absolute first
/// difference, and the least-squares slope against the frame index (per
/// frame).
inline constexpr int kSummaryStatistics = 9;

/// The feature vector of one series (T frames x D channels): the
/// kSummaryStatistics statistics of channel 0, then of channel 1, ...; then,
/// when options.resample_points = P > 0, channel 0 resampled to P points,
/// channel 1, ...; then the first difference of channel 0 resampled to P
/// points, .... Length D*(9 + 2P).
/// @throws InvalidArgument for fewer than 2 frames (3 with resampling, for
///   the difference), no channel, a non-finite value, P = 1 or P < 0.
Eigen::VectorXd SummaryFeatures(const Eigen::Ref<const FrameMatrix>& series,
                                const SummaryFeatureOptions& options = {});

/// Names of SummaryFeatures' entries: "<channel>.mean", "<channel>.std",
/// "<channel>.min", "<channel>.max", "<channel>.q25", "<channel>.median",
/// "<channel>.q75", "<channel>.mean_abs_diff", "<channel>.slope",
/// "<channel>.resampled[j]", "<channel>.diff_resampled[j]".
std::vector<std::string> SummaryFeatureNames(std::span<const Channel> channels,
                                             const SummaryFeatureOptions& options = {});

/// Numeric-aware ("natural") order: runs of digits compare by their value
/// ("2" < "10", "a2" < "a10"), everything else by byte; equal values with
/// different leading zeros fall back to byte order, so the order is total.
bool NaturalLess(std::string_view a, std::string_view b);

/// The distinct values of metadata `key` over `dataset`, sorted by NaturalLess.
/// @throws InvalidArgument naming the first demonstration without `key`, or
///   an empty value.
LabelVocabulary ClassVocabulary(const Dataset& dataset, const std::string& key);

/// Options of the `hmm-class` method.
struct ClassHmmOptions {
  /// Left-to-right (jumps of one state) suits series with one course of events
  /// (a gesture, a gun draw); ergodic suits repetitive ones (walking, running).
  train::Topology topology = train::Topology::kLeftToRight;
  Eigen::Index min_states = 1;   ///< State counts tried per class, by BIC.
  Eigen::Index max_states = 15;  ///< min_states = max_states fixes the count.
  int restarts = 1;              ///< Baum-Welch starts per state count (train::FitWithRestarts).
  int max_iterations = 100;      ///< Baum-Welch updates at most.
  double tolerance = 1e-6;       ///< Baum-Welch relative tolerance.
  /// Variance floor in z-scored units (a state on a flat stretch would
  /// otherwise collapse to a near-zero variance and dominate the likelihood).
  double variance_floor = 1e-3;
  /// Also model the first difference of every (z-scored) channel as extra
  /// channels (the first frame's difference is the second's), as seed 001 section 4.3
  /// appends velocities.
  bool append_difference = true;
};

/// The method names EvaluateClassification accepts.
std::vector<std::string> ClassificationMethodNames();

/// The protocols EvaluateClassification accepts, the default first
/// ("kfold:K" stands for every K >= 2; eval::ProtocolFolds).
std::vector<std::string> ClassificationProtocolNames();

/// Options of the `imitation` method.
struct ImitationEvalOptions {
  /// The modalities (imitation::ParseModalities); empty = one modality of
  /// all the primary stream's channels.
  std::vector<imitation::ModalitySpec> modalities;
  /// The modalities observed at test time (names of `modalities`); empty = all.
  std::vector<std::string> from;
  /// The fit of every fold. Its label_key, seed, threads and reporter are
  /// ignored: the evaluation's label_key and seed are used, the fit runs on
  /// the fold's thread, silently. sigma_min/sigma_max only shape the cost J,
  /// which recognition does not use. reject_quantile and rule set the
  /// thresholds the open-set evaluation rejects by.
  imitation::FitOptions fit;
};

/// Options of EvaluateClassification.
struct ClassificationEvalOptions {
  std::string method = "svm-summary";  ///< "svm-summary", "hmm-class" or "imitation".
  std::string protocol = "split";      ///< "split", "kfold:K", "louo" or "loso".
  std::string label_key = "class";     ///< Metadata key holding each series' class.
  std::string stream;                  ///< Stream to classify; empty = the primary stream.
  uint64_t seed = 0;                   ///< kfold shuffle, SVM Platt folds, HMM starts.
  /// svm-summary: the resampled points P of SummaryFeatures. One value fixes
  /// P; several are each scored by the inner cross-validation of the grid
  /// search and the best (ties to the earlier) is used for the fold.
  std::vector<Eigen::Index> resample_points = {10};
  /// svm-summary: weight the z-scored shape block (resampled series and
  /// differences) by sqrt(9 / 2P), so that it and the statistics contribute
  /// equally to the kernel's squared distance (docs/recognition.md section 5).
  bool balance_blocks = true;
  /// svm-summary: the (C, gamma) grid; gamma factors multiply 1/(D*var(X)), X the
  /// z-scored training features. Inner folds are stratified by class (each
  /// class's training series dealt round-robin into `grid.folds` groups).
  classify::GridOptions grid = {.c_values = {1.0, 10.0, 100.0, 1000.0},
                                .gamma_factors = {0.0625, 0.25, 1.0, 4.0}};
  ClassHmmOptions hmm;             ///< hmm-class.
  ImitationEvalOptions imitation;  ///< imitation.
  /// Open-set evaluation (recognition with rejection, issue 17): K classes
  /// held out of each fold's training set (OpenSetHeldOutClasses), their
  /// test series being "unknown"; 0 = the closed-set evaluation. hmm-class
  /// and imitation only (svm-summary has no threshold rule learned on
  /// training data alone).
  int open_set = 0;
  /// hmm-class open set: a class's rejection threshold is this quantile
  /// (numpy's linear rule) of the per-frame log-likelihoods of its own
  /// training series under its model (in [0, 1); 0.05 = about 5 % of the
  /// training series would be rejected).
  double rejection_quantile = 0.05;
  int threads = 0;               ///< Threads for the folds; 0 = OpenMP's default.
  std::string command_line;      ///< For the provenance.
  Reporter* reporter = nullptr;  ///< Progress "classify": one unit per fold.
  /// The processes of a distributed run: the folds are spread over them and
  /// every rank returns the whole result (docs/distributed.md). Null = alone.
  Communicator* communicator = nullptr;
};

/// The classes held out of each of `num_folds` folds' training in an
/// open-set evaluation: the class ids 0 .. num_classes-1 shuffled once by
/// `seed` (core/shuffle.h), then fold f holds out the K entries at positions
/// f*K, f*K + 1, ..., f*K + K - 1 of that order, modulo num_classes (each
/// fold's ids returned ascending). Over the folds every class is thus held
/// out floor(F*K/C) or ceil(F*K/C) times, as evenly as F*K allows.
/// @throws InvalidArgument unless 1 <= K <= num_classes - 1 (one known
///   class at least; with exactly one, recognition with rejection is novelty
///   detection), naming the class count.
std::vector<std::vector<int32_t>> OpenSetHeldOutClasses(int32_t num_classes, size_t num_folds,
                                                        int k, uint64_t seed);

/// The name of the hmm-class rejection rule in result files
/// ("rejection_threshold_rule"): "per-model-quantile:Q".
std::string HmmRejectionRuleName(double quantile);
/// Runs `options.method` under `options.protocol` on `dataset`: per fold, fit
/// on the training series only (scaling included), predict the test series.
/// The vocabulary is ClassVocabulary(dataset, label_key); folds' details hold
/// what the training chose (svm: "resample_points", "c", "gamma",
/// "cv_accuracy", "support_vectors", "features"; hmm: per class "states" and "log_likelihood";
/// imitation: per gesture "states", "components" per modality, "log_likelihood" of the BIC
/// row chosen, and in open-set runs "rejection_thresholds" {log_likelihood, margin} of the
/// observed subset), their seconds where the time went.
///
/// With options.open_set = K > 0 (hmm-class): per fold the classes of
/// OpenSetHeldOutClasses are removed from the training set (z-score
/// included), one model per remaining class is fitted, and every test series
/// is answered (eval::OpenSetAnswer) with the best model's class, the
/// knownness score = its per-frame log-likelihood minus that model's
/// threshold (options.rejection_quantile of its own training series'
/// per-frame log-likelihoods), accepted when the score >= 0. A rejected
/// series is predicted kUnlabelled; result.open_set and every fold's
/// open_set hold the ROC, AUROC and the operating point (eval/roc.h).
/// With the imitation method the answer is imitation::Recognize's: the
/// knownness score is Recognition::score (the model's rule against the
/// thresholds Fit learned by leave-one-out on the fold's training series),
/// accepted when >= 0, and the rule's name ("margin", the seed's, or
/// "likelihood") is result.open_set->rule.
/// @throws InvalidArgument for an unknown method or protocol, --open-set
///   with svm-summary or outside [1, classes - 2], a rejection quantile
///   outside [0, 1), invalid imitation options (imitation::Validate,
///   modalities that do not resolve, an unknown `from` name), a series without
///   the class key, a class without training series in some fold, a missing
///   stream, and whatever feature extraction and training throw.
/// @throws InputError for a protocol the dataset cannot be split by (a
///   `split` value other than "train" / "test", one of the two sets empty,
///   K above the series; eval::ProtocolFolds).
eval::ClassificationResult EvaluateClassification(const Dataset& dataset,
                                                  const ClassificationEvalOptions& options = {});

}  // namespace apprentice::recognition
