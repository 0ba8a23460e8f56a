// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Segment label files: a header `start,end,label`, one segment per row,
/// `end` exclusive, in seconds or frames as the dataset index declares.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/labels.h"
#include "apprentice/core/time_series.h"

namespace apprentice::io {

enum class LabelUnits { kSeconds, kFrames };

/// "s" or "frames".
std::string_view ToString(LabelUnits units);
/// @throws InvalidArgument unless "s" or "frames".
LabelUnits ParseLabelUnits(std::string_view text);

/// One row of a label file as written, before it is resolved against a
/// vocabulary and a stream.
struct RawSegment {
  double start = 0;
  double end = 0;
  std::string label;
  int64_t line = 0;          ///< 1-based line in the file.
  int64_t start_column = 0;  ///< Columns of the fields, for diagnostics.
  int64_t end_column = 0;
  int64_t label_column = 0;
};

/// Parses a label file's text. Checks the header, the field count, numbers
/// (integers >= 0 for frames), start < end and a non-empty label.
/// @throws InputError at file:line:column.
std::vector<RawSegment> ParseLabelCsv(std::string_view content, std::string_view file,
                                      LabelUnits units);

/// Converts raw segments to frame segments of `stream` (seconds: the frames
/// whose time t satisfies start <= t < end). Labels must be in `vocabulary`
/// unless `grow_vocabulary` is set, in which case new labels are added.
/// @throws InputError at file:line:column for a label outside the
///   vocabulary, a segment beyond the stream's end, a segment that covers no
///   frame, or segments out of order or overlapping.
Segments ResolveSegments(const std::vector<RawSegment>& raw, std::string_view file,
                         LabelUnits units, const TimeSeries& stream, LabelVocabulary& vocabulary,
                         bool grow_vocabulary);

/// A label file's text for `segments` in frames (`end` exclusive).
std::string FormatLabelCsv(const Segments& segments, const LabelVocabulary& vocabulary);

}  // namespace apprentice::io
