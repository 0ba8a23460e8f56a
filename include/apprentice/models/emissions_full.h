// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Full-covariance Gaussian emissions for the HMM engine (see EmissionModel in
/// hmm.h): one Gaussian per state, and a mixture of K Gaussians per state.
///
/// Both factorise every covariance once (Cholesky, Sigma = L L^T) and evaluate
/// log N(x; mu, Sigma) = -1/2 D log 2pi - Sigma_d log L_dd - 1/2 ||L^-^1(x - mu)||^2 by triangular
/// solves, never by an explicit inverse. The complete frames of a sequence
/// are solved together, one blocked triangular solve with T right-hand sides
/// per state.
///
/// Missing data: NaN dimensions of a frame are marginalised out. The marginal
/// of a Gaussian over the observed dimensions o is N(x_o; mu_o, Sigma_oo), so each
/// distinct missingness pattern of a sequence is factorised once per state;
/// a frame with every value missing contributes likelihood 1 (log 0).
/// Training uses exact EM for missing data (conditional expectations, see
/// GaussianFullEmission::Accumulator).

#include <span>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/models/hmm.h"

namespace apprentice::models {

/// Gaussian emission with a full covariance per state:
/// p(x | i) = N(x; means.row(i), covariances[i]).
///
/// @code
///   GaussianFullEmission e(means, {sigma0, sigma1});  // N x D means, N matrices D x D
///   LogLikelihoodMatrix l;
///   e.LogLikelihood(frames, l);                        // T x N
/// @endcode
class GaussianFullEmission {
 public:
  using Sequence = ConstFramesView;

  /// Relative tolerance of the symmetry check: |Sigma_ab - Sigma_ba| <= 1e-9 sqrt(Sigma_aa
  /// Sigma_bb). Only the lower triangle is read after the check.
  static constexpr double kSymmetryTolerance = 1e-9;

  /// @throws InvalidArgument unless means are N x D (N, D >= 1) and finite and
  ///   there are N finite, symmetric D x D covariances; a covariance that is
  ///   not positive definite (its Cholesky factorisation fails) is named by
  ///   its state.
  GaussianFullEmission(Eigen::MatrixXd means, std::vector<Eigen::MatrixXd> covariances);

  Eigen::Index num_states() const { return means_.rows(); }
  Eigen::Index num_dimensions() const { return means_.cols(); }
  const Eigen::MatrixXd& means() const { return means_; }
  const std::vector<Eigen::MatrixXd>& covariances() const { return covariances_; }
  /// The lower Cholesky factor L of state i's covariance (Sigma = L L^T).
  const Eigen::MatrixXd& cholesky(Eigen::Index i) const {
    return cholesky_[static_cast<size_t>(i)];
  }
  static Eigen::Index SequenceLength(const Sequence& x) { return x.rows(); }

  /// @throws InvalidArgument if x has another number of columns than D.
  void LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const;

  /// Posterior-weighted sufficient statistics Sigmagamma, Sigmagamma(x - mu), Sigmagamma(x - mu)(x
  /// - mu)^T per state, centred on the means of the emission that made the accumulator (which keeps
  /// E[x x ^T] - mumu^T from cancelling catastrophically for data far from the origin).
  ///
  /// Frames with missing values: exact EM (Dempster, Laird & Rubin 1977 section 4.1.3;
  /// Ghahramani & Jordan 1994). Given state i and the observed part x_o, the
  /// missing part is Gaussian with mean x^_m = mu_m + Sigma_mo Sigma_oo^-^1 (x_o - mu_o) and
  /// covariance C = Sigma_mm - Sigma_mo Sigma_oo^-^1 Sigma_om; the frame adds x^ (x_o with x^_m
  /// filled in) to Sigmagammax and x^ x^^T + C (C in the missing block) to Sigmagammaxx^T.
  /// Hence the accumulator keeps a pointer to its emission, which must outlive it.
  /// Merge takes the statistics of another emission of the same shape too,
  /// re-centred onto this one's means (online EM merges those of successive models).
  /// Frames with every value missing carry no information and are skipped
  /// (their likelihood is 1 under any parameters).
  class Accumulator {
   public:
    explicit Accumulator(const GaussianFullEmission& e);
    void Add(const Sequence& x, const LogLikelihoodMatrix& gamma);
    void Merge(const Accumulator& other);
    /// Every statistic times `factor` (stepwise online EM, train/hhmm_training.h).
    void Scale(double factor) {
      weight_ *= factor;
      sum_ *= factor;
      for (Eigen::MatrixXd& s : scatter_) s *= factor;
    }
    /// Sigma_t gamma_ti over frames with at least one observed value.
    Eigen::VectorXd state_weights() const { return weight_; }
    /// Calls f(double* data, Eigen::Index size) on every statistic, in a
    /// fixed order (the exchange of a distributed E-step, train/baum_welch.h).
    template <class F>
    void ForEachArray(F&& f) {
      f(weight_.data(), weight_.size());
      f(sum_.data(), sum_.size());
      for (Eigen::MatrixXd& s : scatter_) f(s.data(), s.size());
    }

   private:
    friend class GaussianFullEmission;
    const GaussianFullEmission* emission_;
    Eigen::VectorXd weight_;                // N
    Eigen::MatrixXd sum_;                   // N x D: Sigmagamma(x - mu_i)
    std::vector<Eigen::MatrixXd> scatter_;  // N x (D x D): Sigmagamma(x - mu_i)(x - mu_i)^T
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }

