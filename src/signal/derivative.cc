// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/derivative.h"

#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "window.h"

namespace apprentice::signal {
namespace {

using internal::FrameBuffer;

// The difference formulas of numpy.gradient (numpy/lib/function_base.py), written
// once and used by the batch and the streaming form alike.

// (x1 - x0) / h: the first and the last frame (edge_order=1).
void OneSided(const double* x0, const double* x1, double h, Eigen::Index d, double* out) {
  for (Eigen::Index c = 0; c < d; ++c) out[c] = (x1[c] - x0[c]) / h;
}

// Uniform spacing: (f[2:] - f[:-2]) / (2. * dx).
void CentralUniform(const double* x0, const double* x2, double h, Eigen::Index d, double* out) {
  const double two_h = 2. * h;
  for (Eigen::Index c = 0; c < d; ++c) out[c] = (x2[c] - x0[c]) / two_h;
}

// Unequal steps h1, h2: a*f[:-2] + b*f[1:-1] + c*f[2:] with numpy's a, b, c.
void CentralNonUniform(const double* x0, const double* x1, const double* x2, double h1, double h2,
                       Eigen::Index d, double* out) {
  const double a = -(h2) / (h1 * (h1 + h2));
  const double b = (h2 - h1) / (h1 * h2);
  const double c = h1 / (h2 * (h1 + h2));
  for (Eigen::Index k = 0; k < d; ++k) out[k] = a * x0[k] + b * x1[k] + c * x2[k];
}

void CheckSpacing(double spacing) {
  if (!(std::isfinite(spacing) && spacing > 0)) {
    throw InvalidArgument(fmt::format(
        "derivative spacing: expected a positive finite number of seconds, found {}", spacing));
  }
}

void CheckEnoughFrames(Eigen::Index frames) {
  if (frames == 1) {
    throw InvalidArgument(
        "derivative: expected at least 2 frames (a difference needs two), found 1");
  }
}

// One first-derivative pass, one frame at a time (latency 1). Times are kept
// with the frames so a second pass (acceleration) receives them too.
class GradientStage {
 public:
  GradientStage(Eigen::Index channels, std::optional<double> spacing)
      : channels_(channels), spacing_(spacing), frames_(static_cast<size_t>(3 * channels)) {}

  // Appends the completed output (with its time) to `out` / `out_times`.
  void Push(double time, const double* frame, FrameBuffer& out, double* out_times) {
    const Eigen::Index slot = count_ % 3;
    double* dst = frames_.data() + slot * channels_;
    for (Eigen::Index c = 0; c < channels_; ++c) dst[c] = frame[c];
    times_[static_cast<size_t>(slot)] = time;
    ++count_;
    if (count_ == 2) {
      out_times[out.rows()] = Time(0);
      OneSided(Frame(0), Frame(1), Step(0), channels_, out.Append());
    } else if (count_ >= 3) {
      const Eigen::Index j = count_ - 2;
      out_times[out.rows()] = Time(j);
      if (spacing_) {
        CentralUniform(Frame(j - 1), Frame(j + 1), *spacing_, channels_, out.Append());
      } else {
        CentralNonUniform(Frame(j - 1), Frame(j), Frame(j + 1), Step(j - 1), Step(j), channels_,
                          out.Append());
      }
    }
  }

  void Flush(FrameBuffer& out, double* out_times) {
    const Eigen::Index n = count_;
    Reset();  // the last frames stay readable in the ring
    CheckEnoughFrames(n);
    if (n < 2) return;
    out_times[out.rows()] = Time(n - 1);
    OneSided(Frame(n - 2), Frame(n - 1), Step(n - 2), channels_, out.Append());
  }

  void Reset() { count_ = 0; }
  Eigen::Index count() const { return count_; }
  double last_time() const { return Time(count_ - 1); }

 private:
  const double* Frame(Eigen::Index k) const { return frames_.data() + (k % 3) * channels_; }
  double Time(Eigen::Index k) const { return times_[static_cast<size_t>(k % 3)]; }
  // The step from frame k to frame k + 1.
  double Step(Eigen::Index k) const { return spacing_ ? *spacing_ : Time(k + 1) - Time(k); }

  Eigen::Index channels_;
  std::optional<double> spacing_;
  std::vector<double> frames_;
  std::array<double, 3> times_{};
  Eigen::Index count_ = 0;
};

void GradientImpl(const Eigen::Ref<const FrameMatrix>& x, std::span<const double> times,
                  std::optional<double> spacing, FrameMatrix& out) {
  const Eigen::Index n = x.rows(), d = x.cols();
  internal::CheckNotAliased("derivative", x, out);
  out.resize(n, d);
  if (n == 0) return;
  CheckEnoughFrames(n);
  auto row = [&](Eigen::Index t) { return x.row(t).data(); };
  auto step = [&](Eigen::Index t) {
    return spacing ? *spacing : times[static_cast<size_t>(t + 1)] - times[static_cast<size_t>(t)];
  };
  OneSided(row(0), row(1), step(0), d, out.row(0).data());
  for (Eigen::Index t = 1; t + 1 < n; ++t) {
    if (spacing) {
      CentralUniform(row(t - 1), row(t + 1), *spacing, d, out.row(t).data());
    } else {
      CentralNonUniform(row(t - 1), row(t), row(t + 1), step(t - 1), step(t), d, out.row(t).data());
    }
  }
  OneSided(row(n - 2), row(n - 1), step(n - 2), d, out.row(n - 1).data());
}

std::vector<Channel> Renamed(const std::vector<Channel>& channels, int order) {
  std::vector<Channel> out = channels;
  for (auto& c : out) {
    c.name += order == 1 ? "_velocity" : "_acceleration";
    if (!c.unit.empty()) c.unit += order == 1 ? "/s" : "/s^2";
  }
  return out;
}

TimeSeries Derivative(const TimeSeries& series, int order) {
  FrameMatrix out;
  if (series.rate_hz()) {
    const double spacing = 1.0 / *series.rate_hz();
    out = Gradient(series.frames(), spacing);
    if (order == 2) out = Gradient(out, spacing);
  } else {
    out = Gradient(series.frames(), series.timestamps());
    if (order == 2) out = Gradient(out, series.timestamps());
  }
  return internal::WithFrames(series, std::move(out), Renamed(series.channels(), order));
}

}  // namespace

void Gradient(const Eigen::Ref<const FrameMatrix>& frames, std::span<const double> times,
              FrameMatrix& out) {
  if (static_cast<Eigen::Index>(times.size()) != frames.rows()) {
    throw InvalidArgument(fmt::format("derivative: {} times for {} frames, expected one per frame",
                                      times.size(), frames.rows()));
  }
  for (size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]) || (i > 0 && !(times[i] > times[i - 1]))) {
      throw InvalidArgument(fmt::format(
          "derivative: time {} of frame {}, expected finite times that strictly increase", times[i],
          i));
    }
  }
  GradientImpl(frames, times, std::nullopt, out);
}

