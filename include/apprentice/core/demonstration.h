// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// One recorded demonstration: who, which trial, free metadata, named streams
/// and label tracks at several levels.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "apprentice/core/labels.h"
#include "apprentice/core/time_series.h"

namespace apprentice {

/// One demonstration of a task by one subject.
///
/// Conventions: `streams` keeps the order of the dataset index; the first
/// stream is the *primary* stream, and every label track is on its frame axis
/// (label files in seconds are converted with the primary stream's times).
/// `labels` maps a level name ("primitive", "operation", "process",
/// "gesture") to a per-frame track whose ids index the dataset's vocabulary
/// of that level.
struct Demonstration {
  std::string id;                ///< Unique within a dataset.
  std::string subject;           ///< Who demonstrated; empty = unknown.
  std::optional<int32_t> trial;  ///< Trial index (JIGSAWS-style supertrial), if known.
  std::map<std::string, std::string> metadata;  ///< object, operation, process, location ...
  std::vector<std::pair<std::string, TimeSeries>> streams;
  std::map<std::string, LabelTrack> labels;

  /// The stream called `name`. @throws InvalidArgument if absent.
  const TimeSeries& stream(const std::string& name) const;
  /// The first stream. @throws InvalidArgument if there is none.
  const TimeSeries& primary_stream() const;
  /// The track of `level`, or nullptr.
  const LabelTrack* FindLabels(const std::string& level) const;
  /// A metadata value, or nullptr.
  const std::string* FindMetadata(const std::string& key) const;
};

}  // namespace apprentice
