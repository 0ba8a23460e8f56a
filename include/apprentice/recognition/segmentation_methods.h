// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Decoders that turn a trial into per-frame action (gesture) labels, trained
/// on labelled trials (seed 001 section 3.2-3.3, section 5):
/// - ClassifierHmm: one HMM whose states are the actions, over a frame
///   classifier's outputs -- emissions the classifier's confusion matrix
///   (estimated on frames the classifier did not train on) or its
///   probabilities as scaled likelihoods (posterior / prior); transitions
///   from labelled counts with pseudo-counts; optional duration models (each
///   action a left-to-right chain of states) against over-segmentation;
///   Viterbi -> labels.
/// - GaussianHmmNetwork: the generative baseline: per-action left-to-right
///   Gaussian (diagonal or mixture) HMMs, sizes chosen by BIC, composed by a
///   gesture-transition grammar into one network (models/network.h) and
///   Viterbi-decoded.
/// Both are immutable once fitted; Decode is const and thread-safe.
///
/// Training trials may contain unlabelled frames (kUnlabelled): they break
/// label runs (no transition is counted across a gap) and are ignored for
/// emission statistics; decoding still labels every frame. The action grammar
/// (both decoders) has initial probabilities from each trial's first labelled
/// run, transitions j != i from adjacent runs plus pseudo-counts, no repeat
/// (durations model run lengths) and no end probabilities: a trial may stop in
/// any state (docs/recognition.md section 4).

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/labels.h"
#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"
#include "apprentice/io/json.h"

namespace apprentice::recognition {

/// A frame classifier's outputs on one trial.
struct FrameClassifierOutput {
  std::vector<int32_t> decisions;  ///< T: class per frame in [0, C), or -1 = no decision.
  /// T x C class probabilities; empty (0 x 0) if the classifier gives none.
  FrameMatrix probabilities;
};

/// How a ClassifierHmm reads the classifier.
enum class ClassifierEmissionKind {
  kConfusion,         ///< B(i, c) = P(classifier says c | action i), seed 001 section 3.2.
  kScaledLikelihood,  ///< p(x | i) ~ P(i | x) / P(i) (hybrid HMM/ANN).
};

/// Duration model of each action inside a decoder.
enum class DurationModel {
  kGeometric,  ///< One state per action with a self-loop (seed 001 as published).
  /// `states_per_action` states in a chain, self-loops matched to the mean duration.
  kLeftToRight,
  /// Per action, the chain length and self-loop matched to the training
  /// durations' mean and variance (negative binomial).
  kFitted,
};

struct DurationOptions {
  DurationModel model = DurationModel::kFitted;
  int states_per_action = 4;  ///< For kLeftToRight.
  int max_states = 30;        ///< Cap for kFitted.
  /// kLeftToRight and kFitted never use fewer than this self-loop per state
  /// (the chain length is capped at floor(m (1 - min_self_loop)) for mean m), so a
  /// duration never becomes deterministic when few training runs happen to
  /// have equal lengths (variance 0 would give n = m states and p = 0).
  double min_self_loop = 0.1;
};

/// How a ClassifierHmm turns the HMM into one label per frame.
enum class DecodeRule {
  kViterbi,  ///< The most probable state path (seed 001 section 3.2): whole segments.
  /// Per frame the action of largest posterior marginal P(action at t | trial)
  /// (forward-backward, summed over the action's duration states): the
  /// minimum-expected-frame-error labelling (docs/recognition.md section 3).
  kPosterior,
};

/// "viterbi" / "posterior", as result files and the command line name them.
const char* DecodeRuleName(DecodeRule rule);

struct ClassifierHmmOptions {
  ClassifierEmissionKind emission = ClassifierEmissionKind::kConfusion;
  DecodeRule decode = DecodeRule::kViterbi;
  DurationOptions duration;
  double transition_pseudo_count = 1.0;  ///< Added to every allowed action -> action count.
  double emission_pseudo_count = 1.0;    ///< Added to every confusion cell.
  /// Emission weight (exponent on the emission log-likelihood, 1 = plain HMM). Documented lever
  /// against over-segmentation.
  double emission_weight = 1.0;
  /// kScaledLikelihood: probabilities below this are raised to it before
  /// log q - log prior, so one overconfident 0 cannot make a trial impossible.
  double probability_floor = 1e-6;
};

/// The most duration states (summed over the actions) ClassifierHmm::FromParameters
/// accepts: the decoder's chain is dense (states^2 transitions, 128 MiB at the limit),
/// and seed 001's fitted durations use at most 30 per action (DurationOptions::max_states).
inline constexpr int64_t kMaxClassifierHmmStates = 4096;

/// Everything a fitted ClassifierHmm is: what a model file stores
/// (svm_hmm_recognizer.h); FromParameters rebuilds the same decoder, bit for bit.
struct ClassifierHmmParameters {
  int32_t num_actions = 0;
  ClassifierHmmOptions options;
  Eigen::VectorXd initial;      ///< K: P(first action), the grammar's.
  Eigen::MatrixXd transitions;  ///< K x K: P(next action | action ended), rows sum to 1.
  /// Per action its duration chain and the training runs' moments it was matched to.
  struct Action {
    int states = 1;        ///< Chain length.
    double self_loop = 0;  ///< Per state, in [0, 1).
    int64_t runs = 0;
    double mean_duration = 0, duration_variance = 0;
  };
  std::vector<Action> actions;
  Eigen::MatrixXd confusion;  ///< K x K, rows probability vectors (kConfusion; else empty).
  Eigen::VectorXd priors;     ///< K positive, summing to 1 (kScaledLikelihood; else empty).
};

class ClassifierHmm {
 public:
  /// `truth[i]` and `outputs[i]` describe training trial i (same length);
  /// `outputs` must come from a classifier that did not train on those frames.
  /// @throws InvalidArgument on mismatched sizes, ids outside [0, num_actions),
  ///   probabilities missing for kScaledLikelihood, or no labelled frame.
  static ClassifierHmm Fit(std::span<const LabelTrack> truth,
                           std::span<const FrameClassifierOutput> outputs, int32_t num_actions,
                           const ClassifierHmmOptions& options = {});
  /// Labels of one trial by `options.decode` (every frame labelled).
  LabelTrack Decode(const FrameClassifierOutput& output) const;
  /// What was fitted (grammar, durations, confusion) for the result file.
  io::Json Describe() const;
  /// T x K: per frame P(action | whole trial), the forward-backward marginals
  /// summed over each action's duration states (what kPosterior decodes by).
  /// @throws InvalidArgument as Decode.
  FrameMatrix ActionPosteriors(const FrameClassifierOutput& output) const;
  ClassifierHmmParameters Parameters() const;
  /// @throws InvalidArgument naming the first bad entry (sizes, probabilities,
  ///   options as Fit checks them, more than kMaxClassifierHmmStates states).
  static ClassifierHmm FromParameters(const ClassifierHmmParameters& parameters);
  int32_t num_actions() const;
  const ClassifierHmmOptions& options() const;

