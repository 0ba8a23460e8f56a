// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/server.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "apprentice/core/error.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/serve/client.h"
#include "serve/serve_fixture.h"
#include "test_util.h"

namespace apprentice::serve {
namespace {

using testing::Data;
using testing::Decisions;
using ::testing::HasSubstr;
using testing::TypeOf;

TEST(Server, WebSocketAndTcpSessionsDecideAsTheOfflineSession) {
  apprentice::testing::TempDir dir;
  Server server(Data().models, testing::TestOptions(dir / "plans"));
  server.Start();
  ASSERT_GT(server.port(), 0);
  ASSERT_GT(server.tcp_port(), 0);
  const testing::Recording& r = Data().processes.at(0);
  const std::vector<std::string> reference = testing::Reference(r);
  ASSERT_FALSE(reference.empty());

  const std::vector<std::string> ws = testing::StreamWs(server.port(), r);
  ASSERT_FALSE(ws.empty());
  EXPECT_EQ(TypeOf(ws.front()), "welcome");
  EXPECT_EQ(TypeOf(ws.back()), "end");
  EXPECT_EQ(Decisions(ws), reference);
  const auto end = nlohmann::json::parse(ws.back());
  EXPECT_EQ(end["reason"], "client");
  EXPECT_EQ(end["frames"], static_cast<int64_t>(r.frames.size()));
  const std::string plan_file = end["plan_file"];
  const pbd::ActionPlan plan = pbd::ReadActionPlan(dir / ("plans/" + plan_file));
  EXPECT_EQ(plan.object, "bottle_big");

  const std::vector<std::string> tcp = testing::StreamTcp(server.tcp_port(), r);
  EXPECT_EQ(Decisions(tcp), reference);
  ASSERT_FALSE(tcp.empty());
  EXPECT_EQ(TypeOf(tcp.back()), "end");
  EXPECT_EQ(server.metrics().frames_in(), 2 * static_cast<int64_t>(r.frames.size()));
  EXPECT_EQ(server.metrics().frames_dropped(), 0);
  server.Stop();
}

TEST(Server, HelloNamesTheObjectAndBadMessagesAreAnsweredOnTheSession) {
  Server server(Data().models, testing::TestOptions());
  server.Start();
  WsClient c("127.0.0.1", server.port(), "/ws");
  const auto& frames = Data().processes.at(1).frames;
  c.Send(FormatFrame(frames[0]));  // before any hello
  auto m = c.Receive();
  ASSERT_TRUE(m);
  EXPECT_THAT(*m, HasSubstr("a hello naming the object first"));
  c.Send(FormatHello({.object = "teapot"}));
  m = c.Receive();
  ASSERT_TRUE(m);
  EXPECT_EQ(nlohmann::json::parse(*m)["field"], "/object");
  c.Send(FormatHello({.object = "bottle_big", .name = "glove-1"}));
  m = c.Receive();
  ASSERT_TRUE(m);
  EXPECT_EQ(TypeOf(*m), "welcome");
  const std::string session = nlohmann::json::parse(*m)["session"];
  c.Send(FormatFrame(frames[0]));
  c.Send("{\"type\":\"frame\",");                          // malformed JSON
  c.Send(FormatFrame(frames[0]));                          // out of time order
  c.Send(R"({"type":"frame","time":99,"bend":[1,2,3]})");  // wrong channel count
  c.Send(FormatFrame(frames[1]));
  c.Send(FormatEnd());
  std::vector<nlohmann::json> errors;
  bool ended = false;
  while (auto x = c.Receive()) {
    const auto j = nlohmann::json::parse(*x);
    if (j["type"] == "error") errors.push_back(j);
    if (j["type"] == "end") {
      ended = true;
      EXPECT_EQ(j["frames"], 2);
    }
  }
  EXPECT_TRUE(ended);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0]["line"], 5);
  EXPECT_EQ(errors[1]["line"], 6);
  EXPECT_EQ(errors[1]["field"], "/time");
  EXPECT_EQ(errors[2]["line"], 7);
  EXPECT_EQ(errors[2]["field"], "/bend");
  server.Stop();
}

