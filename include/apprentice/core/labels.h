// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Labels at any level (primitive, operation, process, gesture): a vocabulary
/// of names, per-frame label tracks and segment lists, with conversions.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace apprentice {

/// The label id of a frame that carries no label.
inline constexpr int32_t kUnlabelled = -1;

/// A bijection between label names and small integers 0..size()-1, in the
/// order names were added.
///
/// @code
///   LabelVocabulary v({"grasp", "pour"});
///   int32_t pour = v.Id("pour");        // 1
///   int32_t place = v.Add("place");     // 2 (Add returns the existing id if present)
/// @endcode
class LabelVocabulary {
 public:
  LabelVocabulary() = default;
  /// @throws InvalidArgument on an empty or duplicated name.
  explicit LabelVocabulary(std::vector<std::string> names);

  /// The id of `name`, adding it if new. @throws InvalidArgument if empty.
  int32_t Add(std::string_view name);
  std::optional<int32_t> Find(std::string_view name) const;
  /// @throws InvalidArgument naming the known labels if `name` is absent.
  int32_t Id(std::string_view name) const;
  /// @throws InvalidArgument if `id` is outside [0, size()).
  const std::string& Name(int32_t id) const;
  int32_t size() const { return static_cast<int32_t>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }

  friend bool operator==(const LabelVocabulary& a, const LabelVocabulary& b) {
    return a.names_ == b.names_;
  }

 private:
  std::vector<std::string> names_;
  std::unordered_map<std::string, int32_t> ids_;
};

/// One label id per frame (kUnlabelled where a frame has none).
class LabelTrack {
 public:
  LabelTrack() = default;
  /// `num_frames` unlabelled frames.
  explicit LabelTrack(int64_t num_frames);
  /// @throws InvalidArgument on an id below kUnlabelled.
  explicit LabelTrack(std::vector<int32_t> labels);

  int64_t num_frames() const { return static_cast<int64_t>(labels_.size()); }
  int32_t operator[](int64_t t) const { return labels_[static_cast<size_t>(t)]; }
  const std::vector<int32_t>& labels() const { return labels_; }
  /// @throws InvalidArgument if any id is >= vocabulary_size.
  void CheckIds(int32_t vocabulary_size) const;

  friend bool operator==(const LabelTrack&, const LabelTrack&) = default;

 private:
  std::vector<int32_t> labels_;
};

/// A labelled interval of frames [start, end) -- `end` is exclusive.
struct Segment {
  int64_t start = 0;
  int64_t end = 0;
  int32_t label = 0;
  std::optional<double> confidence;  ///< In [0, 1] when present.

  int64_t length() const { return end - start; }
  friend bool operator==(const Segment&, const Segment&) = default;
};

/// Options of Segments.
struct SegmentsOptions {
  bool allow_overlap = false;  ///< E.g. for candidate detections.
};

/// An ordered list of segments over one frame axis.
///
/// Invariants (checked on construction): 0 <= start < end, label >= 0,
/// confidence in [0, 1], ordered by start, and non-overlapping unless
/// `Options::allow_overlap` is set (e.g. for candidate detections).
class Segments {
 public:
  using Options = SegmentsOptions;

  Segments() = default;
  /// @throws InvalidArgument when an invariant fails, naming the segment.
  explicit Segments(std::vector<Segment> segments, Options options = {});

  /// Maximal runs of one label; unlabelled frames are gaps.
  static Segments FromTrack(const LabelTrack& track);
  /// Frame-wise labels over `num_frames` frames; frames outside every segment
  /// are kUnlabelled. @throws InvalidArgument if a segment ends past
  /// num_frames or the list allows overlap.
  LabelTrack ToTrack(int64_t num_frames) const;

  size_t size() const { return segments_.size(); }
  bool empty() const { return segments_.empty(); }
  const Segment& operator[](size_t i) const { return segments_[i]; }
  const std::vector<Segment>& segments() const { return segments_; }
  auto begin() const { return segments_.begin(); }
  auto end() const { return segments_.end(); }
  bool allows_overlap() const { return options_.allow_overlap; }

  friend bool operator==(const Segments& a, const Segments& b) {
    return a.segments_ == b.segments_;
  }

 private:
  std::vector<Segment> segments_;
  Options options_;
};

}  // namespace apprentice
