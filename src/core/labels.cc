// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/labels.h"

#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice {

LabelVocabulary::LabelVocabulary(std::vector<std::string> names) {
  for (auto& name : names) {
    if (Find(name)) {
      throw InvalidArgument(
          fmt::format("label \"{}\" appears twice in a vocabulary, expected unique labels", name));
    }
    Add(name);
  }
}

int32_t LabelVocabulary::Add(std::string_view name) {
  if (name.empty()) throw InvalidArgument("empty label name, expected a non-empty label");
  if (auto id = Find(name)) return *id;
  const auto id = static_cast<int32_t>(names_.size());
  names_.emplace_back(name);
  ids_.emplace(names_.back(), id);
  return id;
}

std::optional<int32_t> LabelVocabulary::Find(std::string_view name) const {
  auto it = ids_.find(std::string(name));
  if (it == ids_.end()) return std::nullopt;
  return it->second;
}

int32_t LabelVocabulary::Id(std::string_view name) const {
  if (auto id = Find(name)) return *id;
  std::string known;
  for (const auto& n : names_) known += (known.empty() ? "" : ", ") + n;
  throw InvalidArgument(fmt::format("label \"{}\" is not in the vocabulary, expected one of: {}",
                                    name, known.empty() ? "(empty vocabulary)" : known));
}

const std::string& LabelVocabulary::Name(int32_t id) const {
  if (id < 0 || id >= size()) {
    throw InvalidArgument(fmt::format("label id {} outside the vocabulary's [0, {})", id, size()));
  }
  return names_[static_cast<size_t>(id)];
}

LabelTrack::LabelTrack(int64_t num_frames)
    : labels_(static_cast<size_t>(num_frames < 0 ? 0 : num_frames), kUnlabelled) {
  if (num_frames < 0) throw InvalidArgument("LabelTrack: negative frame count");
}

LabelTrack::LabelTrack(std::vector<int32_t> labels) : labels_(std::move(labels)) {
  for (size_t t = 0; t < labels_.size(); ++t) {
    if (labels_[t] < kUnlabelled) {
      throw InvalidArgument(
          fmt::format("LabelTrack: frame {} has label id {}, expected ≥ -1", t, labels_[t]));
    }
  }
}

void LabelTrack::CheckIds(int32_t vocabulary_size) const {
  for (size_t t = 0; t < labels_.size(); ++t) {
    if (labels_[t] >= vocabulary_size) {
      throw InvalidArgument(fmt::format("frame {} has label id {}, expected < {} (vocabulary size)",
                                        t, labels_[t], vocabulary_size));
    }
  }
}

Segments::Segments(std::vector<Segment> segments, Options options)
    : segments_(std::move(segments)), options_(options) {
  for (size_t i = 0; i < segments_.size(); ++i) {
    const Segment& s = segments_[i];
    if (s.start < 0 || s.end <= s.start) {
      throw InvalidArgument(
          fmt::format("segment {} is [{}, {}), expected 0 ≤ start < end", i, s.start, s.end));
    }
    if (s.label < 0) {
      throw InvalidArgument(fmt::format("segment {} has label id {}, expected ≥ 0", i, s.label));
    }
    if (s.confidence && !(*s.confidence >= 0.0 && *s.confidence <= 1.0)) {
      throw InvalidArgument(fmt::format("segment {} has confidence {}, expected a value in [0, 1]",
                                        i, *s.confidence));
    }
    if (i > 0) {
      const Segment& p = segments_[i - 1];
      if (s.start < p.start) {
        throw InvalidArgument(
            fmt::format("segment {} starts at frame {} before segment {} at {}, expected segments "
                        "ordered by start",
                        i, s.start, i - 1, p.start));
      }
      if (!options_.allow_overlap && s.start < p.end) {
        throw InvalidArgument(fmt::format(
            "segment {} [{}, {}) overlaps segment {} [{}, {}), expected non-overlapping segments",
            i, s.start, s.end, i - 1, p.start, p.end));
      }
    }
  }
}

Segments Segments::FromTrack(const LabelTrack& track) {
  std::vector<Segment> out;
  const auto& l = track.labels();
  size_t t = 0;
  while (t < l.size()) {
    if (l[t] == kUnlabelled) {
      ++t;
      continue;
    }
    size_t e = t + 1;
    while (e < l.size() && l[e] == l[t]) ++e;
    out.push_back(Segment{static_cast<int64_t>(t), static_cast<int64_t>(e), l[t], std::nullopt});
    t = e;
  }
  return Segments(std::move(out));
}

LabelTrack Segments::ToTrack(int64_t num_frames) const {
  if (options_.allow_overlap) {
    throw InvalidArgument("Segments::ToTrack: overlapping segments have no frame-wise labelling");
  }
  if (num_frames < 0) {
    throw InvalidArgument(
        fmt::format("Segments::ToTrack: {} frames, expected a count ≥ 0", num_frames));
  }
  std::vector<int32_t> labels(static_cast<size_t>(num_frames), kUnlabelled);
  for (size_t i = 0; i < segments_.size(); ++i) {
    const Segment& s = segments_[i];
    if (s.end > num_frames) {
      throw InvalidArgument(fmt::format(
          "segment {} ends at frame {}, expected ≤ {} (the track length)", i, s.end, num_frames));
    }
    std::fill(labels.begin() + s.start, labels.begin() + s.end, s.label);
  }
  return LabelTrack(std::move(labels));
}

}  // namespace apprentice
