// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/cut.h"
#include "test_util.h"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"

namespace apprentice {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A 10 Hz arm stream whose value is the frame index, and a 4 Hz slow stream
// whose value is its time in seconds, both starting at 1 s.
Demonstration TwoRates(std::string id, std::vector<int32_t> gesture, int64_t slow_frames) {
  const auto n = static_cast<Eigen::Index>(gesture.size());
  FrameMatrix arm(n, 1), slow(slow_frames, 1);
  for (Eigen::Index t = 0; t < n; ++t) arm(t, 0) = static_cast<double>(t);
  for (Eigen::Index t = 0; t < slow_frames; ++t) slow(t, 0) = 1.0 + static_cast<double>(t) / 4.0;
  Demonstration d;
  d.id = std::move(id);
  d.subject = "B";
  d.trial = 3;
  d.metadata = {{"task", "knot"}, {"class", "old"}};
  d.streams.emplace_back("arm", TimeSeries::WithRate(arm, {{"a", "m"}}, 10.0, 1.0));
  d.streams.emplace_back("slow", TimeSeries::WithRate(slow, {{"s", "s"}}, 4.0, 1.0));
  d.labels["gesture"] = LabelTrack(std::move(gesture));
  return d;
}

Dataset Sample(std::vector<Demonstration> demos) {
  return Dataset("kt", {{"arm", {{"a", "m"}}, 10.0}, {"slow", {{"s", "s"}}, 4.0}},
                 {{"gesture", LabelVocabulary({"G1", "G2"})}}, std::move(demos));
}

TEST(CutTest, OneDemonstrationPerSegmentWithItsLabelSourceAndRange) {
  // 20 frames (2 s): G1 on [0, 6), unlabelled [6, 8), G2 on [8, 20).
  std::vector<int32_t> g(20, 1);
  for (int t = 0; t < 6; ++t) g[t] = 0;
  g[6] = g[7] = kUnlabelled;
  const CutResult r = CutDataset(Sample({TwoRates("x", g, 8)}), {.level = "gesture"});
  EXPECT_EQ(r.segments, 2);
  EXPECT_EQ(r.too_short, 0);
  const Dataset& d = r.dataset;
  EXPECT_EQ(d.name(), "kt-gesture");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].id, "x_001");
  EXPECT_EQ(d[1].id, "x_002");
  EXPECT_EQ(d[0].subject, "B");
  EXPECT_EQ(d[0].trial, 3);
  EXPECT_EQ(d[0].metadata.at("task"), "knot");
  EXPECT_EQ(d[0].metadata.at("class"), "G1");  // replaced
  EXPECT_EQ(d[1].metadata.at("class"), "G2");
  EXPECT_EQ(d[1].metadata.at("source"), "x");
  EXPECT_EQ(d[1].metadata.at("source_begin"), "8");
  EXPECT_EQ(d[1].metadata.at("source_end"), "20");
  // The primary stream by frames, with its times.
  const TimeSeries& arm = d[1].stream("arm");
  ASSERT_EQ(arm.num_frames(), 12);
  EXPECT_EQ(arm.frames()(0, 0), 8.0);
  EXPECT_DOUBLE_EQ(arm.start_time(), 1.8);
  // The 4 Hz stream by time: G2 spans [1.8 s, 3.0 s), holding 2.0, 2.25, 2.5, 2.75.
  const TimeSeries& slow = d[1].stream("slow");
  ASSERT_EQ(slow.num_frames(), 4);
  EXPECT_DOUBLE_EQ(slow.frames()(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(slow.frames()(3, 0), 2.75);
  EXPECT_DOUBLE_EQ(slow.start_time(), 2.0);
  // G1 spans [1.0, 1.6): 1.0, 1.25, 1.5.
  EXPECT_EQ(d[0].stream("slow").num_frames(), 3);
  // Every level is cut with the primary stream.
  EXPECT_THAT(d[0].FindLabels("gesture")->labels(), ElementsAre(0, 0, 0, 0, 0, 0));
  EXPECT_EQ(d[1].FindLabels("gesture")->num_frames(), 12);
}

TEST(CutTest, SkipsSegmentsWithAStreamBelowMinFramesAndCountsThem) {
  // G1 on [0, 2) (0.2 s: the 4 Hz stream holds 1 frame there), G2 on [2, 20).
  std::vector<int32_t> g(20, 1);
  g[0] = g[1] = 0;
  Demonstration no_level = TwoRates("y", std::vector<int32_t>(20, 1), 8);
  no_level.labels.clear();
  const Dataset source = Sample({TwoRates("x", g, 8), no_level});
  const CutResult r = CutDataset(source, {.level = "gesture"});
  EXPECT_EQ(r.segments, 2);
  EXPECT_EQ(r.too_short, 1);
  EXPECT_EQ(r.without_level, 1);
  ASSERT_EQ(r.dataset.size(), 1u);
  EXPECT_EQ(r.dataset[0].id, "x_002");  // numbered in its source, skipped ones counted
  // With --min-frames 1 the short segment stays.
  EXPECT_EQ(CutDataset(source, {.level = "gesture", .min_frames = 1}).dataset.size(), 2u);
  // A larger minimum keeps nothing: an error saying why.
  EXPECT_THAT(
      InvalidArgumentMessage([&] { CutDataset(source, {.level = "gesture", .min_frames = 50}); }),
      HasSubstr("no segment of level gesture kept: 2 found, 2 with a stream of fewer "
                "than 50 frames"));
}

TEST(CutTest, RefusesBadOptions) {
  const Dataset source = Sample({TwoRates("x", std::vector<int32_t>(20, 0), 8)});
  EXPECT_THAT(InvalidArgumentMessage([&] { CutDataset(source, {.level = "task"}); }),
              HasSubstr("gesture"));  // names the known levels
  EXPECT_THAT(InvalidArgumentMessage([&] { CutDataset(source, {.level = ""}); }),
              HasSubstr("expected a label level"));
  EXPECT_THAT(
      InvalidArgumentMessage([&] { CutDataset(source, {.level = "gesture", .min_frames = 0}); }),
      HasSubstr("min frames: expected >= 1, found 0"));
}

}  // namespace
}  // namespace apprentice
