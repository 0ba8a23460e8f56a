// SPDX-License-Identifier: Apache-2.0
// Seed 001 recogniser sessions of `apprentice serve` (docs/serve.md section 8):
// the models DIR's svm-hmm-recognizer files, and a session's gestures equal to
// SvmHmmInputStream's on the same frames, over WebSocket and TCP.

#include "apprentice/serve/recognizer.h"

#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/serve/client.h"
#include "apprentice/serve/replay.h"
#include "apprentice/serve/server.h"
#include "recognition/synthetic_segmentation.h"
#include "serve/serve_fixture.h"
#include "test_util.h"

namespace apprentice::serve {
namespace {

using ::testing::HasSubstr;

// A small, fast recogniser of the synthetic segmentation dataset: fixed SVM
// parameters and decoder (no grid, no inner selection), a Gaussian filter so
// that the pipeline has a latency, and context offsets.
recognition::SvmHmmOptions TinyOptions() {
  recognition::SvmHmmOptions o;
  o.features = {.set = "all", .scaling = "z-score", .median_window = 0, .gaussian_sigma = 1.0};
  o.features.context_offsets = {2};
  o.subsample = 3;
  o.svm = classify::SvmParameters{10.0, 1.0};
  o.hmm = recognition::DefaultClassifierHmmOptions();
  return o;
}

// A models DIR: a servable recogniser, one with a per-trial normalisation
// (not servable live), a broken file of the kind, and a JSON file that is no
// model. The test trial is the dataset's last.
struct RecognizersDir {
  apprentice::testing::TempDir dir;
  Dataset data = recognition::MakeDataset(1.5);
  RecognizersDir() {
    const Provenance p = CurrentProvenance("test", 0, 1, 1);
    recognition::WriteSvmHmmRecognizer(
        dir / "gestures.json", recognition::FitSvmHmmRecognizer(data, {0, 1, 2, 3}, TinyOptions()),
        p);
    recognition::SvmHmmOptions normalised = TinyOptions();
    normalised.features.trial_normalisation = "center";
    recognition::WriteSvmHmmRecognizer(
        dir / "centred.json", recognition::FitSvmHmmRecognizer(data, {0, 1, 2, 3}, normalised), p);
    dir.Write("broken.json",
              R"({"format": "apprentice-model", "version": 1, "kind": "svm-hmm-recognizer"})");
    dir.Write("system.json", R"({"format": "something-else"})");
  }
  const TimeSeries& series() const { return data[data.size() - 1].primary_stream(); }
};

// The labels SvmHmmInputStream gives the test trial's frames with `lag`.
std::vector<int32_t> Expected(const RecognizerModel& m, const TimeSeries& series, int64_t lag) {
  recognition::SvmHmmInputStream stream(m.recognizer, lag);
  std::vector<int32_t> out;
  for (Eigen::Index t = 0; t < series.num_frames(); ++t) {
    const Eigen::VectorXd row = series.frames().row(t).transpose();
    const std::vector<int32_t> got = stream.Push(
        series.Time(t), std::span<const double>(row.data(), static_cast<size_t>(row.size())));
    out.insert(out.end(), got.begin(), got.end());
  }
  const std::vector<int32_t> rest = stream.Finish();
  out.insert(out.end(), rest.begin(), rest.end());
  return out;
}

// The ids of the gesture messages, checking that they name every frame in
// order and that the label names the id.
std::vector<int32_t> Gestures(const std::vector<std::string>& messages,
                              const std::vector<std::string>& labels) {
  std::vector<int32_t> out;
  for (const auto& text : messages) {
    if (testing::TypeOf(text) != "gesture") continue;
    const nlohmann::json m = nlohmann::json::parse(text);
    EXPECT_EQ(m["frame"].get<int64_t>(), static_cast<int64_t>(out.size()));
    out.push_back(m["id"].get<int32_t>());
    EXPECT_EQ(m["label"], labels.at(static_cast<size_t>(out.back())));
  }
  return out;
}

TEST(RecognizerRegistry, ServesTheLiveRecognizersAndSaysWhyNotTheOthers) {
  const RecognizersDir m;
  const RecognizerRegistry registry(m.dir.path().string());
  EXPECT_EQ(registry.names(), std::vector<std::string>{"gestures"});
  const auto model = registry.Find("gestures");
  EXPECT_EQ(model->channels, (std::vector<std::string>{"slave_left_pos_x", "slave_left_pos_y"}));
  ASSERT_EQ(registry.errors().size(), 2u);
  EXPECT_THAT(registry.errors().at("centred"), HasSubstr("needs the whole trial"));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { registry.Find("centred"); }),
              HasSubstr("recognizer \"centred\" is not served"));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { registry.Find("nope"); }),
              HasSubstr("no recognizer \"nope\", expected one of gestures"));
  // A DIR of recognisers only is servable.
  const std::string root = m.dir.path().string();
  EXPECT_NO_THROW(RequireServable(root, ModelRegistry(root), PredictorRegistry(root), &registry));
}

