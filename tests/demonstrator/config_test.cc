// SPDX-License-Identifier: Apache-2.0
// Tests of src/demonstrator/config.cc and src/pbd/default_catalogue.cc.
#include "apprentice/demonstrator/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/demonstrator/random.h"
#include "apprentice/io/file.h"
#include "apprentice/pbd/catalogue.h"
#include "test_util.h"

namespace apprentice::demonstrator {
namespace {

using testing::TempDir;

std::string DefaultText() { return io::DumpJson(ConfigToJson(DefaultConfig())); }

// The default JSON with `from` replaced by `to` (once; the text must occur).
std::string Edited(const std::string& from, const std::string& to) {
  std::string text = DefaultText();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string InputMessage(const std::string& text) {
  return testing::MessageOf<InputError>([&] { ParseConfig(text, "demo.json"); });
}

TEST(ConfigTest, DefaultIsVersionOneAndValid) {
  const DemonstratorConfig c = DefaultConfig();
  EXPECT_EQ(c, DemonstratorConfig{});
  EXPECT_NO_THROW(Validate(c));
  EXPECT_EQ(c.rate_hz, 30.0);
  EXPECT_EQ(c.subjects.size(), 4u);
  // Seed 003 section 4: three men and a woman.
  int women = 0;
  for (const auto& s : c.subjects) women += s.sex == "female";
  EXPECT_EQ(women, 1);
  for (const auto& s : c.subjects) {
    EXPECT_GE(s.speed, 0.8);
    EXPECT_LE(s.speed, 1.25);
  }
  const io::Json j = ConfigToJson(c);
  EXPECT_EQ(j.at("format"), "apprentice-demonstrator");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.begin().key(), "format");  // envelope first
}

TEST(ConfigTest, VersionOneIsFrozen) {
  // A released version never changes (docs/demonstrator.md): this digest of
  // the version-1 JSON changes with any of its numbers. Changing a default
  // means a new version, a new kConfigVersion and a new digest here.
  const std::string text = DefaultText();
  EXPECT_EQ(MixString(0, text), 11722936964269475776ULL) << "version-1 numbers changed; text:\n"
                                                         << text;
}

TEST(ConfigTest, EveryDefaultCatalogueObjectHasAProfile) {
  const DemonstratorConfig c = DefaultConfig();
  for (const auto& o : pbd::DefaultCatalogue().objects) {
    EXPECT_NO_THROW(c.object(o.name)) << o.name;
  }
  APPRENTICE_EXPECT_THROW_WITH(c.object("anvil"), InvalidArgument, "bottle_big");
}

TEST(ConfigTest, JsonRoundTripIsExact) {
  DemonstratorConfig c = DefaultConfig();
  c.rate_hz = 60;
  c.sensors.flex.noise_deg = 1.0 / 3.0;  // needs all 17 digits
  c.operations.hammer.strikes = {2, 9};
  c.operations.pour.roll_deg = {-130.5, -80.25};
  c.subjects.pop_back();
  c.subjects[0].curvature_m = -0.02;
  c.objects[2].adjust_deg = 0;
  const DemonstratorConfig back = ParseConfig(io::DumpJson(ConfigToJson(c)), "round.json");
  EXPECT_EQ(back, c);
  EXPECT_EQ(ParseConfig(DefaultText(), "d.json"), DefaultConfig());
  // Same input, same bytes.
  EXPECT_EQ(io::DumpJson(ConfigToJson(back)), io::DumpJson(ConfigToJson(c)));
}

TEST(ConfigTest, WriteAndReadFiles) {
  TempDir dir;
  DemonstratorConfig c = DefaultConfig();
  c.disturbances.regrasp_probability = 0.5;
  WriteConfig(dir / "demo.json", c);
  EXPECT_EQ(ReadConfig(dir / "demo.json"), c);
  APPRENTICE_EXPECT_THROW_WITH(ReadConfig(dir / "missing.json"), InputError, "missing.json");
}

TEST(ConfigTest, OmittedMembersKeepTheirVersionOneValues) {
  const DemonstratorConfig c = ParseConfig(
      R"({"format": "apprentice-demonstrator", "version": 1, "rate_hz": 50,
          "sensors": {"flex": {"noise_deg": 2}}})",
      "partial.json");
  DemonstratorConfig expected = DefaultConfig();
  expected.rate_hz = 50;
  expected.sensors.flex.noise_deg = 2;
  EXPECT_EQ(c, expected);
}

