// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/protocol.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

namespace apprentice::serve {
namespace {

MessageError ErrorOf(const std::string& text, int64_t line = 7) {
  const ClientMessage m = ParseClientMessage(text, line);
  const auto* e = std::get_if<MessageError>(&m);
  EXPECT_NE(e, nullptr) << text;
  return e ? *e : MessageError{};
}

TEST(Protocol, FrameRoundTripsWithMissingValues) {
  primitives::RawFrame f;
  f.time = 0.15;
  f.bend = {1, 2, NAN, 4, 5.5};
  f.pressure = {0, 0, 0, 0, 0.25};
  f.position = {0.1, -0.2, 0.3};
  f.quaternion = {1, 0, 0, 0};
  const ClientMessage m = ParseClientMessage(FormatFrame(f), 1);
  ASSERT_TRUE(std::holds_alternative<Frame>(m));
  const primitives::RawFrame& g = std::get<Frame>(m).frame;
  EXPECT_EQ(g.time, 0.15);
  EXPECT_TRUE(std::isnan(g.bend[2]));
  EXPECT_EQ(g.bend[4], 5.5);
  EXPECT_EQ(g.position[1], -0.2);
  // A group left out is missing.
  const ClientMessage only_time = ParseClientMessage(R"({"type":"frame","time":1})", 2);
  ASSERT_TRUE(std::holds_alternative<Frame>(only_time));
  EXPECT_TRUE(std::isnan(std::get<Frame>(only_time).frame.quaternion[0]));
}

TEST(Protocol, HelloAndEnd) {
  const ClientMessage h = ParseClientMessage(
      FormatHello({.object = "bottle_big", .variant = "small", .name = "glove"}), 1);
  ASSERT_TRUE(std::holds_alternative<Hello>(h));
  EXPECT_EQ(std::get<Hello>(h).object, "bottle_big");
  EXPECT_EQ(std::get<Hello>(h).variant, "small");
  const ClientMessage e = ParseClientMessage(FormatEnd({.end_s = 3.5}), 9);
  ASSERT_TRUE(std::holds_alternative<End>(e));
  EXPECT_EQ(std::get<End>(e).end_s, 3.5);
}

TEST(Protocol, RefusesWithLineFieldExpectedAndFound) {
  MessageError e = ErrorOf(R"({"type":"frame","time":1,"bend":[1,2,"x",4,5]})");
  EXPECT_EQ(e.line, 7);
  EXPECT_EQ(e.field, "/bend/2");
  EXPECT_EQ(e.expected, "a finite number or null");
  EXPECT_EQ(e.found, "\"x\"");
  EXPECT_EQ(e.Describe(),
            "message 7, field /bend/2: expected a finite number or null, found \"x\"");
  // A wrong channel count.
  e = ErrorOf(R"({"type":"frame","time":1,"position":[1,2]})");
  EXPECT_EQ(e.field, "/position");
  EXPECT_EQ(e.found, "an array of 2");
  e = ErrorOf(R"({"type":"frame","bend":[1,2,3,4,5]})");
  EXPECT_EQ(e.field, "/time");
  e = ErrorOf(R"({"type":"frame","time":1,"tempo":2})");
  EXPECT_EQ(e.field, "/tempo");
  e = ErrorOf(R"({"type":"jump"})");
  EXPECT_EQ(e.field, "/type");
  EXPECT_EQ(e.found, "\"jump\"");
  e = ErrorOf(R"({"type":"hello","version":2})");
  EXPECT_EQ(e.field, "/version");
  e = ErrorOf(R"({"time":1})");
  EXPECT_EQ(e.field, "/type");
  EXPECT_EQ(e.found, "nothing");
}

TEST(Protocol, RefusesMalformedAndHostileText) {
  EXPECT_THAT(ErrorOf("{\"type\":\"frame\",").found, ::testing::HasSubstr("message:1:"));
  EXPECT_EQ(ErrorOf("[1,2]").found, "an array of 2");
  EXPECT_EQ(ErrorOf(std::string(1000, '\0')).expected, "a JSON object");
  EXPECT_THAT(ErrorOf(std::string(100000, '[')).found, ::testing::HasSubstr("512"));
  EXPECT_THAT(ErrorOf(R"({"type":"end","type":"end"})").found, ::testing::HasSubstr("type"));
  EXPECT_EQ(ErrorOf("\"\xff\xfe\"").expected, "a JSON object");
  // Invalid UTF-8 inside a string that is echoed back is formatted, not thrown.
  const MessageError e = ErrorOf("{\"type\":\"\xff\"}");
  EXPECT_TRUE(nlohmann::json::accept(Format(e)));
}

TEST(Protocol, ServerMessagesAreJsonWithTheirType) {
  const auto j = nlohmann::json::parse(Format(MessageError{3, "/bend/1", "a number", "\"x\""}));
  EXPECT_EQ(j["type"], "error");
  EXPECT_EQ(j["line"], 3);
  EXPECT_EQ(j["field"], "/bend/1");
  EXPECT_EQ(nlohmann::json::parse(Format(Operation{1, "G", "", 0.5, 0.4}))["location"], nullptr);
  const auto plan = nlohmann::json::parse(
      Format(Plan{.time_s = 2, .final = true, .steps = {{"G", "L1"}}, .process = std::nullopt}));
  EXPECT_EQ(plan["process"], nullptr);
  EXPECT_EQ(plan["steps"][0]["location"], "L1");
  EXPECT_EQ(nlohmann::json::parse(FormatSessionEnd({"s1", "idle", 4, ""}))["type"], "session_end");
  EXPECT_EQ(nlohmann::json::parse(Format(Backpressure{10, 20}))["limit"], 20);
}

}  // namespace
}  // namespace apprentice::serve
