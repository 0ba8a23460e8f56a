// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The seed-001 recogniser as a model of its own (issues 19, 20): the
/// per-frame RBF SVM with Platt probabilities (seed 001 section 3.1) and the
/// HMM over its outputs (section 3.2, ClassifierHmm), with the fitted feature
/// pipeline (features.h) and the label vocabulary, fitted once, saved as a
/// model file of kind "svm-hmm-recognizer" (docs/formats.md), and run on new
/// trials whole (Recognize) or live (SvmHmmStream).
///
/// FitSvmHmmRecognizer runs the steps of one `apprentice eval --method
/// svm-hmm` fold (evaluation.h steps 1-3: features, grid search, final SVM with
/// Platt sigmoids from the grid's out-of-fold values, inner out-of-subject SVMs,
/// decoder selection, ClassifierHmm) through the same code as the evaluation
/// runner, so a recogniser fitted on a fold's training trials labels the
/// fold's test trials exactly as that eval fold does.
///
/// @code
///   recognition::SvmHmmOptions options;            // eval's svm-hmm defaults
///   const auto r = recognition::FitSvmHmmRecognizer(dataset, options);
///   recognition::WriteSvmHmmRecognizer("r.json", r, CurrentProvenance("", 0, 1, 1));
///   const auto file = recognition::ReadSvmHmmRecognizer("r.json");
///   LabelTrack labels = file.recognizer.Recognize(dataset[0]).labels;
/// @endcode

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/classify/svm.h"
#include "apprentice/core/dataset.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/provenance.h"
#include "apprentice/core/reporter.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"
#include "apprentice/recognition/features.h"
#include "apprentice/recognition/segmentation_methods.h"

