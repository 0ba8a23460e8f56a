// SPDX-License-Identifier: Apache-2.0
// Isolated classification (src/recognition/isolated.cc): summary features
// against hand-computed values, the natural order of class names, both
// methods on synthetic classes that are separable by construction, the two
// protocols, determinism across thread counts, and malformed input.

#include "apprentice/recognition/isolated.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "test_util.h"

namespace apprentice::recognition {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// SplitMix64 (Steele, Lea & Flood 2014): the test's own noise source, the
// same on every standard library.
class Noise {
 public:
  explicit Noise(uint64_t seed) : state_(seed) {}
  double Uniform() {  // [-1, 1)
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
  }

 private:
  uint64_t state_;
};

// Class 0 "sine", 1 "square", 2 "ramp", each with a random phase or offset
// in a small range and uniform noise of +/-0.15: 40 frames x 2 channels (the
// second channel is the first's shape at half amplitude, reversed in time).
FrameMatrix Shape(int shape, Noise& noise) {
  constexpr Eigen::Index kFrames = 40;
  const double phase = 0.3 * noise.Uniform();
  FrameMatrix m(kFrames, 2);
  for (Eigen::Index t = 0; t < kFrames; ++t) {
    const double u = 2.0 * std::numbers::pi * static_cast<double>(t) / 20.0 + phase;
    double v = 0.0;
    if (shape == 0) v = std::sin(u);
    if (shape == 1) v = std::sin(u) >= 0 ? 1.0 : -1.0;
    if (shape == 2) v = -1.0 + 2.0 * static_cast<double>(t) / (kFrames - 1) + phase;
    m(t, 0) = v + 0.15 * noise.Uniform();
    m(kFrames - 1 - t, 1) = 0.5 * v + 0.15 * noise.Uniform();
  }
  return m;
}

const char* const kClassNames[] = {"sine", "square", "ramp"};

Demonstration Series(const std::string& id, const FrameMatrix& frames, const std::string& cls,
                     const std::string& split) {
  Demonstration d;
  d.id = id;
  if (!cls.empty()) d.metadata["class"] = cls;
  if (!split.empty()) d.metadata["split"] = split;
  d.streams.emplace_back("series",
                         TimeSeries::WithRate(frames, {{"dim_0", ""}, {"dim_1", ""}}, 10.0));
  return d;
}

// `per_class` series per class; the first `train` of each class are "train".
Dataset Synthetic(int per_class, int train, uint64_t seed) {
  Noise noise(seed);
  std::vector<Demonstration> demos;
  for (int i = 0; i < per_class; ++i) {
    for (int c = 0; c < 3; ++c) {
      demos.push_back(Series(fmt::format("{}_{}", kClassNames[c], i), Shape(c, noise),
                             kClassNames[c], i < train ? "train" : "test"));
    }
  }
  return Dataset("synthetic", {StreamDefinition{"series", {{"dim_0", ""}, {"dim_1", ""}}, 10.0}},
                 {}, std::move(demos));
}

double Accuracy(const eval::ClassificationResult& r) {
  int64_t right = 0, all = 0;
  for (const auto& f : r.folds) {
    for (size_t i = 0; i < f.truth.size(); ++i) {
      right += f.truth[i] == f.predicted[i] ? 1 : 0;
      all += 1;
    }
  }
  return all > 0 ? static_cast<double>(right) / static_cast<double>(all) : 0.0;
}

ClassificationEvalOptions Svm(std::string protocol = "split") {
  // Every cell of the default grid separates the training series' inner
  // folds, and ties go to the smallest C and gamma: so small a training set
  // makes that cell too smooth. A grid without the smoothest cells.
  return {.method = "svm-summary",
          .protocol = std::move(protocol),
          .grid = {.c_values = {10.0, 100.0}, .gamma_factors = {0.25, 1.0, 4.0}}};
}

ClassificationEvalOptions Hmm(std::string protocol = "split") {
  return {.method = "hmm-class", .protocol = std::move(protocol), .hmm = {.max_states = 3}};
}

TEST(SummaryFeaturesTest, MatchHandComputedValues) {
  // x = [1, 3, 2, 6]: mean 3; population std sqrt(14/4) (deviations -2, 0, -1,
  // 3); sorted [1, 2, 3, 6], numpy-linear quantiles at h = 0.75, 1.5, 2.25:
  // 1.75, 2.5, 3.75; mean |Deltax| = (2 + 1 + 4)/3; slope Sigma(u - 1.5)(x - 3) /
  // Sigma(u - 1.5)^2 = 7/5 (numpy.polyfit([0,1,2,3], x, 1)[0] = 1.4).
  // y = 0 everywhere: every statistic 0.
  FrameMatrix m(4, 2);
  m << 1, 0, 3, 0, 2, 0, 6, 0;
  const Eigen::VectorXd f = SummaryFeatures(m);
  ASSERT_EQ(f.size(), 2 * kSummaryStatistics);
  const double expected[] = {3.0, std::sqrt(3.5), 1.0, 6.0, 1.75, 2.5, 3.75, 7.0 / 3.0, 1.4};
  for (int k = 0; k < kSummaryStatistics; ++k) {
    EXPECT_NEAR(f(k), expected[k], 1e-12) << "statistic " << k;
    EXPECT_EQ(f(kSummaryStatistics + k), 0.0) << "statistic " << k;
  }
}

TEST(SummaryFeaturesTest, ResampledSeriesAndDifferenceFollowTheStatistics) {
  // P = 3 points at frame positions 0, 1.5, 3: 1, (3 + 2)/2, 6; Deltax = [2, -1, 4]
  // has 3 frames, so its 3 points are its values.
  FrameMatrix m(4, 2);
  m << 1, 0, 3, 0, 2, 0, 6, 0;
  const Eigen::VectorXd f = SummaryFeatures(m, {.resample_points = 3});
  ASSERT_EQ(f.size(), 2 * (kSummaryStatistics + 6));
  const Eigen::Index base = 2 * kSummaryStatistics;
  EXPECT_THAT(std::vector<double>(f.data() + base, f.data() + base + 3), ElementsAre(1, 2.5, 6));
  EXPECT_THAT(std::vector<double>(f.data() + base + 3, f.data() + base + 6), ElementsAre(0, 0, 0));
  EXPECT_THAT(std::vector<double>(f.data() + base + 6, f.data() + base + 9), ElementsAre(2, -1, 4));
  const std::vector<Channel> channels = {{"x", ""}, {"y", ""}};
  const auto names = SummaryFeatureNames(channels, {.resample_points = 3});
  ASSERT_EQ(names.size(), static_cast<size_t>(f.size()));
  EXPECT_EQ(names[0], "x.mean");
  EXPECT_EQ(names[8], "x.slope");
  EXPECT_EQ(names[9], "y.mean");
  EXPECT_EQ(names[static_cast<size_t>(base)], "x.resampled[0]");
  EXPECT_EQ(names[static_cast<size_t>(base + 6)], "x.diff_resampled[0]");
}

TEST(SummaryFeaturesTest, IsInvariantToNothingButTheValues) {
  // Property: a series and its copy shifted by a constant have the same
  // spread statistics and the location statistics moved by the constant.
  Noise noise(3);
  const FrameMatrix m = Shape(0, noise);
  const FrameMatrix shifted = m.array() + 5.0;
  const Eigen::VectorXd a = SummaryFeatures(m), b = SummaryFeatures(shifted);
  for (Eigen::Index c = 0; c < 2; ++c) {
    const Eigen::Index o = c * kSummaryStatistics;
    for (int k : {0, 2, 3, 4, 5, 6}) EXPECT_NEAR(b(o + k), a(o + k) + 5.0, 1e-12);
    for (int k : {1, 7, 8}) EXPECT_NEAR(b(o + k), a(o + k), 1e-12);
  }
}

TEST(SummaryFeaturesTest, RejectsUnusableSeries) {
  FrameMatrix one(1, 1);
  one << 1;
  EXPECT_THAT(InvalidArgumentMessage([&] { SummaryFeatures(one); }),
              HasSubstr("expected at least 2 frames"));
  FrameMatrix two(2, 1);
  two << 1, 2;
  EXPECT_THAT(InvalidArgumentMessage([&] { SummaryFeatures(two, {.resample_points = 4}); }),
              HasSubstr("expected at least 3 frames"));
  EXPECT_THAT(InvalidArgumentMessage([&] { SummaryFeatures(two, {.resample_points = 1}); }),
              HasSubstr("found 1"));
  FrameMatrix nan(3, 1);
  nan << 1, std::nan(""), 2;
  EXPECT_THAT(InvalidArgumentMessage([&] { SummaryFeatures(nan); }), HasSubstr("finite"));
}

TEST(NaturalLessTest, OrdersDigitRunsByValue) {
  std::vector<std::string> v = {"10", "2", "1", "b", "a10", "a2", "01", "Walking", "Badminton"};
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return NaturalLess(a, b); });
  EXPECT_THAT(v, ElementsAre("01", "1", "2", "10", "Badminton", "Walking", "a2", "a10", "b"));
  EXPECT_FALSE(NaturalLess("2", "2"));
}

