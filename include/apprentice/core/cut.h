// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Cutting a dataset of long, per-frame labelled recordings (JIGSAWS trials)
/// into one demonstration per labelled segment, for methods that learn from
/// isolated demonstrations with a class (seed 002's imitation; docs/formats.md,
/// "Cutting a dataset into segments").

#include <cstdint>
#include <string>

#include "apprentice/core/dataset.h"

namespace apprentice {

/// Options of CutDataset.
struct CutOptions {
  std::string level;  ///< The label level whose segments become demonstrations.
  /// A segment is kept only when every stream's cut holds at least this many
  /// frames (>= 1; default 2, the fewest a resampling can interpolate).
  int64_t min_frames = 2;
  std::string label_key = "class";  ///< Metadata key set to the segment's label.
};

/// What CutDataset made.
struct CutResult {
  Dataset dataset;
  int64_t segments = 0;       ///< Segments of the level found (kept + too short).
  int64_t too_short = 0;      ///< Skipped: some stream's cut had fewer than min_frames.
  int64_t without_level = 0;  ///< Source demonstrations without a track of the level.
};

/// One demonstration per maximal run of one label of `options.level`
/// (Segments::FromTrack; unlabelled frames are gaps): id
/// `<source id>_<NNN>` (NNN = the segment's 1-based position in its source,
/// counting skipped segments too, at least three digits), the subject, trial
/// and metadata of the source, metadata `label_key` = the label (replacing a
/// value there), `source` = the source id, `source_begin` and `source_end` =
/// the segment's primary-stream frames [begin, end). The primary stream is
/// cut at those frames; every other stream by time, keeping its frames with
/// times in [time(begin), time(end)) of the primary stream (so streams at
/// other rates stay synchronised); every label level is cut with the primary
/// stream. Times are kept (a segment starts where it was recorded).
/// The dataset's name gains "-<level>"; definitions and vocabularies are kept.
/// @throws InvalidArgument for an empty level, a level the dataset lacks
///   (naming the known ones), min_frames < 1, or when no segment is kept
///   (saying how many were too short).
CutResult CutDataset(const Dataset& dataset, const CutOptions& options);

}  // namespace apprentice
