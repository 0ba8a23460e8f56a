// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/archive.h"
#include "test_util.h"

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"

// Described test types, in their own namespace as a library's would be: the
// archive finds Describe by argument-dependent lookup.
namespace archive_test {

struct Span {
  double min = 0, max = 0;
};
struct Steps {
  int min = 0, max = 0;
};
enum class Mode { kFast, kSlow, kExact };

struct Leaf {
  std::string name = "leaf";
  double weight = 0.5;
};

struct Record {
  double rate = 100;
  int count = 3;
  Span span{0.5, 1.5};
  Steps steps{1, 2};
  std::array<double, 3> axis{0, 0, 1};
  std::string colour = "red";
  Leaf leaf;
  std::vector<Leaf> leaves{Leaf{"a", 0.25}, Leaf{"b", 0.75}};
};

constexpr apprentice::io::Limits kPositive{.lo = 0, .text = "a number > 0"};
constexpr apprentice::io::Limits kUnit{
    .lo = 0, .hi = 1, .lo_open = false, .hi_open = false, .text = "a number in [0, 1]"};

template <class A>
void Describe(A& a, Leaf& x) {
  a.Text("name", x.name, {});
  a.Number("weight", x.weight, kUnit);
}

template <class A>
void Describe(A& a, Record& x) {
  a.Number("rate", x.rate, kPositive);
  a.Count("count", x.count, 1, 10);
  a.Range("span", x.span, kPositive);
  a.Counts("steps", x.steps, 0, 5);
  a.Array("axis", x.axis, apprentice::io::Limits{});
  a.Text("colour", x.colour, {"red", "green"});
  a.Object("leaf", x.leaf);
  a.List("leaves", x.leaves);
}

// A model-like type: Eigen members sized by the members read before them, a
// choice, a flag and a validation hook.
struct Model {
  Mode mode = Mode::kFast;
  Eigen::VectorXd offset;
  Eigen::VectorXd scale;
  Eigen::MatrixXd weights;
  Eigen::MatrixXd extra = Eigen::MatrixXd::Zero(1, 1);
  bool frozen = false;
};

template <class A>
void Describe(A& a, Model& m) {
  a.Choice("mode", m.mode, {{"fast", Mode::kFast}, {"slow", Mode::kSlow}, {"exact", Mode::kExact}});
  a.Vector("offset", m.offset, {.what = "offset"});
  a.Vector("scale", m.scale, {.what = "scale", .size = m.offset.size(), .positive = true});
  a.Matrix("weights", m.weights, {.what = "weights", .rows = 2, .cols = m.offset.size()});
  a.Matrix("extra", m.extra,
           {.what = "extra", .cols = 1, .min_rows = 1, .max_rows = 2, .row_text = "extras"});
  a.Flag("frozen", m.frozen);
  a.Check([&]() -> std::optional<apprentice::io::FieldProblem> {
    for (Eigen::Index i = 0; i < m.weights.rows(); ++i) {
      if (m.weights.row(i).sum() > 1) {
        return apprentice::io::FieldProblem{"weights", i, "expected a row sum of at most 1"};
      }
    }
    return std::nullopt;
  });
}

// A tagged union of two shapes, lists of matrices, optional members and names:
// the member kinds of the "hmm" model file, on a type of the test's own.
struct Circle {
  Eigen::MatrixXd radii;  // 1 x k, positive
};
struct Polygons {
  std::vector<Eigen::MatrixXd> corners;               // per polygon: its own count x 2
  std::vector<std::vector<Eigen::MatrixXd>> spreads;  // n lists of 2 covariances 2 x 2
};
using Shape = std::variant<Circle, Polygons>;
constexpr std::array<std::string_view, 2> kShapeNames = {"circle", "polygons"};

struct Drawing {
  Eigen::VectorXd mix;                  // a probability vector
  std::optional<Eigen::VectorXd> fade;  // optional, entries in [0, 1]
  Shape shape;
  std::vector<std::string> labels;  // optional, unique
};

template <class A>
void Describe(A& a, Circle& c, int) {
  int k = static_cast<int>(c.radii.cols());
  a.Count("k", k, 1, 10);
  a.Matrix("radii", c.radii, {.what = "radii", .rows = 1, .cols = k, .positive = true});
}

template <class A>
void Describe(A& a, Polygons& p, int n) {
  std::vector<int> sides;
  for (const auto& c : p.corners) sides.push_back(static_cast<int>(c.rows()));
  a.Integers("sides", sides, static_cast<size_t>(n), 3, 8);
  // Transposed here: sides x 2 per polygon, as columns-per-element of a 2-row list.
  std::vector<Eigen::MatrixXd> t;
  for (const auto& c : p.corners) t.push_back(c.transpose());
  a.Matrices("corners", t, static_cast<size_t>(n), {.what = "corners", .rows = 2}, sides);
  p.corners.clear();
  for (const auto& c : t) p.corners.push_back(c.transpose());
  a.MatrixLists("spreads", p.spreads, static_cast<size_t>(n), 2,
                {.what = "spreads", .rows = 2, .cols = 2, .symmetry_tolerance = 1e-9});
}

template <class A>
void Describe(A& a, Shape& s, int n) {
  a.Variant("type", s, {.names = kShapeNames, .what = "shape type"},
            [n](auto& archive, auto& alternative) { Describe(archive, alternative, n); });
}

template <class A>
void Describe(A& a, Drawing& d) {
  int n = static_cast<int>(d.mix.size());
  a.Count("n", n, 1, 4);
  // A faded drawing's mix need not sum to 1 (Present tells before "fade" is read).
  const bool faded = a.Present("fade", d.fade.has_value());
  a.Vector("mix", d.mix,
           {.what = "mix", .size = n, .probability = faded, .sum_tolerance = faded ? 0.0 : 1e-9});
  a.OptionalVector("fade", d.fade, {.what = "fade", .size = n, .probability = true});
  a.Object("shape", d.shape, n);
  a.Names("labels", d.labels, static_cast<size_t>(n), "state name");
}

}  // namespace archive_test

