// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/catalogue.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "test_util.h"

namespace apprentice::pbd {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;

ObjectSpec Bottle() {
  ObjectSpec o;
  o.name = "bottle";
  o.length_m = 0.25;
  o.operations = {{"G", "grasp", Eigen::Vector3d(0.1, -0.2, 0.3)},
                  {"P", "place", Eigen::Vector3d(0, 0, -1.0 / 3.0)},
                  {"PW", "pour water", Eigen::Vector3d(1e-300, 2.5, -7)}};
  o.processes = {{"G", "PW", "P"}, {"G", "P"}, {"G"}};
  return o;
}

Workbench Bench() {
  Workbench w;
  w.length_m = 1.2;
  w.depth_m = 0.6;
  w.areas = {{"L1", Eigen::Vector2d(0.2, 0.3), 0.1},
             {"L2", Eigen::Vector2d(0.35, 0.3), 0.1},  // overlaps L1 on 0.25 <= x <= 0.3
             {"L3", Eigen::Vector2d(1.0, 0.3), 0.12}};
  return w;
}

Catalogue Small() {
  Catalogue c;
  c.workbench = Bench();
  c.objects = {Bottle()};
  ObjectSpec s;
  s.name = "screw-driver_2";
  s.operations = {{"G", "grasp", Eigen::Vector3d::Zero()},
                  {"SS", "screw strong", Eigen::Vector3d::Zero()}};
  s.processes = {{"G", "SS"}};
  c.objects.push_back(s);
  return c;
}

std::string Dump(const nlohmann::ordered_json& j) { return io::DumpJson(j); }

// ---------------------------------------------------------------------------
// Lookups

TEST(Catalogue, ProcessNameJoinsCodesWithDashes) {
  const std::vector<std::string> codes = {"G", "PW", "P"};
  EXPECT_EQ(ObjectSpec::ProcessName(codes), "G-PW-P");
  EXPECT_EQ(ObjectSpec::ProcessName(std::vector<std::string>{"G"}), "G");
  EXPECT_EQ(ObjectSpec::ProcessName(std::vector<std::string>{}), "");
}

TEST(Catalogue, OperationLookups) {
  const ObjectSpec o = Bottle();
  EXPECT_EQ(o.OperationIndex("PW"), 2);
  EXPECT_EQ(o.operation("P").name, "place");
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)o.OperationIndex("X"); }),
            "object \"bottle\" has no operation \"X\", expected one of \"G\", \"P\", \"PW\"");
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)o.operation("g"); }),
            "object \"bottle\" has no operation \"g\", expected one of \"G\", \"P\", \"PW\"");
}

TEST(Catalogue, ObjectAndAreaLookups) {
  const Catalogue c = Small();
  EXPECT_EQ(c.object("screw-driver_2").operations.size(), 2u);
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)c.object("hammer"); }),
            "the catalogue has no object \"hammer\", expected one of \"bottle\", "
            "\"screw-driver_2\"");
  EXPECT_EQ(c.workbench.area("L3").radius_m, 0.12);
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)c.workbench.area("L9"); }),
            "the workbench has no area \"L9\", expected one of \"L1\", \"L2\", \"L3\"");
}

TEST(Workbench, LocateInsideOutsideAndOnTheRim) {
  const Workbench w = Bench();
  // z is ignored: only (x, y) of the point counts.
  EXPECT_EQ(w.Locate({0.2, 0.3, 5.0}), "L1");
  EXPECT_EQ(w.Locate({1.05, 0.35, 0}), "L3");        // distance sqrt0.005 ~ 0.0707 < 0.12
  EXPECT_EQ(w.Locate({0.6, 0.3, 0}), std::nullopt);  // 0.25 from L2, 0.4 from L3
  EXPECT_EQ(w.Locate({0.2, 0.55, 0}), std::nullopt);
  // 0.125 from L3's centre, beyond its radius 0.12.
  EXPECT_EQ(w.Locate({1.0, 0.425, 0}), std::nullopt);
  Workbench exact;
  exact.areas = {{"A", Eigen::Vector2d(0, 0), 0.5}};
  EXPECT_EQ(exact.Locate({0.5, 0, 0}), "A");  // d = r exactly: the disc is closed
  EXPECT_EQ(exact.Locate({0.5000001, 0, 0}), std::nullopt);
  EXPECT_EQ(exact.Locate({std::nan(""), 0, 0}), std::nullopt);
}

TEST(Workbench, LocateNearestOfTwoOverlappingAreas) {
  const Workbench w = Bench();
  // x = 0.26: 0.06 from L1, 0.09 from L2 (both inside) -> L1.
  EXPECT_EQ(w.Locate({0.26, 0.3, 0}), "L1");
  // x = 0.29: 0.09 from L1, 0.06 from L2 -> L2.
  EXPECT_EQ(w.Locate({0.29, 0.3, 0}), "L2");
  // Equidistant (two identical discs): the first area wins.
  Workbench twin;
  twin.areas = {{"B", Eigen::Vector2d(0, 0), 1}, {"A", Eigen::Vector2d(0, 0), 1}};
  EXPECT_EQ(twin.Locate({0.5, 0, 0}), "B");
}

// ---------------------------------------------------------------------------
// Validate

