// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Frame features for action recognition on robot kinematics (JIGSAWS-style
/// channel names `<arm>_<quantity>`, io/importers.h): the seed 001 section 4.3
/// preprocessing written as a features::Pipeline specification (select, median
/// 7 twice, Gaussian filter, scaling fitted on training trials only), feature
/// *sets* chosen by channel-name patterns, optional per-trial normalisation
/// (each trial centred / z-scored with its own statistics; not in seed 001)
/// and optional temporal context (frames at offsets +/-k appended to each frame).
///
/// @code
///   recognition::FeatureOptions f{.set = "seed001", .scaling = "min-max"};
///   recognition::FrameFeatures features = recognition::FitFrameFeatures(dataset, train, f);
///   FrameMatrix x = features.Apply(dataset[i]);   // T x features.dimension()
/// @endcode
///
/// Velocities: JIGSAWS records the slave and master linear and rotational
/// velocities, so the sets use those measured channels; the pipeline's
/// "velocity" step (time differences, seed 001 section 4.3) is added only for sets
/// whose names end in "+dpos" (differences of the positions).

#include <cstdint>
#include <string>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/time_series.h"
#include "apprentice/features/pipeline.h"
#include "apprentice/io/json.h"

namespace apprentice::recognition {

/// How frames become features.
struct FeatureOptions {
  /// A feature set (FeatureSetNames()): "seed001" (20 slave-arm channels:
  /// positions 3+3, linear velocities 3+3, rotational velocities 3+3, gripper
  /// angles 1+1), "slave" (+ slave rotation matrices, 38), "slave+master"
  /// (seed001 + the same 20 master-arm channels, 40), "all" (all 76); a
  /// "+dpos" suffix appends time-difference velocities of the positions.
  std::string set = "seed001";
  std::string scaling = "min-max";  ///< "min-max" (seed 001 section 4.3), "z-score" or "none".
  int median_window = 7;  ///< seed 001 section 4.3: length 7, applied twice; 0 = no median.
  int median_repeat = 2;
  double gaussian_sigma = 2.0;  ///< Frames; 0 = no Gaussian filter.
  /// Temporal context: for every k, the (scaled) frames t - k and t + k are
  /// appended to frame t (edges clamped), in that order. Empty = none.
  std::vector<int> context_offsets;
  /// Per-trial normalisation after the pipeline (after the global scaling,
  /// before the context stacking): "none", "center" (subtract the trial's own
  /// mean per channel) or "z-score" (also divide by the trial's own standard
  /// deviation). It uses only the trial's own kinematics, labelled or not -- an
  /// offline recogniser has the whole unlabelled trial -- and no label. Not in
  /// seed 001 (section 4.3 scales with training statistics only): an ablation for
  /// leave-one-user-out, where the held-out user works elsewhere in the
  /// workspace and at another speed.
  std::string trial_normalisation = "none";
  /// Channel-name patterns (features::MatchGlob on the pipeline's output
  /// names) that trial_normalisation applies to; empty = every channel.
  std::vector<std::string> trial_normalisation_channels;
  std::string stream;  ///< Stream to read; empty = the primary stream.
};

/// The known feature sets, in documentation order.
std::vector<std::string> FeatureSetNames();

/// Channel-name patterns (features::MatchGlob) of a feature set, without the
/// "+dpos" suffix handling. @throws InvalidArgument for an unknown set.
std::vector<std::string> FeatureSetPatterns(const std::string& set);

/// The pipeline specification (a JSON array of steps) of `options`.
/// @throws InvalidArgument for an unknown set or scaling or a bad window.
io::Json FeaturePipelineSpec(const FeatureOptions& options);

/// A fitted feature transform: the pipeline fitted on training trials plus
/// the per-trial normalisation and the temporal-context stacking. Move-only; Apply is const and
/// thread-safe.
class FrameFeatures {
 public:
  /// @throws InvalidArgument when trial_normalisation_channels match no
  ///   output channel of the pipeline.
  FrameFeatures(features::Pipeline pipeline, FeatureOptions options);
  FrameFeatures(FrameFeatures&&) noexcept = default;
  FrameFeatures& operator=(FrameFeatures&&) noexcept = default;

  /// Features of every frame of `demonstration` (T x dimension()).
  FrameMatrix Apply(const Demonstration& demonstration) const;
  /// Features of a series with the pipeline's input channels.
  FrameMatrix Apply(const TimeSeries& series) const;
  Eigen::Index dimension() const;
  const features::Pipeline& pipeline() const { return pipeline_; }
  const FeatureOptions& options() const { return options_; }
  /// {"options": {...}, "pipeline": PipelineToJson(...)} for result files.
  io::Json ToJson() const;

 private:
  features::Pipeline pipeline_;
  FeatureOptions options_;
  std::vector<Eigen::Index> normalised_columns_;  ///< Columns trial_normalisation changes.
};

/// Fits the feature pipeline on the demonstrations `train` of `dataset`
/// (seed 001 section 4.3: the scaling's minima and maxima come from training
/// sequences only). @throws InvalidArgument / InputError when the set's
/// patterns match no channel of the stream, or a trial is too short.
FrameFeatures FitFrameFeatures(const Dataset& dataset, const std::vector<size_t>& train,
                               const FeatureOptions& options);

/// Appends frames at offsets +/-k (edge-clamped) to every frame of `frames`.
FrameMatrix StackContext(const FrameMatrix& frames, const std::vector<int>& offsets);

/// The trial normalisations FeatureOptions::trial_normalisation accepts.
std::vector<std::string> TrialNormalisationNames();

/// Per-trial normalisation of `frames` (one trial, T x D) in the columns
/// `columns`: "center" subtracts each column's mean over the trial's T frames,
/// "z-score" also divides by its population standard deviation (a constant
/// column is only centred); "none" returns `frames`.
/// @throws InvalidArgument for another mode or a column out of range.
FrameMatrix NormaliseTrial(const FrameMatrix& frames, const std::string& mode,
                           const std::vector<Eigen::Index>& columns);

/// FeatureOptions as JSON (for result files and cache keys).
io::Json FeatureOptionsToJson(const FeatureOptions& options);
/// FeatureOptionsToJson's object read back (a model file's, svm_hmm_recognizer.h).
/// @throws InputError at the JSON Pointer of the first bad member (unknown
///   member, set, scaling or trial normalisation, a context offset < 1).
FeatureOptions FeatureOptionsFromJson(const io::JsonValue& json);

}  // namespace apprentice::recognition