TEST(ConfigTest, UnknownMembersAreLocated) {
  EXPECT_THAT(InputMessage(Edited("\"rate_hz\"", "\"rate\": 30, \"rate_hz\"")),
              ::testing::HasSubstr("demo.json:/rate: unknown member \"rate\""));
  const std::string nested = InputMessage(Edited("\"noise_deg\": 0.8", "\"noise_db\": 0.8"));
  EXPECT_THAT(nested, ::testing::HasSubstr("demo.json:/sensors/flex/noise_db: unknown member"));
  EXPECT_THAT(nested, ::testing::HasSubstr("\"noise_deg\""));  // lists what is expected
}

TEST(ConfigTest, WrongTypesAreLocated) {
  EXPECT_THAT(InputMessage(Edited("\"noise_deg\": 0.8", "\"noise_deg\": \"high\"")),
              ::testing::HasSubstr(
                  "demo.json:/sensors/flex/noise_deg: expected a number, found the string"));
  EXPECT_THAT(InputMessage(Edited("\"rest_s\": [\n      0.5,\n      1.5\n    ]", "\"rest_s\": 1")),
              ::testing::HasSubstr("demo.json:/timing/rest_s: expected [min, max]"));
  EXPECT_THAT(
      InputMessage(Edited("\"sex\": \"female\"", "\"sex\": \"f\"")),
      ::testing::HasSubstr("demo.json:/subjects/3/sex: expected one of \"male\", \"female\", "
                           "found \"f\""));
  EXPECT_THAT(InputMessage(R"({"format": "apprentice-demonstrator", "version": 1, "hand": 3})"),
              ::testing::HasSubstr("demo.json:/hand: expected an object"));
  EXPECT_THAT(
      InputMessage(R"({"format": "apprentice-demonstrator", "version": 1,
                               "hand": {"rest_flexion_deg": [1, 2, 3]}})"),
      ::testing::HasSubstr("/hand/rest_flexion_deg: expected an array of 5 numbers, found 3"));
  EXPECT_THAT(InputMessage(R"({"format": "apprentice-demonstrator", "version": 1,
                               "operations": {"hammer": {"strikes": [3.5, 6]}}})"),
              ::testing::HasSubstr("/operations/hammer/strikes/0: expected an integer"));
}

TEST(ConfigTest, OutOfRangeValuesAreLocated) {
  EXPECT_THAT(
      InputMessage(Edited("\"noise_deg\": 0.8", "\"noise_deg\": -1")),
      ::testing::HasSubstr("demo.json:/sensors/flex/noise_deg: expected a number >= 0, found -1"));
  EXPECT_THAT(InputMessage(Edited("\"rate_hz\": 30.0", "\"rate_hz\": 5")),
              ::testing::HasSubstr("/rate_hz: expected a rate in [10, 1000] Hz, found 5"));
  EXPECT_THAT(InputMessage(Edited("\"regrasp_probability\": 0.1", "\"regrasp_probability\": 1.5")),
              ::testing::HasSubstr("/disturbances/regrasp_probability: expected a probability"));
  EXPECT_THAT(
      InputMessage(R"({"format": "apprentice-demonstrator", "version": 1,
                               "operations": {"pour": {"roll_deg": [-80, -120]}}})"),
      ::testing::HasSubstr("/operations/pour/roll_deg: expected [min, max] with min <= max"));
  EXPECT_THAT(
      InputMessage(R"({"format": "apprentice-demonstrator", "version": 1,
                               "hand": {"force_share": [0.5, 0.5, 0.5, 0, 0]}})"),
      ::testing::HasSubstr("/hand/force_share: expected shares summing to 1, found a sum of 1.5"));
  EXPECT_THAT(InputMessage(R"({"format": "apprentice-demonstrator", "version": 1,
                               "operations": {"hammer": {"axis": [0, 0, 0]}}})"),
              ::testing::HasSubstr("/operations/hammer/axis: expected a non-zero axis"));
}

