// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/resample.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/signal/spline.h"

namespace apprentice::signal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// More output frames than this is a wrong rate, not a resampling.
constexpr double kMaxOutputFrames = 2147483647.0;

// numpy.interp's arithmetic (numpy/core/src/multiarray/compiled_base.c,
// arr_interp) for ta < u < tb: slope*(u - ta) + ya, retried from the other
// end when that is NaN (an infinite neighbour), and ya when both ends are
// equal. A NaN neighbour gives NaN.
double Lerp(double ta, double ya, double tb, double yb, double u) {
  const double slope = (yb - ya) / (tb - ta);
  double r = slope * (u - ta) + ya;
  if (std::isnan(r)) {
    r = slope * (u - tb) + yb;
    if (std::isnan(r) && ya == yb) r = ya;
  }
  return r;
}

// The same with the position given as a fraction f  in  (0, 1) of a unit step.
double LerpFraction(double ya, double yb, double f) {
  const double slope = yb - ya;
  double r = slope * f + ya;
  if (std::isnan(r)) {
    r = slope * (f - 1.0) + yb;
    if (std::isnan(r) && ya == yb) r = ya;
  }
  return r;
}

// One output frame at u from the input frames a (at ta) and b (at tb),
// ta < u <= tb (u = tb copies b: numpy.interp returns fp[j] at x = xp[j]).
void Interpolate(Interpolation method, double ta, const double* a, double tb, const double* b,
                 double u, Eigen::Index channels, double* out) {
  if (u == tb) {
    std::copy(b, b + channels, out);
    return;
  }
  switch (method) {
    case Interpolation::kLinear:
      for (Eigen::Index c = 0; c < channels; ++c) out[c] = Lerp(ta, a[c], tb, b[c], u);
      return;
    case Interpolation::kNearest: {
      // scipy interp1d kind="nearest": the midpoint goes to the earlier frame.
      const double* src = u <= (ta + tb) / 2 ? a : b;
      std::copy(src, src + channels, out);
      return;
    }
    case Interpolation::kPrevious:
      std::copy(a, a + channels, out);
      return;
    case Interpolation::kCubic:  // Never streamed: ResampleCubic.
      APPRENTICE_DEMAND(false);
      return;
  }
}

void CheckFrame(const char* what, std::span<const double> frame, Eigen::Index channels) {
  if (static_cast<Eigen::Index>(frame.size()) != channels) {
    throw InvalidArgument(
        fmt::format("{}: expected a frame of {} channels, found {}", what, channels, frame.size()));
  }
}

void CheckTime(const char* what, bool started, double previous, double time) {
  if (!std::isfinite(time)) {
    throw InvalidArgument(fmt::format("{}: expected a finite time, found {}", what, time));
  }
  if (started && !(time > previous)) {
    throw InvalidArgument(fmt::format("{}: expected a time greater than the previous {}, found {}",
                                      what, previous, time));
  }
}

void CheckChannelCount(const char* what, Eigen::Index channels) {
  if (channels < 1) {
    throw InvalidArgument(fmt::format("{}: expected at least 1 channel, found {}", what, channels));
  }
}

void CheckNotEmpty(const char* what, const TimeSeries& series) {
  if (series.num_frames() == 0) {
    throw InvalidArgument(fmt::format("{}: expected at least 1 frame, found 0", what));
  }
  CheckChannelCount(what, series.num_channels());
}

// Output rows plus their times, growing geometrically (amortised, and no
// allocation once the largest burst has been seen).
class OutputBuffer {
 public:
  explicit OutputBuffer(Eigen::Index channels) : channels_(channels) { Grow(4); }

  void Clear() { rows_ = 0; }
  double* Append(double time) {
    if (rows_ == static_cast<Eigen::Index>(times_.size())) Grow(2 * rows_);
    times_[static_cast<size_t>(rows_)] = time;
    return values_.data() + static_cast<size_t>(rows_++ * channels_);
  }
  ConstFramesView View() const { return ConstFramesView(values_.data(), rows_, channels_); }
  std::span<const double> times() const {
    return std::span<const double>(times_.data(), static_cast<size_t>(rows_));
  }

 private:
  void Grow(Eigen::Index rows) {
    times_.resize(static_cast<size_t>(rows));
    values_.resize(static_cast<size_t>(rows * channels_));
  }

