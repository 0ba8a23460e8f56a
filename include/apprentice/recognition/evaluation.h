// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The segmentation (per-frame action recognition) evaluation runner behind
/// `apprentice eval`: a method trained and tested on every fold of a protocol
/// (core/dataset.h MakeFolds: louo, loso, kfold:K), decoding each held-out
/// trial whole and scoring its labelled frames as the action-segmentation
/// literature does (eval/segmentation_metrics.h).
///
/// Methods:
/// - `svm`: the per-frame RBF SVM of seed 001 section 3.1 alone;
/// - `svm-hmm`: the SVM followed by one HMM whose states are the actions
///   (seed 001 section 3.2), ClassifierHmm with the emission and duration options;
/// - `hmm-network` / `gmm-hmm-network`: the generative baselines, per-action
///   left-to-right Gaussian (mixture) HMMs in a grammar network;
/// - `hhmm`: the two-level hierarchical HMM of seed 000 (hhmm_recognizer.h) over
///   the features, trained on both levels' labels (`level` = its primitives,
///   `top_level` = its activities) and decoding both; the result holds the
///   top level's scores too (eval::SegmentationResult::top_level);
/// - `hhmm-svm`: the hybrid of seed 000 section 8: the same HHMM over the SVM's
///   per-frame decisions (classifier-posterior emissions), trained on the
///   out-of-subject inner outputs of step 3 below.
///
/// Per fold (seed 001 section 4-5):
/// 1. the feature pipeline (features.h) is fitted on the training trials;
/// 2. the SVM's training set is every `subsample`-th labelled frame of the
///    training trials, grouped by subject; (C, gamma) come from the grid by
///    grouped inner cross-validation; the final SVM is fitted on the whole set
///    with Platt probabilities from the grid's out-of-fold decision values;
/// 3. for the HMM, the classifier's outputs on the *training* trials must come
///    from SVMs that did not train on them: the training subjects are split
///    into the same number of inner groups as the grid (subjects sorted, group
///    = rank mod K), one SVM per group is trained with the chosen (C, gamma) on the
///    other groups' frames, and it labels every frame of its group's trials
///    (with a single training subject -- seed 000's one user -- the groups are
///    the trial indices, i.e. the repetitions, else each demonstration alone);
///    ClassifierHmm is fitted on those outputs and the true labels;
/// 4. every held-out trial is decoded whole with the final SVM (+ HMM).
///
/// Folds run in parallel (eval/protocol.h RunFolds, each fold sequential inside);
/// every random choice is seeded, so results are bit-identical for any thread
/// count. The classifier outputs of a fold are cached in memory (OutputCache)
/// and optionally on disk, keyed by a hash of the exact SVM training set
/// (features, labels, groups), the SVM and grid options and the trials
/// predicted, so `svm` and `svm-hmm` runs share them (the disk format, a
/// versioned CBOR document, is in docs/recognition.md).

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "apprentice/classify/svm.h"
#include "apprentice/core/dataset.h"
#include "apprentice/core/distributed.h"
#include "apprentice/core/reporter.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/recognition/features.h"
#include "apprentice/recognition/hhmm_recognizer.h"
#include "apprentice/recognition/segmentation_methods.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"

namespace apprentice::recognition {

/// The method names EvaluateSegmentation accepts.
std::vector<std::string> SegmentationMethodNames();

/// The protocols EvaluateSegmentation accepts, the default first ("kfold:K"
/// stands for every K >= 2; eval::ProtocolFolds).
std::vector<std::string> SegmentationProtocolNames();

/// The per-trial classifier outputs of one fold: for test trials the final
/// SVM's, for training trials the inner SVM's that did not see them.
struct FoldClassifierOutputs {
  std::map<std::string, FrameClassifierOutput> by_trial;  ///< Keyed by demonstration id.
  io::Json details = io::Json::object();  ///< Grid, chosen (C, gamma), support vectors.
  std::map<std::string, double> seconds;  ///< Time of the fits that made them.
};

/// In-memory cache of fold outputs shared between EvaluateSegmentation calls
/// (thread-safe). Optionally backed by a directory (`<dir>/<key>.outputs`, CBOR
/// with a format and version header; a corrupt or other-version file is
/// ignored and recomputed).
class OutputCache {
 public:
  explicit OutputCache(std::string directory = "") : directory_(std::move(directory)) {}
  std::shared_ptr<const FoldClassifierOutputs> Find(const std::string& key);
  void Store(const std::string& key, std::shared_ptr<const FoldClassifierOutputs> outputs);
  const std::string& directory() const { return directory_; }