TEST(ConfigTest, ArrayElementsMustBeCompleteAndUnique) {
  EXPECT_THAT(InputMessage(R"({"format": "apprentice-demonstrator", "version": 1,
                               "subjects": [{"name": "a", "sex": "male"}]})"),
              ::testing::HasSubstr("demo.json:/subjects/0: missing member \"hand_length_m\""));
  EXPECT_THAT(
      InputMessage(R"({"format": "apprentice-demonstrator", "version": 1, "subjects": []})"),
      ::testing::HasSubstr("/subjects: expected at least one element"));
  EXPECT_THAT(InputMessage(Edited("\"name\": \"s2\"", "\"name\": \"s1\"")),
              ::testing::HasSubstr("demo.json:/subjects/1/name: expected unique subject names, "
                                   "found \"s1\" twice"));
}

TEST(ConfigTest, EnvelopeIsChecked) {
  EXPECT_THAT(InputMessage(Edited("\"version\": 1", "\"version\": 2")),
              ::testing::HasSubstr("demo.json:/version: this build reads version 1, found 2"));
  EXPECT_THAT(InputMessage(Edited("\"apprentice-demonstrator\"", "\"apprentice-model\"")),
              ::testing::HasSubstr("demo.json:/format: expected \"apprentice-demonstrator\""));
  EXPECT_THAT(InputMessage(R"({"version": 1})"), ::testing::HasSubstr("format"));
  EXPECT_THAT(InputMessage("[1, 2]"), ::testing::HasSubstr("expected an object"));
  EXPECT_THAT(InputMessage("{\"format\": "), ::testing::HasSubstr("demo.json:1:"));
}

TEST(ConfigTest, ValidateNamesTheMemberByItsPath) {
  DemonstratorConfig c = DefaultConfig();
  c.sensors.flex.noise_deg = -1;
  EXPECT_EQ(testing::InvalidArgumentMessage([&] { Validate(c); }),
            "sensors.flex.noise_deg: expected a number >= 0, found -1");
  c = DefaultConfig();
  c.subjects[2].speed = 0;
  APPRENTICE_EXPECT_THROW_WITH(Validate(c), InvalidArgument,
                               "subjects.2.speed: expected a number > 0");
  c = DefaultConfig();
  c.hand.open_flexion_deg[1] = 120;
  APPRENTICE_EXPECT_THROW_WITH(Validate(c), InvalidArgument, "hand.max_flexion_deg.1");
  c = DefaultConfig();
  c.sensors.glove_dropout.rate = 1.0;
  APPRENTICE_EXPECT_THROW_WITH(Validate(c), InvalidArgument, "sensors.glove_dropout.rate");
  c = DefaultConfig();
  c.rate_hz = std::nan("");
  APPRENTICE_EXPECT_THROW_WITH(ConfigToJson(c), InvalidArgument, "rate_hz");
}

// ---------------------------------------------------------------------------
// The default catalogue (seed 003 Table 2, Fig. 11a)

