// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Gaussian smoothing over the frame axis, each channel independently, as
/// scipy.ndimage.gaussian_filter1d(x, sigma, axis=0, truncate=..., radius=...,
/// mode=..., cval=...): correlation with the sampled Gaussian exp(-j^2/(2sigma^2)),
/// j = -radius ... radius, normalised to sum 1, radius = int(truncate*sigma + 0.5).
/// Seed 001 section 4.3 smooths the finger positions and the velocity this way.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "apprentice/core/time_series.h"
#include "apprentice/signal/edge_mode.h"

namespace apprentice::signal {

/// Options of GaussianFilter and StreamingGaussian.
struct GaussianOptions {
  double sigma = 1.0;                  ///< Standard deviation in frames, > 0.
  double truncate = 4.0;               ///< Radius in standard deviations (scipy's default), > 0.
  std::optional<int> radius;           ///< Overrides int(truncate*sigma + 0.5) when set, >= 0.
  EdgeMode mode = EdgeMode::kReflect;  ///< scipy.ndimage's default; kInterp is not allowed.
  double cval = 0.0;                   ///< Value past the ends for kConstant (NaN allowed).
  NanPolicy nan = NanPolicy::kIgnore;
};

/// @throws InvalidArgument for sigma or truncate not positive and finite, a
///   negative radius, kInterp, or an infinite cval.
void Validate(const GaussianOptions& options);

/// The radius in frames: options.radius, else int(truncate*sigma + 0.5).
int GaussianRadius(const GaussianOptions& options);
/// The 2*radius + 1 correlation weights (symmetric, sum 1).
std::vector<double> GaussianWeights(const GaussianOptions& options);

/// The smoothed frames (same shape).
/// @throws InvalidArgument for invalid options.
FrameMatrix GaussianFilter(const Eigen::Ref<const FrameMatrix>& frames,
                           const GaussianOptions& options = {});
/// The same into `out` (resized, its memory reused when the shape is
/// unchanged): filtering many sequences allocates once.
/// @throws InvalidArgument also if `out` overlaps `frames`.
void GaussianFilter(const Eigen::Ref<const FrameMatrix>& frames, const GaussianOptions& options,
                    FrameMatrix& out);
/// The same on a series: same channels and time axis.
TimeSeries GaussianFilter(const TimeSeries& series, const GaussianOptions& options = {});

/// The Gaussian one frame at a time: output frame t is returned by the Push of
/// frame t + radius; Flush() returns the rest and resets. Bit-identical to
/// GaussianFilter over a whole sequence; no allocation after construction.
/// @throws InvalidArgument for invalid options and for kWrap (not streamable).
class StreamingGaussian {
 public:
  StreamingGaussian(Eigen::Index num_channels, const GaussianOptions& options = {});
  ~StreamingGaussian();
  StreamingGaussian(StreamingGaussian&&) noexcept;
  StreamingGaussian& operator=(StreamingGaussian&&) noexcept;

  /// Adds one frame; returns the completed output frames (zero or one), valid
  /// until the next call. @throws InvalidArgument for a frame of the wrong size.
  ConstFramesView Push(std::span<const double> frame);
  /// Returns the remaining output frames and resets.
  ConstFramesView Flush();
  void Reset();

  Eigen::Index latency() const;  ///< The radius.
  Eigen::Index num_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::signal