void Gradient(const Eigen::Ref<const FrameMatrix>& frames, double spacing, FrameMatrix& out) {
  CheckSpacing(spacing);
  GradientImpl(frames, {}, spacing, out);
}

FrameMatrix Gradient(const Eigen::Ref<const FrameMatrix>& frames, std::span<const double> times) {
  FrameMatrix out;
  Gradient(frames, times, out);
  return out;
}

FrameMatrix Gradient(const Eigen::Ref<const FrameMatrix>& frames, double spacing) {
  FrameMatrix out;
  Gradient(frames, spacing, out);
  return out;
}

TimeSeries Velocity(const TimeSeries& series) { return Derivative(series, 1); }
TimeSeries Acceleration(const TimeSeries& series) { return Derivative(series, 2); }

struct StreamingDerivative::Impl {
  Impl(Eigen::Index channels, const DerivativeOptions& o)
      : num_channels(channels), order(o.order), out(channels, 3), middle(channels, 3) {
    std::optional<double> spacing;
    if (o.rate_hz) spacing = 1.0 / *o.rate_hz;
    stages.reserve(2);
    for (int i = 0; i < o.order; ++i) stages.emplace_back(channels, spacing);
  }

  FrameBuffer& first_output() { return order == 1 ? out : middle; }
  void Clear() {
    out.Clear();
    middle.Clear();
  }

  Eigen::Index num_channels;
  int order;
  std::vector<GradientStage> stages;
  FrameBuffer out, middle;
  std::array<double, 3> out_times{}, middle_times{};
};

StreamingDerivative::StreamingDerivative(Eigen::Index num_channels,
                                         const DerivativeOptions& options) {
  if (options.order != 1 && options.order != 2) {
    throw InvalidArgument(fmt::format(
        "derivative order: expected 1 (velocity) or 2 (acceleration), found {}", options.order));
  }
  if (options.rate_hz && !(std::isfinite(*options.rate_hz) && *options.rate_hz > 0)) {
    throw InvalidArgument(fmt::format(
        "derivative rate: expected a positive finite rate in Hz, found {}", *options.rate_hz));
  }
  internal::CheckChannels("derivative", num_channels);
  impl_ = std::make_unique<Impl>(num_channels, options);
}

StreamingDerivative::~StreamingDerivative() = default;
StreamingDerivative::StreamingDerivative(StreamingDerivative&&) noexcept = default;
StreamingDerivative& StreamingDerivative::operator=(StreamingDerivative&&) noexcept = default;

ConstFramesView StreamingDerivative::Push(double time, std::span<const double> frame) {
  Impl& m = *impl_;
  internal::CheckFrame("derivative", frame, m.num_channels);
  GradientStage& first = m.stages[0];
  if (!std::isfinite(time) || (first.count() > 0 && !(time > first.last_time()))) {
    throw InvalidArgument(
        first.count() > 0
            ? fmt::format("streaming derivative: expected a finite time after {}, found {}",
                          first.last_time(), time)
            : fmt::format("streaming derivative: expected a finite time, found {}", time));
  }
  m.Clear();
  double* first_times = m.order == 1 ? m.out_times.data() : m.middle_times.data();
  first.Push(time, frame.data(), m.first_output(), first_times);
  if (m.order == 2) {
    for (Eigen::Index r = 0; r < m.middle.rows(); ++r) {
      m.stages[1].Push(m.middle_times[static_cast<size_t>(r)], m.middle.Row(r), m.out,
                       m.out_times.data());
    }
  }
  return m.out.View();
}

ConstFramesView StreamingDerivative::Flush() {
  Impl& m = *impl_;
  m.Clear();
  double* first_times = m.order == 1 ? m.out_times.data() : m.middle_times.data();
  try {
    m.stages[0].Flush(m.first_output(), first_times);
  } catch (...) {
    Reset();
    throw;
  }
  if (m.order == 2) {
    for (Eigen::Index r = 0; r < m.middle.rows(); ++r) {
      m.stages[1].Push(m.middle_times[static_cast<size_t>(r)], m.middle.Row(r), m.out,
                       m.out_times.data());
    }
    m.stages[1].Flush(m.out, m.out_times.data());
  }
  return m.out.View();
}

void StreamingDerivative::Reset() {
  for (auto& s : impl_->stages) s.Reset();
  impl_->Clear();
}

Eigen::Index StreamingDerivative::latency() const { return impl_->order; }
Eigen::Index StreamingDerivative::num_channels() const { return impl_->num_channels; }

}  // namespace apprentice::signal
