// SPDX-License-Identifier: Apache-2.0
#include "apprentice/recognition/hhmm_recognizer.h"
#include "test_util.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"

namespace apprentice::recognition {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Level 1 (L): primitives; level 2 (T): activities. "R" is both: a free primitive.
const LabelVocabulary kL({"reach", "grasp", "tilt", "lift", "R"});
const LabelVocabulary kT({"pour", "drink", "R", "unused"});

// Tracks from runs of (L label, T label, frames).
struct Runs {
  std::vector<std::tuple<std::string, std::string, int>> runs;
};
std::pair<LabelTrack, LabelTrack> Tracks(const Runs& r) {
  std::vector<int32_t> l, t;
  for (const auto& [pl, al, n] : r.runs) {
    for (int i = 0; i < n; ++i) {
      l.push_back(pl.empty() ? kUnlabelled : kL.Id(pl));
      t.push_back(al.empty() ? kUnlabelled : kT.Id(al));
    }
  }
  return {LabelTrack(l), LabelTrack(t)};
}

struct Trials {
  std::vector<FrameMatrix> frames;
  std::vector<LabelTrack> primitives, activities;
};

// A uniform draw in [0, 1) from the top 53 bits (the same on every platform).
double Uniform(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// Trials R, pour|drink, R, drink|pour, R: pour = grasp tilt, drink = grasp
// lift tilt (grasp and tilt under both), 2-D frames around one mean per L
// label with uniform noise of +/-0.5.
Trials Synthetic(int count, uint64_t seed) {
  const std::vector<std::pair<double, double>> means = {
      {0, 0}, {4, 0}, {4, 4}, {0, 4}, {-4, 0}};  // by L id
  std::mt19937_64 g(seed);
  Trials out;
  for (int i = 0; i < count; ++i) {
    const bool pour_first = i % 2 == 0;
    Runs r;
    auto add = [&](const std::string& l, const std::string& t) {
      r.runs.emplace_back(l, t, 6 + static_cast<int>(Uniform(g) * 8));
    };
    add("R", "R");
    for (int part = 0; part < 2; ++part) {
      if (pour_first == (part == 0)) {
        add("grasp", "pour");
        add("tilt", "pour");
      } else {
        add("grasp", "drink");
        add("lift", "drink");
        add("tilt", "drink");
      }
      add("R", "R");
    }
    auto [l, t] = Tracks(r);
    FrameMatrix x(l.num_frames(), 2);
    for (int64_t f = 0; f < l.num_frames(); ++f) {
      const auto& m = means[static_cast<size_t>(l[f])];
      x(f, 0) = m.first + Uniform(g) - 0.5;
      x(f, 1) = m.second + Uniform(g) - 0.5;
    }
    out.frames.push_back(std::move(x));
    out.primitives.push_back(std::move(l));
    out.activities.push_back(std::move(t));
  }
  return out;
}

// Names by L label of the level-1 output and T of level 2.
double Agreement(const LabelTrack& decoded, const LabelVocabulary& decoded_names,
                 const LabelTrack& truth, const LabelVocabulary& truth_names) {
  int64_t same = 0;
  for (int64_t t = 0; t < truth.num_frames(); ++t) {
    same += decoded_names.Name(decoded[t]) == truth_names.Name(truth[t]) ? 1 : 0;
  }
  return static_cast<double>(same) / static_cast<double>(truth.num_frames());
}

// ---------------------------------------------------------------------------
// Structure from labels.

TEST(HhmmLayoutTest, FreePrimitivesAutoSharingAndCopies) {
  const Trials d = Synthetic(4, 1);
  const HhmmLayout a = HhmmLayoutFromLabels(d.primitives, d.activities, kL, kT);
  // Activities with frames, in T order; "unused" has none.
  EXPECT_THAT(a.activity_names, ElementsAre("pour", "drink", "R"));
  EXPECT_THAT(a.free, ElementsAre(false, false, true));
  // grasp and tilt are under two activities: shared, one primitive each.
  EXPECT_THAT(a.primitive_names, ElementsAre("grasp", "tilt", "lift", "R"));
  EXPECT_THAT(a.shared, ElementsAre(true, true, false, false));
  EXPECT_THAT(a.slots[0], ElementsAre(0, 1));
  EXPECT_THAT(a.slots[1], ElementsAre(0, 1, 2));
  EXPECT_THAT(a.slots[2], ElementsAre(3));
  // Only grasp listed: tilt becomes one primitive per activity.
  const HhmmLayout b = HhmmLayoutFromLabels(d.primitives, d.activities, kL, kT,
                                            {.auto_shared = false, .shared = {"grasp"}});
  EXPECT_THAT(b.primitive_names, ElementsAre("grasp", "tilt@pour", "tilt@drink", "lift", "R"));
  EXPECT_THAT(b.primitive_labels, ElementsAre("grasp", "tilt", "tilt", "lift", "R"));
  EXPECT_THAT(b.shared, ElementsAre(true, false, false, false, false));
  EXPECT_THAT(b.slots[0], ElementsAre(0, 1));
  EXPECT_THAT(b.slots[1], ElementsAre(0, 2, 3));
  // None shared.
  const HhmmLayout c =
      HhmmLayoutFromLabels(d.primitives, d.activities, kL, kT, {.auto_shared = false});
  EXPECT_THAT(c.primitive_names,
              ElementsAre("grasp@pour", "grasp@drink", "tilt@pour", "tilt@drink", "lift", "R"));
}

TEST(HhmmLayoutTest, ExplainsWhatItRefuses) {
  const Trials d = Synthetic(2, 2);
  EXPECT_THAT(InvalidArgumentMessage([&] {
                HhmmLayoutFromLabels(d.primitives, d.activities, kL, kT,
                                     {.auto_shared = false, .shared = {"G1"}});
              }),
              HasSubstr("shared primitive \"G1\" is no label of the primitive level"));
  // A free primitive's frames must carry its own label.
  auto [l, t] = Tracks({{{"R", "R", 3}, {"grasp", "R", 2}}});
  const std::vector<LabelTrack> ls{l}, ts{t};
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLayoutFromLabels(ls, ts, kL, kT); }),
              HasSubstr("activity \"R\" is named like a primitive, so it is a free primitive"));
  // Nothing labelled at both levels.
  auto [l2, t2] = Tracks({{{"grasp", "", 3}, {"", "pour", 2}}});
  const std::vector<LabelTrack> ls2{l2}, ts2{t2};
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLayoutFromLabels(ls2, ts2, kL, kT); }),
              HasSubstr("no frame is labelled at both levels"));
  const std::vector<LabelTrack> two{l, l};
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLayoutFromLabels(two, ts2, kL, kT); }),
              HasSubstr("2 primitive tracks and 1 activity tracks"));
  const std::vector<LabelTrack> shorter{LabelTrack(std::vector<int32_t>{0, 0})};
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmLayoutFromLabels(shorter, ts2, kL, kT); }),
              HasSubstr("trial 0: 2 primitive labels and 5 activity labels"));
}