namespace apprentice::recognition {

/// The fixed decoder that the command line's svm-hmm variant flags start
/// from: scaled likelihoods, fitted durations, emission weight 0.3, Viterbi,
/// transition pseudo-count 1 (the best fixed configuration before per-fold
/// selection, docs/results.md section 1).
ClassifierHmmOptions DefaultClassifierHmmOptions();

/// The candidate decoders a bare `--method svm-hmm` chooses among in every
/// fold (SelectClassifierHmm): `base` with each emission weight x decode rule
/// x transition pseudo-count, in that nesting order (ties keep the earlier).
struct DecoderSelectionOptions {
  ClassifierHmmOptions base = DefaultClassifierHmmOptions();
  std::vector<double> emission_weights = {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0};
  std::vector<DecodeRule> decodes = {DecodeRule::kViterbi, DecodeRule::kPosterior};
  std::vector<double> transition_pseudo_counts = {0.0, 1.0};
};

/// What SelectClassifierHmm chose, and the inner score of every candidate.
struct DecoderSelection {
  ClassifierHmmOptions chosen;
  /// {"criterion", "candidates": [{emission_weight, decode,
  /// transition_pseudo_count, frame_accuracy, edit_score, score}], "chosen"}.
  io::Json table;
};

/// Chooses a ClassifierHmm configuration on training trials alone, by
/// cross-validation over `groups` (one inner group id per trial -- the same
/// subject groups whose out-of-group SVM outputs `outputs` are): for every
/// candidate and group g, the decoder is fitted on the other groups' trials
/// and decodes g's; the pooled predictions are scored, and the candidate of
/// largest frame accuracy + edit score (both fractions) wins.
/// @throws InvalidArgument if sizes differ, fewer than two distinct groups,
///   or no candidate (an empty list); as ClassifierHmm::Fit otherwise.
DecoderSelection SelectClassifierHmm(std::span<const LabelTrack> truth,
                                     std::span<const FrameClassifierOutput> outputs,
                                     std::span<const int32_t> groups, int32_t num_actions,
                                     const LabelVocabulary& vocabulary,
                                     const DecoderSelectionOptions& options = {});

/// How FitSvmHmmRecognizer fits: the svm-hmm options of `apprentice eval`
/// (SegmentationEvalOptions), with the same defaults.
struct SvmHmmOptions {
  std::string level = "gesture";  ///< The label level recognised.
  FeatureOptions features;        ///< Ignored by the feature-level fit.
  int subsample = 6;              ///< Every n-th labelled training frame trains the SVM (>= 1).
  classify::GridOptions grid;     ///< C x gamma grid; folds = min(grid.folds, inner groups).
  /// Fixed (C, gamma): no grid search, Platt sigmoids on min(3, groups)
  /// grouped folds of the SVM's own training set. Unset = the grid (as eval).
  std::optional<classify::SvmParameters> svm;
  /// The decoder, fixed; unset = chosen among `selection`'s candidates on the
  /// training trials (SelectClassifierHmm), as a bare `eval --method svm-hmm`.
  std::optional<ClassifierHmmOptions> hmm;
  DecoderSelectionOptions selection;
  uint64_t seed = 0;  ///< SVM Platt folds (the only random choice).
};

/// Training trials whose features the caller computed (the Python module):
/// trial i is features[i] (T_i x D), truth[i] (T_i labels at the level,
/// kUnlabelled allowed) and groups[i] (its subject; empty = every trial its
/// own group). The inner cross-validation groups are these groups, or the
/// trials alone when fewer than two distinct groups are given.
struct SvmHmmTrainingTrials {
  std::vector<FrameMatrix> features;
  std::vector<LabelTrack> truth;
  std::vector<std::string> groups;
};

/// What Recognize says of one trial.
struct SvmHmmRecognition {
  LabelTrack labels;  ///< T: the decoded action of every frame (ids of labels()).
  /// The SVM alone: T decisions and T x K Platt probabilities.
  FrameClassifierOutput svm;
  /// T x K: P(action | whole trial) from the HMM (ClassifierHmm::ActionPosteriors),
  /// only when asked for (0 x 0 otherwise: one more forward-backward pass).
  FrameMatrix posteriors;
};

/// A fitted seed-001 recogniser. Immutable and cheap to copy (shared state);
/// every method is const and thread-safe.
class SvmHmmRecognizer {
 public:
  /// Assembles a recogniser from its parts (FitSvmHmmRecognizer, the file
  /// reader). `features` null = a feature-level recogniser (Recognize of a
  /// Demonstration refused). `details` records the fit (grid table, chosen C and
  /// gamma, the decoder selection table, training ids).
  /// @throws InvalidArgument unless the SVM has probabilities, and the SVM's
  ///   classes, the HMM's actions and `labels` agree in number, and the SVM's
  ///   dimension is the features'.
  SvmHmmRecognizer(std::shared_ptr<const FrameFeatures> features, classify::Svm svm,
                   ClassifierHmm hmm, LabelVocabulary labels, std::string level,
                   io::Json details = io::Json::object());

  /// The features of `demonstration` (the fitted pipeline), then RecognizeFeatures.
  /// @throws InvalidArgument for a feature-level recogniser, or a stream
  ///   without the pipeline's channels.
  SvmHmmRecognition Recognize(const Demonstration& demonstration, bool posteriors = false) const;
  /// One whole trial's feature frames (T x dimension()).
  /// @throws InvalidArgument on a wrong width or a non-finite value.
  SvmHmmRecognition RecognizeFeatures(ConstFramesView features, bool posteriors = false) const;

  /// Null for a feature-level recogniser.
  const std::shared_ptr<const FrameFeatures>& features() const;
  const classify::Svm& svm() const;
  const ClassifierHmm& hmm() const;
  const LabelVocabulary& labels() const;
  const std::string& level() const;
  const io::Json& details() const;
  Eigen::Index dimension() const;  ///< Feature frame width.

