// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Emission models for the HMM engine (see EmissionModel in hmm.h).

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/models/hmm.h"

namespace apprentice::models {

/// Categorical emission over M symbols: P(symbol m | state i) = probabilities(i, m).
/// A sequence is a list of symbol ids; the id -1 marks a missing frame, which
/// contributes likelihood 1.
///
/// @code
///   CategoricalEmission e(probabilities);          // N x M, rows sum to 1
///   std::vector<int32_t> x = {0, 2, 1};
///   LogLikelihoodMatrix l;
///   e.LogLikelihood(x, l);                          // 3 x N
/// @endcode
class CategoricalEmission {
 public:
  using Sequence = std::span<const int32_t>;
  static constexpr int32_t kMissing = -1;

  /// @throws InvalidArgument unless N >= 1, M >= 1 and rows are probability vectors.
  explicit CategoricalEmission(Eigen::MatrixXd probabilities);

  Eigen::Index num_states() const { return probabilities_.rows(); }
  Eigen::Index num_symbols() const { return probabilities_.cols(); }
  const Eigen::MatrixXd& probabilities() const { return probabilities_; }
  /// log probabilities(i, m) as M x N rows by symbol (what LogLikelihood copies per frame).
  const LogLikelihoodMatrix& log_probabilities_by_symbol() const { return log_symbol_state_; }
  static Eigen::Index SequenceLength(Sequence x) { return static_cast<Eigen::Index>(x.size()); }

  /// @throws InvalidArgument for a symbol outside [-1, M).
  void LogLikelihood(Sequence x, LogLikelihoodMatrix& out) const;
  /// The same as probabilities (B(i, x_t); 1 for a missing frame): the
  /// forward pass then needs no exp (LinearLikelihoodEmission).
  /// @throws InvalidArgument for a symbol outside [-1, M).
  void Likelihood(Sequence x, LogLikelihoodMatrix& out) const;

  /// Expected symbol counts per state.
  class Accumulator {
   public:
    explicit Accumulator(const CategoricalEmission& e);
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
    Eigen::MatrixXd counts_;  // N x M
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }
  /// (counts + pseudo_count) / row total; a state without data keeps its row.
  CategoricalEmission Maximize(const Accumulator& acc,
                               const EmissionTrainingOptions& options) const;

 private:
  Eigen::MatrixXd probabilities_;
  LogLikelihoodMatrix log_symbol_state_;  // M x N
};

/// Gaussian emission with a diagonal covariance per state.
///
/// Missing data: NaN dimensions of a frame are marginalised out (for a
/// diagonal Gaussian that is the product over the observed dimensions only);
/// a frame with every value missing contributes likelihood 1. (Seed 000 section 9.1
/// handles missing data by downsampling; marginalising is the exact form.)
class GaussianDiagEmission {
 public:
  using Sequence = ConstFramesView;

  /// @throws InvalidArgument unless means and variances are N x D (N, D >= 1),
  ///   finite, and variances > 0.
  GaussianDiagEmission(Eigen::MatrixXd means, Eigen::MatrixXd variances);

  Eigen::Index num_states() const { return means_.rows(); }
  Eigen::Index num_dimensions() const { return means_.cols(); }
  const Eigen::MatrixXd& means() const { return means_; }
  const Eigen::MatrixXd& variances() const { return variances_; }
  static Eigen::Index SequenceLength(const Sequence& x) { return x.rows(); }

  /// @throws InvalidArgument if x has another number of columns than D.
  void LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const;

  /// Weighted sums Sigmagamma, Sigmagammax, Sigmagammax^2 per state and dimension (over observed
  /// values).
  class Accumulator {
   public:
    explicit Accumulator(const GaussianDiagEmission& e);
    void Add(const Sequence& x, const LogLikelihoodMatrix& gamma);
    void Merge(const Accumulator& other);
    /// Every statistic times `factor` (stepwise online EM, train/hhmm_training.h).
    void Scale(double factor) {
      weight_ *= factor;
      sum_ *= factor;
      sum_squares_ *= factor;
    }
    Eigen::VectorXd state_weights() const { return weight_.rowwise().maxCoeff(); }
    /// Calls f(double* data, Eigen::Index size) on every statistic, in a
    /// fixed order (the exchange of a distributed E-step, train/baum_welch.h).
    template <class F>
    void ForEachArray(F&& f) {
      f(weight_.data(), weight_.size());
      f(sum_.data(), sum_.size());
      f(sum_squares_.data(), sum_squares_.size());
    }

   private:
    friend class GaussianDiagEmission;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> weight_, sum_,
        sum_squares_;  // N x D each
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }
  /// Weighted means and variances, variances floored at options.variance_floor;
  /// a (state, dimension) without data keeps its previous mean and variance.
  GaussianDiagEmission Maximize(const Accumulator& acc,
                                const EmissionTrainingOptions& options) const;

 private:
  Eigen::MatrixXd means_, variances_;
  // Row-major N x D copies for the per-frame loop: means, 1/variances, and
  // -1/2 log(2pi sigma^2) per dimension; plus its sum per state.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> mean_rm_, inv_var_rm_,
      log_norm_rm_;
  Eigen::VectorXd log_norm_;
  // D x N row-major (dimension-major) copies for the vectorised complete-frame loop.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> mean_dm_, inv_var_dm_;
};

/// A mixture of K diagonal Gaussians per state:
/// p(x | i) = Sigma_k weights(i, k) N(x; means[i](k, *), diag variances[i](k, *)).
/// Missing values are marginalised per component as in GaussianDiagEmission.
class GaussianMixtureDiagEmission {
 public:
  using Sequence = ConstFramesView;
  using ComponentMatrix =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // K x D

