// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/json.h"

#include <fmt/format.h>

#include "test_util.h"

namespace apprentice::io {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(JsonTest, SyntaxErrorsHaveLineAndColumn) {
  EXPECT_EQ(ErrorOf([] { ParseJson("{\n  \"a\": [1, 2,]\n}", "m.json"); }).substr(0, 28),
            "m.json:2:14: invalid JSON: s");
  EXPECT_THAT(ErrorOf([] { ParseJson("", "m.json"); }),
              ::testing::HasSubstr("m.json:1:1: invalid JSON"));
  EXPECT_THAT(ErrorOf([] { ParseJson("{\"a\": 1}\n{", "m.json"); }),
              ::testing::HasSubstr("m.json:2:1"));
}

TEST(JsonTest, SyntaxErrorsPointAtTheStartOfTheOffendingToken) {
  // `{"format" "x"}`: the unexpected string "x" starts at column 11.
  EXPECT_THAT(ErrorOf([] { ParseJson(R"({"format" "x"})", "m.json"); }),
              ::testing::StartsWith("m.json:1:11:"));
  EXPECT_THAT(ErrorOf([] { ParseJson("{\"a\": 1 2}", "m.json"); }),
              ::testing::StartsWith("m.json:1:9:"));
}

TEST(JsonTest, NumberOverflowIsAnInputErrorAtTheNumber) {
  // nlohmann::json throws out_of_range (not parse_error) for 1e400; it must still be located.
  EXPECT_EQ(ErrorOf([] { ParseJson("{\n  \"big\": 1e400}", "m.json"); }),
            "m.json:2:10: invalid JSON: number overflow parsing '1e400', expected a number within "
            "the range of a double");
}

TEST(JsonTest, DuplicateKeysAreRejectedWithTheirObject) {
  EXPECT_EQ(ErrorOf([] { ParseJson(R"({"x": {"a": 1, "a": 2}})", "m.json"); }),
            "m.json:/x: member \"a\" appears twice, expected unique member names");
  EXPECT_EQ(ErrorOf([] { ParseJson(R"([0, {"b": [1, {"c": 1, "c": 1}]}])", "m.json"); }),
            "m.json:/1/b/1: member \"c\" appears twice, expected unique member names");
  EXPECT_EQ(ErrorOf([] { ParseJson(R"({"k": 1, "k": 1})", "m.json"); }),
            "m.json:/: member \"k\" appears twice, expected unique member names");
}

TEST(JsonTest, NestingIsLimitedAtTheBracketThatPassesTheLimit) {
  // kMaxJsonDepth levels parse; one more is refused at its bracket, whether
  // the document closes or not (a hostile `[[[...` never does).
  const std::string ok = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
  EXPECT_TRUE(ParseJson(ok, "m.json").root().is_array());
  const std::string deep = "[\n " + std::string(kMaxJsonDepth, '[');
  EXPECT_EQ(ErrorOf([&] { ParseJson(deep, "m.json"); }),
            "m.json:2:513: arrays and objects nested 513 deep, expected at most 512 (the JSON "
            "depth limit)");
  std::string objects;
  for (size_t i = 0; i <= kMaxJsonDepth; ++i) objects += "{\"a\\\"[{\": ";
  EXPECT_THAT(ErrorOf([&] { ParseJson(objects, "m.json"); }),
              ::testing::StartsWith(fmt::format("m.json:1:{}: arrays and objects nested 513 deep",
                                                kMaxJsonDepth * 10 + 1)));
  // A syntax error before the limit is reported as such.
  EXPECT_THAT(ErrorOf([&] { ParseJson("[1 2" + std::string(600, '['), "m.json"); }),
              ::testing::StartsWith("m.json:1:4: invalid JSON"));
  // Duplicates deep down still name their whole pointer.
  std::string nested = std::string(300, '[') + R"({"k": 1, "k": 2})" + std::string(300, ']');
  std::string pointer;
  for (int i = 0; i < 300; ++i) pointer += "/0";
  EXPECT_EQ(ErrorOf([&] { ParseJson(nested, "m.json"); }),
            "m.json:" + pointer + ": member \"k\" appears twice, expected unique member names");
}

TEST(JsonTest, AccessorsFailWithPointers) {
  JsonDocument doc =
      ParseJson(R"({"p": [0.5, 0.25, 0.2], "m": [[1, 0], [0.5, 0.6]], "n": -1, "s": "",
                                   "a~b/c": {"v": [1, 2]}})",
                "m.json");
  JsonValue r = doc.root();
  EXPECT_EQ(ErrorOf([&] { r.At("p").ProbabilityVector(3); }),
            "m.json:/p: probabilities sum to 0.95, expected 1 (within 1e-09)");
  EXPECT_EQ(ErrorOf([&] { r.At("m").StochasticMatrix(2, 2); }),
            "m.json:/m/1: row sums to 1.1, expected 1 (within 1e-09)");
  EXPECT_EQ(ErrorOf([&] { r.At("m").PositiveMatrix(2, 2); }),
            "m.json:/m/0/1: expected a positive number, found 0");
  EXPECT_EQ(ErrorOf([&] { r.At("m").Matrix(3, 2); }),
            "m.json:/m: expected an array of 3 elements, found 2");
  EXPECT_EQ(ErrorOf([&] { r.At("n").Int(0); }), "m.json:/n: expected an integer ≥ 0, found -1");
  EXPECT_EQ(ErrorOf([&] { r.At("n").Int(0, 5); }),
            "m.json:/n: expected an integer in [0, 5], found -1");
  EXPECT_EQ(ErrorOf([&] { r.At("s").Name(); }),
            "m.json:/s: expected a non-empty string, found \"\"");
  EXPECT_EQ(ErrorOf([&] { r.At("p").String(); }), "m.json:/p: expected a string, found an array");
  EXPECT_EQ(ErrorOf([&] { r.At("a~b/c").At("v").Vector(3); }),
            "m.json:/a~0b~1c/v: expected an array of 3 elements, found 2");
  EXPECT_EQ(ErrorOf([&] { r.At("zz"); }), "m.json:/: missing member \"zz\"");
  EXPECT_EQ(ErrorOf([&] {
              r.CheckKeys({"p", "m"});
            }),
            "m.json:/n: unknown member \"n\", expected one of \"p\", \"m\"");
  EXPECT_EQ(r.At("p").Vector()(2), 0.2);
  EXPECT_EQ(r.At("m").Matrix(2, 2)(1, 1), 0.6);
}