TEST(Catalogue, ValidateAcceptsAValidCatalogue) { EXPECT_NO_THROW(Validate(Small())); }

TEST(Catalogue, ValidateNamesTheFirstViolation) {
  auto message = [](auto edit) {
    Catalogue c = Small();
    edit(c);
    return InvalidArgumentMessage([&] { Validate(c); });
  };
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].operations[1].code = "G"; }),
            "object \"bottle\": operation code \"G\" appears twice, expected unique codes");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].operations[1].code = "P-W"; }),
            "object \"bottle\": expected an operation code of letters, digits and '_', found "
            "\"P-W\"");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].operations[1].code = "processes"; }),
            "object \"bottle\": expected an operation code other than the object folder's "
            "\"configuration\" and \"processes\", found \"processes\"");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].processes[0][1] = "XX"; }),
            "object \"bottle\": process G-XX-P names operation \"XX\", expected one of the "
            "object's codes \"G\", \"P\", \"PW\"");
  EXPECT_EQ(message([](Catalogue& c) {
              c.objects[0].processes[2] = {"G", "P"};
            }),
            "object \"bottle\": process G-P appears twice, expected unique processes");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].processes[2].clear(); }),
            "object \"bottle\": process 2 is empty, expected at least one operation");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].operations[0].calibration.y() = INFINITY; }),
            "object \"bottle\": operation \"G\": expected a finite calibration vector, found "
            "[0.1, inf, 0.3]");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].length_m = 0; }),
            "object \"bottle\": expected a finite length_m > 0, found 0");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].operations.clear(); }),
            "object \"bottle\": expected at least one operation, found none");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[0].operations[2].name = ""; }),
            "object \"bottle\": operation \"PW\" has an empty name, expected a readable name");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[1].name = "-x"; }),
            "object \"-x\": expected an object name of letters, digits, '_' and '-' starting "
            "with a letter or digit, found \"-x\"");
  EXPECT_EQ(message([](Catalogue& c) { c.objects[1].name = "bottle"; }),
            "catalogue: object \"bottle\" appears twice, expected unique object names");
  EXPECT_EQ(message([](Catalogue& c) { c.workbench.areas[2].name = "L1"; }),
            "workbench: area \"L1\" appears twice, expected unique area names");
  EXPECT_EQ(message([](Catalogue& c) { c.workbench.areas[0].name = "L 1"; }),
            "workbench: expected an area name of letters, digits and '_', found \"L 1\"");
  EXPECT_EQ(message([](Catalogue& c) { c.workbench.areas[1].radius_m = -1; }),
            "workbench: area \"L2\": expected a finite radius_m > 0, found -1");
  EXPECT_EQ(message([](Catalogue& c) { c.workbench.areas[1].centre.x() = NAN; }),
            "workbench: area \"L2\": expected a finite centre");
  EXPECT_EQ(message([](Catalogue& c) { c.workbench.depth_m = 0; }),
            "workbench: expected a finite length_m and depth_m > 0, found 1.2 and 0");
}

// ---------------------------------------------------------------------------
// JSON

void ExpectSameObject(const ObjectSpec& a, const ObjectSpec& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.length_m, b.length_m);
  ASSERT_EQ(a.operations.size(), b.operations.size());
  for (size_t i = 0; i < a.operations.size(); ++i) {
    EXPECT_EQ(a.operations[i].code, b.operations[i].code);
    EXPECT_EQ(a.operations[i].name, b.operations[i].name);
    // Bit-exact: JSON numbers are written in the shortest round-trip form.
    EXPECT_EQ(a.operations[i].calibration, b.operations[i].calibration);
  }
  EXPECT_EQ(a.processes, b.processes);
}

TEST(CatalogueJson, ObjectRoundTrips) {
  const ObjectSpec o = Bottle();
  const std::string text = Dump(ToJson(o));
  const ObjectSpec back = ObjectFromJson(text, "object.json");
  ExpectSameObject(o, back);
  EXPECT_EQ(Dump(ToJson(back)), text);
  // The members in writing order, format and version first.
  EXPECT_EQ(text.find("\"format\": \"apprentice-pbd-object\""), 4u);
  EXPECT_LT(text.find("\"version\": 1"), text.find("\"name\""));
}

TEST(CatalogueJson, WorkbenchRoundTrips) {
  const Workbench w = Bench();
  const std::string text = Dump(ToJson(w));
  const Workbench back = WorkbenchFromJson(text, "workbench.json");
  EXPECT_EQ(back.length_m, w.length_m);
  EXPECT_EQ(back.depth_m, w.depth_m);
  ASSERT_EQ(back.areas.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.areas[i].name, w.areas[i].name);
    EXPECT_EQ(back.areas[i].centre, w.areas[i].centre);
    EXPECT_EQ(back.areas[i].radius_m, w.areas[i].radius_m);
  }
  EXPECT_EQ(Dump(ToJson(back)), text);
}

TEST(CatalogueJson, WritersValidate) {
  ObjectSpec o = Bottle();
  o.operations[0].calibration.x() = NAN;
  EXPECT_THROW((void)ToJson(o), InvalidArgument);
  Workbench w = Bench();
  w.areas[0].radius_m = 0;
  EXPECT_THROW((void)ToJson(w), InvalidArgument);
}

