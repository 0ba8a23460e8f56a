// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/dataset.h"
#include "test_util.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <random>
#include <set>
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

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<Channel> GloveChannels() { return {{"bend", "deg"}, {"press", "N"}}; }

StreamDefinition GloveDefinition() { return {"glove", GloveChannels(), 10.0}; }

// A 10 Hz glove stream of `frames` zero frames.
TimeSeries Glove(int64_t frames) {
  return TimeSeries::WithRate(FrameMatrix::Zero(frames, 2), GloveChannels(), 10.0);
}

// A demonstration with one glove stream of `frames` frames.
Demonstration Demo(std::string id, std::string subject = "",
                   std::optional<int32_t> trial = std::nullopt,
                   std::map<std::string, std::string> metadata = {}, int64_t frames = 4) {
  Demonstration d;
  d.id = std::move(id);
  d.subject = std::move(subject);
  d.trial = trial;
  d.metadata = std::move(metadata);
  d.streams.emplace_back("glove", Glove(frames));
  return d;
}

std::map<std::string, LabelVocabulary> PrimitiveVocabulary() {
  return {{"primitive", LabelVocabulary({"grasp", "pour"})}};
}

// Five demonstrations over three subjects, two trials and two operations:
//   0 a  subject B  trial 1  pour   primitive {0, 0, 1, 1}
//   1 b  subject A  trial 2  stir   primitive {0, 0, 0, 0}
//   2 c  subject C  trial 1  pour   no primitive labels
//   3 d  subject A  trial 2  pour   primitive {-1, -1, -1, -1}
//   4 e  subject B  trial 1  stir   primitive {1, -1, -1, -1}
Dataset FiveDemonstrations() {
  std::vector<Demonstration> ds;
  ds.push_back(Demo("a", "B", 1, {{"operation", "pour"}, {"object", "cup"}}));
  ds.back().labels["primitive"] = LabelTrack(std::vector<int32_t>{0, 0, 1, 1});
  ds.push_back(Demo("b", "A", 2, {{"operation", "stir"}, {"object", "cup"}}));
  ds.back().labels["primitive"] = LabelTrack(std::vector<int32_t>{0, 0, 0, 0});
  ds.push_back(Demo("c", "C", 1, {{"operation", "pour"}, {"object", "jug"}}));
  ds.push_back(Demo("d", "A", 2, {{"operation", "pour"}}));
  ds.back().labels["primitive"] = LabelTrack(4);
  ds.push_back(Demo("e", "B", 1, {{"operation", "stir"}, {"object", "jug"}}));
  ds.back().labels["primitive"] = LabelTrack(std::vector<int32_t>{1, -1, -1, -1});
  return Dataset("five", {GloveDefinition()}, PrimitiveVocabulary(), std::move(ds));
}

// ---------------------------------------------------------------------------
// Construction.

TEST(DatasetTest, KeepsItsParts) {
  Dataset d = FiveDemonstrations();
  EXPECT_EQ(d.name(), "five");
  ASSERT_EQ(d.size(), 5u);
  EXPECT_EQ(d[2].id, "c");
  EXPECT_EQ(d.demonstrations().size(), 5u);
  EXPECT_EQ(d.streams(), std::vector<StreamDefinition>{GloveDefinition()});
  EXPECT_EQ(d.vocabulary("primitive"), LabelVocabulary({"grasp", "pour"}));
  EXPECT_EQ(d.vocabularies().size(), 1u);
  EXPECT_EQ(d.Find("d"), 3u);
  EXPECT_EQ(d.Find("z"), std::nullopt);
  EXPECT_EQ(d.subjects(), (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_THAT(InvalidArgumentMessage([&] { d.vocabulary("gesture"); }),
              HasSubstr("no label level \"gesture\", expected one of: primitive"));
  EXPECT_THAT(InvalidArgumentMessage([] { Dataset().vocabulary("gesture"); }),
              HasSubstr("expected one of: (none)"));
}

TEST(DatasetTest, SubjectsSkipTheUnknownSubject) {
  std::vector<Demonstration> ds = {Demo("a", "Z"), Demo("b", ""), Demo("c", "Z"), Demo("d", "M")};
  Dataset d("d", {GloveDefinition()}, {}, std::move(ds));
  EXPECT_EQ(d.subjects(), (std::vector<std::string>{"M", "Z"}));
}

TEST(DatasetConstructorTest, RejectsDuplicateAndEmptyIds) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                Dataset("d", {GloveDefinition()}, {}, {Demo("a"), Demo("b"), Demo("a")});
              }),
              HasSubstr("demonstration id \"a\" appears twice"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                Dataset("d", {GloveDefinition()}, {}, {Demo("a"), Demo("")});
              }),
              HasSubstr("demonstration 1 has an empty id"));
}

