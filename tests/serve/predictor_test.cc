// SPDX-License-Identifier: Apache-2.0
// Seed 004 sessions (src/serve/predictor.cc): the registry of a models DIR
// (primitive-tree files only, a broken one kept as its error), a session
// whose prediction messages equal what `apprentice assist live` computes
// (io::MakeLearner without learning) on the same frames, and the refusals
// of the assist frame message (wrong channel count, non-finite value, time
// going backwards, unknown type, unknown predictor).
#include "apprentice/serve/predictor.h"

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/json.h"
#include "apprentice/serve/client.h"
#include "apprentice/serve/server.h"
#include "serve/serve_fixture.h"
#include "test_paths.h"
#include "test_util.h"

namespace apprentice::serve {
namespace {

using ::testing::HasSubstr;

std::string GoldenTree() {
  const std::string path = apprentice::testing::TestDataDir() + "/golden/primitive_tree_v1.json";
  return io::ReadInputFile(path, io::JsonReadLimits());
}

// A models DIR: the golden tree (channels x, y, z), a JSON file that is no
// model, and a primitive-tree file that does not read.
struct ModelsDir {
  apprentice::testing::TempDir dir;
  ModelsDir() {
    dir.Write("tree.json", GoldenTree());
    dir.Write("system.json", R"({"format": "something-else"})");
    dir.Write("broken.json",
              R"({"format": "apprentice-model", "version": 1, "kind": "primitive-tree"})");
    dir.Write("notes.txt", "not json");
  }
};

// The golden file's three primitives (plateaus 3 apart, a ramp), repeated.
std::vector<std::vector<double>> Frames() {
  std::vector<std::vector<double>> out;
  for (int r = 0; r < 2; ++r) {
    for (int kind = 0; kind < 3; ++kind) {
      for (int t = 0; t < 36; ++t) {
        std::vector<double> x(3);
        for (int d = 0; d < 3; ++d) {
          x[static_cast<size_t>(d)] =
              3.0 * ((kind + d) % 3) + 0.5 * t / 36.0 + 0.03 * std::sin(7.0 * t + d);
        }
        out.push_back(x);
      }
    }
  }
  return out;
}

TEST(PredictorRegistry, ServesThePrimitiveTreeFilesOnly) {
  const ModelsDir m;
  const PredictorRegistry registry(m.dir.path().string());
  EXPECT_EQ(registry.names(), std::vector<std::string>{"tree"});
  EXPECT_EQ(registry.Find("tree")->model.channels, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { registry.Find("nope"); }),
              HasSubstr("no predictor \"nope\", expected one of tree"));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { registry.Find("broken"); }),
              HasSubstr("predictor \"broken\" is not served"));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { registry.Find("system"); }),
              HasSubstr("no predictor"));
}

TEST(PredictorRegistry, ADirOfModelFilesOnlyIsServedAndAnEmptyOneRefused) {
  const ModelsDir m;
  const std::string root = m.dir.path().string();
  const ModelRegistry objects(root);
  EXPECT_TRUE(objects.objects().empty());
  EXPECT_NO_THROW(RequireServable(root, objects, PredictorRegistry(root)));

  const apprentice::testing::TempDir empty;
  empty.Write("notes.json", R"({"format": "something-else"})");
  const std::string e = empty.path().string();
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>(
                  [&] { RequireServable(e, ModelRegistry(e), PredictorRegistry(e)); }),
              HasSubstr("expected something to serve"));
  const apprentice::testing::TempDir broken;
  broken.Write("broken.json",
               R"({"format": "apprentice-model", "version": 1, "kind": "primitive-tree"})");
  const std::string b = broken.path().string();
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>(
                  [&] { RequireServable(b, ModelRegistry(b), PredictorRegistry(b)); }),
              HasSubstr("found no readable model file (" + b + "/broken.json:"));
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>([&] { ModelRegistry(e + "/missing"); }),
              HasSubstr("expected a models folder"));
}