// The error of ObjectFromJson on `Bottle()`'s JSON after `edit`.
template <class Edit>
std::string ObjectError(Edit edit) {
  nlohmann::ordered_json j = ToJson(Bottle());
  edit(j);
  return MessageOf<InputError>([&] { (void)ObjectFromJson(j.dump(), "o.json"); });
}

// The error of WorkbenchFromJson on `Bench()`'s JSON after `edit`.
template <class Edit>
std::string WorkbenchError(Edit edit) {
  nlohmann::ordered_json j = ToJson(Bench());
  edit(j);
  return MessageOf<InputError>([&] { (void)WorkbenchFromJson(j.dump(), "w.json"); });
}

TEST(CatalogueJson, MalformedObjectsAreLocated) {
  using J = nlohmann::ordered_json;
  EXPECT_EQ(ObjectError([](J& j) { j["format"] = "apprentice-dataset"; }),
            "o.json:/format: expected \"apprentice-pbd-object\", found \"apprentice-dataset\"");
  EXPECT_EQ(ObjectError([](J& j) { j["version"] = 2; }),
            "o.json:/version: object format version 2 is newer than this build of apprentice "
            "reads (up to 1); upgrade apprentice");
  EXPECT_EQ(ObjectError([](J& j) { j["colour"] = "green"; }),
            "o.json:/colour: unknown member \"colour\", expected one of \"format\", \"version\", "
            "\"name\", \"length_m\", \"variants\", \"operations\", \"processes\"");
  EXPECT_EQ(ObjectError([](J& j) { j.erase("processes"); }),
            "o.json:/: missing member \"processes\"");
  EXPECT_EQ(ObjectError([](J& j) { j["name"] = "a/b"; }),
            "o.json:/name: expected an object name of letters, digits, '_' and '-' starting with "
            "a letter or digit, found \"a/b\"");
  EXPECT_EQ(ObjectError([](J& j) { j["length_m"] = -0.5; }),
            "o.json:/length_m: expected a positive number, found -0.5");
  EXPECT_EQ(ObjectError([](J& j) { j["operations"][1]["code"] = "G"; }),
            "o.json:/operations/1/code: operation code \"G\" appears twice, expected unique codes");
  EXPECT_EQ(ObjectError([](J& j) { j["operations"][1]["code"] = "P@1"; }),
            "o.json:/operations/1/code: expected an operation code of letters, digits and '_', "
            "found \"P@1\"");
  EXPECT_EQ(ObjectError([](J& j) {
              j["operations"][2]["calibration"] = {1, 2};
            }),
            "o.json:/operations/2/calibration: expected an array of 3 elements, found 2");
  EXPECT_EQ(ObjectError([](J& j) { j["operations"][0]["name"] = ""; }),
            "o.json:/operations/0/name: expected a non-empty string, found \"\"");
  EXPECT_EQ(ObjectError([](J& j) { j["operations"] = J::array(); }),
            "o.json:/operations: expected at least one operation, found an empty array");
  EXPECT_EQ(ObjectError([](J& j) { j["processes"][0][1] = "PX"; }),
            "o.json:/processes/0/1: expected one of the object's operation codes \"G\", \"P\", "
            "\"PW\", found \"PX\"");
  EXPECT_EQ(ObjectError([](J& j) { j["processes"][2] = J::array(); }),
            "o.json:/processes/2: expected a process of at least one operation code, found []");
  EXPECT_EQ(ObjectError([](J& j) {
              j["processes"][2] = {"G", "PW", "P"};
            }),
            "o.json:/processes/2: process G-PW-P appears twice, expected unique processes");
  EXPECT_EQ(
      MessageOf<InputError>([] { (void)ObjectFromJson("{\"format\": }", "o.json"); }).substr(0, 21),
      "o.json:1:12: invalid ");
  EXPECT_EQ(MessageOf<InputError>([] { (void)ObjectFromJson("[1]", "o.json"); }),
            "o.json:/: expected a JSON object (an object specification)");
}

TEST(CatalogueJson, MalformedWorkbenchesAreLocated) {
  using J = nlohmann::ordered_json;
  auto error = [](auto edit) { return WorkbenchError(edit); };
  EXPECT_EQ(error([](J& j) { j["format"] = 3; }),
            "w.json:/format: expected \"apprentice-pbd-workbench\", found 3");
  EXPECT_EQ(error([](J& j) { j["areas"][1]["name"] = "L1"; }),
            "w.json:/areas/1/name: area \"L1\" appears twice, expected unique area names");
  EXPECT_EQ(error([](J& j) { j["areas"][1]["radius_m"] = 0; }),
            "w.json:/areas/1/radius_m: expected a positive number, found 0");
  EXPECT_EQ(error([](J& j) {
              j["areas"][0]["centre"] = {1, 2, 3};
            }),
            "w.json:/areas/0/centre: expected an array of 2 elements, found 3");
  EXPECT_EQ(error([](J& j) { j["areas"][0]["height"] = 1; }),
            "w.json:/areas/0/height: unknown member \"height\", expected one of \"name\", "
            "\"shape\", \"centre\", \"radius_m\"");
  EXPECT_EQ(error([](J& j) { j["areas"][2] = "L3"; }),
            "w.json:/areas/2: expected an area object {\"name\", \"centre\", \"radius_m\"}");
}