TEST(DatasetConstructorTest, RejectsBadStreamDefinitions) {
  EXPECT_THAT(InvalidArgumentMessage([] {
                Dataset("d", {GloveDefinition(), GloveDefinition()}, {}, {});
              }),
              HasSubstr("stream \"glove\" is defined twice"));
  EXPECT_THAT(InvalidArgumentMessage([] {
                Dataset("d", {{"", GloveChannels(), 10.0}}, {}, {});
              }),
              HasSubstr("a stream has an empty name"));
}

TEST(DatasetConstructorTest, RejectsWrongStreamCount) {
  Demonstration two = Demo("a");
  two.streams.emplace_back("imu", Glove(4));
  EXPECT_THAT(InvalidArgumentMessage([&] { Dataset("d", {GloveDefinition()}, {}, {two}); }),
              HasSubstr("demonstration \"a\" has 2 streams, expected 1"));
  Demonstration none = Demo("b");
  none.streams.clear();
  EXPECT_THAT(InvalidArgumentMessage([&] { Dataset("d", {GloveDefinition()}, {}, {none}); }),
              HasSubstr("demonstration \"b\" has 0 streams, expected 1"));
}

TEST(DatasetConstructorTest, RejectsWrongStreamName) {
  Demonstration d = Demo("a");
  d.streams[0].first = "imu";
  EXPECT_THAT(InvalidArgumentMessage([&] { Dataset("d", {GloveDefinition()}, {}, {d}); }),
              HasSubstr("demonstration \"a\" stream 0 is \"imu\", expected \"glove\""));
}

TEST(DatasetConstructorTest, RejectsOtherChannels) {
  Demonstration d = Demo("a");
  // Same names, another unit: still not the declared channels.
  d.streams[0].second =
      TimeSeries::WithRate(FrameMatrix::Zero(4, 2), {{"bend", "rad"}, {"press", "N"}}, 10.0);
  EXPECT_THAT(
      InvalidArgumentMessage([&] { Dataset("d", {GloveDefinition()}, {}, {d}); }),
      HasSubstr("demonstration \"a\" stream \"glove\" has channels other than the declared ones"));
  d.streams[0].second = TimeSeries::WithRate(FrameMatrix::Zero(4, 1), {{"bend", "deg"}}, 10.0);
  EXPECT_THAT(InvalidArgumentMessage([&] { Dataset("d", {GloveDefinition()}, {}, {d}); }),
              HasSubstr("has channels other than the declared ones"));
}

TEST(DatasetConstructorTest, RejectsLabelLevelWithoutVocabulary) {
  Demonstration d = Demo("a");
  d.labels["gesture"] = LabelTrack(4);
  EXPECT_THAT(
      InvalidArgumentMessage(
          [&] { Dataset("d", {GloveDefinition()}, PrimitiveVocabulary(), {d}); }),
      HasSubstr("demonstration \"a\" has labels at level \"gesture\", which has no vocabulary"));
}

TEST(DatasetConstructorTest, RejectsTrackLengthOtherThanThePrimaryStream) {
  Demonstration d = Demo("a");  // 4 frames
  d.labels["primitive"] = LabelTrack(std::vector<int32_t>{0, 1, 0});
  EXPECT_THAT(
      InvalidArgumentMessage(
          [&] { Dataset("d", {GloveDefinition()}, PrimitiveVocabulary(), {d}); }),
      HasSubstr(
          "demonstration \"a\" level \"primitive\" labels 3 frames, expected 4 (primary stream)"));
}

TEST(DatasetConstructorTest, RejectsLabelIdsOutsideTheVocabulary) {
  Demonstration d = Demo("a");
  d.labels["primitive"] = LabelTrack(std::vector<int32_t>{0, 1, 2, -1});  // vocabulary has 2 labels
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { Dataset("d", {GloveDefinition()}, PrimitiveVocabulary(), {d}); }),
              HasSubstr("frame 2 has label id 2, expected < 2 (vocabulary size)"));
}