  Eigen::Index channels_;
  Eigen::Index rows_ = 0;
  std::vector<double> times_;
  std::vector<double> values_;
};

// A series with the frames and channels given, at `rate` from `start`.
TimeSeries RateSeries(std::vector<double>&& values, Eigen::Index channels, const TimeSeries& like,
                      double rate, double start) {
  const auto rows = static_cast<Eigen::Index>(values.size()) / channels;
  FrameMatrix frames = ConstFramesView(values.data(), rows, channels);
  return TimeSeries::WithRate(std::move(frames), like.channels(), rate, start);
}

}  // namespace

// ---------------------------------------------------------------------------
// Resampling to a rate

std::string_view ToString(Interpolation method) {
  switch (method) {
    case Interpolation::kLinear:
      return "linear";
    case Interpolation::kNearest:
      return "nearest";
    case Interpolation::kPrevious:
      return "previous";
    case Interpolation::kCubic:
      return "cubic";
  }
  return "?";
}

Interpolation ParseInterpolation(std::string_view name) {
  for (auto m : {Interpolation::kLinear, Interpolation::kNearest, Interpolation::kPrevious,
                 Interpolation::kCubic}) {
    if (name == ToString(m)) return m;
  }
  throw InvalidArgument(fmt::format(
      "interpolation: expected \"linear\", \"nearest\", \"previous\" or \"cubic\", found "
      "\"{}\"",
      name));
}

void Validate(const ResampleOptions& options) {
  if (!(std::isfinite(options.rate_hz) && options.rate_hz > 0)) {
    throw InvalidArgument(fmt::format(
        "resample rate_hz: expected a positive finite rate in Hz, found {}", options.rate_hz));
  }
}

namespace {

// The resampling recursion shared by ResampleToRate and StreamingResampler,
// so both run the same arithmetic: each pushed frame emits the grid times
// u_k = t_0 + k / rate in (previous time, time].
class ResampleCore {
 public:
  ResampleCore(const ResampleOptions& o, Eigen::Index num_channels)
      : options(o), channels(num_channels), previous(static_cast<size_t>(num_channels)) {}

  double GridTime(Eigen::Index k) const { return start + static_cast<double>(k) / options.rate_hz; }

  // Emits through `append(time) -> double*` the output frames that `frame` completes.
  template <class Append>
  void Push(double time, const double* frame, Append&& append) {
    CheckTime("StreamingResampler", started, previous_time, time);
    if (!started) {
      started = true;
      start = time;
      std::copy(frame, frame + channels, append(time));  // u_0 = t_0: frame 0 itself.
      emitted = 1;
    } else {
      for (double u = GridTime(emitted); u <= time; u = GridTime(++emitted)) {
        Interpolate(options.method, previous_time, previous.data(), time, frame, u, channels,
                    append(u));
      }
    }
    std::copy(frame, frame + channels, previous.begin());
    previous_time = time;
  }

  void Reset() {
    started = false;
    emitted = 0;
  }

  ResampleOptions options;
  Eigen::Index channels;
  bool started = false;
  double start = 0.0;
  double previous_time = 0.0;
  Eigen::Index emitted = 0;
  std::vector<double> previous;
};

}  // namespace

namespace {

// The frames' times (the knots of a spline over a series).
std::vector<double> Times(const TimeSeries& series) {
  std::vector<double> t(static_cast<size_t>(series.num_frames()));
  for (int64_t i = 0; i < series.num_frames(); ++i) t[static_cast<size_t>(i)] = series.Time(i);
  return t;
}

// Fills row k of `out` with the not-a-knot spline through the series' frames
// at time(k), a time in [t_0, t_{T-1}]. A single frame is copied (the only
// grid time is its own).
template <class TimeOf>
void CubicThrough(const TimeSeries& series, TimeOf&& time, FrameMatrix& out) {
  if (series.num_frames() == 1) {
    out = series.frames().topRows(1);
    return;
  }
  const CubicSpline spline(Times(series), series.frames(), SplineBoundary::kNotAKnot);
  std::vector<double> u(static_cast<size_t>(out.rows()));
  for (Eigen::Index k = 0; k < out.rows(); ++k) u[static_cast<size_t>(k)] = time(k);
  out = spline.Evaluate(u);
}

}  // namespace