  struct State;
  /// The inside (defined privately in src/recognition).
  const State& state() const;
  explicit ClassifierHmm(std::shared_ptr<const State> state);

 private:
  std::shared_ptr<const State> state_;
};

enum class GaussianEmissionKind { kDiagonal, kMixtureDiagonal };

struct GaussianNetworkOptions {
  GaussianEmissionKind emission = GaussianEmissionKind::kDiagonal;
  int mixture_components = 3;  ///< For kMixtureDiagonal.
  int min_states = 1;          ///< BIC range of each action's left-to-right HMM.
  int max_states = 8;
  int max_jump = 1;
  int iterations = 30;
  double tolerance = 1e-4;
  double variance_floor = 1e-3;
  double transition_pseudo_count = 1.0;
  uint64_t seed = 0;
  Reporter* reporter = nullptr;
};

class GaussianHmmNetwork {
 public:
  /// `features[i]` (T_i x D) and `truth[i]` describe training trial i.
  /// @throws InvalidArgument on mismatched sizes or an action without frames.
  static GaussianHmmNetwork Fit(std::span<const FrameMatrix> features,
                                std::span<const LabelTrack> truth, int32_t num_actions,
                                const GaussianNetworkOptions& options = {});
  LabelTrack Decode(ConstFramesView features) const;
  io::Json Describe() const;  ///< Chosen sizes, BIC tables, grammar.

  struct State;
  explicit GaussianHmmNetwork(std::shared_ptr<const State> state);

 private:
  std::shared_ptr<const State> state_;
};

}  // namespace apprentice::recognition