// ---------------------------------------------------------------------------
// Filter and Subset.

TEST(DatasetFilterTest, EmptyFilterKeepsEverything) {
  EXPECT_THAT(FiveDemonstrations().Filter({}), ElementsAre(0, 1, 2, 3, 4));
}

TEST(DatasetFilterTest, BySubject) {
  Dataset d = FiveDemonstrations();
  EXPECT_THAT(d.Filter({.subject = "A"}), ElementsAre(1, 3));
  EXPECT_THAT(d.Filter({.subject = "B"}), ElementsAre(0, 4));
  EXPECT_TRUE(d.Filter({.subject = "Q"}).empty());
}

TEST(DatasetFilterTest, ByMetadataRequiresEveryPair) {
  Dataset d = FiveDemonstrations();
  EXPECT_THAT(d.Filter({.metadata = {{"operation", "pour"}}}), ElementsAre(0, 2, 3));
  EXPECT_THAT(d.Filter({.metadata = {{"operation", "pour"}, {"object", "cup"}}}), ElementsAre(0));
  // d has no "object": a missing key never matches.
  EXPECT_THAT(d.Filter({.metadata = {{"object", "jug"}}}), ElementsAre(2, 4));
  EXPECT_TRUE(d.Filter({.metadata = {{"colour", "red"}}}).empty());
}

TEST(DatasetFilterTest, ByLabelPresence) {
  Dataset d = FiveDemonstrations();
  // grasp (0) appears in a and b; pour (1) in a and e; c has no track, d only gaps.
  EXPECT_THAT(d.Filter({.has_label = std::pair<std::string, std::string>{"primitive", "grasp"}}),
              ElementsAre(0, 1));
  EXPECT_THAT(d.Filter({.has_label = std::pair<std::string, std::string>{"primitive", "pour"}}),
              ElementsAre(0, 4));
  // Criteria combine.
  EXPECT_THAT(d.Filter({.subject = "B",
                        .metadata = {{"operation", "stir"}},
                        .has_label = std::pair<std::string, std::string>{"primitive", "pour"}}),
              ElementsAre(4));
  // Unknown labels and levels are errors, not empty results.
  EXPECT_THAT(InvalidArgumentMessage([&] {
                d.Filter({.has_label = std::pair<std::string, std::string>{"primitive", "stir"}});
              }),
              HasSubstr("label \"stir\" is not in the vocabulary"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                d.Filter({.has_label = std::pair<std::string, std::string>{"gesture", "G1"}});
              }),
              HasSubstr("no label level \"gesture\""));
}

TEST(DatasetSubsetTest, KeepsTheGivenDemonstrationsInTheGivenOrder) {
  Dataset d = FiveDemonstrations();
  const std::vector<size_t> picked = {4, 1};
  Dataset s = d.Subset(picked);
  EXPECT_EQ(s.name(), "five");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].id, "e");
  EXPECT_EQ(s[1].id, "b");
  EXPECT_EQ(s.Find("b"), 1u);
  EXPECT_EQ(s.Find("a"), std::nullopt);
  EXPECT_EQ(s.streams(), d.streams());
  EXPECT_EQ(s.vocabularies(), d.vocabularies());
  EXPECT_EQ(s[0].labels.at("primitive"), LabelTrack(std::vector<int32_t>{1, -1, -1, -1}));
  EXPECT_EQ(s.subjects(), (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(d.Subset(std::vector<size_t>{}).size(), 0u);
}

TEST(DatasetSubsetTest, RejectsBadIndices) {
  Dataset d = FiveDemonstrations();
  EXPECT_THAT(InvalidArgumentMessage([&] {
                d.Subset(std::vector<size_t>{0, 5});
              }),
              HasSubstr("index 5 outside [0, 5)"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                d.Subset(std::vector<size_t>{2, 2});
              }),
              HasSubstr("demonstration id \"c\" appears twice"));
}

// ---------------------------------------------------------------------------
// MakeFolds.

std::vector<size_t> Complement(const std::vector<size_t>& test, size_t size) {
  std::vector<size_t> out;
  for (size_t i = 0; i < size; ++i) {
    if (std::find(test.begin(), test.end(), i) == test.end()) out.push_back(i);
  }
  return out;
}

