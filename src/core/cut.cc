// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/cut.h"

#include <algorithm>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"

namespace apprentice {

CutResult CutDataset(const Dataset& dataset, const CutOptions& options) {
  if (options.level.empty()) throw InvalidArgument("cut: expected a label level, found \"\"");
  if (options.label_key.empty()) {
    throw InvalidArgument("cut: expected a metadata key for the label, found \"\"");
  }
  if (options.min_frames < 1) {
    throw InvalidArgument(
        fmt::format("cut: min frames: expected >= 1, found {}", options.min_frames));
  }
  const LabelVocabulary& vocabulary = dataset.vocabulary(options.level);
  CutResult result;
  std::vector<Demonstration> pieces;
  for (const Demonstration& source : dataset.demonstrations()) {
    const LabelTrack* track = source.FindLabels(options.level);
    if (track == nullptr) {
      ++result.without_level;
      continue;
    }
    const TimeSeries& primary = source.primary_stream();
    const Segments segments = Segments::FromTrack(*track);
    for (size_t k = 0; k < segments.size(); ++k) {
      const Segment& s = segments[k];
      ++result.segments;
      const double t0 = primary.Time(s.start), t1 = primary.Time(s.end);
      Demonstration piece;
      piece.id = fmt::format("{}_{:03d}", source.id, k + 1);
      piece.subject = source.subject;
      piece.trial = source.trial;
      piece.metadata = source.metadata;
      piece.metadata[options.label_key] = vocabulary.Name(s.label);
      piece.metadata["source"] = source.id;
      piece.metadata["source_begin"] = fmt::format("{}", s.start);
      piece.metadata["source_end"] = fmt::format("{}", s.end);
      bool enough = true;
      for (size_t i = 0; i < source.streams.size() && enough; ++i) {
        const TimeSeries& series = source.streams[i].second;
        // The primary stream by frames (exactly the labelled run), the others
        // by the run's time span: [t0, t1) holds the frames recorded during it.
        const int64_t begin = i == 0 ? s.start : series.FrameAtOrAfter(t0);
        const int64_t end = i == 0 ? s.end : std::max(begin, series.FrameAtOrAfter(t1));
        if (end - begin < options.min_frames) {
          enough = false;
          break;
        }
        piece.streams.emplace_back(source.streams[i].first, series.Slice(begin, end));
      }
      if (!enough) {
        ++result.too_short;
        continue;
      }
      for (const auto& [level, labels] : source.labels) {
        const auto& ids = labels.labels();
        piece.labels.emplace(
            level, LabelTrack(std::vector<int32_t>(ids.begin() + s.start, ids.begin() + s.end)));
      }
      pieces.push_back(std::move(piece));
    }
  }
  if (pieces.empty()) {
    throw InvalidArgument(fmt::format(
        "cut: no segment of level {} kept: {} found, {} with a stream of fewer than {} frames "
        "(--min-frames), {} demonstrations without the level",
        options.level, result.segments, result.too_short, options.min_frames,
        result.without_level));
  }
  result.dataset =
      Dataset(dataset.name().empty() ? options.level : dataset.name() + "-" + options.level,
              dataset.streams(), dataset.vocabularies(), std::move(pieces));
  return result;
}

}  // namespace apprentice
