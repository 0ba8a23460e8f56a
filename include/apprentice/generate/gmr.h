// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Gaussian mixture regression (GMR) and its use over time on an HMM's
/// states (seed 004 section III-C): the time statistics of each state, the
/// time responsibilities of eq. 1, and the output mean with its covariance
/// envelope at each time.
///
/// Every weight is computed in log space and normalised by log-sum-exp, so
/// a query far from every component gives its whole weight to the one with
/// the largest log density instead of 0/0.
///
/// Typical calls (the lead's `imitate generate`):
/// @code
///   // Over time on an HMM fitted to demonstrations xs:
///   TimeStatistics ts = EstimateTimeStatistics(hmm, xs);
///   GmrTrajectory g = RegressOverTime(ts, hmm.emission(), UniformTimes(200));
///   // g.mean: 200 x D, g.covariances[j]: D x D (the envelope of frame j)
///
///   // General GMR on a joint mixture over (t, x): input dim 0, outputs 1..D.
///   GaussianMixtureRegression gmr(JointTimeMixture(hmm, xs), {0}, {1, 2});
///   GmrTrajectory h = gmr.PredictEach(UniformTimes(200));
/// @endcode

#include <span>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"

namespace apprentice::generate {

/// A Gaussian mixture over D dimensions with full covariances.
struct GaussianMixture {
  /// K weights, >= 0 with a positive sum (normalised by the regression).
  Eigen::VectorXd priors;
  /// K means of D values.
  std::vector<Eigen::VectorXd> means;
  /// K symmetric positive definite D x D covariances.
  std::vector<Eigen::MatrixXd> covariances;
};

/// One regression: the conditional mean and covariance of the outputs.
struct GmrPrediction {
  Eigen::VectorXd mean;        ///< O values.
  Eigen::MatrixXd covariance;  ///< O x O.
  /// K weights h_k(x), summing to 1.
  Eigen::VectorXd responsibilities;
};

/// Regressions at many inputs (one per row) or times.
struct GmrTrajectory {
  FrameMatrix mean;                          ///< T x O.
  std::vector<Eigen::MatrixXd> covariances;  ///< T matrices O x O.
  FrameMatrix responsibilities;              ///< T x K.
};

/// GMR over a joint mixture and a split of its dimensions into inputs i and
/// outputs o (disjoint; dimensions in neither are marginalised out). For an
/// input x, per component k:
///   mu_k(x)  = mu_k^o + Sigma_k^{oi} (Sigma_k^{ii})^{-1} (x - mu_k^i),
///   S_k      = Sigma_k^{oo} - Sigma_k^{oi} (Sigma_k^{ii})^{-1} Sigma_k^{io},
///   h_k(x)   = pi_k N(x; mu_k^i, Sigma_k^{ii}) / sum_j pi_j N(x; mu_j^i, Sigma_j^{ii}),
/// and the mixture's conditional moments
///   mean(x) = sum_k h_k mu_k(x),
///   cov(x)  = sum_k h_k (S_k + mu_k mu_k^T) - mean mean^T,
/// computed as sum_k h_k (S_k + (mu_k - mean)(mu_k - mean)^T), the same
/// value without the cancellation (and positive semi-definite by
/// construction). (Sigma_k^{ii})^{-1} is applied through its Cholesky
/// factor (Eigen::LLT), never formed.
class GaussianMixtureRegression {
 public:
  /// @throws InvalidArgument for no component, sizes that disagree, priors
  ///   that are negative, non-finite or sum to 0, non-finite means, a
  ///   covariance that is not symmetric (to 1e-12 relative) or not positive
  ///   definite (naming the component), empty inputs or outputs, or an index
  ///   outside [0, D) or in both.
  GaussianMixtureRegression(GaussianMixture mixture, std::vector<Eigen::Index> inputs,
                            std::vector<Eigen::Index> outputs);

  Eigen::Index num_components() const { return static_cast<Eigen::Index>(components_.size()); }
  Eigen::Index num_inputs() const { return static_cast<Eigen::Index>(inputs_.size()); }
  Eigen::Index num_outputs() const { return static_cast<Eigen::Index>(outputs_.size()); }

  /// @throws InvalidArgument for an input of another size or not finite.
  GmrPrediction Predict(const Eigen::Ref<const Eigen::VectorXd>& input) const;
  /// One prediction per row of `inputs` (T x I).
  GmrTrajectory PredictEach(const Eigen::Ref<const FrameMatrix>& inputs) const;
  /// The same for a one-dimensional input (I = 1), e.g. times.
  GmrTrajectory PredictEach(std::span<const double> inputs) const;

