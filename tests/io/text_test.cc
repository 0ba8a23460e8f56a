// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/text.h"

#include <cmath>
#include <string>
#include <system_error>
#include <vector>

#include "test_util.h"

namespace apprentice::io {
namespace {

TEST(TextTest, PositionsCountLinesAndCharacters) {
  const std::string s = "ab\nçd\ne";
  EXPECT_EQ(PositionOf(s, 0).line, 1);
  EXPECT_EQ(PositionOf(s, 1).column, 2);
  EXPECT_EQ(PositionOf(s, 3).line, 2);
  EXPECT_EQ(PositionOf(s, 5).column, 2);  // 'd' after the two-byte 'c'.
  EXPECT_EQ(PositionOf(s, 7).line, 3);
  EXPECT_EQ(ColumnIn("ç€x", 5), 3);  // 2 + 3 bytes before 'x'.
}

TEST(TextTest, Utf8Checks) {
  EXPECT_EQ(CheckUtf8Text("plain", "f"), 0u);
  EXPECT_EQ(CheckUtf8Text("\xEF\xBB\xBFplain", "f"), 3u);
  EXPECT_EQ(CheckUtf8Text("ok: ç € 𝄞", "f"), 0u);
  // A long ASCII prefix exercises the block scan before the bad byte.
  std::string long_text(1000, 'a');
  long_text += "\n\x80";
  APPRENTICE_EXPECT_THROW_WITH(CheckUtf8Text(long_text, "f"), InputError,
                               "f:2:1: invalid UTF-8 byte 0x80");
  APPRENTICE_EXPECT_THROW_WITH(CheckUtf8Text("\xF4\x90\x80\x80", "f"), InputError,
                               "invalid UTF-8 byte 0xF4");
  APPRENTICE_EXPECT_THROW_WITH(CheckUtf8Text("\xE2\x82", "f"), InputError,
                               "invalid UTF-8 byte 0xE2");
  APPRENTICE_EXPECT_THROW_WITH(CheckUtf8Text(std::string("\0\0\xFE\xFF", 4), "f"), InputError,
                               "UTF-32");
  APPRENTICE_EXPECT_THROW_WITH(CheckUtf8Text(std::string("\xFE\xFF\0a", 4), "f"), InputError,
                               "UTF-16");
  APPRENTICE_EXPECT_THROW_WITH(CheckUtf8Text(std::string("ab\0\0", 4), "f"), InputError,
                               "f:1:3: NUL byte");
}

TEST(TextTest, BlanksAreSpacesAndTabsOnly) {
  EXPECT_TRUE(IsBlank(' '));
  EXPECT_TRUE(IsBlank('\t'));
  EXPECT_FALSE(IsBlank('\r'));
  EXPECT_FALSE(IsBlank('\n'));
  EXPECT_TRUE(IsBlankLine(""));
  EXPECT_TRUE(IsBlankLine(" \t "));
  EXPECT_FALSE(IsBlankLine(" x "));
  EXPECT_EQ(TrimBlanks(" \t a b\t "), "a b");
  EXPECT_EQ(TrimBlanks("  "), "");
}

TEST(TextTest, TextLinesSplitLfAndCrlfLikeAHandSplit) {
  const std::string text = "\xEF\xBB\xBFh\r\n\nsecond line\r\nlast";
  TextLines lines(text, 3);
  std::vector<std::string> seen;
  std::vector<int64_t> numbers;
  while (lines.Next()) {
    seen.emplace_back(lines.line());
    numbers.push_back(lines.number());
  }
  EXPECT_EQ(seen, (std::vector<std::string>{"h", "", "second line", "last"}));
  EXPECT_EQ(numbers, (std::vector<int64_t>{1, 2, 3, 4}));
  EXPECT_FALSE(lines.Next());
  EXPECT_EQ(lines.position(), text.size());
  // A final line end starts no line; RestIsBlank sees blanks and line ends only.
  TextLines tail("a\n \t\r\n\n");
  ASSERT_TRUE(tail.Next());
  EXPECT_TRUE(tail.RestIsBlank());
  ASSERT_TRUE(tail.Next());
  EXPECT_EQ(tail.line(), " \t");
  ASSERT_TRUE(tail.Next());
  EXPECT_FALSE(tail.Next());
  TextLines more("a\n b\n");
  ASSERT_TRUE(more.Next());
  EXPECT_FALSE(more.RestIsBlank());
}

TEST(TextTest, ParseDoubleReadsAsFromCharsAndUnderflowsToTheNearest) {
  ParsedDouble p = ParseDouble("1.5e3");
  EXPECT_EQ(p.ec, std::errc());
  EXPECT_TRUE(p.whole);
  EXPECT_EQ(p.size, 5u);
  EXPECT_EQ(p.value, 1500.0);
  p = ParseDouble("2.5,7");
  EXPECT_EQ(p.ec, std::errc());
  EXPECT_FALSE(p.whole);
  EXPECT_EQ(p.size, 3u);
  EXPECT_EQ(p.value, 2.5);
  p = ParseDouble("1e-400");
  EXPECT_EQ(p.ec, std::errc());
  EXPECT_TRUE(p.underflow);
  EXPECT_EQ(p.value, 0.0);
  p = ParseDouble("4e-320");  // a subnormal: from_chars reads it directly
  EXPECT_EQ(p.ec, std::errc());
  EXPECT_GT(p.value, 0.0);
  p = ParseDouble("1e400");
  EXPECT_EQ(p.ec, std::errc::result_out_of_range);
  EXPECT_TRUE(p.whole);
  EXPECT_EQ(ParseDouble("+1").ec, std::errc::invalid_argument);
  EXPECT_EQ(ParseDouble(" 1").ec, std::errc::invalid_argument);
  EXPECT_EQ(ParseDouble("").ec, std::errc::invalid_argument);
  EXPECT_TRUE(std::isinf(ParseDouble("inf").value));
}

}  // namespace
}  // namespace apprentice::io

// Field columns are counted in characters (UTF-8 sequences) on from the
// previous field; the brute force recounts each from the line's start.
TEST(TextTest, SplitCsvLineColumnsEqualACountFromTheLineStart) {
  std::string line;
  for (int i = 0; i < 2000; ++i) {
    if (i > 0) line += i % 7 == 0 ? " , " : ",";
    line += i % 5 == 0 ? "\"q,\xC3\xA9\"" : (i % 3 == 0 ? "\xE2\x82\xAC" + std::to_string(i) : "");
  }
  const auto fields = apprentice::io::SplitCsvLine(line, "f.csv", 1);
  ASSERT_EQ(fields.size(), 2000U);
  size_t offset = 0;
  for (size_t k = 0; k < fields.size(); ++k) {
    while (offset < line.size() && line[offset] == ' ') ++offset;
    EXPECT_EQ(fields[k].column, apprentice::io::ColumnIn(line, offset)) << "field " << k;
    // On to the next field's separator (a quoted field may hold a comma).
    bool quoted = false;
    while (offset < line.size() && (quoted || line[offset] != ',')) {
      if (line[offset] == '"') quoted = !quoted;
      ++offset;
    }
    ++offset;
  }
}