TEST(PredictorSession, PredictsAsAssistLiveOnTheSameFrames) {
  const ModelsDir m;
  const PredictorRegistry registry(m.dir.path().string());
  const auto model = registry.Find("tree");
  PredictorSession session("p1", model);
  const auto reference = io::MakeLearner(model->model, false);
  const auto nodes_before = model->model.nodes.size();
  int64_t line = 0;
  int predicted = 0;
  for (const auto& x : Frames()) {
    ++line;
    // Through the wire format, as a client sends it.
    const AssistMessage parsed =
        ParseAssistMessage(FormatAssistFrame(0.05 * static_cast<double>(line), x), line, 3);
    ASSERT_TRUE(std::holds_alternative<AssistFrame>(parsed));
    std::vector<std::string> out;
    ASSERT_TRUE(session.Push(std::get<AssistFrame>(parsed), line, out));
    ASSERT_EQ(out.size(), 1u);
    const assist::LearnerUpdate u = reference->Push(Eigen::Map<const Eigen::VectorXd>(x.data(), 3));
    const auto j = nlohmann::json::parse(out[0]);
    EXPECT_EQ(j["type"], "prediction");
    EXPECT_EQ(j["frame"], u.frame);
    EXPECT_EQ(j["node"], u.current);
    EXPECT_EQ(j["next"], u.next);
    EXPECT_EQ(j["p_next"].get<double>(), u.p_next);
    // The frame itself, for watchers (the dashboard plots it).
    EXPECT_EQ(j["values"], nlohmann::json(x));
    ASSERT_EQ(j["mean"].is_null(), !u.prediction.has_value()) << "frame " << line;
    if (!u.prediction) continue;
    ++predicted;
    EXPECT_EQ(j["state"], u.prediction->state);
    for (Eigen::Index d = 0; d < 3; ++d) {
      EXPECT_EQ(j["mean"][d].get<double>(), u.prediction->mean(d));
      for (Eigen::Index e = 0; e < 3; ++e) {
        EXPECT_EQ(j["covariance"][d][e].get<double>(), u.prediction->covariance(d, e));
      }
    }
  }
  EXPECT_GT(predicted, 100);
  EXPECT_EQ(session.frames(), line);
  // The shared model is not changed by its sessions.
  EXPECT_EQ(model->model.nodes.size(), nodes_before);
}

MessageError ErrorOf(const AssistMessage& m) {
  EXPECT_TRUE(std::holds_alternative<MessageError>(m));
  return std::holds_alternative<MessageError>(m) ? std::get<MessageError>(m) : MessageError{};
}

TEST(PredictorSession, RefusesHostileFramesAndGoesOn) {
  auto e = ErrorOf(ParseAssistMessage(R"({"type":"frame","time":1,"values":[1,2]})", 4, 3));
  EXPECT_EQ(e.line, 4);
  EXPECT_EQ(e.field, "/values");
  EXPECT_THAT(e.expected, HasSubstr("an array of 3 numbers"));
  EXPECT_EQ(e.found, "an array of 2");
  e = ErrorOf(ParseAssistMessage(R"({"type":"frame","time":1,"values":[1,null,2]})", 5, 3));
  EXPECT_EQ(e.field, "/values/1");
  e = ErrorOf(ParseAssistMessage(R"({"type":"frame","time":1,"values":[1,2,3],"bend":[]})", 6, 3));
  EXPECT_EQ(e.field, "/bend");
  e = ErrorOf(ParseAssistMessage(R"({"type":"frame","values":[1,2,3]})", 7, 3));
  EXPECT_EQ(e.field, "/time");
  e = ErrorOf(ParseAssistMessage(R"({"type":"hello","version":1})", 8, 3));
  EXPECT_EQ(e.field, "/type");
  e = ErrorOf(ParseAssistMessage("{\"type\":\"frame\",\"time\":1,\"values\":[1,2,1e999]}", 9, 3));
  EXPECT_EQ(e.field, "");
  EXPECT_TRUE(std::holds_alternative<End>(ParseAssistMessage(R"({"type":"end"})", 10, 3)));

  const ModelsDir m;
  const PredictorRegistry registry(m.dir.path().string());
  PredictorSession session("p1", registry.Find("tree"));
  std::vector<std::string> out;
  ASSERT_TRUE(session.Push({1.0, {0, 3, 6}}, 1, out));
  EXPECT_FALSE(session.Push({1.0, {0, 3, 6}}, 2, out));
  EXPECT_FALSE(session.Push({2.0, {0, 3}}, 3, out));
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(nlohmann::json::parse(out[1])["type"], "error");
  EXPECT_EQ(nlohmann::json::parse(out[1])["field"], "/time");
  EXPECT_EQ(nlohmann::json::parse(out[2])["field"], "/values");
  EXPECT_EQ(session.frames(), 1);
  ASSERT_TRUE(session.Push({1.05, {0, 3, 6}}, 4, out));
  EXPECT_EQ(nlohmann::json::parse(out.back())["frame"], 1);
}

