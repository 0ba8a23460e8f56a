// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/median.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "window.h"

namespace apprentice::signal {
namespace {

using internal::FrameBuffer;
using internal::Stream;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Windows up to this length use a selection network; longer ones std::nth_element.
constexpr int kMaxNetworkWindow = 33;

// The comparators of Batcher's odd-even merge sort for the next power of two
// ≥ k (K. E. Batcher, "Sorting networks and their applications", 1968),
// without those that touch the positions ≥ k (think of them as +inf: they
// never move) and without those that cannot influence position k / 2 (found
// backwards from it). What is left selects the median; for k = 7 it is 14
// comparators. A network has no data-dependent branches, so it runs on all
// channels of a frame at once (vectorised min / max).
std::vector<std::pair<int, int>> MedianNetwork(int k) {
  int n = 1;
  while (n < k) n *= 2;
  std::vector<std::pair<int, int>> all;
  for (int p = 1; p < n; p *= 2) {
    for (int q = p; q >= 1; q /= 2) {
      for (int j = q % p; j + q < n; j += 2 * q) {
        for (int i = 0; i < q && i + j + q < n; ++i) {
          if ((i + j) / (2 * p) == (i + j + q) / (2 * p) && i + j + q < k) {
            all.emplace_back(i + j, i + j + q);
          }
        }
      }
    }
  }
  std::vector<bool> live(static_cast<size_t>(k), false);
  live[static_cast<size_t>(k / 2)] = true;
  std::vector<std::pair<int, int>> kept;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    auto [a, b] = *it;
    if (live[static_cast<size_t>(a)] || live[static_cast<size_t>(b)]) {
      live[static_cast<size_t>(a)] = live[static_cast<size_t>(b)] = true;
      kept.push_back(*it);
    }
  }
  std::reverse(kept.begin(), kept.end());
  return kept;
}

// The median of values[0 … m) (reordered), the mean of the two middle values
// for even m (numpy.nanmedian), NaN for m = 0.
double SelectMedian(double* values, Eigen::Index m) {
  if (m == 0) return kNaN;
  double* mid = values + m / 2;
  std::nth_element(values, mid, values + m);
  const double upper = *mid;
  if (m % 2 == 1) return upper;
  const double lower = *std::max_element(values, mid);
  return (lower + upper) / 2;
}

// One pass of the median over a window of 2r + 1 frames.
class MedianCore {
 public:
  MedianCore(Eigen::Index channels, const MedianOptions& o)
      : channels_(channels),
        window_(o.window),
        mode_(o.mode),
        nan_(o.nan),
        pad_(static_cast<size_t>(channels), o.cval),
        rows_(static_cast<size_t>(o.window)),
        values_(static_cast<size_t>(o.window)) {
    if (window_ > 1 && window_ <= kMaxNetworkWindow) {
      network_ = MedianNetwork(window_);
      scratch_.resize(static_cast<size_t>(window_ * channels));
    }
  }

  Eigen::Index channels() const { return channels_; }
  Eigen::Index radius() const { return window_ / 2; }
  Eigen::Index first_output() const { return radius() + 1; }
  const double* pad() const { return pad_.data(); }
  void CheckLength(Eigen::Index) const {}

  template <class Source>
  void Compute(const Source& source, Eigen::Index t, Eigen::Index length, double* out) {
    internal::GatherWindow(source, t, radius(), length, mode_, rows_.data());
    Median(out);
  }

 private:
  void Median(double* out) {
    const Eigen::Index k = window_, d = channels_, center = radius();
    if (k == 1) {
      for (Eigen::Index c = 0; c < d; ++c) out[c] = rows_[0][c];
      return;
    }
    if (network_.empty()) {
      for (Eigen::Index c = 0; c < d; ++c) out[c] = ChannelMedian(c);
      return;
    }
    // Frame-major scratch: value i of channel c at [i·d + c].
    double* v = scratch_.data();
    bool any_nan = false;
    for (Eigen::Index i = 0; i < k; ++i) {
      const double* row = rows_[static_cast<size_t>(i)];
      double* dst = v + i * d;
      for (Eigen::Index c = 0; c < d; ++c) {
        dst[c] = row[c];
        any_nan |= std::isnan(row[c]);
      }
    }
    for (auto [a, b] : network_) {
      double* pa = v + a * d;
      double* pb = v + b * d;
      for (Eigen::Index c = 0; c < d; ++c) {
        const double x = pa[c], y = pb[c];
        pa[c] = y < x ? y : x;
        pb[c] = y < x ? x : y;
      }
    }
    const double* median = v + center * d;
    for (Eigen::Index c = 0; c < d; ++c) out[c] = median[c];
    if (!any_nan) return;
    for (Eigen::Index c = 0; c < d; ++c) {
      bool has_nan = false;
      for (Eigen::Index i = 0; i < k; ++i) has_nan |= std::isnan(rows_[static_cast<size_t>(i)][c]);
      if (has_nan) out[c] = ChannelMedian(c);
    }
  }

