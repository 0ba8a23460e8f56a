// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Velocity and acceleration by finite differences over the series' time axis
/// (seconds, not frames), as numpy.gradient(x, t, axis=0) with edge_order=1:
///
/// - interior frames: the second-order accurate central difference for unequal
///   steps h_1 = t[i] - t[i-1], h_2 = t[i+1] - t[i]:
///   v[i] = -h_2/(h_1(h_1+h_2))*x[i-1] + (h_2-h_1)/(h_1h_2)*x[i] + h_1/(h_2(h_1+h_2))*x[i+1]
///   (for a uniform rate: (x[i+1] - x[i-1]) / (2h));
/// - the first and last frame: one-sided differences (x[1] - x[0]) / h_1 and
///   (x[T-1] - x[T-2]) / h_{T-1}.
///
/// A series with a rate uses h = 1 / rate_hz (numpy.gradient(x, 1/rate));
/// one with timestamps always uses the unequal-step formula (numpy switches to
/// the uniform one when all steps are exactly equal; the results agree to
/// rounding). Acceleration is the velocity of the velocity,
/// numpy.gradient(numpy.gradient(x, t), t). NaN propagates to every output
/// whose formula reads it. Seed 001 section 4.3 estimates the hand velocity by time
/// differences.

#include <memory>
#include <optional>
#include <span>

#include "apprentice/core/time_series.h"

namespace apprentice::signal {

/// d/dt over explicit, strictly increasing times (one per frame).
/// @throws InvalidArgument for a size mismatch, times not finite and strictly
///   increasing, or a single frame (an empty input gives an empty result).
FrameMatrix Gradient(const Eigen::Ref<const FrameMatrix>& frames, std::span<const double> times);
/// d/dt with a uniform spacing in seconds (> 0, finite).
FrameMatrix Gradient(const Eigen::Ref<const FrameMatrix>& frames, double spacing);
/// Both into `out` (resized, its memory reused when the shape is unchanged).
/// @throws InvalidArgument also if `out` overlaps `frames`.
void Gradient(const Eigen::Ref<const FrameMatrix>& frames, std::span<const double> times,
              FrameMatrix& out);
void Gradient(const Eigen::Ref<const FrameMatrix>& frames, double spacing, FrameMatrix& out);

/// The first time derivative of every channel, on the same time axis; channel
/// "x" in unit "m" becomes "x_velocity" in "m/s" (an empty unit stays empty).
/// @throws InvalidArgument for a single-frame series.
TimeSeries Velocity(const TimeSeries& series);
/// The second time derivative: "x" in "m" becomes "x_acceleration" in "m/s^2".
TimeSeries Acceleration(const TimeSeries& series);

/// Options of StreamingDerivative.
struct DerivativeOptions {
  int order = 1;                  ///< 1 = velocity, 2 = acceleration.
  std::optional<double> rate_hz;  ///< Uniform spacing 1 / rate_hz; unset = use the pushed times.
};

/// The derivative one frame at a time: output frame t is returned by the Push
/// of frame t + order; Flush() returns the last `order` frames (one-sided
/// differences) and resets. Bit-identical to Gradient / Velocity /
/// Acceleration; no allocation after construction.
/// @throws InvalidArgument for an order other than 1 or 2 or a rate that is not
///   positive and finite.
class StreamingDerivative {
 public:
  StreamingDerivative(Eigen::Index num_channels, const DerivativeOptions& options = {});
  ~StreamingDerivative();
  StreamingDerivative(StreamingDerivative&&) noexcept;
  StreamingDerivative& operator=(StreamingDerivative&&) noexcept;

  /// Adds the frame taken at `time` (seconds, after the previous frame's; with
  /// rate_hz it is checked but the spacing is 1 / rate_hz). Returns the
  /// completed output frames (zero or one), valid until the next call.
  /// @throws InvalidArgument for a frame of the wrong size or a time that is
  ///   not finite and after the previous one.
  ConstFramesView Push(double time, std::span<const double> frame);
  /// Ends the sequence: returns the remaining output frames and resets.
  /// @throws InvalidArgument (after resetting) when exactly one frame was pushed.
  ConstFramesView Flush();
  void Reset();

  Eigen::Index latency() const;  ///< The order.
  Eigen::Index num_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::signal
