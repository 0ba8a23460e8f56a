// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/session.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "apprentice/core/error.h"
#include "serve/serve_fixture.h"

namespace apprentice::serve {
namespace {

using testing::Data;
using testing::TypeOf;

TEST(Session, AnnouncesWhatLiveSegmenterCommitsAndThePlan) {
  const auto models = Data().models->Find("bottle_big");
  const auto& frames = Data().processes.at(0).frames;
  Session session("s1", models);
  pbd::LiveSegmenter live(models->trained.model, models->spec, models->workbench,
                          models->thresholds, models->live);
  std::vector<std::string> out;
  int64_t line = 0;
  for (const auto& f : frames) {
    ASSERT_TRUE(session.Push(f, ++line, out));
    live.Push(f);
  }
  const auto& plan = session.Finish(std::nullopt, out);
  live.Finish();
  ASSERT_TRUE(plan.has_value());
  std::vector<std::string> ops;
  int primitives = 0;
  for (const auto& m : out) {
    const auto j = nlohmann::json::parse(m);
    if (j["type"] == "operation") ops.push_back(j["operation"]);
    if (j["type"] == "primitives") ++primitives;
  }
  ASSERT_EQ(ops.size(), live.committed().size());
  for (size_t i = 0; i < ops.size(); ++i) {
    EXPECT_EQ(ops[i], models->trained.model.operations()[live.committed()[i].operation]);
  }
  EXPECT_GT(primitives, 0);
  // Only changes: far fewer primitive messages than frames.
  EXPECT_LT(primitives, static_cast<int>(frames.size()));
  EXPECT_EQ(TypeOf(out.back()), "plan");
  EXPECT_EQ(nlohmann::json::parse(out.back())["final"], true);
  EXPECT_EQ(pbd::ToJson(*plan),
            pbd::ToJson(pbd::LivePlan(live, models->spec, models->trained.confusion.counts)));
  // A second Finish changes nothing.
  out.clear();
  session.Finish(std::nullopt, out);
  EXPECT_TRUE(out.empty());
}

TEST(Session, RefusedFramesAreErrorsAndTheSessionGoesOn) {
  Session session("s2", Data().models->Find("bottle_big"));
  const auto& frames = Data().processes.at(1).frames;
  std::vector<std::string> out;
  ASSERT_TRUE(session.Push(frames[0], 1, out));
  ASSERT_TRUE(session.Push(frames[1], 2, out));
  out.clear();
  EXPECT_FALSE(session.Push(frames[0], 3, out));  // out of time order
  ASSERT_EQ(out.size(), 1u);
  const auto e = nlohmann::json::parse(out[0]);
  EXPECT_EQ(e["type"], "error");
  EXPECT_EQ(e["line"], 3);
  EXPECT_EQ(e["field"], "/time");
  EXPECT_TRUE(session.Push(frames[2], 4, out));
  EXPECT_EQ(session.frames(), 3);
}

TEST(Session, NoPlanWithoutFramesAndUnknownNames) {
  Session session("s3", Data().models->Find("bottle_big"));
  std::vector<std::string> out;
  EXPECT_FALSE(session.Finish(std::nullopt, out).has_value());
  EXPECT_THROW(Data().models->Find("teapot"), InvalidArgument);
  EXPECT_THROW(Session("s4", Data().models->Find("bottle_big"), "tiny"), InvalidArgument);
}

TEST(Session, PlanFileNamesAreSafe) {
  EXPECT_EQ(PlanFileName("s1", "bottle_big"), "s1-bottle_big.plan.json");
  EXPECT_EQ(PlanFileName("s2", "../../etc/passwd"), "s2-______etc_passwd.plan.json");
  EXPECT_EQ(PlanFileName("s3", std::string(200, 'a')).size(), 3 + 64 + 10);
}

}  // namespace
}  // namespace apprentice::serve
