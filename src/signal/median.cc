// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/median.h"

#include <algorithm>
#include <array>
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

struct Network {
  std::array<std::pair<int, int>, 600> pairs{};  // Batcher's network for 64 inputs has 543
  int size = 0;
};

// The comparators of Batcher's odd-even merge sort for the next power of two
// >= k (K. E. Batcher, "Sorting networks and their applications", 1968),
// without those that touch the positions >= k (think of them as +inf: they
// never move) and without those that cannot influence position k / 2 (found
// backwards from it). What is left selects the median: 3, 8, 14, 24
// comparators for k = 3, 5, 7, 9. A network has no data-dependent branches,
// so it runs on all channels of a frame at once (vectorised min / max).
constexpr Network MakeMedianNetwork(int k) {
  int n = 1;
  while (n < k) n *= 2;
  Network all;
  for (int p = 1; p < n; p *= 2) {
    for (int q = p; q >= 1; q /= 2) {
      for (int j = q % p; j + q < n; j += 2 * q) {
        for (int i = 0; i < q && i + j + q < n; ++i) {
          if ((i + j) / (2 * p) == (i + j + q) / (2 * p) && i + j + q < k) {
            all.pairs[static_cast<size_t>(all.size++)] = {i + j, i + j + q};
          }
        }
      }
    }
  }
  std::array<bool, 64> live{};
  live[static_cast<size_t>(k / 2)] = true;
  Network kept;
  for (int i = all.size - 1; i >= 0; --i) {
    auto [a, b] = all.pairs[static_cast<size_t>(i)];
    if (live[static_cast<size_t>(a)] || live[static_cast<size_t>(b)]) {
      live[static_cast<size_t>(a)] = live[static_cast<size_t>(b)] = true;
      kept.pairs[static_cast<size_t>(kept.size++)] = {a, b};
    }
  }
  for (int i = 0, j = kept.size - 1; i < j; ++i, --j) {
    std::swap(kept.pairs[static_cast<size_t>(i)], kept.pairs[static_cast<size_t>(j)]);
  }
  return kept;
}

static_assert(MakeMedianNetwork(7).size == 14);

template <int A, int C, int K, int B>
inline void CompareSwap(double (&v)[K][B]) {
  for (int l = 0; l < B; ++l) {
    const double x = v[A][l], y = v[C][l];
    v[A][l] = std::min(x, y);
    v[C][l] = std::max(x, y);
  }
}

// The median of channels c ... c + B - 1 over K frames, with the network
// unrolled so the K x B values stay in registers. Returns whether a value was
// NaN (the network's answer is then meaningless for that channel).
template <int K, int B>
inline bool NetworkBlock(const double* const* rows, Eigen::Index c, double* out) {
  static constexpr Network kNetwork = MakeMedianNetwork(K);
  double v[K][B];
  bool nan = false;
  for (int i = 0; i < K; ++i) {
    for (int l = 0; l < B; ++l) {
      v[i][l] = rows[i][c + l];
      nan |= v[i][l] != v[i][l];
    }
  }
  [&]<size_t... I>(std::index_sequence<I...>) {
    (CompareSwap<kNetwork.pairs[I].first, kNetwork.pairs[I].second>(v), ...);
  }
  (std::make_index_sequence<static_cast<size_t>(kNetwork.size)>{});
  for (int l = 0; l < B; ++l) out[c + l] = v[K / 2][l];
  return nan;
}

// All channels, in blocks of 8, 4 and 1.
template <int K>
bool FixedNetworkMedian(const double* const* rows, Eigen::Index channels, double* out) {
  bool nan = false;
  Eigen::Index c = 0;
  for (; c + 8 <= channels; c += 8) nan |= NetworkBlock<K, 8>(rows, c, out);
  for (; c + 4 <= channels; c += 4) nan |= NetworkBlock<K, 4>(rows, c, out);
  for (; c < channels; ++c) nan |= NetworkBlock<K, 1>(rows, c, out);
  return nan;
}

