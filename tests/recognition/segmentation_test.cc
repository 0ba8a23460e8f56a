// SPDX-License-Identifier: Apache-2.0
// Tests of the trial decoders (src/recognition/segmentation_methods.cc) on
// synthetic trials generated here from a known action grammar, known duration
// distributions and a simulated classifier of known confusion.
#include "apprentice/recognition/segmentation_methods.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "../test_util.h"
#include "apprentice/core/error.h"
#include "apprentice/demonstrator/random.h"

namespace apprentice::recognition {
namespace {

using demonstrator::Rng;

// A negative-binomial duration: the sum of n geometric durations on {1, 2, ...}
// with continuation probability p (mean n / (1 - p), variance n p / (1 - p)^2).
int64_t SampleDuration(Rng& rng, int n, double p) {
  int64_t d = 0;
  for (int i = 0; i < n; ++i) {
    d += 1;
    while (rng.Bernoulli(p)) d += 1;
  }
  return d;
}

struct ActionSpec {
  int n = 1;
  double p = 0.5;
};

// Runs of a task grammar: from action a go to (a + 1) mod K with 0.7, to
// (a + 2) mod K otherwise (never a itself); durations from `specs`.
std::vector<int32_t> SampleTrial(Rng& rng, const std::vector<ActionSpec>& specs, int runs) {
  const auto k = static_cast<int32_t>(specs.size());
  std::vector<int32_t> labels;
  auto a = static_cast<int32_t>(rng.UniformInt(0, k - 1));
  for (int r = 0; r < runs; ++r) {
    const int64_t d =
        SampleDuration(rng, specs[static_cast<size_t>(a)].n, specs[static_cast<size_t>(a)].p);
    labels.insert(labels.end(), static_cast<size_t>(d), a);
    a = (a + (k > 2 && !rng.Bernoulli(0.7) ? 2 : 1)) % k;
  }
  return labels;
}

// A classifier that is right with probability `accuracy` per frame, except in
// error bursts (start probability `burst`, geometric length of mean 3) during
// which it says one wrong class: per-frame classifiers err in runs, which is
// what makes them over-segment.
FrameClassifierOutput SimulateClassifier(Rng& rng, const std::vector<int32_t>& truth, int32_t k,
                                         double accuracy, double burst) {
  FrameClassifierOutput out;
  out.probabilities = FrameMatrix::Zero(static_cast<Eigen::Index>(truth.size()), k);
  int32_t burst_class = -1;
  for (size_t t = 0; t < truth.size(); ++t) {
    if (burst_class >= 0 && !rng.Bernoulli(2.0 / 3.0)) burst_class = -1;
    if (burst_class < 0 && rng.Bernoulli(burst)) {
      burst_class = (truth[t] + rng.UniformInt(1, k - 1)) % k;
    }
    int32_t d = truth[t];
    if (burst_class >= 0 && burst_class != truth[t]) {
      d = burst_class;
    } else if (!rng.Bernoulli(accuracy)) {
      d = (truth[t] + rng.UniformInt(1, k - 1)) % k;
    }
    out.decisions.push_back(d);
    // Probabilities: 0.75 on the decision (about P(truth = decision)), the
    // rest spread evenly.
    for (int32_t c = 0; c < k; ++c) {
      out.probabilities(static_cast<Eigen::Index>(t), c) =
          c == d ? 0.75 : 0.25 / static_cast<double>(k - 1);
    }
  }
  return out;
}

// Labels of maximal runs (the segment sequence).
std::vector<int32_t> RunLabels(const std::vector<int32_t>& labels) {
  std::vector<int32_t> out;
  for (size_t t = 0; t < labels.size(); ++t) {
    if (t == 0 || labels[t] != labels[t - 1]) out.push_back(labels[t]);
  }
  return out;
}

// Segmental edit score (Lea et al. 2016, MS-TCN's evaluation): 1 - Levenshtein
// distance of the run-label sequences / the longer one's length.
double EditScore(const std::vector<int32_t>& predicted, const std::vector<int32_t>& truth) {
  const std::vector<int32_t> p = RunLabels(predicted), q = RunLabels(truth);
  std::vector<std::vector<size_t>> d(p.size() + 1, std::vector<size_t>(q.size() + 1));
  for (size_t i = 0; i <= p.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= q.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= p.size(); ++i) {
    for (size_t j = 1; j <= q.size(); ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (p[i - 1] == q[j - 1] ? 0 : 1)});
    }
  }
  return 1.0 - static_cast<double>(d[p.size()][q.size()]) /
                   static_cast<double>(std::max(p.size(), q.size()));
}

double Accuracy(const std::vector<int32_t>& predicted, const std::vector<int32_t>& truth) {
  int64_t right = 0;
  for (size_t t = 0; t < truth.size(); ++t) right += predicted[t] == truth[t] ? 1 : 0;
  return static_cast<double>(right) / static_cast<double>(truth.size());
}

// ---------------------------------------------------------------------------
// (1) Fitted grammar, confusion and durations equal hand counts.

// Trial 0: labels 0 0 1 1 1 _ 2 2 (a gap at frame 5), decisions 0 1 1 1 0 2 2 2;
// trial 1: labels 1 1 0 0 0, decisions 1 1 0 2 0.
struct TinyExample {
  std::vector<LabelTrack> truth{LabelTrack({0, 0, 1, 1, 1, kUnlabelled, 2, 2}),
                                LabelTrack({1, 1, 0, 0, 0})};
  std::vector<FrameClassifierOutput> outputs{{{0, 1, 1, 1, 0, 2, 2, 2}, FrameMatrix()},
                                             {{1, 1, 0, 2, 0}, FrameMatrix()}};
};