TEST(ClassVocabularyTest, SortsNumericClassesByValue) {
  Noise noise(1);
  std::vector<Demonstration> demos;
  for (const char* c : {"10", "2", "1", "2"}) {
    demos.push_back(Series(fmt::format("s{}", demos.size()), Shape(0, noise), c, "train"));
  }
  const Dataset d("d", {StreamDefinition{"series", {{"dim_0", ""}, {"dim_1", ""}}, 10.0}}, {},
                  std::move(demos));
  EXPECT_THAT(ClassVocabulary(d, "class").names(), ElementsAre("1", "2", "10"));
}

TEST(EvaluateClassificationTest, SvmSeparatesSyntheticClasses) {
  const Dataset d = Synthetic(12, 6, 11);
  const eval::ClassificationResult r = EvaluateClassification(d, Svm());
  // Vocabulary in natural order, not first-seen order.
  EXPECT_THAT(r.vocabulary.names(), ElementsAre("ramp", "sine", "square"));
  ASSERT_EQ(r.folds.size(), 1u);
  EXPECT_EQ(r.folds[0].test_ids.size(), 18u);
  EXPECT_EQ(Accuracy(r), 1.0);
  EXPECT_TRUE(r.folds[0].details.contains("c"));
  EXPECT_TRUE(r.folds[0].details.contains("gamma"));
}

