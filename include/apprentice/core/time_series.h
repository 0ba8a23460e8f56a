// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A multichannel recording: T frames x D channels of `double`.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace apprentice {

/// Frames are rows, contiguous, row-major: frame t is `frames.row(t)`.
using FrameMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// A read-only view of whole frames (rows) without copying.
using ConstFramesView = Eigen::Map<const FrameMatrix>;

/// One channel of a recording.
struct Channel {
  std::string name;  ///< Unique within a series, non-empty.
  std::string unit;  ///< Free text ("deg", "N", "m/s"); empty = unspecified.

  friend bool operator==(const Channel&, const Channel&) = default;
};

/// A TxD multichannel time series with channel names and either a uniform
/// sample rate or explicit strictly increasing timestamps (seconds).
///
/// Terminology: a *frame* is one sample of all channels at one time; a
/// *channel* is one scalar signal. NaN marks a missing value.
///
/// @code
///   FrameMatrix x(3, 2);
///   x << 0, 1, 2, 3, 4, 5;
///   auto ts = TimeSeries::WithRate(x, {{"bend", "deg"}, {"press", "N"}}, 30.0);
///   double t2 = ts.Time(2);                 // 2/30 s
///   auto view = ts.Frames(1, 3);            // rows 1..2, no copy
/// @endcode
/// @throws InvalidArgument from the factories when names are empty or
///   duplicated, shapes disagree, the rate is not positive and finite, or the
///   timestamps are not finite and strictly increasing.
class TimeSeries {
 public:
  /// Uniformly sampled at `rate_hz`; frame t is at `start_time + t / rate_hz`.
  static TimeSeries WithRate(FrameMatrix frames, std::vector<Channel> channels, double rate_hz,
                             double start_time = 0.0);
  /// Sampled at explicit times, one per frame, strictly increasing.
  static TimeSeries WithTimestamps(FrameMatrix frames, std::vector<Channel> channels,
                                   std::vector<double> timestamps);

  int64_t num_frames() const { return frames_.rows(); }
  int64_t num_channels() const { return frames_.cols(); }
  const FrameMatrix& frames() const { return frames_; }
  const std::vector<Channel>& channels() const { return channels_; }

  /// The uniform sample rate, or nullopt when the series has timestamps.
  std::optional<double> rate_hz() const { return rate_hz_; }
  /// True when the series carries explicit timestamps.
  bool has_timestamps() const { return !rate_hz_.has_value(); }
  /// Explicit timestamps (empty for a uniformly sampled series).
  const std::vector<double>& timestamps() const { return timestamps_; }

  /// Time of frame `t` in seconds, for 0 <= t <= T. t = T is end_time().
  double Time(int64_t t) const;
  /// Time of the first frame.
  double start_time() const;
  /// The time just after the last frame: last time + one frame period (for
  /// timestamps, the mean spacing; a single-frame series ends where it starts).
  double end_time() const;
  /// end_time() - start_time().
  double duration() const { return end_time() - start_time(); }
  /// The first frame whose time is >= `seconds` (T when none is).
  int64_t FrameAtOrAfter(double seconds) const;

  /// Index of the channel called `name`, or nullopt.
  std::optional<int64_t> FindChannel(std::string_view name) const;
  /// Index of the channel called `name`. @throws InvalidArgument if absent.
  int64_t ChannelIndex(std::string_view name) const;

  /// Frames [begin, end) as a view (no copy). @pre 0 <= begin <= end <= T.
  auto Frames(int64_t begin, int64_t end) const {
    CheckRange(begin, end);
    return frames_.middleRows(begin, end - begin);
  }
  /// A view of the given channels of every frame (Eigen 3.4 indexed view, no copy).
  auto ChannelSubset(std::span<const Eigen::Index> channels) const {
    CheckChannels(channels);
    return frames_(Eigen::all, std::vector<Eigen::Index>(channels.begin(), channels.end()));
  }
  /// A new series holding frames [begin, end) with their times.
  TimeSeries Slice(int64_t begin, int64_t end) const;

 private:
  TimeSeries() = default;
  void CheckRange(int64_t begin, int64_t end) const;
  void CheckChannels(std::span<const Eigen::Index> channels) const;
  static void ValidateChannels(const std::vector<Channel>& channels, Eigen::Index columns);

  FrameMatrix frames_;
  std::vector<Channel> channels_;
  std::optional<double> rate_hz_;
  double start_time_ = 0.0;
  std::vector<double> timestamps_;
};

}  // namespace apprentice
