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
#include "apprentice/core/provenance.h"
#include "apprentice/io/hhmm_file.h"
#include "apprentice/models/hmm_parameters.h"
#include "apprentice/train/sharding.h"
#include "thread_communicator.h"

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

// ---------------------------------------------------------------------------
// Fitted chains, the scaled-posterior hybrid, stretched dwells.

TEST(HhmmPrimitiveStatesTest, ParsesCountsAndFittedForms) {
  HhmmLayoutOptions l;
  ParsePrimitiveStates("5", l);
  EXPECT_EQ(l.primitive_states, 5);
  EXPECT_FALSE(l.fitted_states);
  EXPECT_EQ(PrimitiveStatesName(l), "5");
  ParsePrimitiveStates("fitted", l);
  EXPECT_EQ(l.primitive_states, 30);
  EXPECT_TRUE(l.fitted_states);
  EXPECT_EQ(PrimitiveStatesName(l), "fitted:30");
  ParsePrimitiveStates("fitted:7", l);
  EXPECT_EQ(l.primitive_states, 7);
  EXPECT_TRUE(l.fitted_states);
  for (const char* bad : {"0", "1001", "-1", "fitted:", "fitted:0", "fitted:x", "3 ", "", "fit"}) {
    EXPECT_THAT(InvalidArgumentMessage([&] { ParsePrimitiveStates(bad, l); }),
                HasSubstr("expected N (1 to 1000 production states per primitive), fitted"))
        << bad;
  }
}

// Trials of one activity "pour" = grasp (runs of exactly 20 frames) then tilt
// (runs of 5 or 15 frames: mean 10, variance 25), 2-D frames as Synthetic's.
Trials DurationTrials(int count) {
  Trials out;
  std::mt19937_64 g(11);
  for (int i = 0; i < count; ++i) {
    Runs r;
    r.runs.emplace_back("grasp", "pour", 20);
    r.runs.emplace_back("tilt", "pour", i % 2 == 0 ? 5 : 15);
    auto [l, t] = Tracks(r);
    FrameMatrix x(l.num_frames(), 2);
    for (int64_t f = 0; f < l.num_frames(); ++f) {
      x(f, 0) = (l[f] == kL.Id("grasp") ? 4.0 : 0.0) + Uniform(g) - 0.5;
      x(f, 1) = Uniform(g) - 0.5;
    }
    out.frames.push_back(std::move(x));
    out.primitives.push_back(std::move(l));
    out.activities.push_back(std::move(t));
  }
  return out;
}

TEST(HhmmRecognizerTest, FittedChainsMatchTheRunsMoments) {
  const Trials d = DurationTrials(6);
  HhmmRecognizerOptions o;
  ParsePrimitiveStates("fitted", o.layout);
  const HhmmRecognizer r = HhmmRecognizer::Fit(d.frames, d.primitives, d.activities, kL, kT, o);
  // grasp: mean 20, variance 0 -> round(400 / 20) = 20, capped at floor(0.9 * 20) = 18;
  // tilt: mean 10, variance 25 -> round(100 / 35) = 3.
  EXPECT_EQ(r.fit_report()["primitive_states"]["grasp"], 18);
  EXPECT_EQ(r.fit_report()["primitive_states"]["tilt"], 3);
  ASSERT_EQ(r.parameters().primitives.size(), 2u);
  EXPECT_EQ(r.parameters().primitives[0].num_states(), 18);
  EXPECT_EQ(r.parameters().primitives[1].num_states(), 3);
  // The cap applies too.
  ParsePrimitiveStates("fitted:2", o.layout);
  const HhmmRecognizer capped =
      HhmmRecognizer::Fit(d.frames, d.primitives, d.activities, kL, kT, o);
  EXPECT_EQ(capped.parameters().primitives[0].num_states(), 2);
  EXPECT_EQ(capped.parameters().primitives[1].num_states(), 2);
}

