// SPDX-License-Identifier: Apache-2.0
// Tests of the per-object operation models (seed 003 section 3.2.1-section 3.2.3): the
// recordings they are trained on (recording.h), training, settings, single
// operation recognition computed by hand, leave-one-out confusion against
// brute-force re-training, thread-count independence, and the JSON forms.

#include "apprentice/pbd/object_model.h"

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/pbd/recording.h"
#include "apprentice/primitives/streams.h"

namespace apprentice::pbd {
namespace {

using Sym = std::vector<int32_t>;

PrimitiveRecording Rec(std::string id, const std::map<std::string, Sym>& variables) {
  PrimitiveRecording r;
  r.id = std::move(id);
  for (const auto& [name, symbols] : variables) {
    SymbolSequence s;
    s.symbols = symbols;
    for (size_t t = 0; t < symbols.size(); ++t) s.times.push_back(0.15 * static_cast<double>(t));
    r.variables[name] = std::move(s);
  }
  return r;
}

// ---------------------------------------------------------------------------
// recording.h

TEST(RecordingTest, VariableLookupNamesThePresentVariables) {
  const PrimitiveRecording r = Rec("d7", {{"hand_z", {1}}, {"demo_short", {2}}});
  EXPECT_EQ(r.variable("hand_z").symbols, Sym{1});
  EXPECT_EQ(testing::InvalidArgumentMessage([&] { r.variable("hand_xyz"); }),
            "recording d7: variable \"hand_xyz\": expected one of: demo_short, hand_z");
}

TEST(RecordingTest, DefaultModelVariablesAreTheSeedsEight) {
  // Seed 003 section 4's list, each with a fixed vocabulary.
  const std::vector<std::string> expected = {
      "hand_xyz",       "hand_z",          "hand_rotation", "hand_orientation",
      "finger_bending", "finger_pressure", "demo_long",     "demo_short"};
  EXPECT_EQ(DefaultModelVariables(), expected);
  for (const auto& v : DefaultModelVariables()) {
    EXPECT_GT(primitives::VariableVocabulary(v).size(), 1) << v;
  }
}

TEST(RecordingTest, ToRecordingKeepsEventsAndHandPositions) {
  primitives::PrimitiveStreams streams;
  primitives::PrimitiveStream z;
  z.name = "hand_z";
  z.events = {{.frame = 0, .time = 10.0, .symbol = 0}, {.frame = 9, .time = 10.3, .symbol = 2}};
  primitives::PrimitiveStream g;
  g.name = "hand_gesture";
  g.events = {{.frame = 0, .time = 10.0, .symbol = 1}};
  streams.streams = {z, g};
  primitives::SampledHand hand;
  hand.frames = {0, 4, 9};
  hand.times = {10.0, 10.15, 10.3};
  hand.samples.position.resize(3, 3);
  hand.samples.position << 0, 0, 1, 0.5, 0, 1, 0.5, 0.25, 0.75;
  const PrimitiveRecording r = ToRecording("d1", "s2", streams, hand);
  EXPECT_EQ(r.id, "d1");
  EXPECT_EQ(r.subject, "s2");
  EXPECT_EQ(r.variable("hand_z").symbols, (Sym{0, 2}));
  EXPECT_EQ(r.variable("hand_z").times, (std::vector<double>{10.0, 10.3}));
  EXPECT_EQ(r.variable("hand_gesture").symbols, Sym{1});
  EXPECT_EQ(r.hand_times, hand.times);
  ASSERT_EQ(r.hand_positions.size(), 3u);
  EXPECT_EQ(r.hand_positions[2], Eigen::Vector3d(0.5, 0.25, 0.75));
  EXPECT_EQ(r.start_s, 10.0);
  EXPECT_EQ(r.end_s, 10.3);
  hand.samples.position.resize(2, 3);
  EXPECT_THROW(ToRecording("d1", "s2", streams, hand), InvalidArgument);
}

TEST(RecordingTest, ToRecordingOfExtractedPrimitives) {
  // 3 s at 30 Hz: the hand rises and the fingers close, so several variables
  // change; each variable's sequence must be its stream's Symbols().
  const primitives::ChannelMap m;
  std::vector<Channel> glove, tracker;
  for (const auto& n : m.bend) glove.push_back({n, ""});
  for (const auto& n : m.pressure) glove.push_back({n, ""});
  for (const auto& n : m.quaternion) glove.push_back({n, ""});
  for (const auto& n : m.position) tracker.push_back({n, ""});
  const int frames = 90;
  FrameMatrix gf = FrameMatrix::Zero(frames, 14), pf = FrameMatrix::Zero(frames, 3);
  for (int t = 0; t < frames; ++t) {
    for (int f = 0; f < 5; ++f) gf(t, f) = t < 45 ? 0.0 : 90.0;
    gf(t, 10) = 1;
    pf(t, 2) = 0.3 * t / frames;
  }
  Demonstration d;
  d.id = "rise";
  d.streams.emplace_back("glove", TimeSeries::WithRate(gf, glove, 30.0));
  d.streams.emplace_back("tracker", TimeSeries::WithRate(pf, tracker, 30.0));
  const primitives::StreamOptions options;
  const primitives::PrimitiveStreams streams =
      primitives::ExtractPrimitives(d, primitives::Thresholds{}, options);
  const primitives::SampledHand hand = primitives::SampleHand(d, options);
  const PrimitiveRecording r = ToRecording("rise", "", streams, hand);
  for (const auto& s : streams.streams) {
    EXPECT_EQ(r.variable(s.name).symbols, s.Symbols()) << s.name;
    ASSERT_EQ(r.variable(s.name).times.size(), s.events.size());
  }
  for (const auto& v : DefaultModelVariables()) EXPECT_GT(r.variable(v).size(), 0u) << v;
  ASSERT_EQ(r.hand_positions.size(), hand.times.size());
  EXPECT_EQ(r.hand_positions.back().z(), hand.samples.position(hand.samples.size() - 1, 2));
  EXPECT_EQ(r.start_s, 0.0);
  EXPECT_GE(r.end_s, hand.times.back());
}

// ---------------------------------------------------------------------------
// The hand-computed two-operation example
//
// Operations G and P, variables demo_short (V = 3) and hand_contact (V = 2),
// order 1, alpha = 0.1. G's two demonstrations: demo_short [1,2], hand_contact
// [0,1]; P's two: demo_short [2,1], hand_contact [1,0]. Test recording:
// demo_short [1,2], hand_contact [1,0].
//   demo_short under G: P(1|B) = 2.1/2.3, P(2|1) = 2.1/2.3 -> P_bar = 2.1/2.3.
//   demo_short under P: P(1|B) = 0.1/2.3, context 1 unseen -> 1/3:
//     P_bar = sqrt(0.1/2.3 * 1/3).
//   hand_contact under G: P(1|B) = 0.1/2.2, context 1 unseen -> 1/2:
//     P_bar = sqrt(0.1/2.2 * 1/2).
//   hand_contact under P: P(1|B) = P(0|1) = 2.1/2.2 -> P_bar = 2.1/2.2.

const double kShortG = 2.1 / 2.3;
const double kShortP = std::sqrt(0.1 / 2.3 / 3);
const double kContactG = std::sqrt(0.1 / 2.2 / 2);
const double kContactP = 2.1 / 2.2;

ObjectModel HandExample() {
  TrainOptions o;
  o.variables = {"demo_short", "hand_contact"};
  o.initial_order = 1;
  return ObjectModel::Train("bottle", {"G", "P"},
                            {{Rec("g1", {{"demo_short", {1, 2}}, {"hand_contact", {0, 1}}}),
                              Rec("g2", {{"demo_short", {1, 2}}, {"hand_contact", {0, 1}}})},
                             {Rec("p1", {{"demo_short", {2, 1}}, {"hand_contact", {1, 0}}}),
                              Rec("p2", {{"demo_short", {2, 1}}, {"hand_contact", {1, 0}}})}},
                            o);
}

ObjectModel Weighted(const ObjectModel& m, double w0, double w1) {
  return m.WithSettings({{.variable = "demo_short", .order = 1, .weight = w0},
                         {.variable = "hand_contact", .order = 1, .weight = w1}});
}

TEST(RecogniseOperationTest, HandComputedScores) {
  const ObjectModel m = HandExample();
  const PrimitiveRecording test = Rec("t", {{"demo_short", {1, 2}}, {"hand_contact", {1, 0}}});
  // Equal weights: G = (0.913 + 0.151)/2 = 0.532, P = (0.120 + 0.955)/2 = 0.537.
  OperationScores s = RecogniseOperation(m, test);
  ASSERT_EQ(s.scores.size(), 2u);
  EXPECT_NEAR(s.scores[0], 0.5 * (kShortG + kContactG), 1e-12);
  EXPECT_NEAR(s.scores[1], 0.5 * (kShortP + kContactP), 1e-12);
  EXPECT_EQ(s.best, 1);
  EXPECT_EQ(s.runner_up, 0);
  EXPECT_NEAR(s.margin, s.scores[1] - s.scores[0], 1e-15);
  // Weights 3:1 favour demo_short: G = 0.75*0.913 + 0.25*0.151 = 0.722 beats
  // P = 0.75*0.120 + 0.25*0.955 = 0.329.
  s = RecogniseOperation(Weighted(m, 3, 1), test);
  EXPECT_NEAR(s.scores[0], 0.75 * kShortG + 0.25 * kContactG, 1e-12);
  EXPECT_NEAR(s.scores[1], 0.75 * kShortP + 0.25 * kContactP, 1e-12);
  EXPECT_EQ(s.best, 0);
  // Weights 1:3: G = 0.341, P = 0.746.
  s = RecogniseOperation(Weighted(m, 1, 3), test);
  EXPECT_NEAR(s.scores[0], 0.25 * kShortG + 0.75 * kContactG, 1e-12);
  EXPECT_EQ(s.best, 1);
}

TEST(RecogniseOperationTest, VariablesWithoutSymbolsAreSkipped) {
  const ObjectModel m = Weighted(HandExample(), 1, 3);
  // hand_contact empty: demo_short alone, its weight renormalised to 1.
  const OperationScores s =
      RecogniseOperation(m, Rec("t", {{"demo_short", {1, 2}}, {"hand_contact", {}}}));
  EXPECT_NEAR(s.scores[0], kShortG, 1e-12);
  EXPECT_NEAR(s.scores[1], kShortP, 1e-12);
  EXPECT_EQ(s.best, 0);
  // Only a weight-0 variable has symbols: no information, every score 0.
  const OperationScores z = RecogniseOperation(
      Weighted(HandExample(), 0, 1), Rec("t", {{"demo_short", {1, 2}}, {"hand_contact", {}}}));
  EXPECT_EQ(z.scores, (std::vector<double>{0, 0}));
  EXPECT_EQ(z.best, 0);
  EXPECT_EQ(z.margin, 0);
  APPRENTICE_EXPECT_THROW_WITH(
      RecogniseOperation(m, Rec("e", {{"demo_short", {}}, {"hand_contact", {}}})), InvalidArgument,
      "recording e: expected at least one symbol in a modelled variable");
  APPRENTICE_EXPECT_THROW_WITH(RecogniseOperation(m, Rec("x", {{"demo_short", {1}}})),
                               InvalidArgument, "variable \"hand_contact\"");
  APPRENTICE_EXPECT_THROW_WITH(
      RecogniseOperation(m, Rec("y", {{"demo_short", {1, 3}}, {"hand_contact", {0}}})),
      InvalidArgument,
      "recording y, variable demo_short: symbol at position 1: expected an id in [0, 3), found 3");
}

TEST(RecogniseOperationTest, TiesGoToTheLowestIndexAndOneOperationHasNoRunnerUp) {
  const ObjectModel m = ObjectModel::Train(
      "o", {"A", "B"}, {{Rec("a", {{"demo_short", {0}}})}, {Rec("b", {{"demo_short", {0}}})}},
      {.variables = {"demo_short"}});
  const OperationScores s = RecogniseOperation(m, Rec("t", {{"demo_short", {0, 1}}}));
  EXPECT_EQ(s.scores[0], s.scores[1]);
  EXPECT_EQ(s.best, 0);
  EXPECT_EQ(s.runner_up, 1);
  const ObjectModel one = ObjectModel::Train("o", {"A"}, {{Rec("a", {{"demo_short", {0}}})}},
                                             {.variables = {"demo_short"}});
  const OperationScores t = RecogniseOperation(one, Rec("t", {{"demo_short", {0}}}));
  EXPECT_EQ(t.best, 0);
  EXPECT_EQ(t.runner_up, -1);
  EXPECT_EQ(t.margin, 0);
}

// ---------------------------------------------------------------------------
// Training and settings

TEST(ObjectModelTest, TrainCountsEveryOrderOfEveryVariable) {
  const ObjectModel m = HandExample();
  EXPECT_EQ(m.object(), "bottle");
  EXPECT_EQ(m.operations(), (std::vector<std::string>{"G", "P"}));
  EXPECT_EQ(m.num_operations(), 2);
  EXPECT_EQ(m.variables(), (std::vector<std::string>{"demo_short", "hand_contact"}));
  for (const auto& s : m.settings()) {
    EXPECT_EQ(s.order, 1);
    EXPECT_EQ(s.weight, 1.0);
  }
  for (int order = 1; order <= 3; ++order) {
    const std::vector<std::vector<int32_t>> g = {{1, 2}, {1, 2}};
    EXPECT_EQ(m.markov(0, 0, order), MarkovModel::Fit(order, 3, g)) << order;
    const std::vector<std::vector<int32_t>> p = {{1, 0}, {1, 0}};
    EXPECT_EQ(m.markov(1, 1, order), MarkovModel::Fit(order, 2, p)) << order;
  }
  // The default: seed 003 section 4's variables at order 2.
  const ObjectModel d = ObjectModel::Train("o", {"A"},
                                           {{Rec("a", {{"hand_xyz", {0}},
                                                       {"hand_z", {0}},
                                                       {"hand_rotation", {0}},
                                                       {"hand_orientation", {0}},
                                                       {"finger_bending", {0}},
                                                       {"finger_pressure", {0}},
                                                       {"demo_long", {310}},
                                                       {"demo_short", {0}}})}});
  EXPECT_EQ(d.variables(), DefaultModelVariables());
  EXPECT_EQ(d.settings()[0].order, 2);
  EXPECT_EQ(d.markov(0, 6, 2).vocabulary_size(),
            primitives::VariableVocabulary("demo_long").size());
}

// A set-up's demo_long merges fewer variables than the default list
// (primitives::MergedVariables): its models' V is the set-up's vocabulary
// size, and the Lidstone estimate spreads alpha over those V symbols only.
TEST(ObjectModelTest, TrainUsesTheSetUpsVocabularySizes) {
  primitives::StreamOptions glove;
  glove.sensors = {.glove = true, .orientation = true, .position = false};
  const int32_t v = primitives::DemoLongVocabulary(primitives::MergedVariables(glove)).size();
  ASSERT_EQ(v,
            177);  // hand_rotation 125 + hand_orientation 7 + bending 21 + pressure 21 + gesture 3
  const TrainOptions o{.variables = {"demo_long", "hand_gesture"},
                       .vocabulary_sizes = {{"demo_long", v}}};
  const PrimitiveRecording a = Rec("a", {{"demo_long", {0, 176, 3}}, {"hand_gesture", {0, 2}}});
  const ObjectModel m = ObjectModel::Train("o", {"A"}, {{a}}, o);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_EQ(m.markov(0, 0, k).vocabulary_size(), v) << k;
    EXPECT_EQ(m.markov(0, 1, k).vocabulary_size(), 3) << k;  // not named: its fixed vocabulary
  }
  EXPECT_EQ(ModelVocabularySize(o.vocabulary_sizes, "demo_long"), v);
  EXPECT_EQ(ModelVocabularySize({}, "demo_long"), 311);
  // A symbol outside the set-up's vocabulary (an id of the default list) is refused.
  APPRENTICE_EXPECT_THROW_WITH(
      ObjectModel::Train("o", {"A"}, {{Rec("b", {{"demo_long", {177}}, {"hand_gesture", {0}}})}},
                         o),
      InvalidArgument,
      "recording b, variable demo_long: symbol at position 0: expected an id in [0, 177), found "
      "177");
}

// log P by brute force: the order-1 Lidstone estimate counted from the
// training sequences by hand, (c(ctx, s) + alpha) / (c(ctx) + alpha*V), BEGIN
// padded, over the reduced vocabulary V = 4 of a tiny demo_long.
TEST(ObjectModelTest, LikelihoodIsTheSmoothedCountOverTheReducedVocabulary) {
  const std::vector<Sym> train = {{0, 1, 0, 2}, {1, 1, 0}};
  const Sym probe = {0, 2, 1, 3};
  constexpr double kAlpha = 0.1;
  const auto brute = [&](int32_t v) {
    const int32_t begin = v;  // a context id no symbol has
    std::map<std::pair<int32_t, int32_t>, double> pair;
    std::map<int32_t, double> context;
    for (const Sym& x : train) {
      int32_t prev = begin;
      for (int32_t s : x) {
        ++pair[{prev, s}];
        ++context[prev];
        prev = s;
      }
    }
    double log_p = 0;
    int32_t prev = begin;
    for (int32_t s : probe) {
      log_p += std::log((pair[{prev, s}] + kAlpha) / (context[prev] + kAlpha * v));
      prev = s;
    }
    return log_p;
  };
  std::vector<PrimitiveRecording> demos;
  for (size_t i = 0; i < train.size(); ++i) {
    demos.push_back(Rec("d" + std::to_string(i), {{"demo_long", train[i]}}));
  }
  const auto score = [&](std::map<std::string, int32_t> sizes) {
    const ObjectModel m = ObjectModel::Train("o", {"A"}, {demos},
                                             {.markov = {.smoothing = kAlpha},
                                              .variables = {"demo_long"},
                                              .initial_order = 1,
                                              .vocabulary_sizes = std::move(sizes)});
    EXPECT_NEAR(m.markov(0, 0, 1).LogLikelihood(probe), brute(m.markov(0, 0, 1).vocabulary_size()),
                1e-12);
    return RecogniseOperation(m, Rec("t", {{"demo_long", probe}})).scores[0];
  };
  const double reduced = score({{"demo_long", 4}});
  EXPECT_NEAR(reduced, std::exp(brute(4) / 4.0), 1e-12);
  // The default list's 311 symbols give another (lower) likelihood: alpha
  // spread over symbols the set-up never produces.
  const double full = score({});
  EXPECT_NEAR(full, std::exp(brute(311) / 4.0), 1e-12);
  EXPECT_LT(full, reduced);
}

TEST(ObjectModelTest, TrainRejectsBadInput) {
  const TrainOptions o{.variables = {"demo_short"}};
  const auto a = Rec("a", {{"demo_short", {0}}});
  EXPECT_THROW(ObjectModel::Train("o", {}, {}, o), InvalidArgument);
  APPRENTICE_EXPECT_THROW_WITH(ObjectModel::Train("o", {"A", "A"}, {{a}, {a}}, o), InvalidArgument,
                               "found \"A\" twice");
  APPRENTICE_EXPECT_THROW_WITH(ObjectModel::Train("o", {"A", "B"}, {{a}}, o), InvalidArgument,
                               "expected one list per operation (2), found 1");
  APPRENTICE_EXPECT_THROW_WITH(ObjectModel::Train("o", {"A", "B"}, {{a}, {}}, o), InvalidArgument,
                               "operation B: expected at least one demonstration");
  EXPECT_THROW(ObjectModel::Train("o", {"A"}, {{a}}, {.variables = {"demo_short", "demo_short"}}),
               InvalidArgument);
  EXPECT_THROW(ObjectModel::Train("o", {"A"}, {{a}}, {.variables = {"hand_xyzz"}}),
               InvalidArgument);
  EXPECT_THROW(ObjectModel::Train("o", {"A"}, {{a}}, {.variables = {}}), InvalidArgument);
  EXPECT_THROW(
      ObjectModel::Train("o", {"A"}, {{a}}, {.variables = {"demo_short"}, .initial_order = 4}),
      InvalidArgument);
  APPRENTICE_EXPECT_THROW_WITH(ObjectModel::Train("o", {"A"}, {{a}}, {.variables = {"hand_z"}}),
                               InvalidArgument, "recording a: variable \"hand_z\"");
  APPRENTICE_EXPECT_THROW_WITH(
      ObjectModel::Train("o", {"A"}, {{Rec("b", {{"demo_short", {0, -2}}})}}, o), InvalidArgument,
      "recording b, variable demo_short: symbol at position 1");
}

TEST(ObjectModelTest, WithSettingsValidatesAndWeightsNormalise) {
  const ObjectModel m = HandExample();
  const ObjectModel w = Weighted(m, 1, 3);
  EXPECT_EQ(w.NormalisedWeights(), (std::vector<double>{0.25, 0.75}));
  EXPECT_EQ(m.NormalisedWeights(), (std::vector<double>{0.5, 0.5}));
  EXPECT_EQ(w.settings()[1].weight, 3);
  EXPECT_EQ(m.settings()[1].weight, 1);  // the original is unchanged
  using S = std::vector<VariableSetting>;
  EXPECT_THROW(m.WithSettings(S{{"demo_short", 1, 1}}), InvalidArgument);
  APPRENTICE_EXPECT_THROW_WITH(m.WithSettings(S{{"hand_contact", 1, 1}, {"demo_short", 1, 1}}),
                               InvalidArgument, "settings[0]: expected variable demo_short");
  EXPECT_THROW(m.WithSettings(S{{"demo_short", 0, 1}, {"hand_contact", 1, 1}}), InvalidArgument);
  EXPECT_THROW(m.WithSettings(S{{"demo_short", 4, 1}, {"hand_contact", 1, 1}}), InvalidArgument);
  EXPECT_THROW(m.WithSettings(S{{"demo_short", 1, -0.5}, {"hand_contact", 1, 1}}), InvalidArgument);
  EXPECT_THROW(m.WithSettings(S{{"demo_short", 1, NAN}, {"hand_contact", 1, 1}}), InvalidArgument);
  APPRENTICE_EXPECT_THROW_WITH(m.WithSettings(S{{"demo_short", 1, 0}, {"hand_contact", 1, 0}}),
                               InvalidArgument, "found every weight 0");
}

// ---------------------------------------------------------------------------
// Leave-one-out

// Three operations whose variables follow op-specific chains: the next
// symbol is (s + 1 + op) mod V with probability 0.6, else uniform.
struct Synthetic {
  std::vector<std::string> operations = {"G", "PW", "P"};
  std::vector<std::vector<PrimitiveRecording>> demos;
  TrainOptions options{.variables = {"demo_short", "hand_gesture", "hand_orientation"}};
};

Synthetic MakeSynthetic(uint64_t seed, int per_op) {
  Synthetic s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> length(3, 12);
  for (size_t op = 0; op < s.operations.size(); ++op) {
    auto& list = s.demos.emplace_back();
    for (int k = 0; k < per_op; ++k) {
      std::map<std::string, Sym> vars;
      for (const auto& v : s.options.variables) {
        const int32_t size = primitives::VariableVocabulary(v).size();
        Sym seq = {static_cast<int32_t>(op) % size};
        const int n = length(rng);
        while (static_cast<int>(seq.size()) < n) {
          const int32_t next = u(rng) < 0.6 ? (seq.back() + 1 + static_cast<int32_t>(op)) % size
                                            : static_cast<int32_t>(u(rng) * size) % size;
          seq.push_back(next);
        }
        vars[v] = seq;
      }
      list.push_back(Rec(s.operations[op] + "-" + std::to_string(k), vars));
    }
  }
  return s;
}

TEST(LeaveOneOutTest, WithoutDemonstrationEqualsRetraining) {
  const Synthetic s = MakeSynthetic(5, 4);
  const ObjectModel full = ObjectModel::Train("o", s.operations, s.demos, s.options);
  for (int32_t op = 0; op < 3; ++op) {
    for (size_t k = 0; k < s.demos[static_cast<size_t>(op)].size(); ++k) {
      auto rest = s.demos;
      rest[static_cast<size_t>(op)].erase(rest[static_cast<size_t>(op)].begin() +
                                          static_cast<std::ptrdiff_t>(k));
      const ObjectModel retrained = ObjectModel::Train("o", s.operations, rest, s.options);
      EXPECT_EQ(full.WithoutDemonstration(op, s.demos[static_cast<size_t>(op)][k]).ToJson().dump(),
                retrained.ToJson().dump());
    }
  }
  // A recording of another operation is not among G's demonstrations (its
  // first symbol differs, so B->s is not counted).
  APPRENTICE_EXPECT_THROW_WITH(full.WithoutDemonstration(0, s.demos[1][0]), InvalidArgument,
                               "operation G, variable demo_short: expected recording PW-0 among "
                               "the training demonstrations");
  EXPECT_THROW(full.WithoutDemonstration(3, s.demos[0][0]), InvalidArgument);
}

TEST(LeaveOneOutTest, EqualsBruteForceRetraining) {
  const Synthetic s = MakeSynthetic(17, 6);
  // Mixed orders and weights, so that the chosen orders are the ones removed.
  const ObjectModel m =
      ObjectModel::Train("o", s.operations, s.demos, s.options)
          .WithSettings(
              {{"demo_short", 1, 1.0}, {"hand_gesture", 3, 0.5}, {"hand_orientation", 2, 2.0}});
  const ConfusionMatrix c = LeaveOneOutConfusion(m, s.demos);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(3, 3);
  for (size_t op = 0; op < 3; ++op) {
    for (size_t k = 0; k < s.demos[op].size(); ++k) {
      auto rest = s.demos;
      rest[op].erase(rest[op].begin() + static_cast<std::ptrdiff_t>(k));
      const ObjectModel retrained =
          ObjectModel::Train("o", s.operations, rest, s.options).WithSettings(m.settings());
      expected(static_cast<Eigen::Index>(op), RecogniseOperation(retrained, s.demos[op][k]).best) +=
          1;
    }
  }
  EXPECT_EQ(c.counts, expected);
  EXPECT_EQ(c.operations, s.operations);
  EXPECT_EQ(c.counts.sum(), 18);
  // The chains are distinct enough that most demonstrations are recognised
  // (a check that the example is not degenerate, e.g. all in one column).
  EXPECT_GT(c.Accuracy(), 0.5);
}

TEST(LeaveOneOutTest, SameResultForOneAndTwoThreads) {
  const Synthetic s = MakeSynthetic(23, 8);
  const ObjectModel m = ObjectModel::Train("o", s.operations, s.demos, s.options);
  const ConfusionMatrix one = LeaveOneOutConfusion(m, s.demos, {.threads = 1});
  const ConfusionMatrix two = LeaveOneOutConfusion(m, s.demos, {.threads = 2});
  EXPECT_EQ(one.counts, two.counts);
  EXPECT_EQ(one.ToJson().dump(), two.ToJson().dump());
}

TEST(LeaveOneOutTest, RejectsMismatchedDemonstrations) {
  const Synthetic s = MakeSynthetic(29, 3);
  const ObjectModel m = ObjectModel::Train("o", s.operations, s.demos, s.options);
  auto fewer = s.demos;
  fewer.pop_back();
  APPRENTICE_EXPECT_THROW_WITH(LeaveOneOutConfusion(m, fewer), InvalidArgument,
                               "expected one list per operation (3), found 2");
  auto swapped = s.demos;
  std::swap(swapped[0], swapped[2]);
  APPRENTICE_EXPECT_THROW_WITH(LeaveOneOutConfusion(m, swapped, {.threads = 2}), InvalidArgument,
                               "among the training demonstrations");
  EXPECT_THROW(LeaveOneOutConfusion(m, s.demos, {.threads = -1}), InvalidArgument);
}

// ---------------------------------------------------------------------------
// Confusion matrix

TEST(ConfusionMatrixTest, RowNormalisedAndAccuracy) {
  ConfusionMatrix c;
  c.operations = {"G", "P", "PW"};
  c.counts.resize(3, 3);
  c.counts << 3, 1, 0, 0, 0, 0, 2, 0, 2;
  Eigen::MatrixXd expected(3, 3);
  expected << 0.75, 0.25, 0, 0, 0, 0, 0.5, 0, 0.5;  // the empty row stays 0
  EXPECT_EQ(c.RowNormalised(), expected);
  EXPECT_DOUBLE_EQ(c.Accuracy(), 5.0 / 8);  // trace 3 + 0 + 2 of 8
  EXPECT_EQ(ConfusionMatrix{}.Accuracy(), 0);
}

TEST(ConfusionMatrixTest, JsonRoundTripAndMalformedInput) {
  ConfusionMatrix c;
  c.operations = {"G", "P"};
  c.counts.resize(2, 2);
  c.counts << 3, 1, 0.5, 2;
  const std::string text = c.ToJson().dump();
  EXPECT_EQ(text, R"({"operations":["G","P"],"counts":[[3,1],[0.5,2]]})");
  const ConfusionMatrix back = ConfusionMatrix::FromJson(nlohmann::json::parse(text), "c.json");
  EXPECT_EQ(back.operations, c.operations);
  EXPECT_EQ(back.counts, c.counts);
  const auto error = [](const std::string& t) {
    return testing::MessageOf<InputError>(
        [&] { ConfusionMatrix::FromJson(nlohmann::json::parse(t), "c.json"); });
  };
  EXPECT_EQ(error(R"({"operations":["G","P"],"counts":[[3,1],[-1,2]]})"),
            "c.json:/counts/1/0: expected a count >= 0, found -1");
  EXPECT_EQ(error(R"({"operations":["G","P"],"counts":[[3,1]]})"),
            "c.json:/counts: expected an array of 2 elements, found 1");
  EXPECT_EQ(error(R"({"operations":["G","G"],"counts":[[3,1],[1,2]]})"),
            "c.json:/operations: operations: expected each name once, found \"G\" twice");
  EXPECT_EQ(error(R"({"operations":["G"],"counts":[[1]],"x":0})"),
            "c.json:/x: unknown member \"x\", expected one of \"operations\", \"counts\"");
}

// ---------------------------------------------------------------------------
// ObjectModel JSON

TEST(ObjectModelJsonTest, RoundTripIsByteIdenticalAndDeterministic) {
  const Synthetic s = MakeSynthetic(31, 4);
  const ObjectModel a =
      ObjectModel::Train("cup", s.operations, s.demos, s.options)
          .WithSettings(
              {{"demo_short", 3, 0.25}, {"hand_gesture", 1, 1.5}, {"hand_orientation", 2, 0}});
  const ObjectModel b =
      ObjectModel::Train("cup", s.operations, s.demos, s.options).WithSettings(a.settings());
  const std::string text = a.ToJson().dump();
  EXPECT_EQ(text, b.ToJson().dump());
  // Through nlohmann::json (keys sorted) and through a located cursor.
  const ObjectModel c = ObjectModel::FromJson(nlohmann::json::parse(text), "model.json");
  EXPECT_EQ(c.ToJson().dump(), text);
  const io::JsonDocument doc = io::ParseJson(text, "model.json");
  const ObjectModel d = ObjectModel::FromJson(doc.root());
  EXPECT_EQ(d.ToJson().dump(), text);
  EXPECT_EQ(d.settings(), a.settings());
  const PrimitiveRecording& probe = s.demos[1][2];
  EXPECT_EQ(RecogniseOperation(c, probe).scores, RecogniseOperation(a, probe).scores);
}

// markov.json records each model's vocabulary_size; reading checks it against
// the vocabulary sizes of the information system the models are read for.
TEST(ObjectModelJsonTest, AModelOverAnotherVocabularyIsRefused) {
  const std::map<std::string, int32_t> glove = {{"demo_long", 177}};
  const ObjectModel m = ObjectModel::Train("o", {"A"}, {{Rec("a", {{"demo_long", {0, 176}}})}},
                                           {.variables = {"demo_long"}, .vocabulary_sizes = glove});
  const nlohmann::json j = nlohmann::json::parse(m.ToJson().dump());
  EXPECT_EQ(j["models"]["A"]["demo_long"][0]["vocabulary_size"], 177);
  EXPECT_EQ(ObjectModel::FromJson(j, "markov.json", glove).ToJson(), m.ToJson());
  // Read for the default set-up (311 symbols), and the other way round.
  EXPECT_EQ(testing::MessageOf<InputError>([&] { ObjectModel::FromJson(j, "markov.json"); }),
            "markov.json:/models/A/demo_long/0/vocabulary_size: expected 311 (the size of "
            "demo_long's vocabulary in the information system's set-up), found 177: the models "
            "were trained with another set-up or other demo_long variables; retrain (`apprentice "
            "pbd train`)");
  const nlohmann::json d =
      nlohmann::json::parse(ObjectModel::Train("o", {"A"}, {{Rec("a", {{"demo_long", {0, 310}}})}},
                                               {.variables = {"demo_long"}})
                                .ToJson()
                                .dump());
  APPRENTICE_EXPECT_THROW_WITH(ObjectModel::FromJson(d, "markov.json", glove), InputError,
                               "expected 177 (the size of demo_long's vocabulary");
  // One operation's models, checked before reassembly (LoadObjectSystem):
  // located in that file; the right sizes and malformed members pass.
  const io::JsonDocument doc = io::ParseJson(m.ToJson().dump(), "G/models/markov.json");
  const io::JsonValue models = doc.root().At("models").At("A");
  EXPECT_NO_THROW(CheckVocabularySizes(models, glove));
  EXPECT_EQ(testing::MessageOf<InputError>([&] { CheckVocabularySizes(models, {}); }).substr(0, 77),
            "G/models/markov.json:/models/A/demo_long/0/vocabulary_size: expected 311 (the");
  const io::JsonDocument odd =
      io::ParseJson(R"({"demo_long": [{"vocabulary_size": "x"}, 3], "nope": [{}]})", "m.json");
  EXPECT_NO_THROW(CheckVocabularySizes(odd.root(), {}));
}

TEST(ObjectModelJsonTest, MalformedModelsAreRejectedAtTheirPointer) {
  const nlohmann::json good = nlohmann::json::parse(HandExample().ToJson().dump());
  const auto error = [](const nlohmann::json& j) {
    return testing::MessageOf<InputError>([&] { ObjectModel::FromJson(j, "model.json"); });
  };
  EXPECT_NO_THROW(ObjectModel::FromJson(good, "model.json"));
  nlohmann::json j = good;
  j["models"]["P"]["hand_contact"][1]["vocabulary_size"] = 3;
  EXPECT_EQ(error(j),
            "model.json:/models/P/hand_contact/1/vocabulary_size: expected 2 (the size of "
            "hand_contact's vocabulary in the information system's set-up), found 3: the models "
            "were trained with another set-up or other demo_long variables; retrain (`apprentice "
            "pbd train`)");
  j = good;
  std::swap(j["models"]["G"]["demo_short"][0], j["models"]["G"]["demo_short"][1]);
  EXPECT_EQ(error(j),
            "model.json:/models/G/demo_short/0/order: expected order 1 at index 0, "
            "found 2");
  j = good;
  j["models"].erase("P");
  EXPECT_EQ(error(j),
            "model.json:/models: expected one member per operation (G, P), found 1 "
            "members");
  j = good;
  j["settings"][1]["variable"] = "demo_short";
  EXPECT_EQ(error(j),
            "model.json:/settings/1/variable: expected variable hand_contact (the "
            "variables' order), found \"demo_short\"");
  j = good;
  j["settings"][0]["weight"] = 0;
  j["settings"][1]["weight"] = 0;
  EXPECT_EQ(error(j),
            "model.json:/settings: settings: expected at least one weight > 0, found "
            "every weight 0");
  j = good;
  j["settings"][0]["weight"] = -1;
  EXPECT_EQ(error(j), "model.json:/settings/0/weight: expected a weight >= 0, found -1");
  j = good;
  j["variables"][0] = "demo_shorter";
  EXPECT_NE(error(j).find("model.json:/variables/0: primitive variable \"demo_shorter\""),
            std::string::npos);
  j = good;
  j["models"]["G"]["demo_short"][2]["counts"][0][0] = 7;
  EXPECT_EQ(error(j),
            "model.json:/models/G/demo_short/2/counts/0/0: expected an integer in [-1, "
            "2], found 7");
  j = good;
  j.erase("object");
  EXPECT_EQ(error(j), "model.json:/: missing member \"object\"");
}

}  // namespace
}  // namespace apprentice::pbd