// Every index in exactly one test set; each train set the sorted complement of its test set.
void ExpectPartition(const std::vector<Fold>& folds, size_t size) {
  std::vector<int> times_tested(size, 0);
  for (const Fold& f : folds) {
    SCOPED_TRACE(f.name);
    EXPECT_TRUE(std::is_sorted(f.test.begin(), f.test.end()));
    EXPECT_EQ(f.train, Complement(f.test, size));
    for (size_t i : f.test) {
      ASSERT_LT(i, size);
      ++times_tested[i];
    }
  }
  for (size_t i = 0; i < size; ++i) EXPECT_EQ(times_tested[i], 1) << "demonstration " << i;
}

TEST(MakeFoldsTest, LouoMakesOneFoldPerSubjectInSubjectOrder) {
  Dataset d = FiveDemonstrations();  // subjects B A C A B
  std::vector<Fold> folds = MakeFolds(d, "louo");
  ASSERT_EQ(folds.size(), 3u);
  EXPECT_EQ(folds[0].name, "subject A");
  EXPECT_THAT(folds[0].test, ElementsAre(1, 3));
  EXPECT_THAT(folds[0].train, ElementsAre(0, 2, 4));
  EXPECT_EQ(folds[1].name, "subject B");
  EXPECT_THAT(folds[1].test, ElementsAre(0, 4));
  EXPECT_THAT(folds[1].train, ElementsAre(1, 2, 3));
  EXPECT_EQ(folds[2].name, "subject C");
  EXPECT_THAT(folds[2].test, ElementsAre(2));
  EXPECT_THAT(folds[2].train, ElementsAre(0, 1, 3, 4));
  ExpectPartition(folds, d.size());
}

TEST(MakeFoldsTest, LosoGroupsTrialsNumerically) {
  // Trials 10, 2, 1, 2, 10: numerically 1 < 2 < 10 (as strings "10" < "2").
  std::vector<Demonstration> ds = {Demo("a", "A", 10), Demo("b", "A", 2), Demo("c", "B", 1),
                                   Demo("d", "B", 2), Demo("e", "C", 10)};
  Dataset d("d", {GloveDefinition()}, {}, std::move(ds));
  std::vector<Fold> folds = MakeFolds(d, "loso");
  ASSERT_EQ(folds.size(), 3u);
  EXPECT_EQ(folds[0].name, "trial 1");
  EXPECT_THAT(folds[0].test, ElementsAre(2));
  EXPECT_EQ(folds[1].name, "trial 2");
  EXPECT_THAT(folds[1].test, ElementsAre(1, 3));
  EXPECT_THAT(folds[1].train, ElementsAre(0, 2, 4));
  EXPECT_EQ(folds[2].name, "trial 10");
  EXPECT_THAT(folds[2].test, ElementsAre(0, 4));
  ExpectPartition(folds, d.size());
}

// 23 demonstrations: classes a x10, b x8, c x5, interleaved, subjects unused.
Dataset TwentyThreeWithClasses() {
  std::vector<Demonstration> ds;
  const std::string classes = "abcabcabcabcabcababaaab";
  for (size_t i = 0; i < classes.size(); ++i) {
    ds.push_back(
        Demo("d" + std::to_string(i), "", std::nullopt, {{"class", std::string(1, classes[i])}}));
  }
  return Dataset("classes", {GloveDefinition()}, {}, std::move(ds));
}

TEST(MakeFoldsTest, KfoldTestSetsPartitionTheDatasetInNearEqualFolds) {
  Dataset d = TwentyThreeWithClasses();
  for (int k : {2, 3, 4, 5, 7, 23}) {
    SCOPED_TRACE(::testing::Message() << "K = " << k);
    std::vector<Fold> folds = MakeFolds(d, "kfold:" + std::to_string(k), {.seed = 7});
    ASSERT_EQ(folds.size(), static_cast<size_t>(k));
    for (int f = 0; f < k; ++f)
      EXPECT_EQ(folds[static_cast<size_t>(f)].name, "fold " + std::to_string(f + 1));
    ExpectPartition(folds, d.size());
    size_t smallest = d.size();
    size_t largest = 0;
    for (const Fold& f : folds) {
      smallest = std::min(smallest, f.test.size());
      largest = std::max(largest, f.test.size());
    }
    EXPECT_LE(largest - smallest, 1u);
  }
}