TEST(DefaultCatalogueTest, HoldsTable2) {
  const pbd::Catalogue& c = pbd::DefaultCatalogue();
  std::vector<std::string> names;
  for (const auto& o : c.objects) names.push_back(o.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"bottle_big", "bottle_small", "screwdriver", "hammer_big",
                                      "hammer_medium", "taping_gun", "cutting_pliers"}));
  auto codes = [](const pbd::ObjectSpec& o) {
    std::vector<std::string> out;
    for (const auto& op : o.operations) out.push_back(op.code);
    return out;
  };
  using V = std::vector<std::string>;
  using P = std::vector<V>;
  EXPECT_EQ(codes(c.objects[0]), (V{"G", "P", "GT", "PT", "PW"}));
  EXPECT_EQ(c.objects[0].processes,
            (P{{"G", "PW", "P"}, {"G", "P"}, {"GT", "PT"}, {"G"}, {"P"}, {"GT"}, {"PT"}, {"PW"}}));
  EXPECT_EQ(codes(c.objects[2]), (V{"G", "P", "SS", "SL"}));
  EXPECT_EQ(c.objects[2].processes, (P{{"G", "SL", "SS", "P"},
                                       {"G", "SS", "P"},
                                       {"G", "SL", "P"},
                                       {"G", "P"},
                                       {"G"},
                                       {"P"},
                                       {"SS"},
                                       {"SL"}}));
  EXPECT_EQ(codes(c.objects[3]), (V{"G", "P", "H"}));
  EXPECT_EQ(c.objects[4].processes, (P{{"G", "H", "P"}, {"G", "P"}, {"G"}, {"P"}, {"H"}}));
  EXPECT_EQ(codes(c.objects[5]), (V{"G", "P", "T"}));
  EXPECT_EQ(codes(c.objects[6]), (V{"G", "P", "C"}));
  EXPECT_EQ(c.objects[6].processes, (P{{"G", "C", "P"}, {"G", "P"}, {"G"}, {"P"}, {"C"}}));
  for (const auto& o : c.objects) {
    EXPECT_GT(o.length_m, 0.1) << o.name;
    EXPECT_LT(o.length_m, 0.4) << o.name;
    const std::vector<std::string> all = codes(o);
    const std::set<std::string> unique(all.begin(), all.end());
    EXPECT_EQ(unique.size(), o.operations.size()) << o.name;
    for (const auto& op : o.operations) {
      EXPECT_FALSE(op.name.empty());
      EXPECT_TRUE(op.calibration.allFinite());
      // Wrist-to-actuation vectors are hand-sized: under the object's length
      // plus a hand, and never zero.
      const double d = (op.calibration * o.length_m).norm();
      EXPECT_GT(d, 0.05) << o.name << " " << op.code;
      EXPECT_LT(d, o.length_m + 0.1) << o.name << " " << op.code;
    }
  }
}

TEST(DefaultCatalogueTest, WorkbenchHasFourSeparatedAreas) {
  const pbd::Workbench& w = pbd::DefaultCatalogue().workbench;
  EXPECT_EQ(w.length_m, 1.2);
  EXPECT_EQ(w.depth_m, 0.6);
  ASSERT_EQ(w.areas.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    const auto& a = w.areas[i];
    EXPECT_EQ(a.name, "L" + std::to_string(i + 1));
    EXPECT_GE(a.radius_m, 0.10);
    EXPECT_LE(a.radius_m, 0.12);
    // Inside the bench.
    EXPECT_GE(a.centre.x() - a.radius_m, 0.0);
    EXPECT_LE(a.centre.x() + a.radius_m, w.length_m);
    EXPECT_GE(a.centre.y() - a.radius_m, 0.0);
    EXPECT_LE(a.centre.y() + a.radius_m, w.depth_m);
    for (size_t j = 0; j < i; ++j) {
      const double d = (a.centre - w.areas[j].centre).norm();
      EXPECT_GE(d, 0.25);
      EXPECT_GT(d, a.radius_m + w.areas[j].radius_m);  // disjoint
    }
  }
}

TEST(DefaultCatalogueTest, CalibrationFollowsTheCanonicalGrasp) {
  // Bottle side grasp, by hand (default_catalogue.cc): wrist -> base centre =
  // (-(0.02 + 0.045), 0.07, -0.45*0.32) = (-0.065, 0.07, -0.144) m for the
  // big bottle; the top grasp: (0, 0.07, -(0.32 + 0.02)).
  const pbd::ObjectSpec& big = pbd::DefaultCatalogue().objects[0];
  EXPECT_TRUE((big.operations[0].calibration * big.length_m)
                  .isApprox(Eigen::Vector3d(-0.065, 0.07, -0.144), 1e-12));
  EXPECT_TRUE((big.operations[2].calibration * big.length_m)
                  .isApprox(Eigen::Vector3d(0, 0.07, -0.34), 1e-12));
  // The grip does not change between taking and putting.
  for (const auto& o : pbd::DefaultCatalogue().objects) {
    EXPECT_EQ(o.operations[0].calibration, o.operations[1].calibration) << o.name;
  }
  // Screwdriver tip, by hand: (-(0.02 + 0.016), 0.07 + 0.22 - 0.05, 0).
  const pbd::ObjectSpec& sd = pbd::DefaultCatalogue().objects[2];
  EXPECT_TRUE((sd.operations[2].calibration * sd.length_m)
                  .isApprox(Eigen::Vector3d(-0.036, 0.24, 0.0), 1e-12));
}

}  // namespace
}  // namespace apprentice::demonstrator
