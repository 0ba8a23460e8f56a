// SPDX-License-Identifier: Apache-2.0
#pragma once

// Eight doubles as one value, for the small fixed-width kernels of the
// recursions (hmm.cc) and of the emissions (emissions.cc). This is GCC's and
// Clang's vector extension, not intrinsics: one AVX-512 register here, two
// AVX2 or four SSE2 registers on other x86 machines, chosen by the compiler
// from -march. Written by hand because GCC 12 leaves these loops scalar when
// their trip count is small (8-16 states): the compare-and-select of Viterbi
// and the per-frame state loops of the Gaussian emissions (perf on the
// harness's W1, N = 15, and W5, N * K = 30). Internal to src/models.

#include <cmath>
#include <cstring>

#include <Eigen/Core>

namespace apprentice::models::internal {

using Lanes = double __attribute__((vector_size(64)));
inline constexpr int kLanes = 8;
static_assert(sizeof(Lanes) == kLanes * sizeof(double), "Broadcast and HorizontalSum spell out 8");

// n rounded up to whole Lanes.
constexpr long PaddedToLanes(long n) { return (n + kLanes - 1) / kLanes * kLanes; }

// Unaligned load and store (memcpy compiles to one vector move).
inline Lanes LoadLanes(const double* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void StoreLanes(double* p, Lanes v) { std::memcpy(p, &v, sizeof v); }
// (Not `Lanes{} + x`: 0 + x is not x for x = -0, so GCC would add first.)
inline Lanes Broadcast(double x) { return Lanes{x, x, x, x, x, x, x, x}; }

// Sigma of the lanes as a fixed tree (depth 3 instead of a chain of 7 adds).
inline double HorizontalSum(Lanes v) {
  return ((v[0] + v[4]) + (v[2] + v[6])) + ((v[1] + v[5]) + (v[3] + v[7]));
}

// e^x lane by lane with Eigen's vectorised exp (the same polynomial Eigen's
// array exp uses; it clamps below -709.78, callers keep inputs above -708).
// GCC 12 warns, falsely, that the AVX-512 intrinsics under Eigen's pexp read
// an uninitialised value (their `_mm512_undefined_pd()` pass-through).
#if defined(EIGEN_VECTORIZE_AVX512)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
// Not inlined: GCC evaluates the warning where the intrinsics land, so the
// pragma only holds inside this function (a call per 8 exps costs ~1 %).
[[gnu::noinline]] inline Lanes ExpLanes(Lanes x) {
  return Eigen::internal::pexp<Eigen::internal::Packet8d>(x);
}
#pragma GCC diagnostic pop
#else
inline Lanes ExpLanes(Lanes x) {
  alignas(64) double v[kLanes];
  StoreLanes(v, x);
  Eigen::Map<Eigen::ArrayXd> m(v, kLanes);
  m = m.exp();
  return LoadLanes(v);
}
#endif

// e^x for the x below the vectorised exp's range (x < -708): 0 where e^x is
// below half the smallest denormal (x < -746, so any faithful exp rounds it
// to 0), std::exp otherwise. The same values as std::exp, without libm's slow
// underflow path, which cost W5's training (30 mixture components, most of
// them hundreds of nats below a frame's best) ~10 % in exp and __xflow.
inline double ExpBelowRange(double x) { return x < -746.0 ? 0.0 : std::exp(x); }

}  // namespace apprentice::models::internal
