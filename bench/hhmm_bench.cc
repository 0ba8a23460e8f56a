// SPDX-License-Identifier: Apache-2.0
//
// The two-level HHMM's inference (models/hhmm.h) against the plain HMM engine
// on Flatten() of the same product states: forward-backward, the E-step and
// Viterbi, on two models with random production log-likelihoods (T = 3000):
//   seed000 -- seed 000's shape: 8 activities of which 2 free primitives
//              (APPRH, RETRT), 19 single-state primitives, 6 of them shared;
//   large   -- 30 activities (4 free), 60 primitives of 3-state left-to-right
//              sub-chains, every non-free primitive in two activities.
// Items per second are frames per second. The flat chain's T x S
// log-likelihoods are gathered outside the timing (the HHMM reads T x P).
// bench/hhmm.sh runs it; informational only, never a test threshold.
//
//   hhmm_bench [benchmark flags]

#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "apprentice/models/hhmm.h"
#include "apprentice/models/hmm.h"

namespace {

using namespace apprentice::models;

constexpr Eigen::Index kFrames = 3000;

// Three states left to right: stay 0.7, else advance; the last exits with 0.3.
StateChain ThreeStateLeftToRight() {
  Eigen::Matrix3d a;
  a << 0.7, 0.3, 0.0, 0.0, 0.7, 0.3, 0.0, 0.0, 0.7;
  return StateChain(Eigen::Vector3d(1.0, 0.0, 0.0), a, Eigen::Vector3d(0.0, 0.0, 0.3));
}

// An activity over `slots`: mostly its next slot, a self-repeat (a primitive
// lasting several frames as in seed 000 eq. 4), sometimes a jump back.
HhmmActivity Activity(std::string name, std::vector<int32_t> slots, double repeat) {
  const auto n = static_cast<Eigen::Index>(slots.size());
  HhmmActivity a{std::move(name), std::move(slots), Eigen::VectorXd::Zero(n),
                 Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd::Zero(n)};
  // Mostly entered at its first slot, but at any; any slot may end it (as
  // EM leaves them): the flat chain's exit x entry blocks are then dense.
  a.initial.setConstant(n > 1 ? 0.3 / static_cast<double>(n - 1) : 1.0);
  a.initial(0) = n > 1 ? 0.7 : 1.0;
  for (Eigen::Index s = 0; s < n; ++s) {
    a.transitions(s, s) = repeat;
    if (s + 1 < n) {
      a.transitions(s, s + 1) = 0.8 * (1.0 - repeat);
      a.transitions(s, 0) += 0.1 * (1.0 - repeat);
      a.end(s) = 0.1 * (1.0 - repeat);
    } else {
      a.end(s) = 1.0 - repeat;
    }
  }
  return a;
}

NetworkGrammar Top(Eigen::Index k) {
  NetworkGrammar g{Eigen::VectorXd::Constant(k, 1.0 / static_cast<double>(k)),
                   Eigen::MatrixXd::Constant(k, k, 1.0 / static_cast<double>(k - 1)), std::nullopt};
  g.transitions.diagonal().setZero();
  return g;
}

HhmmStructure Seed000() {
  std::vector<HhmmPrimitive> primitives;
  primitives.push_back({"APPRH", SingleStatePrimitiveChain()});
  primitives.push_back({"RETRT", SingleStatePrimitiveChain()});
  for (int p = 2; p < 19; ++p) {
    primitives.push_back({"P" + std::to_string(p), SingleStatePrimitiveChain()});
  }
  std::vector<HhmmActivity> activities;
  activities.push_back(Activity("APPRH", {0}, 0.9));
  activities.push_back(Activity("RETRT", {1}, 0.9));
  // 17 primitives over 6 activities, then 6 of them (2..7) used again elsewhere.
  const std::vector<std::vector<int32_t>> slots = {{2, 3, 4, 5},   {6, 7, 8, 2},    {9, 10, 11, 3},
                                                   {12, 13, 4, 5}, {14, 15, 16, 6}, {17, 18, 7}};
  for (size_t k = 0; k < slots.size(); ++k) {
    activities.push_back(Activity("A" + std::to_string(k), slots[k], 0.9));
  }
  return HhmmStructure(std::move(primitives), std::move(activities), Top(8));
}

HhmmStructure Large() {
  std::vector<HhmmPrimitive> primitives;
  for (int p = 0; p < 60; ++p)
    primitives.push_back({"P" + std::to_string(p), ThreeStateLeftToRight()});
  std::vector<HhmmActivity> activities;
  for (int k = 0; k < 4; ++k) activities.push_back(Activity("P" + std::to_string(k), {k}, 0.3));
  // 56 primitives (4..59), each in two of the 26 other activities.
  std::vector<std::vector<int32_t>> slots(26);
  for (int i = 0; i < 112; ++i) slots[static_cast<size_t>(i % 26)].push_back(4 + (i * 3) % 56);
  for (size_t k = 0; k < slots.size(); ++k) {
    activities.push_back(Activity("A" + std::to_string(k), slots[k], 0.3));
  }
  return HhmmStructure(std::move(primitives), std::move(activities), Top(30));
}

struct Fixture {
  explicit Fixture(HhmmStructure s)
      : structure(std::move(s)),
        flat(structure.Flatten()),
        production(kFrames, structure.num_production_states()) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal(-20.0, 5.0);
    for (Eigen::Index t = 0; t < production.rows(); ++t) {
      for (Eigen::Index i = 0; i < production.cols(); ++i) production(t, i) = normal(rng);
    }
    product = structure.GatherProductColumns(production);
  }
  HhmmStructure structure;
  StateChain flat;
  LogLikelihoodMatrix production, product;
};

