// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Changing the time axis of a series: resampling onto a uniform grid
/// (ResampleToRate, StreamingResampler), time normalisation to a fixed number
/// of frames (NormalizeLength, seed 002 section 3), and downsampling by picking or
/// averaging frames (Downsample, StreamingDownsampler, seed 000 section 9.1).
///
/// Times are the series' own: TimeSeries::Time(t) for a rate series
/// (start + t / rate) or its timestamps, so irregular timestamps are handled.
/// Every function works on all channels independently.
///
/// Missing values (NaN), by method:
/// - kLinear: an output time that coincides exactly with an input time takes
///   that frame's value; an output time strictly between two input frames is
///   NaN in every channel where either of the two neighbours is NaN (as
///   numpy.interp; no gap filling).
/// - kNearest, kPrevious, DownsampleMethod::kPick: the chosen frame's values,
///   NaN included.
/// - kCubic: a channel with any non-finite value (NaN or +-inf) anywhere in
///   the series is NaN in every output frame (spline.h: each polynomial piece
///   depends on every frame); the other channels are unaffected.
/// - DownsampleMethod::kMean: the mean of the non-NaN values of the block per
///   channel; NaN when the block has none.

#include <memory>
#include <span>
#include <string_view>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"

namespace apprentice::signal {

/// How ResampleToRate computes a value between two input frames.
enum class Interpolation {
  /// Linear between the two input frames around the output time (numpy.interp).
  kLinear,
  /// The input frame nearest in time; a tie goes to the earlier frame
  /// (scipy.interpolate.interp1d kind="nearest").
  kNearest,
  /// Zero-order hold: the last input frame at or before the output time
  /// (interp1d kind="previous"). For label-like channels, which must not be
  /// blended.
  kPrevious,
  /// The not-a-knot cubic spline through all the frames
  /// (scipy.interpolate.CubicSpline's default; signal/spline.h), every
  /// channel at once. Batch only: each piece depends on the whole series, so
  /// StreamingResampler refuses it.
  kCubic,
};

/// "linear", "nearest", "previous", "cubic".
std::string_view ToString(Interpolation method);
/// The method called `name`. @throws InvalidArgument naming the expected names.
Interpolation ParseInterpolation(std::string_view name);

/// Options of ResampleToRate and StreamingResampler (which refuses kCubic).
struct ResampleOptions {
  double rate_hz = 0;  ///< Output rate, positive and finite (0 = unset, rejected).
  Interpolation method = Interpolation::kLinear;
};

/// @throws InvalidArgument when rate_hz is not positive and finite.
void Validate(const ResampleOptions& options);

/// The series on the uniform grid u_k = t_0 + k / rate_hz, k = 0, 1, ..., up to
/// and including the last u_k that does not exceed the time of the last input
/// frame t_{T-1} (no extrapolation past the last frame, so the output never
/// invents data). The result is a rate series at rate_hz starting at t_0 with
/// the same channels. u_k is computed as t_0 + k / rate_hz (not by
/// accumulation), so a grid time that equals an input time in exact
/// arithmetic hits it exactly when both are correctly rounded.
/// @throws InvalidArgument for invalid options or an empty series.
TimeSeries ResampleToRate(const TimeSeries& series, const ResampleOptions& options);

/// ResampleToRate one input frame at a time. Output frame k is emitted by the
/// Push of the first input frame whose time is >= u_k (the frame that closes
/// the interval around u_k), so the latency is at most one input frame, and
/// Finish() emits nothing more: the sequence of all emitted frames equals
/// ResampleToRate over the pushed frames exactly (bit for bit; the same
/// arithmetic). One Push may emit several frames when upsampling or across a
/// gap; they are returned from an internal buffer that grows geometrically
/// when a Push emits more frames than any Push before, so there is no
/// allocation once the buffer has reached the largest burst.
class StreamingResampler {
 public:
  /// @throws InvalidArgument for invalid options, Interpolation::kCubic
  ///   (it needs the whole series: use ResampleToRate), or num_channels < 1.
  StreamingResampler(const ResampleOptions& options, Eigen::Index num_channels);
  ~StreamingResampler();
  StreamingResampler(StreamingResampler&&) noexcept;
  StreamingResampler& operator=(StreamingResampler&&) noexcept;

  /// Adds the input frame at `time`; returns the output frames it completes
  /// (zero or more rows), valid until the next call.
  /// @throws InvalidArgument for a frame of the wrong size, a non-finite
  ///   time, or a time not greater than the previous one.
  ConstFramesView Push(double time, std::span<const double> frame);
  /// Ends the sequence: returns the remaining output frames (always none, see
  /// the class comment; kept for symmetry with the other streaming filters)
  /// and resets.
  ConstFramesView Finish();
  /// Forgets the sequence; the next Push starts a new grid at its time.
  void Reset();

