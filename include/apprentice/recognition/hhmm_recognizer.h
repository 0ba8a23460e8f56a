// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Two-level recognition with the hierarchical HMM of seed 000 (models/hhmm.h):
/// from trials labelled at two levels -- L, the primitives (JIGSAWS gestures,
/// the seed's action primitives) and T, the activities (JIGSAWS tasks, the
/// seed's POUR, DRINK ...) -- build the HHMM's structure, estimate it from the
/// labels, optionally refine it by EM, and decode a trial to both levels.
///
/// Structure from labels (HhmmLayoutFromLabels; docs/hhmm.md):
/// - the activities are the labels of T that label some frame (vocabulary order);
/// - a label of T named like a label of L is a *free primitive* (seed 000
///   section 5, APPRH and RETRT): an activity of one slot, its primitive of
///   the same name; its frames must carry that L label;
/// - every other activity has one slot per L label seen under it;
/// - an L label is *shared* (one primitive, tied parameters, several
///   parents) when listed in `shared`, or with auto sharing when it is seen
///   under 2 or more activities; an L label not shared but seen under several
///   activities becomes one primitive per activity, named "G3@Suturing", which
///   decodes back to G3 at level 1.
///
/// Training: maximum-likelihood estimates from the fully labelled runs of
/// frames (train::EstimateHhmmFromLabels), then `iterations` EM updates
/// (train::HhmmEm) constrained by both levels' labels (supervised) or by the
/// activity labels only (semi-supervised: the primitives are latent).
///
/// Observations: each trial's frames (T x D). Gaussian kinds use them as they
/// are; the discrete kinds read whole numbers >= 0 (NaN = missing): one column
/// of symbols ("categorical"), of classes ("classifier-posterior", e.g. a frame
/// classifier's decisions, for the hybrid of seed 000 section 8) or one
/// channel per column ("product-categorical"); "scaled-posterior" reads a
/// frame classifier's class posteriors, one column per label of L (the
/// primitive vocabulary's order), NaN = missing.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/distributed.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"
#include "apprentice/io/json.h"
#include "apprentice/models/any_hhmm.h"