 private:
  struct State;
  std::shared_ptr<const State> state_;
};

/// Fits on the demonstrations `train` of `dataset` (those without a labelled
/// frame at the level are skipped, as eval skips them), evaluation.h steps
/// 1-3. `reporter` gets the stage progress ("svm-hmm fit").
/// @throws InvalidArgument for a level the dataset lacks, fewer than two
///   training demonstrations with labels, bad options; as the steps otherwise.
SvmHmmRecognizer FitSvmHmmRecognizer(const Dataset& dataset, const std::vector<size_t>& train,
                                     const SvmHmmOptions& options, Reporter* reporter = nullptr);
/// Fits on every demonstration of `dataset`.
SvmHmmRecognizer FitSvmHmmRecognizer(const Dataset& dataset, const SvmHmmOptions& options,
                                     Reporter* reporter = nullptr);
/// Fits on feature frames (options.features unused); `labels` names the
/// actions (ids 0..K-1 of the truth tracks).
/// @throws InvalidArgument on mismatched sizes, ids outside the vocabulary,
///   fewer than two trials, non-finite features.
SvmHmmRecognizer FitSvmHmmRecognizer(const SvmHmmTrainingTrials& trials,
                                     const LabelVocabulary& labels, const SvmHmmOptions& options,
                                     Reporter* reporter = nullptr);

/// Live decoding over an immutable recogniser (which must outlive it): one
/// feature frame at a time through the SVM and a fixed-lag Viterbi
/// (models/online_viterbi.h) over the HMM's chain. The label of frame t is
/// final once frame t + lag has arrived; Finish decides the rest. With lag >=
/// the trial's length the labels equal RecognizeFeatures' Viterbi labels bit
/// for bit (a recogniser whose decode rule is kPosterior is decoded by Viterbi
/// here: posterior marginals need the whole trial); with a smaller lag a
/// label may differ from the batch one.
class SvmHmmStream {
 public:
  /// @throws InvalidArgument if lag < 0.
  SvmHmmStream(const SvmHmmRecognizer& recognizer, int64_t lag);
  ~SvmHmmStream();
  SvmHmmStream(SvmHmmStream&&) noexcept;
  SvmHmmStream& operator=(SvmHmmStream&&) noexcept;

  /// Adds one feature frame (dimension() values): the decided label of frame
  /// frames() - 1 - lag, or nullopt while fewer than lag + 1 frames arrived.
  /// @throws InvalidArgument on a wrong width or non-finite value (the stream
  ///   is then unchanged).
  std::optional<int32_t> Push(std::span<const double> features);
  /// The labels of the frames not yet decided, oldest first; resets the stream.
  /// @throws InvalidArgument if no frame has arrived.
  std::vector<int32_t> Finish();
  void Reset();
  int64_t lag() const;
  int64_t frames() const;  ///< Pushed since the last Finish / Reset.

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The model-file kind and its newest version.
inline constexpr std::string_view kSvmHmmRecognizerKind = "svm-hmm-recognizer";
inline constexpr int kSvmHmmRecognizerVersion = 1;

/// The model file's JSON (schema docs/schemas/model-svm-hmm-recognizer.schema.json):
/// the io/model_file.h envelope, "level", "labels", "features" (the fitted
/// pipeline and its options, or null), "svm" (io/svm_file.h members), "hmm"
/// (ClassifierHmmParameters) and "fit" (the recogniser's details). Every double is
/// written shortest-round-trip, so a file read back decodes bit for bit as the
/// recogniser written, and the same recogniser gives the same bytes.
io::Json SvmHmmRecognizerToJson(const SvmHmmRecognizer& recognizer, const Provenance& provenance);

/// A parsed "svm-hmm-recognizer" file.
struct SvmHmmRecognizerFile {
  io::ModelHeader header;
  SvmHmmRecognizer recognizer;
};

/// Parses and validates a model file's text.
/// @throws InputError naming the file and the JSON Pointer of the first bad member.
SvmHmmRecognizerFile ParseSvmHmmRecognizer(std::string_view text, std::string file);
/// Reads `path` (bounded by io::JsonReadLimits()).
SvmHmmRecognizerFile ReadSvmHmmRecognizer(const std::string& path);
/// Writes atomically (temporary file + rename).
void WriteSvmHmmRecognizer(const std::string& path, const SvmHmmRecognizer& recognizer,
                           const Provenance& provenance);
/// What `apprentice model check --json` says of a valid file: file, kind,
/// version, level, labels, feature dimension and input channels, C, gamma,
/// support vectors, the decoder (emission, decode rule, weight, states) and provenance.
io::Json SvmHmmRecognizerDescription(const std::string& path, const SvmHmmRecognizerFile& file);

}  // namespace apprentice::recognition