struct StreamingResampler::Impl {
  Impl(const ResampleOptions& o, Eigen::Index channels) : core(o, channels), out(channels) {}
  ResampleCore core;
  OutputBuffer out;
};

TimeSeries ResampleToRate(const TimeSeries& series, const ResampleOptions& options) {
  Validate(options);
  CheckNotEmpty("ResampleToRate", series);
  const double t0 = series.Time(0), last = series.Time(series.num_frames() - 1);
  const double expected = (last - t0) * options.rate_hz + 1;
  if (!(expected < kMaxOutputFrames)) {
    throw InvalidArgument(fmt::format(
        "ResampleToRate: expected at most 2^31 output frames, found {:.4g} ({} s at {} Hz)",
        expected, last - t0, options.rate_hz));
  }
  const Eigen::Index channels = series.num_channels();
  // The number of grid times u_k = t0 + k / rate <= last, with the grid's own
  // arithmetic (the estimate is corrected for rounding), so the output is
  // written in place.
  auto grid = [&](int64_t k) { return t0 + static_cast<double>(k) / options.rate_hz; };
  int64_t k_last = static_cast<int64_t>(std::floor((last - t0) * options.rate_hz));
  while (grid(k_last + 1) <= last) ++k_last;
  while (k_last > 0 && grid(k_last) > last) --k_last;
  FrameMatrix out(k_last + 1, channels);
  Eigen::Index row = 0;
  auto append = [&](double) {
    APPRENTICE_DEMAND(row < out.rows());
    return out.row(row++).data();
  };
  if (options.method == Interpolation::kCubic) {
    CubicThrough(
        series, [&](int64_t k) { return grid(k); }, out);
    return TimeSeries::WithRate(std::move(out), series.channels(), options.rate_hz, t0);
  }
  ResampleCore core(options, channels);
  for (int64_t t = 0; t < series.num_frames(); ++t) {
    core.Push(series.Time(t), series.frames().row(t).data(), append);
  }
  APPRENTICE_DEMAND(row == out.rows());
  return TimeSeries::WithRate(std::move(out), series.channels(), options.rate_hz, t0);
}

StreamingResampler::StreamingResampler(const ResampleOptions& options, Eigen::Index num_channels) {
  Validate(options);
  if (options.method == Interpolation::kCubic) {
    throw InvalidArgument(
        "StreamingResampler: method \"cubic\" has no streaming form (each piece of the spline "
        "depends on the whole series); use ResampleToRate, or \"linear\" in a stream");
  }
  CheckChannelCount("StreamingResampler", num_channels);
  impl_ = std::make_unique<Impl>(options, num_channels);
}

StreamingResampler::~StreamingResampler() = default;
StreamingResampler::StreamingResampler(StreamingResampler&&) noexcept = default;
StreamingResampler& StreamingResampler::operator=(StreamingResampler&&) noexcept = default;

ConstFramesView StreamingResampler::Push(double time, std::span<const double> frame) {
  CheckFrame("StreamingResampler", frame, impl_->core.channels);
  impl_->out.Clear();
  impl_->core.Push(time, frame.data(), [this](double u) { return impl_->out.Append(u); });
  return impl_->out.View();
}

ConstFramesView StreamingResampler::Finish() {
  impl_->out.Clear();
  impl_->core.Reset();
  return impl_->out.View();
}

void StreamingResampler::Reset() {
  impl_->out.Clear();
  impl_->core.Reset();
}

std::span<const double> StreamingResampler::times() const { return impl_->out.times(); }
Eigen::Index StreamingResampler::num_emitted() const { return impl_->core.emitted; }
Eigen::Index StreamingResampler::num_channels() const { return impl_->core.channels; }

// ---------------------------------------------------------------------------
// Time normalisation

namespace {

void CheckNormalizeLength(Eigen::Index n, Eigen::Index num_frames, Interpolation method) {
  if (n < 2) {
    throw InvalidArgument(
        fmt::format("NormalizeLength: expected a sequence of at least 2 frames, found {}", n));
  }
  if (num_frames < 2) {
    throw InvalidArgument(
        fmt::format("NormalizeLength: expected at least 2 output frames, found {}", num_frames));
  }
  if (method != Interpolation::kLinear && method != Interpolation::kCubic) {
    throw InvalidArgument(
        fmt::format("NormalizeLength: expected the method \"linear\" or \"cubic\", found \"{}\"",
                    ToString(method)));
  }
}

}  // namespace