// ---------------------------------------------------------------------------
// Area shapes and object variants (issue 21 item 8)

LocationArea Rectangle(std::string name, Eigen::Vector2d centre, Eigen::Vector2d size,
                       double angle_deg = 0) {
  LocationArea a{.name = std::move(name), .centre = centre, .shape = AreaShape::kRectangle};
  a.size_m = size;
  a.angle_deg = angle_deg;
  return a;
}

LocationArea Polygon(std::string name, std::vector<Eigen::Vector2d> vertices) {
  LocationArea a{.name = std::move(name), .shape = AreaShape::kPolygon};
  a.vertices = std::move(vertices);
  return a;
}

// An L: 0.4 x 0.1 along x, with a 0.1 x 0.2 arm up the left; the notch is
// [0.1, 0.4] x [0.1, 0.3].
std::vector<Eigen::Vector2d> LShape() {
  return {{0, 0}, {0.4, 0}, {0.4, 0.1}, {0.1, 0.1}, {0.1, 0.3}, {0, 0.3}};
}

TEST(AreaShapes, RectangleInsideEdgeOutside) {
  const LocationArea r = Rectangle("R", {0.5, 0.3}, {0.2, 0.1});
  EXPECT_TRUE(r.Contains({0.55, 0.32}));
  EXPECT_TRUE(r.Contains({0.6, 0.3}));    // on the edge: closed
  EXPECT_TRUE(r.Contains({0.6, 0.35}));   // the corner
  EXPECT_FALSE(r.Contains({0.61, 0.3}));  // 1 cm beyond the edge
  EXPECT_FALSE(r.Contains({0.5, 0.36}));
  EXPECT_NEAR(r.Distance({0.7, 0.3}), 0.1, 1e-12);
  EXPECT_NEAR(r.Distance({0.9, 0.75}), 0.5, 1e-12);  // 0.3 and 0.4 beyond the corner
  EXPECT_EQ(r.Distance({0.5, 0.3}), 0);
  EXPECT_DOUBLE_EQ(r.Surface(), 0.02);
  EXPECT_EQ(r.Centroid(), Eigen::Vector2d(0.5, 0.3));
  // Rotated by 90 degrees the long side runs along y.
  const LocationArea turned = Rectangle("T", {0.5, 0.3}, {0.2, 0.1}, 90);
  EXPECT_TRUE(turned.Contains({0.5, 0.39}));
  EXPECT_FALSE(turned.Contains({0.56, 0.3}));
  // A square turned 45 degrees: its corner lies sqrt(2) x 0.1 along x.
  const LocationArea diamond = Rectangle("D", {0, 0}, {0.2, 0.2}, 45);
  EXPECT_TRUE(diamond.Contains({0.14, 0}));
  EXPECT_FALSE(diamond.Contains({0.15, 0}));
  EXPECT_FALSE(diamond.Contains({0.09, 0.09}));  // outside the diamond's edge x + y = 0.1414
  EXPECT_NEAR(diamond.Distance({0.2, 0}), 0.2 - 0.1 * std::sqrt(2.0), 1e-12);
}

TEST(AreaShapes, PolygonInsideEdgeOutsideEitherOrientation) {
  std::vector<Eigen::Vector2d> v = LShape();
  for (int orientation = 0; orientation < 2; ++orientation) {
    SCOPED_TRACE(orientation == 0 ? "counterclockwise" : "clockwise");
    const LocationArea p = Polygon("P", v);
    EXPECT_TRUE(p.Contains({0.05, 0.2}));  // in the arm
    EXPECT_TRUE(p.Contains({0.3, 0.05}));  // in the base
    EXPECT_FALSE(p.Contains({0.3, 0.2}));  // in the notch (concave)
    EXPECT_TRUE(p.Contains({0.2, 0.1}));   // on the notch's edge
    EXPECT_TRUE(p.Contains({0.4, 0}));     // on a corner
    EXPECT_TRUE(p.Contains({0.05, 0.3}));  // on the top edge
    EXPECT_FALSE(p.Contains({0.05, 0.31}));
    EXPECT_FALSE(p.Contains({-0.01, 0.1}));
    EXPECT_NEAR(p.Distance({0.3, 0.2}), 0.1, 1e-12);   // to the notch's floor
    EXPECT_NEAR(p.Distance({0.7, -0.4}), 0.5, 1e-12);  // to the corner (0.4, 0)
    EXPECT_EQ(p.Distance({0.05, 0.05}), 0);
    EXPECT_NEAR(p.Surface(), 0.06, 1e-15);
    EXPECT_NEAR((p.Centroid() - Eigen::Vector2d(0.15, 0.1)).norm(), 0, 1e-12);
    std::reverse(v.begin(), v.end());
  }
}

