// SPDX-License-Identifier: Apache-2.0
// Tests of the order 1-3 Markov models of seed 003 section 3.2.1: counts and
// Lidstone probabilities computed by hand on tiny sequences, BEGIN padding
// and starting probabilities, Add/Remove as exact inverses, normalisation of
// every context (property), long sequences without underflow, and the strict,
// byte-reproducible JSON form.

#include "apprentice/pbd/markov.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::pbd {
namespace {

using Seqs = std::vector<std::vector<int32_t>>;
using Sym = std::vector<int32_t>;

// The running example: V = 3, alpha = 0.1 (the default).
const Seqs kExample = {{0, 1, 1, 2}, {0, 2}};

TEST(MarkovModelTest, FirstOrderCountsAndProbabilitiesByHand) {
  const MarkovModel m = MarkovModel::Fit(1, 3, kExample);
  // BEGIN-padded transitions: B->0, 0->1, 1->1, 1->2 and B->0, 0->2, so
  // c(B,0) = 2; c(0,1) = c(0,2) = 1; c(1,1) = c(1,2) = 1; totals B: 2, 0: 2,
  // 1: 2, 2: none. Lidstone: (c + 0.1) / (total + 0.3).
  EXPECT_EQ(m.num_sequences(), 2);
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0}, 0), 2.1 / 2.3);     // P(0 | B)
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{1}, 0), 0.1 / 2.3);     // P(1 | B), unseen
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 1}, 1), 1.1 / 2.3);  // P(1 | 0)
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 0}, 1), 0.1 / 2.3);  // P(0 | 0), unseen
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{1, 2}, 1), 1.1 / 2.3);  // P(2 | 1)
  // Context 2 was never seen: (0 + alpha) / (0 + alpha*V) = 1/3 for every symbol.
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{2, 0}, 1), 1.0 / 3);
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{2, 2}, 1), 1.0 / 3);
  // Order 1: the starting probability is the BEGIN transition alone.
  EXPECT_DOUBLE_EQ(m.StartProbability(Sym{1, 0, 2}, 1), 2.1 / 2.3);
}

TEST(MarkovModelTest, SecondOrderByHand) {
  const MarkovModel m = MarkovModel::Fit(2, 3, kExample);
  // Contexts (two previous, oldest first): [0,1,1,2] gives BB->0, B0->1, 01->1,
  // 11->2; [0,2] gives BB->0, B0->2. Totals: BB 2, B0 2, 01 1, 11 1.
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 1, 1, 2}, 0), 2.1 / 2.3);  // P(0 | BB)
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 1, 1, 2}, 1), 1.1 / 2.3);  // P(1 | B0)
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 1, 1, 2}, 2), 1.1 / 1.3);  // P(1 | 01)
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 1, 1, 2}, 3), 1.1 / 1.3);  // P(2 | 11)
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 1, 0}, 2), 0.1 / 1.3);     // P(0 | 01)
  // Starting at pos 1 of [1,1,2]: P(1 | BB) * P(2 | B1) = (0.1/2.3) * (1/3),
  // context B1 unseen.
  EXPECT_DOUBLE_EQ(m.StartProbability(Sym{1, 1, 2}, 1), 0.1 / 2.3 / 3);
  // Starting at 0 of [0,1]: P(0 | BB) * P(1 | B0) = (2.1/2.3) * (1.1/2.3).
  EXPECT_DOUBLE_EQ(m.StartProbability(Sym{0, 1}, 0), 2.1 / 2.3 * (1.1 / 2.3));
  // At the last symbol only the first factor exists: P(1 | BB).
  EXPECT_DOUBLE_EQ(m.StartProbability(Sym{0, 1}, 1), 0.1 / 2.3);
  const std::string expected =
      R"({"order":2,"vocabulary_size":3,"smoothing":0.1,"sequences":2,)"
      R"("counts":[[-1,-1,0,2],[-1,0,1,1],[-1,0,2,1],[0,1,1,1],[1,1,2,1]]})";
  EXPECT_EQ(m.ToJson().dump(), expected);
}

