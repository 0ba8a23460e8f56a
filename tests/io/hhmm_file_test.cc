// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/hhmm_file.h"
#include "test_util.h"

#include <filesystem>
#include <string>
#include <variant>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "models/hmm_parameters_fixtures.h"
#include "test_paths.h"

namespace apprentice::io {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;
using namespace models;
using namespace models::fixtures;

using ::testing::HasSubstr;

std::string GoldenPath() {
  return apprentice::testing::TestDataDir() + "/golden/hhmm_v1_gaussian_diag.json";
}

// The golden file: three activities (a free primitive APPRH, POUR and DRINK
// sharing GRASP, each with its own TILT; POUR's TILT a two-state sub-chain).
HhmmModelFile Golden() { return ReadHhmmModel(GoldenPath()); }

TEST(HhmmGoldenV1Test, GaussianDiag) {
  const HhmmModelFile f = Golden();
  EXPECT_EQ(f.header.kind, "hhmm");
  EXPECT_EQ(f.header.version, 1);
  EXPECT_EQ(f.header.provenance.git_commit, "6d52fe8a1b2c");
  EXPECT_EQ(f.header.provenance.seed, 0u);
  EXPECT_EQ(f.header.provenance.threads, 2);
  const HhmmParameters& h = f.hhmm;
  EXPECT_EQ(h.primitive_level, "primitive");
  EXPECT_EQ(h.activity_level, "activity");
  ASSERT_EQ(h.primitives.size(), 4u);
  EXPECT_EQ(h.primitives[2].name, "TILT@POUR");
  EXPECT_EQ(h.primitives[2].label, "TILT");
  EXPECT_FALSE(h.primitives[2].shared);
  EXPECT_TRUE(h.primitives[1].shared);
  EXPECT_EQ(h.primitives[2].transitions, Mat({{0.75, 0.25}, {0.0, 0.5}}));
  EXPECT_EQ(h.primitives[2].exit, Vec({0.0, 0.5}));
  ASSERT_EQ(h.activities.size(), 3u);
  EXPECT_EQ(h.activities[1].name, "POUR");
  EXPECT_EQ(h.activities[1].slots, (std::vector<int>{1, 2}));
  EXPECT_EQ(h.activities[1].transitions, Mat({{0.5, 0.375}, {0.0, 0.75}}));
  EXPECT_EQ(h.activities[2].end, Vec({0.25, 0.5}));
  EXPECT_EQ(h.top.initial, Vec({1.0, 0.0, 0.0}));
  EXPECT_FALSE(h.top.end.has_value());
  EXPECT_EQ(h.num_production_states(), 5);
  const auto* g = std::get_if<GaussianDiagEmissionParameters>(&h.emission);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->means, Mat({{0.0, 0.0}, {3.0, 0.0}, {3.0, 3.0}, {2.5, 3.5}, {3.0, 2.75}}));
  EXPECT_EQ(g->variances(4, 0), 1e-06);
  // The engine model: 1 + 2 + 3 product states for 5 production states.
  const AnyHhmm engine = EngineHhmm(f, GoldenPath());
  std::visit(
      [](const auto& m) {
        EXPECT_EQ(m.structure().num_production_states(), 5);
        EXPECT_EQ(m.structure().num_product_states(), 1 + 3 + 2);
        EXPECT_TRUE(m.structure().is_free_primitive(0));
        EXPECT_FALSE(m.structure().is_free_primitive(1));
        EXPECT_EQ(m.structure().parents(1), (std::vector<int32_t>{1, 2}));
      },
      engine);
}

TEST(HhmmModelFileTest, RoundTripIsExactAndBytesAreStable) {
  const HhmmModelFile f = Golden();
  const std::string first = DumpJson(HhmmModelToJson(f.hhmm, f.header.provenance));
  const HhmmModelFile again = ParseHhmmModel(first, "m.json");
  EXPECT_EQ(DumpJson(HhmmModelToJson(again.hhmm, again.header.provenance)), first);
  EXPECT_EQ(again.header.provenance, f.header.provenance);
  // Through the engine model and back.
  const HhmmNames names{"primitive", "activity", {"APPRH", "GRASP", "TILT", "TILT"}};
  const HhmmParameters back = ToHhmmParameters(EngineHhmm(f, "m.json"), names);
  EXPECT_EQ(DumpJson(HhmmModelToJson(back, f.header.provenance)), first);
  // Through a file.
  const std::string path = ::testing::TempDir() + "/apprentice_hhmm_round.json";
  WriteHhmmModel(path, back, f.header.provenance);
  EXPECT_EQ(ReadInputFile(path), first);
  std::filesystem::remove(path);
}

TEST(HhmmModelFileTest, WritesTheDocumentedMembersInOrder) {
  const Json j = HhmmModelToJson(Golden().hhmm, TestProvenance());
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"format", "version", "kind", "provenance",
                                            "primitive_level", "activity_level", "primitives",
                                            "activities", "top", "emission"}));
  std::vector<std::string> primitive;
  for (auto it = j["primitives"][0].begin(); it != j["primitives"][0].end(); ++it) {
    primitive.push_back(it.key());
  }
  EXPECT_EQ(primitive, (std::vector<std::string>{"name", "label", "shared", "states", "initial",
                                                 "transmat", "exit"}));
}

