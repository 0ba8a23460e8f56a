// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Centred moving average over the frame axis, each channel independently, as
/// scipy.ndimage.uniform_filter1d(x, window, axis=0, mode=..., cval=...).
/// Each output is the sum of its window divided by the window length (scipy
/// keeps a running sum instead; the results agree to rounding, ~1e-15).

#include <memory>
#include <span>

#include "apprentice/core/time_series.h"
#include "apprentice/signal/edge_mode.h"

namespace apprentice::signal {

/// Options of MovingAverageFilter and StreamingMovingAverage.
struct MovingAverageOptions {
  int window = 3;                      ///< Odd, >= 1.
  EdgeMode mode = EdgeMode::kReflect;  ///< scipy.ndimage's default; kInterp is not allowed.
  double cval = 0.0;                   ///< Value past the ends for kConstant (NaN allowed).
  NanPolicy nan = NanPolicy::kIgnore;  ///< kIgnore: mean of the window's non-NaN values.
};

/// @throws InvalidArgument for an even or non-positive window, kInterp, or an
///   infinite cval.
void Validate(const MovingAverageOptions& options);

/// The averaged frames (same shape). @throws InvalidArgument for invalid options.
FrameMatrix MovingAverageFilter(const Eigen::Ref<const FrameMatrix>& frames,
                                const MovingAverageOptions& options = {});
/// The same into `out` (resized, its memory reused when the shape is
/// unchanged): filtering many sequences allocates once.
/// @throws InvalidArgument also if `out` overlaps `frames`.
void MovingAverageFilter(const Eigen::Ref<const FrameMatrix>& frames,
                         const MovingAverageOptions& options, FrameMatrix& out);
/// The same on a series: same channels and time axis.
TimeSeries MovingAverageFilter(const TimeSeries& series, const MovingAverageOptions& options = {});

/// The moving average one frame at a time: output frame t is returned by the
/// Push of frame t + window/2; Flush() returns the rest and resets.
/// Bit-identical to MovingAverageFilter; no allocation after construction.
/// @throws InvalidArgument for invalid options and for kWrap (not streamable).
class StreamingMovingAverage {
 public:
  StreamingMovingAverage(Eigen::Index num_channels, const MovingAverageOptions& options = {});
  ~StreamingMovingAverage();
  StreamingMovingAverage(StreamingMovingAverage&&) noexcept;
  StreamingMovingAverage& operator=(StreamingMovingAverage&&) noexcept;

  /// Adds one frame; returns the completed output frames (zero or one), valid
  /// until the next call. @throws InvalidArgument for a frame of the wrong size.
  ConstFramesView Push(std::span<const double> frame);
  /// Returns the remaining output frames and resets.
  ConstFramesView Flush();
  void Reset();

  Eigen::Index latency() const;  ///< window / 2.
  Eigen::Index num_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::signal
