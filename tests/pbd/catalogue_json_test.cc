// SPDX-License-Identifier: Apache-2.0
// catalogue.json (docs/formats.md section 11.17): the workbench and object
// forms embedded in one file, every error at the catalogue's JSON pointer.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/catalogue.h"
#include "test_util.h"

namespace apprentice::pbd {
namespace {

using apprentice::testing::MessageOf;
using J = nlohmann::ordered_json;

// The error of CatalogueFromJson on the default catalogue's JSON after `edit`.
template <class Edit>
std::string CatalogueError(Edit edit) {
  J j = ToJson(DefaultCatalogue());
  edit(j);
  return MessageOf<InputError>([&] { (void)CatalogueFromJson(j.dump(), "c.json"); });
}

TEST(CatalogueFile, RoundTripsTheDefaultCatalogue) {
  const Catalogue& c = DefaultCatalogue();
  const std::string text = io::DumpJson(ToJson(c));
  const Catalogue back = CatalogueFromJson(text, "c.json");
  EXPECT_EQ(io::DumpJson(ToJson(back)), text);
  ASSERT_EQ(back.objects.size(), c.objects.size());
  EXPECT_EQ(back.objects[2].name, c.objects[2].name);
  EXPECT_EQ(back.workbench.areas.size(), c.workbench.areas.size());
  // The embedded forms are the object.json and workbench.json forms.
  const J j = J::parse(text);
  EXPECT_EQ(j["objects"][0], ToJson(c.objects[0]));
  EXPECT_EQ(j["workbench"], ToJson(c.workbench));
}

TEST(CatalogueFile, EmbeddedFormatAndVersionMayBeLeftOut) {
  J j = ToJson(DefaultCatalogue());
  j["workbench"].erase("format");
  j["workbench"].erase("version");
  for (auto& o : j["objects"]) {
    o.erase("format");
    o.erase("version");
  }
  const Catalogue back = CatalogueFromJson(j.dump(), "c.json");
  EXPECT_EQ(io::DumpJson(ToJson(back)), io::DumpJson(ToJson(DefaultCatalogue())));
}

TEST(CatalogueFile, MalformedCataloguesAreLocated) {
  EXPECT_EQ(CatalogueError([](J& j) { j["format"] = "apprentice-pbd-object"; }),
            "c.json:/format: expected \"apprentice-pbd-catalogue\", found "
            "\"apprentice-pbd-object\"");
  EXPECT_EQ(CatalogueError([](J& j) { j["version"] = 2; }),
            "c.json:/version: catalogue format version 2 is newer than this build of apprentice "
            "reads (up to 1); upgrade apprentice");
  EXPECT_EQ(CatalogueError([](J& j) { j["areas"] = J::array(); }),
            "c.json:/areas: unknown member \"areas\", expected one of \"format\", \"version\", "
            "\"workbench\", \"objects\"");
  EXPECT_EQ(CatalogueError([](J& j) { j.erase("workbench"); }),
            "c.json:/: missing member \"workbench\"");
  EXPECT_EQ(CatalogueError([](J& j) { j["workbench"] = 1; }),
            "c.json:/workbench: expected a JSON object");
  EXPECT_EQ(CatalogueError([](J& j) { j["workbench"]["areas"][1]["radius_m"] = 0; }),
            "c.json:/workbench/areas/1/radius_m: expected a positive number, found 0");
  EXPECT_EQ(CatalogueError([](J& j) { j["workbench"]["format"] = "x"; }),
            "c.json:/workbench/format: expected \"apprentice-pbd-workbench\", found \"x\"");
  EXPECT_EQ(CatalogueError([](J& j) { j["objects"] = J::array(); }),
            "c.json:/objects: expected at least one object, found an empty array");
  EXPECT_EQ(CatalogueError([](J& j) { j["objects"] = J::object(); }).substr(0, 17),
            "c.json:/objects: ");
  EXPECT_EQ(CatalogueError([](J& j) { j["objects"][1] = "bottle_small"; }),
            "c.json:/objects/1: expected a JSON object");
  EXPECT_EQ(CatalogueError([](J& j) { j["objects"][2].erase("processes"); }),
            "c.json:/objects/2: missing member \"processes\"");
  EXPECT_EQ(CatalogueError([](J& j) { j["objects"][2]["length_m"] = -1; }),
            "c.json:/objects/2/length_m: expected a positive number, found -1");
  EXPECT_EQ(CatalogueError([](J& j) { j["objects"][0]["processes"][0][0] = "XX"; }).substr(0, 77),
            "c.json:/objects/0/processes/0/0: expected one of the object's operation codes");
  EXPECT_EQ(CatalogueError([](J& j) { j["objects"][3]["name"] = j["objects"][1]["name"]; }),
            "c.json:/objects/3/name: object \"bottle_small\" appears twice, expected unique "
            "object names");
  EXPECT_EQ(MessageOf<InputError>([] {
              (void)CatalogueFromJson("{\"format\": }", "c.json");
            }).substr(0, 21),
            "c.json:1:12: invalid ");
  EXPECT_EQ(MessageOf<InputError>([] { (void)CatalogueFromJson("[]", "c.json"); }),
            "c.json:/: expected a JSON object (a catalogue)");
}

TEST(CatalogueFile, ToJsonRefusesAnInvalidCatalogue) {
  Catalogue c = DefaultCatalogue();
  c.objects.push_back(c.objects[0]);
  EXPECT_THROW((void)ToJson(c), InvalidArgument);
}

// Every catalogue the writer emits has every member docs/schemas/catalogue.schema.json
// requires at the top level (the full schema check is in tests/cli/import_pbd_cli_test.sh).
TEST(CatalogueFile, TheSchemaNamesTheFormat) {
  std::ifstream in(apprentice::testing::SourceDir() + "/docs/schemas/catalogue.schema.json");
  ASSERT_TRUE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json schema = nlohmann::json::parse(text.str());
  EXPECT_EQ(schema["properties"]["format"]["const"], "apprentice-pbd-catalogue");
  const J j = ToJson(DefaultCatalogue());
  for (const auto& member : schema["required"]) EXPECT_TRUE(j.contains(member.get<std::string>()));
}

}  // namespace
}  // namespace apprentice::pbd
