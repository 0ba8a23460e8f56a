// SPDX-License-Identifier: Apache-2.0
#pragma once

// Internal to the signal module: the core of the linear window filters
// (Gaussian, moving average, Savitzky-Golay), see window.h.

#include <span>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "window.h"

namespace apprentice::signal::internal {

class LinearCore {
 public:
  enum class Kind {
    kWeighted,  // Sigma w[i]*x[t - r + i]
    kMean,      // Sigma x[t - r + i] / (2r + 1)
  };

  LinearCore(Eigen::Index channels, Kind kind, std::vector<double> weights, EdgeMode mode,
             double cval, NanPolicy nan)
      : channels_(channels),
        kind_(kind),
        radius_(static_cast<Eigen::Index>(weights.size()) / 2),
        weights_(std::move(weights)),
        mode_(mode),
        nan_(nan),
        pad_(static_cast<size_t>(channels), cval),
        rows_(weights_.size()) {}

  /// Savitzky-Golay's kInterp: `edge` is window x window, row-major; row p
  /// gives the weights over the first (last) window's frames that evaluate
  /// the fitted polynomial at window position p.
  void SetInterp(std::vector<double> edge) { edge_ = std::move(edge); }

  Eigen::Index channels() const { return channels_; }
  Eigen::Index radius() const { return radius_; }
  Eigen::Index first_output() const { return interp() ? 2 * radius_ + 1 : radius_ + 1; }
  const double* pad() const { return pad_.data(); }
  void CheckLength(Eigen::Index length) const {
    if (interp() && length < 2 * radius_ + 1) {
      throw InvalidArgument(fmt::format(
          "Savitzky-Golay mode interp: expected at least {} frames (the window), found {}",
          2 * radius_ + 1, length));
    }
  }

  template <class Source>
  void Compute(const Source& source, Eigen::Index t, Eigen::Index length, double* out) {
    const Eigen::Index r = radius_, w = 2 * r + 1;
    const double** rows = rows_.data();
    if (interp()) {
      // scipy.signal.savgol_filter mode='interp': the polynomial fitted to the
      // first / last window is evaluated at the first / last r positions.
      if (t < r || t >= length - r) {
        const Eigen::Index begin = t < r ? 0 : length - w;
        GatherRows(source, begin, w, rows);
        WeightedSum(rows, edge_.data() + (t - begin) * w, w, channels_, NanPolicy::kPropagate, 0,
                    out);
        return;
      }
      GatherRows(source, t - r, w, rows);
      WeightedSum(rows, weights_.data(), w, channels_, NanPolicy::kPropagate, 0, out);
      return;
    }
    GatherWindow(source, t, r, length, mode_, rows);
    if (kind_ == Kind::kMean) {
      Mean(rows, w, channels_, nan_, r, out);
    } else {
      WeightedSum(rows, weights_.data(), w, channels_, nan_, r, out);
    }
  }

 private:
  bool interp() const { return !edge_.empty(); }

  Eigen::Index channels_;
  Kind kind_;
  Eigen::Index radius_;
  std::vector<double> weights_;
  EdgeMode mode_;
  NanPolicy nan_;
  std::vector<double> pad_;
  std::vector<const double*> rows_;
  std::vector<double> edge_;
};

/// The public streaming classes of the linear filters share this body.
class LinearStream {
 public:
  LinearStream(std::string_view what, Eigen::Index channels, LinearCore core)
      : what_(what),
        channels_(channels),
        latency_(core.radius()),
        stream_(std::move(core)),
        out_(channels, latency_ + 1) {}

  ConstFramesView Push(std::span<const double> frame) {
    CheckFrame(what_, frame, channels_);
    out_.Clear();
    stream_.Push(frame.data(), out_);
    return out_.View();
  }
  ConstFramesView Flush() {
    out_.Clear();
    stream_.Flush(out_);
    return out_.View();
  }
  void Reset() {
    stream_.Reset();
    out_.Clear();
  }
  Eigen::Index latency() const { return latency_; }
  Eigen::Index channels() const { return channels_; }

 private:
  std::string_view what_;
  Eigen::Index channels_;
  Eigen::Index latency_;
  Stream<LinearCore> stream_;
  FrameBuffer out_;
};

}  // namespace apprentice::signal::internal