// The frames of `d` as the class posteriors of a classifier that is right
// with probability `p` (the rest spread evenly), one column per label of kL.
std::vector<FrameMatrix> Posteriors(const Trials& d, double p) {
  std::vector<FrameMatrix> out;
  const auto c = static_cast<Eigen::Index>(kL.size());
  for (const LabelTrack& l : d.primitives) {
    FrameMatrix q =
        FrameMatrix::Constant(l.num_frames(), c, (1.0 - p) / static_cast<double>(c - 1));
    for (int64_t t = 0; t < l.num_frames(); ++t) q(t, l[t]) = p;
    out.push_back(std::move(q));
  }
  return out;
}

TEST(HhmmRecognizerTest, ScaledPosteriorIsTheFixedClassifierWithPriorsFromTheLabels) {
  const Trials d = Synthetic(6, 8);
  const std::vector<FrameMatrix> q = Posteriors(d, 0.7);
  HhmmRecognizerOptions o;
  o.emission = ParseHhmmEmission("scaled-posterior");
  o.emission_weight = 0.5;
  o.probability_floor = 1e-4;
  o.symbol_pseudo_count = 0.0;
  ParsePrimitiveStates("fitted:3", o.layout);
  const HhmmRecognizer r = HhmmRecognizer::Fit(q, d.primitives, d.activities, kL, kT, o);
  const auto& e = std::get<models::ScaledPosteriorEmissionParameters>(r.parameters().emission);
  EXPECT_EQ(e.weight, 0.5);
  EXPECT_EQ(e.floor, 1e-4);
  // Priors: the labelled frames' class frequencies; "reach" labels no frame
  // and no primitive stands for it: a placeholder count of 1.
  Eigen::VectorXd counts = Eigen::VectorXd::Zero(kL.size());
  counts(kL.Id("reach")) = 1.0;
  for (const LabelTrack& l : d.primitives) {
    for (int64_t t = 0; t < l.num_frames(); ++t) counts(l[t]) += 1.0;
  }
  EXPECT_TRUE(e.priors.isApprox(counts / counts.sum(), 1e-12));
  // Every production state of a primitive stands for its label's column.
  size_t state = 0;
  for (const auto& p : r.parameters().primitives) {
    for (Eigen::Index k = 0; k < p.num_states(); ++k, ++state) {
      EXPECT_EQ(e.state_classes[state], kL.Id(p.label)) << p.name;
    }
  }
  EXPECT_EQ(state, e.state_classes.size());
  // A 70 %-right classifier through the grammar and durations decodes held-out trials.
  const Trials test = Synthetic(3, 9);
  const std::vector<FrameMatrix> tq = Posteriors(test, 0.7);
  for (size_t i = 0; i < tq.size(); ++i) {
    const HhmmDecoding out = r.Decode(ConstFramesView(tq[i].data(), tq[i].rows(), tq[i].cols()));
    EXPECT_GE(Agreement(out.primitives, r.primitive_labels(), test.primitives[i], kL), 0.95);
    EXPECT_GE(Agreement(out.activities, r.activity_labels(), test.activities[i], kT), 0.95);
  }
  // One column per label of L, or a clear refusal.
  const std::vector<FrameMatrix> narrow{FrameMatrix::Constant(4, 3, 1.0 / 3)};
  auto first4 = [](const LabelTrack& l) {
    return LabelTrack(std::vector<int32_t>(l.labels().begin(), l.labels().begin() + 4));
  };
  const std::vector<LabelTrack> p4{first4(d.primitives[0])}, a4{first4(d.activities[0])};
  EXPECT_THAT(InvalidArgumentMessage([&] { HhmmRecognizer::Fit(narrow, p4, a4, kL, kT, o); }),
              HasSubstr("trial 0 has 3 columns, expected 5 (one class posterior per label"));
  o.emission_weight = 0.0;
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { HhmmRecognizer::Fit(q, d.primitives, d.activities, kL, kT, o); }),
              HasSubstr("emission weight 0, expected a finite number > 0"));
}