  // The median of channel c's window by selection, with the NaN policy.
  double ChannelMedian(Eigen::Index c) {
    const Eigen::Index k = window_;
    if (std::isnan(rows_[static_cast<size_t>(radius())][c])) return kNaN;
    Eigen::Index m = 0;
    for (Eigen::Index i = 0; i < k; ++i) {
      const double x = rows_[static_cast<size_t>(i)][c];
      if (std::isnan(x)) {
        if (nan_ == NanPolicy::kPropagate) return kNaN;
        continue;
      }
      values_[static_cast<size_t>(m++)] = x;
    }
    return SelectMedian(values_.data(), m);
  }

  Eigen::Index channels_;
  int window_;
  EdgeMode mode_;
  NanPolicy nan_;
  std::vector<double> pad_;
  std::vector<const double*> rows_;
  std::vector<double> values_;
  std::vector<std::pair<int, int>> network_;
  std::vector<double> scratch_;
};

}  // namespace

void Validate(const MedianOptions& options) {
  internal::CheckOddWindow("median", options.window);
  if (options.repeat < 1) {
    throw InvalidArgument(
        fmt::format("median repeat: expected an integer ≥ 1, found {}", options.repeat));
  }
  internal::CheckModeAndCval("median", options.mode, options.cval, false);
}

FrameMatrix MedianFilter(const Eigen::Ref<const FrameMatrix>& frames,
                         const MedianOptions& options) {
  Validate(options);
  MedianCore core(frames.cols(), options);
  FrameMatrix out = internal::RunBatch(core, frames);
  for (int pass = 1; pass < options.repeat; ++pass) out = internal::RunBatch(core, out);
  return out;
}

TimeSeries MedianFilter(const TimeSeries& series, const MedianOptions& options) {
  return internal::WithFrames(series, MedianFilter(series.frames(), options));
}

// A chain of `repeat` one-pass streams; stage i's outputs are stage i + 1's
// inputs, so the chain computes exactly the batch's passes.
struct StreamingMedian::Impl {
  Impl(Eigen::Index channels, const MedianOptions& options) : num_channels(channels) {
    stages.reserve(static_cast<size_t>(options.repeat));
    buffers.reserve(static_cast<size_t>(options.repeat));
    const Eigen::Index radius = options.window / 2;
    for (int i = 0; i < options.repeat; ++i) {
      stages.emplace_back(MedianCore(channels, options));
      // Stage i holds at most (i + 1)·radius pending frames at a flush.
      buffers.emplace_back(channels, (i + 1) * radius + 1);
    }
    latency = options.repeat * radius;
  }

  void Clear() {
    for (auto& b : buffers) b.Clear();
  }

  Eigen::Index num_channels;
  Eigen::Index latency = 0;
  std::vector<Stream<MedianCore>> stages;
  std::vector<FrameBuffer> buffers;
};

StreamingMedian::StreamingMedian(Eigen::Index num_channels, const MedianOptions& options) {
  Validate(options);
  internal::CheckStreamable("median", options.mode);
  internal::CheckChannels("median", num_channels);
  impl_ = std::make_unique<Impl>(num_channels, options);
}

StreamingMedian::~StreamingMedian() = default;
StreamingMedian::StreamingMedian(StreamingMedian&&) noexcept = default;
StreamingMedian& StreamingMedian::operator=(StreamingMedian&&) noexcept = default;

ConstFramesView StreamingMedian::Push(std::span<const double> frame) {
  internal::CheckFrame("median", frame, impl_->num_channels);
  Impl& m = *impl_;
  m.Clear();
  m.stages[0].Push(frame.data(), m.buffers[0]);
  for (size_t i = 1; i < m.stages.size(); ++i) {
    const FrameBuffer& in = m.buffers[i - 1];
    for (Eigen::Index r = 0; r < in.rows(); ++r) m.stages[i].Push(in.Row(r), m.buffers[i]);
  }
  return m.buffers.back().View();
}

ConstFramesView StreamingMedian::Flush() {
  Impl& m = *impl_;
  m.Clear();
  m.stages[0].Flush(m.buffers[0]);
  for (size_t i = 1; i < m.stages.size(); ++i) {
    const FrameBuffer& in = m.buffers[i - 1];
    for (Eigen::Index r = 0; r < in.rows(); ++r) m.stages[i].Push(in.Row(r), m.buffers[i]);
    m.stages[i].Flush(m.buffers[i]);
  }
  return m.buffers.back().View();
}

void StreamingMedian::Reset() {
  for (auto& s : impl_->stages) s.Reset();
  impl_->Clear();
}

Eigen::Index StreamingMedian::latency() const { return impl_->latency; }
Eigen::Index StreamingMedian::num_channels() const { return impl_->num_channels; }

}  // namespace apprentice::signal