TEST(JsonTest, WritingIsDeterministicAndRejectsNonFinite) {
  Json j;
  j["z"] = 1;
  j["a"] = VectorToJson(Eigen::Vector3d(0.1, 1.0 / 3.0, -2.5e-300), "v");
  EXPECT_EQ(DumpJson(j), DumpJson(j));
  EXPECT_EQ(DumpJson(j).substr(0, 10), "{\n  \"z\": 1");  // Insertion order kept.
  JsonDocument back = ParseJson(DumpJson(j), "x.json");
  EXPECT_EQ(back.root().At("a").Vector(3)(1), 1.0 / 3.0);  // Shortest round-trip form.
  APPRENTICE_EXPECT_THROW_WITH(FiniteNumber(std::nan(""), "rate"), InvalidArgument, "rate is nan");
}

TEST(JsonTest, FormatHeaderCheck) {
  auto check = [](const std::string& text) {
    const JsonDocument doc = ParseJson(text, "f.json");
    return CheckFormatHeader(doc.root(), "apprentice-x", 2, "x");
  };
  EXPECT_EQ(check(R"({"format": "apprentice-x", "version": 2})"), 2);
  EXPECT_EQ(check(R"({"format": "apprentice-x", "version": 1})"), 1);
  EXPECT_EQ(
      testing::MessageOf<InputError>([&] { check(R"({"format": "apprentice-y", "version": 1})"); }),
      "f.json:/format: expected \"apprentice-x\", found \"apprentice-y\"");
  EXPECT_EQ(
      testing::MessageOf<InputError>([&] { check(R"({"format": "apprentice-x", "version": 3})"); }),
      "f.json:/version: x format version 3 is newer than this build of apprentice reads (up "
      "to 2); upgrade apprentice");
  EXPECT_EQ(testing::MessageOf<InputError>([&] {
              const JsonDocument doc = ParseJson(R"({"version": 7})", "m.json");
              CheckVersion(doc.root(), "\"hmm\" model", 1);
            }),
            "m.json:/version: \"hmm\" model version 7 is newer than this build of apprentice "
            "reads (up to 1); upgrade apprentice");
}

}  // namespace
}  // namespace apprentice::io
