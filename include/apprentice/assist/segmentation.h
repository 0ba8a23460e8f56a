// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 section III-A: online segmentation of the demonstration stream
/// into primitives, under the seed's assumption that "data belonging to the
/// same primitive will have the same underlying distribution". The seed
/// leaves the method unnamed; we use Bayesian online change-point detection
/// (R. P. Adams and D. J. C. MacKay, "Bayesian Online Changepoint
/// Detection", arXiv:0710.3742, 2007): the exact posterior over the run
/// length r_t (frames since the current segment began) under a constant
/// hazard 1/lambda, with an independent Normal-Gamma prior per dimension
/// (K. P. Murphy, "Conjugate Bayesian analysis of the Gaussian
/// distribution", 2007), so each run predicts the next frame with a
/// Student-t. docs/assist.md ("Online segmentation") gives the recursion,
/// the decision rule and its delay, and the defaults.
///
/// @code
///   assist::ChangePointOptions options;
///   options.scale = per_dimension_std;        // 12 values
///   assist::OnlineChangePointDetector detector(12, options);
///   for (...) if (auto start = detector.Push(frame)) { /* segment starts at *start */ }
/// @endcode

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"

namespace apprentice::assist {

/// Parameters of OnlineChangePointDetector (defaults in docs/assist.md).
struct ChangePointOptions {
  /// lambda in frames: the constant hazard is H = 1/lambda (> 1).
  double expected_run_length = 100.0;
  /// The units of the prior: frame value d is divided by scale(d) before it
  /// enters the model. D positive finite values; empty = all 1.
  Eigen::VectorXd scale;
  /// Normal-Gamma prior per (scaled) dimension: precision tau ~
  /// Gamma(alpha0, beta0), mean mu ~ N(mu0, 1 / (kappa0 tau)), with mu0 the
  /// first frame of the stream. kappa0 = 0.01 makes mu0 worth a hundredth
  /// of a frame; alpha0 = 1, beta0 = 0.05 a weak guess (worth two frames)
  /// of a within-segment standard deviation of sqrt(beta0 / alpha0) = 0.22
  /// scale units. All three finite and > 0.
  double kappa0 = 0.01;
  double alpha0 = 1.0;
  double beta0 = 0.05;
  /// Run lengths whose posterior falls below this are dropped (in [0, 0.01];
  /// 0 keeps all): the cost of a frame is linear in the number kept.
  double prune_below = 1e-8;
  /// Run lengths saturate here (>= 1, <= 1000000): the posterior of runs at
  /// least this long is lumped into one hypothesis, which bounds the memory
  /// at (max_run_length + 1) x 2D doubles.
  int64_t max_run_length = 2000;
  /// A segment shorter than this (>= 1) is not emitted: a change within the
  /// first min_segment_frames frames of a segment is merged forward into the
  /// segment that follows it.
  int64_t min_segment_frames = 10;
  /// The decision rule: at frame t, q_t is the posterior mass of segments
  /// that began at least min_segment_frames after the last confirmed start
  /// s (run lengths r <= t - s - min_segment_frames, saturated runs
  /// excluded). A change is confirmed when q_t >= confirm_probability (in
  /// (0, 1)) for confirm_frames (>= 1) consecutive frames; it is placed at
  /// the most probable of those starts. The delay is at least
  /// confirm_frames - 1 frames after the change, plus the frames the
  /// evidence needs to accumulate (docs/assist.md).
  double confirm_probability = 0.9;
  int64_t confirm_frames = 3;

  /// @throws InvalidArgument naming the member and what was found.
  void Validate(Eigen::Index dimensions) const;
};

/// Bayesian online change-point detection over D-dimensional frames, one
/// frame per Push, O(R D) per frame for the R run lengths kept.
class OnlineChangePointDetector {
 public:
  /// @throws InvalidArgument if dimensions < 1 or the options fail Validate.
  OnlineChangePointDetector(Eigen::Index dimensions, ChangePointOptions options);

  /// Adds one frame (D finite values, |value / scale| <= 1e100). Returns the first frame index of a
  /// newly confirmed segment (a change point), if one was confirmed now.
  /// @throws InvalidArgument naming the frame index and the dimension for a
  /// wrong size or a non-finite value; the detector is then unchanged.
  std::optional<int64_t> Push(const Eigen::Ref<const Eigen::VectorXd>& frame);

  /// P(r_t = r | x_1..t) for r = 0 .. the longest run length kept (r = 0:
  /// the last frame began a segment); pruned run lengths are 0. Empty
  /// before the first frame.
  Eigen::VectorXd RunLengthPosterior() const;
  /// The most probable run length (0 before the first frame).
  int64_t MapRunLength() const;
  /// The number of frames pushed since construction or Reset.
  int64_t frames() const { return frames_; }
  /// The number of run-length hypotheses currently kept (the cost driver).
  Eigen::Index hypotheses() const { return static_cast<Eigen::Index>(run_.size()); }
  /// Forgets every frame: the detector is as freshly constructed.
  void Reset();

 private:
  void Saturate();
  void Prune();
  std::optional<int64_t> Decide();

  Eigen::Index dims_;
  ChangePointOptions options_;
  Eigen::VectorXd inv_scale_;
  double log_hazard_;
  double log_survival_;
  int64_t frames_ = 0;
  Eigen::VectorXd mu0_;  // scaled first frame
  // Hypotheses, oldest (longest run) first. Hypothesis h has run length
  // run_[h], log posterior log_post_[h], and the Normal-Gamma posterior after
  // n_[h] frames: D means, D betas and D log betas from stats_[h * 3D].
  std::vector<int64_t> run_;
  std::vector<int64_t> n_;
  std::vector<double> log_post_;
  std::vector<double> stats_;
  int64_t last_start_ = 0;
  int64_t streak_ = 0;
};

/// All change points confirmed over a whole sequence (T x D frames), the
/// same as pushing its frames one by one into a fresh detector.
std::vector<int64_t> DetectChangePoints(ConstFramesView frames, const ChangePointOptions& options);

}  // namespace apprentice::assist
