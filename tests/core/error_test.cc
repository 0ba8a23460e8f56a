// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/error.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace apprentice {
namespace {

using ::testing::HasSubstr;

TEST(LocationTest, ToStringForms) {
  EXPECT_EQ((Location{.file = "f", .line = 3, .column = 7}).ToString(), "f:3:7");
  EXPECT_EQ((Location{.file = "f", .line = 3}).ToString(), "f:3");
  EXPECT_EQ((Location{.file = "f", .json_pointer = "/a/0"}).ToString(), "f:/a/0");
  EXPECT_EQ((Location{.file = "f"}).ToString(), "f");
}

TEST(LocationTest, ToStringEdgeCases) {
  // A pointer wins over a line; a column means nothing without a line.
  EXPECT_EQ((Location{.file = "m.json", .line = 2, .column = 5, .json_pointer = "/x"}).ToString(),
            "m.json:/x");
  EXPECT_EQ((Location{.file = "f", .column = 9}).ToString(), "f");
  // The whole document.
  EXPECT_EQ((Location{.file = "m.json", .json_pointer = "/"}).ToString(), "m.json:/");
  // No file name.
  EXPECT_EQ(Location{}.ToString(), "<input>");
  EXPECT_EQ((Location{.line = 4, .column = 1}).ToString(), "<input>:4:1");
}

TEST(DiagnosticTest, ToStringIsWhereColonMessage) {
  Diagnostic d{Location{.file = "data.csv", .line = 12, .column = 3},
               "expected a number, found \"x\""};
  EXPECT_EQ(d.ToString(), "data.csv:12:3: expected a number, found \"x\"");
  Diagnostic whole{Location{.file = "data.csv"}, "empty file"};
  EXPECT_EQ(whole.ToString(), "data.csv: empty file");
}

TEST(InputErrorTest, OneDiagnostic) {
  InputError e(Diagnostic{Location{.file = "a.csv", .line = 2}, "bad"});
  EXPECT_STREQ(e.what(), "a.csv:2: bad");
  ASSERT_EQ(e.diagnostics().size(), 1u);
  EXPECT_EQ(e.diagnostics()[0].where.line, 2);
  EXPECT_EQ(e.diagnostics()[0].message, "bad");
}

TEST(InputErrorTest, SeveralDiagnosticsSayHowManyMore) {
  std::vector<Diagnostic> ds = {
      {Location{.file = "a.csv", .line = 2, .column = 4}, "first"},
      {Location{.file = "b.csv", .line = 1}, "second"},
      {Location{.file = "c.json", .json_pointer = "/x"}, "third"},
  };
  InputError e(ds);
  EXPECT_STREQ(e.what(), "a.csv:2:4: first (and 2 more)");
  ASSERT_EQ(e.diagnostics().size(), 3u);
  EXPECT_EQ(e.diagnostics()[2].ToString(), "c.json:/x: third");

  InputError two(std::vector<Diagnostic>{ds[1], ds[0]});
  EXPECT_STREQ(two.what(), "b.csv:1: second (and 1 more)");
}

TEST(InputErrorTest, IsAnApprenticeError) {
  try {
    ThrowInputError(Location{.file = "m.json", .json_pointer = "/states"}, "expected an integer");
    FAIL() << "ThrowInputError returned";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "m.json:/states: expected an integer");
    const auto* input = dynamic_cast<const InputError*>(&e);
    ASSERT_NE(input, nullptr);
    EXPECT_EQ(input->diagnostics()[0].where.json_pointer, "/states");
  }
  // The family: every apprentice error is a std::runtime_error.
  EXPECT_THROW(throw InvalidArgument("x"), Error);
  EXPECT_THROW(throw IoError("x"), Error);
  EXPECT_THROW(throw InputError(Diagnostic{}), std::runtime_error);
}

TEST(QuoteFoundTest, QuotesPlainText) {
  EXPECT_EQ(QuoteFound("1.2.3"), "\"1.2.3\"");
  EXPECT_EQ(QuoteFound(""), "\"\"");
  EXPECT_EQ(QuoteFound("café"), "\"café\"");  // UTF-8 passes through
}

TEST(QuoteFoundTest, EscapesQuotesBackslashesAndControlBytes) {
  EXPECT_EQ(QuoteFound("a\"b"), "\"a\\\"b\"");
  EXPECT_EQ(QuoteFound("a\\b"), "\"a\\\\b\"");
  EXPECT_EQ(QuoteFound("line\nnext"), "\"line\\x0anext\"");
  EXPECT_EQ(QuoteFound("\t\r\x7f"), "\"\\x09\\x0d\\x7f\"");
  EXPECT_EQ(QuoteFound(std::string("a\0b", 3)), "\"a\\x00b\"");
}

TEST(QuoteFoundTest, ShortensPastFortyCharacters) {
  const std::string forty(40, 'x');
  EXPECT_EQ(QuoteFound(forty), "\"" + forty + "\"");
  EXPECT_EQ(QuoteFound(forty + "y"), "\"" + forty + "...\"");
  EXPECT_EQ(QuoteFound(forty + std::string(1000, 'z')), "\"" + forty + "...\"");
  // An escaped byte counts as one character of the input.
  const std::string thirty_nine(39, 'x');
  EXPECT_EQ(QuoteFound(thirty_nine + "\n"), "\"" + thirty_nine + "\\x0a\"");
  EXPECT_EQ(QuoteFound(thirty_nine + "\"!"), "\"" + thirty_nine + "\\\"...\"");
}

TEST(QuoteFoundTest, ShortensByCharacterNotByte) {
  // 39 ASCII characters and "e" (2 bytes in UTF-8) are 40 characters: nothing
  // to shorten. Cutting at byte 40 would split "e" and leave an invalid UTF-8
  // byte 0xC3 in the message.
  const std::string thirty_nine(39, 'x');
  EXPECT_EQ(QuoteFound(thirty_nine + "é"), "\"" + thirty_nine + "é\"");
  EXPECT_EQ(QuoteFound(thirty_nine + "éz"), "\"" + thirty_nine + "é...\"");
}

TEST(DemandTest, PassesSilentlyAndEvaluatesTheConditionOnce) {
  int evaluated = 0;
  APPRENTICE_DEMAND(++evaluated == 1);
  EXPECT_EQ(evaluated, 1);
}

TEST(DemandDeathTest, AbortsWithTheConditionText) {
  EXPECT_DEATH(APPRENTICE_DEMAND(1 + 1 == 3),
               "internal invariant failed: 1 \\+ 1 == 3 \\(.*error_test\\.cc:");
}

TEST(DemandDeathTest, InputErrorWithoutDiagnosticsAborts) {
  EXPECT_DEATH(InputError(std::vector<Diagnostic>{}),
               "internal invariant failed: !diagnostics_.empty\\(\\)");
}

}  // namespace
}  // namespace apprentice
