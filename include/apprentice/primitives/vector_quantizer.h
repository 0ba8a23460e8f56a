// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A vector quantizer: continuous frames -> symbols 0 ... K - 1, the index of
/// the nearest of K centres (codebook vectors), so that a discrete HMM
/// (models::CategoricalEmission) can model continuous features. The centres
/// are usually fitted by k-means (signal/kmeans.h) on training sequences.
///
/// - Nearest = smallest squared Euclidean distance; ties -> the lowest index.
/// - A frame with a missing value (NaN) -- or an infinite one, which has no
///   nearest centre -- gets the missing symbol -1, which CategoricalEmission
///   treats as unobserved (likelihood 1).
/// - Fitting uses only the complete (all finite) frames of the sequences.
///
/// Quantize on raw channels weights them by their units: scale them first
/// (signal/scaling.h) when they are not commensurable.
///
/// The JSON form, for model files (K rows of D numbers):
/// @code{.json}
///   {"centers": [[0.0, 1.5], [2.0, -1.0], [4.0, 0.5]]}
/// @endcode

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/io/json.h"
#include "apprentice/signal/kmeans.h"

namespace apprentice::primitives {

class VectorQuantizer {
 public:
  /// The symbol of a frame with a missing or infinite value
  /// (= models::CategoricalEmission::kMissing).
  static constexpr int32_t kMissing = -1;

  /// @throws InvalidArgument unless K >= 1, D >= 1, K < 2^3^1 and every entry is finite.
  explicit VectorQuantizer(FrameMatrix centers);

  /// K, the number of symbols.
  Eigen::Index num_symbols() const { return centers_.rows(); }
  /// D, the channels of a frame.
  Eigen::Index num_channels() const { return centers_.cols(); }
  /// K x D, row s = the centre of symbol s.
  const FrameMatrix& centers() const { return centers_; }

  /// The symbol of one frame (the streaming form: no allocation, no latency).
  /// @throws InvalidArgument for a frame of the wrong size.
  int32_t Quantize(std::span<const double> frame) const;
  /// The symbol of every frame, in order.
  /// @throws InvalidArgument for a channel-count mismatch.
  std::vector<int32_t> Quantize(const Eigen::Ref<const FrameMatrix>& frames) const;
  /// The same on a series' frames.
  std::vector<int32_t> Quantize(const TimeSeries& series) const;

 private:
  FrameMatrix centers_;
};

/// k-means (signal::KMeans with `options`) on the complete frames of all
/// `sequences`, taken in order.
/// @throws InvalidArgument for no sequences, differing channel counts, fewer
///   complete frames than clusters, and as signal::KMeans.
VectorQuantizer FitVectorQuantizer(std::span<const TimeSeries> sequences,
                                   const signal::KMeansOptions& options);

/// {"centers": [[...], ...]}.
io::Json VectorQuantizerToJson(const VectorQuantizer& quantizer);
/// Parses and validates the JSON form; unknown members are refused.
/// @throws InputError at the offending pointer, e.g. `m.json:/centers/2: expected an
///   array of 3 numbers, found 2` (as io::JsonValue reports it).
VectorQuantizer VectorQuantizerFromJson(const io::JsonValue& json);

}  // namespace apprentice::primitives