namespace apprentice::io {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;
using archive_test::Leaf;
using archive_test::Mode;
using archive_test::Model;
using archive_test::Record;

Record ReadRecord(const std::string& text, Presence presence = Presence::kOptional) {
  const JsonDocument doc = ParseJson(text, "r.json");
  Record r;
  JsonReader reader(doc.root(), presence);
  Describe(reader, r);
  reader.Finish();
  return r;
}

std::string RecordError(const std::string& text, Presence presence = Presence::kOptional) {
  return MessageOf<InputError>([&] { ReadRecord(text, presence); });
}

Model GoodModel() {
  Model m;
  m.mode = Mode::kExact;
  m.offset.resize(2);
  m.offset << 0.5, -1.0 / 3.0;
  m.scale.resize(2);
  m.scale << 2.0, 1e-300;
  m.weights.resize(2, 2);
  m.weights << 0.25, 0.5, -0.0, 1.0;
  m.frozen = true;
  return m;
}

std::string ModelError(const std::string& text) {
  return MessageOf<InputError>([&] { ReadDescribed<Model>(ParseJson(text, "m.json").root()); });
}

TEST(ArchiveTest, WritesTheMembersInTheirDescribedOrder) {
  const Json j = WriteDescribed(Record{});
  EXPECT_EQ(j.dump(),
            R"({"rate":100.0,"count":3,"span":[0.5,1.5],"steps":[1,2],"axis":[0.0,0.0,1.0],)"
            R"("colour":"red","leaf":{"name":"leaf","weight":0.5},"leaves":[{"name":"a",)"
            R"("weight":0.25},{"name":"b","weight":0.75}]})");
  EXPECT_EQ(WriteDescribed(GoodModel()).dump(),
            R"({"mode":"exact","offset":[0.5,-0.3333333333333333],"scale":[2.0,1e-300],)"
            R"("weights":[[0.25,0.5],[-0.0,1.0]],"extra":[[0.0]],"frozen":true})");
}

TEST(ArchiveTest, RoundTripIsExact) {
  Record r;
  r.rate = 1.0 / 7.0;
  r.count = 10;
  r.span = {0.1, 0.1};
  r.steps = {0, 5};
  r.axis = {-0.0, 1e-310, 3.5};
  r.colour = "green";
  r.leaf = {"x y", 1.0};
  r.leaves = {{"only", 0.0}};
  const Record back = ReadRecord(DumpJson(WriteDescribed(r)));
  EXPECT_EQ(WriteDescribed(back), WriteDescribed(r));
  EXPECT_EQ(back.rate, r.rate);
  EXPECT_EQ(back.leaves.size(), 1u);

  const Model m = GoodModel();
  const std::string text = DumpJson(WriteDescribed(m));
  const Model q = ReadDescribed<Model>(ParseJson(text, "m.json").root());
  EXPECT_EQ(q.mode, Mode::kExact);
  EXPECT_EQ(q.offset, m.offset);
  EXPECT_EQ(q.scale, m.scale);
  EXPECT_EQ(q.weights, m.weights);
  EXPECT_TRUE(q.frozen);
  EXPECT_EQ(DumpJson(WriteDescribed(q)), text);
}

TEST(ArchiveTest, OptionalMembersKeepTheirValues) {
  const Record r = ReadRecord(R"({"count": 7, "leaf": {"weight": 1}})");
  EXPECT_EQ(r.count, 7);
  EXPECT_EQ(r.rate, 100);
  EXPECT_EQ(r.leaf.name, "leaf");
  EXPECT_EQ(r.leaf.weight, 1.0);
  EXPECT_EQ(r.leaves.size(), 2u);
}

TEST(ArchiveTest, ReaderErrorsNameThePointer) {
  EXPECT_EQ(RecordError(R"({"rate": 0})"), "r.json:/rate: expected a number > 0, found 0");
  EXPECT_EQ(RecordError(R"({"rate": "1"})"),
            "r.json:/rate: expected a number, found the string \"1\"");
  EXPECT_THAT(RecordError(R"({"count": 11})"), ::testing::StartsWith("r.json:/count: "));
  EXPECT_EQ(RecordError(R"({"span": [1]})"),
            "r.json:/span: expected [min, max] (two numbers), found \"[1]\"");
  EXPECT_EQ(RecordError(R"({"span": [2, 1]})"),
            "r.json:/span: expected [min, max] with min <= max, found \"[2,1]\"");
  EXPECT_EQ(RecordError(R"({"span": [1, -1]})"), "r.json:/span/1: expected a number > 0, found -1");
  EXPECT_EQ(RecordError(R"({"steps": 3})"),
            "r.json:/steps: expected [min, max] (two integers), found \"3\"");
  EXPECT_EQ(RecordError(R"({"steps": [3, 2]})"),
            "r.json:/steps: expected [min, max] with min <= max, found \"[3,2]\"");
  EXPECT_THAT(RecordError(R"({"steps": [0, 6]})"), ::testing::StartsWith("r.json:/steps/1: "));
  EXPECT_EQ(RecordError(R"({"axis": [0, 1]})"),
            "r.json:/axis: expected an array of 3 numbers, found 2 elements");
  EXPECT_EQ(RecordError(R"({"axis": [0, 1, null]})"),
            "r.json:/axis/2: expected a number, found null");
  EXPECT_EQ(RecordError(R"({"colour": "blue"})"),
            "r.json:/colour: expected one of \"red\", \"green\", found \"blue\"");
  EXPECT_EQ(RecordError(R"({"colour": ""})"),
            "r.json:/colour: expected a non-empty string, found \"\"");
  EXPECT_EQ(RecordError(R"({"leaf": []})"), "r.json:/leaf: expected an object");
  EXPECT_EQ(RecordError(R"({"leaf": {"weight": 2}})"),
            "r.json:/leaf/weight: expected a number in [0, 1], found 2");
  EXPECT_EQ(RecordError(R"({"leaves": []})"),
            "r.json:/leaves: expected at least one element, found an empty array");
  EXPECT_EQ(RecordError(R"({"leaves": [{"name": "a", "weight": 0}, {"name": "b"}]})"),
            "r.json:/leaves/1: missing member \"weight\", expected every member of the element");
  EXPECT_EQ(RecordError(R"({"leaf": {"wieght": 1}})"),
            "r.json:/leaf/wieght: unknown member \"wieght\", expected one of \"name\", \"weight\"");
  EXPECT_EQ(RecordError(R"({"extra": 1})"),
            "r.json:/extra: unknown member \"extra\", expected one of \"rate\", \"count\", "
            "\"span\", \"steps\", \"axis\", \"colour\", \"leaf\", \"leaves\"");
  EXPECT_EQ(RecordError(R"([])"), "r.json:/: expected an object");
  EXPECT_EQ(RecordError(R"({})", Presence::kComplete),
            "r.json:/: missing member \"rate\", expected every member of the element");
  EXPECT_EQ(RecordError(R"({})", Presence::kRequired), "r.json:/: missing member \"rate\"");
}

TEST(ArchiveTest, KnownMembersAreNotUnknown) {
  const JsonDocument doc = ParseJson(R"({"format": "x", "rate": 5})", "r.json");
  Record r;
  JsonReader reader(doc.root(), Presence::kOptional);
  reader.Known("format");
  Describe(reader, r);
  reader.Finish();
  EXPECT_EQ(r.rate, 5);
}

TEST(ArchiveTest, ReadDescribedErrorsNameThePointer) {
  const std::string good =
      R"({"mode": "fast", "offset": [1, 2], "scale": [1, 1], "weights": [[0, 1], [0.5, 0.5]], "extra": [[1]], "frozen": false})";
  EXPECT_NO_THROW(ReadDescribed<Model>(ParseJson(good, "m.json").root()));
  // Unknown members first, before any value is read (as JsonValue::CheckKeys).
  EXPECT_EQ(ModelError(R"({"mode": 1, "x": 2})"),
            "m.json:/x: unknown member \"x\", expected one of \"mode\", \"offset\", \"scale\", "
            "\"weights\", \"extra\", \"frozen\"");
  EXPECT_EQ(ModelError(R"([1])"), "m.json:/: expected an object, found an array");
  EXPECT_EQ(ModelError(R"({"mode": "quick"})"),
            "m.json:/mode: expected \"fast\", \"slow\" or \"exact\", found \"quick\"");
  EXPECT_EQ(ModelError(R"({"mode": "slow"})"), "m.json:/: missing member \"offset\"");
  EXPECT_EQ(ModelError(R"({"mode": "slow", "offset": [1, "a"]})"),
            "m.json:/offset/1: expected a number, found the string \"a\"");
  EXPECT_EQ(ModelError(R"({"mode": "slow", "offset": [1, 2], "scale": [1]})"),
            "m.json:/scale: expected an array of 2 elements, found 1");
  EXPECT_EQ(ModelError(R"({"mode": "slow", "offset": [1, 2], "scale": [1, 0]})"),
            "m.json:/scale/1: expected a positive number, found 0");
  EXPECT_EQ(
      ModelError(R"({"mode": "slow", "offset": [1, 2], "scale": [1, 1], "weights": [[0, 1]]})"),
      "m.json:/weights: expected an array of 2 elements, found 1");
  EXPECT_EQ(ModelError(
                R"({"mode": "slow", "offset": [1, 2], "scale": [1, 1], "weights": [[0, 1], [1]]})"),
            "m.json:/weights/1: expected an array of 2 elements, found 1");
  EXPECT_EQ(
      ModelError(
          R"({"mode": "slow", "offset": [1, 2], "scale": [1, 1], "weights": [[0, 1], [0, 0]], "extra": [[1]], "frozen": 0})"),
      "m.json:/frozen: expected true or false, found the number 0");
  EXPECT_EQ(
      ModelError(
          R"({"mode": "slow", "offset": [1], "scale": [1], "weights": [[0], [1]], "extra": []})"),
      "m.json:/extra: expected 1 to 2 extras (rows), found 0");
  EXPECT_EQ(
      ModelError(
          R"({"mode": "slow", "offset": [1], "scale": [1], "weights": [[0], [1]], "extra": [[1], [2], [3]]})"),
      "m.json:/extra: expected 1 to 2 extras (rows), found 3");
  EXPECT_EQ(
      ModelError(
          R"({"mode": "slow", "offset": [1], "scale": [1], "weights": [[0], [1]], "extra": [[1, 2]]})"),
      "m.json:/extra/0: expected an array of 1 elements, found 2");
  // The validation hook, at its member and element.
  EXPECT_EQ(
      ModelError(
          R"({"mode": "slow", "offset": [1, 2], "scale": [1, 1], "weights": [[0, 1], [1, 1]], "extra": [[1]], "frozen": true})"),
      "m.json:/weights/1: expected a row sum of at most 1");
}

TEST(ArchiveTest, CheckMembersAcceptsDescribedMembersOnly) {
  const JsonDocument doc = ParseJson(R"({"a": 1, "b": 2})", "c.json");
  EXPECT_NO_THROW(CheckMembers(doc.root(), {"a", "b", "c"}));
  EXPECT_EQ(MessageOf<InputError>([&] { CheckMembers(doc.root(), {"a"}); }),
            "c.json:/b: unknown member \"b\", expected one of \"a\"");
}

TEST(ArchiveTest, FieldCheckerNamesTheDottedPath) {
  const auto check = [](Record r) {
    FieldChecker checker("");
    Describe(checker, r);
  };
  EXPECT_NO_THROW(check(Record{}));
  Record r;
  r.rate = -1;
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }), "rate: expected a number > 0, found -1");
  r = Record{};
  r.count = 0;
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "count: expected an integer in [1, 10], found 0");
  r = Record{};
  r.span = {2, 1};
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "span: expected [min, max] of a number > 0 with min <= max, found [2, 1]");
  r = Record{};
  r.steps = {0, 6};
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "steps: expected [min, max] of integers in [0, 5] with min <= max, found [0, 6]");
  r = Record{};
  r.axis[1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "axis.1: expected a finite number, found inf");
  r = Record{};
  r.colour = "blue";
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "colour: expected one of \"red\", \"green\", found \"blue\"");
  r = Record{};
  r.colour = "";
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "colour: expected a non-empty string, found \"\"");
  r = Record{};
  r.leaf.weight = 2;
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "leaf.weight: expected a number in [0, 1], found 2");
  r = Record{};
  r.leaves[1].name = "";
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "leaves.1.name: expected a non-empty string, found \"\"");
  r = Record{};
  r.leaves.clear();
  EXPECT_EQ(InvalidArgumentMessage([&] { check(r); }),
            "leaves: expected at least one element, found none");
}

}  // namespace
}  // namespace apprentice::io

