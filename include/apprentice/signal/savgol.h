// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Savitzky-Golay filter (A. Savitzky and M. J. E. Golay, "Smoothing and
/// differentiation of data by simplified least squares procedures", Analytical
/// Chemistry 36(8), 1964): each output is the value (or derivative) at the
/// window centre of the least-squares polynomial of degree `polyorder` fitted
/// to the window, which is a fixed correlation. Equals
/// scipy.signal.savgol_filter(x, window, polyorder, deriv, delta, axis=0,
/// mode=..., cval=...), whose default mode is kInterp: no extension, the first
/// and last window/2 outputs evaluate the polynomial fitted to the first / last
/// `window` frames. kReflect is offered too (scipy.signal does not; it equals
/// scipy.ndimage.convolve1d(x, savgol_coeffs(window, polyorder), mode='reflect')).
///
/// NaN propagates: any NaN in the frames an output uses makes it NaN (a
/// polynomial fit over the remaining values would need a solve per window).

#include <memory>
#include <span>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/signal/edge_mode.h"

namespace apprentice::signal {

/// Options of SavgolFilter and StreamingSavgol.
struct SavgolOptions {
  int window = 5;                     ///< Odd, >= 1.
  int polyorder = 2;                  ///< 0 <= polyorder < window.
  int deriv = 0;                      ///< Derivative order, 0 <= deriv <= polyorder.
  double delta = 1.0;                 ///< Frame spacing for derivatives (seconds per frame), > 0.
  EdgeMode mode = EdgeMode::kInterp;  ///< scipy.signal.savgol_filter's default.
  double cval = 0.0;                  ///< Value past the ends for kConstant (NaN allowed).
};

/// @throws InvalidArgument for an even or non-positive window, polyorder
///   outside [0, window), deriv outside [0, polyorder], delta not positive and
///   finite, or an infinite cval.
void Validate(const SavgolOptions& options);

/// The `window` correlation coefficients: output t = Sigma_j c[j]*x[t - window/2 + j]
/// (scipy.signal.savgol_coeffs(..., use='dot')). The mode and cval are unused.
Eigen::VectorXd SavgolCoefficients(const SavgolOptions& options);

/// The filtered frames (same shape).
/// @throws InvalidArgument for invalid options, and for kInterp when the
///   series is shorter than the window (as scipy does; an empty series is fine).
FrameMatrix SavgolFilter(const Eigen::Ref<const FrameMatrix>& frames,
                         const SavgolOptions& options = {});
/// The same into `out` (resized, its memory reused when the shape is
/// unchanged): filtering many sequences allocates once.
/// @throws InvalidArgument also if `out` overlaps `frames`.
void SavgolFilter(const Eigen::Ref<const FrameMatrix>& frames, const SavgolOptions& options,
                  FrameMatrix& out);
/// The same on a series: same channels and time axis.
TimeSeries SavgolFilter(const TimeSeries& series, const SavgolOptions& options = {});

/// The filter one frame at a time. Output frame t is returned by the Push of
/// frame t + window/2, except with kInterp, where outputs 0 ... window/2 all come
/// with frame window - 1 (the first window is fitted as a whole). Flush()
/// returns the rest and resets; with kInterp it throws InvalidArgument (and
/// resets) for a sequence shorter than the window. Bit-identical to
/// SavgolFilter; no allocation after construction.
/// @throws InvalidArgument for invalid options and for kWrap (not streamable).
class StreamingSavgol {
 public:
  StreamingSavgol(Eigen::Index num_channels, const SavgolOptions& options = {});
  ~StreamingSavgol();
  StreamingSavgol(StreamingSavgol&&) noexcept;
  StreamingSavgol& operator=(StreamingSavgol&&) noexcept;

  /// Adds one frame; returns the completed output frames (zero, one, or
  /// window/2 + 1 with kInterp), valid until the next call.
  /// @throws InvalidArgument for a frame of the wrong size.
  ConstFramesView Push(std::span<const double> frame);
  /// Returns the remaining output frames and resets.
  ConstFramesView Flush();
  void Reset();

  Eigen::Index latency() const;  ///< window / 2 (kInterp: for frames past the first window).
  Eigen::Index num_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::signal