// With a lag as long as the stream, a session's labels are the batch
// recogniser's (apprentice recognize run) bit for bit; a bad frame is one
// error and changes nothing.
TEST(RecognizerSession, WithALongLagGivesTheBatchLabels) {
  const RecognizersDir m;
  const RecognizerRegistry registry(m.dir.path().string());
  const auto model = registry.Find("gestures");
  const TimeSeries& series = m.series();
  RecognizerSession session("s1", model, series.num_frames());
  std::vector<std::string> out;
  for (Eigen::Index t = 0; t < series.num_frames(); ++t) {
    const Eigen::VectorXd row = series.frames().row(t).transpose();
    ASSERT_TRUE(session.Push({series.Time(t), {row.data(), row.data() + row.size()}}, t + 1, out));
    if (t == 3) {
      std::vector<std::string> refused;
      EXPECT_FALSE(session.Push({series.Time(t), {0.0, 0.0}}, 99, refused));
      ASSERT_EQ(refused.size(), 1u);
      EXPECT_EQ(nlohmann::json::parse(refused[0])["field"], "/time");
    }
  }
  EXPECT_EQ(session.frames(), series.num_frames());
  session.Finish(out);
  const std::vector<int32_t> batch =
      model->recognizer.Recognize(m.data[m.data.size() - 1]).labels.labels();
  EXPECT_EQ(Gestures(out, model->recognizer.labels().names()), batch);
  // The hello that names a recogniser reads back.
  Hello hello;
  hello.recognizer = "gestures";
  const ClientMessage parsed = ParseClientMessage(FormatHello(hello), 1);
  ASSERT_TRUE(std::holds_alternative<Hello>(parsed));
  EXPECT_EQ(std::get<Hello>(parsed).recognizer, "gestures");
}