TEST(EvaluateClassificationTest, SvmWithResampledSeriesSeparatesSyntheticClasses) {
  ClassificationEvalOptions o = Svm();
  o.resample_points = {10};
  EXPECT_EQ(Accuracy(EvaluateClassification(Synthetic(12, 6, 12), o)), 1.0);
}

TEST(EvaluateClassificationTest, ChoosesResamplePointsByInnerCrossValidation) {
  ClassificationEvalOptions o = Svm();
  o.resample_points = {0, 10};
  const eval::ClassificationResult r = EvaluateClassification(Synthetic(12, 6, 20), o);
  EXPECT_EQ(Accuracy(r), 1.0);
  const io::Json& details = r.folds[0].details;
  ASSERT_EQ(details["candidate_cv_accuracy"].size(), 2u);
  const double a0 = details["candidate_cv_accuracy"][0].get<double>();
  const double a1 = details["candidate_cv_accuracy"][1].get<double>();
  // The winner has the highest inner accuracy, ties to the earlier candidate.
  EXPECT_EQ(details["resample_points"].get<int>(), a1 > a0 ? 10 : 0);
  EXPECT_EQ(details["cv_accuracy"].get<double>(), std::max(a0, a1));
  EXPECT_EQ(details["features"].get<int>(), a1 > a0 ? 2 * (9 + 20) : 2 * 9);
  o.resample_points = {};
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateClassification(Synthetic(4, 2, 21), o); }),
              HasSubstr("expected at least one candidate"));
}