TEST(Workbench, LocateShapesOverlapsAndTies) {
  Workbench w;
  // A table area covering the bench and a tray on it: the smaller wins.
  w.areas = {Rectangle("table", {0.6, 0.3}, {1.2, 0.6}),
             {.name = "tray", .centre = {0.3, 0.3}, .radius_m = 0.1},
             Polygon("corner", LShape())};
  EXPECT_EQ(w.Locate({0.3, 0.3, 0}), "tray");
  EXPECT_EQ(w.Locate({0.3, 0.39, 0}), "tray");  // the tray's surface 0.0314 < table's 0.72
  EXPECT_EQ(w.Locate({0.8, 0.3, 0}), "table");
  EXPECT_EQ(w.Locate({0.05, 0.2, 0}), "corner");  // 0.06 m^2 < 0.72 m^2
  EXPECT_EQ(w.Locate({0.3, 0.22, 0}), "tray");    // in the L's notch, in the tray
  EXPECT_EQ(w.Locate({1.3, 0.3, 0}), std::nullopt);
  // One square written as a rectangle and as a polygon: equal surfaces (up
  // to rounding) and centroids, so the first listed wins either way round.
  const LocationArea square = Rectangle("R", {0.5, 0.5}, {0.2, 0.2});
  const LocationArea same = Polygon("Q", {{0.4, 0.4}, {0.6, 0.4}, {0.6, 0.6}, {0.4, 0.6}});
  Workbench twins;
  twins.areas = {square, same};
  EXPECT_EQ(twins.Locate({0.45, 0.55, 0}), "R");
  twins.areas = {same, square};
  EXPECT_EQ(twins.Locate({0.45, 0.55, 0}), "Q");
  // Equal surfaces, different centroids: the nearest centroid (the disc-only rule).
  Workbench pair;
  pair.areas = {Rectangle("A", {0, 0}, {0.2, 0.2}), Rectangle("B", {0.15, 0}, {0.2, 0.2})};
  EXPECT_EQ(pair.Locate({0.07, 0, 0}), "A");
  EXPECT_EQ(pair.Locate({0.08, 0, 0}), "B");
}

TEST(Workbench, SnapTakesTheNearestAreaWithinTheDistance) {
  Workbench w;
  w.areas = {{.name = "L1", .centre = {0, 0}, .radius_m = 0.1},
             Rectangle("L2", {0.5, 0}, {0.2, 0.2})};
  EXPECT_EQ(w.Locate({0.13, 0, 0}), std::nullopt);  // no snapping by default
  w.snap_m = 0.05;
  EXPECT_EQ(w.Locate({0.13, 0, 0}), "L1");          // 0.03 from L1
  EXPECT_EQ(w.Locate({0.36, 0, 0}), "L2");          // 0.04 from L2's edge at x = 0.4
  EXPECT_EQ(w.Locate({0.25, 0, 0}), std::nullopt);  // 0.15 from both
  EXPECT_EQ(w.Locate({0.5, 0.14, 0}), "L2");
  EXPECT_EQ(w.Locate({0.5, 0.16, 0}), std::nullopt);
  EXPECT_EQ(w.Locate({0.05, 0, 0}), "L1");  // inside wins without snapping
  // Equally near (0.375 from both, exact in binary): the smaller surface,
  // though listed second.
  Workbench two;
  two.snap_m = 0.5;
  two.areas = {{.name = "Big", .centre = {1.5, 0}, .radius_m = 0.5},
               {.name = "Small", .centre = {0, 0}, .radius_m = 0.25}};
  EXPECT_EQ(two.Locate({0.625, 0, 0}), "Small");
}

TEST(Catalogue, LengthForTheRecordingsVariant) {
  ObjectSpec o = Bottle();
  EXPECT_EQ(o.LengthFor(""), 0.25);
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)o.LengthFor("big"); }),
            "object \"bottle\" has no variants, found variant \"big\" (recording.json metadata "
            "\"variant\"); expected none, or list the variants in object.json");
  o.variants = {{"big", 0.3}, {"small", 0.2}};
  EXPECT_EQ(o.LengthFor("big"), 0.3);
  EXPECT_EQ(o.LengthFor("small"), 0.2);
  EXPECT_EQ(o.LengthFor(""), 0.25);  // no variant named: the default length
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)o.LengthFor("huge"); }),
            "object \"bottle\" has no variant \"huge\" (recording.json metadata \"variant\"), "
            "expected one of \"big\", \"small\"");
}

TEST(Catalogue, ValidateRefusesBadShapesAndVariants) {
  auto bench_error = [](auto edit) {
    Workbench w = Bench();
    edit(w);
    return InvalidArgumentMessage([&] { Validate(Catalogue{.workbench = w, .objects = {}}); });
  };
  EXPECT_EQ(
      bench_error([](Workbench& w) {
        w.areas[0] = Rectangle("R", {0, 0}, {0.1, 0});
      }),
      "workbench: area \"R\": expected a finite size_m > 0 in both directions, found [0.1, 0]");
  EXPECT_EQ(bench_error([](Workbench& w) {
              w.areas[0] = Rectangle("R", {0, 0}, {0.1, 0.1}, NAN);
            }),
            "workbench: area \"R\": expected a finite angle_deg");
  EXPECT_EQ(bench_error([](Workbench& w) {
              w.areas[0] = Polygon("P", {{0, 0}, {1, 1}, {1, 0}, {0, 1}});
            }),
            "workbench: area \"P\": edges 1-2 and 3-4 cross or touch, expected a simple polygon "
            "(edges meet only at shared corners)");
  EXPECT_EQ(bench_error([](Workbench& w) { w.snap_m = -1; }),
            "workbench: expected a finite snap_m >= 0, found -1");
  ObjectSpec o = Bottle();
  o.variants = {{"big", 0.3}, {"big", 0.2}};
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)ToJson(o); }),
            "object \"bottle\": variant \"big\" appears twice, expected unique variant names");
  o.variants = {{"big", 0}};
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)ToJson(o); }),
            "object \"bottle\": variant \"big\": expected a finite length_m > 0, found 0");
  o.variants = {{"b ig", 0.3}};
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)ToJson(o); }),
            "object \"bottle\": expected a variant name of letters, digits and '_', found "
            "\"b ig\"");
}