 private:
  std::string directory_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const FoldClassifierOutputs>> entries_;
};

/// Missing data by downsampling (seed 000 section 9.1), applied per fold after
/// the features: training trials keep random frames at about train_rate_hz
/// (each frame with probability rate / stream rate, plus one frame of every
/// run of constant labels at the level and the top level that kept none),
/// test trials every round(stream rate / test_rate_hz)-th frame. The labels
/// follow the frames kept; scores count the test frames kept. 0 = every frame.
/// The random frames of a trial depend on the seed and its id only.
struct DownsamplingOptions {
  double train_rate_hz = 0.0;
  double test_rate_hz = 0.0;
};

/// Options of EvaluateSegmentation.
struct SegmentationEvalOptions {
  std::string method = "svm-hmm";
  std::string protocol = "louo";
  std::string level = "gesture";
  FeatureOptions features;
  int subsample = 6;  ///< Every n-th labelled training frame trains the SVM (issue 6 baseline: 6).
  classify::GridOptions grid;  ///< C x gamma grid; folds = min(grid.folds, training subjects).
  /// svm-hmm's decoder, fixed; unset = the best configuration: chosen per fold
  /// among `selection`'s candidates by SelectClassifierHmm on the training trials.
  std::optional<ClassifierHmmOptions> hmm;
  DecoderSelectionOptions selection;
  GaussianNetworkOptions network;  ///< hmm-network / gmm-hmm-network.
  /// hhmm / hhmm-svm: the level of the activities above `level`.
  std::string top_level;
  /// hhmm / hhmm-svm (hhmm-svm always uses classifier-posterior emissions; the
  /// levels, seed and reporter are set from the options above).
  HhmmRecognizerOptions hhmm;
  /// hhmm, and hhmm-svm with hhmm_decoder_fixed: how a trial's frames are
  /// labelled (the posterior rule labels each level by its own marginals).
  DecodeRule hhmm_decode = DecodeRule::kViterbi;
  /// hhmm-svm: false = the scaled-posterior emission weight, the transition
  /// pseudo-count and the decode rule chosen per fold among `selection`'s
  /// candidates on the training trials alone (as the bare svm-hmm's decoder);
  /// true = hhmm.emission_weight, hhmm.transition_pseudo_count and hhmm_decode.
  bool hhmm_decoder_fixed = false;
  DownsamplingOptions downsampling;
  uint64_t seed = 0;             ///< kfold shuffles, SVM Platt folds, HMM initialisation.
  int threads = 0;               ///< Folds in parallel; 0 = OpenMP's default.
  std::string cache_dir;         ///< Non-empty: classifier outputs cached on disk there.
  OutputCache* cache = nullptr;  ///< Optional shared in-memory cache.
  std::string command_line;      ///< For provenance.
  Reporter* reporter = nullptr;  ///< "fold" progress (one unit per finished fold).
  /// The processes of a distributed run: the folds are spread over them and
  /// every rank returns the whole result (docs/distributed.md). Null = alone.
  Communicator* communicator = nullptr;
};

/// Runs `options.method` on every fold of `options.protocol`.
/// Demonstrations without any labelled frame at `options.level` take part in
/// no fold (they cannot be scored; JIGSAWS Needle_Passing subject G).
/// @throws InvalidArgument for an unknown method or protocol, a level the
///   dataset lacks, a two-level method without a top level (or a scorable
///   demonstration without its labels), fewer than two scorable demonstrations, or features the
///   stream cannot provide.
/// @throws InputError for a protocol the dataset cannot be split by
///   (eval::ProtocolFolds: louo without subjects, loso without trials, ...).
eval::SegmentationResult EvaluateSegmentation(const Dataset& dataset,
                                              const SegmentationEvalOptions& options);

/// The options as the result file's "configuration" member.
io::Json SegmentationOptionsToJson(const SegmentationEvalOptions& options);

/// Parses "confusion" / "scaled"; "geometric" / "left-right[:N]" / "fitted".
/// @throws InvalidArgument with the accepted values.
ClassifierEmissionKind ParseEmissionKind(const std::string& text);
DurationOptions ParseDuration(const std::string& text);
/// Parses "viterbi" / "posterior". @throws InvalidArgument with the accepted values.
DecodeRule ParseDecodeRule(const std::string& text);

}  // namespace apprentice::recognition
