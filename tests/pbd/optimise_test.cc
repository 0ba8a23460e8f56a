// SPDX-License-Identifier: Apache-2.0
// Tests of seed 003 section 3.2.2's iterative order and weight search: a synthetic
// performance function with a known optimum (and the trace length counted by
// hand), ties, the weight floor, move limits, monotone accepted performance,
// determinism, a search over real recognition, and the JSON form.

#include "apprentice/pbd/optimise.h"

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "apprentice/pbd/object_model.h"

namespace apprentice::pbd {
namespace {

using Sym = std::vector<int32_t>;

PrimitiveRecording Rec(std::string id, const std::map<std::string, Sym>& variables) {
  PrimitiveRecording r;
  r.id = std::move(id);
  for (const auto& [name, symbols] : variables) {
    r.variables[name].symbols = symbols;
    r.variables[name].times.assign(symbols.size(), 0.0);
  }
  return r;
}

// Three variables, one operation: the search only looks at the settings.
ObjectModel ThreeVariables() {
  return ObjectModel::Train(
      "o", {"A"}, {{Rec("a", {{"demo_short", {0}}, {"hand_gesture", {1}}, {"hand_contact", {1}}})}},
      {.variables = {"demo_short", "hand_gesture", "hand_contact"}});
}

// P = -Sigma (w_j - target_j)^2 - Sigma [order_j != target order_j]: separable, with its
// maximum 0 at the targets.
std::function<double(const ObjectModel&)> Bowl(std::vector<double> weights,
                                               std::vector<int> orders) {
  return [weights, orders](const ObjectModel& m) {
    double p = 0;
    for (size_t j = 0; j < weights.size(); ++j) {
      const double d = m.settings()[j].weight - weights[j];
      p -= d * d + (m.settings()[j].order == orders[j] ? 0.0 : 1.0);
    }
    return p;
  };
}

void ExpectMonotone(const OptimiseResult& r) {
  ASSERT_FALSE(r.trace.empty());
  EXPECT_TRUE(r.trace[0].accepted);
  double best = r.trace[0].performance;
  double max_seen = best;
  for (size_t i = 0; i < r.trace.size(); ++i) {
    EXPECT_EQ(r.trace[i].iteration, static_cast<int>(i));
    max_seen = std::max(max_seen, r.trace[i].performance);
    if (i > 0 && r.trace[i].accepted) {
      EXPECT_GT(r.trace[i].performance, best) << i;  // strictly better than the current
      best = r.trace[i].performance;
    }
    if (i > 0 && !r.trace[i].accepted) {
      EXPECT_LE(r.trace[i].performance, best) << i;
    }
  }
  EXPECT_EQ(r.performance, best);
  EXPECT_EQ(r.performance, max_seen);
}

TEST(OptimiseSettingsTest, FindsTheKnownOptimum) {
  const ObjectModel m = ThreeVariables();  // start: order 2, weight 1 everywhere
  const auto f = Bowl({1.75, 0.5, 1.0}, {3, 1, 2});
  const OptimiseResult r = OptimiseSettings(m, f);
  const std::vector<VariableSetting> expected = {
      {"demo_short", 3, 1.75}, {"hand_gesture", 1, 0.5}, {"hand_contact", 2, 1.0}};
  EXPECT_EQ(r.settings, expected);
  EXPECT_EQ(r.performance, 0.0);
  EXPECT_EQ(f(m.WithSettings(r.settings)), r.performance);
  ExpectMonotone(r);
  // Evaluations counted by hand. Sweep 1: demo_short orders 1, 3 (3
  // accepted), weights 1.25 1.5 1.75 (accepted) 2.0 (not) = 6; hand_gesture
  // orders 1 (accepted), 3, weight +: 1.25 (not), -: 0.75 0.5 (accepted)
  // 0.25 (not) = 6; hand_contact orders 1, 3, weights 1.25, 0.75 = 4.
  // Sweep 2 changes nothing: 4 per variable = 12. Plus the start: 1 + 16 + 12.
  EXPECT_EQ(r.trace.size(), 29u);
  EXPECT_EQ(r.trace[1].variable, "demo_short");
  EXPECT_EQ(r.trace[1].order, 1);
  EXPECT_FALSE(r.trace[1].accepted);
  EXPECT_EQ(r.trace[2].order, 3);
  EXPECT_TRUE(r.trace[2].accepted);
  EXPECT_EQ(r.trace[3].weight, 1.25);
  EXPECT_EQ(r.trace[3].order, 3);
}

TEST(OptimiseSettingsTest, TiesKeepTheCurrentSettingsAndOneIdleSweepStops) {
  const ObjectModel m = ThreeVariables();
  int calls = 0;
  const OptimiseResult r = OptimiseSettings(m,
                                            [&calls](const ObjectModel&) {
                                              ++calls;
                                              return 0.5;
                                            },
                                            {.sweeps = 5});
  EXPECT_EQ(r.settings, m.settings());
  EXPECT_EQ(r.performance, 0.5);
  // One sweep: 2 orders + 1 weight each way per variable, then stop.
  EXPECT_EQ(r.trace.size(), 1u + 3 * 4);
  EXPECT_EQ(calls, 13);
  for (size_t i = 1; i < r.trace.size(); ++i) EXPECT_FALSE(r.trace[i].accepted);
}

TEST(OptimiseSettingsTest, WeightsStopAtZeroAndNeverAllZero) {
  const ObjectModel m = ThreeVariables();
  // hand_gesture wants 0: 1 -> 0.6 -> 0.2 -> max(0, -0.2) = 0, then stays.
  const OptimiseResult r =
      OptimiseSettings(m, Bowl({1, 0, 1}, {2, 2, 2}), {.step = 0.4, .tune_orders = false});
  EXPECT_EQ(r.settings[1].weight, 0.0);
  EXPECT_EQ(r.settings[0].weight, 1.0);
  for (const auto& e : r.trace) EXPECT_GE(e.weight, 0);
  // One variable wanting weight -5: it may approach 0 but never reach it,
  // since every weight 0 is not a model.
  const ObjectModel one = ObjectModel::Train("o", {"A"}, {{Rec("a", {{"demo_short", {0}}})}},
                                             {.variables = {"demo_short"}});
  const OptimiseResult s = OptimiseSettings(one, Bowl({-5}, {2}), {.tune_orders = false});
  EXPECT_EQ(s.settings[0].weight, 0.25);
  for (const auto& e : s.trace) EXPECT_NE(e.variable == "demo_short" && e.weight == 0, true);
}

TEST(OptimiseSettingsTest, MovesPerDirectionAreLimited) {
  const ObjectModel m = ThreeVariables();
  const auto f = Bowl({10, 1, 1}, {2, 2, 2});
  // 2 moves of 0.25 per sweep: 1.5 after one sweep, 2.5 after three.
  EXPECT_EQ(OptimiseSettings(m, f, {.max_moves = 2, .sweeps = 1, .tune_orders = false})
                .settings[0]
                .weight,
            1.5);
  EXPECT_EQ(OptimiseSettings(m, f, {.max_moves = 2, .sweeps = 3, .tune_orders = false})
                .settings[0]
                .weight,
            2.5);
}

TEST(OptimiseSettingsTest, WithoutOrderTuningOrdersStay) {
  const ObjectModel m = ThreeVariables();
  const OptimiseResult r =
      OptimiseSettings(m, Bowl({1.5, 1, 1}, {3, 1, 1}), {.tune_orders = false});
  for (const auto& s : r.settings) EXPECT_EQ(s.order, 2);
  for (size_t i = 1; i < r.trace.size(); ++i) EXPECT_EQ(r.trace[i].order, 2);
  EXPECT_EQ(r.settings[0].weight, 1.5);
}

TEST(OptimiseSettingsTest, IsDeterministic) {
  const ObjectModel m = ThreeVariables();
  // A bumpy function with several local optima.
  const auto f = [](const ObjectModel& x) {
    double p = 0;
    for (const auto& s : x.settings()) p += std::sin(3 * s.weight) + 0.1 * s.order;
    return p;
  };
  const OptimiseResult a = OptimiseSettings(m, f, {.step = 0.3, .sweeps = 4});
  const OptimiseResult b = OptimiseSettings(m, f, {.step = 0.3, .sweeps = 4});
  EXPECT_EQ(a, b);
  EXPECT_EQ(ToJson(a).dump(), ToJson(b).dump());
  ExpectMonotone(a);
  EXPECT_GE(a.performance, a.trace[0].performance);
}

// An object whose operations differ only in demo_short, while hand_gesture
// is noise: recognition accuracy on held-out recordings can only improve.
TEST(OptimiseSettingsTest, ImprovesRealRecognition) {
  std::mt19937_64 rng(41);
  std::uniform_int_distribution<int32_t> noise(0, 2);
  const auto make = [&](int op, int k) {
    Sym informative, random;
    for (int t = 0; t < 6; ++t) {
      informative.push_back((op + t) % 3);
      random.push_back(noise(rng));
    }
    return Rec(std::to_string(op) + "-" + std::to_string(k),
               {{"demo_short", informative}, {"hand_gesture", random}});
  };
  std::vector<std::vector<PrimitiveRecording>> train(3), test(3);
  for (int op = 0; op < 3; ++op) {
    for (int k = 0; k < 4; ++k) train[static_cast<size_t>(op)].push_back(make(op, k));
    for (int k = 0; k < 4; ++k) test[static_cast<size_t>(op)].push_back(make(op, 10 + k));
  }
  const ObjectModel m =
      ObjectModel::Train("o", {"A", "B", "C"}, train, {.variables = {"demo_short", "hand_gesture"}})
          .WithSettings({{"demo_short", 2, 0.25}, {"hand_gesture", 2, 1.0}});
  const auto accuracy = [&](const ObjectModel& x) {
    int right = 0, total = 0;
    for (int32_t op = 0; op < 3; ++op) {
      for (const auto& r : test[static_cast<size_t>(op)]) {
        right += RecogniseOperation(x, r).best == op;
        ++total;
      }
    }
    return static_cast<double>(right) / total;
  };
  const OptimiseResult r = OptimiseSettings(m, accuracy);
  // The noise outweighs demo_short at the start, so the search has work to do.
  EXPECT_LT(r.trace[0].performance, 1.0);
  ExpectMonotone(r);
  EXPECT_EQ(accuracy(m.WithSettings(r.settings)), r.performance);
  EXPECT_EQ(r.performance, 1.0);  // demo_short alone identifies every test recording
}

class Collect : public Reporter {
 public:
  void Log(LogLevel, std::string_view message) override { logs.emplace_back(message); }
  void Progress(std::string_view, int64_t done, int64_t total) override {
    progress.emplace_back(done, total);
  }
  std::vector<std::string> logs;
  std::vector<std::pair<int64_t, int64_t>> progress;
};

TEST(OptimiseSettingsTest, ReportsAcceptedMovesAndProgress) {
  Collect c;
  const OptimiseResult r =
      OptimiseSettings(ThreeVariables(), Bowl({1.75, 0.5, 1.0}, {3, 1, 2}), {.reporter = &c});
  int accepted = 0;
  for (size_t i = 1; i < r.trace.size(); ++i) accepted += r.trace[i].accepted;
  EXPECT_EQ(static_cast<int>(c.logs.size()), accepted);
  EXPECT_EQ(c.logs[0],
            "weight search: demo_short order 3 weight 1: performance -2.8125 -> -1.8125");
  ASSERT_EQ(c.progress.size(), 6u);  // 3 variables x 2 sweeps
  EXPECT_EQ(c.progress.back(), (std::pair<int64_t, int64_t>{6, 6}));
}

TEST(OptimiseSettingsTest, RejectsBadOptionsAndNonFinitePerformance) {
  const ObjectModel m = ThreeVariables();
  const auto f = Bowl({1, 1, 1}, {2, 2, 2});
  EXPECT_THROW(OptimiseSettings(m, f, {.step = 0}), InvalidArgument);
  EXPECT_THROW(OptimiseSettings(m, f, {.step = NAN}), InvalidArgument);
  EXPECT_THROW(OptimiseSettings(m, f, {.max_moves = 0}), InvalidArgument);
  APPRENTICE_EXPECT_THROW_WITH(OptimiseSettings(m, f, {.sweeps = 0}), InvalidArgument,
                               "sweeps: expected an integer >= 1, found 0");
  APPRENTICE_EXPECT_THROW_WITH(OptimiseSettings(m, [](const ObjectModel&) { return std::nan(""); }),
                               InvalidArgument,
                               "performance function: expected a finite number, found nan");
  EXPECT_THROW(OptimiseSettings(m, std::function<double(const ObjectModel&)>()), InvalidArgument);
}

TEST(OptimiseResultJsonTest, RoundTripAndMalformedInput) {
  const OptimiseResult r = OptimiseSettings(ThreeVariables(), Bowl({1.75, 0.5, 1.0}, {3, 1, 2}));
  const std::string text = ToJson(r).dump();
  EXPECT_EQ(OptimiseResultFromJson(nlohmann::json::parse(text), "trace.json"), r);
  EXPECT_EQ(ToJson(OptimiseResultFromJson(nlohmann::json::parse(text), "trace.json")).dump(), text);
  const auto error = [](nlohmann::json j) {
    return testing::MessageOf<InputError>([&] { OptimiseResultFromJson(j, "trace.json"); });
  };
  nlohmann::json j = nlohmann::json::parse(text);
  j["trace"][3]["iteration"] = 4;
  EXPECT_EQ(error(j), "trace.json:/trace/3/iteration: expected an integer in [3, 3], found 4");
  j = nlohmann::json::parse(text);
  j["settings"][0]["order"] = 0;
  EXPECT_EQ(error(j), "trace.json:/settings/0/order: expected an integer in [1, 3], found 0");
  j = nlohmann::json::parse(text);
  j["settings"][1]["weight"] = -0.5;
  EXPECT_EQ(error(j), "trace.json:/settings/1/weight: expected a weight >= 0, found -0.5");
  j = nlohmann::json::parse(text);
  j["trace"][0]["accepted"] = 1;
  EXPECT_EQ(error(j), "trace.json:/trace/0/accepted: expected true or false, found the number 1");
}

}  // namespace
}  // namespace apprentice::pbd
