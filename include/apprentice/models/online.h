// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Streaming inference: the model stays immutable and shared, each stream owns
/// its state object. Frames arrive as rows of log-likelihoods (one per state).

#include <cmath>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm.h"

namespace apprentice::models {

/// Online forward filtering: P(state at t | x_0..t) after each frame, with
/// O(N^2) work (O(nnz) on chains that use the sparse kernels) and no
/// allocation per frame. Equal to the batch forward pass
/// (same arithmetic, same order): after the last frame, log_likelihood()
/// equals ForwardLogLikelihood of the whole sequence (without exit terms).
class ForwardFilter {
 public:
  /// Keeps a reference: `chain` must outlive the filter.
  explicit ForwardFilter(const StateChain& chain);

  /// Takes frame t's log-likelihoods (N values) and returns log p(x_t | x_0..t-1).
  /// @throws InvalidArgument on a wrong size, or when the frame is impossible
  ///   (the filter is then unchanged).
  double Push(const Eigen::Ref<const Eigen::VectorXd>& frame_loglik);
  /// P(state | frames so far); the initial distribution before the first frame.
  const Eigen::VectorXd& state_probabilities() const { return filtered_; }
  /// log p(x_0..t) so far.
  double log_likelihood() const { return log_scale_sum_ + std::log(log_scale_product_); }
  int64_t frames() const { return frames_; }
  void Reset();

 private:
  const StateChain* chain_;
  Eigen::VectorXd filtered_, pred_, scratch_, next_;
  // Sigma log c_t as the batch pass keeps it (forward_step.h, LogScaleSum).
  double log_scale_sum_ = 0.0;
  double log_scale_product_ = 1.0;
  // The fixed-size kernels' frame state (unnormalised alpha and 1 / its sum).
  Eigen::VectorXd lane_state_;
  double lane_inverse_ = 1.0;
  int64_t frames_ = 0;
};

/// Fixed-lag smoothing: once frame t has arrived, P(state at t - lag | x_0..t).
/// O(lag * N^2) per frame (O(lag * nnz) with the sparse kernels): a backward
/// pass over the last `lag` frames.
class FixedLagSmoother {
 public:
  FixedLagSmoother(const StateChain& chain, int64_t lag);

  /// Adds a frame; returns the smoothed distribution of frame t - lag, or
  /// nullopt while fewer than lag + 1 frames have arrived.
  std::optional<Eigen::VectorXd> Push(const Eigen::Ref<const Eigen::VectorXd>& frame_loglik);
  /// At the end of a stream: the smoothed distributions of the last frames not
  /// yet returned, oldest first (then equal to batch forward-backward's gamma).
  std::vector<Eigen::VectorXd> Flush();
  int64_t lag() const { return lag_; }

 private:
  Eigen::VectorXd Smoothed(size_t index) const;
  const StateChain* chain_;
  int64_t lag_;
  ForwardFilter filter_;
  // The last lag + 1 frames: filtered alpha^_t and scaled emissions e_t = exp(L_t)/c_t.
  std::deque<Eigen::VectorXd> alpha_, scaled_;
};

/// The state of highest posterior probability per frame (posterior decoding;
/// ties to the lowest state).
std::vector<int32_t> PosteriorDecode(const Posteriors& posteriors);

/// A sequence drawn from an HMM: its states and frames. For symbol emissions
/// the frames hold the drawn symbol ids as numbers (categorical: one column;
/// product-categorical: one column per channel).
struct SampledSequence {
  std::vector<int32_t> states;
  FrameMatrix frames;
};
/// `frames` frames from `hmm`, deterministic for a seed (own inverse-CDF and
/// Box-Muller draws from std::mt19937_64, identical with every standard library).
/// With exit probabilities the sequence may end earlier (when the chain exits).
/// Every emission shares the state path's draws: the initial state, then per
/// frame the frame's values followed by the transition. Per frame:
/// - gaussian-diag: one standard normal per dimension, x_d = mu_d + sigma_d z_d;
/// - gmm-diag: the component by its weight, then as gaussian-diag;
/// - gaussian-full: x = mu + L z with L the emission's Cholesky factor (Sigma = L L^T);
/// - gmm-full: the component by its weight, then as gaussian-full;
/// - categorical and product-categorical: one symbol (per channel) by inverse CDF.
/// @throws InvalidArgument if frames < 1.
SampledSequence Sample(const Hmm<GaussianDiagEmission>& hmm, int64_t frames, uint64_t seed);
SampledSequence Sample(const Hmm<GaussianMixtureDiagEmission>& hmm, int64_t frames, uint64_t seed);
SampledSequence Sample(const Hmm<GaussianFullEmission>& hmm, int64_t frames, uint64_t seed);
SampledSequence Sample(const Hmm<GaussianMixtureFullEmission>& hmm, int64_t frames, uint64_t seed);
SampledSequence Sample(const Hmm<CategoricalEmission>& hmm, int64_t frames, uint64_t seed);
SampledSequence Sample(const Hmm<ProductCategoricalEmission>& hmm, int64_t frames, uint64_t seed);

}  // namespace apprentice::models