const Fixture& Get(int which) {
  static const Fixture seed000(Seed000()), large(Large());
  return which == 0 ? seed000 : large;
}

void Label(benchmark::State& state, const Fixture& f) {
  state.SetItemsProcessed(state.iterations() * kFrames);
  state.SetLabel(std::to_string(f.structure.num_product_states()) + " product states, " +
                 std::to_string(f.flat.num_nonzero_transitions()) + " flat non-zeros, " +
                 (f.flat.uses_sparse_kernels() ? "sparse" : "dense") + " flat kernels");
}

void BM_HhmmForwardBackward(benchmark::State& state) {
  const Fixture& f = Get(static_cast<int>(state.range(0)));
  HhmmPosteriors p;
  HhmmWorkspace w;
  for (auto _ : state) {
    HhmmForwardBackward(f.structure, f.production, {}, p, w);
    benchmark::DoNotOptimize(p.product.data());
  }
  Label(state, f);
}

void BM_HhmmExpectation(benchmark::State& state) {
  const Fixture& f = Get(static_cast<int>(state.range(0)));
  LogLikelihoodMatrix g;
  HhmmWorkspace w;
  for (auto _ : state) {
    HhmmCounts c = HhmmCounts::Zero(f.structure);
    HhmmExpectation(f.structure, f.production, {}, c, g, w);
    benchmark::DoNotOptimize(g.data());
  }
  Label(state, f);
}

void BM_FlatForwardBackward(benchmark::State& state) {
  const Fixture& f = Get(static_cast<int>(state.range(0)));
  Posteriors p;
  ForwardBackwardWorkspace w;
  for (auto _ : state) {
    ForwardBackward(f.flat, f.product, p, w);
    benchmark::DoNotOptimize(p.gamma.data());
  }
  Label(state, f);
}

void BM_HhmmViterbi(benchmark::State& state) {
  const Fixture& f = Get(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    HhmmPath p = HhmmViterbi(f.structure, f.production);
    benchmark::DoNotOptimize(p.product_states.data());
  }
  Label(state, f);
}

void BM_FlatViterbi(benchmark::State& state) {
  const Fixture& f = Get(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    ViterbiPath p = Viterbi(f.flat, f.product);
    benchmark::DoNotOptimize(p.states.data());
  }
  Label(state, f);
}

// Argument 0 = seed000, 1 = large.
BENCHMARK(BM_HhmmForwardBackward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlatForwardBackward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HhmmExpectation)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HhmmViterbi)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlatViterbi)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