 private:
  struct Component {
    double log_prior;
    Eigen::VectorXd input_mean, output_mean;
    Eigen::LLT<Eigen::MatrixXd> input_llt;
    double log_norm;             // -0.5 (I log 2 pi + log det Sigma^{ii}).
    Eigen::MatrixXd regression;  // O x I: Sigma^{oi} (Sigma^{ii})^{-1}.
    Eigen::MatrixXd conditional_covariance;
  };
  std::vector<Eigen::Index> inputs_, outputs_;
  std::vector<Component> components_;
};

/// Which time axis the time statistics are on.
enum class TimeAxis {
  /// t/(T - 1) in [0, 1] for frame t of a sequence of T frames (0 when
  /// T = 1): demonstrations of different lengths share one axis, as the
  /// time-normalised keypoints of retrieval.h. The default.
  kNormalized,
  /// The frame index t itself.
  kFrames,
};

/// Options of EstimateTimeStatistics.
struct TimeStatisticsOptions {
  TimeAxis axis = TimeAxis::kNormalized;
  /// The variances never fall below this (in the axis' unit squared): a
  /// state occupied at a single instant would otherwise have variance 0.
  /// The default 1e-6 is a standard deviation of 1e-3, a thousandth of the
  /// normalised duration; with kFrames use about 0.25 (half a frame).
  double variance_floor = 1e-6;
};

/// Per state, the time at which it is occupied (seed 004 section III-B: the
/// time mean tmu_i and variance tSigma_i of each state).
struct TimeStatistics {
  TimeAxis axis = TimeAxis::kNormalized;
  Eigen::VectorXd means;      ///< N.
  Eigen::VectorXd variances;  ///< N, >= the floor.
  /// N: sum over the sequences and frames of gamma(t, i), the expected
  /// number of frames in state i. A state with occupancy 0 has mean 0 and
  /// variance = the floor, and takes no time responsibility.
  Eigen::VectorXd occupancy;
};

/// From the state posteriors gamma (T x N per training sequence, as
/// models::Posteriors::gamma): the gamma-weighted mean and variance of the
/// time of each state (soft counts, so a state that shares frames with
/// another gets its share of them; a Viterbi path is the special case of
/// 0/1 posteriors).
/// @throws InvalidArgument for no sequence, sequences with different state
///   counts, a negative or non-finite posterior, an invalid floor (not
///   positive and finite), or posteriors that occupy no state at all.
TimeStatistics EstimateTimeStatistics(std::span<const models::LogLikelihoodMatrix> gammas,
                                      const TimeStatisticsOptions& options = {});

/// The same with the posteriors of each observation under `hmm`
/// (models::Hmm::Posterior).
TimeStatistics EstimateTimeStatistics(const models::Hmm<models::GaussianDiagEmission>& hmm,
                                      std::span<const ConstFramesView> observations,
                                      const TimeStatisticsOptions& options = {});

/// `count` times equally spaced on [first, last] (numpy.linspace; the last
/// exactly `last`): UniformTimes(200) for the normalised axis.
/// @throws InvalidArgument for count < 1 or non-finite ends.
std::vector<double> UniformTimes(Eigen::Index count, double first = 0.0, double last = 1.0);

/// Seed 004 eq. 1: h_i(t) = N(t; mu_t,i, sigma_t,i^2) / sum_j N(t; mu_t,j,
/// sigma_t,j^2) at each time (one row per time, N columns, rows summing to
/// 1). No state prior enters, as in the seed. Far from every state's time
/// the state with the largest log density takes the weight.
/// @throws InvalidArgument for a non-finite time or inconsistent statistics.
FrameMatrix TimeResponsibilities(const TimeStatistics& statistics, std::span<const double> times);

/// GMR over time on an HMM (seed 004 section III-C, the expectation after
/// eq. 1) for states whose outputs do not depend on time within the state:
///   mean(t) = sum_i h_i(t) mu_i,
///   cov(t)  = sum_i h_i(t) (diag(var_i) + (mu_i - mean(t))(mu_i - mean(t))^T),
/// with the N x D state means and variances (diagonal covariances). For the
/// seed's time-output covariance term, fit a JointTimeMixture and use
/// GaussianMixtureRegression instead.
/// @throws InvalidArgument for sizes that disagree with the statistics,
///   non-finite means or variances that are not positive.
GmrTrajectory RegressOverTime(const TimeStatistics& statistics,
                              const Eigen::Ref<const Eigen::MatrixXd>& means,
                              const Eigen::Ref<const Eigen::MatrixXd>& variances,
                              std::span<const double> times);
/// The same with the means and variances of `emission`.
GmrTrajectory RegressOverTime(const TimeStatistics& statistics,
                              const models::GaussianDiagEmission& emission,
                              std::span<const double> times);

/// Seed 004 section III-B in full: per state, the posterior-weighted mean
/// and full covariance of z = (t, x) over the observations (time on
/// options.axis in dimension 0, the observation's D values after it), so
/// that GaussianMixtureRegression(mixture, {0}, {1 ... D}) gives the seed's
/// expectation with the time-output covariance tsSigma_i. The priors are
/// equal (seed 004 eq. 1 has none); a state with occupancy 0 gets prior 0.
/// A ridge is added to the diagonal (time: options.variance_floor;
/// outputs: 1e-6, the default variance floor of models training) so that the
/// covariances are positive definite even when x is an exact function of t
/// within a state.
/// @throws InvalidArgument as EstimateTimeStatistics, for an observation
///   with a missing value (NaN), or for one with another dimension than
///   the emission's.
GaussianMixture JointTimeMixture(const models::Hmm<models::GaussianDiagEmission>& hmm,
                                 std::span<const ConstFramesView> observations,
                                 const TimeStatisticsOptions& options = {});

}  // namespace apprentice::generate
