// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Per-channel affine scaling x' = (x - offset) / scale, fitted on training
/// sequences and applied unchanged to new data (recognition, streaming), so
/// the parameters are stored with a model.
///
/// - **Min-max** (seed 001 section 4.3): the minimum and maximum of each channel are
///   found for each training sequence, then averaged over the sequences:
///   offset = mean of the per-sequence minima, scale = mean of the maxima -
///   offset, so x' = (x - x_min) / (x_max - x_min). New data can fall outside
///   [0, 1]; nothing is clipped.
/// - **Z-score**: offset = mean, scale = population standard deviation
///   (ddof = 0, numpy.nanstd), pooled over all frames of all training
///   sequences (sklearn.preprocessing.StandardScaler).
///
/// Fitting ignores NaN; a sequence in which a channel is entirely NaN does not
/// count for that channel's min-max averages. A zero range or standard
/// deviation gives scale 1 (x' = x - offset, no NaN or infinity). Applying
/// keeps NaN as NaN.
///
/// The JSON form, for model files (io/signal_file.h reads and writes it from
/// the member list of Describe):
/// @code{.json}
///   {"type": "min_max", "offset": [0.1, -2.0], "scale": [1.5, 4.0]}
/// @endcode

#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"

namespace apprentice::signal {

enum class ScalingType {
  kMinMax,  ///< "min_max"
  kZScore,  ///< "z_score"
};

/// "min_max" or "z_score".
std::string_view ToString(ScalingType type);

/// Fitted scaling parameters, one entry per channel.
struct Scaling {
  ScalingType type = ScalingType::kMinMax;
  Eigen::VectorXd offset;  ///< Finite: the averaged minimum, or the mean.
  Eigen::VectorXd scale;   ///< Finite and > 0: the averaged range, or the standard deviation.

  Eigen::Index num_channels() const { return offset.size(); }
};

/// @throws InvalidArgument for sizes that differ, a non-finite offset or a
///   scale that is not positive and finite.
void Validate(const Scaling& scaling);

/// Accumulates training sequences one at a time (in a fixed order, so the fit
/// is deterministic), e.g. the streams of a dataset's training demonstrations.
/// @code
///   signal::ScalingFitter fitter(signal::ScalingType::kMinMax, 12);
///   for (const auto& demo : train) fitter.Add(demo.streams[0].frames());
///   signal::Scaling s = fitter.Finish();
/// @endcode
class ScalingFitter {
 public:
  /// @throws InvalidArgument for a negative channel count.
  ScalingFitter(ScalingType type, Eigen::Index num_channels);

  /// Adds one training sequence (any number of frames, NaN ignored).
  /// @throws InvalidArgument for a wrong channel count.
  void Add(const Eigen::Ref<const FrameMatrix>& sequence);
  /// Adds the sums of another fitter, as if its sequences had been added
  /// after these (min-max: the sums of minima and maxima; z-score: Chan et
  /// al.'s merge, the update Add uses per sequence). Merging fitters of
  /// fixed chunks in chunk order gives the same bits wherever the chunks
  /// were summed (a distributed fit, docs/distributed.md).
  /// @throws InvalidArgument for another type or channel count.
  void Merge(const ScalingFitter& other);
  /// The sums as bytes (core/chunk_exchange.h), and back.
  /// @throws Error (FromBytes) for bytes that are not a fitter's.
  std::string ToBytes() const;
  static ScalingFitter FromBytes(std::string_view bytes);
  /// The fitted parameters.
  /// @throws InvalidArgument naming a channel that has no non-NaN value in any
  ///   sequence.
  Scaling Finish() const;

  Eigen::Index num_channels() const { return num_channels_; }

 private:
  // Adds nb values of channel c with mean mb and squared deviations m2b.
  void MergeMoments(Eigen::Index c, int64_t nb, double mb, double m2b);

  ScalingType type_;
  Eigen::Index num_channels_;
  // Min-max: sums of per-sequence minima and maxima, and how many sequences
  // had a value. Z-score: count, mean and sum of squared deviations (Chan et
  // al.'s pairwise update, one sequence at a time).
  Eigen::VectorXd sum_min_, sum_max_, mean_, m2_;
  Eigen::VectorXi sequences_;
  Eigen::Matrix<int64_t, Eigen::Dynamic, 1> count_;
};

/// Fits on `sequences` (all with the same channels).
/// @throws InvalidArgument for no sequences, differing channel counts, or a
///   channel without any value.
Scaling FitScaling(ScalingType type, std::span<const TimeSeries> sequences);

/// (x - offset) / scale for every frame.
/// @throws InvalidArgument for invalid parameters or a channel-count mismatch.
FrameMatrix ApplyScaling(const Scaling& scaling, const Eigen::Ref<const FrameMatrix>& frames);
/// The same on a series: same channels and time axis.
TimeSeries ApplyScaling(const Scaling& scaling, const TimeSeries& series);
/// One frame (the streaming form, no latency): out[c] = (in[c] - offset[c]) / scale[c].
/// `in` and `out` may be the same. For speed the parameters are not validated
/// again here: call Validate once (fitted and parsed parameters already are).
/// @throws InvalidArgument for wrong sizes.
void ApplyScaling(const Scaling& scaling, std::span<const double> in, std::span<double> out);
/// The inverse, x = x'*scale + offset (e.g. to report generated trajectories in
/// the original units). @throws like ApplyScaling.
FrameMatrix InvertScaling(const Scaling& scaling, const Eigen::Ref<const FrameMatrix>& frames);

/// The members of the JSON form, once, for any archive `a` of io/archive.h:
/// "type" (by name), "offset" (finite) and "scale" (one positive number per
/// offset).
template <class A>
void Describe(A& a, Scaling& s) {
  a.Choice("type", s.type,
           {std::pair{ToString(ScalingType::kMinMax), ScalingType::kMinMax},
            std::pair{ToString(ScalingType::kZScore), ScalingType::kZScore}});
  a.Vector("offset", s.offset, {.what = "scaling offset"});
  a.Vector("scale", s.scale, {.what = "scaling scale", .size = s.offset.size(), .positive = true});
}

}  // namespace apprentice::signal