FrameMatrix NormalizeLength(const Eigen::Ref<const FrameMatrix>& frames, Eigen::Index num_frames,
                            Interpolation method) {
  const Eigen::Index n = frames.rows();
  CheckNormalizeLength(n, num_frames, method);
  std::optional<CubicSpline> spline;
  if (method == Interpolation::kCubic) {
    std::vector<double> knots(static_cast<size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) knots[static_cast<size_t>(i)] = static_cast<double>(i);
    spline.emplace(std::move(knots), frames, SplineBoundary::kNotAKnot);
  }
  // seed 002 section 3: s_j = j*(T - 1)/(N - 1) as an integer part and an exact
  // remainder, so s_j on an input frame copies it.
  const int64_t span = n - 1, div = num_frames - 1;
  FrameMatrix out(num_frames, frames.cols());
  for (Eigen::Index j = 0; j < num_frames; ++j) {
    const int64_t num = static_cast<int64_t>(j) * span;
    const Eigen::Index i = num / div;
    const int64_t rem = num % div;
    if (rem == 0) {
      out.row(j) = frames.row(i);
      continue;
    }
    const double f = static_cast<double>(rem) / static_cast<double>(div);
    if (spline) {
      spline->EvaluatePiece(i, f, 0, out.row(j).data());
      continue;
    }
    for (Eigen::Index c = 0; c < frames.cols(); ++c) {
      out(j, c) = LerpFraction(frames(i, c), frames(i + 1, c), f);
    }
  }
  if (spline) {
    // The copied frames too: a channel with a non-finite value is NaN throughout.
    for (Eigen::Index c = 0; c < frames.cols(); ++c) {
      if (!frames.col(c).allFinite()) out.col(c).setConstant(kNaN);
    }
  }
  return out;
}

TimeSeries NormalizeLength(const TimeSeries& series, Eigen::Index num_frames,
                           Interpolation method) {
  const int64_t n = series.num_frames();
  CheckNormalizeLength(n, num_frames, method);
  const double t0 = series.Time(0), last = series.Time(n - 1), duration = last - t0;
  // numpy.linspace(t0, last, N): t0 + j*step, the last point exactly `last`.
  const double step = duration / static_cast<double>(num_frames - 1);
  auto time = [&](Eigen::Index j) {
    return j == num_frames - 1 ? last : t0 + static_cast<double>(j) * step;
  };
  const FrameMatrix& x = series.frames();
  const Eigen::Index channels = x.cols();
  FrameMatrix out(num_frames, channels);
  if (method == Interpolation::kCubic) {
    CubicThrough(series, time, out);
    return TimeSeries::WithRate(std::move(out), series.channels(),
                                static_cast<double>(num_frames - 1) / duration, t0);
  }
  int64_t i = 0;  // The interval [t_i, t_{i+1}) holding u, or i = T - 1 at the end.
  for (Eigen::Index j = 0; j < num_frames; ++j) {
    const double u = time(j);
    while (i < n - 1 && series.Time(i + 1) <= u) ++i;
    if (u == series.Time(i) || i == n - 1) {
      out.row(j) = x.row(i);
      continue;
    }
    const double ta = series.Time(i), tb = series.Time(i + 1);
    for (Eigen::Index c = 0; c < channels; ++c) out(j, c) = Lerp(ta, x(i, c), tb, x(i + 1, c), u);
  }
  return TimeSeries::WithRate(std::move(out), series.channels(),
                              static_cast<double>(num_frames - 1) / duration, t0);
}

// ---------------------------------------------------------------------------
// Downsampling

std::string_view ToString(DownsampleMethod method) {
  switch (method) {
    case DownsampleMethod::kPick:
      return "pick";
    case DownsampleMethod::kMean:
      return "mean";
  }
  return "?";
}

DownsampleMethod ParseDownsampleMethod(std::string_view name) {
  for (auto m : {DownsampleMethod::kPick, DownsampleMethod::kMean}) {
    if (name == ToString(m)) return m;
  }
  throw InvalidArgument(
      fmt::format("downsample method: expected \"pick\" or \"mean\", found \"{}\"", name));
}

