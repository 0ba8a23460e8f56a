// SPDX-License-Identifier: Apache-2.0
#include "apprentice/primitives/vector_quantizer.h"

#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::primitives {
namespace {

bool Finite(const double* frame, Eigen::Index d) {
  for (Eigen::Index c = 0; c < d; ++c) {
    if (!std::isfinite(frame[c])) return false;
  }
  return true;
}

}  // namespace

VectorQuantizer::VectorQuantizer(FrameMatrix centers) : centers_(std::move(centers)) {
  if (centers_.rows() < 1 || centers_.cols() < 1) {
    throw InvalidArgument(fmt::format(
        "vector quantizer: expected at least 1 centre of at least 1 channel, found {} × {}",
        centers_.rows(), centers_.cols()));
  }
  if (centers_.rows() > std::numeric_limits<int32_t>::max()) {
    throw InvalidArgument(fmt::format(
        "vector quantizer: expected fewer than 2^31 centres, found {}", centers_.rows()));
  }
  for (Eigen::Index k = 0; k < centers_.rows(); ++k) {
    for (Eigen::Index c = 0; c < centers_.cols(); ++c) {
      if (!std::isfinite(centers_(k, c))) {
        throw InvalidArgument(
            fmt::format("vector quantizer centre {} channel {}: expected a finite value, found {}",
                        k, c, centers_(k, c)));
      }
    }
  }
}

int32_t VectorQuantizer::Quantize(std::span<const double> frame) const {
  if (static_cast<Eigen::Index>(frame.size()) != num_channels()) {
    throw InvalidArgument(fmt::format("vector quantizer: expected a frame of {} values, found {}",
                                      num_channels(), frame.size()));
  }
  // A missing value has no distance: the frame is the missing symbol, which
  // CategoricalEmission marginalises out.
  if (!Finite(frame.data(), num_channels())) return kMissing;
  return static_cast<int32_t>(signal::NearestCenter(centers_, frame.data()));
}

std::vector<int32_t> VectorQuantizer::Quantize(const Eigen::Ref<const FrameMatrix>& frames) const {
  if (frames.cols() != num_channels()) {
    throw InvalidArgument(fmt::format("vector quantizer: expected {} channels, found {}",
                                      num_channels(), frames.cols()));
  }
  std::vector<int32_t> symbols(static_cast<size_t>(frames.rows()));
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    symbols[static_cast<size_t>(t)] =
        Quantize(std::span<const double>(frames.row(t).data(), static_cast<size_t>(frames.cols())));
  }
  return symbols;
}

std::vector<int32_t> VectorQuantizer::Quantize(const TimeSeries& series) const {
  return Quantize(series.frames());
}

VectorQuantizer FitVectorQuantizer(std::span<const TimeSeries> sequences,
                                   const signal::KMeansOptions& options) {
  signal::Validate(options);
  if (sequences.empty()) {
    throw InvalidArgument(
        "vector quantizer fit: expected at least one training sequence, found "
        "none");
  }
  const Eigen::Index d = sequences.front().num_channels();
  Eigen::Index complete = 0;
  for (size_t i = 0; i < sequences.size(); ++i) {
    if (sequences[i].num_channels() != d) {
      throw InvalidArgument(fmt::format(
          "vector quantizer fit: sequence {} has {} channels, expected {} (as sequence 0)", i,
          sequences[i].num_channels(), d));
    }
    const FrameMatrix& x = sequences[i].frames();
    for (Eigen::Index t = 0; t < x.rows(); ++t) complete += Finite(x.row(t).data(), d) ? 1 : 0;
  }
  if (complete < options.clusters) {
    throw InvalidArgument(fmt::format(
        "vector quantizer fit: {} complete frames for {} clusters, expected at least as many",
        complete, options.clusters));
  }
  // Only complete frames are clustered, in sequence order.
  FrameMatrix points(complete, d);
  Eigen::Index row = 0;
  for (const TimeSeries& s : sequences) {
    const FrameMatrix& x = s.frames();
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      if (Finite(x.row(t).data(), d)) points.row(row++) = x.row(t);
    }
  }
  return VectorQuantizer(signal::KMeans(points, options).centers);
}

io::Json VectorQuantizerToJson(const VectorQuantizer& quantizer) {
  io::Json j = io::Json::object();
  j["centers"] = io::MatrixToJson(quantizer.centers(), "vector quantizer centres");
  return j;
}

VectorQuantizer VectorQuantizerFromJson(const io::JsonValue& json) {
  json.CheckKeys({"centers"});
  const io::JsonValue centers = json.At("centers");
  const size_t k = centers.ArraySize();
  if (k == 0) centers.Fail("expected at least 1 centre, found an empty array");
  const size_t d = centers.At(0).ArraySize();
  if (d == 0) centers.At(0).Fail("expected at least 1 channel, found an empty array");
  // Matrix() checks every row has d finite numbers and names the offending one.
  return VectorQuantizer(
      centers.Matrix(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(d)));
}

}  // namespace apprentice::primitives
