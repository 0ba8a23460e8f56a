// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/labels.h"
#include "test_util.h"

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"

namespace apprentice {
namespace {

using apprentice::testing::InvalidArgumentMessage;

using ::testing::HasSubstr;

// ---------------------------------------------------------------------------
// LabelVocabulary.

TEST(LabelVocabularyTest, IdsFollowInsertionOrder) {
  LabelVocabulary v({"grasp", "pour", "place"});
  EXPECT_EQ(v.size(), 3);
  EXPECT_EQ(v.names(), (std::vector<std::string>{"grasp", "pour", "place"}));
  EXPECT_EQ(v.Id("grasp"), 0);
  EXPECT_EQ(v.Id("pour"), 1);
  EXPECT_EQ(v.Id("place"), 2);
  EXPECT_EQ(v.Name(0), "grasp");
  EXPECT_EQ(v.Name(2), "place");
  EXPECT_EQ(v.Find("pour"), 1);
  EXPECT_EQ(v.Find("stir"), std::nullopt);
}

TEST(LabelVocabularyTest, AddAppendsNewNamesAndReturnsExistingIds) {
  LabelVocabulary v({"grasp", "pour"});
  EXPECT_EQ(v.Add("place"), 2);
  EXPECT_EQ(v.size(), 3);
  EXPECT_EQ(v.Add("grasp"), 0);  // existing: same id, nothing added
  EXPECT_EQ(v.Add("place"), 2);
  EXPECT_EQ(v.size(), 3);
  EXPECT_EQ(v.names(), (std::vector<std::string>{"grasp", "pour", "place"}));

  LabelVocabulary empty;
  EXPECT_EQ(empty.size(), 0);
  EXPECT_EQ(empty.Add("x"), 0);
  EXPECT_EQ(empty.Add("y"), 1);
  EXPECT_EQ(empty, LabelVocabulary({"x", "y"}));
  EXPECT_FALSE(empty == LabelVocabulary({"y", "x"}));  // order matters
}

TEST(LabelVocabularyTest, CopiesAreIndependent) {
  LabelVocabulary a({"grasp"});
  LabelVocabulary b = a;
  EXPECT_EQ(b.Add("pour"), 1);
  EXPECT_EQ(a.size(), 1);
  EXPECT_EQ(b.Id("pour"), 1);
  EXPECT_EQ(a.Find("pour"), std::nullopt);
}

TEST(LabelVocabularyTest, RejectsDuplicateAndEmptyNames) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                LabelVocabulary({"grasp", "pour", "grasp"});
              }),
              HasSubstr("label \"grasp\" appears twice in a vocabulary"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                LabelVocabulary({"grasp", ""});
              }),
              HasSubstr("empty label name"));
  LabelVocabulary v;
  EXPECT_THAT(InvalidArgumentMessage([&] { v.Add(""); }), HasSubstr("empty label name"));
  EXPECT_EQ(v.size(), 0);
}

TEST(LabelVocabularyTest, IdOfUnknownNameListsTheKnownLabels) {
  LabelVocabulary v({"grasp", "pour"});
  EXPECT_THAT(InvalidArgumentMessage([&] { v.Id("stir"); }),
              HasSubstr("label \"stir\" is not in the vocabulary, expected one of: grasp, pour"));
  LabelVocabulary empty;
  EXPECT_THAT(InvalidArgumentMessage([&] { empty.Id("stir"); }),
              HasSubstr("expected one of: (empty vocabulary)"));
}

TEST(LabelVocabularyTest, NameRejectsIdsOutsideTheVocabulary) {
  LabelVocabulary v({"grasp", "pour"});
  EXPECT_THAT(InvalidArgumentMessage([&] { v.Name(2); }),
              HasSubstr("label id 2 outside the vocabulary's [0, 2)"));
  EXPECT_THAT(InvalidArgumentMessage([&] { v.Name(kUnlabelled); }),
              HasSubstr("label id -1 outside the vocabulary's [0, 2)"));
}

// ---------------------------------------------------------------------------
// LabelTrack.

TEST(LabelTrackTest, FrameCountConstructorIsAllUnlabelled) {
  LabelTrack t(4);
  EXPECT_EQ(t.num_frames(), 4);
  EXPECT_EQ(t.labels(), (std::vector<int32_t>{-1, -1, -1, -1}));
  EXPECT_EQ(LabelTrack(0).num_frames(), 0);
  EXPECT_THAT(InvalidArgumentMessage([] { LabelTrack(int64_t{-1}); }),
              HasSubstr("negative frame count"));
}

