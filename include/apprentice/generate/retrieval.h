// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Keypoint retrieval (seed 002 section 3.4, Fig. 6): from a state path
/// q_0 ... q_{T-1} (a Viterbi path) and the states' output means, one
/// keypoint per stay of the path in a state, then a signal interpolated
/// through the keypoints in time-normalised coordinates.
///
/// Conventions (docs/algorithms.md, "Retrieval and regression"):
/// - A stay is a maximal run of equal states, frames t1 ... t2 inclusive
///   (t1 = the frame of the transition into the state, t2 = the last frame
///   before the transition out of it). Its keypoint is at frame (t1 + t2)/2
///   with the state's mean as value. The seed writes t2 for the time of the
///   next transition, one frame later; the inclusive form puts a one-frame
///   stay on its own frame and keeps every keypoint inside [0, T - 1].
/// - Time-normalised coordinates: frame t is at t/(T - 1) in [0, 1] (0 when
///   T = 1), so gestures of different lengths share one axis (seed 002
///   section 3: the trajectories are normalised in time).
/// - The ends (KeypointEnds): Fig. 6's retrieved signal covers the whole
///   duration, so by default the first stay's mean is also a keypoint at
///   frame 0 and the last stay's at frame T - 1 (kAnchor), unless a keypoint
///   is already there.
///
/// Typical call (the lead's `imitate reproduce`):
/// @code
///   const models::Hmm<models::GaussianDiagEmission>& hmm = ...;
///   Retrieval r = RetrieveTrajectory(hmm, observation, {.num_frames = 200});
///   // r.keypoints.times / .values: the keypoints; r.series: 200 x D
/// @endcode

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "apprentice/signal/resample.h"
#include "apprentice/signal/spline.h"

namespace apprentice::generate {

/// How the retrieved signal covers the ends of the path.
enum class KeypointEnds {
  /// The first stay's state mean is also a keypoint at frame 0 and the last
  /// stay's at frame T - 1 (skipped where a keypoint already is): the
  /// interpolation covers [0, 1] and never extrapolates.
  kAnchor,
  /// Only the stays' keypoints; before the first and after the last one the
  /// signal holds that keypoint's value (no extrapolation of the end pieces).
  kHold,
};

/// The keypoints of a path, in time order (strictly increasing times).
struct Keypoints {
  /// Position in frames of the path, (t1 + t2)/2 of each stay (or 0 / T - 1
  /// for the anchors).
  std::vector<double> frames;
  /// The same in time-normalised coordinates, frames/(T - 1) in [0, 1].
  std::vector<double> times;
  /// The state of each keypoint (an anchor has its stay's state).
  std::vector<int32_t> states;
  /// K x D: row k is the mean of states[k].
  Eigen::MatrixXd values;
};

/// The keypoints of `path` (T >= 1 states, each in [0, N)) with the N x D
/// state means `means`. A path of a single stay gives one keypoint at its
/// middle, plus the anchors at 0 and T - 1 with kAnchor (all with the same
/// value: the retrieved signal is constant).
/// @throws InvalidArgument for an empty path, a state outside [0, N), or
///   empty or non-finite means.
Keypoints ExtractKeypoints(std::span<const int32_t> path,
                           const Eigen::Ref<const Eigen::MatrixXd>& means,
                           KeypointEnds ends = KeypointEnds::kAnchor);

/// Options of RetrieveTrajectory.
struct RetrievalOptions {
  /// Output frames, at the time-normalised positions j/(num_frames - 1);
  /// 0 = the path's length T (then output frame j is path frame j).
  Eigen::Index num_frames = 0;
  /// signal::Interpolation::kCubic (default: seed 002 section 3.4 through the
  /// keypoints with signal::CubicSpline) or kLinear (straight lines between
  /// keypoints). With 1 keypoint the signal is constant; the not-a-knot
  /// cubic through 2 is the straight line and through 3 the parabola
  /// (scipy's CubicSpline).
  signal::Interpolation method = signal::Interpolation::kCubic;
  /// The spline's end conditions (kCubic only).
  signal::SplineBoundary boundary = signal::SplineBoundary::kNotAKnot;
  KeypointEnds ends = KeypointEnds::kAnchor;
};

/// @throws InvalidArgument for num_frames < 0 or a method other than
///   kCubic and kLinear.
void Validate(const RetrievalOptions& options);

/// The signal through keypoints at `times` (K >= 1, finite, strictly
/// increasing) with K x D `values`, evaluated at `queries` (any order, any
/// finite times: outside [times.front(), times.back()] the end values are
/// held) by options.method and options.boundary (num_frames and ends are
/// not used): what RetrieveTrajectory evaluates at its output frames, for
/// callers that need other times (imitation/reproduce.h: a stream's own
/// timestamps). One keypoint gives a constant signal.
/// @throws InvalidArgument for a bad method, no keypoint, a row count that
///   differs from the keypoints', or times that are not finite or not
///   increasing (naming the index).
FrameMatrix InterpolateKeypoints(std::span<const double> times,
                                 const Eigen::Ref<const Eigen::MatrixXd>& values,
                                 std::span<const double> queries,
                                 const RetrievalOptions& options = {});

/// The keypoints and the signal retrieved through them.
struct Retrieval {
  Keypoints keypoints;
  /// The time-normalised position of each output frame, j/(num_frames - 1)
  /// (0 for a single frame).
  std::vector<double> times;
  /// num_frames x D.
  FrameMatrix series;
};

/// Keypoints of `path` with `means` (ExtractKeypoints), then the signal
/// through them at options.num_frames frames.
/// @throws InvalidArgument as ExtractKeypoints and Validate.
Retrieval RetrieveTrajectory(std::span<const int32_t> path,
                             const Eigen::Ref<const Eigen::MatrixXd>& means,
                             const RetrievalOptions& options = {});

/// The same from an HMM and an observation: the Viterbi path of the
/// observation (models::Hmm::Decode), and the emission's means. The means
/// cover every dimension of the emission, so a model whose states hold
/// several modalities retrieves all of them from the observed one only if
/// the caller decodes with that modality (seed 002 section 5); this
/// overload decodes with the whole observation.
/// @throws InvalidArgument as models::Hmm::Decode, when no state path has
///   a non-zero probability, and as the path form.
Retrieval RetrieveTrajectory(const models::Hmm<models::GaussianDiagEmission>& hmm,
                             ConstFramesView observation, const RetrievalOptions& options = {});

}  // namespace apprentice::generate
