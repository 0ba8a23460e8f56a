// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/quantile.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace apprentice {

double Quantile(std::span<const double> sorted, double p) {
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const auto lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace apprentice