TEST(LabelTrackTest, KeepsLabelsAndRejectsIdsBelowUnlabelled) {
  LabelTrack t(std::vector<int32_t>{0, -1, 2, 2});
  EXPECT_EQ(t.num_frames(), 4);
  EXPECT_EQ(t[0], 0);
  EXPECT_EQ(t[1], kUnlabelled);
  EXPECT_EQ(t[3], 2);
  EXPECT_EQ(t, LabelTrack(std::vector<int32_t>{0, -1, 2, 2}));
  EXPECT_THAT(InvalidArgumentMessage([] {
                LabelTrack(std::vector<int32_t>{0, 1, -2});
              }),
              HasSubstr("frame 2 has label id -2, expected ≥ -1"));
}

TEST(LabelTrackTest, CheckIdsRejectsIdsOutsideTheVocabulary) {
  LabelTrack t(std::vector<int32_t>{0, -1, 2, 1});
  t.CheckIds(3);  // ids 0..2 and unlabelled fit a vocabulary of 3
  EXPECT_THAT(InvalidArgumentMessage([&] { t.CheckIds(2); }),
              HasSubstr("frame 2 has label id 2, expected < 2 (vocabulary size)"));
  LabelTrack unlabelled(3);
  unlabelled.CheckIds(0);  // only kUnlabelled: fits an empty vocabulary
}

// ---------------------------------------------------------------------------
// Segments invariants.

TEST(SegmentsTest, KeepsValidSegments) {
  Segments s({{0, 2, 1, std::nullopt}, {2, 5, 0, 0.0}, {7, 8, 3, 1.0}});
  ASSERT_EQ(s.size(), 3u);
  EXPECT_FALSE(s.empty());
  EXPECT_EQ(s[0].length(), 2);
  EXPECT_EQ(s[1].length(), 3);
  EXPECT_EQ(s[1].confidence, 0.0);
  EXPECT_EQ(s[2].confidence, 1.0);
  EXPECT_FALSE(s.allows_overlap());
  int64_t total = 0;
  for (const Segment& seg : s) total += seg.length();
  EXPECT_EQ(total, 6);  // 2 + 3 + 1
  EXPECT_TRUE(Segments().empty());
}

TEST(SegmentsTest, RejectsNegativeStart) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                Segments({{0, 2, 0}, {-1, 3, 0}});
              }),
              HasSubstr("segment 1 is [-1, 3), expected 0 ≤ start < end"));
}

TEST(SegmentsTest, RejectsEndNotAfterStart) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                Segments({{3, 3, 0}});
              }),
              HasSubstr("segment 0 is [3, 3), expected 0 ≤ start < end"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                Segments({{4, 2, 0}});
              }),
              HasSubstr("segment 0 is [4, 2), expected 0 ≤ start < end"));
}

TEST(SegmentsTest, RejectsNegativeLabel) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                Segments({{0, 2, kUnlabelled}});
              }),
              HasSubstr("segment 0 has label id -1, expected ≥ 0"));
}

TEST(SegmentsTest, RejectsConfidenceOutsideZeroToOne) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                Segments({{0, 2, 0, 1.5}});
              }),
              HasSubstr("segment 0 has confidence 1.5, expected a value in [0, 1]"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                Segments({{0, 2, 0, -0.25}});
              }),
              HasSubstr("segment 0 has confidence -0.25, expected a value in [0, 1]"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                Segments({{0, 2, 0, std::numeric_limits<double>::quiet_NaN()}});
              }),
              HasSubstr("segment 0 has confidence nan, expected a value in [0, 1]"));
}

TEST(SegmentsTest, RejectsSegmentsOutOfOrderEvenWhenOverlapIsAllowed) {
  const std::vector<Segment> unordered = {{5, 7, 0}, {0, 2, 1}};
  EXPECT_THAT(InvalidArgumentMessage([&] { Segments{unordered}; }),
              HasSubstr("segment 1 starts at frame 0 before segment 0 at 5"));
  EXPECT_THAT(InvalidArgumentMessage([&] { Segments(unordered, {.allow_overlap = true}); }),
              HasSubstr("segment 1 starts at frame 0 before segment 0 at 5"));
}

TEST(SegmentsTest, RejectsOverlapUnlessAllowed) {
  const std::vector<Segment> overlapping = {{0, 5, 0}, {3, 7, 1}};
  EXPECT_THAT(InvalidArgumentMessage([&] { Segments{overlapping}; }),
              HasSubstr("segment 1 [3, 7) overlaps segment 0 [0, 5)"));
  Segments allowed(overlapping, {.allow_overlap = true});
  EXPECT_TRUE(allowed.allows_overlap());
  EXPECT_EQ(allowed.size(), 2u);
  // Touching segments ([0, 5) then [5, 7)) do not overlap; equal starts are ordered.
  EXPECT_EQ(Segments({{0, 5, 0}, {5, 7, 1}}).size(), 2u);
  EXPECT_EQ(Segments({{0, 5, 0}, {0, 2, 1}}, {.allow_overlap = true}).size(), 2u);
}

// ---------------------------------------------------------------------------
// FromTrack / ToTrack.