// The messages of an offline PredictorSession over Frames() (time 0.05 k).
std::vector<std::string> OfflinePredictions(std::shared_ptr<const PredictorModel> model) {
  PredictorSession session("offline", std::move(model));
  std::vector<std::string> out;
  int64_t line = 0;
  for (const auto& x : Frames()) {
    ++line;
    session.Push({0.05 * static_cast<double>(line), x}, line, out);
  }
  return out;
}

std::vector<std::string> OfType(const std::vector<std::string>& messages, const char* type) {
  std::vector<std::string> out;
  for (const auto& m : messages) {
    if (testing::TypeOf(m) == type) out.push_back(m);
  }
  return out;
}

TEST(PredictorServer, WebSocketAndTcpSessionsPredictAsTheOfflineSession) {
  const ModelsDir m;
  auto predictors = std::make_shared<const PredictorRegistry>(m.dir.path().string());
  ServerOptions options = testing::TestOptions();
  options.predictors = predictors;
  Server server(testing::Data().models, options);
  server.Start();
  const std::vector<std::string> expected = OfflinePredictions(predictors->Find("tree"));

  // WebSocket: the predictor in a hello.
  std::vector<std::string> ws;
  {
    WsClient client("127.0.0.1", server.port(), "/ws");
    client.Send(R"({"type":"hello","version":1,"predictor":"tree"})");
    int64_t line = 0;
    for (const auto& x : Frames())
      client.Send(FormatAssistFrame(0.05 * static_cast<double>(++line), x));
    client.Send(FormatEnd());
    while (auto msg = client.Receive()) ws.push_back(*msg);
  }
  ASSERT_FALSE(ws.empty());
  EXPECT_EQ(testing::TypeOf(ws.front()), "welcome");
  EXPECT_EQ(nlohmann::json::parse(ws.front())["channels"], nlohmann::json({"x", "y", "z"}));
  EXPECT_EQ(nlohmann::json::parse(ws.front())["horizon_frames"].get<double>(),
            predictors->Find("tree")->model.options.predict.horizon);
  EXPECT_EQ(OfType(ws, "prediction"), expected);
  EXPECT_EQ(testing::TypeOf(ws.back()), "end");

  // TCP: "# predictor=NAME", a header, assist CSV lines.
  std::string text = "# predictor=tree\ntime,x,y,z\n";
  int64_t line = 0;
  for (const auto& x : Frames()) {
    text += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g}\n", 0.05 * static_cast<double>(++line),
                        x[0], x[1], x[2]);
  }
  testing::RawSocket tcp(server.tcp_port());
  ASSERT_TRUE(tcp.Send(text));
  tcp.ShutdownSend();
  const std::vector<std::string> lines = testing::Lines(tcp.ReadAll());
  EXPECT_EQ(OfType(lines, "prediction"), expected);

  // An unknown predictor and a wrong channel count are answered on the session.
  EXPECT_THAT(testing::FirstMessage(server.port(), "/ws?predictor=nope"),
              HasSubstr("no predictor \\\"nope\\\", expected one of tree"));
  EXPECT_EQ(testing::RefusedField(server.port(), "/ws?predictor=tree",
                                  R"({"type":"frame","time":1,"values":[1,2]})"),
            "/values");
  server.Stop();
}

}  // namespace
}  // namespace apprentice::serve