TEST(EvaluateClassificationTest, HmmSeparatesSyntheticClasses) {
  const eval::ClassificationResult r = EvaluateClassification(Synthetic(12, 6, 13), Hmm());
  EXPECT_EQ(Accuracy(r), 1.0);
  ASSERT_TRUE(r.folds[0].details.contains("states"));
  for (const auto& [name, states] : r.folds[0].details["states"].items()) {
    EXPECT_GE(states.get<int>(), 1) << name;
    EXPECT_LE(states.get<int>(), 3) << name;
  }
}

// Issue 21 item 9: a glove's dead sensor is constant in every series, a
// channel idle in one class is constant there; neither may give NaN. The
// synthetic series with "dead" (999 everywhere, as an unloaded pressure
// sensor reads) and "idle" (0 in class sine, noisy elsewhere) appended, and
// one series whose idle channel spikes once (a quantised sensor's rare step).
Dataset WithConstantChannels(int per_class, int train, uint64_t seed, bool spike = true) {
  Noise noise(seed);
  const std::vector<Channel> channels = {{"dim_0", ""}, {"dim_1", ""}, {"dead", ""}, {"idle", ""}};
  std::vector<Demonstration> demos;
  for (int i = 0; i < per_class; ++i) {
    for (int c = 0; c < 3; ++c) {
      const FrameMatrix shape = Shape(c, noise);
      FrameMatrix m(shape.rows(), 4);
      m.leftCols(2) = shape;
      m.col(2).setConstant(999.0);
      for (Eigen::Index t = 0; t < m.rows(); ++t) m(t, 3) = c == 0 ? 0.0 : noise.Uniform();
      if (spike && c == 0 && i == 1) m(7, 3) = 50.0;
      Demonstration d;
      d.id = fmt::format("{}_{}", kClassNames[c], i);
      d.metadata["class"] = kClassNames[c];
      d.metadata["split"] = i < train ? "train" : "test";
      d.streams.emplace_back("series", TimeSeries::WithRate(m, channels, 10.0));
      demos.push_back(std::move(d));
    }
  }
  return Dataset("constant", {StreamDefinition{"series", channels, 10.0}}, {}, std::move(demos));
}

TEST(EvaluateClassificationTest, HmmIsFiniteOnConstantChannels) {
  for (const std::string protocol : {"split", "kfold:3"}) {
    SCOPED_TRACE(protocol);
    const eval::ClassificationResult r =
        EvaluateClassification(WithConstantChannels(12, 6, 15), Hmm(protocol));
    EXPECT_GE(Accuracy(r), 0.9);
    for (const auto& f : r.folds) {
      for (const auto& [name, ll] : f.details["log_likelihood"].items()) {
        EXPECT_TRUE(ll.is_number() && std::isfinite(ll.get<double>())) << name << ": " << ll;
      }
    }
  }
}

// The warnings a call logs, in order.
class Warnings : public Reporter {
 public:
  void Log(LogLevel level, std::string_view message) override {
    if (level == LogLevel::kWarning) messages.emplace_back(message);
  }
  void Progress(std::string_view, int64_t, int64_t) override {}
  std::vector<std::string> messages;
};

TEST(EvaluateClassificationTest, HmmWarnsOncePerConstantChannel) {
  Warnings warnings;
  ClassificationEvalOptions o = Hmm("kfold:3");
  o.reporter = &warnings;
  // Three folds, one warning per channel: "dead" everywhere; "idle" spikes
  // once in class sine, so no class holds it constant.
  (void)EvaluateClassification(WithConstantChannels(12, 6, 15), o);
  EXPECT_THAT(warnings.messages,
              ElementsAre(HasSubstr("channel \"dead\" is 999 in every series: it cannot "
                                    "separate the classes; its variances are the floor (0.001")));
  // Without the spike "idle" is 0 throughout class sine.
  warnings.messages.clear();
  (void)EvaluateClassification(WithConstantChannels(12, 6, 15, /*spike=*/false), o);
  ASSERT_EQ(warnings.messages.size(), 2u);
  EXPECT_THAT(warnings.messages[1],
              HasSubstr("channel \"idle\" is constant in every series of class \"sine\" (0): "
                        "there its states have the floor variance"));
  // svm-summary has no variance floor: no warning.
  warnings.messages.clear();
  ClassificationEvalOptions svm = Svm();
  svm.reporter = &warnings;
  (void)EvaluateClassification(WithConstantChannels(12, 6, 15), svm);
  EXPECT_TRUE(warnings.messages.empty());
}

