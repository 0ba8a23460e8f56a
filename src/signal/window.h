// SPDX-License-Identifier: Apache-2.0
#pragma once

// Internal to the signal module: the frame-window machinery shared by the batch
// and the streaming form of every window filter. Both forms gather the same
// rows in the same order through GatherWindow / GatherRows and hand them to the
// same Core::Compute, which is why their outputs are bit-identical (the module
// is also compiled with -ffp-contract=off, so no fused multiply-add differs
// between a vectorised batch loop and a scalar streaming one).
//
// A Core describes one filter pass:
//   Eigen::Index channels() const;
//   Eigen::Index radius() const;          // output t reads frames t - radius ... t + radius
//   Eigen::Index first_output() const;    // frames needed before output 0 (radius + 1, or
//                                         // the whole first window for Savitzky-Golay interp)
//   const double* pad() const;            // one frame of cval (EdgeMode::kConstant)
//   void CheckLength(Eigen::Index T) const;  // throws for lengths it cannot filter
//   template <class Source>
//   void Compute(const Source&, Eigen::Index t, Eigen::Index length, double* out);

#include <algorithm>
#include <cstdint>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/error.h"
#include "apprentice/core/time_series.h"
#include "apprentice/signal/edge_mode.h"

namespace apprentice::signal::internal {

/// The real frame read at virtual index v of a series of n >= 1 frames, or -1
/// for the constant padding (scipy.ndimage's extensions, periodic beyond one
/// reflection).
inline Eigen::Index MapIndex(Eigen::Index v, Eigen::Index n, EdgeMode mode) {
  if (v >= 0 && v < n) return v;
  switch (mode) {
    case EdgeMode::kReflect: {  // d c b a | a b c d | d c b a, period 2n
      Eigen::Index m = v % (2 * n);
      if (m < 0) m += 2 * n;
      return m < n ? m : 2 * n - 1 - m;
    }
    case EdgeMode::kMirror: {  // d c b | a b c d | c b a, period 2n - 2
      if (n == 1) return 0;
      Eigen::Index m = v % (2 * n - 2);
      if (m < 0) m += 2 * n - 2;
      return m < n ? m : 2 * n - 2 - m;
    }
    case EdgeMode::kNearest:
      return v < 0 ? 0 : n - 1;
    case EdgeMode::kWrap: {
      Eigen::Index m = v % n;
      return m < 0 ? m + n : m;
    }
    case EdgeMode::kConstant:
    case EdgeMode::kInterp:
      return -1;
  }
  return -1;
}

/// Rejects kInterp (when not allowed) and an infinite cval. `what` names the
/// filter in messages ("median").
void CheckModeAndCval(std::string_view what, EdgeMode mode, double cval, bool allow_interp);
/// Rejects kWrap for a streaming filter.
void CheckStreamable(std::string_view what, EdgeMode mode);
/// Rejects an odd window < 1 or an even one.
void CheckOddWindow(std::string_view what, int window);
/// Rejects a negative channel count.
void CheckChannels(std::string_view what, Eigen::Index channels);
/// Rejects a frame whose size is not `channels`.
void CheckFrame(std::string_view what, std::span<const double> frame, Eigen::Index channels);

/// Rows of a batch input (a row-major matrix with any outer stride).
class MatrixSource {
 public:
  MatrixSource(const Eigen::Ref<const FrameMatrix>& frames, const double* pad)
      : data_(frames.data()), stride_(frames.outerStride()), pad_(pad) {}
  const double* Row(Eigen::Index k) const { return data_ + k * stride_; }
  /// rows[0 ... n) = frames begin ... begin + n - 1.
  void Rows(Eigen::Index begin, Eigen::Index n, const double** rows) const {
    const double* p = Row(begin);
    for (Eigen::Index i = 0; i < n; ++i, p += stride_) rows[i] = p;
  }
  const double* pad() const { return pad_; }