void Validate(const DownsampleOptions& options) {
  const bool has_factor = options.factor != 0, has_rate = options.rate_hz != 0;
  if (has_factor == has_rate) {
    throw InvalidArgument(fmt::format(
        "downsample: expected exactly one of factor and rate_hz, found {}",
        has_factor ? fmt::format("both (factor {}, rate_hz {})", options.factor, options.rate_hz)
                   : std::string("neither")));
  }
  if (has_factor && options.factor < 1) {
    throw InvalidArgument(
        fmt::format("downsample factor: expected an integer ≥ 1, found {}", options.factor));
  }
  if (has_rate && !(std::isfinite(options.rate_hz) && options.rate_hz > 0)) {
    throw InvalidArgument(fmt::format(
        "downsample rate_hz: expected a positive finite rate in Hz, found {}", options.rate_hz));
  }
}

namespace {

// The downsampling recursion shared by Downsample and StreamingDownsampler.
class DownsampleCore {
 public:
  DownsampleCore(const DownsampleOptions& o, Eigen::Index num_channels)
      : options(o),
        channels(num_channels),
        sum(static_cast<size_t>(num_channels)),
        count(static_cast<size_t>(num_channels)) {}

  bool by_rate() const { return options.factor == 0; }
  bool mean() const { return options.method == DownsampleMethod::kMean; }
  double GridTime(Eigen::Index k) const { return start + static_cast<double>(k) / options.rate_hz; }
  // Frame time t is "at or after" u_k, tolerating rounding of the two times.
  bool AtOrAfter(double t, Eigen::Index k) const {
    return t >= GridTime(k) - 1e-9 / options.rate_hz;
  }

  void OpenBlock(double time, const double* frame) {
    block_time = time;
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0.0);
    Accumulate(frame);
  }
  void Accumulate(const double* frame) {
    for (Eigen::Index c = 0; c < channels; ++c) {
      if (!std::isnan(frame[c])) {
        sum[static_cast<size_t>(c)] += frame[c];
        count[static_cast<size_t>(c)] += 1;
      }
    }
  }
  template <class Append>
  void CloseBlock(Append&& append) {
    double* row = append(block_time);
    for (Eigen::Index c = 0; c < channels; ++c) {
      const auto i = static_cast<size_t>(c);
      row[c] = count[i] > 0 ? sum[i] / count[i] : kNaN;  // No value in the block: missing.
    }
    ++emitted;
    open = false;
  }

  template <class Append>
  void Push(double time, const double* frame, Append&& append) {
    CheckTime("StreamingDownsampler", started, previous_time, time);
    if (!started) {
      started = true;
      start = time;
    }
    previous_time = time;
    const Eigen::Index i = pushed++;
    if (!by_rate()) {
      // Blocks [k*f, (k + 1)*f) by index.
      const Eigen::Index f = options.factor;
      if (!mean()) {
        if (i % f == 0) {
          std::copy(frame, frame + channels, append(time));
          ++emitted;
        }
        return;
      }
      if (i % f == 0) {
        OpenBlock(time, frame);
        open = true;
      } else {
        Accumulate(frame);
      }
      if (i % f == f - 1) CloseBlock(append);
      return;
    }
    // By rate: this frame belongs to the last block k with u_k at or before it.
    if (!mean()) {
      // Every u_k not yet served that this frame is at or after picks it.
      while (AtOrAfter(time, emitted)) {
        std::copy(frame, frame + channels, append(GridTime(emitted)));
        ++emitted;
      }
      return;
    }
    if (!open) {  // The first frame opens block 0 (u_0 = t_0).
      block = 0;
      OpenBlock(GridTime(0), frame);
      open = true;
      return;
    }
    if (!AtOrAfter(time, block + 1)) {
      Accumulate(frame);
      return;
    }
    CloseBlock(append);
    // Blocks that no frame fell in (a gap in the timestamps) are missing.
    for (++block; AtOrAfter(time, block + 1); ++block) {
      block_time = GridTime(block);
      std::fill(count.begin(), count.end(), 0.0);
      CloseBlock(append);
    }
    OpenBlock(GridTime(block), frame);
    open = true;
  }

