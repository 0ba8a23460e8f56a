// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/moving_average.h"

#include "linear.h"

namespace apprentice::signal {
namespace {

internal::LinearCore MakeCore(Eigen::Index channels, const MovingAverageOptions& o) {
  // The weights only set the window length; kMean sums and divides by it.
  return internal::LinearCore(channels, internal::LinearCore::Kind::kMean,
                              std::vector<double>(static_cast<size_t>(o.window), 1.0), o.mode,
                              o.cval, o.nan);
}

}  // namespace

void Validate(const MovingAverageOptions& options) {
  internal::CheckOddWindow("moving average", options.window);
  internal::CheckModeAndCval("moving average", options.mode, options.cval, false);
}

FrameMatrix MovingAverageFilter(const Eigen::Ref<const FrameMatrix>& frames,
                                const MovingAverageOptions& options) {
  Validate(options);
  auto core = MakeCore(frames.cols(), options);
  return internal::RunBatch(core, frames);
}

void MovingAverageFilter(const Eigen::Ref<const FrameMatrix>& frames,
                         const MovingAverageOptions& options, FrameMatrix& out) {
  Validate(options);
  internal::CheckNotAliased("moving average", frames, out);
  auto core = MakeCore(frames.cols(), options);
  internal::RunBatchInto(core, frames, out);
}

TimeSeries MovingAverageFilter(const TimeSeries& series, const MovingAverageOptions& options) {
  return internal::WithFrames(series, MovingAverageFilter(series.frames(), options));
}

struct StreamingMovingAverage::Impl : internal::LinearStream {
  using LinearStream::LinearStream;
};

StreamingMovingAverage::StreamingMovingAverage(Eigen::Index num_channels,
                                               const MovingAverageOptions& options) {
  Validate(options);
  internal::CheckStreamable("moving average", options.mode);
  internal::CheckChannels("moving average", num_channels);
  impl_ = std::make_unique<Impl>("moving average", num_channels, MakeCore(num_channels, options));
}

StreamingMovingAverage::~StreamingMovingAverage() = default;
StreamingMovingAverage::StreamingMovingAverage(StreamingMovingAverage&&) noexcept = default;
StreamingMovingAverage& StreamingMovingAverage::operator=(StreamingMovingAverage&&) noexcept =
    default;

ConstFramesView StreamingMovingAverage::Push(std::span<const double> frame) {
  return impl_->Push(frame);
}
ConstFramesView StreamingMovingAverage::Flush() { return impl_->Flush(); }
void StreamingMovingAverage::Reset() { impl_->Reset(); }
Eigen::Index StreamingMovingAverage::latency() const { return impl_->latency(); }
Eigen::Index StreamingMovingAverage::num_channels() const { return impl_->channels(); }

}  // namespace apprentice::signal
