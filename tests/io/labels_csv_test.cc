// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/labels_csv.h"

#include "test_util.h"

namespace apprentice::io {
namespace {

TimeSeries TenFramesAt10Hz() {
  FrameMatrix x = FrameMatrix::Zero(10, 1);
  return TimeSeries::WithRate(x, {{"a", ""}}, 10.0);  // Frames at 0.0 .. 0.9 s, end 1.0 s.
}

std::string ErrorOf(const std::string& text, LabelUnits units = LabelUnits::kSeconds) {
  try {
    LabelVocabulary v({"grasp", "pour"});
    ResolveSegments(ParseLabelCsv(text, "l.csv", units), "l.csv", units, TenFramesAt10Hz(), v,
                    false);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(LabelsCsvTest, SecondsMapToFramesWithExclusiveEnd) {
  LabelVocabulary v({"grasp", "pour"});
  auto raw = ParseLabelCsv("start,end,label\n0,0.35,grasp\n0.35,1.0,pour\n", "l.csv",
                           LabelUnits::kSeconds);
  Segments s = ResolveSegments(raw, "l.csv", LabelUnits::kSeconds, TenFramesAt10Hz(), v, false);
  // Frame t belongs to [start, end) when start <= t/10 < end: frames 0..3 (0.3 < 0.35) then 4..9.
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0], (Segment{0, 4, 0, std::nullopt}));
  EXPECT_EQ(s[1], (Segment{4, 10, 1, std::nullopt}));
}

TEST(LabelsCsvTest, FramesQuotedLabelsAndGrowingVocabulary) {
  LabelVocabulary v;
  auto raw = ParseLabelCsv("start,end,label\r\n2,5,\"screw, light\"\r\n\r\n5,7, tap \r\n", "l.csv",
                           LabelUnits::kFrames);
  Segments s = ResolveSegments(raw, "l.csv", LabelUnits::kFrames, TenFramesAt10Hz(), v, true);
  EXPECT_EQ(v.names(), (std::vector<std::string>{"screw, light", "tap"}));
  EXPECT_EQ(s[0], (Segment{2, 5, 0, std::nullopt}));
  EXPECT_EQ(s[1], (Segment{5, 7, 1, std::nullopt}));
  EXPECT_EQ(FormatLabelCsv(s, v), "start,end,label\n2,5,\"screw, light\"\n5,7,tap\n");
}

TEST(LabelsCsvTest, Errors) {
  EXPECT_EQ(ErrorOf("start,end,label\n0,0.5,stir\n"),
            "l.csv:2:7: label \"stir\" is not in the vocabulary, expected one of: grasp, pour");
  EXPECT_EQ(ErrorOf("start,end,label\n0,1.2,grasp\n"),
            "l.csv:2:3: segment ends at 1.2 s, beyond the stream's end, expected ≤ 1 s");
  EXPECT_EQ(ErrorOf("start,end,label\n0,1.04,grasp\n"),
            "no error");  // Within half a frame of the end.
  EXPECT_EQ(ErrorOf("start,end,label\n0,11,grasp\n", LabelUnits::kFrames),
            "l.csv:2:3: segment ends at frame 11, beyond the stream's end, expected ≤ 10");
  EXPECT_EQ(ErrorOf("start,end,label\n0,1.5,grasp\n", LabelUnits::kFrames),
            "l.csv:2:3: expected the end frame as an integer ≥ 0, found \"1.5\"");
  EXPECT_EQ(ErrorOf("start,end,label\n0.51,0.55,grasp\n"),
            "l.csv:2:1: segment [0.51, 0.55) s covers no frame, expected at least one frame time "
            "inside it");
  EXPECT_EQ(
      ErrorOf("start,end,label\n0.5,0.8,grasp\n0,0.2,pour\n"),
      "l.csv:3:1: segment starts before the previous one, expected segments ordered by start");
  EXPECT_EQ(ErrorOf("start,end,label\n0,0.5,grasp\n0.4,0.8,pour\n"),
            "l.csv:3:1: segment overlaps the previous one (which ends at frame 5), expected "
            "non-overlapping segments");
  EXPECT_EQ(ErrorOf("start,end,label,extra\n"),
            "l.csv:1:17: expected the header start,end,label, found an extra field \"extra\"");
  EXPECT_EQ(ErrorOf("start,end\n"),
            "l.csv:1:10: expected the header start,end,label, found \"start,end\"");
  EXPECT_EQ(ErrorOf("start,end,label\n0,0.5,grasp,x\n"),
            "l.csv:2:13: expected 3 fields (start,end,label), found 4");
  EXPECT_EQ(ErrorOf("start,end,label\n0,0.5,\"grasp\n"),
            "l.csv:2:7: unterminated quoted field, expected a closing \"");
  EXPECT_EQ(ErrorOf(""), "l.csv:1:1: empty file, expected the header start,end,label");
  EXPECT_EQ(ErrorOf("\n"), "l.csv:1:1: expected the header start,end,label, found an empty line");
}

}  // namespace
}  // namespace apprentice::io