TEST(CatalogueJson, DiscsAndObjectsWithoutVariantsAreWrittenAsBefore) {
  // The disc-only form, byte for byte: no "shape", no "snap_m", no "variants".
  Workbench w;
  w.areas = {{"L1", Eigen::Vector2d(0.2, 0.3), 0.12}};
  EXPECT_EQ(
      Dump(ToJson(w)),
      "{\n  \"format\": \"apprentice-pbd-workbench\",\n  \"version\": 1,\n  \"length_m\": "
      "1.2,\n  \"depth_m\": 0.6,\n  \"areas\": [\n    {\n      \"name\": \"L1\",\n      "
      "\"centre\": [\n        0.2,\n        0.3\n      ],\n      \"radius_m\": 0.12\n    }\n  "
      "]\n}\n");
  const std::string object = Dump(ToJson(Bottle()));
  EXPECT_EQ(object.find("variants"), std::string::npos);
  // An explicit "shape": "disc" reads as the plain disc.
  const Workbench explicit_disc = WorkbenchFromJson(
      R"({"format": "apprentice-pbd-workbench", "version": 1, "length_m": 1.2, "depth_m": 0.6,
          "areas": [{"name": "L1", "shape": "disc", "centre": [0.2, 0.3], "radius_m": 0.12}]})",
      "w.json");
  EXPECT_EQ(Dump(ToJson(explicit_disc)), Dump(ToJson(w)));
}

TEST(CatalogueJson, ShapesSnapAndVariantsRoundTrip) {
  Workbench w = Bench();
  w.snap_m = 0.03;
  w.areas.push_back(Rectangle("R", {0.6, 0.45}, {0.3, 0.1}, 12.5));
  w.areas.push_back(Polygon("P", LShape()));
  const std::string text = Dump(ToJson(w));
  const Workbench back = WorkbenchFromJson(text, "workbench.json");
  EXPECT_EQ(back.snap_m, 0.03);
  ASSERT_EQ(back.areas.size(), 5u);
  EXPECT_EQ(back.areas[3].shape, AreaShape::kRectangle);
  EXPECT_EQ(back.areas[3].centre, w.areas[3].centre);
  EXPECT_EQ(back.areas[3].size_m, w.areas[3].size_m);
  EXPECT_EQ(back.areas[3].angle_deg, 12.5);
  EXPECT_EQ(back.areas[4].shape, AreaShape::kPolygon);
  EXPECT_EQ(back.areas[4].vertices, w.areas[4].vertices);
  EXPECT_EQ(Dump(ToJson(back)), text);
  // angle_deg may be left out (0).
  nlohmann::ordered_json j = ToJson(w);
  j["areas"][3].erase("angle_deg");
  EXPECT_EQ(WorkbenchFromJson(j.dump(), "w.json").areas[3].angle_deg, 0);

  ObjectSpec o = Bottle();
  o.variants = {{"big", 0.3}, {"small", 0.2}};
  const std::string object = Dump(ToJson(o));
  const ObjectSpec read = ObjectFromJson(object, "object.json");
  ExpectSameObject(o, read);
  EXPECT_EQ(read.variants, o.variants);
  EXPECT_EQ(Dump(ToJson(read)), object);
  EXPECT_LT(object.find("\"length_m\": 0.25"), object.find("\"variants\""));
}