TEST(EvaluateClassificationTest, ErgodicHmmSeparatesSyntheticClasses) {
  ClassificationEvalOptions o = Hmm();
  o.hmm.topology = train::Topology::kErgodic;
  EXPECT_EQ(Accuracy(EvaluateClassification(Synthetic(12, 6, 14), o)), 1.0);
}

TEST(EvaluateClassificationTest, SplitTestsExactlyTheTestSeries) {
  const Dataset d = Synthetic(6, 4, 15);
  const eval::ClassificationResult r = EvaluateClassification(d, Hmm());
  std::set<std::string> expected;
  for (const auto& demo : d.demonstrations()) {
    if (demo.metadata.at("split") == "test") expected.insert(demo.id);
  }
  ASSERT_EQ(r.folds.size(), 1u);
  EXPECT_EQ(std::set<std::string>(r.folds[0].test_ids.begin(), r.folds[0].test_ids.end()),
            expected);
}

TEST(EvaluateClassificationTest, TrainingLabelsComeFromTheTrainingSeriesOnly) {
  // The test series carry the wrong class names, rotated (sine -> square ->
  // ramp -> sine). A method that learns from the training series only predicts
  // their true shapes, so it gets every rotated label wrong: accuracy 0.
  Dataset base = Synthetic(12, 6, 16);
  std::vector<Demonstration> demos = base.demonstrations();
  for (auto& demo : demos) {
    if (demo.metadata["split"] != "test") continue;
    std::string& c = demo.metadata["class"];
    c = c == "sine" ? "square" : c == "square" ? "ramp" : "sine";
  }
  const Dataset d("rotated", base.streams(), {}, std::move(demos));
  EXPECT_EQ(Accuracy(EvaluateClassification(d, Svm())), 0.0);
  EXPECT_EQ(Accuracy(EvaluateClassification(d, Hmm())), 0.0);
}

TEST(EvaluateClassificationTest, KFoldHoldsEverySeriesOutOnceStratified) {
  const Dataset d = Synthetic(9, 9, 17);
  const eval::ClassificationResult r = EvaluateClassification(d, Svm("kfold:3"));
  ASSERT_EQ(r.folds.size(), 3u);
  std::multiset<std::string> held_out;
  for (const auto& f : r.folds) {
    // Stratified: 27 series, 9 per class, 3 folds -> 3 of each class per fold.
    std::vector<int> per_class(3, 0);
    for (int32_t t : f.truth) per_class[static_cast<size_t>(t)] += 1;
    EXPECT_THAT(per_class, ElementsAre(3, 3, 3)) << f.name;
    held_out.insert(f.test_ids.begin(), f.test_ids.end());
  }
  EXPECT_EQ(held_out.size(), d.size());
  EXPECT_EQ(std::set<std::string>(held_out.begin(), held_out.end()).size(), d.size());
  EXPECT_EQ(Accuracy(r), 1.0);
}

TEST(EvaluateClassificationTest, IsIdenticalForOneAndTwoThreads) {
  const Dataset d = Synthetic(6, 6, 18);
  for (ClassificationEvalOptions o : {Svm("kfold:3"), Hmm("kfold:3"), Hmm("split")}) {
    if (o.protocol == "split") {
      std::vector<Demonstration> demos = d.demonstrations();
      for (size_t i = 0; i < demos.size(); ++i)
        demos[i].metadata["split"] = i % 2 ? "test" : "train";
      const Dataset s("s", d.streams(), {}, std::move(demos));
      o.threads = 1;
      const auto one = EvaluateClassification(s, o);
      o.threads = 2;
      const auto two = EvaluateClassification(s, o);
      EXPECT_EQ(one.folds[0].predicted, two.folds[0].predicted);
      EXPECT_EQ(one.folds[0].details.dump(), two.folds[0].details.dump());
      continue;
    }
    o.threads = 1;
    const auto one = EvaluateClassification(d, o);
    o.threads = 2;
    const auto two = EvaluateClassification(d, o);
    ASSERT_EQ(one.folds.size(), two.folds.size());
    for (size_t f = 0; f < one.folds.size(); ++f) {
      EXPECT_EQ(one.folds[f].predicted, two.folds[f].predicted) << o.method;
      EXPECT_EQ(one.folds[f].details.dump(), two.folds[f].details.dump()) << o.method;
    }
  }
}

