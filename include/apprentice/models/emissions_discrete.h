// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Discrete emissions for the HMM engine (see EmissionModel in hmm.h):
/// several independent categorical channels, and the emissions that observe
/// a frame classifier's output (seed 001 section 3.2: the SVM's output is the HMM's
/// observation, and its confusion matrix is the observation matrix B).

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/models/hmm.h"

namespace apprentice::models {

/// T x C symbol ids, row-major (frame t is row t), -1 = missing.
using SymbolMatrix = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstSymbolsView = Eigen::Map<const SymbolMatrix>;

/// C independent categorical channels; channel c has M_c symbols and
/// P(symbol m in channel c | state i) = probabilities[c](i, m). A frame's
/// likelihood is the product over its channels (log-likelihood
/// Sigma_c log P_c(x_tc | i)); the id -1 marks a value missing in that channel,
/// which contributes 1 (a frame missing in every channel has likelihood 1).
/// Seed 001 Table 1 makes several discrete primitive streams from one
/// recording (e.g. one per finger); this emission observes them jointly
/// without forming the product alphabet Pi_c M_c.
class ProductCategoricalEmission {
 public:
  using Sequence = ConstSymbolsView;
  static constexpr int32_t kMissing = -1;

  /// @throws InvalidArgument unless C >= 1 and every channel is N x M_c
  ///   (the same N >= 1, M_c >= 1) with rows that are probability vectors
  ///   (within 1e-9).
  explicit ProductCategoricalEmission(std::vector<Eigen::MatrixXd> probabilities);

  Eigen::Index num_states() const { return probabilities_.front().rows(); }
  Eigen::Index num_channels() const { return static_cast<Eigen::Index>(probabilities_.size()); }
  Eigen::Index num_symbols(Eigen::Index channel) const {
    return probabilities_[static_cast<size_t>(channel)].cols();
  }
  const std::vector<Eigen::MatrixXd>& probabilities() const { return probabilities_; }
  static Eigen::Index SequenceLength(const Sequence& x) { return x.rows(); }

  /// @throws InvalidArgument if x has another number of columns than C or a
  ///   symbol lies outside [-1, M_c).
  void LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const;

  /// Expected symbol counts per channel and state.
  class Accumulator {
   public:
    explicit Accumulator(const ProductCategoricalEmission& e);
    void Add(const Sequence& x, const LogLikelihoodMatrix& gamma);
    void Merge(const Accumulator& other);
    /// Every statistic times `factor` (stepwise online EM, train/hhmm_training.h).
    void Scale(double factor) {
      weight_ *= factor;
      for (Eigen::MatrixXd& c : counts_) c *= factor;
    }
    /// Sigma_t gamma_ti over frames with at least one observed channel.
    Eigen::VectorXd state_weights() const { return weight_; }
    /// Calls f(double* data, Eigen::Index size) on every statistic, in a
    /// fixed order (the exchange of a distributed E-step, train/baum_welch.h).
    template <class F>
    void ForEachArray(F&& f) {
      f(weight_.data(), weight_.size());
      for (Eigen::MatrixXd& c : counts_) f(c.data(), c.size());
    }
    const std::vector<Eigen::MatrixXd>& counts() const { return counts_; }

   private:
    Eigen::VectorXd weight_;
    std::vector<Eigen::MatrixXd> counts_;  // per channel N x M_c
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }
  /// Per channel (counts + pseudo_count) / row total; a (state, channel)
  /// without data keeps its row.
  ProductCategoricalEmission Maximize(const Accumulator& acc,
                                      const EmissionTrainingOptions& options) const;

 private:
  std::vector<Eigen::MatrixXd> probabilities_;
  // Per channel M_c x N row-major log-probabilities: one frame's states contiguous.
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> log_tables_;
};

/// The observation matrix of seed 001 section 3.2: the HMM observes, per frame, the
/// class that a frame classifier (the paper's SVM) outputs, and
/// confusion(i, c) = P(classifier says c | state i). Estimated from labelled
/// data this is the classifier's confusion matrix (rows normalised); with
/// `trainable` false it stays fixed under Baum-Welch (seed 001 section 3.3: "if the
/// observation probabilities of the primitives are also known in advance,
/// only the transition matrix of the HMM needs to be updated"), and with
/// `trainable` true Baum-Welch re-estimates it like a categorical emission.
/// A sequence is one class id per frame; -1 = missing (likelihood 1).
class ClassifierPosteriorEmission {
 public:
  using Sequence = std::span<const int32_t>;
  static constexpr int32_t kMissing = -1;

  /// @throws InvalidArgument unless confusion is N x C (N, C >= 1) with rows
  ///   that are probability vectors (within 1e-9).
  explicit ClassifierPosteriorEmission(Eigen::MatrixXd confusion, bool trainable = false);

  Eigen::Index num_states() const { return confusion_.rows(); }
  Eigen::Index num_classes() const { return confusion_.cols(); }
  const Eigen::MatrixXd& confusion() const { return confusion_; }
  bool trainable() const { return trainable_; }
  static Eigen::Index SequenceLength(Sequence x) { return static_cast<Eigen::Index>(x.size()); }

  /// @throws InvalidArgument for a class outside [-1, C).
  void LogLikelihood(Sequence x, LogLikelihoodMatrix& out) const;

