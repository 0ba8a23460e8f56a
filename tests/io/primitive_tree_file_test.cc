// SPDX-License-Identifier: Apache-2.0
// The "primitive-tree" model file (src/io/primitive_tree_file.cc): the golden
// v1 file, byte-identical round trips, a reloaded learner that predicts and
// keeps learning exactly as the one saved, one that does not learn, and
// malformed files refused at their JSON Pointer.
#include "apprentice/io/primitive_tree_file.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "models/hmm_parameters_fixtures.h"
#include "test_paths.h"
#include "test_util.h"

namespace apprentice::io {
namespace {

using apprentice::testing::MessageOf;
using models::fixtures::TestProvenance;
using ::testing::HasSubstr;

// Three 3-D primitives A, B, C repeated: plateaus 3 apart with a ramp and
// noise, 30 to 45 frames each.
FrameMatrix Demonstration(int rounds, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_int_distribution<int> frames(30, 45);
  std::vector<Eigen::RowVector3d> rows;
  for (int r = 0; r < rounds; ++r) {
    for (int kind = 0; kind < 3; ++kind) {
      const int n = frames(rng);
      for (int t = 0; t < n; ++t) {
        Eigen::RowVector3d x;
        for (int d = 0; d < 3; ++d) {
          x(d) = 3.0 * ((kind + d) % 3) + 0.5 * t / n + noise(rng);
        }
        rows.push_back(x);
      }
    }
  }
  FrameMatrix out(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t t = 0; t < rows.size(); ++t) out.row(static_cast<Eigen::Index>(t)) = rows[t];
  return out;
}

assist::LearnerOptions SmallOptions() {
  assist::LearnerOptions o;
  o.scale = Eigen::Vector3d::Constant(1.5);
  o.tree.encode.states = 3;
  o.tree.cutoff = 50.0;
  o.predict.window = 30;
  o.recognition_window = 30;
  return o;
}

void Feed(assist::OnlineLearner& learner, const FrameMatrix& x) {
  for (Eigen::Index t = 0; t < x.rows(); ++t) learner.Push(x.row(t).transpose());
  learner.Flush();
}

std::string Text(const PrimitiveTreeModel& m) {
  return DumpJson(PrimitiveTreeModelToJson(m, TestProvenance()));
}

PrimitiveTreeModel Learned() {
  assist::OnlineLearner learner(SmallOptions());
  Feed(learner, Demonstration(3, 1));
  return PrimitiveTreeModelOf(learner, {"x", "y", "z"}, 20.0);
}

// The golden file is Text(Learned()) as the build that added it wrote it; it
// is read, not relearned (learning is bit-exact per build and CPU only).
std::string GoldenPath() {
  return apprentice::testing::TestDataDir() + "/golden/primitive_tree_v1.json";
}

TEST(PrimitiveTreeGoldenV1Test, ReadsAndRewritesByteIdentical) {
  const std::string text = ReadInputFile(GoldenPath(), JsonReadLimits());
  const PrimitiveTreeModelFile f = ParsePrimitiveTreeModel(text, GoldenPath());
  EXPECT_EQ(f.header.kind, "primitive-tree");
  EXPECT_EQ(f.header.version, 1);
  EXPECT_EQ(f.model.channels, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(f.model.rate, 20.0);
  EXPECT_EQ(f.model.options.tree.encode.states, 3);
  // Written before the relative threshold and the channel units: read as
  // the absolute cutoff and the frames' own units, as they were learned.
  EXPECT_EQ(f.model.options.tree.relative_cutoff, 0.0);
  EXPECT_FALSE(f.model.options.channel_units);
  EXPECT_EQ(f.model.options.tree.encode.channel_scale.size(), 0);
  // Written before the anchor: seed 004's eq. 2 as written, as it predicted.
  EXPECT_EQ(f.model.options.predict.anchor, assist::PredictionAnchor::kModel);
  EXPECT_FALSE(f.model.nodes.empty());
  EXPECT_FALSE(f.model.graph.counts().empty());
  EXPECT_EQ(DumpJson(PrimitiveTreeModelToJson(f.model, f.header.provenance)), text);
}

TEST(PrimitiveTreeModelFileTest, KeepsWhereEachDemonstrationStarts) {
  assist::OnlineLearner learner(SmallOptions());
  Feed(learner, Demonstration(2, 1));
  const int32_t second = learner.tree().num_segments();
  Feed(learner, Demonstration(2, 2));
  const PrimitiveTreeModel m = PrimitiveTreeModelOf(learner, {"x", "y", "z"}, 20.0);
  ASSERT_GT(m.segments.size(), static_cast<size_t>(second));
  for (size_t s = 0; s < m.segments.size(); ++s) {
    EXPECT_EQ(m.segments[s].starts_stream, s == static_cast<size_t>(second)) << "segment " << s;
  }
  const std::string text = Text(m);
  EXPECT_NE(text.find("\"starts_stream\": true"), std::string::npos);
  const PrimitiveTreeModelFile back = ParsePrimitiveTreeModel(text, "t.json");
  EXPECT_EQ(back.model.segments[static_cast<size_t>(second)].starts_stream, true);
  EXPECT_EQ(Text(back.model), text);
}

TEST(PrimitiveTreeModelFileTest, RoundTripIsByteIdentical) {
  const PrimitiveTreeModel m = Learned();
  ASSERT_GE(m.nodes.size(), 3U);
  const std::string text = Text(m);
  const PrimitiveTreeModelFile back = ParsePrimitiveTreeModel(text, "t.json");
  EXPECT_EQ(Text(back.model), text);
  // The learner's defaults are kept: the relative threshold and the units.
  EXPECT_NE(text.find("\"relative_cutoff\": 0.1"), std::string::npos);
  EXPECT_NE(text.find("\"channel_units\": true"), std::string::npos);
  EXPECT_EQ(back.model.options.tree.relative_cutoff, 0.1);
  EXPECT_EQ(back.model.options.tree.encode.channel_scale, m.options.scale);

  const apprentice::testing::TempDir dir;
  const std::string path = dir / "tree.json";
  WritePrimitiveTreeModel(path, m, TestProvenance());
  EXPECT_EQ(ReadInputFile(path, JsonReadLimits()), text);
  EXPECT_EQ(Text(ReadPrimitiveTreeModel(path).model), text);
}

TEST(PrimitiveTreeModelFileTest, ReloadedLearnerPredictsAndLearnsIdentically) {
  assist::OnlineLearner saved(SmallOptions());
  Feed(saved, Demonstration(4, 1));
  const PrimitiveTreeModelFile file =
      ParsePrimitiveTreeModel(Text(PrimitiveTreeModelOf(saved, {"x", "y", "z"}, 0)), "t.json");
  const auto loaded = MakeLearner(file.model, true);
  const auto frozen = MakeLearner(file.model, false);
  const FrameMatrix next = Demonstration(2, 7);
  int predictions = 0, closed = 0;
  std::vector<Eigen::Index> learned_at, recognised_at;
  for (Eigen::Index t = 0; t < next.rows(); ++t) {
    const assist::LearnerUpdate a = saved.Push(next.row(t).transpose());
    const assist::LearnerUpdate b = loaded->Push(next.row(t).transpose());
    const assist::LearnerUpdate c = frozen->Push(next.row(t).transpose());
    ASSERT_EQ(a.current, b.current) << "frame " << t;
    ASSERT_EQ(a.prediction.has_value(), b.prediction.has_value()) << "frame " << t;
    if (a.prediction) {
      ++predictions;
      EXPECT_EQ(a.prediction->mean, b.prediction->mean) << "frame " << t;
      EXPECT_EQ(a.prediction->covariance, b.prediction->covariance) << "frame " << t;
    }
    ASSERT_EQ(a.closed.has_value(), b.closed.has_value()) << "frame " << t;
    if (a.closed) {
      ++closed;
      EXPECT_EQ(a.closed->node, b.closed->node);
      learned_at.push_back(t);
    }
    // Without learning the segment is reported when it closes; a learned one
    // when its delayed insert is applied, insert_delay frames later.
    if (c.closed) {
      EXPECT_EQ(c.closed->segment, -1);
      recognised_at.push_back(t + saved.options().insert_delay);
    }
  }
  EXPECT_GT(predictions, next.rows() / 2);
  EXPECT_GT(closed, 2);
  EXPECT_EQ(learned_at, recognised_at);
  EXPECT_EQ(Text(PrimitiveTreeModelOf(*loaded, {"x", "y", "z"}, 0)),
            Text(PrimitiveTreeModelOf(saved, {"x", "y", "z"}, 0)));
  // Without learning the tree and graph stay as in the file.
  EXPECT_EQ(Text(PrimitiveTreeModelOf(*frozen, {"x", "y", "z"}, 0)),
            Text(PrimitiveTreeModelOf(*MakeLearner(file.model, true), {"x", "y", "z"}, 0)));
}

// ---------------------------------------------------------------------------
// Malformed files: each case edits the golden file's JSON.

Json GoldenJson() { return ParseJson(ReadInputFile(GoldenPath()), "g.json").root().raw(); }

std::string ParseError(const Json& j) {
  return MessageOf<InputError>([&] { ParsePrimitiveTreeModel(DumpJson(j), "tree.json"); });
}

TEST(ParsePrimitiveTreeModelTest, RefusesEditsAtTheirPointer) {
  struct Case {
    std::string pointer;
    Json value;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"/kind", "hmm", "tree.json:/kind"},
      {"/rate", -1.0, "tree.json:/rate"},
      {"/channels/1", "", "tree.json:/channels/1"},
      {"/options/scale/0", 0.0, "tree.json:/options"},
      {"/options/window/policy", "thirds", "tree.json:/options/window/policy"},
      {"/nodes/0/model/hmm/transitions/0/0", 0.7, "tree.json:/nodes/0/model/hmm/transitions/0"},
      {"/nodes/0/model/hmm/transitions/1/0", 0.1, "tree.json:/nodes/0/model/hmm/transitions/1"},
      {"/nodes/1/model/hmm/variances/0/2", 0.0, "tree.json:/nodes/1/model/hmm/variances/0/2"},
      {"/nodes/0/model/joint/covariances/1/0/1", 1e6,
       "tree.json:/nodes/0/model/joint/covariances/1"},
      {"/nodes/0/model/duration", 0.5, "tree.json:/nodes/0/model/duration"},
      {"/nodes/0/model/generalized/0/0", "x", "tree.json:/nodes/0/model/generalized/0/0"},
      {"/nodes/0/parent", 0, "tree.json:/nodes/0/parent"},
      {"/nodes/1/id", 0, "tree.json:/nodes/1/id"},
      {"/nodes/0/members/0", 999, "tree.json:/nodes/0/members/0"},
      {"/segments/0/node", 2,
       "tree.json:/nodes/1/members/0: expected ascending ids of segments whose node is 1"},
      {"/graph/0/count", 0, "tree.json:/graph/0/count"},
      {"/segments/1/model/hmm/means/0", Json::array({1.0, 2.0}),
       "tree.json:/segments/1/model/hmm/means/0"},
  };
  for (const Case& c : cases) {
    Json j = GoldenJson();
    j[Json::json_pointer(c.pointer)] = c.value;
    EXPECT_THAT(ParseError(j), HasSubstr(c.expected)) << c.pointer;
  }
}

TEST(ParsePrimitiveTreeModelTest, RefusesCyclesAndUnknownMembers) {
  Json j = GoldenJson();
  ASSERT_GE(j["nodes"].size(), 2U);
  // 0 -> 1 -> 0, each listed as the other's child.
  j["nodes"][0]["parent"] = 1;
  j["nodes"][1]["parent"] = 0;
  j["nodes"][0]["children"] = {1};
  j["nodes"][1]["children"] = {0};
  EXPECT_THAT(ParseError(j), HasSubstr("tree.json:/nodes/0/parent: the parents form a cycle"));
  j = GoldenJson();
  j["nodes"][0]["extra"] = 1;
  EXPECT_THAT(ParseError(j), HasSubstr("tree.json:/nodes/0"));
  j = GoldenJson();
  j.erase("graph");
  EXPECT_THAT(ParseError(j), HasSubstr("graph"));
}

TEST(PrimitiveTreeModelFileTest, KeepsThePredictionAnchor) {
  // The learner's default (observed) is written; "model" is not, so a file
  // of eq. 2 as written reads as the files before the option did.
  PrimitiveTreeModel m = Learned();
  ASSERT_EQ(m.options.predict.anchor, assist::PredictionAnchor::kObserved);
  for (const auto& [name, anchor] : assist::kPredictionAnchorNames) {
    SCOPED_TRACE(name);
    m.options.predict.anchor = anchor;
    const std::string text = Text(m);
    const bool written =
        text.find("\"anchor\": \"" + std::string(name) + "\"") != std::string::npos;
    EXPECT_EQ(written, anchor != assist::PredictionAnchor::kModel);
    EXPECT_EQ(text.find("\"anchor\"") != std::string::npos, written);
    const PrimitiveTreeModelFile back = ParsePrimitiveTreeModel(text, "t.json");
    EXPECT_EQ(back.model.options.predict.anchor, anchor);
    EXPECT_EQ(Text(back.model), text);
    EXPECT_EQ(MakeLearner(back.model, false)->options().predict.anchor, anchor);
  }
  Json j = GoldenJson();
  j["options"]["predict"]["anchor"] = "frame";
  const std::string message = ParseError(j);
  EXPECT_THAT(message, HasSubstr("tree.json:/options/predict/anchor: expected one of "
                                 "\"model\", \"observed\", \"blend\", found"));
  EXPECT_THAT(message, HasSubstr("frame"));
}

}  // namespace
}  // namespace apprentice::io