TEST(ClassifierHmmTest, GrammarConfusionAndDurationsEqualHandCounts) {
  const TinyExample ex;
  const ClassifierHmm hmm = ClassifierHmm::Fit(ex.truth, ex.outputs, 3,
                                               {.duration = {.model = DurationModel::kGeometric}});
  const io::Json d = hmm.Describe();
  // Runs: trial 0 = 0(2) -> 1(3), gap, 2(2); trial 1 = 1(2) -> 0(3). Counted by
  // hand: first runs {0, 1}, adjacent pairs 0->1 and 1->0 (the gap breaks
  // 1 -> 2). With pseudo-count 1 on initial and every j != i (no end, no repeat):
  //   initial = (1+1, 1+1, 0+1) / 5
  //   row 0: to 1: 1+1, to 2: 0+1 -> / 3
  //   row 1: to 0: 1+1, to 2: 0+1 -> / 3
  //   row 2: to 0: 0+1, to 1: 0+1 -> / 2
  const std::vector<double> initial = {0.4, 0.4, 0.2};
  const std::vector<std::vector<double>> transitions = {
      {0.0, 2.0 / 3, 1.0 / 3}, {2.0 / 3, 0.0, 1.0 / 3}, {0.5, 0.5, 0.0}};
  EXPECT_FALSE(d["grammar"].contains("end"));
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(d["grammar"]["initial"][i].get<double>(), initial[i], 1e-12);
    for (size_t j = 0; j < 3; ++j) {
      EXPECT_NEAR(d["grammar"]["transitions"][i][j].get<double>(), transitions[i][j], 1e-12);
    }
  }
  // Confusion counts on labelled frames (the unlabelled frame 5 is left out):
  //   truth 0: decisions 0, 1 (trial 0) and 0, 2, 0 (trial 1) -> (3, 1, 1)
  //   truth 1: decisions 1, 1, 0 and 1, 1                     -> (1, 4, 0)
  //   truth 2: decisions 2, 2                                  -> (0, 0, 2)
  // plus 1 per cell, rows normalised.
  const std::vector<std::vector<double>> confusion = {
      {4.0 / 8, 2.0 / 8, 2.0 / 8}, {2.0 / 8, 5.0 / 8, 1.0 / 8}, {1.0 / 5, 1.0 / 5, 3.0 / 5}};
  for (size_t i = 0; i < 3; ++i) {
    for (size_t j = 0; j < 3; ++j) {
      EXPECT_NEAR(d["confusion"][i][j].get<double>(), confusion[i][j], 1e-12);
    }
  }
  // Run lengths: action 0 {2, 3}, action 1 {3, 2}, action 2 {2}: geometric
  // self-loops 1 - 1/2.5 = 0.6 and 1 - 1/2 = 0.5.
  EXPECT_NEAR(d["actions"][0]["mean_duration"].get<double>(), 2.5, 1e-12);
  EXPECT_NEAR(d["actions"][0]["duration_variance"].get<double>(), 0.25, 1e-12);
  EXPECT_NEAR(d["actions"][0]["self_loop"].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(d["actions"][2]["self_loop"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ(d["states"].get<int>(), 3);

  // Scaled likelihoods: priors = (labelled frames + 1) / total = (6, 6, 3) / 15.
  std::vector<FrameClassifierOutput> soft = ex.outputs;
  for (auto& o : soft)
    o.probabilities =
        FrameMatrix::Constant(static_cast<Eigen::Index>(o.decisions.size()), 3, 1.0 / 3);
  const io::Json s =
      ClassifierHmm::Fit(ex.truth, soft, 3, {.emission = ClassifierEmissionKind::kScaledLikelihood})
          .Describe();
  EXPECT_NEAR(s["priors"][0].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(s["priors"][2].get<double>(), 0.2, 1e-12);
  EXPECT_FALSE(s.contains("confusion"));
}

// ---------------------------------------------------------------------------
// (2) kFitted recovers the negative binomial's n and p.

TEST(ClassifierHmmTest, FittedDurationsRecoverNegativeBinomial) {
  // Action 0: n = 4, p = 0.8 (mean 20, variance 80); action 1: n = 2, p = 0.9
  // (mean 20, variance 180). 600 runs of each, seeded. Tolerance: n exactly,
  // p within 0.02 (the moment estimates' standard errors at 600 runs give
  // n^  in  [3.8, 4.3] and [1.9, 2.2] before rounding, p^ +/- 0.005).
  Rng rng(20261215);
  const std::vector<ActionSpec> specs = {{4, 0.8}, {2, 0.9}};
  std::vector<LabelTrack> truth;
  std::vector<FrameClassifierOutput> outputs;
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<int32_t> labels = SampleTrial(rng, specs, 60);
    truth.emplace_back(labels);
    outputs.push_back({labels, FrameMatrix()});
  }
  const io::Json d = ClassifierHmm::Fit(truth, outputs, 2).Describe();
  EXPECT_EQ(d["duration_model"], "fitted");
  for (size_t k = 0; k < 2; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(d["actions"][k]["runs"].get<int>(), 600);
    EXPECT_EQ(d["actions"][k]["states"].get<int>(), specs[k].n);
    EXPECT_NEAR(d["actions"][k]["self_loop"].get<double>(), specs[k].p, 0.02);
  }
}

TEST(ClassifierHmmTest, DurationChainLengthsFollowTheOptions) {
  // Runs of 10 frames only (variance 0): kFitted would take n = m = 10 and
  // p = 0, but min_self_loop 0.1 caps n at floor(10 * 0.9) = 9 (p = 0.1);
  // kLeftToRight takes states_per_action = 4 (p = 1 - 4/10), and a cap of
  // max_states = 3 wins for kFitted.
  const std::vector<int32_t> labels = [] {
    std::vector<int32_t> l;
    for (int r = 0; r < 6; ++r) l.insert(l.end(), 10, r % 2);
    return l;
  }();
  const std::vector<LabelTrack> truth = {LabelTrack(labels)};
  const std::vector<FrameClassifierOutput> outputs = {{labels, FrameMatrix()}};
  const io::Json fitted = ClassifierHmm::Fit(truth, outputs, 2).Describe();
  EXPECT_EQ(fitted["actions"][0]["states"].get<int>(), 9);
  EXPECT_NEAR(fitted["actions"][0]["self_loop"].get<double>(), 0.1, 1e-12);
  const io::Json ltr =
      ClassifierHmm::Fit(truth, outputs, 2, {.duration = {.model = DurationModel::kLeftToRight}})
          .Describe();
  EXPECT_EQ(ltr["actions"][1]["states"].get<int>(), 4);
  EXPECT_NEAR(ltr["actions"][1]["self_loop"].get<double>(), 0.6, 1e-12);
  const io::Json capped =
      ClassifierHmm::Fit(truth, outputs, 2, {.duration = {.max_states = 3}}).Describe();
  EXPECT_EQ(capped["actions"][0]["states"].get<int>(), 3);
  EXPECT_EQ(capped["states"].get<int>(), 6);
}

// ---------------------------------------------------------------------------
// (3) Viterbi labels equal the best of all state paths, enumerated.

// log p(path, decisions) of the flat network, composed here from the fitted
// parameters in Describe() by network.h's formulas (an independent
// re-implementation of the composition).
struct FlatModel {
  std::vector<int32_t> action, local;
  std::vector<double> self_loop;  // per action
  std::vector<int> last;          // per action: its last local state
  std::vector<double> initial;
  std::vector<std::vector<double>> grammar, confusion;  // confusion empty when scaled
  std::vector<double> priors;
  double weight = 1.0;

  explicit FlatModel(const io::Json& d) : weight(d["emission_weight"].get<double>()) {
    for (size_t k = 0; k < d["actions"].size(); ++k) {
      const int n = d["actions"][k]["states"].get<int>();
      for (int s = 0; s < n; ++s) {
        action.push_back(static_cast<int32_t>(k));
        local.push_back(s);
      }
      self_loop.push_back(d["actions"][k]["self_loop"].get<double>());
      last.push_back(n - 1);
    }
    initial = d["grammar"]["initial"].get<std::vector<double>>();
    grammar = d["grammar"]["transitions"].get<std::vector<std::vector<double>>>();
    if (d.contains("confusion")) {
      confusion = d["confusion"].get<std::vector<std::vector<double>>>();
    } else {
      priors = d["priors"].get<std::vector<double>>();
    }
  }
  double LogEmission(size_t state, int32_t decision, const FrameMatrix& probs, size_t t) const {
    const auto a = static_cast<size_t>(action[state]);
    if (!confusion.empty()) return weight * std::log(confusion[a][static_cast<size_t>(decision)]);
    return weight * (std::log(probs(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(a))) -
                     std::log(priors[a]));
  }
  double Transition(size_t from, size_t to) const {
    const auto a = static_cast<size_t>(action[from]), b = static_cast<size_t>(action[to]);
    const double p = self_loop[a];
    if (a == b) {
      if (local[to] == local[from]) return p;
      return local[to] == local[from] + 1 ? 1.0 - p : 0.0;
    }
    if (local[from] != last[a] || local[to] != 0) return 0.0;
    return (1.0 - p) * grammar[a][b];
  }
  double LogPath(const std::vector<size_t>& path, const std::vector<int32_t>& decisions,
                 const FrameMatrix& probs) const {
    const auto a0 = static_cast<size_t>(action[path[0]]);
    double lp =
        local[path[0]] == 0 ? std::log(initial[a0]) : -std::numeric_limits<double>::infinity();
    for (size_t t = 0; t < path.size(); ++t) {
      if (t > 0) lp += std::log(Transition(path[t - 1], path[t]));
      lp += LogEmission(path[t], decisions.empty() ? 0 : decisions[t], probs, t);
    }
    return lp;  // no end probabilities: a trial may stop in any state
  }
  // Labels of the most probable of all N^T state paths.
  std::vector<int32_t> BruteForce(const std::vector<int32_t>& decisions, const FrameMatrix& probs,
                                  size_t frames) const {
    const size_t n = action.size();
    std::vector<size_t> path(frames, 0), best;
    double best_lp = -std::numeric_limits<double>::infinity();
    while (true) {
      const double lp = LogPath(path, decisions, probs);
      if (lp > best_lp) {
        best_lp = lp;
        best = path;
      }
      size_t i = 0;
      while (i < frames && ++path[i] == n) path[i++] = 0;
      if (i == frames) break;
    }
    std::vector<int32_t> labels;
    for (size_t s : best) labels.push_back(action[s]);
    return labels;
  }
  // Per frame the action of largest marginal Sigma_paths p(path, x) [action at t],
  // summed over all N^T state paths (relative to the best path, so no underflow).
  std::vector<int32_t> BruteForceMarginals(const std::vector<int32_t>& decisions,
                                           const FrameMatrix& probs, size_t frames) const {
    const size_t n = action.size();
    const size_t k = self_loop.size();
    // Two sweeps over the paths: the best log probability, then the sums.
    std::vector<std::vector<double>> marginal(frames, std::vector<double>(k, 0.0));
    double best_lp = -std::numeric_limits<double>::infinity();
    for (int sweep = 0; sweep < 2; ++sweep) {
      std::vector<size_t> path(frames, 0);
      while (true) {
        const double lp = LogPath(path, decisions, probs);
        if (sweep == 0) {
          best_lp = std::max(best_lp, lp);
        } else if (lp > -std::numeric_limits<double>::infinity()) {
          for (size_t t = 0; t < frames; ++t) {
            marginal[t][static_cast<size_t>(action[path[t]])] += std::exp(lp - best_lp);
          }
        }
        size_t i = 0;
        while (i < frames && ++path[i] == n) path[i++] = 0;
        if (i == frames) break;
      }
    }
    std::vector<int32_t> labels;
    for (size_t t = 0; t < frames; ++t) {
      labels.push_back(static_cast<int32_t>(
          std::max_element(marginal[t].begin(), marginal[t].end()) - marginal[t].begin()));
    }
    return labels;
  }
};

TEST(ClassifierHmmTest, DecodeEqualsBruteForceOverAllPaths) {
  // Viterbi: the best of all paths; posterior: the argmax of the summed marginals.
  // Training: runs of 2-4 frames of two actions, a noisy classifier.
  const std::vector<int32_t> l0 = {0, 0, 0, 1, 1, 0, 0, 1, 1, 1, 1, 0, 0};
  const std::vector<int32_t> l1 = {1, 1, 0, 0, 0, 0, 1, 1, 0, 0};
  const std::vector<int32_t> d0 = {0, 1, 0, 1, 1, 0, 0, 0, 1, 1, 1, 0, 1};
  const std::vector<int32_t> d1 = {1, 0, 0, 0, 1, 0, 1, 1, 0, 1};
  const std::vector<LabelTrack> truth = {LabelTrack(l0), LabelTrack(l1)};
  const std::vector<int32_t> test_decisions = {0, 1, 1, 0, 1, 1, 0};
  FrameMatrix test_probs(7, 2);
  test_probs.col(0) << 0.7, 0.45, 0.2, 0.55, 0.4, 0.1, 0.8;
  test_probs.col(1) = 1.0 - test_probs.col(0).array();
  auto soft = [](const std::vector<int32_t>& dec) {
    FrameMatrix p(static_cast<Eigen::Index>(dec.size()), 2);
    for (size_t t = 0; t < dec.size(); ++t) {
      p(static_cast<Eigen::Index>(t), dec[t]) = 0.7;
      p(static_cast<Eigen::Index>(t), 1 - dec[t]) = 0.3;
    }
    return p;
  };
  const std::vector<FrameClassifierOutput> outputs = {{d0, soft(d0)}, {d1, soft(d1)}};
  const std::vector<ClassifierHmmOptions> variants = {
      {.duration = {.model = DurationModel::kGeometric}},
      {.duration = {.model = DurationModel::kLeftToRight, .states_per_action = 2}},
      {.duration = {.model = DurationModel::kFitted}, .emission_weight = 0.5},
      {.duration = {.model = DurationModel::kGeometric}, .emission_weight = 0.3},
      {.emission = ClassifierEmissionKind::kScaledLikelihood,
       .duration = {.model = DurationModel::kLeftToRight, .states_per_action = 2}},
      {.emission = ClassifierEmissionKind::kScaledLikelihood,
       .duration = {.model = DurationModel::kGeometric},
       .emission_weight = 2.0}};
  for (size_t v = 0; v < variants.size(); ++v) {
    SCOPED_TRACE(v);
    const ClassifierHmm hmm = ClassifierHmm::Fit(truth, outputs, 2, variants[v]);
    const FlatModel flat(hmm.Describe());
    ASSERT_LE(flat.action.size(), 6u);  // 6^7 = 279 936 paths at most
    const bool scaled = variants[v].emission == ClassifierEmissionKind::kScaledLikelihood;
    auto check = [&](const std::vector<int32_t>& dec, const FrameMatrix& probs) {
      const std::vector<int32_t> used = scaled ? std::vector<int32_t>() : dec;
      const LabelTrack decoded = hmm.Decode({used, probs});
      EXPECT_EQ(decoded.labels(), flat.BruteForce(used, probs, dec.size()));
      // The same model decoded by posterior marginals (DecodeRule::kPosterior).
      ClassifierHmmOptions posterior = variants[v];
      posterior.decode = DecodeRule::kPosterior;
      const ClassifierHmm marginal_hmm = ClassifierHmm::Fit(truth, outputs, 2, posterior);
      EXPECT_EQ(marginal_hmm.Decode({used, probs}).labels(),
                flat.BruteForceMarginals(used, probs, dec.size()));
    };
    // The fixed 7-frame trial, then every binary decision sequence of 5
    // frames (each with probabilities drawn around it) and a 1-frame trial.
    check(test_decisions, test_probs);
    Rng rng(v);
    for (size_t frames : {1u, 5u}) {
      for (uint32_t bits = 0; bits < (1u << frames); ++bits) {
        SCOPED_TRACE(::testing::Message() << frames << " frames, decisions " << bits);
        std::vector<int32_t> dec;
        FrameMatrix probs(static_cast<Eigen::Index>(frames), 2);
        for (size_t t = 0; t < frames; ++t) {
          dec.push_back(static_cast<int32_t>((bits >> t) & 1u));
          const double q = rng.Uniform(0.5, 0.95);
          probs(static_cast<Eigen::Index>(t), dec.back()) = q;
          probs(static_cast<Eigen::Index>(t), 1 - dec.back()) = 1.0 - q;
        }
        check(dec, probs);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// (4) Duration models cut the over-segmentation of a bursty classifier.

TEST(ClassifierHmmTest, DurationModelsCutOverSegmentation) {
  Rng rng(7);
  const std::vector<ActionSpec> specs = {{5, 0.8}, {4, 0.85}, {6, 0.75}, {3, 0.9}};
  auto make = [&](int trials) {
    std::pair<std::vector<LabelTrack>, std::vector<FrameClassifierOutput>> set;
    for (int i = 0; i < trials; ++i) {
      const std::vector<int32_t> labels = SampleTrial(rng, specs, 10);
      set.first.emplace_back(labels);
      set.second.push_back(SimulateClassifier(rng, labels, 4, 0.8, 0.06));
    }
    return set;
  };
  const auto train = make(12);
  const auto test = make(6);
  struct Score {
    double accuracy = 0, edit = 0;
    int64_t segments = 0;
  };
  auto score = [&](const std::vector<std::vector<int32_t>>& predicted) {
    Score s;
    int64_t frames = 0, right = 0;
    for (size_t i = 0; i < predicted.size(); ++i) {
      const auto& truth = test.first[i].labels();
      right += static_cast<int64_t>(
          std::lround(Accuracy(predicted[i], truth) * static_cast<double>(truth.size())));
      frames += static_cast<int64_t>(truth.size());
      s.edit += EditScore(predicted[i], truth) / static_cast<double>(predicted.size());
      s.segments += static_cast<int64_t>(RunLabels(predicted[i]).size());
    }
    s.accuracy = static_cast<double>(right) / static_cast<double>(frames);
    return s;
  };
  std::vector<std::vector<int32_t>> raw, truth_runs;
  for (size_t i = 0; i < test.second.size(); ++i) {
    raw.push_back(test.second[i].decisions);
    truth_runs.push_back(test.first[i].labels());
  }
  const Score classifier = score(raw), reference = score(truth_runs);
  std::vector<Score> decoded;
  for (const ClassifierHmmOptions& o :
       std::vector<ClassifierHmmOptions>{{.duration = {.model = DurationModel::kGeometric}},
                                         {.duration = {.model = DurationModel::kFitted}},
                                         {.emission = ClassifierEmissionKind::kScaledLikelihood,
                                         .duration = {.model = DurationModel::kFitted}}}) {
    const ClassifierHmm hmm = ClassifierHmm::Fit(train.first, train.second, 4, o);
    std::vector<std::vector<int32_t>> predicted;
    for (const auto& out : test.second) predicted.push_back(hmm.Decode(out).labels());
    decoded.push_back(score(predicted));
  }
  const Score& geometric = decoded[0];
  for (size_t v = 0; v < decoded.size(); ++v) {
    SCOPED_TRACE(v);
    EXPECT_GE(decoded[v].accuracy, classifier.accuracy);
    EXPECT_GT(decoded[v].edit, classifier.edit + 0.3);
  }
  // The duration model: fewer spurious segments and a better edit score than
  // the single geometric state, with the true segment count within 15 %.
  for (size_t v = 1; v < decoded.size(); ++v) {
    SCOPED_TRACE(v);
    EXPECT_LT(decoded[v].segments, geometric.segments);
    EXPECT_GT(decoded[v].edit, geometric.edit);
    EXPECT_NEAR(static_cast<double>(decoded[v].segments), static_cast<double>(reference.segments),
                0.15 * reference.segments);
  }
  EXPECT_GT(classifier.segments, 3 * reference.segments);  // the simulated over-segmentation
}

// ---------------------------------------------------------------------------
// (5) GaussianHmmNetwork on well-separated synthetic Gaussian actions.

// Action a has a + 1 hidden states (1, 2, 3); state s of action a emits
// N((3a, 3s), 0.3^2) in 2-D for 6-10 frames. Trials: 6 segments, the next
// action drawn uniformly from the other two.
struct GaussianTrials {
  std::vector<FrameMatrix> features;
  std::vector<LabelTrack> truth;
};

GaussianTrials MakeGaussianTrials(Rng& rng, int trials) {
  GaussianTrials out;
  for (int i = 0; i < trials; ++i) {
    std::vector<std::array<double, 2>> rows;
    std::vector<int32_t> labels;
    int a = rng.UniformInt(0, 2);
    for (int seg = 0; seg < 6; ++seg) {
      for (int s = 0; s <= a; ++s) {
        const int frames = rng.UniformInt(6, 10);
        for (int f = 0; f < frames; ++f) {
          rows.push_back({3.0 * a + rng.Normal(0.0, 0.3), 3.0 * s + rng.Normal(0.0, 0.3)});
          labels.push_back(a);
        }
      }
      a = (a + rng.UniformInt(1, 2)) % 3;
    }
    FrameMatrix x(static_cast<Eigen::Index>(rows.size()), 2);
    for (size_t t = 0; t < rows.size(); ++t) {
      x(static_cast<Eigen::Index>(t), 0) = rows[t][0];
      x(static_cast<Eigen::Index>(t), 1) = rows[t][1];
    }
    out.features.push_back(std::move(x));
    out.truth.emplace_back(std::move(labels));
  }
  return out;
}

double NetworkAccuracy(const GaussianHmmNetwork& net, const GaussianTrials& test) {
  int64_t right = 0, frames = 0;
  for (size_t i = 0; i < test.features.size(); ++i) {
    const FrameMatrix& x = test.features[i];
    const LabelTrack decoded = net.Decode(ConstFramesView(x.data(), x.rows(), x.cols()));
    for (int64_t t = 0; t < decoded.num_frames(); ++t)
      right += decoded[t] == test.truth[i][t] ? 1 : 0;
    frames += decoded.num_frames();
  }
  return static_cast<double>(right) / static_cast<double>(frames);
}

TEST(GaussianHmmNetworkTest, RecoversBoundariesAndBicPicksGeneratingStates) {
  Rng rng(11);
  const GaussianTrials train = MakeGaussianTrials(rng, 8);
  const GaussianTrials test = MakeGaussianTrials(rng, 3);
  const GaussianHmmNetwork net =
      GaussianHmmNetwork::Fit(train.features, train.truth, 3, {.max_states = 4});
  const io::Json d = net.Describe();
  for (size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    EXPECT_EQ(d["actions"][a]["states"].get<int>(), static_cast<int>(a) + 1);
    EXPECT_EQ(d["actions"][a]["bic"].size(), 4u);
  }
  // The grammar never repeats an action and counts 5 transitions per trial.
  for (size_t a = 0; a < 3; ++a) EXPECT_EQ(d["grammar"]["transitions"][a][a].get<double>(), 0.0);
  EXPECT_GE(NetworkAccuracy(net, test), 0.95);

  const GaussianHmmNetwork mixture =
      GaussianHmmNetwork::Fit(train.features, train.truth, 3,
                              {.emission = GaussianEmissionKind::kMixtureDiagonal,
                               .mixture_components = 2,
                               .max_states = 3});
  EXPECT_EQ(mixture.Describe()["emission"], "mixture_diagonal");
  EXPECT_GE(NetworkAccuracy(mixture, test), 0.95);
}

// ---------------------------------------------------------------------------
// (6) Malformed inputs throw.

TEST(ClassifierHmmTest, MalformedInputsThrow) {
  const TinyExample ex;
  const std::vector<LabelTrack> one_truth = {ex.truth[0]};
  APPRENTICE_EXPECT_THROW_WITH(ClassifierHmm::Fit(one_truth, ex.outputs, 3), InvalidArgument,
                               "expected as many classifier outputs as trials (1), found 2");
  APPRENTICE_EXPECT_THROW_WITH(ClassifierHmm::Fit(ex.truth, ex.outputs, 2), InvalidArgument,
                               "trial 0 frame 6: expected an action id in [0, 2)");
  std::vector<FrameClassifierOutput> bad = ex.outputs;
  bad[1].decisions[2] = 3;
  APPRENTICE_EXPECT_THROW_WITH(ClassifierHmm::Fit(ex.truth, bad, 3), InvalidArgument,
                               "trial 1 frame 2: expected a decision in [0, 3) or −1, found 3");
  bad = ex.outputs;
  bad[0].decisions.pop_back();
  APPRENTICE_EXPECT_THROW_WITH(ClassifierHmm::Fit(ex.truth, bad, 3), InvalidArgument,
                               "trial 0: expected 8 classifier decisions");
  APPRENTICE_EXPECT_THROW_WITH(
      ClassifierHmm::Fit(ex.truth, ex.outputs, 3,
                         {.emission = ClassifierEmissionKind::kScaledLikelihood}),
      InvalidArgument, "needs 8×3 class probabilities, found 0×0");
  const std::vector<LabelTrack> unlabelled = {LabelTrack(3)};
  const std::vector<FrameClassifierOutput> three = {{{0, 1, 0}, FrameMatrix()}};
  APPRENTICE_EXPECT_THROW_WITH(ClassifierHmm::Fit(unlabelled, three, 2), InvalidArgument,
                               "no labelled frame");
  APPRENTICE_EXPECT_THROW_WITH(ClassifierHmm::Fit(ex.truth, ex.outputs, 0), InvalidArgument,
                               "expected at least 1 action, found 0");
  APPRENTICE_EXPECT_THROW_WITH(
      ClassifierHmm::Fit(ex.truth, ex.outputs, 3, {.transition_pseudo_count = -1}), InvalidArgument,
      "transition pseudo-count is -1");
  APPRENTICE_EXPECT_THROW_WITH(ClassifierHmm::Fit(ex.truth, ex.outputs, 3, {.emission_weight = 0}),
                               InvalidArgument, "emission weight is 0");
  APPRENTICE_EXPECT_THROW_WITH(
      ClassifierHmm::Fit(ex.truth, ex.outputs, 3, {.duration = {.states_per_action = 0}}),
      InvalidArgument, "expected both ≥ 1");
  // Scaled likelihoods without pseudo-count: action 2 must have frames.
  std::vector<FrameClassifierOutput> soft = ex.outputs;
  for (auto& o : soft)
    o.probabilities = FrameMatrix::Constant(static_cast<Eigen::Index>(o.decisions.size()), 4, 0.25);
  APPRENTICE_EXPECT_THROW_WITH(
      ClassifierHmm::Fit(
          ex.truth, soft, 4,
          {.emission = ClassifierEmissionKind::kScaledLikelihood, .emission_pseudo_count = 0}),
      InvalidArgument, "action 3 has no labelled training frame");

  const ClassifierHmm hmm = ClassifierHmm::Fit(ex.truth, ex.outputs, 3);
  APPRENTICE_EXPECT_THROW_WITH(hmm.Decode({{0, 5}, FrameMatrix()}), InvalidArgument,
                               "decoded trial frame 1: expected a decision in [0, 3) or −1");
  // A missing decision (-1) contributes likelihood 1; an empty trial decodes to nothing.
  EXPECT_EQ(hmm.Decode({{-1, -1, -1}, FrameMatrix()}).num_frames(), 3);
  EXPECT_EQ(hmm.Decode({{}, FrameMatrix()}).num_frames(), 0);
  // Without pseudo-counts, a decision never seen for any action is impossible.
  const ClassifierHmm strict =
      ClassifierHmm::Fit(ex.truth, ex.outputs, 3, {.emission_pseudo_count = 0});
  const std::vector<LabelTrack> never2_truth = {LabelTrack({0, 0, 1, 1, 2, 2})};
  const std::vector<FrameClassifierOutput> never2_out = {{{0, 0, 1, 1, 1, 1}, FrameMatrix()}};
  const ClassifierHmm never2 =
      ClassifierHmm::Fit(never2_truth, never2_out, 3, {.emission_pseudo_count = 0});
  APPRENTICE_EXPECT_THROW_WITH(never2.Decode({{0, 2}, FrameMatrix()}), InvalidArgument, "no path");
  EXPECT_EQ(strict.Decode({{0, 0, 1}, FrameMatrix()}).num_frames(), 3);

  const ClassifierHmm scaled = ClassifierHmm::Fit(
      ex.truth,
      std::vector<FrameClassifierOutput>{{{}, FrameMatrix::Constant(8, 3, 1.0 / 3)},
                                         {{}, FrameMatrix::Constant(5, 3, 1.0 / 3)}},
      3, {.emission = ClassifierEmissionKind::kScaledLikelihood});
  APPRENTICE_EXPECT_THROW_WITH(scaled.Decode({{}, FrameMatrix::Constant(4, 2, 0.5)}),
                               InvalidArgument, "needs 4×3 class probabilities, found 4×2");
  APPRENTICE_EXPECT_THROW_WITH(scaled.Decode({{}, FrameMatrix::Constant(4, 3, 1.5)}),
                               InvalidArgument, "");
  // Zero probabilities are floored (no -inf), NaN rows are missing frames.
  FrameMatrix q = FrameMatrix::Zero(3, 3);
  q(0, 0) = 1.0;
  q.row(1).setConstant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(scaled.Decode({{}, q}).num_frames(), 3);
}

TEST(GaussianHmmNetworkTest, MalformedInputsThrow) {
  const std::vector<FrameMatrix> x = {FrameMatrix::Random(6, 2), FrameMatrix::Random(4, 2)};
  const std::vector<LabelTrack> y = {LabelTrack({0, 0, 0, 1, 1, 1}), LabelTrack({1, 1, 0, 0})};
  const std::vector<LabelTrack> one = {y[0]};
  APPRENTICE_EXPECT_THROW_WITH(GaussianHmmNetwork::Fit(x, one, 2), InvalidArgument,
                               "expected as many label tracks as feature trials (2), found 1");
  const std::vector<FrameMatrix> ragged = {FrameMatrix::Random(6, 2), FrameMatrix::Random(4, 3)};
  APPRENTICE_EXPECT_THROW_WITH(GaussianHmmNetwork::Fit(ragged, y, 2), InvalidArgument,
                               "trial 1: expected 2 feature columns (as trial 0), found 3");
  const std::vector<FrameMatrix> short_x = {FrameMatrix::Random(5, 2), FrameMatrix::Random(4, 2)};
  APPRENTICE_EXPECT_THROW_WITH(GaussianHmmNetwork::Fit(short_x, y, 2), InvalidArgument,
                               "trial 0: expected 5 labels (one per frame), found 6");
  const std::vector<LabelTrack> unlabelled = {LabelTrack(6), LabelTrack(4)};
  APPRENTICE_EXPECT_THROW_WITH(GaussianHmmNetwork::Fit(x, unlabelled, 2), InvalidArgument,
                               "the training trials have no labelled frame");
  APPRENTICE_EXPECT_THROW_WITH(GaussianHmmNetwork::Fit(x, y, 2, {.min_states = 3, .max_states = 2}),
                               InvalidArgument, "expected 1 ≤ min ≤ max");
  APPRENTICE_EXPECT_THROW_WITH(GaussianHmmNetwork::Fit(x, y, 2, {.variance_floor = 0}),
                               InvalidArgument, "variance floor is 0");
  const std::vector<LabelTrack> bad_label = {LabelTrack({0, 0, 0, 1, 1, 2}), y[1]};
  APPRENTICE_EXPECT_THROW_WITH(GaussianHmmNetwork::Fit(x, bad_label, 2), InvalidArgument,
                               "trial 0 frame 5: expected an action id in [0, 2)");
  const GaussianHmmNetwork net = GaussianHmmNetwork::Fit(x, y, 2, {.max_states = 2});
  const FrameMatrix wrong = FrameMatrix::Zero(3, 1);
  APPRENTICE_EXPECT_THROW_WITH(net.Decode(ConstFramesView(wrong.data(), 3, 1)), InvalidArgument,
                               "expected 2 feature columns (as in training), found 1");
}

// ---------------------------------------------------------------------------
// (7) Determinism and stable descriptions.

TEST(ClassifierHmmTest, DecodeIsDeterministicAndDescribeStable) {
  Rng rng(3);
  const std::vector<ActionSpec> specs = {{3, 0.8}, {2, 0.85}, {4, 0.7}};
  std::vector<LabelTrack> truth;
  std::vector<FrameClassifierOutput> outputs;
  for (int i = 0; i < 4; ++i) {
    const std::vector<int32_t> labels = SampleTrial(rng, specs, 8);
    truth.emplace_back(labels);
    outputs.push_back(SimulateClassifier(rng, labels, 3, 0.8, 0.05));
  }
  const ClassifierHmm a = ClassifierHmm::Fit(truth, outputs, 3);
  const ClassifierHmm b = ClassifierHmm::Fit(truth, outputs, 3);
  EXPECT_EQ(io::DumpJson(a.Describe()), io::DumpJson(b.Describe()));
  EXPECT_EQ(io::DumpJson(a.Describe()), io::DumpJson(a.Describe()));
  for (const auto& o : outputs) EXPECT_EQ(a.Decode(o), b.Decode(o));
  const io::Json d = a.Describe();
  EXPECT_EQ(d["kind"], "classifier_hmm");
  EXPECT_EQ(d["emission"], "confusion");
  EXPECT_EQ(d["actions"].size(), 3u);
}

// A gesture only the held-out subject performed (JIGSAWS Needle_Passing under
// LOUO) has no training frame: the network leaves it out and never decodes it,
// and the other actions keep their ids.
TEST(GaussianHmmNetworkTest, ActionWithoutTrainingFramesIsLeftOut) {
  Rng rng(11);
  const GaussianTrials train = MakeGaussianTrials(rng, 4);
  // Shift every label above 0 up by one: action 1 never occurs in training.
  std::vector<LabelTrack> shifted;
  int32_t max_label = 0;
  for (const LabelTrack& t : train.truth) {
    std::vector<int32_t> v = t.labels();
    for (int32_t& l : v) {
      if (l > 0) ++l;
      max_label = std::max(max_label, l);
    }
    shifted.emplace_back(std::move(v));
  }
  const int32_t num_actions = max_label + 1;
  const GaussianHmmNetwork net =
      GaussianHmmNetwork::Fit(train.features, shifted, num_actions, {.max_states = 3});
  int64_t agree = 0, frames = 0;
  for (size_t i = 0; i < shifted.size(); ++i) {
    const FrameMatrix& x = train.features[i];
    const LabelTrack decoded = net.Decode(ConstFramesView(x.data(), x.rows(), x.cols()));
    for (int64_t t = 0; t < decoded.num_frames(); ++t) {
      EXPECT_NE(decoded[t], 1) << "trial " << i << " frame " << t;
      if (shifted[i][t] != kUnlabelled) {
        ++frames;
        agree += decoded[t] == shifted[i][t] ? 1 : 0;
      }
    }
  }
  EXPECT_GE(static_cast<double>(agree) / static_cast<double>(frames), 0.95);
  const io::Json d = net.Describe();
  ASSERT_TRUE(d.contains("absent_actions"));
  EXPECT_EQ(d["absent_actions"], io::Json::array({1}));
  EXPECT_EQ(d["actions"].size(), static_cast<size_t>(num_actions - 1));
}

TEST(GaussianHmmNetworkTest, FitIsDeterministicAndDescribeStable) {
  Rng rng(5);
  const GaussianTrials train = MakeGaussianTrials(rng, 4);
  const GaussianNetworkOptions o{.emission = GaussianEmissionKind::kMixtureDiagonal,
                                 .mixture_components = 2,
                                 .max_states = 3,
                                 .seed = 9};
  const GaussianHmmNetwork a = GaussianHmmNetwork::Fit(train.features, train.truth, 3, o);
  const GaussianHmmNetwork b = GaussianHmmNetwork::Fit(train.features, train.truth, 3, o);
  EXPECT_EQ(io::DumpJson(a.Describe()), io::DumpJson(b.Describe()));
  for (const FrameMatrix& x : train.features) {
    const ConstFramesView v(x.data(), x.rows(), x.cols());
    EXPECT_EQ(a.Decode(v), b.Decode(v));
  }
}

}  // namespace
}  // namespace apprentice::recognition
