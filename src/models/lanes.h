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

#include <bit>
#include <cmath>
#include <cstring>

#if defined(__AVX512DQ__)
#include <immintrin.h>
#endif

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

// Bit k set where lane k of a comparison of Lanes (a > b, ...) holds: one
// mask instruction with AVX-512, a loop over the lanes elsewhere.
template <class Test>
unsigned LaneBits(Test m) {
  static_assert(sizeof(Test) == sizeof(Lanes), "a comparison of two Lanes");
#if defined(__AVX512DQ__)
  return _mm512_movepi64_mask(std::bit_cast<__m512i>(m));
#else
  unsigned bits = 0;
  for (int k = 0; k < kLanes; ++k) bits |= (m[k] != 0 ? 1u : 0u) << k;
  return bits;
#endif
}

// The 8 x 8 block whose row q is rows[q] (kLanes values each), transposed:
// out[k] holds value k of every row, lane q from rows[q]. Three rounds of
// eight two-register shuffles (24 in all).
inline void Transpose8(const Lanes* rows, Lanes* out) {
  Lanes t[kLanes], u[kLanes];
  for (int p = 0; p < kLanes; p += 2) {
    t[p] = __builtin_shufflevector(rows[p], rows[p + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    t[p + 1] = __builtin_shufflevector(rows[p], rows[p + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  // u[4h + 2c + s]: columns (2s + c, 2s + c + 4) of rows 4h..4h+3.
  for (int h = 0; h < 2; ++h) {
    for (int c = 0; c < 2; ++c) {
      const Lanes x = t[4 * h + c], y = t[4 * h + c + 2];
      u[4 * h + 2 * c] = __builtin_shufflevector(x, y, 0, 1, 8, 9, 4, 5, 12, 13);
      u[4 * h + 2 * c + 1] = __builtin_shufflevector(x, y, 2, 3, 10, 11, 6, 7, 14, 15);
    }
  }
  for (int c = 0; c < 2; ++c) {
    for (int s = 0; s < 2; ++s) {
      const Lanes x = u[2 * c + s], y = u[4 + 2 * c + s];
      out[2 * s + c] = __builtin_shufflevector(x, y, 0, 1, 2, 3, 8, 9, 10, 11);
      out[2 * s + c + 4] = __builtin_shufflevector(x, y, 4, 5, 6, 7, 12, 13, 14, 15);
    }
  }
}

// Sigma of the lanes as a fixed tree (depth 3 instead of a chain of 7 adds).
inline double HorizontalSum(Lanes v) {
  return ((v[0] + v[4]) + (v[2] + v[6])) + ((v[1] + v[5]) + (v[3] + v[7]));
}

// Whether all `count` values are finite: x * 0 is 0 for a finite x and NaN
// for an infinite or NaN one, summed a vector at a time with no early exit
// (Eigen's allFinite ran a scalar compare per value: an eighth of W1's
// Gaussian accumulation).
inline bool AllFinite(const double* p, Eigen::Index count) {
  Lanes acc = Broadcast(0.0);
  Eigen::Index k = 0;
  for (; k + kLanes <= count; k += kLanes) acc += LoadLanes(p + k) * 0.0;
  double rest = 0.0;
  for (; k < count; ++k) rest += p[k] * 0.0;
  return HorizontalSum(acc) + rest == 0.0;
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
