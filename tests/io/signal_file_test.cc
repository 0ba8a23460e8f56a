// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/signal_file.h"
#include "test_util.h"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "signal/signal_test_util.h"

namespace apprentice::io {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;
using signal::FitPca;
using signal::Pca;
using signal::Scaling;
using signal::ScalingFitter;
using signal::ScalingType;
using signal::testing::ReadFixture;

// --- Scaling (signal::Describe through the archive) -------------------------

// The training sequences of tests/data/reference fixture nan_input, as
// tests/signal/scaling_test.cc fits them.
Scaling Fit(ScalingType type) {
  const FrameMatrix x = ReadFixture("nan_input.csv");
  ScalingFitter fitter(type, 3);
  for (const FrameMatrix& s : {FrameMatrix(x.middleRows(0, 25)), FrameMatrix(x.middleRows(25, 20)),
                               FrameMatrix(x.middleRows(45, 15))}) {
    fitter.Add(s);
  }
  return fitter.Finish();
}

TEST(ScalingJsonTest, WritingValidatesFirst) {
  Scaling bad = Fit(ScalingType::kMinMax);
  bad.scale.resize(2);
  EXPECT_EQ(InvalidArgumentMessage([&] { ScalingToJson(bad); }),
            "scaling: 3 offsets and 2 scales, expected one of each per channel");
}

TEST(ScalingJsonTest, JsonRoundTripIsExact) {
  for (ScalingType type : {ScalingType::kMinMax, ScalingType::kZScore}) {
    const Scaling s = Fit(type);
    const std::string text = io::DumpJson(ScalingToJson(s));
    const io::JsonDocument doc = io::ParseJson(text, "f.json");
    const Scaling back = ScalingFromJson(doc.root());
    EXPECT_EQ(back.type, type);
    EXPECT_EQ(back.offset, s.offset);  // bit-exact: JSON numbers are written round-trip
    EXPECT_EQ(back.scale, s.scale);
  }
  EXPECT_EQ(ScalingToJson(Scaling{.type = ScalingType::kZScore,
                                  .offset = Eigen::VectorXd::Constant(1, 0.5),
                                  .scale = Eigen::VectorXd::Constant(1, 2.0)})
                .dump(),
            R"({"type":"z_score","offset":[0.5],"scale":[2.0]})");
}

std::string ParseError(const std::string& text) {
  return MessageOf<InputError>([&] {
    const io::JsonDocument doc = io::ParseJson(text, "f.json");
    ScalingFromJson(doc.root());
  });
}

TEST(ScalingJsonTest, MalformedJsonNamesThePointer) {
  EXPECT_EQ(ParseError(R"({"type": "min_max", "offset": [1, 2], "scale": [0, 1]})"),
            "f.json:/scale/0: expected a positive number, found 0");
  EXPECT_EQ(ParseError(R"({"type": "min_max", "offset": [1, 2], "scale": [1, -2.5]})"),
            "f.json:/scale/1: expected a positive number, found -2.5");
  EXPECT_EQ(ParseError(R"({"type": "min_max", "offset": [1, 2], "scale": [1, "2"]})"),
            "f.json:/scale/1: expected a number, found the string \"2\"");
  EXPECT_EQ(ParseError(R"({"type": "min_max", "offset": [1, 2], "scale": [1]})"),
            "f.json:/scale: expected an array of 2 elements, found 1");
  EXPECT_EQ(ParseError(R"({"type": "min_max", "offset": [1, null], "scale": [1, 1]})"),
            "f.json:/offset/1: expected a number, found null");
  EXPECT_EQ(ParseError(R"({"type": "minmax", "offset": [1], "scale": [1]})"),
            "f.json:/type: expected \"min_max\" or \"z_score\", found \"minmax\"");
  EXPECT_EQ(ParseError(R"({"type": 3, "offset": [1], "scale": [1]})"),
            "f.json:/type: expected a string, found the number 3");
  EXPECT_EQ(ParseError(R"({"type": "z_score", "scale": [1]})"),
            "f.json:/: missing member \"offset\"");
  EXPECT_EQ(ParseError(R"({"type": "z_score", "offset": [1], "scale": [1], "min": [0]})"),
            "f.json:/min: unknown member \"min\", expected one of \"type\", \"offset\", \"scale\"");
  EXPECT_EQ(ParseError(R"([1, 2])"), "f.json:/: expected an object, found an array");
}

// --- PCA ---------------------------------------------------------------------

FrameMatrix Fixture(const std::string& name) { return ReadFixture("../pca/" + name); }

TEST(PcaJsonTest, JsonRoundTripIsExact) {
  const Pca p = FitPca(Fixture("five_input.csv"), {.variance_fraction = 0.95, .whiten = true});
  const io::Json j = PcaToJson(p);
  EXPECT_EQ(j.begin().key(), "mean");
  const io::JsonDocument doc = io::ParseJson(io::DumpJson(j), "pca.json");
  const Pca q = PcaFromJson(doc.root());
  EXPECT_EQ(q.mean, p.mean);
  EXPECT_EQ(q.components, p.components);
  EXPECT_EQ(q.explained_variance, p.explained_variance);
  EXPECT_EQ(q.explained_variance_ratio, p.explained_variance_ratio);
  EXPECT_TRUE(q.whiten);
}

std::string JsonError(const std::string& text) {
  return apprentice::testing::MessageOf<InputError>(
      [&] { PcaFromJson(io::ParseJson(text, "m.json").root()); });
}

TEST(PcaJsonTest, JsonErrorsNameThePointer) {
  const std::string ev =
      R"("explained_variance": [2.0, 1.0], "explained_variance_ratio": [0.6, 0.3])";
  EXPECT_NO_THROW(PcaFromJson(io::ParseJson(R"({"mean": [0, 0], "components": [[1, 0], [0, 1]], )" +
                                                ev + R"(, "whiten": false})",
                                            "m.json")
                                  .root()));
  EXPECT_THAT(JsonError(R"({"mean": [0, 0], "components": [[1, 0], [0.6, 0.8]], )" + ev +
                        R"(, "whiten": false})"),
              ::testing::HasSubstr("m.json:/components/1: expected rows orthonormal within 1e-08, "
                                   "found a dot product 0.6 with row 0"));
  EXPECT_THAT(JsonError(R"({"mean": [0, 0], "components": [[1, 0], [0, 1], [1, 1]], )" + ev +
                        R"(, "whiten": false})"),
              ::testing::HasSubstr("m.json:/components: expected 1 to 2 components (rows), "
                                   "found 3"));
  EXPECT_THAT(JsonError(R"({"mean": [0, 0], "components": [[1, 0], [0, 1]], )"
                        R"("explained_variance": [1.0, 2.0], "explained_variance_ratio": [0.3, )"
                        R"(0.6], "whiten": false})"),
              ::testing::HasSubstr("m.json:/explained_variance/1: expected at most the previous "
                                   "component's 1, found 2"));
  EXPECT_THAT(JsonError(R"({"mean": [0, 0], "components": [[1, 0], [0, 1]], )"
                        R"("explained_variance": [2.0, 1.0], "explained_variance_ratio": [0.8, )"
                        R"(0.7], "whiten": false})"),
              ::testing::HasSubstr("m.json:/explained_variance_ratio: expected ratios summing to "
                                   "at most 1, found a sum 1.5"));
  EXPECT_THAT(JsonError(R"({"mean": [], "components": [], )" + ev + R"(, "whiten": false})"),
              ::testing::HasSubstr("m.json:/mean: expected at least 1 channel"));
  EXPECT_THAT(JsonError(R"({"mean": [0, 0], "components": [[1, 0]], "explained_variance": [1], )"
                        R"("explained_variance_ratio": [1], "whiten": false, "extra": 1})"),
              ::testing::Eq("m.json:/extra: unknown member \"extra\", expected one of \"mean\", "
                            "\"components\", \"explained_variance\", "
                            "\"explained_variance_ratio\", \"whiten\""));
  EXPECT_THAT(JsonError(R"({"mean": [0, 0], "components": [[1, 0]], "explained_variance": [1], )"
                        R"("explained_variance_ratio": [1]})"),
              ::testing::Eq("m.json:/: missing member \"whiten\""));
  EXPECT_EQ(JsonError(R"({"mean": [], "components": [], )" + ev + R"(, "whiten": false})"),
            "m.json:/mean: expected at least 1 channel, found an empty array");
  EXPECT_EQ(JsonError(R"({"mean": [0, 0], "components": {}, )" + ev + R"(, "whiten": false})"),
            "m.json:/components: expected an array, found an object");
  EXPECT_EQ(
      JsonError(R"({"mean": [0, 0], "components": [[1, 0], [0]], )" + ev + R"(, "whiten": false})"),
      "m.json:/components/1: expected an array of 2 elements, found 1");
  EXPECT_EQ(
      JsonError(R"({"mean": [0, 0], "components": [[1, 0]], )" + ev + R"(, "whiten": false})"),
      "m.json:/explained_variance: expected an array of 1 elements, found 2");
  EXPECT_EQ(
      JsonError(R"({"mean": [0, 0], "components": [[1, 0], [0, 1]], )" + ev + R"(, "whiten": 1})"),
      "m.json:/whiten: expected true or false, found the number 1");
  EXPECT_EQ(JsonError(R"({"mean": [0, 0], "components": [[2, 0], [0, 1]], )" + ev +
                      R"(, "whiten": false})"),
            "m.json:/components/0: expected a unit row (within 1e-08), found a norm² 4");
}

}  // namespace
}  // namespace apprentice::io