namespace apprentice::recognition {

/// An emission of the recogniser: a kind of models::AnyHhmm (EmissionKindIndex)
/// and, for mixtures, the Gaussians per production state.
struct HhmmEmissionSpec {
  size_t kind = 1;  ///< gaussian-diag.
  Eigen::Index components = 0;
};

/// "gaussian-diag", "gaussian-full", "gmm-diag:K", "gmm-full:K" (K in [1,
/// 1000]), "categorical", "product-categorical", "classifier-posterior" or
/// "scaled-posterior".
/// @throws InvalidArgument naming the accepted forms.
HhmmEmissionSpec ParseHhmmEmission(const std::string& text);
/// The text ParseHhmmEmission reads back ("gmm-diag:3").
std::string HhmmEmissionName(const HhmmEmissionSpec& spec);

/// How the structure follows the labels.
struct HhmmLayoutOptions {
  /// true: an L label seen under 2+ activities is shared; false: exactly the
  /// labels in `shared` are.
  bool auto_shared = true;
  std::vector<std::string> shared;
  /// Production states of every primitive: 1 = the seed's form (eq. 5); N > 1
  /// a left-to-right sub-chain (self-loops, one step forward, exit from every
  /// state: small from the inner ones, so a short run stays possible).
  /// With `fitted_states` the most states a primitive gets.
  int primitive_states = 1;
  /// true: per primitive the chain length matched to the mean m and variance v
  /// of its labelled training runs, round(m^2 / (m + v)) states (the sum of n
  /// geometric durations, a negative binomial: svm-hmm's fitted durations,
  /// docs/recognition.md section 4), at most `primitive_states` and at most
  /// floor(0.9 m), at least 1; the estimate from labels then gives each state
  /// the self-loop 1 - n / m that matches the mean.
  bool fitted_states = false;
};

/// `--primitive-states`: "N" (1 to 1000 states per primitive), "fitted"
/// (fitted_states, at most 30) or "fitted:N" (at most N).
/// @throws InvalidArgument naming the accepted forms.
void ParsePrimitiveStates(const std::string& text, HhmmLayoutOptions& layout);
/// The text ParsePrimitiveStates reads back ("5", "fitted:30").
std::string PrimitiveStatesName(const HhmmLayoutOptions& layout);

/// `--shared`: "auto" (auto_shared), "none" (no label shared) or labels
/// separated by ',' (exactly those shared).
/// @throws InvalidArgument for an empty name.
HhmmLayoutOptions ParseSharedPrimitives(const std::string& text);

/// The structure derived from labels (no parameters yet).
struct HhmmLayout {
  std::vector<std::string> primitive_names;   ///< Per primitive ("G3" or "G3@Suturing").
  std::vector<std::string> primitive_labels;  ///< Per primitive: its L label ("G3").
  std::vector<std::string> activity_names;    ///< Per activity: its T label.
  std::vector<std::vector<int32_t>> slots;    ///< Per activity: the primitive of each slot.
  std::vector<bool> free;                     ///< Per activity: a free primitive.
  std::vector<bool> shared;                   ///< Per primitive: 2+ parents.
};

/// The layout of trials labelled at both levels: `primitives[i]` and
/// `activities[i]` are trial i's tracks (ids of the two vocabularies).
/// @throws InvalidArgument for tracks of different lengths, no frame labelled
///   at both levels, a `shared` name that is no label of L, or a free
///   primitive's frame carrying another L label.
HhmmLayout HhmmLayoutFromLabels(std::span<const LabelTrack> primitives,
                                std::span<const LabelTrack> activities,
                                const LabelVocabulary& primitive_vocabulary,
                                const LabelVocabulary& activity_vocabulary,
                                const HhmmLayoutOptions& options = {});

/// Options of HhmmRecognizer::Fit.
struct HhmmRecognizerOptions {
  std::string primitive_level = "gesture";  ///< Names written into the model.
  std::string activity_level = "task";
  HhmmLayoutOptions layout;
  HhmmEmissionSpec emission;
  /// EM updates after the estimate from labels (0 = the estimate itself).
  int iterations = 0;
  /// EM with the activity labels only (primitives latent); else both levels.
  bool semi_supervised = false;
  /// true: every trial is a whole demonstration, so the top level has end
  /// probabilities (estimated from where the labelled runs end) and a decoded
  /// trial ends where an activity ends; false: a trial may be cut off in any
  /// state (a stream), the top level has none.
  bool complete_trials = true;
  double tolerance = 1e-6;  ///< EM stops when it gains less than this relative amount.
  /// Decoded frames per training frame (> 0; 1 = the same rate). Training
  /// frames that are a random subset of a recording (seed 000 section 9.1,
  /// frames removed) shorten every run, so a model decoding at another rate
  /// has every dwell stretched by this factor after training: each self-loop
  /// a of a primitive chain (2+ states), and each slot self-transition of a
  /// one-state primitive, becomes max(0, 1 - (1 - a) / scale), the rest of
  /// its row scaled to stay stochastic; fitted chain lengths match the runs'
  /// durations times the scale.
  double duration_scale = 1.0;
  double variance_floor = 1e-3;
  double transition_pseudo_count = 1.0;  ///< Added to every allowed transition count.
  /// The top level's pseudo-count: 0 = pi^2, A^2 and the end from the
  /// labelled activity sequences alone, as seed 001's grammar ("calculated
  /// directly from the training data"). A transition no training trial shows
  /// then never happens -- e.g. a JIGSAWS trial never changes task, where a
  /// pseudo-count of 1 let a trial switch task whenever a stretch of its
  /// gestures fitted the other task's better (task frame accuracy 86 % at
  /// LOUO against 98 % of whole trials recognised).
  double top_pseudo_count = 0.0;
  double symbol_pseudo_count = 1.0;  ///< Added to every categorical count (and class prior).
  /// scaled-posterior only (the hybrid of seed 000 section 8 over a frame
  /// classifier's class posteriors, one column per label of L in vocabulary
  /// order): the emission weight w > 0 and the floor of a posterior
  /// (models::ScaledPosteriorEmission); the class priors are the labelled
  /// training frames' frequencies plus symbol_pseudo_count (a class that no
  /// primitive stands for and no frame carries counts 1: no state reads it).
  double emission_weight = 1.0;
  double probability_floor = 1e-6;
  uint64_t seed = 0;  ///< Of the mixtures' k-means++ starts.
  Reporter* reporter = nullptr;
  /// The processes of a distributed run (`hhmm fit` under mpirun,
  /// docs/distributed.md). Rank r of P needs only the trials of its chunks
  /// (train/sharding.h ShardOf over the trials); the others may be
  /// placeholders of 0 frames (the same columns) and empty tracks. The
  /// trials' checks, the layout's frame counts, the class priors, the
  /// largest symbols and the runs' lengths are gathered; the primitives'
  /// starts, the estimate from labels and the EM E-steps are per-chunk sums
  /// merged in chunk order, so the model is the same bits for any number of
  /// processes, 1 included, and an error is the lowest trial's on every rank.
  /// Null = this process alone (every trial, the same chunks).
  Communicator* communicator = nullptr;
};

/// A trial decoded at both levels.
struct HhmmDecoding {
  double log_likelihood = 0;         ///< log p(x) (forward).
  double path_log_probability = 0;   ///< Of the Viterbi path.
  LabelTrack primitives;             ///< Viterbi, ids of primitive_labels().
  LabelTrack activities;             ///< Viterbi, ids of activity_labels().
  FrameMatrix primitive_posteriors;  ///< T x primitive_labels().size(): P(L label at t | x).
  FrameMatrix activity_posteriors;   ///< T x activity_labels().size().
};

/// A fitted (or read) two-level recogniser. Immutable; const members are
/// thread-safe.
class HhmmRecognizer {
 public:
  /// `features[i]` (T_i x D) with the tracks of trial i at both levels.
  /// @throws InvalidArgument as HhmmLayoutFromLabels, for mismatched sizes,
  ///   frames the emission kind cannot read, or when estimation fails.
  static HhmmRecognizer Fit(std::span<const FrameMatrix> features,
                            std::span<const LabelTrack> primitives,
                            std::span<const LabelTrack> activities,
                            const LabelVocabulary& primitive_vocabulary,
                            const LabelVocabulary& activity_vocabulary,
                            const HhmmRecognizerOptions& options);
  /// The recogniser of parameters (a model file's). @throws InvalidArgument as models::Validate.
  explicit HhmmRecognizer(models::HhmmParameters parameters);

