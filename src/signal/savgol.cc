// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/savgol.h"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/QR>

#include "linear.h"

namespace apprentice::signal {
namespace {

// E (window x window): row p holds the weights over the window's frames that
// give the deriv-th derivative, at window position p, of the least-squares
// polynomial of degree polyorder (Savitzky & Golay 1964). Row window/2 is the
// filter itself; the other rows are scipy's mode='interp' edges
// (scipy.signal._savitzky_golay._fit_edge). Positions are scaled to
// u = (i - r) / r  in  [-1, 1], which keeps the Vandermonde matrix well
// conditioned (a plain 0 ... window - 1 basis loses digits for long windows).
Eigen::MatrixXd EvaluationWeights(const SavgolOptions& o) {
  const Eigen::Index w = o.window, r = w / 2, p = o.polyorder, d = o.deriv;
  const double s = r > 0 ? static_cast<double>(r) : 1.0;
  Eigen::MatrixXd v(w, p + 1);
  for (Eigen::Index i = 0; i < w; ++i) {
    const double u = static_cast<double>(i - r) / s;
    double power = 1.0;
    for (Eigen::Index k = 0; k <= p; ++k, power *= u) v(i, k) = power;
  }
  // Least-squares fit: polynomial coefficients = pinv(V)*x.
  const Eigen::MatrixXd fit = v.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(w, w));
  // d-th derivative of u^k at u_t, in units of the frame spacing delta.
  const double unit = std::pow(s * o.delta, static_cast<double>(d));
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(w, p + 1);
  for (Eigen::Index t = 0; t < w; ++t) {
    const double u = static_cast<double>(t - r) / s;
    for (Eigen::Index k = d; k <= p; ++k) {
      double factor = 1.0;  // k! / (k - d)!
      for (Eigen::Index j = k - d + 1; j <= k; ++j) factor *= static_cast<double>(j);
      g(t, k) = factor * std::pow(u, static_cast<double>(k - d)) / unit;
    }
  }
  return g * fit;
}

internal::LinearCore MakeCore(Eigen::Index channels, const SavgolOptions& o) {
  const Eigen::MatrixXd e = EvaluationWeights(o);
  const Eigen::Index w = o.window, r = w / 2;
  std::vector<double> center(static_cast<size_t>(w));
  for (Eigen::Index i = 0; i < w; ++i) center[static_cast<size_t>(i)] = e(r, i);
  internal::LinearCore core(channels, internal::LinearCore::Kind::kWeighted, std::move(center),
                            o.mode == EdgeMode::kInterp ? EdgeMode::kConstant : o.mode, o.cval,
                            NanPolicy::kPropagate);
  if (o.mode == EdgeMode::kInterp) {
    std::vector<double> edge(static_cast<size_t>(w * w));
    for (Eigen::Index t = 0; t < w; ++t) {
      for (Eigen::Index i = 0; i < w; ++i) edge[static_cast<size_t>(t * w + i)] = e(t, i);
    }
    core.SetInterp(std::move(edge));
  }
  return core;
}

}  // namespace

void Validate(const SavgolOptions& options) {
  internal::CheckOddWindow("Savitzky-Golay", options.window);
  if (options.polyorder < 0 || options.polyorder >= options.window) {
    throw InvalidArgument(fmt::format(
        "Savitzky-Golay polyorder: expected an integer in [0, {}] (less than the window {}), "
        "found {}",
        options.window - 1, options.window, options.polyorder));
  }
  if (options.deriv < 0 || options.deriv > options.polyorder) {
    throw InvalidArgument(fmt::format(
        "Savitzky-Golay deriv: expected an integer in [0, {}] (at most the polyorder), found {}",
        options.polyorder, options.deriv));
  }
  if (!(std::isfinite(options.delta) && options.delta > 0)) {
    throw InvalidArgument(fmt::format(
        "Savitzky-Golay delta: expected a positive finite spacing, found {}", options.delta));
  }
  internal::CheckModeAndCval("Savitzky-Golay", options.mode, options.cval, true);
}

Eigen::VectorXd SavgolCoefficients(const SavgolOptions& options) {
  Validate(options);
  return EvaluationWeights(options).row(options.window / 2).transpose();
}

FrameMatrix SavgolFilter(const Eigen::Ref<const FrameMatrix>& frames,
                         const SavgolOptions& options) {
  Validate(options);
  auto core = MakeCore(frames.cols(), options);
  return internal::RunBatch(core, frames);
}

void SavgolFilter(const Eigen::Ref<const FrameMatrix>& frames, const SavgolOptions& options,
                  FrameMatrix& out) {
  Validate(options);
  internal::CheckNotAliased("savgol filter", frames, out);
  auto core = MakeCore(frames.cols(), options);
  internal::RunBatchInto(core, frames, out);
}

TimeSeries SavgolFilter(const TimeSeries& series, const SavgolOptions& options) {
  return internal::WithFrames(series, SavgolFilter(series.frames(), options));
}

struct StreamingSavgol::Impl : internal::LinearStream {
  using LinearStream::LinearStream;
};

StreamingSavgol::StreamingSavgol(Eigen::Index num_channels, const SavgolOptions& options) {
  Validate(options);
  internal::CheckStreamable("Savitzky-Golay", options.mode);
  internal::CheckChannels("Savitzky-Golay", num_channels);
  impl_ = std::make_unique<Impl>("Savitzky-Golay", num_channels, MakeCore(num_channels, options));
}

StreamingSavgol::~StreamingSavgol() = default;
StreamingSavgol::StreamingSavgol(StreamingSavgol&&) noexcept = default;
StreamingSavgol& StreamingSavgol::operator=(StreamingSavgol&&) noexcept = default;

ConstFramesView StreamingSavgol::Push(std::span<const double> frame) { return impl_->Push(frame); }
ConstFramesView StreamingSavgol::Flush() { return impl_->Flush(); }
void StreamingSavgol::Reset() { impl_->Reset(); }
Eigen::Index StreamingSavgol::latency() const { return impl_->latency(); }
Eigen::Index StreamingSavgol::num_channels() const { return impl_->channels(); }

}  // namespace apprentice::signal
