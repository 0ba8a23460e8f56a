// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/scaling.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "apprentice/core/chunk_exchange.h"
#include "apprentice/core/error.h"
#include "window.h"

namespace apprentice::signal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void CheckChannelCount(std::string_view what, Eigen::Index found, Eigen::Index expected) {
  if (found != expected) {
    throw InvalidArgument(fmt::format("{}: expected {} channels, found {}", what, expected, found));
  }
}

}  // namespace

std::string_view ToString(ScalingType type) {
  return type == ScalingType::kMinMax ? "min_max" : "z_score";
}

void Validate(const Scaling& s) {
  if (s.offset.size() != s.scale.size()) {
    throw InvalidArgument(
        fmt::format("scaling: {} offsets and {} scales, expected one of each "
                    "per channel",
                    s.offset.size(), s.scale.size()));
  }
  for (Eigen::Index c = 0; c < s.offset.size(); ++c) {
    if (!std::isfinite(s.offset(c))) {
      throw InvalidArgument(
          fmt::format("scaling offset {}: expected a finite number, found {}", c, s.offset(c)));
    }
    if (!(std::isfinite(s.scale(c)) && s.scale(c) > 0)) {
      throw InvalidArgument(fmt::format(
          "scaling scale {}: expected a positive finite number, found {}", c, s.scale(c)));
    }
  }
}

ScalingFitter::ScalingFitter(ScalingType type, Eigen::Index num_channels)
    : type_(type), num_channels_(num_channels) {
  if (num_channels < 0) {
    throw InvalidArgument(
        fmt::format("scaling: expected a channel count ≥ 0, found {}", num_channels));
  }
  sum_min_ = sum_max_ = mean_ = m2_ = Eigen::VectorXd::Zero(num_channels);
  sequences_ = Eigen::VectorXi::Zero(num_channels);
  count_ = Eigen::Matrix<int64_t, Eigen::Dynamic, 1>::Zero(num_channels);
}

void ScalingFitter::Add(const Eigen::Ref<const FrameMatrix>& sequence) {
  CheckChannelCount("scaling fit", sequence.cols(), num_channels_);
  const Eigen::Index n = sequence.rows(), d = num_channels_;
  if (type_ == ScalingType::kMinMax) {
    // Seed 001 section 4.3: this sequence's minimum and maximum per channel.
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(d, kInf);
    Eigen::VectorXd hi = Eigen::VectorXd::Constant(d, -kInf);
    for (Eigen::Index t = 0; t < n; ++t) {
      const double* x = sequence.row(t).data();
      for (Eigen::Index c = 0; c < d; ++c) {
        if (std::isnan(x[c])) continue;
        if (x[c] < lo(c)) lo(c) = x[c];
        if (x[c] > hi(c)) hi(c) = x[c];
      }
    }
    for (Eigen::Index c = 0; c < d; ++c) {
      if (!(lo(c) <= hi(c))) continue;  // no value of this channel in the sequence
      sum_min_(c) += lo(c);
      sum_max_(c) += hi(c);
      ++sequences_(c);
    }
    return;
  }
  // Z-score: this sequence's count, mean and squared deviations (two passes),
  // merged into the running totals with Chan, Golub & LeVeque's update.
  Eigen::Matrix<int64_t, Eigen::Dynamic, 1> nb = Eigen::Matrix<int64_t, Eigen::Dynamic, 1>::Zero(d);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d), m2b = Eigen::VectorXd::Zero(d);
  for (Eigen::Index t = 0; t < n; ++t) {
    const double* x = sequence.row(t).data();
    for (Eigen::Index c = 0; c < d; ++c) {
      if (std::isnan(x[c])) continue;
      sum(c) += x[c];
      ++nb(c);
    }
  }
  Eigen::VectorXd mb(d);
  for (Eigen::Index c = 0; c < d; ++c) mb(c) = nb(c) > 0 ? sum(c) / static_cast<double>(nb(c)) : 0;
  for (Eigen::Index t = 0; t < n; ++t) {
    const double* x = sequence.row(t).data();
    for (Eigen::Index c = 0; c < d; ++c) {
      if (std::isnan(x[c])) continue;
      const double dev = x[c] - mb(c);
      m2b(c) += dev * dev;
    }
  }
  for (Eigen::Index c = 0; c < d; ++c) MergeMoments(c, nb(c), mb(c), m2b(c));
}

void ScalingFitter::MergeMoments(Eigen::Index c, int64_t nb, double mb, double m2b) {
  if (nb == 0) return;
  const double na = static_cast<double>(count_(c)), nbc = static_cast<double>(nb);
  const double total = na + nbc;
  const double delta = mb - mean_(c);
  mean_(c) += delta * nbc / total;
  m2_(c) += m2b + delta * delta * na * nbc / total;
  count_(c) += nb;
}

void ScalingFitter::Merge(const ScalingFitter& other) {
  if (other.type_ != type_ || other.num_channels_ != num_channels_) {
    throw InvalidArgument(
        fmt::format("scaling fit: cannot merge a {} fitter of {} channels into a "
                    "{} fitter of {}",
                    ToString(other.type_), other.num_channels_, ToString(type_), num_channels_));
  }
  if (type_ == ScalingType::kMinMax) {
    sum_min_ += other.sum_min_;
    sum_max_ += other.sum_max_;
    sequences_ += other.sequences_;
    return;
  }
  for (Eigen::Index c = 0; c < num_channels_; ++c) {
    MergeMoments(c, other.count_(c), other.mean_(c), other.m2_(c));
  }
}