TEST(HhmmEmissionTest, ParsesTheKinds) {
  EXPECT_EQ(ParseHhmmEmission("gaussian-diag").kind, 1u);
  EXPECT_EQ(ParseHhmmEmission("gmm-full:3").components, 3);
  EXPECT_EQ(ParseHhmmEmission("categorical").kind, 0u);
  for (const char* bad : {"gmm-diag", "gmm-diag:0", "gaussian-diag:2", "gmm-diag:x", "svm"}) {
    EXPECT_THAT(InvalidArgumentMessage([&] { ParseHhmmEmission(bad); }),
                HasSubstr("expected gaussian-diag, gaussian-full, gmm-diag:K"))
        << bad;
  }
}

// ---------------------------------------------------------------------------
// Fitting and decoding.

TEST(HhmmRecognizerTest, RecoversBothLevelsOfHeldOutTrials) {
  const Trials train = Synthetic(8, 3);
  const Trials test = Synthetic(4, 4);
  for (const bool semi : {false, true}) {
    HhmmRecognizerOptions o;
    o.primitive_level = "primitive";
    o.activity_level = "activity";
    o.iterations = 3;
    o.semi_supervised = semi;
    // Maximum likelihood, so that EM's trace cannot fall (pseudo-counts make
    // it a MAP estimate, whose likelihood may).
    o.transition_pseudo_count = 0.0;
    const HhmmRecognizer r =
        HhmmRecognizer::Fit(train.frames, train.primitives, train.activities, kL, kT, o);
    // EM never lowers the likelihood.
    const auto& trace = r.fit_report()["em"]["log_likelihoods"];
    for (size_t k = 1; k < trace.size(); ++k) {
      EXPECT_GE(trace[k].get<double>(), trace[k - 1].get<double>() - 1e-9) << k << " " << semi;
    }
    for (size_t i = 0; i < test.frames.size(); ++i) {
      const FrameMatrix& x = test.frames[i];
      const HhmmDecoding d = r.Decode(ConstFramesView(x.data(), x.rows(), x.cols()));
      EXPECT_GE(Agreement(d.primitives, r.primitive_labels(), test.primitives[i], kL), 0.95);
      EXPECT_GE(Agreement(d.activities, r.activity_labels(), test.activities[i], kT), 0.95);
      EXPECT_NEAR(d.log_likelihood, r.LogLikelihood(ConstFramesView(x.data(), x.rows(), x.cols())),
                  1e-9 * std::abs(d.log_likelihood));
      EXPECT_LE(d.path_log_probability, d.log_likelihood + 1e-9 * std::abs(d.log_likelihood));
      // Posteriors sum to 1 per frame at both levels.
      for (Eigen::Index t = 0; t < x.rows(); ++t) {
        EXPECT_NEAR(d.primitive_posteriors.row(t).sum(), 1.0, 1e-9);
        EXPECT_NEAR(d.activity_posteriors.row(t).sum(), 1.0, 1e-9);
      }
    }
  }
}