TEST(SegmentsConversionTest, FromTrackFindsMaximalRunsAndSkipsGaps) {
  // Frames: 0 1 2 3 4 5 6 7 8
  // Labels: - 0 0 1 - - 1 1 0
  LabelTrack track(std::vector<int32_t>{-1, 0, 0, 1, -1, -1, 1, 1, 0});
  Segments s = Segments::FromTrack(track);
  const std::vector<Segment> expected = {{1, 3, 0}, {3, 4, 1}, {6, 8, 1}, {8, 9, 0}};
  EXPECT_EQ(s.segments(), expected);
  for (const Segment& seg : s) EXPECT_EQ(seg.confidence, std::nullopt);
  EXPECT_TRUE(Segments::FromTrack(LabelTrack(5)).empty());
  EXPECT_TRUE(Segments::FromTrack(LabelTrack()).empty());
}

TEST(SegmentsConversionTest, ToTrackFillsSegmentsAndLeavesGapsUnlabelled) {
  Segments s({{1, 3, 2}, {5, 6, 0}});
  EXPECT_EQ(s.ToTrack(7), LabelTrack(std::vector<int32_t>{-1, 2, 2, -1, -1, 0, -1}));
  EXPECT_EQ(s.ToTrack(6), LabelTrack(std::vector<int32_t>{-1, 2, 2, -1, -1, 0}));  // ends at T
  EXPECT_EQ(Segments().ToTrack(3), LabelTrack(3));
}

TEST(SegmentsConversionTest, ToTrackRejectsSegmentsPastTheEnd) {
  Segments s({{1, 3, 2}, {5, 6, 0}});
  EXPECT_THAT(InvalidArgumentMessage([&] { s.ToTrack(5); }),
              HasSubstr("segment 1 ends at frame 6, expected ≤ 5 (the track length)"));
  EXPECT_THAT(InvalidArgumentMessage([&] { s.ToTrack(0); }),
              HasSubstr("segment 0 ends at frame 3, expected ≤ 0 (the track length)"));
}

TEST(SegmentsConversionTest, ToTrackRejectsANegativeFrameCount) {
  // Like LabelTrack(-1): an invalid argument, not a std::length_error from
  // allocating SIZE_MAX labels.
  EXPECT_THAT(InvalidArgumentMessage([] { Segments().ToTrack(-1); }), HasSubstr("-1"));
}

TEST(SegmentsConversionTest, ToTrackRejectsOverlappingLists) {
  Segments s({{0, 5, 0}, {3, 7, 1}}, {.allow_overlap = true});
  EXPECT_THAT(InvalidArgumentMessage([&] { s.ToTrack(10); }),
              HasSubstr("overlapping segments have no frame-wise labelling"));
}

// A random track of runs: run lengths 1..6, labels in {-1, 0, 1, 2}, so tracks
// have unlabelled gaps, repeated labels after gaps, and adjacent different
// labels. Uses the raw engine output (not a distribution) so the tracks are
// the same with every standard library.
LabelTrack RandomTrack(std::mt19937_64& rng) {
  const int64_t length = static_cast<int64_t>(rng() % 60);
  std::vector<int32_t> labels;
  while (static_cast<int64_t>(labels.size()) < length) {
    const auto label = static_cast<int32_t>(rng() % 4) - 1;
    const auto run = static_cast<int64_t>(rng() % 6) + 1;
    for (int64_t i = 0; i < run && static_cast<int64_t>(labels.size()) < length; ++i)
      labels.push_back(label);
  }
  return LabelTrack(std::move(labels));
}

TEST(SegmentsConversionTest, ToTrackOfFromTrackIsTheIdentityOnRandomTracks) {
  std::mt19937_64 rng(20240611);
  int64_t tracks_with_gaps = 0;
  for (int n = 0; n < 200; ++n) {
    const LabelTrack track = RandomTrack(rng);
    SCOPED_TRACE(::testing::Message()
                 << "track " << n << " of " << track.num_frames() << " frames");
    const Segments segments = Segments::FromTrack(track);
    EXPECT_EQ(segments.ToTrack(track.num_frames()), track);

    // FromTrack's runs are maximal: touching neighbours differ in label, and
    // their lengths add up to the labelled frames.
    int64_t labelled = 0;
    for (int32_t l : track.labels()) labelled += l != kUnlabelled;
    int64_t covered = 0;
    for (size_t i = 0; i < segments.size(); ++i) {
      covered += segments[i].length();
      if (i > 0 && segments[i - 1].end == segments[i].start) {
        EXPECT_NE(segments[i - 1].label, segments[i].label) << "segment " << i;
      }
    }
    EXPECT_EQ(covered, labelled);
    tracks_with_gaps += labelled < track.num_frames();
  }
  // The generator does exercise gaps (a quarter of all runs are unlabelled).
  EXPECT_GT(tracks_with_gaps, 100);
}

}  // namespace
}  // namespace apprentice