  /// The times of the frames returned by the last Push or Finish (u_k =
  /// t_0 + k / rate_hz, t_0 = the first pushed time), valid until the next call.
  std::span<const double> times() const;
  /// Frames emitted since the last reset; the next emitted frame has this index.
  Eigen::Index num_emitted() const;
  Eigen::Index num_channels() const;
  /// Input frames held back before an output can be computed: 1.
  static constexpr Eigen::Index latency() { return 1; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Time normalisation (seed 002 section 3: the trajectories are used "after
/// interpolation, normalization in time (same number of data for each time
/// series)"): `frames` output frames at the equally spaced positions
/// s_j = j*(T - 1)/(frames - 1), j = 0 ... frames - 1, of the frame index,
/// covering the first and last input frames inclusive, linearly interpolated
/// (NaN as kLinear). s_j is computed in exact integer arithmetic, so
/// positions that fall on input frames copy them exactly. As
/// numpy.interp(numpy.linspace(0, T - 1, frames), numpy.arange(T), x).
/// With method kCubic, the not-a-knot spline through the frames at 0 ... T-1
/// instead (CubicSpline(numpy.arange(T), x)(s_j); NaN as kCubic); the
/// positions on input frames still copy them exactly.
/// Batch only: the positions depend on T, which a stream does not know.
/// @throws InvalidArgument when T < 2, frames < 2, or the method is neither
///   kLinear nor kCubic.
FrameMatrix NormalizeLength(const Eigen::Ref<const FrameMatrix>& frames, Eigen::Index num_frames,
                            Interpolation method = Interpolation::kLinear);

/// The same on a series, by time: the output times are
/// t_0 + j*(t_{T-1} - t_0)/(frames - 1) (the last exactly t_{T-1}), and the
/// values are interpolated in time, so irregular timestamps are honoured. The
/// result is a rate series at (frames - 1)/(t_{T-1} - t_0) Hz starting at t_0
/// with the same channels. For a rate series this equals the FrameMatrix form
/// up to rounding. kCubic: the spline through the frames at their times.
/// @throws InvalidArgument when T < 2, frames < 2, or the method is neither
///   kLinear nor kCubic.
TimeSeries NormalizeLength(const TimeSeries& series, Eigen::Index num_frames,
                           Interpolation method = Interpolation::kLinear);

/// How Downsample forms an output frame.
enum class DownsampleMethod {
  /// Keep one input frame: seed 000 section 9.1 lowers the sampling rate to emulate
  /// missing data, so real frames are kept and nothing is blended.
  kPick,
  /// The per-channel NaN-aware mean of the frames of each block.
  kMean,
};

/// "pick", "mean".
std::string_view ToString(DownsampleMethod method);
/// The method called `name`. @throws InvalidArgument naming the expected names.
DownsampleMethod ParseDownsampleMethod(std::string_view name);

/// Options of Downsample and StreamingDownsampler: exactly one of `factor`
/// and `rate_hz` is set (non-zero).
struct DownsampleOptions {
  /// Keep every factor-th frame (>= 1): blocks are frames [k*f, (k + 1)*f),
  /// by index. kPick keeps frame k*f; kMean averages the block, including the
  /// last, shorter block (no frame is dropped). The output frame has the time
  /// of the block's first frame.
  int factor = 0;
  /// Or an output rate in Hz (positive, finite): output times u_k = t_0 + k /
  /// rate_hz for every k that has an input frame at or after u_k; block k is
  /// the input frames at or after u_k and before u_{k+1}. kPick keeps the
  /// first frame of the block, i.e. the frame at or after u_k (the same frame
  /// for several k across a gap in timestamps); kMean averages the block (NaN
  /// for an empty block, which only a gap can make). "At or after" tolerates
  /// rounding: t_i >= u_k - 1e-9 / rate_hz. The output is a rate series at
  /// rate_hz starting at t_0, so seed 000 section 9.1's 1/2, 1, 3, 5 and 7 Hz work on
  /// any input rate; when rate_hz divides the input rate this is `factor`.
  double rate_hz = 0;
  DownsampleMethod method = DownsampleMethod::kPick;
};

/// @throws InvalidArgument when neither or both of factor / rate_hz are set,
///   factor < 1, or rate_hz is not positive and finite.
void Validate(const DownsampleOptions& options);

/// The downsampled series with the same channels. With `factor`: a rate
/// series at rate / factor (same start), or for a timestamped series the
/// timestamps of the blocks' first frames. With `rate_hz`: a rate series at
/// rate_hz starting at t_0.
/// @throws InvalidArgument for invalid options, an empty series, or a rate_hz
///   above the rate of a rate series (that would repeat frames: use
///   ResampleToRate).
TimeSeries Downsample(const TimeSeries& series, const DownsampleOptions& options);

/// Downsample one input frame at a time; the emitted frames, concatenated,
/// equal Downsample over the pushed frames exactly. Latency: kPick emits the
/// output frame in the Push of the frame it keeps (no delay); kMean emits a
/// block when the frame after it arrives (by rate) or when its last frame
/// arrives (by factor), and Finish() emits the last block. No allocation after
/// construction except when one Push closes more blocks than any Push before
/// (a gap in timestamps; the buffer grows geometrically).
/// Unlike Downsample, a rate_hz above the input rate is not detected.
class StreamingDownsampler {
 public:
  /// @throws InvalidArgument for invalid options or num_channels < 1.
  StreamingDownsampler(const DownsampleOptions& options, Eigen::Index num_channels);
  ~StreamingDownsampler();
  StreamingDownsampler(StreamingDownsampler&&) noexcept;
  StreamingDownsampler& operator=(StreamingDownsampler&&) noexcept;

  /// Adds the input frame at `time` (used with rate_hz; with factor it must
  /// still be finite and increasing); returns the completed output frames,
  /// valid until the next call.
  /// @throws InvalidArgument for a frame of the wrong size, a non-finite time,
  ///   or a time not greater than the previous one.
  ConstFramesView Push(double time, std::span<const double> frame);
  /// Returns the remaining output frames (kMean: the last block) and resets.
  ConstFramesView Finish();
  void Reset();

  /// The times of the frames returned by the last Push or Finish, valid until
  /// the next call: with rate_hz, u_k = t_0 + k / rate_hz; with factor, the
  /// time of each block's first frame.
  std::span<const double> times() const;
  /// Frames emitted since the last reset.
  Eigen::Index num_emitted() const;
  Eigen::Index num_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::signal