  /// Expected (state, observed class) counts.
  class Accumulator {
   public:
    explicit Accumulator(const ClassifierPosteriorEmission& e);
    void Add(Sequence x, const LogLikelihoodMatrix& gamma);
    void Merge(const Accumulator& other);
    /// Every statistic times `factor` (stepwise online EM, train/hhmm_training.h).
    void Scale(double factor) { counts_ *= factor; }
    Eigen::VectorXd state_weights() const { return counts_.rowwise().sum(); }
    const Eigen::MatrixXd& counts() const { return counts_; }
    /// Calls f(double* data, Eigen::Index size) on every statistic, in a
    /// fixed order (the exchange of a distributed E-step, train/baum_welch.h).
    template <class F>
    void ForEachArray(F&& f) {
      f(counts_.data(), counts_.size());
    }

   private:
    Eigen::MatrixXd counts_;  // N x C
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }
  /// A fixed emission returns itself; a trainable one (counts +
  /// pseudo_count) / row total, a state without data keeping its row.
  ClassifierPosteriorEmission Maximize(const Accumulator& acc,
                                       const EmissionTrainingOptions& options) const;

 private:
  Eigen::MatrixXd confusion_;
  bool trainable_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> log_class_state_;  // C x N
};

/// Soft classifier output as the observation: the hybrid HMM/ANN scaled
/// likelihood (Bourlard & Morgan, "Connectionist Speech Recognition", 1994;
/// seed 001 section 3.2 with the SVM's
/// class posteriors instead of its hard decision). Each state i stands for
/// one class, state_classes(i) (several states may share a class: the
/// primitives of a left-to-right path). A sequence is T x C posteriors
/// q_t(c) = P(class c | x_t) from the classifier, and
///
///   log p(x_t | i) := w (log max(q_t(class(i)), floor) - log prior(class(i))),
///
/// because p(x_t | c) = q_t(c) p(x_t) / P(c): the result is the likelihood up
/// to the factor p(x_t), which is the same for every state of frame t. A
/// per-frame constant cancels in the state posteriors and does not change
/// the Viterbi path; only log p(x) is shifted (by Sigma_t log p(x_t)), so
/// likelihoods of different sequences are comparable only for the same
/// frames. `priors` are the class frequencies of the classifier's training
/// data. A frame containing NaN is missing (likelihood 1); q_t(c) = 0 gives
/// -inf for the states of class c unless `floor` > 0 raises it (so one
/// overconfident 0 cannot make a sequence impossible). The weight w > 0 is the
/// emission weight of hybrid decoders (w < 1 flattens the classifier against
/// the durations and the grammar; docs/results.md section 1 measures it). The
/// classifier is fixed: Maximize returns the emission unchanged.
class ScaledPosteriorEmission {
 public:
  using Sequence = ConstFramesView;
  /// The largest weight: w times a log ratio of at most ~746 (double's range)
  /// stays far from overflow.
  static constexpr double kMaxWeight = 1e9;

  /// @throws InvalidArgument unless state_classes has N >= 1 entries in [0, C),
  ///   priors has C >= 1 entries in (0, 1] summing to 1 (within 1e-9), the
  ///   weight is finite and > 0 and the floor in [0, 1).
  ScaledPosteriorEmission(std::vector<int32_t> state_classes, Eigen::VectorXd priors,
                          double weight = 1.0, double floor = 0.0);

  Eigen::Index num_states() const { return static_cast<Eigen::Index>(state_classes_.size()); }
  Eigen::Index num_classes() const { return priors_.size(); }
  const std::vector<int32_t>& state_classes() const { return state_classes_; }
  const Eigen::VectorXd& priors() const { return priors_; }
  double weight() const { return weight_; }
  double floor() const { return floor_; }
  static Eigen::Index SequenceLength(const Sequence& x) { return x.rows(); }

  /// @throws InvalidArgument if x has another number of columns than C or a
  ///   posterior lies outside [0, 1] (NaN excepted).
  void LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const;

  /// Only Sigma_t gamma_ti (there is nothing to re-estimate).
  class Accumulator {
   public:
    explicit Accumulator(const ScaledPosteriorEmission& e);
    void Add(const Sequence& x, const LogLikelihoodMatrix& gamma);
    void Merge(const Accumulator& other);
    /// Every statistic times `factor` (stepwise online EM, train/hhmm_training.h).
    void Scale(double factor) { weight_ *= factor; }
    /// Calls f(double* data, Eigen::Index size) on every statistic, in a
    /// fixed order (the exchange of a distributed E-step, train/baum_welch.h).
    template <class F>
    void ForEachArray(F&& f) {
      f(weight_.data(), weight_.size());
    }
    Eigen::VectorXd state_weights() const { return weight_; }

   private:
    Eigen::VectorXd weight_;
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }
  /// Returns the emission unchanged (a fixed classifier).
  ScaledPosteriorEmission Maximize(const Accumulator& acc,
                                   const EmissionTrainingOptions& options) const;

 private:
  std::vector<int32_t> state_classes_;
  Eigen::VectorXd priors_;
  double weight_ = 1.0;
  double floor_ = 0.0;
  Eigen::VectorXd log_priors_;  // per state: log prior(class(i))
};

static_assert(EmissionModel<ProductCategoricalEmission>);
static_assert(EmissionModel<ClassifierPosteriorEmission>);
static_assert(EmissionModel<ScaledPosteriorEmission>);

/// The states of several emissions stacked into one, in order (to compose HMM
/// networks).
/// @throws InvalidArgument if `parts` is empty or the parts differ in channels
///   and symbol counts (product), classes or trainability (classifier), or
///   priors (scaled posterior).
ProductCategoricalEmission Concatenate(std::span<const ProductCategoricalEmission> parts);
ClassifierPosteriorEmission Concatenate(std::span<const ClassifierPosteriorEmission> parts);
ScaledPosteriorEmission Concatenate(std::span<const ScaledPosteriorEmission> parts);

}  // namespace apprentice::models
