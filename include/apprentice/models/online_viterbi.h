// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Streaming Viterbi decoding (issue 18; seed 004 section VII.B decodes the
/// last 90 samples online). Like online.h, the chain stays immutable and
/// shared and each stream owns its decoder; frames arrive as rows of
/// log-likelihoods (one per state).

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "apprentice/models/hmm.h"
#include "apprentice/models/online.h"

namespace apprentice::models {

/// Fixed-lag Viterbi: once frame t has arrived, the state of frame t - lag on
/// the best path ending at frame t (argmax_j delta_t(j), backtracked lag
/// frames). The deltas are the batch Viterbi's, in log space and unnormalised
/// (the same sums in the same order, so no length underflows and the scores
/// are bit-identical to `Viterbi` on the prefix); the backpointers of only the
/// last `lag` frames are kept (a ring of lag x N indices, grown up to that
/// size as frames arrive), so memory is O(min(lag, frames) * N) and work
/// O(N^2 + lag) per frame (O(nnz + lag) with the sparse kernels).
///
/// With lag >= the stream's length every decision comes from Finish() and
/// the path equals batch `Viterbi` exactly (ties to the lowest predecessor and
/// the lowest final state, exit probabilities at the end, as there). With a
/// smaller lag a decision is final when made and may differ from the batch
/// path; consecutive decisions need not even be a connected path.
class FixedLagViterbi {
 public:
  /// Keeps a reference: `chain` must outlive the decoder.
  /// @throws InvalidArgument if lag < 0.
  FixedLagViterbi(const StateChain& chain, int64_t lag);

  /// Adds frame t; returns the decided state of frame t - lag, or nullopt
  /// while fewer than lag + 1 frames have arrived.
  /// @throws InvalidArgument on a wrong size, a NaN or +inf log-likelihood, or
  ///   a frame no path reaches (the decoder is then unchanged).
  std::optional<int32_t> Push(const Eigen::Ref<const Eigen::VectorXd>& frame_loglik);
  /// At the end of the stream: the states of the frames not yet decided (the
  /// last min(lag, frames)), oldest first, by a full backtrack from the best
  /// final state (with the chain's exit probabilities, as batch Viterbi).
  /// The decoder is then reset for a new stream.
  /// @throws InvalidArgument if no frame has arrived or no path can end here
  ///   (every reachable state has exit probability 0).
  std::vector<int32_t> Finish();
  /// What Finish() would return now, without resetting the decoder: the
  /// streaming caller can read the best path of the frames so far and go on
  /// pushing. O(min(lag, frames)).
  /// @throws InvalidArgument as Finish().
  std::vector<int32_t> BestPath() const;
  /// max_j delta_t(j) so far: log p(x_0..t, best path), without exit terms.
  double log_probability() const;
  int64_t lag() const { return lag_; }
  int64_t frames() const { return frames_; }
  /// Frames whose backpointers are held: min(lag, frames - 1), never more.
  int64_t buffered_frames() const { return static_cast<int64_t>(back_.size()) / num_states(); }
  void Reset();

 private:
  Eigen::Index num_states() const { return chain_->num_states(); }
  // Backpointer row of frame t (t >= 1) in the ring.
  const int32_t* BackRow(int64_t t) const;
  // The state of frame `to` on the best path ending in `state` at frame frames_ - 1.
  int32_t Backtrack(int32_t state, int64_t to) const;

  const StateChain* chain_;
  int64_t lag_;
  LogLikelihoodMatrix log_transitions_;  // (i, j) = log A_ij (dense kernels only).
  Eigen::VectorXd delta_, next_;
  std::vector<int32_t> back_;  // min(lag, frames - 1) rows of N, ring indexed by (t - 1) % lag.
  std::vector<int32_t> next_back_;
  int64_t frames_ = 0;
};

/// Windowed Viterbi (seed 004 section VII.B: the last 90 samples): after each
/// frame, the most probable path of the last `window` frames s..t alone,
/// started from the forward-filtered prediction P(state at s | x_0..s-1)
/// (the initial distribution while s = 0) as its prior, and without exit
/// terms (the window's end is not the stream's). The prior carries the whole
/// history into the window, which a uniform or initial prior would forget;
/// unlike fixed-lag decisions, the window path is re-decided as a whole at
/// every frame. O(window * N^2) per frame once the window slides (a fresh
/// Viterbi over the window; O(window * nnz) with the sparse kernels) and
/// O(window * N) memory; while t < window the path equals batch `Viterbi` on
/// the prefix (without exits), and since the prior is then the initial
/// distribution for every frame, one decoder pushed frame by frame gives it
/// (the same deltas in the same order): O(N^2 + t) per frame.
class WindowedViterbi {
 public:
  /// Keeps a reference: `chain` must outlive the decoder.
  /// @throws InvalidArgument if window < 1.
  WindowedViterbi(const StateChain& chain, int64_t window);

  /// Adds frame t; returns the best path of frames window_start()..t.
  /// @throws InvalidArgument on a wrong size, a NaN or +inf log-likelihood, or
  ///   a frame no path of the window reaches (the decoder is then unchanged).
  const ViterbiPath& Push(const Eigen::Ref<const Eigen::VectorXd>& frame_loglik);
  /// The current state estimate: the window path's last state (after a Push).
  int32_t state() const { return path_.states.back(); }
  /// The last result of Push (empty before the first frame).
  const ViterbiPath& path() const { return path_; }
  /// The first frame of the window.
  int64_t window_start() const { return frames_ - static_cast<int64_t>(path_.states.size()); }
  /// The prior of the window's first frame (P(state at window_start() | earlier frames)).
  const Eigen::VectorXd& prior() const { return prior_; }
  int64_t window() const { return window_; }
  int64_t frames() const { return frames_; }
  void Reset();

 private:
  const StateChain* chain_;
  int64_t window_;
  ForwardFilter before_;               // Has seen the frames before the window.
  LogLikelihoodMatrix frames_buffer_;  // The window's frames, ring indexed by t % window.
  // While the window has not slid: the chain with the initial prior and no
  // exits (what Push rebuilds for every frame later) and its decoder, pushed
  // once per frame. Shared so that a copied WindowedViterbi's decoder still
  // points to a live chain (the chain is immutable).
  std::shared_ptr<const StateChain> prefix_chain_;
  std::optional<FixedLagViterbi> prefix_;
  Eigen::VectorXd prior_;
  ViterbiPath path_;
  int64_t frames_ = 0;
};

}  // namespace apprentice::models