TEST(EvaluateClassificationTest, RejectsMalformedInput) {
  const Dataset good = Synthetic(4, 2, 19);
  const auto with = [&](auto edit) {
    std::vector<Demonstration> demos = good.demonstrations();
    edit(demos);
    return Dataset("d", good.streams(), {}, std::move(demos));
  };
  EXPECT_THAT(InvalidArgumentMessage([&] {
                EvaluateClassification(with([](auto& v) { v[3].metadata.erase("class"); }), Svm());
              }),
              HasSubstr("expected a class in metadata \"class\""));
  // A protocol the dataset cannot split is bad input naming the ones that can
  // (eval::ProtocolFolds); an unknown protocol or method is a usage error.
  EXPECT_THAT(MessageOf<InputError>([&] {
                EvaluateClassification(with([](auto& v) { v[0].metadata.erase("split"); }), Svm());
              }),
              HasSubstr("expected metadata \"split\""));
  EXPECT_THAT(MessageOf<InputError>([&] {
                EvaluateClassification(with([](auto& v) { v[0].metadata["split"] = "validation"; }),
                                       Svm());
              }),
              HasSubstr("expected split train or test, found \"validation\""));
  EXPECT_THAT(
      MessageOf<InputError>([&] { EvaluateClassification(good, Svm("louo")); }),
      HasSubstr("protocol louo cannot split this dataset (louo: demonstration \"sine_0\" has "
                "no subject); protocols that can: split, kfold:K (K <= 12)"));
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateClassification(good, Svm("halves")); }),
              HasSubstr("expected one of split, kfold:K, louo, loso"));
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateClassification(good, Svm("kfold:x")); }),
              HasSubstr("kfold:K"));
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { EvaluateClassification(good, {.method = "knn", .protocol = "split"}); }),
              HasSubstr("expected one of svm-summary, hmm-class, imitation, found \"knn\""));
  // Every "ramp" series in the test set: the class is absent from training.
  const Dataset absent = with([](auto& v) {
    for (auto& demo : v) {
      if (demo.metadata["class"] == "ramp") demo.metadata["split"] = "test";
    }
  });
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateClassification(absent, Hmm()); }),
              HasSubstr("class \"ramp\" has no training series"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ClassificationEvalOptions o = Svm();
                o.stream = "missing";
                EvaluateClassification(good, o);
              }),
              HasSubstr("missing"));
}

// Open set: `per_class` series of each class in `shapes` (Shape's ids) with
// `offsets[c]` added, every other one "train", named class_<c>.
Dataset OpenSetData(const std::vector<int>& shapes, const std::vector<double>& offsets,
                    int per_class, uint64_t seed) {
  Noise noise(seed);
  std::vector<Demonstration> demos;
  for (int i = 0; i < per_class; ++i) {
    for (size_t c = 0; c < shapes.size(); ++c) {
      const FrameMatrix m = Shape(shapes[c], noise).array() + offsets[c];
      demos.push_back(Series(fmt::format("c{}_{}", c, i), m, fmt::format("class_{}", c),
                             i % 2 ? "test" : "train"));
    }
  }
  return Dataset("open", {StreamDefinition{"series", {{"dim_0", ""}, {"dim_1", ""}}, 10.0}}, {},
                 std::move(demos));
}

ClassificationEvalOptions OpenSet(std::string protocol, int k) {
  ClassificationEvalOptions o = Hmm(std::move(protocol));
  o.open_set = k;
  return o;
}

