// SPDX-License-Identifier: Apache-2.0
// Tests of the action plan (action_plan.h): plans from the section 3.2.4 worked
// example (correction, padding, rejection, several demonstrations), the JSON
// round trip and its bytes, the output against the JSON Schema's required
// members and types, and the strict reader's located errors.

#include "apprentice/pbd/action_plan.h"

#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/io/file.h"
#include "test_paths.h"

namespace apprentice::pbd {
namespace {

ObjectSpec Bottle() {
  ObjectSpec o;
  o.name = "bottle_big";
  o.length_m = 0.25;
  o.operations = {{.code = "GT", .name = "grasp top", .calibration = Eigen::Vector3d(0, 0, -0.4)},
                  {.code = "G", .name = "grasp", .calibration = Eigen::Vector3d(0.4, 0, 0)},
                  {.code = "PT", .name = "place top"},
                  {.code = "P", .name = "place", .calibration = Eigen::Vector3d(0, 0, -0.8)},
                  {.code = "PW", .name = "pour water", .calibration = Eigen::Vector3d(0, 0.4, 0)}};
  o.processes = {{"G", "PW", "P"}, {"G", "P"}, {"GT", "PT"}};
  return o;
}

Eigen::MatrixXd ExampleConfusion() {
  Eigen::MatrixXd c = Eigen::MatrixXd::Identity(5, 5);
  c(1, 0) = 0.3;  // conf[G][GT] / max = 0.3
  return c;
}

// GT-P-PW-P segmented at 1, 4, 6, 9 s, recording until 12 s.
Segmentation ExampleSegmentation() {
  Segmentation s;
  const int32_t ops[] = {0, 3, 4, 3};
  const double starts[] = {1, 4, 6, 9};
  const char* locations[] = {"L1", "L2", "", "L4"};
  for (int k = 0; k < 4; ++k) {
    s.operations.push_back({.operation = ops[k],
                            .start_s = starts[k],
                            .end_s = k < 3 ? starts[k + 1] : 12,
                            .score = 0.5 + 0.1 * k,
                            .location = locations[k]});
  }
  return s;
}

// Hand at (0.1*t, 0.2, 0.3) at t = 0 ... 12 s.
PrimitiveRecording ExampleRecording() {
  PrimitiveRecording r;
  r.id = "p1";
  for (int i = 0; i <= 12; ++i) {
    r.hand_times.push_back(i);
    r.hand_positions.emplace_back(0.1 * i, 0.2, 0.3);
  }
  r.end_s = 12;
  return r;
}

ProcessClassification Classify(const Segmentation& s, const ClassifyOptions& o = {}) {
  std::vector<int32_t> segm;
  std::vector<std::string> locs;
  for (const auto& op : s.operations) {
    segm.push_back(op.operation);
    locs.push_back(op.location);
  }
  return ClassifyProcess(segm, locs, Bottle(), ExampleConfusion(), o);
}

void ExpectPoint(const std::optional<Eigen::Vector3d>& p, const Eigen::Vector3d& expected) {
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((*p - expected).norm(), 1e-15) << p->transpose();
}

TEST(MakeActionPlan, CorrectsTheSegmentationToTheProcess) {
  const Segmentation s = ExampleSegmentation();
  const ActionPlan plan = MakeActionPlan(Bottle(), s, Classify(s), ExampleRecording());
  EXPECT_EQ(plan.object, "bottle_big");
  EXPECT_EQ(plan.process, "G-PW-P");
  EXPECT_DOUBLE_EQ(plan.confidence, 0.575);
  ASSERT_EQ(plan.operations.size(), 3u);
  // Step 0: the process's G matched with the segmented GT (position 0).
  const ActionStep& g = plan.operations[0];
  EXPECT_EQ(g.operation, "G");
  EXPECT_EQ(g.name, "grasp");
  EXPECT_EQ(g.detected, "GT");
  EXPECT_EQ(g.location, "L1");
  EXPECT_EQ(g.start_s, 1);
  EXPECT_EQ(g.end_s, 4);
  EXPECT_EQ(g.score, 0.5);
  // Hand at 1 s (0.1, 0.2, 0.3) + G's (0.4, 0, 0)*0.25 m.
  ExpectPoint(g.actuation_point, Eigen::Vector3d(0.2, 0.2, 0.3));
  // Step 1: PW at position 2, no location; step 2: P at position 3.
  EXPECT_EQ(plan.operations[1].operation, "PW");
  EXPECT_EQ(plan.operations[1].detected, "PW");
  EXPECT_EQ(plan.operations[1].location, std::nullopt);
  EXPECT_EQ(plan.operations[1].start_s, 6);
  ExpectPoint(plan.operations[1].actuation_point, Eigen::Vector3d(0.6, 0.3, 0.3));
  EXPECT_EQ(plan.operations[2].operation, "P");
  EXPECT_EQ(plan.operations[2].location, "L4");
  EXPECT_EQ(plan.operations[2].end_s, 12);
}

TEST(MakeActionPlan, PaddingRejectionAndAverages) {
  // PW-P only (G missed): the plan's G has no time, location or point.
  Segmentation s = ExampleSegmentation();
  s.operations.erase(s.operations.begin(), s.operations.begin() + 2);
  const ActionPlan padded = MakeActionPlan(Bottle(), s, Classify(s), ExampleRecording());
  EXPECT_EQ(padded.process, "G-PW-P");
  ASSERT_EQ(padded.operations.size(), 3u);
  EXPECT_EQ(padded.operations[0], (ActionStep{.operation = "G", .name = "grasp"}));
  EXPECT_EQ(padded.operations[1].start_s, 6);
  // Rejected: the segmentation as seed 003 Algorithm 1 found it.
  const Segmentation full = ExampleSegmentation();
  const ActionPlan rejected =
      MakeActionPlan(Bottle(), full, Classify(full, {.threshold = 0.9}), ExampleRecording());
  EXPECT_EQ(rejected.process, std::nullopt);
  EXPECT_DOUBLE_EQ(rejected.confidence, 0.575);
  ASSERT_EQ(rejected.operations.size(), 4u);
  EXPECT_EQ(rejected.operations[0].operation, "GT");
  EXPECT_EQ(rejected.operations[0].detected, "GT");
  EXPECT_EQ(rejected.operations[3].start_s, 9);
  // Hand at 9 s (0.9, 0.2, 0.3) + P's (0, 0, -0.8)*0.25.
  ExpectPoint(rejected.operations[3].actuation_point, Eigen::Vector3d(0.9, 0.2, 0.1));
  // Several demonstrations: steps and voted locations, no times.
  const std::vector<ProcessClassification> each = {Classify(full), Classify(full)};
  const ActionPlan averaged = MakeActionPlan(Bottle(), ClassifyProcessDemonstrations(each));
  EXPECT_EQ(averaged.process, "G-PW-P");
  ASSERT_EQ(averaged.operations.size(), 3u);
  EXPECT_EQ(averaged.operations[0],
            (ActionStep{.operation = "G", .name = "grasp", .location = "L1"}));
  EXPECT_EQ(averaged.operations[1].location, std::nullopt);
  const ActionPlan none =
      MakeActionPlan(Bottle(), ClassifyProcessDemonstrations(each, {.threshold = 0.9}));
  EXPECT_EQ(none.process, std::nullopt);
  EXPECT_TRUE(none.operations.empty());
}

TEST(MakeActionPlan, RejectsInconsistentInput) {
  Segmentation s = ExampleSegmentation();
  ProcessClassification c = Classify(s);
  Segmentation outside = s;
  outside.operations[1].operation = 7;
  c.best = -1;
  APPRENTICE_EXPECT_THROW_WITH(MakeActionPlan(Bottle(), outside, c, ExampleRecording()),
                               InvalidArgument,
                               "segmented operation: expected an operation index in [0, 5)");
  c = Classify(s);
  c.best = 3;
  APPRENTICE_EXPECT_THROW_WITH(MakeActionPlan(Bottle(), s, c, ExampleRecording()), InvalidArgument,
                               "expected a best process in [0, 3)");
  c = Classify(s);
  c.matches[0].positions[1] = 6;
  APPRENTICE_EXPECT_THROW_WITH(MakeActionPlan(Bottle(), s, c, ExampleRecording()), InvalidArgument,
                               "expected a position in [-1, 4]");
}

ActionPlan ExamplePlan() {
  const Segmentation s = ExampleSegmentation();
  // A plan with every kind of value, null included (a padding step "X").
  ActionPlan plan = MakeActionPlan(Bottle(), s, Classify(s), ExampleRecording());
  plan.operations.insert(plan.operations.begin() + 1, ActionStep{.operation = "X", .name = ""});
  plan.process = "G-X-PW-P";
  return plan;
}

TEST(ActionPlanJson, RoundTripsWithStableBytes) {
  const ActionPlan plan = ExamplePlan();
  const std::string text = io::DumpJson(ToJson(plan));
  EXPECT_EQ(ActionPlanFromJson(text, "plan.json"), plan);
  EXPECT_EQ(io::DumpJson(ToJson(ActionPlanFromJson(text, "plan.json"))), text);
  // Keys in the documented order.
  EXPECT_LT(text.find("\"format\""), text.find("\"version\""));
  EXPECT_LT(text.find("\"confidence\""), text.find("\"operations\""));
  EXPECT_NE(text.find("\"location\": null"), std::string::npos);
  testing::TempDir dir;
  WriteActionPlan(dir / "plan.json", plan);
  EXPECT_EQ(io::ReadInputFile(dir / "plan.json"), text);
  EXPECT_EQ(ReadActionPlan(dir / "plan.json"), plan);
  // A score past 1 (the fit's overshoot) is kept as it is.
  ActionPlan overshoot = plan;
  overshoot.operations[0].score = 1.02;
  EXPECT_EQ(ActionPlanFromJson(io::DumpJson(ToJson(overshoot)), "plan.json"), overshoot);
  ActionPlan bad = plan;
  bad.confidence = std::nan("");
  EXPECT_THROW(ToJson(bad), InvalidArgument);
}

// A minimal JSON Schema check: type (one or a list), const, required,
// additionalProperties: false, properties, items, min/maxItems, minLength,
// minimum, maximum -- the keywords the action-plan schema uses.
bool HasType(const nlohmann::json& v, const std::string& type) {
  if (type == "object") return v.is_object();
  if (type == "array") return v.is_array();
  if (type == "string") return v.is_string();
  if (type == "number") return v.is_number();
  if (type == "integer") return v.is_number_integer();
  if (type == "null") return v.is_null();
  if (type == "boolean") return v.is_boolean();
  ADD_FAILURE() << "schema uses unknown type " << type;
  return false;
}

void CheckAgainst(const nlohmann::json& schema, const nlohmann::json& v, const std::string& at,
                  std::vector<std::string>& problems) {
  static const std::set<std::string> kKnown = {
      "$schema",    "$id",     "title",    "description",
      "type",       "const",   "required", "additionalProperties",
      "properties", "items",   "minItems", "maxItems",
      "minLength",  "minimum", "maximum"};
  for (auto it = schema.begin(); it != schema.end(); ++it) {
    if (!kKnown.contains(it.key())) problems.push_back(at + ": unhandled keyword " + it.key());
  }
  if (schema.contains("type")) {
    bool ok = false;
    if (schema["type"].is_string()) {
      ok = HasType(v, schema["type"]);
    } else {
      for (const auto& t : schema["type"]) ok = ok || HasType(v, t);
    }
    if (!ok) problems.push_back(at + ": type " + schema["type"].dump() + ", found " + v.dump());
  }
  if (schema.contains("const") && schema["const"] != v) problems.push_back(at + ": const");
  if (v.is_string() && schema.contains("minLength") &&
      v.get<std::string>().size() < schema["minLength"].get<size_t>()) {
    problems.push_back(at + ": minLength");
  }
  if (v.is_number()) {
    if (schema.contains("minimum") && v.get<double>() < schema["minimum"].get<double>()) {
      problems.push_back(at + ": minimum");
    }
    if (schema.contains("maximum") && v.get<double>() > schema["maximum"].get<double>()) {
      problems.push_back(at + ": maximum");
    }
  }
  if (v.is_object()) {
    for (const auto& key : schema.value("required", nlohmann::json::array())) {
      if (!v.contains(key.get<std::string>())) problems.push_back(at + ": missing " + key.dump());
    }
    const nlohmann::json properties = schema.value("properties", nlohmann::json::object());
    for (auto it = v.begin(); it != v.end(); ++it) {
      if (properties.contains(it.key())) {
        CheckAgainst(properties[it.key()], it.value(), at + "/" + it.key(), problems);
      } else if (schema.contains("additionalProperties") && !schema["additionalProperties"]) {
        problems.push_back(at + ": additional member " + it.key());
      }
    }
  }
  if (v.is_array()) {
    if (schema.contains("minItems") && v.size() < schema["minItems"].get<size_t>()) {
      problems.push_back(at + ": minItems");
    }
    if (schema.contains("maxItems") && v.size() > schema["maxItems"].get<size_t>()) {
      problems.push_back(at + ": maxItems");
    }
    if (schema.contains("items")) {
      for (size_t i = 0; i < v.size(); ++i) {
        CheckAgainst(schema["items"], v[i], at + "/" + std::to_string(i), problems);
      }
    }
  }
}

nlohmann::json Schema() {
  std::ifstream in(apprentice::testing::SourceDir() + "/docs/schemas/action-plan.schema.json");
  EXPECT_TRUE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  return nlohmann::json::parse(text.str());
}

TEST(ActionPlanJson, OutputFollowsTheSchema) {
  const nlohmann::json schema = Schema();
  ASSERT_EQ(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");
  const Segmentation s = ExampleSegmentation();
  const std::vector<ProcessClassification> each = {Classify(s)};
  const std::vector<ActionPlan> plans = {
      ExamplePlan(), MakeActionPlan(Bottle(), ClassifyProcessDemonstrations(each)),
      MakeActionPlan(Bottle(), s, Classify(s, {.threshold = 0.9}), ExampleRecording()),
      MakeActionPlan(Bottle(), ClassifyProcessDemonstrations(each, {.threshold = 0.9}))};
  for (const ActionPlan& plan : plans) {
    std::vector<std::string> problems;
    CheckAgainst(schema, nlohmann::json::parse(io::DumpJson(ToJson(plan))), "", problems);
    EXPECT_TRUE(problems.empty()) << ::testing::PrintToString(problems);
  }
  // Every member the writer emits is required by the schema, and the
  // checker does catch a violation.
  const nlohmann::json plan = nlohmann::json::parse(io::DumpJson(ToJson(ExamplePlan())));
  EXPECT_EQ(schema["required"].size(), plan.size());
  EXPECT_EQ(schema["properties"]["operations"]["items"]["required"].size(),
            plan["operations"][0].size());
  nlohmann::json broken = plan;
  broken["operations"][0]["start_s"] = "soon";
  broken.erase("object");
  std::vector<std::string> problems;
  CheckAgainst(schema, broken, "", problems);
  EXPECT_EQ(problems.size(), 2u) << ::testing::PrintToString(problems);
}

TEST(ActionPlanJson, ReaderIsStrictAndLocated) {
  const nlohmann::ordered_json good = ToJson(ExamplePlan());
  struct Case {
    std::function<void(nlohmann::ordered_json&)> mutate;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](auto& j) { j["format"] = "apprentice-model"; },
       "plan.json:/format: expected \"apprentice-action-plan\", found \"apprentice-model\""},
      {[](auto& j) { j["version"] = 2; },
       "plan.json:/version: action plan format version 2 is newer than this build"},
      {[](auto& j) { j.erase("confidence"); }, "plan.json:/: missing member \"confidence\""},
      {[](auto& j) { j["extra"] = 1; }, "plan.json:/extra: unknown member \"extra\""},
      {[](auto& j) { j["confidence"] = 1.5; },
       "plan.json:/confidence: expected a number in [0, 1], found 1.5"},
      {[](auto& j) { j["object"] = ""; }, "plan.json:/object: expected a non-empty string"},
      {[](auto& j) { j["operations"] = 3; }, "plan.json:/operations: expected an array"},
      {[](auto& j) { j["operations"][0]["operation"] = 5; },
       "plan.json:/operations/0/operation: expected a string"},
      {[](auto& j) { j["operations"][0]["location"] = ""; },
       "plan.json:/operations/0/location: expected a non-empty string"},
      {[](auto& j) { j["operations"][2]["end_s"] = nullptr; },
       "plan.json:/operations/2/end_s: expected start_s and end_s both numbers or both null"},
      {[](auto& j) { j["operations"][0]["end_s"] = 0.5; },
       "plan.json:/operations/0/end_s: expected a time >= start_s (1), found 0.5"},
      {[](auto& j) { j["operations"][0]["score"] = "high"; },
       "plan.json:/operations/0/score: expected a number"},
      {[](auto& j) {
         j["operations"][0]["actuation_point"] = {1, 2};
       },
       "plan.json:/operations/0/actuation_point: expected an array of 3 elements, found 2"},
      {[](auto& j) { j["operations"][0].erase("detected"); },
       "plan.json:/operations/0: missing member \"detected\""},
      {[](auto& j) { j["process"] = "G-PW-P"; },
       "plan.json:/operations: expected the operations of process G-PW-P, found \"G-X-PW-P\""},
  };
  for (const Case& c : cases) {
    nlohmann::ordered_json j = good;
    c.mutate(j);
    APPRENTICE_EXPECT_THROW_WITH(ActionPlanFromJson(j.dump(), "plan.json"), InputError, c.message);
  }
  APPRENTICE_EXPECT_THROW_WITH(ActionPlanFromJson("[1]", "plan.json"), InputError,
                               "expected a JSON object (an action plan)");
  APPRENTICE_EXPECT_THROW_WITH(ActionPlanFromJson("{", "plan.json"), InputError, "plan.json:1");
  testing::TempDir dir;
  EXPECT_THROW(ReadActionPlan(dir / "missing.json"), InputError);
}

}  // namespace
}  // namespace apprentice::pbd
