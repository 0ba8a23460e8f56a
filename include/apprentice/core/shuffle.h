// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seeded randomness that gives the same sequence with every standard
/// library: std::uniform_int_distribution and std::shuffle have
/// implementation-defined algorithms, std::mt19937_64 does not. Used for the
/// kfold shuffle of MakeFolds and the SVM's ungrouped inner folds.

#include <cstddef>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace apprentice {

/// Uniform integer in [0, n) by rejection sampling. @pre n >= 1.
inline uint64_t UniformBelow(std::mt19937_64& rng, uint64_t n) {
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  uint64_t x;
  do {
    x = rng();
  } while (x >= limit);
  return x % n;
}

/// Fisher-Yates shuffle with UniformBelow.
template <class T>
void Shuffle(std::vector<T>& v, std::mt19937_64& rng) {
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[UniformBelow(rng, i)]);
}

}  // namespace apprentice