TEST(HhmmModelFileTest, WritingValidatesFirst) {
  HhmmParameters h = Golden().hhmm;
  h.primitives[1].shared = false;  // GRASP has two parents
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmModelToJson(h, TestProvenance()); }),
              HasSubstr("primitive \"GRASP\" has shared false but fills slots of 2 activities"));
  const std::string path = ::testing::TempDir() + "/apprentice_hhmm_invalid.json";
  std::filesystem::remove(path);
  EXPECT_THROW(WriteHhmmModel(path, h, TestProvenance()), InvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(path));
}

// ---------------------------------------------------------------------------
// Malformed files: each case edits the golden file's JSON and checks the
// located message.

Json GoldenJson() { return ParseJson(ReadInputFile(GoldenPath()), "g.json").root().raw(); }

std::string ParseError(const Json& j) {
  return MessageOf<InputError>([&] { ParseHhmmModel(DumpJson(j), "m.json"); });
}

TEST(ParseHhmmModelTest, AcceptsTheUnmodifiedGolden) {
  EXPECT_EQ(ParseHhmmModel(DumpJson(GoldenJson()), "m.json").hhmm.primitives.size(), 4u);
}

TEST(ParseHhmmModelTest, RejectsAnotherKindAndUnknownMembers) {
  Json j = GoldenJson();
  j["kind"] = "hmm";
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/kind"));
  j = GoldenJson();
  j["activites"] = Json::array();
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/activites"));
  j = GoldenJson();
  j["primitives"][0]["colour"] = "red";
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/primitives/0"));
}

TEST(ParseHhmmModelTest, RejectsBadRowsAtTheirPointer) {
  Json j = GoldenJson();
  j["activities"][1]["transmat"][0][1] = 0.5;
  EXPECT_EQ(ParseError(j),
            "m.json:/activities/1/transmat/0: row sums to 1 with end 0.125, expected 1 (within "
            "1e-09)");
  j = GoldenJson();
  j["primitives"][2]["exit"][1] = 0.25;
  EXPECT_EQ(ParseError(j),
            "m.json:/primitives/2/transmat/1: row sums to 0.5 with exit 0.25, expected 1 (within "
            "1e-09)");
  j = GoldenJson();
  j["top"]["transmat"][2][0] = 0.25;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/top/transmat/2"));
  j = GoldenJson();
  j["top"]["initial"] = {0.5, 0.5};
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/top/initial"));
}

TEST(ParseHhmmModelTest, RejectsBadCrossReferences) {
  Json j = GoldenJson();
  j["activities"][2]["primitives"][1] = 9;
  EXPECT_EQ(ParseError(j), "m.json:/activities/2: slot 1 names primitive 9, expected 0 to 3");
  j = GoldenJson();
  j["activities"][2]["primitives"][1] = 2;  // TILT@DRINK now fills no slot
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/primitives/2: primitive \"TILT@POUR\" has shared "
                                       "false but fills slots of 2 activities, expected shared "
                                       "true"));
  j = GoldenJson();
  j["primitives"][3]["name"] = "GRASP";
  EXPECT_EQ(ParseError(j),
            "m.json:/primitives/3: primitive \"GRASP\" appears twice, expected unique names");
  j = GoldenJson();
  j["activities"][2]["name"] = "POUR";
  EXPECT_EQ(ParseError(j),
            "m.json:/activities/2: activity \"POUR\" appears twice, expected unique names");
  j = GoldenJson();
  j["activities"][1]["slots"] = 3;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/activities/1/primitives"));
}

TEST(ParseHhmmModelTest, RejectsAnEmissionOfOtherShape) {
  Json j = GoldenJson();
  j["emission"]["means"].erase(4);
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/emission/means"));
  j = GoldenJson();
  j["emission"]["variances"][0][0] = -1.0;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/emission/variances/0"));
  j = GoldenJson();
  j["primitives"][3]["states"] = 2;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/primitives/3/initial"));
}

TEST(ParseHhmmModelTest, RejectsEmptyLevelsAndLists) {
  Json j = GoldenJson();
  j["primitive_level"] = "";
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/primitive_level"));
  j = GoldenJson();
  j["primitives"] = Json::array();
  EXPECT_EQ(ParseError(j),
            "m.json:/primitives: expected at least one element, found an empty array");
}

TEST(HhmmModelDescriptionTest, SaysWhatTheFileHolds) {
  const Json d = HhmmModelDescription("g.json", Golden());
  EXPECT_EQ(d["kind"], "hhmm");
  EXPECT_EQ(d["primitives"], 4);
  EXPECT_EQ(d["activities"], 3);
  EXPECT_EQ(d["production_states"], 5);
  EXPECT_EQ(d["product_states"], 6);
  EXPECT_EQ(d["dimensions"], 2);
  EXPECT_EQ(d["shared_primitives"], Json::array({"GRASP"}));
  EXPECT_EQ(d["free_primitives"], Json::array({"APPRH"}));
  EXPECT_EQ(d["activity_primitives"]["DRINK"], Json::array({"GRASP", "TILT@DRINK"}));
}

}  // namespace
}  // namespace apprentice::io