TEST(MakeFoldsTest, KfoldIsStratifiedByClass) {
  Dataset d = TwentyThreeWithClasses();
  const std::map<std::string, double> class_sizes = {{"a", 10}, {"b", 8}, {"c", 5}};
  std::map<std::string, double> actual_sizes;
  for (const Demonstration& demo : d.demonstrations()) ++actual_sizes[demo.metadata.at("class")];
  ASSERT_EQ(actual_sizes, class_sizes);
  for (uint64_t seed : {0u, 1u, 99u}) {
    for (int k : {2, 3, 4}) {
      SCOPED_TRACE(::testing::Message() << "seed " << seed << ", K = " << k);
      std::vector<Fold> folds = MakeFolds(d, "kfold:" + std::to_string(k), {.seed = seed});
      for (const Fold& f : folds) {
        std::map<std::string, int> counts;
        for (size_t i : f.test) ++counts[d[i].metadata.at("class")];
        for (const auto& [cls, n] : class_sizes) {
          // Each fold holds its share n/K of every class, up to rounding: within 1.
          EXPECT_LT(std::abs(counts[cls] - n / k), 1.0) << f.name << " class " << cls;
        }
      }
    }
  }
}

TEST(MakeFoldsTest, KfoldWithoutStratificationStillPartitions) {
  Dataset d = TwentyThreeWithClasses();
  std::vector<Fold> folds = MakeFolds(d, "kfold:4", {.seed = 3, .stratify_by = ""});
  ASSERT_EQ(folds.size(), 4u);
  ExpectPartition(folds, d.size());
  // 23 = 6 + 6 + 6 + 5: the first three folds get the extra demonstration.
  EXPECT_EQ(folds[0].test.size(), 6u);
  EXPECT_EQ(folds[1].test.size(), 6u);
  EXPECT_EQ(folds[2].test.size(), 6u);
  EXPECT_EQ(folds[3].test.size(), 5u);
  // A stratification key that no demonstration carries is one stratum, too.
  std::vector<Fold> unkeyed = MakeFolds(d, "kfold:4", {.seed = 3, .stratify_by = "colour"});
  ASSERT_EQ(unkeyed.size(), 4u);
  for (size_t f = 0; f < 4; ++f) EXPECT_EQ(unkeyed[f].test, folds[f].test) << f;
}

std::vector<std::vector<size_t>> TestSets(const std::vector<Fold>& folds) {
  std::vector<std::vector<size_t>> out;
  for (const Fold& f : folds) out.push_back(f.test);
  return out;
}

TEST(MakeFoldsTest, KfoldDependsOnlyOnDatasetProtocolAndSeed) {
  Dataset d = TwentyThreeWithClasses();
  const auto first = TestSets(MakeFolds(d, "kfold:5", {.seed = 42}));
  // Disturb every global source of randomness a careless implementation might use.
  std::srand(12345);
  for (int i = 0; i < 100; ++i) static_cast<void>(std::rand());
  std::mt19937_64 unrelated(1);
  static_cast<void>(unrelated());
  const auto again = TestSets(MakeFolds(d, "kfold:5", {.seed = 42}));
  EXPECT_EQ(first, again);
  // A copy of the dataset gives the same folds.
  Dataset copy = d.Subset(d.Filter({}));
  EXPECT_EQ(TestSets(MakeFolds(copy, "kfold:5", {.seed = 42})), first);
  // Another seed shuffles differently (23 demonstrations in 5 folds: the
  // chance that two seeds agree is negligible, and the result is fixed).
  EXPECT_NE(TestSets(MakeFolds(d, "kfold:5", {.seed = 43})), first);
  EXPECT_NE(TestSets(MakeFolds(d, "kfold:5", {.seed = 0})), first);
}

TEST(MakeFoldsTest, RejectsUnknownProtocols) {
  Dataset d = FiveDemonstrations();
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, "loo"); }),
              HasSubstr("unknown protocol \"loo\", expected kfold:K, louo or loso"));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, "kfold"); }),
              HasSubstr("unknown protocol \"kfold\""));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, ""); }),
              HasSubstr("unknown protocol \"\""));
}

TEST(MakeFoldsTest, RejectsBadK) {
  Dataset d = FiveDemonstrations();
  for (const char* protocol :
       {"kfold:1", "kfold:0", "kfold:-2", "kfold:x", "kfold:", "kfold:3x", "kfold: 3"}) {
    EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, protocol); }),
                HasSubstr(std::string("protocol \"") + protocol +
                          "\": expected kfold:K with an integer K ≥ 2"));
  }
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, "kfold:6"); }),
              HasSubstr("protocol \"kfold:6\": 6 folds for 5 demonstrations, expected K ≤ 5"));
  EXPECT_EQ(MakeFolds(d, "kfold:5").size(), 5u);  // K = size is leave-one-out
}

