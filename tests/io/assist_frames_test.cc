// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/assist_frames.h"

#include <string>
#include <vector>

#include "test_util.h"

namespace apprentice::io {
namespace {

AssistFrameParser Parser() { return AssistFrameParser({"x", "y", "fz"}, "<stdin>"); }

TEST(AssistFramesTest, FramesInModelOrder) {
  AssistFrameParser p = Parser();
  EXPECT_EQ(p.Header(), "time,x,y,fz");
  const AssistLine a = p.Parse("0.05, 1.5,-2,3e-1\r", 1);
  ASSERT_EQ(a.kind, AssistLineKind::kFrame);
  EXPECT_EQ(a.time, 0.05);
  EXPECT_EQ(a.values, (std::vector<double>{1.5, -2, 0.3}));
  EXPECT_EQ(p.Parse("", 2).kind, AssistLineKind::kBlank);
  EXPECT_EQ(p.Parse("  \t", 3).kind, AssistLineKind::kBlank);
  EXPECT_EQ(p.Parse("0.1,0,0,0", 4).values, (std::vector<double>{0, 0, 0}));
  EXPECT_EQ(p.frames(), 2);
}

TEST(AssistFramesTest, HeaderReordersColumns) {
  AssistFrameParser p = Parser();
  EXPECT_EQ(p.Parse("time, fz,x ,y", 1).kind, AssistLineKind::kHeader);
  EXPECT_EQ(p.Parse("1,3,1,2", 2).values, (std::vector<double>{1, 2, 3}));
}

TEST(AssistFramesTest, Commands) {
  AssistFrameParser p = Parser();
  AssistLine l = p.Parse("label 3   pour the water  ", 1);
  ASSERT_EQ(l.kind, AssistLineKind::kCommand);
  EXPECT_EQ(l.command.kind, AssistCommandKind::kLabel);
  EXPECT_EQ(l.command.node, 3);
  EXPECT_EQ(l.command.node_column, 7);
  EXPECT_EQ(l.command.text, "pour the water");
  EXPECT_EQ(p.Parse("label 0 ç€", 2).command.text, "ç€");
  l = p.Parse(" answer 12", 3);
  EXPECT_EQ(l.command.kind, AssistCommandKind::kAnswer);
  EXPECT_EQ(l.command.node, 12);
  EXPECT_EQ(p.Parse("flush", 4).command.kind, AssistCommandKind::kFlush);
}

// Each line is refused at its position with the message, and leaves the parser
// as it was.
struct Refused {
  std::string line;
  std::string message;
};

void ExpectRefused(const std::vector<Refused>& cases) {
  AssistFrameParser p = Parser();
  for (const Refused& c : cases) {
    SCOPED_TRACE(c.line);
    APPRENTICE_EXPECT_THROW_WITH(p.Parse(c.line, 7), InputError, c.message);
  }
  EXPECT_EQ(p.frames(), 0);
  EXPECT_EQ(p.Parse("0,1,2,3", 8).values, (std::vector<double>{1, 2, 3}));
}

TEST(AssistFramesTest, MalformedFramesNamePosition) {
  ExpectRefused({
      {"0,1,2", "<stdin>:7:1: 3 fields, expected 4: time,x,y,fz"},
      {"0,1,2,3,4,5", "6 fields, expected 4"},
      {"0,1,nan,3", "<stdin>:7:5: field 3 (y) is \"nan\", expected a finite number"},
      {"0,1,2,inf", "<stdin>:7:7: field 4 (fz)"},
      {"0,1,,3", "<stdin>:7:5: field 3"},
      {"0,1,2x,3", "\"2x\""},
      {"nan,1,2,3", "7:1: the time is \"nan\""},
      {"+1,1,2,3", "the time is \"+1\""},
  });
}

TEST(AssistFramesTest, TimeMustIncrease) {
  AssistFrameParser p = Parser();
  p.Parse("1,0,0,0", 1);
  APPRENTICE_EXPECT_THROW_WITH(p.Parse("1,0,0,0", 2), InputError,
                               "<stdin>:2:1: the time is \"1\", expected more than the previous "
                               "frame's 1");
  APPRENTICE_EXPECT_THROW_WITH(p.Parse(" 0.5,0,0,0", 3), InputError, "<stdin>:3:2:");
  // A refused line leaves the parser as it was.
  EXPECT_EQ(p.Parse("1.05,0,0,0", 4).time, 1.05);
  EXPECT_EQ(p.frames(), 2);
}

TEST(AssistFramesTest, MalformedHeaders) {
  AssistFrameParser p = Parser();
  APPRENTICE_EXPECT_THROW_WITH(p.Parse("time,x,y", 1), InputError,
                               "<stdin>:1:1: header of 3 fields, expected 4");
  APPRENTICE_EXPECT_THROW_WITH(p.Parse("time,x,q,fz", 1), InputError,
                               "<stdin>:1:8: header field 3 is \"q\", expected a channel");
  APPRENTICE_EXPECT_THROW_WITH(p.Parse("time,x,x,fz", 1), InputError,
                               "<stdin>:1:8: header field 3 names \"x\" again");
  // The refused headers kept the model's order.
  EXPECT_EQ(p.Parse("0,1,2,3", 2).values, (std::vector<double>{1, 2, 3}));
  APPRENTICE_EXPECT_THROW_WITH(p.Parse("time,x,y,fz", 3), InputError,
                               "<stdin>:3:1: a header after the first frame");
}

TEST(AssistFramesTest, MalformedCommands) {
  ExpectRefused({
      {"stop", "<stdin>:7:1: \"stop\" is not a command"},
      {"answer", "7:7: node id is \"\""},
      {"answer -1", "7:8: node id is \"-1\""},
      {"answer 99999999999", "node id"},
      {"answer 2 3", "7:10: \"3\" after the command"},
      {"flush now", "7:7:"},
      {"label 2  ", "no label text"},
      {"label x pour", "7:7: node id is \"x\""},
      {"label 2 a\x01z", "7:10: byte 0x01 in the label"},
      {"label 2 a\xff", "byte 0xff"},
  });
}

TEST(AssistFramesTest, Limits) {
  AssistFrameParser p = Parser();
  const std::string label(kMaxAssistLabelBytes, 'a');
  EXPECT_EQ(p.Parse("label 1 " + label, 1).command.text, label);
  APPRENTICE_EXPECT_THROW_WITH(p.Parse("label 1 " + label + "b", 2), InputError,
                               "label text of 257 bytes, expected at most 256");
  // A million commas: counted, not stored.
  const std::string commas = "0" + std::string(1000000, ',');
  APPRENTICE_EXPECT_THROW_WITH(p.Parse(commas, 3), InputError, "1000001 fields, expected 4");
}

TEST(AssistFramesTest, RefusesBadChannels) {
  APPRENTICE_EXPECT_THROW_WITH(AssistFrameParser({}, "s"), InvalidArgument, "no channel");
  APPRENTICE_EXPECT_THROW_WITH(AssistFrameParser({"a", "a"}, "s"), InvalidArgument, "named twice");
  APPRENTICE_EXPECT_THROW_WITH(AssistFrameParser({"a,b"}, "s"), InvalidArgument, "without commas");
}

}  // namespace
}  // namespace apprentice::io