TEST(MarkovModelTest, ThirdOrderByHand) {
  const MarkovModel m = MarkovModel::Fit(3, 3, Seqs{{2, 0, 1, 2, 0}});
  // Contexts: BBB->2, BB2->0, B20->1, 201->2, 012->0, each count 1, total 1:
  // seen (1 + 0.1) / (1 + 0.3), unseen 0.1 / 1.3.
  const Sym s = {2, 0, 1, 2, 0};
  for (size_t t = 0; t < s.size(); ++t) {
    EXPECT_DOUBLE_EQ(m.TransitionProbability(s, t), 1.1 / 1.3) << t;
  }
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{2, 0, 1, 1}, 3), 0.1 / 1.3);  // P(1 | 201)
  // Start at 2 of [0,0,2,0,1]: P(2 | BBB) P(0 | BB2) P(1 | B20) = (1.1/1.3)^3.
  EXPECT_DOUBLE_EQ(m.StartProbability(Sym{0, 0, 2, 0, 1}, 2), std::pow(1.1 / 1.3, 3));
  EXPECT_EQ(m.ToJson()["counts"].dump(),
            "[[-1,-1,-1,2,1],[-1,-1,2,0,1],[-1,2,0,1,1],[0,1,2,0,1],[2,0,1,2,1]]");
}

TEST(MarkovModelTest, SmoothingControlsUnseenTransitions) {
  const MarkovModel m = MarkovModel::Fit(1, 4, Seqs{{0, 0, 0}}, {.smoothing = 0.5});
  // c(B,0) = 1, c(0,0) = 2: P(1 | 0) = 0.5 / (2 + 0.5*4) = 0.125, P(0 | 0) =
  // 2.5 / 4.
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 1}, 1), 0.125);
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{0, 0}, 1), 2.5 / 4);
  EXPECT_GT(m.TransitionProbability(Sym{3, 3}, 1), 0);
}

TEST(MarkovModelTest, LogLikelihoodIsTheSumOfLogTransitions) {
  for (int order = 1; order <= 3; ++order) {
    const MarkovModel m = MarkovModel::Fit(order, 3, kExample);
    const Sym s = {0, 1, 2, 2, 1, 0};
    double expected = 0;
    for (size_t t = 0; t < s.size(); ++t) expected += std::log(m.TransitionProbability(s, t));
    EXPECT_DOUBLE_EQ(m.LogLikelihood(s), expected) << order;
    EXPECT_EQ(m.LogLikelihood(Sym{}), 0.0);
  }
  // Order 1 by hand: log(2.1/2.3) + 3*log(1.1/2.3) for [0,1,1,2].
  const MarkovModel m1 = MarkovModel::Fit(1, 3, kExample);
  EXPECT_NEAR(m1.LogLikelihood(Sym{0, 1, 1, 2}), std::log(2.1 / 2.3) + 3 * std::log(1.1 / 2.3),
              1e-12);
}

Seqs RandomSequences(std::mt19937_64& rng, int count, int max_length, int32_t v) {
  std::uniform_int_distribution<int> length(0, max_length);
  std::uniform_int_distribution<int32_t> symbol(0, v - 1);
  Seqs out(static_cast<size_t>(count));
  for (auto& s : out) {
    s.resize(static_cast<size_t>(length(rng)));
    for (auto& x : s) x = symbol(rng);
  }
  return out;
}