std::string ScalingFitter::ToBytes() const {
  std::string out;
  PutInt(out, type_ == ScalingType::kMinMax ? 0 : 1);
  PutInt(out, num_channels_);
  for (const Eigen::VectorXd* v : {&sum_min_, &sum_max_, &mean_, &m2_}) {
    PutArray(out, v->data(), v->size());
  }
  for (Eigen::Index c = 0; c < num_channels_; ++c) {
    PutInt(out, sequences_(c));
    PutInt(out, count_(c));
  }
  return out;
}

ScalingFitter ScalingFitter::FromBytes(std::string_view bytes) {
  ChunkReader in(bytes);
  const int64_t type = in.Int(), channels = in.Int();
  if ((type != 0 && type != 1) || channels < 0 || channels > (int64_t{1} << 31)) {
    ChunkReader::Mismatch();
  }
  ScalingFitter f(type == 0 ? ScalingType::kMinMax : ScalingType::kZScore,
                  static_cast<Eigen::Index>(channels));
  for (Eigen::VectorXd* v : {&f.sum_min_, &f.sum_max_, &f.mean_, &f.m2_}) {
    in.Array(v->data(), v->size());
  }
  for (Eigen::Index c = 0; c < f.num_channels_; ++c) {
    f.sequences_(c) = static_cast<int>(in.Int());
    f.count_(c) = in.Int();
  }
  in.End();
  return f;
}

Scaling ScalingFitter::Finish() const {
  Scaling s;
  s.type = type_;
  s.offset.resize(num_channels_);
  s.scale.resize(num_channels_);
  for (Eigen::Index c = 0; c < num_channels_; ++c) {
    const bool empty = type_ == ScalingType::kMinMax ? sequences_(c) == 0 : count_(c) == 0;
    if (empty) {
      throw InvalidArgument(fmt::format(
          "scaling fit: channel {} has no value in the training sequences (all NaN or no "
          "frames), expected at least one",
          c));
    }
    double spread = 0.0;
    if (type_ == ScalingType::kMinMax) {
      const double k = static_cast<double>(sequences_(c));
      s.offset(c) = sum_min_(c) / k;
      spread = sum_max_(c) / k - s.offset(c);
    } else {
      s.offset(c) = mean_(c);
      spread = std::sqrt(m2_(c) / static_cast<double>(count_(c)));
    }
    // A constant channel would divide by zero: keep it at x - offset instead.
    s.scale(c) = spread > 0 ? spread : 1.0;
  }
  Validate(s);
  return s;
}

Scaling FitScaling(ScalingType type, std::span<const TimeSeries> sequences) {
  if (sequences.empty()) {
    throw InvalidArgument("scaling fit: expected at least one training sequence, found none");
  }
  ScalingFitter fitter(type, sequences.front().num_channels());
  for (size_t i = 0; i < sequences.size(); ++i) {
    if (sequences[i].num_channels() != fitter.num_channels()) {
      throw InvalidArgument(
          fmt::format("scaling fit: sequence {} has {} channels, expected {} (as sequence 0)", i,
                      sequences[i].num_channels(), fitter.num_channels()));
    }
    fitter.Add(sequences[i].frames());
  }
  return fitter.Finish();
}

void ApplyScaling(const Scaling& scaling, std::span<const double> in, std::span<double> out) {
  const Eigen::Index d = scaling.num_channels();
  CheckChannelCount("scaling", static_cast<Eigen::Index>(in.size()), d);
  CheckChannelCount("scaling output", static_cast<Eigen::Index>(out.size()), d);
  const double* offset = scaling.offset.data();
  const double* scale = scaling.scale.data();
  for (Eigen::Index c = 0; c < d; ++c) out[c] = (in[c] - offset[c]) / scale[c];
}

FrameMatrix ApplyScaling(const Scaling& scaling, const Eigen::Ref<const FrameMatrix>& frames) {
  Validate(scaling);
  const Eigen::Index d = scaling.num_channels();
  CheckChannelCount("scaling", frames.cols(), d);
  FrameMatrix out(frames.rows(), d);
  const double* offset = scaling.offset.data();
  const double* scale = scaling.scale.data();
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    const double* x = frames.row(t).data();
    double* y = out.row(t).data();
    for (Eigen::Index c = 0; c < d; ++c) y[c] = (x[c] - offset[c]) / scale[c];
  }
  return out;
}

TimeSeries ApplyScaling(const Scaling& scaling, const TimeSeries& series) {
  return internal::WithFrames(series, ApplyScaling(scaling, series.frames()));
}

FrameMatrix InvertScaling(const Scaling& scaling, const Eigen::Ref<const FrameMatrix>& frames) {
  Validate(scaling);
  const Eigen::Index d = scaling.num_channels();
  CheckChannelCount("inverse scaling", frames.cols(), d);
  FrameMatrix out(frames.rows(), d);
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    const double* x = frames.row(t).data();
    double* y = out.row(t).data();
    for (Eigen::Index c = 0; c < d; ++c) y[c] = x[c] * scaling.scale(c) + scaling.offset(c);
  }
  return out;
}

}  // namespace apprentice::signal