TEST(MakeFoldsTest, RejectsMissingSubjectOrTrial) {
  std::vector<Demonstration> ds = {Demo("a", "A", 1), Demo("b", "", 2),
                                   Demo("c", "B", std::nullopt)};
  Dataset d("d", {GloveDefinition()}, {}, std::move(ds));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, "louo"); }),
              HasSubstr("louo: demonstration \"b\" has no subject"));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, "loso"); }),
              HasSubstr("loso: demonstration \"c\" has no trial index"));
}

TEST(MakeFoldsTest, RejectsFewerThanTwoGroups) {
  std::vector<Demonstration> ds = {Demo("a", "A", 3), Demo("b", "A", 3)};
  Dataset d("d", {GloveDefinition()}, {}, std::move(ds));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, "louo"); }),
              HasSubstr("protocol needs at least two subjects, found 1"));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(d, "loso"); }),
              HasSubstr("protocol needs at least two trials, found 1"));
  Dataset empty;
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(empty, "louo"); }),
              HasSubstr("protocol needs at least two subjects, found 0"));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(empty, "loso"); }),
              HasSubstr("protocol needs at least two trials, found 0"));
  EXPECT_THAT(InvalidArgumentMessage([&] { MakeFolds(empty, "kfold:2"); }),
              HasSubstr("2 folds for 0 demonstrations"));
}

// ---------------------------------------------------------------------------
// Summarize.

TEST(SummarizeTest, CountsTwoDemonstrationsByHand) {
  const std::vector<Channel> imu_channels = {{"acc", "m/s2"}};
  const std::vector<StreamDefinition> streams = {GloveDefinition(),
                                                 {"imu", imu_channels, std::nullopt}};
  std::map<std::string, LabelVocabulary> vocabularies = {
      {"primitive", LabelVocabulary({"grasp", "pour", "place"})},
      {"operation", LabelVocabulary({"serve"})},
  };

  // Demonstration a: 5 glove frames at 10 Hz (times 0, 0.1, ..., end 0.5),
  // one NaN; 3 imu frames, two NaN.
  Demonstration a = Demo("a", "S1", 1, {}, 5);
  FrameMatrix glove_a = FrameMatrix::Zero(5, 2);
  glove_a(1, 0) = kNaN;
  a.streams[0].second = TimeSeries::WithRate(glove_a, GloveChannels(), 10.0);
  FrameMatrix imu_a(3, 1);
  imu_a << kNaN, 1.0, kNaN;
  a.streams.emplace_back("imu", TimeSeries::WithRate(imu_a, imu_channels, 100.0));
  a.labels["primitive"] = LabelTrack(std::vector<int32_t>{0, 0, -1, 1, 1});
  a.labels["operation"] = LabelTrack(std::vector<int32_t>{-1, 0, 0, 0, -1});

  // Demonstration b: 4 glove frames at explicit times 1, 1.5, 2, 2.5 (end 3,
  // duration 2), no NaN; 2 imu frames, one NaN; no operation labels.
  Demonstration b;
  b.id = "b";
  b.subject = "S2";
  b.streams.emplace_back(
      "glove",
      TimeSeries::WithTimestamps(FrameMatrix::Ones(4, 2), GloveChannels(), {1.0, 1.5, 2.0, 2.5}));
  FrameMatrix imu_b(2, 1);
  imu_b << 0.5, kNaN;
  b.streams.emplace_back("imu", TimeSeries::WithRate(imu_b, imu_channels, 100.0));
  b.labels["primitive"] = LabelTrack(std::vector<int32_t>{1, 1, 1, 0});

  Dataset d("kitchen", streams, vocabularies, {a, b});
  DatasetSummary s = Summarize(d);

  EXPECT_EQ(s.name, "kitchen");
  EXPECT_EQ(s.demonstrations, 2);
  EXPECT_EQ(s.subjects, 2);
  EXPECT_EQ(s.frames, 9);                 // 5 + 4 primary frames
  EXPECT_NEAR(s.duration_s, 2.5, 1e-12);  // 5/10 + (2.5 + 0.5 - 1)
  EXPECT_EQ(s.missing_values, 4);         // 1 + 2 (a) + 0 + 1 (b)
  EXPECT_EQ(s.streams, streams);

  ASSERT_EQ(s.levels.size(), 2u);  // map order: operation, primitive
  const LevelSummary& op = s.levels[0];
  EXPECT_EQ(op.level, "operation");
  EXPECT_EQ(op.labelled_frames, 3);    // a: frames 1..3
  EXPECT_EQ(op.unlabelled_frames, 6);  // a: frames 0 and 4; b: all 4 (no track)
  ASSERT_EQ(op.labels.size(), 1u);
  EXPECT_EQ(op.labels[0].label, "serve");
  EXPECT_EQ(op.labels[0].segments, 1);
  EXPECT_EQ(op.labels[0].frames, 3);
  EXPECT_NEAR(op.labels[0].seconds, 0.3, 1e-12);  // Time(4) - Time(1) = 0.4 - 0.1

  const LevelSummary& prim = s.levels[1];
  EXPECT_EQ(prim.level, "primitive");
  EXPECT_EQ(prim.labelled_frames, 8);    // a: 2 + 2, b: 3 + 1
  EXPECT_EQ(prim.unlabelled_frames, 1);  // a: frame 2
  ASSERT_EQ(prim.labels.size(), 3u);     // vocabulary order
  EXPECT_EQ(prim.labels[0].label, "grasp");
  EXPECT_EQ(prim.labels[0].segments, 2);  // a [0, 2), b [3, 4)
  EXPECT_EQ(prim.labels[0].frames, 3);
  // a: 0.2 - 0; b: end_time 3 - 2.5.
  EXPECT_NEAR(prim.labels[0].seconds, 0.7, 1e-12);
  EXPECT_EQ(prim.labels[1].label, "pour");
  EXPECT_EQ(prim.labels[1].segments, 2);  // a [3, 5), b [0, 3)
  EXPECT_EQ(prim.labels[1].frames, 5);
  // a: end_time 0.5 - 0.3; b: 2.5 - 1.
  EXPECT_NEAR(prim.labels[1].seconds, 1.7, 1e-12);
  EXPECT_EQ(prim.labels[2].label, "place");
  EXPECT_EQ(prim.labels[2].segments, 0);
  EXPECT_EQ(prim.labels[2].frames, 0);
  EXPECT_EQ(prim.labels[2].seconds, 0.0);
}