TEST(OpenSetHeldOutClassesTest, RotatesEvenlyOverTheFolds) {
  // 5 folds x K = 2 over 4 classes: 10 hold-outs, each class 2 or 3 times;
  // within a fold the classes differ; the same seed gives the same rotation.
  const auto held = OpenSetHeldOutClasses(4, 5, 2, 7);
  ASSERT_EQ(held.size(), 5u);
  std::vector<int> times(4, 0);
  for (const auto& fold : held) {
    ASSERT_EQ(fold.size(), 2u);
    EXPECT_LT(fold[0], fold[1]);
    for (int32_t c : fold) ++times[static_cast<size_t>(c)];
  }
  for (int t : times) {
    EXPECT_GE(t, 2);
    EXPECT_LE(t, 3);
  }
  EXPECT_EQ(OpenSetHeldOutClasses(4, 5, 2, 7), held);
  // 4 folds x K = 1 over 4 classes: each class exactly once.
  std::set<int32_t> once;
  for (const auto& fold : OpenSetHeldOutClasses(4, 4, 1, 3)) once.insert(fold.at(0));
  EXPECT_EQ(once.size(), 4u);
  EXPECT_THAT(InvalidArgumentMessage([] { OpenSetHeldOutClasses(4, 1, 4, 0); }),
              HasSubstr("--open-set 4: expected 1 <= K <= classes - 1 = 3 (the dataset has 4 "
                        "classes"));
  EXPECT_THAT(InvalidArgumentMessage([] { OpenSetHeldOutClasses(2, 1, 2, 0); }),
              HasSubstr("classes - 1 = 1"));
  // One known class (K = C - 1) is allowed: novelty detection.
  EXPECT_EQ(OpenSetHeldOutClasses(2, 2, 1, 0).size(), 2u);
  EXPECT_THAT(InvalidArgumentMessage([] { OpenSetHeldOutClasses(5, 1, 0, 0); }),
              HasSubstr("found 0"));
}

TEST(EvaluateOpenSetTest, FarUnknownsAreRejected) {
  // Four copies of the sine shape 20 units apart (noise 0.15): whichever
  // class is held out, its series lie far from every known model, so the
  // knownness separates them (AUROC near 1) and the rule rejects them.
  const Dataset d = OpenSetData({0, 0, 0, 0}, {0, 20, 40, 60}, 16, 31);
  const eval::ClassificationResult r = EvaluateClassification(d, OpenSet("kfold:4", 1));
  ASSERT_TRUE(r.open_set.has_value());
  EXPECT_EQ(r.open_set->rule, "per-model-quantile:0.05");
  const eval::OpenSetScores& o = r.open_set->overall;
  EXPECT_EQ(o.known + o.unknown, 64);
  EXPECT_EQ(o.unknown, 16);  // Each class held out once, all its 16 series unknown then.
  ASSERT_TRUE(o.roc.auroc.has_value());
  EXPECT_GT(*o.roc.auroc, 0.99);
  EXPECT_GT(*o.unknown_rejection_rate, 0.95);
  EXPECT_EQ(*o.known_accuracy, 1.0);
  for (const auto& f : r.folds) {
    ASSERT_TRUE(f.open_set.has_value());
    ASSERT_EQ(f.open_set->unknown_classes.size(), 1u);
    // A rejected series is predicted kUnlabelled, an accepted one its best class.
    for (size_t i = 0; i < f.truth.size(); ++i) {
      const eval::OpenSetAnswer& a = f.open_set->answers[i];
      EXPECT_EQ(a.accepted, a.score >= 0.0);
      EXPECT_EQ(f.predicted[i], a.accepted ? a.best_class : kUnlabelled);
      EXPECT_NE(a.best_class, f.open_set->unknown_classes[0]);  // No model for it.
    }
    EXPECT_TRUE(f.details.contains("rejection_thresholds"));
    EXPECT_EQ(f.details["rejection_thresholds"].size(), 3u);
  }
  const io::Json j = eval::ToJson(r);
  EXPECT_EQ(j["overall"]["rejection_threshold_rule"], "per-model-quantile:0.05");
  EXPECT_GT(j["overall"]["auroc"].get<double>(), 0.99);
  EXPECT_TRUE(j["overall"].contains("operating_point_accuracy"));
  EXPECT_TRUE(j["overall"]["open_set"]["roc"][0]["threshold"].is_null());  // +inf
  EXPECT_EQ(j["folds"][0]["open_set"]["unknown_classes"].size(), 1u);
  EXPECT_TRUE(j["folds"][0]["predictions"][0].contains("score"));
  EXPECT_EQ(j["configuration"]["open_set"], 1);
}