TEST(RecognizerServer, WebSocketAndTcpSessionsGiveTheInputStreamsLabels) {
  const RecognizersDir m;
  auto recognizers = std::make_shared<const RecognizerRegistry>(m.dir.path().string());
  ServerOptions options = testing::TestOptions();
  options.recognizers = recognizers;
  options.recognizer_lag = 10;
  Server server(testing::Data().models, options);
  server.Start();
  const auto model = recognizers->Find("gestures");
  const std::vector<std::string>& labels = model->recognizer.labels().names();
  const TimeSeries& series = m.series();
  const std::vector<int32_t> expected = Expected(*model, series, options.recognizer_lag);
  ASSERT_EQ(static_cast<Eigen::Index>(expected.size()), series.num_frames());

  // WebSocket: the recogniser in a hello.
  std::vector<std::string> ws;
  {
    WsClient client("127.0.0.1", server.port(), "/ws");
    client.Send(R"({"type":"hello","version":1,"recognizer":"gestures"})");
    for (Eigen::Index t = 0; t < series.num_frames(); ++t) {
      const Eigen::VectorXd row = series.frames().row(t).transpose();
      client.Send(FormatAssistFrame(series.Time(t), {row.data(), row.data() + row.size()}));
    }
    client.Send(FormatEnd());
    while (auto msg = client.Receive()) ws.push_back(*msg);
  }
  ASSERT_FALSE(ws.empty());
  const nlohmann::json welcome = nlohmann::json::parse(ws.front());
  EXPECT_EQ(welcome["type"], "welcome");
  EXPECT_EQ(welcome["recognizer"], "gestures");
  EXPECT_EQ(welcome["channels"], nlohmann::json(model->channels));
  EXPECT_EQ(welcome["labels"], nlohmann::json(labels));
  EXPECT_EQ(welcome["latency_frames"].get<int64_t>(),
            recognition::SvmHmmInputStream(model->recognizer, options.recognizer_lag).latency());
  EXPECT_EQ(Gestures(ws, labels), expected);
  EXPECT_EQ(testing::TypeOf(ws.back()), "end");

  // TCP: "# recognizer=NAME", a header, assist CSV lines.
  std::string text = "# recognizer=gestures\ntime,slave_left_pos_x,slave_left_pos_y\n";
  for (Eigen::Index t = 0; t < series.num_frames(); ++t) {
    text += fmt::format("{:.17g},{:.17g},{:.17g}\n", series.Time(t), series.frames()(t, 0),
                        series.frames()(t, 1));
  }
  testing::RawSocket tcp(server.tcp_port());
  ASSERT_TRUE(tcp.Send(text));
  tcp.ShutdownSend();
  EXPECT_EQ(Gestures(testing::Lines(tcp.ReadAll()), labels), expected);

  // An unknown recogniser, one not servable, and a wrong channel count are
  // answered on the session.
  const std::string refused = testing::FirstMessage(server.port(), "/ws?recognizer=nope");
  EXPECT_EQ(nlohmann::json::parse(refused)["field"], "/recognizer");
  EXPECT_THAT(refused, HasSubstr("no recognizer \\\"nope\\\", expected one of gestures"));
  EXPECT_THAT(testing::FirstMessage(server.port(), "/ws?recognizer=centred"),
              HasSubstr("needs the whole trial"));
  EXPECT_EQ(testing::RefusedField(server.port(), "/ws?recognizer=gestures",
                                  R"({"type":"frame","time":1,"values":[1,2,3]})"),
            "/values");
  server.Stop();
}

// The replay client of `apprentice stream --recognizer` (serve/replay.h): two
// sessions of the test trial at once, each receiving one gesture per frame,
// the input stream's labels with the server's lag, listed in the --json form.
TEST(RecognizerReplay, EverySessionReceivesTheInputStreamsLabels) {
  const RecognizersDir m;
  auto recognizers = std::make_shared<const RecognizerRegistry>(m.dir.path().string());
  ServerOptions options = testing::TestOptions();
  options.recognizers = recognizers;
  options.recognizer_lag = 4;
  Server server(testing::Data().models, options);
  server.Start();
  const auto model = recognizers->Find("gestures");
  const TimeSeries& series = m.series();
  const std::vector<int32_t> expected = Expected(*model, series, options.recognizer_lag);
  const ReplayRecording recording{.id = "trial", .end_s = series.end_time(), .assist = series};
  const ReplayOptions replay{.url = fmt::format("ws://127.0.0.1:{}", server.port()),
                             .rate = 0,
                             .sessions = 2,
                             .recognizer = "gestures"};
  const ReplayResult r = Replay({recording}, replay);
  server.Stop();
  ASSERT_EQ(r.sessions.size(), 2u);
  const std::vector<std::string>& labels = model->recognizer.labels().names();
  for (const ReplaySession& s : r.sessions) {
    EXPECT_EQ(s.failure, "");
    EXPECT_EQ(s.frames_sent, series.num_frames());
    ASSERT_EQ(s.gestures.size(), expected.size());
    for (size_t k = 0; k < expected.size(); ++k) {
      EXPECT_EQ(s.gestures[k].frame, static_cast<int64_t>(k));
      EXPECT_EQ(s.gestures[k].id, expected[k]);
      EXPECT_EQ(s.gestures[k].label, labels.at(static_cast<size_t>(expected[k])));
    }
  }
  const io::Json json = ToJson(r);
  EXPECT_EQ(json["gestures"].get<size_t>(), 2 * expected.size());
  EXPECT_EQ(json["sessions"][0]["recognizer"], "gestures");
  EXPECT_EQ(json["sessions"][1]["gestures"][0]["label"],
            labels.at(static_cast<size_t>(expected[0])));
  // A replay names a predictor or a recogniser, not both.
  ReplayOptions both = replay;
  both.predictor = "tree";
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { Validate(both); }),
              HasSubstr("found both"));
}

}  // namespace
}  // namespace apprentice::serve