TEST(HhmmRecognizerTest, DurationScaleStretchesEveryDwell) {
  const Trials d = Synthetic(6, 10);
  for (const char* states : {"1", "3"}) {
    HhmmRecognizerOptions o;
    ParsePrimitiveStates(states, o.layout);
    const HhmmRecognizer base =
        HhmmRecognizer::Fit(d.frames, d.primitives, d.activities, kL, kT, o);
    o.duration_scale = 4.0;
    const HhmmRecognizer stretched =
        HhmmRecognizer::Fit(d.frames, d.primitives, d.activities, kL, kT, o);
    EXPECT_EQ(stretched.fit_report()["duration_scale"], 4.0);
    const auto& b = base.parameters();
    const auto& s = stretched.parameters();
    auto check_row = [](const Eigen::MatrixXd& a0, const Eigen::VectorXd& e0,
                        const Eigen::MatrixXd& a1, const Eigen::VectorXd& e1, Eigen::Index i) {
      const double a = a0(i, i);
      const double want = std::max(0.0, 1.0 - (1.0 - a) / 4.0);
      EXPECT_NEAR(a1(i, i), want, 1e-12);
      const double factor = (1.0 - want) / (1.0 - a);
      for (Eigen::Index j = 0; j < a0.cols(); ++j) {
        if (j != i) {
          EXPECT_NEAR(a1(i, j), a0(i, j) * factor, 1e-12);
        }
      }
      EXPECT_NEAR(e1(i), e0(i) * factor, 1e-12);
    };
    for (size_t p = 0; p < b.primitives.size(); ++p) {
      const auto& p0 = b.primitives[p];
      const auto& p1 = s.primitives[p];
      if (p0.num_states() == 1) {
        EXPECT_EQ(p1.transitions, p0.transitions);
        continue;
      }
      for (Eigen::Index i = 0; i < p0.num_states(); ++i) {
        check_row(p0.transitions, p0.exit, p1.transitions, p1.exit, i);
      }
    }
    for (size_t k = 0; k < b.activities.size(); ++k) {
      const auto& k0 = b.activities[k];
      const auto& k1 = s.activities[k];
      for (size_t slot = 0; slot < k0.slots.size(); ++slot) {
        const auto i = static_cast<Eigen::Index>(slot);
        if (b.primitives[static_cast<size_t>(k0.slots[slot])].num_states() == 1) {
          check_row(k0.transitions, k0.end, k1.transitions, k1.end, i);
        } else {
          // A chain primitive's slot self-transition is a new instance: unchanged.
          EXPECT_EQ(k1.transitions.row(i), k0.transitions.row(i));
        }
      }
    }
    // The top level and the emission stay.
    EXPECT_EQ(s.top.transitions, b.top.transitions);
  }
  HhmmRecognizerOptions o;
  o.duration_scale = 0.0;
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { HhmmRecognizer::Fit(d.frames, d.primitives, d.activities, kL, kT, o); }),
              HasSubstr("duration scale 0, expected a finite number > 0"));
}

// ---------------------------------------------------------------------------
// Distributed fits (docs/distributed.md).

// The model file's text (every double's digits) without provenance.
std::string ModelText(const HhmmRecognizer& r) {
  return io::HhmmModelToJson(r.parameters(), Provenance{}).dump();
}

// The trials rank `rank` of `ranks` holds (train::ShardOf); the others are
// placeholders of no frames and no labels.
Trials Held(const Trials& t, int rank, int ranks) {
  const train::Shard shard = train::ShardOf(t.frames.size(), rank, ranks);
  Trials held;
  for (size_t i = 0; i < t.frames.size(); ++i) {
    const bool own = i >= shard.begin && i < shard.end;
    held.frames.push_back(own ? t.frames[i] : FrameMatrix(0, t.frames[i].cols()));
    held.primitives.push_back(own ? t.primitives[i] : LabelTrack());
    held.activities.push_back(own ? t.activities[i] : LabelTrack());
  }
  return held;
}