 private:
  const double* data_;
  Eigen::Index stride_;
  const double* pad_;
};

/// Rows of a stream: the last `capacity` frames in a ring, plus the first
/// `head` frames of the sequence (the left extension reads them after they
/// have left the ring). The ring is stored twice over, frame k at slots
/// k mod capacity and capacity + k mod capacity, so any run of recent frames
/// is contiguous and a window costs one modulo, not one per frame.
class RingSource {
 public:
  // Keeps its own copy of the padding frame, so moving the owner is safe.
  RingSource(Eigen::Index channels, Eigen::Index capacity, Eigen::Index head, const double* pad)
      : channels_(channels),
        capacity_(capacity),
        head_rows_(head),
        ring_(static_cast<size_t>(2 * capacity * channels)),
        head_(static_cast<size_t>(head * channels)),
        pad_(pad, pad + channels) {}

  void Push(const double* frame) {
    double* dst = ring_.data() + slot_ * channels_;
    double* twin = dst + capacity_ * channels_;
    for (Eigen::Index c = 0; c < channels_; ++c) dst[c] = twin[c] = frame[c];
    if (count_ < head_rows_) {
      double* h = head_.data() + count_ * channels_;
      for (Eigen::Index c = 0; c < channels_; ++c) h[c] = frame[c];
    }
    ++count_;
    if (++slot_ == capacity_) slot_ = 0;
  }
  const double* Row(Eigen::Index k) const {
    APPRENTICE_DEMAND(k >= 0 && k < count_);
    if (k >= count_ - capacity_) return ring_.data() + (k % capacity_) * channels_;
    APPRENTICE_DEMAND(k < head_rows_);
    return head_.data() + k * channels_;
  }
  /// rows[0 ... n) = frames begin ... begin + n - 1, all among the last `capacity`.
  void Rows(Eigen::Index begin, Eigen::Index n, const double** rows) const {
    APPRENTICE_DEMAND(begin >= count_ - capacity_ && begin + n <= count_ && n <= capacity_);
    const double* p = ring_.data() + (begin % capacity_) * channels_;
    for (Eigen::Index i = 0; i < n; ++i, p += channels_) rows[i] = p;
  }
  const double* pad() const { return pad_.data(); }
  Eigen::Index count() const { return count_; }
  void Reset() { count_ = slot_ = 0; }

 private:
  Eigen::Index channels_, capacity_, head_rows_;
  std::vector<double> ring_, head_, pad_;
  Eigen::Index count_ = 0;
  Eigen::Index slot_ = 0;  // count_ mod capacity_
};

/// rows[0 ... 2r] = the frames read at virtual indices t - r ... t + r of a series
/// of `length` frames, extended with `mode`.
template <class Source>
inline void GatherWindow(const Source& source, Eigen::Index t, Eigen::Index radius,
                         Eigen::Index length, EdgeMode mode, const double** rows) {
  if (t - radius >= 0 && t + radius < length) {
    source.Rows(t - radius, 2 * radius + 1, rows);
    return;
  }
  for (Eigen::Index j = -radius; j <= radius; ++j) {
    const Eigen::Index k = MapIndex(t + j, length, mode);
    rows[j + radius] = k < 0 ? source.pad() : source.Row(k);
  }
}

/// rows[0 ... n) = the real frames begin ... begin + n - 1.
template <class Source>
inline void GatherRows(const Source& source, Eigen::Index begin, Eigen::Index n,
                       const double** rows) {
  source.Rows(begin, n, rows);
}

/// A preallocated block of output frames handed out one row at a time.
class FrameBuffer {
 public:
  FrameBuffer(Eigen::Index channels, Eigen::Index capacity)
      : channels_(channels),
        capacity_(capacity),
        data_(static_cast<size_t>(std::max<Eigen::Index>(1, capacity * channels))) {}
  double* Append() {
    APPRENTICE_DEMAND(rows_ < capacity_);
    return data_.data() + rows_++ * channels_;
  }
  const double* Row(Eigen::Index i) const { return data_.data() + i * channels_; }
  Eigen::Index rows() const { return rows_; }
  void Clear() { rows_ = 0; }
  ConstFramesView View() const { return ConstFramesView(data_.data(), rows_, channels_); }