  /// weights: N x K, rows stochastic; means and variances: N matrices K x D.
  /// @throws InvalidArgument on shapes, non-finite values, variances <= 0.
  GaussianMixtureDiagEmission(Eigen::MatrixXd weights, std::vector<ComponentMatrix> means,
                              std::vector<ComponentMatrix> variances);

  Eigen::Index num_states() const { return weights_.rows(); }
  Eigen::Index num_components() const { return weights_.cols(); }
  Eigen::Index num_dimensions() const { return means_.front().cols(); }
  const Eigen::MatrixXd& weights() const { return weights_; }
  const std::vector<ComponentMatrix>& means() const { return means_; }
  const std::vector<ComponentMatrix>& variances() const { return variances_; }
  static Eigen::Index SequenceLength(const Sequence& x) { return x.rows(); }

  void LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const;
  /// The same, and each frame's softmax terms exp(l_tik - max_k l_tik) (T x
  /// N*K rounded up to a multiple of 8) into `terms`, for Accumulator::Add of
  /// the same sequence to reuse instead of computing them again (the
  /// components and their exps were half of W5's Baum-Welch time, computed
  /// twice). Bit for bit the terms Add computes itself.
  void LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out, LogLikelihoodMatrix& terms) const;
  /// log(weight_ik) + log N(x_t; component k of state i) for all (i, k): T x (N*K).
  void ComponentLogLikelihoods(const Sequence& x, LogLikelihoodMatrix& out) const;
  /// The same for one frame of D values into `out` (room for N*K rounded up
  /// to a multiple of 8).
  void FrameComponents(const double* frame, double* out) const;

  /// Responsibility-weighted sums per (state, component, dimension).
  class Accumulator {
   public:
    explicit Accumulator(const GaussianMixtureDiagEmission& e);
    void Add(const Sequence& x, const LogLikelihoodMatrix& gamma);
    /// Add with the softmax terms LogLikelihood(x, out, terms) wrote for this
    /// sequence under this accumulator's emission.
    void Add(const Sequence& x, const LogLikelihoodMatrix& gamma, const LogLikelihoodMatrix& terms);
    void Merge(const Accumulator& other);
    /// Every statistic times `factor` (stepwise online EM, train/hhmm_training.h).
    void Scale(double factor) {
      component_weight_ *= factor;
      weight_ *= factor;
      sum_ *= factor;
      sum_squares_ *= factor;
    }
    Eigen::VectorXd state_weights() const { return component_weight_.rowwise().sum(); }
    /// Calls f(double* data, Eigen::Index size) on every statistic, in a
    /// fixed order (the exchange of a distributed E-step, train/baum_welch.h).
    template <class F>
    void ForEachArray(F&& f) {
      f(component_weight_.data(), component_weight_.size());
      f(weight_.data(), weight_.size());
      f(sum_.data(), sum_.size());
      f(sum_squares_.data(), sum_squares_.size());
    }

   private:
    friend class GaussianMixtureDiagEmission;
    void AddWithTerms(const Sequence& x, const LogLikelihoodMatrix& gamma,
                      const LogLikelihoodMatrix* terms);
    const GaussianMixtureDiagEmission* emission_;
    Eigen::MatrixXd component_weight_;  // N x K: Sigma_t gamma_ti r_tik
    // (N*K) x D each, row i*K + k; weights per dimension over observed values.
    ComponentMatrix weight_, sum_, sum_squares_;
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }
  /// Weights, means and variances (floored) from the statistics; a component
  /// without data keeps its parameters.
  GaussianMixtureDiagEmission Maximize(const Accumulator& acc,
                                       const EmissionTrainingOptions& options) const;

 private:
  Eigen::MatrixXd weights_;
  std::vector<ComponentMatrix> means_, variances_;
  // All N*K components stacked dimension-major (D x N*K) for the complete-frame loop.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> mean_dm_, inv_var_dm_,
      log_norm_dm_;
  Eigen::VectorXd log_const_;  // log weight + Sigma_d -1/2 log(2pi sigma^2) per component.
  void LogLikelihoods(const Sequence& x, LogLikelihoodMatrix& out,
                      LogLikelihoodMatrix* terms) const;
};

/// The states of several emissions stacked in order (state i of parts[k]
/// becomes state Sigma_{k'<k} N_{k'} + i): what a network of submodels emits
/// (network.h). @throws InvalidArgument if `parts` is empty or the parts
/// disagree on the symbols (M), dimensions (D) or components (K).
CategoricalEmission Concatenate(std::span<const CategoricalEmission> parts);
GaussianDiagEmission Concatenate(std::span<const GaussianDiagEmission> parts);
GaussianMixtureDiagEmission Concatenate(std::span<const GaussianMixtureDiagEmission> parts);

static_assert(EmissionModel<CategoricalEmission>);
static_assert(EmissionModel<GaussianDiagEmission>);
static_assert(EmissionModel<GaussianMixtureDiagEmission>);

}  // namespace apprentice::models