  template <class Append>
  void Finish(Append&& append) {
    if (open) CloseBlock(append);
    Reset();
  }

  void Reset() {
    started = false;
    open = false;
    pushed = 0;
    emitted = 0;
    block = 0;
  }

  DownsampleOptions options;
  Eigen::Index channels;
  bool started = false;
  bool open = false;  // A kMean block is accumulating.
  double start = 0.0;
  double previous_time = 0.0;
  double block_time = 0.0;
  Eigen::Index pushed = 0;
  Eigen::Index emitted = 0;
  Eigen::Index block = 0;
  std::vector<double> sum;
  std::vector<double> count;
};

}  // namespace

struct StreamingDownsampler::Impl {
  Impl(const DownsampleOptions& o, Eigen::Index channels) : core(o, channels), out(channels) {}
  DownsampleCore core;
  OutputBuffer out;
};

TimeSeries Downsample(const TimeSeries& series, const DownsampleOptions& options) {
  Validate(options);
  CheckNotEmpty("Downsample", series);
  if (options.rate_hz != 0 && series.rate_hz() && options.rate_hz > *series.rate_hz()) {
    throw InvalidArgument(
        fmt::format("Downsample rate_hz: expected at most the series' rate {} Hz, found {} (use "
                    "ResampleToRate to increase the rate)",
                    *series.rate_hz(), options.rate_hz));
  }
  const double t0 = series.Time(0), last = series.Time(series.num_frames() - 1);
  if (options.rate_hz != 0 && !((last - t0) * options.rate_hz + 1 < kMaxOutputFrames)) {
    throw InvalidArgument(
        fmt::format("Downsample: expected at most 2^31 output frames, found {:.4g} ({} s at {} Hz)",
                    (last - t0) * options.rate_hz + 1, last - t0, options.rate_hz));
  }
  const Eigen::Index channels = series.num_channels();
  DownsampleCore core(options, channels);
  std::vector<double> values, times;
  auto append = [&](double time) {
    times.push_back(time);
    values.resize(values.size() + static_cast<size_t>(channels));
    return values.data() + values.size() - static_cast<size_t>(channels);
  };
  for (int64_t t = 0; t < series.num_frames(); ++t) {
    core.Push(series.Time(t), series.frames().row(t).data(), append);
  }
  core.Finish(append);
  if (options.rate_hz != 0)
    return RateSeries(std::move(values), channels, series, options.rate_hz, t0);
  if (series.rate_hz()) {
    return RateSeries(std::move(values), channels, series,
                      *series.rate_hz() / static_cast<double>(options.factor), t0);
  }
  const auto rows = static_cast<Eigen::Index>(times.size());
  FrameMatrix frames = ConstFramesView(values.data(), rows, channels);
  return TimeSeries::WithTimestamps(std::move(frames), series.channels(), std::move(times));
}

StreamingDownsampler::StreamingDownsampler(const DownsampleOptions& options,
                                           Eigen::Index num_channels) {
  Validate(options);
  CheckChannelCount("StreamingDownsampler", num_channels);
  impl_ = std::make_unique<Impl>(options, num_channels);
}

StreamingDownsampler::~StreamingDownsampler() = default;
StreamingDownsampler::StreamingDownsampler(StreamingDownsampler&&) noexcept = default;
StreamingDownsampler& StreamingDownsampler::operator=(StreamingDownsampler&&) noexcept = default;

ConstFramesView StreamingDownsampler::Push(double time, std::span<const double> frame) {
  CheckFrame("StreamingDownsampler", frame, impl_->core.channels);
  impl_->out.Clear();
  impl_->core.Push(time, frame.data(), [this](double u) { return impl_->out.Append(u); });
  return impl_->out.View();
}

ConstFramesView StreamingDownsampler::Finish() {
  impl_->out.Clear();
  impl_->core.Finish([this](double u) { return impl_->out.Append(u); });
  return impl_->out.View();
}

void StreamingDownsampler::Reset() {
  impl_->out.Clear();
  impl_->core.Reset();
}

std::span<const double> StreamingDownsampler::times() const { return impl_->out.times(); }
Eigen::Index StreamingDownsampler::num_emitted() const { return impl_->core.emitted; }
Eigen::Index StreamingDownsampler::num_channels() const { return impl_->core.channels; }

}  // namespace apprentice::signal
