// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The demonstrator's random numbers: a seeded std::mt19937_64 (whose raw
/// output the C++ standard fixes) with uniform and normal draws computed here,
/// not by std::uniform_real_distribution / std::normal_distribution, whose
/// algorithms differ between standard libraries. The same seed therefore gives
/// the same bytes with every compiler.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <string_view>

namespace apprentice::demonstrator {

/// SplitMix64's finaliser: a bijective 64-bit mix (Steele, Lea & Flood 2014).
inline uint64_t MixBits(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// FNV-1a over `text`, mixed into `state`.
inline uint64_t MixString(uint64_t state, std::string_view text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ULL;
  return MixBits(state ^ h);
}

/// The seed of one recording's random stream from (seed, object, kind,
/// index): independent of which other recordings are generated, so one object
/// generated alone gives the same recordings as within the whole set.
inline uint64_t DeriveSeed(uint64_t seed, std::string_view object, std::string_view kind,
                           uint64_t index) {
  return MixBits(MixString(MixString(MixBits(seed), object), kind) ^ MixBits(index));
}

/// A random stream. Draws happen in program order, so a fixed seed gives a
/// fixed sequence.
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}

  /// Uniform on [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform on [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [lo, hi] (both included). @pre lo <= hi.
  int UniformInt(int lo, int hi) {
    const auto span = static_cast<uint64_t>(static_cast<int64_t>(hi) - lo + 1);
    // Multiply-shift on the top 32 bits: bias below 2^-^3^2 for small spans.
    const uint64_t r = (engine_() >> 32) * span >> 32;
    return lo + static_cast<int>(r);
  }
  /// True with probability p.
  bool Bernoulli(double p) { return Uniform() < p; }
  /// Standard normal (Box-Muller; the second value is kept for the next call).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - Uniform();  // (0, 1]: log(u1) is finite
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }
  /// Normal with mean `mean` and standard deviation `sd`.
  double Normal(double mean, double sd) { return mean + sd * Normal(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace apprentice::demonstrator