  /// The M-step: weighted means and covariances; then
  /// options.covariance_regularization is added to the diagonal and every
  /// eigenvalue below options.variance_floor is raised to it, which floors the
  /// diagonal at variance_floor too. Raising the eigenvalues gives the
  /// constrained maximum-likelihood covariance (variance >= the floor in every
  /// direction), so collinear or constant data still give a positive-definite
  /// covariance and EM stays monotone. A state without data keeps its
  /// parameters.
  /// @throws InvalidArgument unless variance_floor > 0 and
  ///   covariance_regularization >= 0 (finite).
  GaussianFullEmission Maximize(const Accumulator& acc,
                                const EmissionTrainingOptions& options) const;

 private:
  Eigen::MatrixXd means_;
  std::vector<Eigen::MatrixXd> covariances_;
  std::vector<Eigen::MatrixXd> cholesky_;  // lower factors
  Eigen::VectorXd log_norm_;               // -1/2 D log 2pi - Sigma_d log L_dd per state
};

/// A mixture of K full-covariance Gaussians per state:
/// p(x | i) = Sigma_k weights(i, k) N(x; means[i].row(k), covariances[i][k]).
/// Same conventions as GaussianMixtureDiagEmission; missing values are
/// marginalised per component as in GaussianFullEmission.
class GaussianMixtureFullEmission {
 public:
  using Sequence = ConstFramesView;
  using ComponentMatrix =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // K x D

  /// weights: N x K, rows stochastic; means: N matrices K x D; covariances:
  /// N lists of K matrices D x D.
  /// @throws InvalidArgument on shapes, non-finite values, weights outside
  ///   [0, 1] or not summing to 1, and covariances that are not symmetric
  ///   positive definite (naming state and component).
  GaussianMixtureFullEmission(Eigen::MatrixXd weights, std::vector<ComponentMatrix> means,
                              std::vector<std::vector<Eigen::MatrixXd>> covariances);

  Eigen::Index num_states() const { return weights_.rows(); }
  Eigen::Index num_components() const { return weights_.cols(); }
  Eigen::Index num_dimensions() const { return components_.num_dimensions(); }
  const Eigen::MatrixXd& weights() const { return weights_; }
  const std::vector<ComponentMatrix>& means() const { return means_; }
  const std::vector<std::vector<Eigen::MatrixXd>>& covariances() const { return covariances_; }
  /// All N*K components as one emission, component k of state i at i*K + k.
  const GaussianFullEmission& components() const { return components_; }
  static Eigen::Index SequenceLength(const Sequence& x) { return x.rows(); }

  void LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const;
  /// log(weight_ik) + log N(x_t; component k of state i) for all (i, k): T x (N*K).
  void ComponentLogLikelihoods(const Sequence& x, LogLikelihoodMatrix& out) const;

  /// Component responsibilities r_tik (softmax of the component terms within
  /// state i) times gamma_ti, fed into the statistics of the N*K components.
  class Accumulator {
   public:
    explicit Accumulator(const GaussianMixtureFullEmission& e);
    void Add(const Sequence& x, const LogLikelihoodMatrix& gamma);
    void Merge(const Accumulator& other);
    /// Every statistic times `factor` (stepwise online EM, train/hhmm_training.h).
    void Scale(double factor) {
      component_weight_ *= factor;
      components_.Scale(factor);
    }
    Eigen::VectorXd state_weights() const { return component_weight_.rowwise().sum(); }
    /// Calls f(double* data, Eigen::Index size) on every statistic, in a
    /// fixed order (the exchange of a distributed E-step, train/baum_welch.h).
    template <class F>
    void ForEachArray(F&& f) {
      f(component_weight_.data(), component_weight_.size());
      components_.ForEachArray(f);
    }

   private:
    friend class GaussianMixtureFullEmission;
    const GaussianMixtureFullEmission* emission_;
    Eigen::MatrixXd component_weight_;  // N x K: Sigma_t gamma_ti r_tik (frames with data)
    GaussianFullEmission::Accumulator components_;
    LogLikelihoodMatrix scratch_, responsibilities_;
  };
  Accumulator MakeAccumulator() const { return Accumulator(*this); }
  /// Weights from the responsibilities; means and covariances as in
  /// GaussianFullEmission::Maximize. A component (or state) without data
  /// keeps its parameters.
  GaussianMixtureFullEmission Maximize(const Accumulator& acc,
                                       const EmissionTrainingOptions& options) const;

 private:
  Eigen::MatrixXd weights_;
  std::vector<ComponentMatrix> means_;
  std::vector<std::vector<Eigen::MatrixXd>> covariances_;
  GaussianFullEmission components_;
  Eigen::VectorXd log_weights_;  // N*K
};

static_assert(EmissionModel<GaussianFullEmission>);
static_assert(EmissionModel<GaussianMixtureFullEmission>);

/// The states of several emissions stacked into one, in order (to compose HMM
/// networks): part 0's states first.
/// @throws InvalidArgument if `parts` is empty or the dimensions (and, for
///   mixtures, component counts) differ.
GaussianFullEmission Concatenate(std::span<const GaussianFullEmission> parts);
GaussianMixtureFullEmission Concatenate(std::span<const GaussianMixtureFullEmission> parts);

}  // namespace apprentice::models
