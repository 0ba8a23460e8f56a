// SPDX-License-Identifier: Apache-2.0
#include "window.h"

#include <cmath>

#include <fmt/format.h>

namespace apprentice::signal::internal {

void CheckModeAndCval(std::string_view what, EdgeMode mode, double cval, bool allow_interp) {
  if (mode == EdgeMode::kInterp && !allow_interp) {
    throw InvalidArgument(
        fmt::format("{} edge mode: \"interp\" is only for Savitzky-Golay, expected reflect, "
                    "nearest, mirror, constant or wrap",
                    what));
  }
  if (std::isinf(cval)) {
    throw InvalidArgument(
        fmt::format("{} cval: expected a finite number or NaN, found {}", what, cval));
  }
}

void CheckStreamable(std::string_view what, EdgeMode mode) {
  if (mode == EdgeMode::kWrap) {
    throw InvalidArgument(fmt::format(
        "streaming {}: edge mode \"wrap\" reads the end of a sequence before its start, so it "
        "cannot be streamed; expected reflect, nearest, mirror or constant",
        what));
  }
}

void CheckOddWindow(std::string_view what, int window) {
  if (window < 1 || window % 2 == 0) {
    throw InvalidArgument(
        fmt::format("{} window: expected an odd integer ≥ 1, found {}", what, window));
  }
}

void CheckNotAliased(std::string_view what, const Eigen::Ref<const FrameMatrix>& frames,
                     const FrameMatrix& out) {
  if (frames.size() == 0 || out.size() == 0) return;
  const double* in_begin = frames.data();
  const double* in_end = in_begin + frames.outerStride() * (frames.rows() - 1) + frames.cols();
  const double* out_begin = out.data();
  const double* out_end = out_begin + out.size();
  if (out_begin < in_end && in_begin < out_end) {
    throw InvalidArgument(fmt::format(
        "{}: expected an output buffer separate from the input, found one that overlaps it", what));
  }
}

void CheckChannels(std::string_view what, Eigen::Index channels) {
  if (channels < 0) {
    throw InvalidArgument(
        fmt::format("streaming {}: expected a channel count ≥ 0, found {}", what, channels));
  }
}

void CheckFrame(std::string_view what, std::span<const double> frame, Eigen::Index channels) {
  if (static_cast<Eigen::Index>(frame.size()) != channels) {
    throw InvalidArgument(fmt::format("streaming {}: expected a frame of {} values, found {}", what,
                                      channels, frame.size()));
  }
}

TimeSeries WithFrames(const TimeSeries& like, FrameMatrix frames) {
  return WithFrames(like, std::move(frames), like.channels());
}

TimeSeries WithFrames(const TimeSeries& like, FrameMatrix frames, std::vector<Channel> channels) {
  if (like.rate_hz()) {
    return TimeSeries::WithRate(std::move(frames), std::move(channels), *like.rate_hz(),
                                like.start_time());
  }
  return TimeSeries::WithTimestamps(std::move(frames), std::move(channels), like.timestamps());
}

// The loops run over taps outside and channels inside: each frame's channels
// are contiguous, so the inner loop vectorises, and every channel still sums
// its taps in index order. (Blocks of channels with the sums kept in local
// arrays measured slower: GCC then vectorises across the taps with gathers.)
void WeightedSum(const double* const* rows, const double* weights, Eigen::Index n,
                 Eigen::Index channels, NanPolicy nan, Eigen::Index center, double* out) {
  {
    const double w = weights[0];
    const double* x = rows[0];
    for (Eigen::Index c = 0; c < channels; ++c) out[c] = w * x[c];
  }
  for (Eigen::Index i = 1; i < n; ++i) {
    const double w = weights[i];
    const double* x = rows[i];
    for (Eigen::Index c = 0; c < channels; ++c) out[c] += w * x[c];
  }
  if (nan != NanPolicy::kIgnore) return;
  for (Eigen::Index c = 0; c < channels; ++c) {
    if (!std::isnan(out[c]) || std::isnan(rows[center][c])) continue;
    // Normalised convolution over the values that are present.
    double sum = 0.0, weight = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double x = rows[i][c];
      if (std::isnan(x)) continue;
      sum += weights[i] * x;
      weight += weights[i];
    }
    out[c] = sum / weight;
  }
}

void Mean(const double* const* rows, Eigen::Index n, Eigen::Index channels, NanPolicy nan,
          Eigen::Index center, double* out) {
  for (Eigen::Index c = 0; c < channels; ++c) out[c] = rows[0][c];
  for (Eigen::Index i = 1; i < n; ++i) {
    const double* x = rows[i];
    for (Eigen::Index c = 0; c < channels; ++c) out[c] += x[c];
  }
  const double length = static_cast<double>(n);
  for (Eigen::Index c = 0; c < channels; ++c) out[c] /= length;
  if (nan != NanPolicy::kIgnore) return;
  for (Eigen::Index c = 0; c < channels; ++c) {
    if (!std::isnan(out[c]) || std::isnan(rows[center][c])) continue;
    double sum = 0.0;
    Eigen::Index count = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double x = rows[i][c];
      if (std::isnan(x)) continue;
      sum += x;
      ++count;
    }
    out[c] = sum / static_cast<double>(count);
  }
}

}  // namespace apprentice::signal::internal