TEST(HhmmRecognizerTest, ShardedTrialsGiveTheOneProcessModelForAnyProcessCount) {
  // 70 trials (64 chunks, some of two), each rank holding only its chunks'
  // trials (the others placeholders of no frames and no labels): the estimate
  // from labels, the starts and EM are the one-process bits for 1 to 5 ranks,
  // for every kind of emission.
  const Trials d = Synthetic(70, 21);
  Trials symbols = d, channels = d;
  for (size_t i = 0; i < d.frames.size(); ++i) {
    const Eigen::Index n = d.frames[i].rows();
    symbols.frames[i].resize(n, 1);
    channels.frames[i].resize(n, 2);
    for (Eigen::Index t = 0; t < n; ++t) {
      symbols.frames[i](t, 0) = d.primitives[i][t];
      channels.frames[i](t, 0) = d.primitives[i][t];
      channels.frames[i](t, 1) = std::floor(d.frames[i](t, 0) + 5.0);
    }
  }
  Trials posteriors = d;
  posteriors.frames = Posteriors(d, 0.7);
  struct Case {
    const Trials* trials;
    std::string emission, states;
    int iterations;
  };
  const std::vector<Case> cases = {{&d, "gaussian-diag", "2", 2},
                                   {&d, "gmm-diag:2", "1", 1},
                                   {&d, "gaussian-full", "fitted:3", 0},
                                   {&d, "gmm-full:2", "2", 0},
                                   {&symbols, "categorical", "1", 1},
                                   {&channels, "product-categorical", "2", 1},
                                   {&symbols, "classifier-posterior", "1", 0},
                                   {&posteriors, "scaled-posterior", "1", 1}};
  for (const Case& c : cases) {
    HhmmRecognizerOptions o;
    o.emission = ParseHhmmEmission(c.emission);
    ParsePrimitiveStates(c.states, o.layout);
    o.iterations = c.iterations;
    const Trials& t = *c.trials;
    const std::string alone =
        ModelText(HhmmRecognizer::Fit(t.frames, t.primitives, t.activities, kL, kT, o));
    for (int ranks = 1; ranks <= 5; ++ranks) {
      const auto texts = OnRanks<std::string>(ranks, [&](Communicator& comm) {
        const Trials held = Held(t, comm.rank(), ranks);
        HhmmRecognizerOptions spread = o;
        spread.communicator = &comm;
        return ModelText(
            HhmmRecognizer::Fit(held.frames, held.primitives, held.activities, kL, kT, spread));
      });
      for (const std::string& text : texts) {
        EXPECT_EQ(text, alone) << c.emission << " on " << ranks << " ranks";
      }
    }
    // Every trial on every rank: each still takes its own chunks only.
    const auto full = OnRanks<std::string>(3, [&](Communicator& comm) {
      HhmmRecognizerOptions spread = o;
      spread.communicator = &comm;
      return ModelText(HhmmRecognizer::Fit(t.frames, t.primitives, t.activities, kL, kT, spread));
    });
    for (const std::string& text : full) EXPECT_EQ(text, alone) << c.emission << " unsharded";
  }
  // A frame that is no symbol in trial 50 (rank 2 of 3): every rank throws
  // the one-process error.
  Trials bad = symbols;
  bad.frames[50](3, 0) = 1.5;
  HhmmRecognizerOptions o;
  o.emission = ParseHhmmEmission("categorical");
  const std::string message = InvalidArgumentMessage(
      [&] { HhmmRecognizer::Fit(bad.frames, bad.primitives, bad.activities, kL, kT, o); });
  ASSERT_THAT(message, HasSubstr("trial 50 frame 3 column 0 is 1.5"));
  const auto messages = OnRanks<std::string>(3, [&](Communicator& comm) {
    HhmmRecognizerOptions spread = o;
    spread.communicator = &comm;
    return InvalidArgumentMessage(
        [&] { HhmmRecognizer::Fit(bad.frames, bad.primitives, bad.activities, kL, kT, spread); });
  });
  for (const std::string& m : messages) EXPECT_EQ(m, message);
}

}  // namespace
}  // namespace apprentice::recognition