// The median of values[0 ... m) (reordered), the mean of the two middle values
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
    if (window_ > 9 && window_ <= kMaxNetworkWindow) {
      network_ = MakeMedianNetwork(window_);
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
    const Eigen::Index k = window_, d = channels_;
    const double* const* rows = rows_.data();
    bool any_nan = false;
    switch (k) {
      case 1:
        for (Eigen::Index c = 0; c < d; ++c) out[c] = rows[0][c];
        return;
      case 3:
        any_nan = FixedNetworkMedian<3>(rows, d, out);
        break;
      case 5:
        any_nan = FixedNetworkMedian<5>(rows, d, out);
        break;
      case 7:
        any_nan = FixedNetworkMedian<7>(rows, d, out);
        break;
      case 9:
        any_nan = FixedNetworkMedian<9>(rows, d, out);
        break;
      default:
        if (network_.size == 0) {
          for (Eigen::Index c = 0; c < d; ++c) out[c] = ChannelMedian(c);
          return;
        }
        any_nan = RuntimeNetworkMedian(out);
    }
    if (!any_nan) return;
    for (Eigen::Index c = 0; c < d; ++c) {
      bool has_nan = false;
      for (Eigen::Index i = 0; i < k; ++i) has_nan |= std::isnan(rows[i][c]);
      if (has_nan) out[c] = ChannelMedian(c);
    }
  }

  // Windows of 11 ... 33 frames: the same kind of network, read from a table,
  // over a frame-major scratch copy (value i of channel c at [i*d + c]).
  bool RuntimeNetworkMedian(double* out) {
    const Eigen::Index k = window_, d = channels_;
    double* v = scratch_.data();
    bool any_nan = false;
    for (Eigen::Index i = 0; i < k; ++i) {
      const double* row = rows_[static_cast<size_t>(i)];
      double* dst = v + i * d;
      for (Eigen::Index c = 0; c < d; ++c) {
        dst[c] = row[c];
        any_nan |= row[c] != row[c];
      }
    }
    for (int n = 0; n < network_.size; ++n) {
      auto [a, b] = network_.pairs[static_cast<size_t>(n)];
      double* pa = v + a * d;
      double* pb = v + b * d;
      for (Eigen::Index c = 0; c < d; ++c) {
        const double x = pa[c], y = pb[c];
        pa[c] = std::min(x, y);
        pb[c] = std::max(x, y);
      }
    }
    const double* median = v + radius() * d;
    for (Eigen::Index c = 0; c < d; ++c) out[c] = median[c];
    return any_nan;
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
  Network network_;  // windows of 11 ... 33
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

void MedianFilter(const Eigen::Ref<const FrameMatrix>& frames, const MedianOptions& options,
                  FrameMatrix& out) {
  Validate(options);
  internal::CheckNotAliased("median filter", frames, out);
  MedianCore core(frames.cols(), options);
  internal::RunBatchInto(core, frames, out);
  if (options.repeat == 1 || out.rows() == 0) return;
  // The later passes run in place, through the streaming form: it keeps the
  // input frames a window still needs in its ring, so output t can overwrite
  // frame t as soon as it is computed. One TxD buffer instead of one per pass
  // (and the same arithmetic as the first pass).
  Stream<MedianCore> stream(std::move(core));
  FrameBuffer done(out.cols(), options.window / 2 + 1);
  for (int pass = 1; pass < options.repeat; ++pass) {
    Eigen::Index written = 0;
    auto drain = [&] {
      for (Eigen::Index r = 0; r < done.rows(); ++r, ++written) {
        std::copy(done.Row(r), done.Row(r) + out.cols(), out.row(written).data());
      }
      done.Clear();
    };
    for (Eigen::Index t = 0; t < out.rows(); ++t) {
      stream.Push(out.row(t).data(), done);
      drain();
    }
    stream.Flush(done);
    drain();
  }
}

FrameMatrix MedianFilter(const Eigen::Ref<const FrameMatrix>& frames,
                         const MedianOptions& options) {
  FrameMatrix out;
  MedianFilter(frames, options, out);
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
      // Stage i holds at most (i + 1)*radius pending frames at a flush.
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
