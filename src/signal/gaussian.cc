// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/gaussian.h"

#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include "linear.h"

namespace apprentice::signal {
namespace {

internal::LinearCore MakeCore(Eigen::Index channels, const GaussianOptions& o) {
  return internal::LinearCore(channels, internal::LinearCore::Kind::kWeighted, GaussianWeights(o),
                              o.mode, o.cval, o.nan);
}

}  // namespace

void Validate(const GaussianOptions& options) {
  if (!(std::isfinite(options.sigma) && options.sigma > 0)) {
    throw InvalidArgument(fmt::format(
        "Gaussian sigma: expected a positive finite number of frames, found {}", options.sigma));
  }
  if (!(std::isfinite(options.truncate) && options.truncate > 0)) {
    throw InvalidArgument(fmt::format(
        "Gaussian truncate: expected a positive finite number, found {}", options.truncate));
  }
  if (options.radius && *options.radius < 0) {
    throw InvalidArgument(
        fmt::format("Gaussian radius: expected an integer ≥ 0, found {}", *options.radius));
  }
  // A radius that does not fit an int (sigma*truncate >= 2^31) is a mistake, not a filter.
  if (!options.radius && !(options.truncate * options.sigma + 0.5 < 2147483647.0)) {
    throw InvalidArgument(
        fmt::format("Gaussian sigma × truncate: expected less than 2^31 frames, found {}",
                    options.truncate * options.sigma));
  }
  internal::CheckModeAndCval("Gaussian", options.mode, options.cval, false);
}

int GaussianRadius(const GaussianOptions& options) {
  Validate(options);
  // scipy.ndimage.gaussian_filter1d: lw = int(truncate * sd + 0.5).
  return options.radius ? *options.radius
                        : static_cast<int>(options.truncate * options.sigma + 0.5);
}

std::vector<double> GaussianWeights(const GaussianOptions& options) {
  const int radius = GaussianRadius(options);
  // scipy.ndimage._filters._gaussian_kernel1d: exp(-0.5 / sigma^2 * x^2), normalised.
  std::vector<double> w(static_cast<size_t>(2 * static_cast<int64_t>(radius) + 1));
  const double sigma2 = options.sigma * options.sigma;
  double sum = 0.0;
  for (int j = -radius; j <= radius; ++j) {
    const double x = static_cast<double>(j);
    const double phi = std::exp(-0.5 / sigma2 * x * x);
    w[static_cast<size_t>(j + radius)] = phi;
    sum += phi;
  }
  for (double& v : w) v /= sum;
  return w;
}

FrameMatrix GaussianFilter(const Eigen::Ref<const FrameMatrix>& frames,
                           const GaussianOptions& options) {
  Validate(options);
  auto core = MakeCore(frames.cols(), options);
  return internal::RunBatch(core, frames);
}

void GaussianFilter(const Eigen::Ref<const FrameMatrix>& frames, const GaussianOptions& options,
                    FrameMatrix& out) {
  Validate(options);
  internal::CheckNotAliased("gaussian filter", frames, out);
  auto core = MakeCore(frames.cols(), options);
  internal::RunBatchInto(core, frames, out);
}

TimeSeries GaussianFilter(const TimeSeries& series, const GaussianOptions& options) {
  return internal::WithFrames(series, GaussianFilter(series.frames(), options));
}

struct StreamingGaussian::Impl : internal::LinearStream {
  using LinearStream::LinearStream;
};

StreamingGaussian::StreamingGaussian(Eigen::Index num_channels, const GaussianOptions& options) {
  Validate(options);
  internal::CheckStreamable("Gaussian", options.mode);
  internal::CheckChannels("Gaussian", num_channels);
  impl_ = std::make_unique<Impl>("Gaussian", num_channels, MakeCore(num_channels, options));
}

StreamingGaussian::~StreamingGaussian() = default;
StreamingGaussian::StreamingGaussian(StreamingGaussian&&) noexcept = default;
StreamingGaussian& StreamingGaussian::operator=(StreamingGaussian&&) noexcept = default;

ConstFramesView StreamingGaussian::Push(std::span<const double> frame) {
  return impl_->Push(frame);
}
ConstFramesView StreamingGaussian::Flush() { return impl_->Flush(); }
void StreamingGaussian::Reset() { impl_->Reset(); }
Eigen::Index StreamingGaussian::latency() const { return impl_->latency(); }
Eigen::Index StreamingGaussian::num_channels() const { return impl_->channels(); }

}  // namespace apprentice::signal