TEST(MarkovModelTest, EveryContextSumsToOneOverTheVocabulary) {
  std::mt19937_64 rng(20240603);
  for (int order = 1; order <= 3; ++order) {
    const int32_t v = 5;
    const Seqs train = RandomSequences(rng, 6, 12, v);
    const MarkovModel m = MarkovModel::Fit(order, v, train, {.smoothing = 0.3});
    // Probe the contexts of every training position (seen ones, BEGIN-padded
    // ones) and of random sequences (mostly unseen ones): replacing the
    // symbol at t by each of the V symbols must give probabilities summing
    // to 1.
    Seqs probes = train;
    for (const auto& s : RandomSequences(rng, 6, 8, v)) probes.push_back(s);
    for (const auto& s : probes) {
      for (size_t t = 0; t < s.size(); ++t) {
        Sym q(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(t) + 1);
        double sum = 0;
        for (int32_t x = 0; x < v; ++x) {
          q[t] = x;
          sum += m.TransitionProbability(q, t);
        }
        EXPECT_NEAR(sum, 1.0, 1e-12) << "order " << order << " t " << t;
      }
    }
  }
}

TEST(MarkovModelTest, RemoveUndoesAdd) {
  std::mt19937_64 rng(7);
  for (int order = 1; order <= 3; ++order) {
    const MarkovModel base = MarkovModel::Fit(order, 4, RandomSequences(rng, 5, 10, 4));
    for (const auto& x : RandomSequences(rng, 4, 10, 4)) {
      MarkovModel m = base;
      m.Add(x);
      EXPECT_EQ(m.num_sequences(), base.num_sequences() + 1);
      m.Remove(x);
      EXPECT_EQ(m, base) << order;
      EXPECT_EQ(m.ToJson().dump(), base.ToJson().dump());
    }
  }
  // Removing every sequence leaves the empty model.
  MarkovModel m = MarkovModel::Fit(2, 3, kExample);
  m.Remove(kExample[1]);
  m.Remove(kExample[0]);
  EXPECT_EQ(m, MarkovModel(2, 3));
}

TEST(MarkovModelTest, RemovingASequenceThatWasNotAddedThrowsAndChangesNothing) {
  MarkovModel m = MarkovModel::Fit(1, 3, Seqs{{0, 1}});
  const MarkovModel before = m;
  // B->0 and 0->1 are counted once, then 1->0 is absent: the two transitions
  // already removed must be restored.
  APPRENTICE_EXPECT_THROW_WITH(m.Remove(Sym{0, 1, 0, 1}), InvalidArgument,
                               "found transition 2 (symbol 0) not in the counts");
  EXPECT_EQ(m, before);
  // 0->1 twice, counted once.
  MarkovModel n = MarkovModel::Fit(1, 3, Seqs{{0, 1, 0}});
  const MarkovModel n_before = n;
  EXPECT_THROW(n.Remove(Sym{0, 1, 0, 1}), InvalidArgument);
  EXPECT_EQ(n, n_before);
  MarkovModel empty(3, 3);
  APPRENTICE_EXPECT_THROW_WITH(empty.Remove(Sym{}), InvalidArgument, "without sequences");
}

TEST(MarkovModelTest, EmptySequencesCountAsSequencesWithoutTransitions) {
  MarkovModel m = MarkovModel::Fit(2, 3, Seqs{{}, {1}});
  EXPECT_EQ(m.num_sequences(), 2);
  EXPECT_EQ(m.ToJson()["counts"].dump(), "[[-1,-1,1,1]]");
  m.Remove(Sym{});
  EXPECT_EQ(m.num_sequences(), 1);
}

TEST(MarkovModelTest, AddOrderDoesNotChangeTheBytes) {
  std::mt19937_64 rng(99);
  const Seqs seqs = RandomSequences(rng, 30, 20, 7);
  Seqs reversed(seqs.rbegin(), seqs.rend());
  for (int order = 1; order <= 3; ++order) {
    EXPECT_EQ(MarkovModel::Fit(order, 7, seqs).ToJson().dump(),
              MarkovModel::Fit(order, 7, reversed).ToJson().dump());
  }
}