TEST(CatalogueJson, MalformedShapesAreLocated) {
  using J = nlohmann::ordered_json;
  auto error = [](auto edit) { return WorkbenchError(edit); };
  const J rect = {
      {"name", "R"}, {"shape", "rectangle"}, {"centre", {0.5, 0.3}}, {"size_m", {0.2, 0.1}}};
  auto polygon = [](J vertices) {
    return J{{"name", "P"}, {"shape", "polygon"}, {"vertices", std::move(vertices)}};
  };
  // The error for the first area replaced by a polygon of `vertices`.
  auto polygon_error = [&](J vertices) {
    return error([&](J& j) { j["areas"][0] = polygon(vertices); });
  };
  EXPECT_EQ(error([](J& j) { j["areas"][0]["shape"] = "hexagon"; }),
            "w.json:/areas/0/shape: expected a shape \"disc\", \"rectangle\" or \"polygon\", "
            "found \"hexagon\"");
  EXPECT_EQ(error([&](J& j) {
              j["areas"][0] = rect;
              j["areas"][0]["radius_m"] = 0.1;
            }),
            "w.json:/areas/0/radius_m: unknown member \"radius_m\", expected one of \"name\", "
            "\"shape\", \"centre\", \"size_m\", \"angle_deg\"");
  EXPECT_EQ(error([&](J& j) {
              j["areas"][0] = rect;
              j["areas"][0]["size_m"] = {0.2, 0};
            }),
            "w.json:/areas/0/size_m: expected side lengths > 0, found [0.2,0]");
  EXPECT_EQ(error([&](J& j) {
              j["areas"][0] = rect;
              j["areas"][0].erase("size_m");
            }),
            "w.json:/areas/0: missing member \"size_m\"");
  EXPECT_EQ(polygon_error({{0, 0}, {1, 0}}),
            "w.json:/areas/0/vertices: expected a polygon of 3 to 1024 vertices [x, y], found 2");
  EXPECT_EQ(error([&](J& j) {
              J many = J::array();
              for (int k = 0; k < 1025; ++k)
                many.push_back({std::cos(k * 0.006), std::sin(k * 0.006)});
              j["areas"][0] = polygon(many);
            }),
            "w.json:/areas/0/vertices: expected a polygon of 3 to 1024 vertices [x, y], found "
            "1025");
  EXPECT_EQ(polygon_error({{0, 0}, {1, 1}, {1, 0}, {0, 1}}),
            "w.json:/areas/0/vertices: edges 1-2 and 3-4 cross or touch, expected a simple "
            "polygon (edges meet only at shared corners)");
  // Two corners meeting at one point (a figure of eight through (1, 1)).
  EXPECT_EQ(polygon_error({{0, 0}, {2, 0}, {1, 1}, {2, 2}, {0, 2}, {1, 1}}),
            "w.json:/areas/0/vertices: edges 2-3 and 5-6 cross or touch, expected a simple "
            "polygon (edges meet only at shared corners)");
  EXPECT_EQ(polygon_error({{0, 0}, {0, 0}, {1, 0}, {0, 1}}),
            "w.json:/areas/0/vertices: vertex 2 repeats vertex 1, expected distinct neighbouring "
            "corners");
  EXPECT_EQ(polygon_error({{0, 0}, {1, 0}, {2, 0}}),
            "w.json:/areas/0/vertices: edges 2-3 and 3-1 overlap, expected a simple polygon "
            "(edges meet only at shared corners)");
  EXPECT_EQ(polygon_error({{0, 0}, {1, 0}, {0.5, 2e-7}}),
            "w.json:/areas/0/vertices: expected a polygon of surface >= 1e-06 m^2, found 1e-07 "
            "m^2");
  EXPECT_EQ(polygon_error({{0, 0}, {1, 0}, {1}}),
            "w.json:/areas/0/vertices/2: expected an array of 2 elements, found 1");
  EXPECT_EQ(error([&](J& j) {
              j["areas"][0] = polygon({{0, 0}, {1, 0}, {0, 1}});
              j["areas"][0]["centre"] = {0, 0};
            }),
            "w.json:/areas/0/centre: unknown member \"centre\", expected one of \"name\", "
            "\"shape\", \"vertices\"");
  EXPECT_EQ(error([](J& j) { j["snap_m"] = -0.01; }),
            "w.json:/snap_m: expected a distance snap_m >= 0, found -0.01");
}

TEST(CatalogueJson, MalformedVariantsAreLocated) {
  using J = nlohmann::ordered_json;
  const J two =
      J::array({{{"name", "big"}, {"length_m", 0.3}}, {{"name", "small"}, {"length_m", 0.2}}});
  EXPECT_EQ(ObjectError([](J& j) { j["variants"] = J::array(); }),
            "o.json:/variants: expected at least one variant {\"name\", \"length_m\"} (or no "
            "\"variants\")");
  EXPECT_EQ(ObjectError([](J& j) { j["variants"] = {"big"}; }),
            "o.json:/variants/0: expected a variant object {\"name\", \"length_m\"}");
  // The error with variant `i`'s member `key` set to `value` (null: erased).
  auto variant_error = [&](size_t i, const char* key, J value) {
    return ObjectError([&](J& j) {
      j["variants"] = two;
      if (value.is_null()) {
        j["variants"][i].erase(key);
      } else {
        j["variants"][i][key] = value;
      }
    });
  };
  EXPECT_EQ(variant_error(1, "colour", "red"),
            "o.json:/variants/1/colour: unknown member \"colour\", expected one of \"name\", "
            "\"length_m\"");
  EXPECT_EQ(variant_error(1, "name", "big"),
            "o.json:/variants/1/name: variant \"big\" appears twice, expected unique variant "
            "names");
  EXPECT_EQ(variant_error(0, "name", "b-ig"),
            "o.json:/variants/0/name: expected a variant name of letters, digits and '_', found "
            "\"b-ig\"");
  EXPECT_EQ(variant_error(0, "length_m", 0),
            "o.json:/variants/0/length_m: expected a positive number, found 0");
  EXPECT_EQ(variant_error(0, "length_m", nullptr),
            "o.json:/variants/0: missing member \"length_m\"");
}

// ---------------------------------------------------------------------------
// Process folder names

