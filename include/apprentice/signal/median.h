// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Running median over the frame axis, each channel independently: removes
/// isolated spikes (tracker glitches) and keeps steps. Seed 001 section 4.3 applies a
/// median of length 7 twice to the raw positions before anything else.
///
/// Equals scipy.ndimage.median_filter(x, size=(window, 1), mode=..., cval=...)
/// applied `repeat` times, on data without NaN.

#include <memory>
#include <span>

#include "apprentice/core/time_series.h"
#include "apprentice/signal/edge_mode.h"

namespace apprentice::signal {

/// Options of MedianFilter and StreamingMedian.
struct MedianOptions {
  int window = 7;  ///< Odd, >= 1: output t is the median of frames t - window/2 ... t + window/2.
  int repeat = 1;  ///< >= 1: the filter is applied this many times (seed 001: 2).
  EdgeMode mode = EdgeMode::kReflect;  ///< scipy.ndimage's default; kInterp is not allowed.
  double cval = 0.0;                   ///< Value past the ends for kConstant (NaN allowed).
  NanPolicy nan = NanPolicy::kIgnore;  ///< With kIgnore an even count of non-NaN values
                                       ///< gives the mean of the two middle ones (numpy.nanmedian).
};

/// @throws InvalidArgument (expected-vs-found) for an even or non-positive
///   window, repeat < 1, kInterp, or an infinite cval.
void Validate(const MedianOptions& options);

/// The median-filtered frames (same shape).
/// @code
///   FrameMatrix clean = signal::MedianFilter(raw, {.window = 7, .repeat = 2});
/// @endcode
/// @throws InvalidArgument for invalid options.
FrameMatrix MedianFilter(const Eigen::Ref<const FrameMatrix>& frames,
                         const MedianOptions& options = {});
/// The same into `out` (resized, its memory reused when the shape is
/// unchanged): filtering many sequences allocates once.
/// @throws InvalidArgument also if `out` overlaps `frames`.
void MedianFilter(const Eigen::Ref<const FrameMatrix>& frames, const MedianOptions& options,
                  FrameMatrix& out);
/// The same on a series: same channels and time axis.
TimeSeries MedianFilter(const TimeSeries& series, const MedianOptions& options = {});

/// The median one frame at a time. Output frame t is returned by the Push of
/// frame t + latency(), latency() = repeat x (window / 2); Flush() returns the
/// last frames, extended with the edge mode, and resets the filter for a new
/// sequence. The outputs of a whole sequence are bit-identical to MedianFilter.
/// No allocation after construction.
/// @code
///   signal::StreamingMedian median(12, {.window = 7, .repeat = 2});
///   for (...) { auto out = median.Push(frame); for (i < out.rows()) use(out.row(i)); }
///   auto tail = median.Flush();
/// @endcode
/// @throws InvalidArgument for invalid options and for kWrap (not streamable).
class StreamingMedian {
 public:
  StreamingMedian(Eigen::Index num_channels, const MedianOptions& options = {});
  ~StreamingMedian();
  StreamingMedian(StreamingMedian&&) noexcept;
  StreamingMedian& operator=(StreamingMedian&&) noexcept;

  /// Adds one frame of num_channels() values and returns the output frames it
  /// completes (zero or one), as a view valid until the next call.
  /// @throws InvalidArgument for a frame of the wrong size.
  ConstFramesView Push(std::span<const double> frame);
  /// Ends the sequence: returns the remaining output frames (the view is valid
  /// until the next call) and resets.
  ConstFramesView Flush();
  /// Drops the frames pushed since the last Flush.
  void Reset();

  /// Frames between an input and its output.
  Eigen::Index latency() const;
  Eigen::Index num_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::signal