TEST(MarkovModelTest, LongSequencesDoNotUnderflow) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int32_t> symbol(0, 310);
  Sym s(100'000);
  for (auto& x : s) x = symbol(rng);
  for (int order = 1; order <= 3; ++order) {
    // Untrained (uniform): log P = n*log(1/311) up to the rounding of 10^5
    // additions (relative 1e-10).
    const MarkovModel empty(order, 311);
    EXPECT_NEAR(empty.LogLikelihood(s), 100'000 * std::log(1.0 / 311), 1e-10 * 573'979.3);
    MarkovModel m(order, 311);
    m.Add(std::span<const int32_t>(s).first(50'000));
    const double ll = m.LogLikelihood(s);
    EXPECT_TRUE(std::isfinite(ll));
    EXPECT_LT(ll, 0);
    // The per-symbol geometric mean that recognition uses is a probability.
    const double mean = std::exp(ll / static_cast<double>(s.size()));
    EXPECT_GT(mean, 0);
    EXPECT_LE(mean, 1);
    EXPECT_GT(m.StartProbability(s, 99'999), 0);
  }
}

TEST(MarkovModelTest, SymbolsOutsideTheVocabularyAreRejected) {
  APPRENTICE_EXPECT_THROW_WITH(
      MarkovModel::Fit(1, 3, Seqs{{0}, {0, 1, 3}}), InvalidArgument,
      "sequence 1: symbol at position 2: expected an id in [0, 3), found 3");
  MarkovModel m(2, 3);
  APPRENTICE_EXPECT_THROW_WITH(m.Add(Sym{0, -1}), InvalidArgument, "found -1");
  EXPECT_EQ(m, MarkovModel(2, 3));  // nothing counted
  EXPECT_THROW(m.Remove(Sym{5}), InvalidArgument);
  // The context too, not only the predicted symbol.
  APPRENTICE_EXPECT_THROW_WITH(m.TransitionProbability(Sym{7, 0, 1}, 2), InvalidArgument,
                               "position 0");
  EXPECT_THROW(m.TransitionProbability(Sym{0, 3}, 1), InvalidArgument);
  EXPECT_THROW(m.StartProbability(Sym{0, 3}, 0), InvalidArgument);
  EXPECT_THROW(m.LogLikelihood(Sym{0, 1, 9}), InvalidArgument);
}

TEST(MarkovModelTest, InvalidParametersAreRejected) {
  APPRENTICE_EXPECT_THROW_WITH(MarkovModel(0, 3), InvalidArgument, "expected 1, 2 or 3, found 0");
  EXPECT_THROW(MarkovModel(4, 3), InvalidArgument);
  EXPECT_THROW(MarkovModel(1, 0), InvalidArgument);
  EXPECT_THROW(MarkovModel(1, MarkovModel::kMaxVocabularySize + 1), InvalidArgument);
  EXPECT_NO_THROW(MarkovModel(3, MarkovModel::kMaxVocabularySize));
  EXPECT_THROW(MarkovModel(1, 3, {.smoothing = 0}), InvalidArgument);
  EXPECT_THROW(MarkovModel(1, 3, {.smoothing = std::nan("")}), InvalidArgument);
  EXPECT_THROW(MarkovModel(1, 3, {.smoothing = INFINITY}), InvalidArgument);
}

TEST(MarkovModelTest, LargestVocabularyKeysDoNotCollide) {
  // (V+1)^4 = 2^64 with V = 65535: the largest third-order keys must stay
  // distinct.
  const int32_t v = MarkovModel::kMaxVocabularySize;
  const MarkovModel m = MarkovModel::Fit(3, v, Seqs{{v - 1, v - 1, v - 1, v - 1}, {v - 1, 0}});
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{v - 1, v - 1, v - 1, v - 1}, 3),
                   1.1 / (1 + 0.1 * v));
  EXPECT_DOUBLE_EQ(m.TransitionProbability(Sym{v - 1, v - 1, v - 1, v - 2}, 3),
                   0.1 / (1 + 0.1 * v));
  EXPECT_EQ(MarkovModel::FromJson(m.ToJson(), "m.json", ""), m);
}

TEST(MarkovModelTest, JsonRoundTrip) {
  std::mt19937_64 rng(11);
  for (int order = 1; order <= 3; ++order) {
    const MarkovModel m =
        MarkovModel::Fit(order, 6, RandomSequences(rng, 8, 15, 6), {.smoothing = 0.25});
    const std::string text = m.ToJson().dump();
    const MarkovModel back =
        MarkovModel::FromJson(nlohmann::json::parse(text), "m.json", "/models/0");
    EXPECT_EQ(back, m);
    EXPECT_EQ(back.ToJson().dump(), text);
    const io::JsonDocument doc = io::ParseJson(text, "m.json");
    EXPECT_EQ(MarkovModel::FromJson(doc.root()), m);
  }
}

std::string FromJsonError(const std::string& text) {
  return testing::MessageOf<InputError>(
      [&] { MarkovModel::FromJson(nlohmann::json::parse(text), "m.json", "/op/G"); });
}

TEST(MarkovModelTest, MalformedJsonIsRejectedAtItsPointer) {
  const std::string head = R"({"order":1,"vocabulary_size":3,"smoothing":0.1,"sequences":2,)";
  EXPECT_NO_THROW(
      MarkovModel::FromJson(nlohmann::json::parse(head + R"("counts":[[-1,0,2]]})"), "m.json", ""));
  EXPECT_EQ(FromJsonError(R"({"order":1})"), "m.json:/op/G: missing member \"vocabulary_size\"");
  EXPECT_EQ(FromJsonError(head + R"("counts":[],"extra":1})"),
            "m.json:/op/G/extra: unknown member \"extra\", expected one of \"order\", "
            "\"vocabulary_size\", \"smoothing\", \"sequences\", \"counts\"");
  EXPECT_EQ(FromJsonError(R"({"order":4,"vocabulary_size":3,"smoothing":0.1,"sequences":0,)"
                          R"("counts":[]})"),
            "m.json:/op/G/order: expected an integer in [1, 3], found 4");
  EXPECT_EQ(FromJsonError(R"({"order":1,"vocabulary_size":3,"smoothing":0,"sequences":0,)"
                          R"("counts":[]})"),
            "m.json:/op/G/smoothing: expected a positive number, found 0");
  // Wrong row length, symbol out of range, count 0, BEGIN after a symbol,
  // duplicated row, more BEGIN transitions than sequences.
  EXPECT_EQ(FromJsonError(head + R"("counts":[[-1,0]]})"),
            "m.json:/op/G/counts/0: expected an array of 3 elements, found 2");
  EXPECT_EQ(FromJsonError(head + R"("counts":[[-1,3,1]]})"),
            "m.json:/op/G/counts/0/1: expected an integer in [0, 2], found 3");
  EXPECT_EQ(FromJsonError(head + R"("counts":[[0,1,0]]})"),
            "m.json:/op/G/counts/0/2: expected an integer in [1, 1000000000000], found 0");
  EXPECT_EQ(FromJsonError(head + R"("counts":[[-2,1,1]]})"),
            "m.json:/op/G/counts/0/0: expected an integer in [-1, 2], found -2");
  EXPECT_EQ(FromJsonError(R"({"order":2,"vocabulary_size":3,"smoothing":0.1,"sequences":2,)"
                          R"("counts":[[0,-1,1,1]]})"),
            "m.json:/op/G/counts/0/1: expected BEGIN (-1) only before the context's symbols, "
            "found -1 after a symbol");
  EXPECT_EQ(FromJsonError(head + R"("counts":[[0,1,1],[0,1,2]]})"),
            "m.json:/op/G/counts/1: expected each (context, symbol) once, found [0,1,2] again");
  EXPECT_EQ(FromJsonError(head + R"("counts":[[-1,0,2],[-1,1,1]]})"),
            "m.json:/op/G/sequences: expected at least as many sequences as transitions out of "
            "the BEGIN context (3), found 2");
  EXPECT_EQ(FromJsonError(head + R"("counts":{}})"),
            "m.json:/op/G/counts: expected an array, found an object");
}

}  // namespace
}  // namespace apprentice::pbd