TEST(EvaluateOpenSetTest, UnknownsIdenticalToAKnownClassAreNotSeparable) {
  // Two pairs of twin classes (sine, sine, square, square from one
  // generator): the held-out class's series look exactly like its twin's,
  // so the knownness cannot tell them from known ones: AUROC near 1/2.
  const Dataset d = OpenSetData({0, 0, 1, 1}, {0, 0, 0, 0}, 40, 32);
  const eval::ClassificationResult r = EvaluateClassification(d, OpenSet("kfold:4", 1));
  const eval::OpenSetScores& o = r.open_set->overall;
  ASSERT_TRUE(o.roc.auroc.has_value());
  EXPECT_GT(*o.roc.auroc, 0.35);
  EXPECT_LT(*o.roc.auroc, 0.65);
  EXPECT_LT(*o.unknown_rejection_rate, 0.5);
}

TEST(EvaluateOpenSetTest, SplitHoldsOutKClassesOfTheOneFold) {
  const Dataset d = OpenSetData({0, 1, 2, 0, 1}, {0, 0, 0, 5, 5}, 6, 33);
  const eval::ClassificationResult r = EvaluateClassification(d, OpenSet("split", 3));
  ASSERT_EQ(r.folds.size(), 1u);
  const auto& held = r.folds[0].open_set->unknown_classes;
  EXPECT_EQ(held, OpenSetHeldOutClasses(5, 1, 3, 0)[0]);
  // The unknowns: every test series of the three held-out classes.
  EXPECT_EQ(r.open_set->overall.unknown, 9);
  EXPECT_EQ(r.open_set->overall.known, 6);
  EXPECT_EQ(r.folds[0].details["states"].size(), 2u);  // Models of the known classes only.
}

TEST(EvaluateOpenSetTest, IsIdenticalForOneAndTwoThreads) {
  const Dataset d = OpenSetData({0, 1, 2, 0}, {0, 0, 0, 3}, 10, 34);
  ClassificationEvalOptions o = OpenSet("kfold:3", 2);
  o.threads = 1;
  eval::ClassificationResult one = EvaluateClassification(d, o);
  o.threads = 2;
  eval::ClassificationResult two = EvaluateClassification(d, o);
  // Bit-identical files but for the wall-clock times and the provenance.
  for (auto* r : {&one, &two}) {
    r->seconds.clear();
    for (auto& f : r->folds) f.seconds.clear();
    r->provenance = {};
  }
  EXPECT_EQ(io::DumpJson(eval::ToJson(one)), io::DumpJson(eval::ToJson(two)));
}

TEST(EvaluateOpenSetTest, RejectsUnsupportedRequests) {
  const Dataset d = OpenSetData({0, 1, 2}, {0, 0, 0}, 4, 35);
  EXPECT_THAT(
      InvalidArgumentMessage([&] {
        ClassificationEvalOptions o = Svm();
        o.open_set = 1;
        EvaluateClassification(d, o);
      }),
      HasSubstr("--open-set: expected --method hmm-class or imitation, found \"svm-summary\""));
  EXPECT_THAT(InvalidArgumentMessage([&] { EvaluateClassification(d, OpenSet("split", 3)); }),
              HasSubstr("the dataset has 3 classes"));
  EXPECT_THAT(InvalidArgumentMessage([&] {
                ClassificationEvalOptions o = OpenSet("split", 1);
                o.rejection_quantile = 1.0;
                EvaluateClassification(d, o);
              }),
              HasSubstr("--rejection-quantile: expected [0, 1), found 1"));
}

}  // namespace
}  // namespace apprentice::recognition
