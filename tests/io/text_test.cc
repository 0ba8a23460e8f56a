// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/text.h"

#include "test_util.h"

namespace apprentice::io {
namespace {

TEST(TextTest, PositionsCountLinesAndCharacters) {
  const std::string s = "ab\nçd\ne";
  EXPECT_EQ(PositionOf(s, 0).line, 1);
  EXPECT_EQ(PositionOf(s, 1).column, 2);
  EXPECT_EQ(PositionOf(s, 3).line, 2);
  EXPECT_EQ(PositionOf(s, 5).column, 2);  // 'd' after the two-byte 'ç'.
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

}  // namespace
}  // namespace apprentice::io