namespace apprentice::io {
namespace {

using archive_test::Drawing;

Drawing ReadDrawing(const std::string& text) {
  const JsonDocument doc = ParseJson(text, "d.json");
  Drawing d;
  JsonReader reader(doc.root(), Presence::kRequired);
  Describe(reader, d);
  reader.Finish();
  return d;
}

std::string DrawingError(const std::string& text) {
  return MessageOf<InputError>([&] { ReadDrawing(text); });
}

const char* kPolygons =
    R"({"n": 2, "mix": [0.25, 0.75], "fade": [0, 1], "shape": {"type": "polygons",
        "sides": [3, 4], "corners": [[[0, 1, 2], [0, 0, 1]], [[0, 1, 1, 0], [0, 0, 1, 1]]],
        "spreads": [[[[1, 0], [0, 1]], [[2, 1], [1, 2]]], [[[1, 0], [0, 1]], [[1, 0], [0, 3]]]]},
        "labels": ["a", "b"]})";

TEST(ArchiveVariantTest, RoundTripOfEveryMemberKind) {
  const Drawing d = ReadDrawing(kPolygons);
  ASSERT_TRUE(d.fade.has_value());
  const auto& p = std::get<archive_test::Polygons>(d.shape);
  EXPECT_EQ(p.corners[1].rows(), 4);
  EXPECT_EQ(p.corners[1](2, 1), 1.0);
  EXPECT_EQ(p.spreads[1][1](1, 1), 3.0);
  Drawing copy = d;
  Json j = Json::object();
  JsonWriter w(&j);
  Describe(w, copy);
  // Equal as JSON values (the file's integers are written back as doubles).
  EXPECT_EQ(j, ParseJson(kPolygons, "d.json").root().raw());
  // Optional members absent (and names empty) are not written.
  Drawing plain = ReadDrawing(
      R"({"n": 1, "mix": [1], "shape": {"type": "circle", "k": 2, "radii": [[1, 2]]}})");
  EXPECT_FALSE(plain.fade.has_value());
  EXPECT_TRUE(plain.labels.empty());
  Json k = Json::object();
  JsonWriter wk(&k);
  Describe(wk, plain);
  EXPECT_EQ(k.dump(), R"({"n":1,"mix":[1.0],"shape":{"type":"circle","k":2,"radii":[[1.0,2.0]]}})");
}