TEST(HhmmRecognizerTest, CopiesDecodeToTheirLabelAndParametersRebuildTheSameRecogniser) {
  const Trials train = Synthetic(6, 5);
  HhmmRecognizerOptions o;
  o.layout = {.auto_shared = false, .shared = {"grasp"}, .primitive_states = 2};
  const HhmmRecognizer r =
      HhmmRecognizer::Fit(train.frames, train.primitives, train.activities, kL, kT, o);
  EXPECT_EQ(r.parameters().primitives.size(), 5u);
  // Level 1 has the L labels, not the copies.
  EXPECT_THAT(r.primitive_labels().names(), ElementsAre("grasp", "tilt", "lift", "R"));
  EXPECT_EQ(r.parameters().num_production_states(), 10);
  const HhmmRecognizer again(r.parameters());
  const FrameMatrix& x = train.frames[0];
  const ConstFramesView v(x.data(), x.rows(), x.cols());
  EXPECT_EQ(again.Decode(v).primitives, r.Decode(v).primitives);
  EXPECT_EQ(again.Decode(v).activities, r.Decode(v).activities);
  EXPECT_GE(Agreement(r.Decode(v).primitives, r.primitive_labels(), train.primitives[0], kL), 0.9);
  // Another frame width is refused.
  const FrameMatrix wide = FrameMatrix::Zero(4, 3);
  EXPECT_THAT(InvalidArgumentMessage([&] { r.Decode(ConstFramesView(wide.data(), 4, 3)); }),
              HasSubstr("the trial has 3 columns, expected 2"));
}

TEST(HhmmRecognizerTest, DiscreteFramesAreSymbols) {
  // Symbols: the L id of each frame, so a categorical emission separates them.
  Trials d = Synthetic(6, 6);
  for (size_t i = 0; i < d.frames.size(); ++i) {
    FrameMatrix s(d.frames[i].rows(), 1);
    for (Eigen::Index t = 0; t < s.rows(); ++t) s(t, 0) = d.primitives[i][t];
    d.frames[i] = s;
  }
  HhmmRecognizerOptions o;
  o.emission = ParseHhmmEmission("categorical");
  const HhmmRecognizer r = HhmmRecognizer::Fit(d.frames, d.primitives, d.activities, kL, kT, o);
  const FrameMatrix& x = d.frames[1];
  const HhmmDecoding out = r.Decode(ConstFramesView(x.data(), x.rows(), 1));
  EXPECT_EQ(Agreement(out.primitives, r.primitive_labels(), d.primitives[1], kL), 1.0);
  FrameMatrix bad = x;
  bad(2, 0) = 1.5;
  EXPECT_THAT(InvalidArgumentMessage([&] { r.Decode(ConstFramesView(bad.data(), bad.rows(), 1)); }),
              HasSubstr("frame 2 column 0 is 1.5, expected a symbol"));
}

TEST(HhmmRecognizerTest, RefusesMismatchedInput) {
  const Trials d = Synthetic(2, 7);
  HhmmRecognizerOptions o;
  const std::vector<FrameMatrix> one{d.frames[0]};
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { HhmmRecognizer::Fit(one, d.primitives, d.activities, kL, kT, o); }),
              HasSubstr("1 feature trials and 2 label tracks"));
  o.iterations = -1;
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { HhmmRecognizer::Fit(d.frames, d.primitives, d.activities, kL, kT, o); }),
              HasSubstr("-1 EM iterations"));
}

}  // namespace
}  // namespace apprentice::recognition