TEST(Server, HttpEndpoints) {
  Server server(Data().models, testing::TestOptions());
  server.Start();
  const std::string health = testing::HttpGet(server.port(), "/health");
  EXPECT_THAT(health, HasSubstr("200 OK"));
  EXPECT_THAT(health, HasSubstr(R"("status":"ok")"));
  const std::string metrics = testing::HttpGet(server.port(), "/metrics");
  for (const char* name :
       {"apprentice_sessions ", "apprentice_frames_in_total ", "apprentice_frames_dropped_total ",
        "apprentice_queue_depth ", "apprentice_frame_latency_seconds_bucket{le=\"+Inf\"}"}) {
    EXPECT_THAT(metrics, HasSubstr(name));
  }
  EXPECT_THAT(metrics, HasSubstr("text/plain; version=0.0.4"));
  // A live session is listed in /sessions.
  WsClient c("127.0.0.1", server.port(), "/ws?object=bottle_big");
  ASSERT_TRUE(c.Receive());
  const std::string sessions = testing::HttpGet(server.port(), "/sessions");
  EXPECT_THAT(sessions, HasSubstr(R"("object":"bottle_big")"));
  EXPECT_THAT(sessions, HasSubstr(R"("transport":"ws")"));
  EXPECT_THAT(testing::HttpGet(server.port(), "/"), HasSubstr("/sessions"));
  EXPECT_THAT(testing::HttpGet(server.port(), "/index.html"), HasSubstr("text/html"));
  EXPECT_THAT(testing::HttpGet(server.port(), "/../etc/passwd"), HasSubstr("404"));
  EXPECT_THAT(testing::HttpGet(server.port(), "/nothing"), HasSubstr("404 Not Found"));
  server.Stop();
}

TEST(Server, WatchersReceiveCopiesAndSessionEvents) {
  Server server(Data().models, testing::TestOptions());
  server.Start();
  WsClient lobby("127.0.0.1", server.port(), "/ws/watch");
  WsClient c("127.0.0.1", server.port(), "/ws?object=bottle_big");
  const auto welcome = c.Receive();
  ASSERT_TRUE(welcome);
  const std::string id = nlohmann::json::parse(*welcome)["session"];
  const auto start = lobby.Receive();
  ASSERT_TRUE(start);
  EXPECT_EQ(nlohmann::json::parse(*start)["type"], "session_start");
  WsClient watcher("127.0.0.1", server.port(), "/ws/watch?session=" + id);
  const auto copy = watcher.Receive();  // the welcome first
  ASSERT_TRUE(copy);
  EXPECT_EQ(*copy, *welcome);
  for (const auto& f : Data().processes.at(2).frames) c.Send(FormatFrame(f));
  c.Send(FormatEnd());
  std::vector<std::string> mine, theirs;
  while (auto m = c.Receive()) mine.push_back(*m);
  while (auto m = watcher.Receive()) theirs.push_back(*m);
  EXPECT_EQ(Decisions(theirs), Decisions(mine))
      << theirs.size() << " of " << mine.size() << "; " << server.metrics().Prometheus();
  EXPECT_EQ(TypeOf(theirs.back()), "end");
  const auto over = lobby.Receive();
  ASSERT_TRUE(over);
  EXPECT_EQ(nlohmann::json::parse(*over)["type"], "session_end");
  // An unknown session is refused.
  WsClient nobody("127.0.0.1", server.port(), "/ws/watch?session=s999");
  const auto refused = nobody.Receive();
  ASSERT_TRUE(refused);
  EXPECT_EQ(TypeOf(*refused), "error");
  server.Stop();
}

TEST(Server, IdleClientsAreClosedAndStopWritesThePlans) {
  apprentice::testing::TempDir dir;
  ServerOptions options = testing::TestOptions(dir / "plans");
  options.idle_timeout_s = 0.5;
  Server server(Data().models, options);
  server.Start();
  const auto& frames = Data().processes.at(3).frames;
  // An idle client (a half-open connection looks the same to the server).
  WsClient idle("127.0.0.1", server.port(), "/ws?object=bottle_big");
  for (size_t i = 0; i < 100; ++i) idle.Send(FormatFrame(frames[i]));
  std::string last;
  while (auto m = idle.Receive(std::chrono::seconds(5))) last = *m;
  EXPECT_EQ(nlohmann::json::parse(last)["reason"], "idle");
  // A client still streaming when the server stops.
  WsClient busy("127.0.0.1", server.port(), "/ws?object=bottle_big");
  for (size_t i = 0; i < 200; ++i) busy.Send(FormatFrame(frames[i]));
  ASSERT_TRUE(busy.Receive());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::thread stop([&server] { server.Stop(); });
  while (auto m = busy.Receive(std::chrono::seconds(5))) last = *m;
  stop.join();
  EXPECT_EQ(nlohmann::json::parse(last)["reason"], "shutdown");
  EXPECT_EQ(nlohmann::json::parse(last)["frames"], 200);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "plans")) {
    (void)pbd::ReadActionPlan(e.path().string());
    ++files;
  }
  EXPECT_EQ(files, 2);
  EXPECT_EQ(server.metrics().sessions(), 0);
}

TEST(Server, OptionsAreValidated) {
  ServerOptions o;
  o.queue = 1;
  EXPECT_THROW(Validate(o), InvalidArgument);
  o = {};
  o.idle_timeout_s = 0;
  EXPECT_THROW(Validate(o), InvalidArgument);
  o = {};
  o.port = 70000;
  EXPECT_THROW(Validate(o), InvalidArgument);
  o = {};
  o.bind = "not an address";
  o.port = 0;
  Server server(Data().models, o);
  EXPECT_THROW(server.Start(), InvalidArgument);
}

}  // namespace
}  // namespace apprentice::serve