  const models::HhmmParameters& parameters() const;
  const models::AnyHhmm& model() const;
  /// Level 1's labels (the primitives' labels, distinct, in primitive order).
  const LabelVocabulary& primitive_labels() const;
  /// Level 2's labels (the activities).
  const LabelVocabulary& activity_labels() const;
  /// What a frame holds (models::FrameWidthOf): D dimensions, C channels ...
  models::FrameWidth frame_width() const;

  /// @throws InvalidArgument for another frame width, frames the kind cannot
  ///   read or a trial of probability 0.
  HhmmDecoding Decode(ConstFramesView frames) const;
  /// log p(x); -inf for an impossible trial. @throws InvalidArgument as Decode.
  double LogLikelihood(ConstFramesView frames) const;

  /// The training trace (log-likelihood per EM update, counts), for reports.
  const io::Json& fit_report() const;

  struct State;

 private:
  explicit HhmmRecognizer(std::shared_ptr<const State> state);
  std::shared_ptr<const State> state_;
};

/// The dataset-to-model layer: each demonstration's stream `stream` (empty =
/// primary) as its frames, and its tracks of `primitive_level` and
/// `activity_level`. @throws InvalidArgument naming a demonstration without
///   one of the levels, or an unknown level or stream.
struct HhmmDatasetTrials {
  std::vector<FrameMatrix> frames;
  std::vector<LabelTrack> primitives;
  std::vector<LabelTrack> activities;
  std::vector<std::string> ids;
};
HhmmDatasetTrials HhmmTrialsOf(const Dataset& dataset, std::span<const size_t> indices,
                               const std::string& stream, const std::string& primitive_level,
                               const std::string& activity_level);
/// The frames only (for decoding and scoring).
std::vector<FrameMatrix> HhmmFramesOf(const Dataset& dataset, std::span<const size_t> indices,
                                      const std::string& stream);

}  // namespace apprentice::recognition