TEST(ArchiveVariantTest, ErrorsNameThePointer) {
  const std::string circle =
      R"({"n": 1, "mix": [1], "shape": {"type": "circle", "k": 1, "radii": [[1]]}})";
  EXPECT_NO_THROW(ReadDrawing(circle));
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = circle;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  auto with = [&](const std::string& from, const std::string& to) {
    return DrawingError(replaced(from, to));
  };

  EXPECT_EQ(with(R"("circle")", R"("square")"),
            "d.json:/shape/type: shape type \"square\", expected \"circle\" or \"polygons\"");
  // Members of another alternative are refused before any is read.
  EXPECT_EQ(with(R"("k": 1)", R"("k": 0, "sides": [3])"),
            "d.json:/shape/sides: unknown member \"sides\", expected one of \"type\", \"k\", "
            "\"radii\"");
  EXPECT_EQ(with(R"([[1]])", R"([[0]])"),
            "d.json:/shape/radii/0/0: expected a positive number, found 0");
  EXPECT_EQ(with(R"("mix": [1])", R"("mix": [0.5])"),
            "d.json:/mix: probabilities sum to 0.5, expected 1 (within 1e-09)");
  EXPECT_EQ(with(R"("mix": [1])", R"("mix": [1], "fade": [2])"),
            "d.json:/fade/0: probability 2, expected a value in [0, 1]");
  EXPECT_NO_THROW(ReadDrawing(replaced(R"("mix": [1])", R"("mix": [0.5], "fade": [1])")));
  EXPECT_EQ(with(R"("mix": [1])", R"("mix": [1.5], "fade": [1])"),
            "d.json:/mix/0: probability 1.5, expected a value in [0, 1]");
  EXPECT_EQ(with(R"("mix": [1])", R"("mix": [1], "labels": [""])"),
            "d.json:/labels/0: expected a non-empty string, found \"\"");
  std::string twice = kPolygons;
  twice.replace(twice.find(R"(["a", "b"])"), 10, R"(["a", "a"])");
  EXPECT_EQ(DrawingError(twice),
            "d.json:/labels/1: state name \"a\" appears twice, expected unique names");
  std::string asym = kPolygons;
  asym.replace(asym.find("[[2, 1], [1, 2]]"), 16, "[[2, 1], [0, 2]]");
  EXPECT_THAT(DrawingError(asym), ::testing::StartsWith("d.json:/shape/spreads/0/1/1/0: "));
  std::string few = kPolygons;
  few.replace(few.find("[0, 1, 1, 0]"), 12, "[0, 1, 1]");
  EXPECT_THAT(DrawingError(few), ::testing::StartsWith("d.json:/shape/corners/1/0: "));
}

}  // namespace
}  // namespace apprentice::io