// Two durations of 1e308 s (a frame at 0 and one at 5e307, whose interval
// also ends the recording) are each finite, their sum is not: refused, naming the
// dataset, so that the text and the JSON summary agree (issue 15).
TEST(SummarizeTest, ATotalDurationThatOverflowsIsRefused) {
  std::vector<Demonstration> demos;
  for (const char* id : {"a", "b"}) {
    Demonstration d;
    d.id = id;
    d.subject = "S1";
    d.streams.emplace_back("glove", TimeSeries::WithTimestamps(FrameMatrix::Ones(2, 2),
                                                               GloveChannels(), {0.0, 0.5e308}));
    demos.push_back(std::move(d));
  }
  const Dataset one("huge", {GloveDefinition()}, PrimitiveVocabulary(), {demos[0]});
  EXPECT_TRUE(std::isfinite(Summarize(one).duration_s));
  const Dataset d("huge", {GloveDefinition()}, PrimitiveVocabulary(), demos);
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>([&] { Summarize(d); }),
              ::testing::HasSubstr("huge: the demonstrations' durations sum to more than"));
}

TEST(SummarizeTest, EmptyDataset) {
  DatasetSummary s = Summarize(Dataset("none", {GloveDefinition()}, PrimitiveVocabulary(), {}));
  EXPECT_EQ(s.name, "none");
  EXPECT_EQ(s.demonstrations, 0);
  EXPECT_EQ(s.subjects, 0);
  EXPECT_EQ(s.frames, 0);
  EXPECT_EQ(s.duration_s, 0.0);
  EXPECT_EQ(s.missing_values, 0);
  ASSERT_EQ(s.levels.size(), 1u);
  EXPECT_EQ(s.levels[0].labelled_frames, 0);
  EXPECT_EQ(s.levels[0].unlabelled_frames, 0);
  ASSERT_EQ(s.levels[0].labels.size(), 2u);
  EXPECT_EQ(s.levels[0].labels[1].label, "pour");
}

}  // namespace
}  // namespace apprentice