TEST(ProcessFolderName, FormatsAndParsesTheSeedExample) {
  const std::vector<ProcessStep> steps = {{"G", "L1"}, {"PW", "L3"}, {"P", "L2"}};
  EXPECT_EQ(ProcessFolderName(steps, "s2-007"), "G@L1-PW@L3-P@L2~s2-007");
  EXPECT_EQ(ParseProcessFolderName("G@L1-PW@L3-P@L2~s2-007"), steps);
  EXPECT_EQ(ParseProcessFolderName("G@L1-PW@L3-P@L2"), steps);  // suffix optional
}

TEST(ProcessFolderName, StepsWithoutLocationAndNoSuffix) {
  const std::vector<ProcessStep> steps = {{"G", ""}, {"SS", "L4"}, {"P", ""}};
  EXPECT_EQ(ProcessFolderName(steps, ""), "G-SS@L4-P");
  EXPECT_EQ(ParseProcessFolderName("G-SS@L4-P"), steps);
}

TEST(ProcessFolderName, RandomNamesRoundTrip) {
  // Property: ParseProcessFolderName(ProcessFolderName(x, s)) == x for random
  // steps over the whole token alphabet (seeded, so any failure reproduces).
  const std::string token_chars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_";
  const std::string suffix_chars = token_chars + "-";
  std::mt19937_64 rng(20240603);
  auto random_string = [&](const std::string& alphabet, int min_len) {
    const int len = min_len + static_cast<int>(rng() % 6);
    std::string s;
    for (int i = 0; i < len; ++i) s += alphabet[rng() % alphabet.size()];
    return s;
  };
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<ProcessStep> steps(1 + rng() % 5);
    for (auto& s : steps) {
      s.operation = random_string(token_chars, 1);
      s.location = rng() % 3 == 0 ? "" : random_string(token_chars, 1);
    }
    const std::string suffix = random_string(suffix_chars, 0);
    const std::string name = ProcessFolderName(steps, suffix);
    ASSERT_EQ(ParseProcessFolderName(name), steps) << name;
  }
}

TEST(ProcessFolderName, RefusesWhatWouldNotParseBack) {
  EXPECT_EQ(InvalidArgumentMessage([] { (void)ProcessFolderName({}, "a"); }),
            "process folder name: expected at least one step, found none");
  const std::vector<ProcessStep> dash = {{"G", "L1"}, {"P-W", "L2"}};
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)ProcessFolderName(dash, ""); }),
            "process folder name: step 2: expected an operation code of letters, digits and '_', "
            "found \"P-W\"");
  const std::vector<ProcessStep> at = {{"G", "L@1"}};
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)ProcessFolderName(at, ""); }),
            "process folder name: step 1: expected an area name of letters, digits and '_' (or "
            "\"\" for none), found \"L@1\"");
  const std::vector<ProcessStep> ok = {{"G", "L1"}};
  EXPECT_EQ(InvalidArgumentMessage([&] { (void)ProcessFolderName(ok, "s~1"); }),
            "process folder name: expected a suffix of letters, digits, '_' and '-', found "
            "\"s~1\"");
}

TEST(ProcessFolderName, MalformedNamesNameTheCharacter) {
  auto message = [](std::string_view name) {
    return InvalidArgumentMessage([&] { (void)ParseProcessFolderName(name); });
  };
  const std::string tail = " (names are OP@AREA-OP@AREA…~SUFFIX, e.g. G@L1-PW@L3-P@L2~s2-007)";
  EXPECT_EQ(message(""),
            "process folder name \"\": expected an operation code (letters, digits, "
            "'_') at character 1, found the end of the name" +
                tail);
  EXPECT_EQ(message("G@@L1"),
            "process folder name \"G@@L1\": expected an area name (letters, "
            "digits, '_') after '@' at character 3, found \"@\"" +
                tail);
  EXPECT_EQ(message("G@L1-"),
            "process folder name \"G@L1-\": expected an operation code "
            "(letters, digits, '_') at character 6, found the end of the name" +
                tail);
  EXPECT_EQ(message("G@L1--P"),
            "process folder name \"G@L1--P\": expected an operation code "
            "(letters, digits, '_') at character 6, found \"-\"" +
                tail);
  EXPECT_EQ(message("G@L1 P"),
            "process folder name \"G@L1 P\": expected '-', '@', '~' or the "
            "end of the name at character 5, found \" \"" +
                tail);
  EXPECT_EQ(message("G~"),
            "process folder name \"G~\": expected a suffix (letters, digits, '_', "
            "'-') after '~' at character 3, found the end of the name" +
                tail);
  EXPECT_EQ(message("G~s1~2"),
            "process folder name \"G~s1~2\": expected a suffix character "
            "(letters, digits, '_', '-') at character 5, found \"~\"" +
                tail);
  // Characters, not bytes: "e" is two bytes but one character.
  EXPECT_EQ(message("Gé@L1"),
            "process folder name \"Gé@L1\": expected '-', '@', '~' or the end "
            "of the name at character 2, found \"é\"" +
                tail);
  EXPECT_EQ(message("é-G"),
            "process folder name \"é-G\": expected an operation code (letters, "
            "digits, '_') at character 1, found \"é\"" +
                tail);
  EXPECT_EQ(message("G@L1-é"),
            "process folder name \"G@L1-é\": expected an operation code "
            "(letters, digits, '_') at character 6, found \"é\"" +
                tail);
}

}  // namespace
}  // namespace apprentice::pbd