 private:
  Eigen::Index channels_, capacity_;
  std::vector<double> data_;
  Eigen::Index rows_ = 0;
};

/// Throws InvalidArgument if `out`'s memory overlaps `frames` (the batch
/// filters read the input while they write the output).
void CheckNotAliased(std::string_view what, const Eigen::Ref<const FrameMatrix>& frames,
                     const FrameMatrix& out);

/// Runs a core over a whole input into `out` (resized; its memory is reused
/// when the shape is unchanged, so a caller filtering many sequences of one
/// length allocates once).
template <class Core>
void RunBatchInto(Core& core, const Eigen::Ref<const FrameMatrix>& frames, FrameMatrix& out) {
  const Eigen::Index length = frames.rows();
  out.resize(length, frames.cols());
  if (length == 0) return;
  core.CheckLength(length);
  MatrixSource source(frames, core.pad());
  for (Eigen::Index t = 0; t < length; ++t) core.Compute(source, t, length, out.row(t).data());
}

/// Runs a core over a whole input.
template <class Core>
FrameMatrix RunBatch(Core& core, const Eigen::Ref<const FrameMatrix>& frames) {
  FrameMatrix out;
  RunBatchInto(core, frames, out);
  return out;
}

/// Runs a core one frame at a time.
template <class Core>
class Stream {
 public:
  explicit Stream(Core core)
      : core_(std::move(core)),
        source_(core_.channels(), 2 * core_.radius() + 1, core_.radius() + 1, core_.pad()) {}

  /// Adds a frame, appending the outputs it completes to `out`.
  void Push(const double* frame, FrameBuffer& out) {
    source_.Push(frame);
    const Eigen::Index n = source_.count();
    if (n < core_.first_output()) return;
    // Before the end is known only frames whose whole window has arrived are
    // computed; the left extension only reads frames 0 ... radius, which are
    // real by then, so `n` can stand in for the final length.
    while (next_ + core_.radius() < n) core_.Compute(source_, next_++, n, out.Append());
  }
  /// Ends the sequence: appends the remaining outputs to `out` and resets.
  void Flush(FrameBuffer& out) {
    const Eigen::Index length = source_.count();
    if (length > 0) {
      try {
        core_.CheckLength(length);
      } catch (...) {
        Reset();
        throw;
      }
    }
    while (next_ < length) core_.Compute(source_, next_++, length, out.Append());
    Reset();
  }
  void Reset() {
    source_.Reset();
    next_ = 0;
  }
  Core& core() { return core_; }
  const Core& core() const { return core_; }

 private:
  Core core_;
  RingSource source_;
  Eigen::Index next_ = 0;
};

/// A series with `frames` in place of `like`'s, on the same time axis.
TimeSeries WithFrames(const TimeSeries& like, FrameMatrix frames);
/// The same with other channels.
TimeSeries WithFrames(const TimeSeries& like, FrameMatrix frames, std::vector<Channel> channels);

// ---- kernels shared by the linear filters (window.cc) ----

/// out[c] = Sigma_i w[i]*rows[i][c], summed in order i = 0 ... n - 1. With kIgnore a
/// channel whose sum is NaN is redone over its non-NaN values,
/// Sigma w*x / Sigma w (NaN where rows[center][c] is NaN).
void WeightedSum(const double* const* rows, const double* weights, Eigen::Index n,
                 Eigen::Index channels, NanPolicy nan, Eigen::Index center, double* out);
/// out[c] = (Sigma_i rows[i][c]) / n; with kIgnore the mean of the non-NaN values
/// (NaN where rows[center][c] is NaN).
void Mean(const double* const* rows, Eigen::Index n, Eigen::Index channels, NanPolicy nan,
          Eigen::Index center, double* out);

}  // namespace apprentice::signal::internal
