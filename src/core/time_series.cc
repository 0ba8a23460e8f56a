// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/time_series.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice {

void TimeSeries::ValidateChannels(const std::vector<Channel>& channels, Eigen::Index columns) {
  if (static_cast<Eigen::Index>(channels.size()) != columns) {
    throw InvalidArgument(
        fmt::format("TimeSeries: {} channel names for {} columns, expected one per column",
                    channels.size(), columns));
  }
  std::unordered_set<std::string_view> seen;
  for (size_t i = 0; i < channels.size(); ++i) {
    if (channels[i].name.empty()) {
      throw InvalidArgument(
          fmt::format("TimeSeries: channel {} has an empty name, expected a non-empty name", i));
    }
    if (!seen.insert(channels[i].name).second) {
      throw InvalidArgument(
          fmt::format("TimeSeries: channel name \"{}\" appears twice, expected unique names",
                      channels[i].name));
    }
  }
}

TimeSeries TimeSeries::WithRate(FrameMatrix frames, std::vector<Channel> channels, double rate_hz,
                                double start_time) {
  ValidateChannels(channels, frames.cols());
  if (!(std::isfinite(rate_hz) && rate_hz > 0)) {
    throw InvalidArgument(
        fmt::format("TimeSeries: sample rate {} Hz, expected a positive finite rate", rate_hz));
  }
  if (!std::isfinite(start_time)) {
    throw InvalidArgument(
        "TimeSeries: start time is not finite, expected a finite time in seconds");
  }
  TimeSeries ts;
  ts.frames_ = std::move(frames);
  ts.channels_ = std::move(channels);
  ts.rate_hz_ = rate_hz;
  ts.start_time_ = start_time;
  return ts;
}

TimeSeries TimeSeries::WithTimestamps(FrameMatrix frames, std::vector<Channel> channels,
                                      std::vector<double> timestamps) {
  ValidateChannels(channels, frames.cols());
  if (static_cast<Eigen::Index>(timestamps.size()) != frames.rows()) {
    throw InvalidArgument(
        fmt::format("TimeSeries: {} timestamps for {} frames, expected one per frame",
                    timestamps.size(), frames.rows()));
  }
  for (size_t t = 0; t < timestamps.size(); ++t) {
    if (!std::isfinite(timestamps[t])) {
      throw InvalidArgument(
          fmt::format("TimeSeries: timestamp of frame {} is not finite, expected seconds", t));
    }
    if (t > 0 && !(timestamps[t] > timestamps[t - 1])) {
      throw InvalidArgument(fmt::format(
          "TimeSeries: timestamp of frame {} is {} after {}, expected strictly increasing times", t,
          timestamps[t], timestamps[t - 1]));
    }
  }
  TimeSeries ts;
  ts.frames_ = std::move(frames);
  ts.channels_ = std::move(channels);
  ts.timestamps_ = std::move(timestamps);
  ts.start_time_ = ts.timestamps_.empty() ? 0.0 : ts.timestamps_.front();
  return ts;
}

double TimeSeries::start_time() const { return start_time_; }

double TimeSeries::end_time() const {
  const int64_t n = num_frames();
  if (rate_hz_) return start_time_ + static_cast<double>(n) / *rate_hz_;
  if (n <= 1) return start_time_;
  const double period = (timestamps_.back() - timestamps_.front()) / static_cast<double>(n - 1);
  return timestamps_.back() + period;
}

double TimeSeries::Time(int64_t t) const {
  if (t < 0 || t > num_frames()) {
    throw InvalidArgument(
        fmt::format("TimeSeries::Time: frame {} outside [0, {}]", t, num_frames()));
  }
  if (t == num_frames()) return end_time();
  if (rate_hz_) return start_time_ + static_cast<double>(t) / *rate_hz_;
  return timestamps_[static_cast<size_t>(t)];
}

int64_t TimeSeries::FrameAtOrAfter(double seconds) const {
  const int64_t n = num_frames();
  if (std::isnan(seconds)) return n;  // No time is >= NaN.
  if (rate_hz_) {
    // Smallest t with start + t/rate >= seconds, robust to rounding of t/rate.
    double raw = std::ceil((seconds - start_time_) * *rate_hz_ - 1e-9);
    int64_t t = raw <= 0 ? 0 : (raw >= static_cast<double>(n) ? n : static_cast<int64_t>(raw));
    while (t > 0 && Time(t - 1) >= seconds) --t;
    while (t < n && Time(t) < seconds) ++t;
    return t;
  }
  return std::lower_bound(timestamps_.begin(), timestamps_.end(), seconds) - timestamps_.begin();
}

std::optional<int64_t> TimeSeries::FindChannel(std::string_view name) const {
  for (size_t i = 0; i < channels_.size(); ++i) {
    if (channels_[i].name == name) return static_cast<int64_t>(i);
  }
  return std::nullopt;
}

int64_t TimeSeries::ChannelIndex(std::string_view name) const {
  if (auto i = FindChannel(name)) return *i;
  std::string known;
  for (const auto& c : channels_) known += (known.empty() ? "" : ", ") + c.name;
  throw InvalidArgument(fmt::format("no channel named \"{}\", expected one of: {}", name, known));
}

void TimeSeries::CheckRange(int64_t begin, int64_t end) const {
  if (begin < 0 || begin > end || end > num_frames()) {
    throw InvalidArgument(
        fmt::format("frame range [{}, {}) outside the series' [0, {})", begin, end, num_frames()));
  }
}

void TimeSeries::CheckChannels(std::span<const Eigen::Index> channels) const {
  for (auto c : channels) {
    if (c < 0 || c >= num_channels()) {
      throw InvalidArgument(fmt::format("channel index {} outside [0, {})", c, num_channels()));
    }
  }
}

TimeSeries TimeSeries::Slice(int64_t begin, int64_t end) const {
  CheckRange(begin, end);
  FrameMatrix part = frames_.middleRows(begin, end - begin);
  if (rate_hz_) return WithRate(std::move(part), channels_, *rate_hz_, Time(begin));
  return WithTimestamps(
      std::move(part), channels_,
      std::vector<double>(timestamps_.begin() + begin, timestamps_.begin() + end));
}

}  // namespace apprentice
