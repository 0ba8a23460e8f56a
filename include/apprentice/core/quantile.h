// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The quantile of sorted values with numpy's default ("linear") rule, shared
/// by the summary features (recognition/isolated.cc) and the rejection
/// thresholds of imitation/imitation.h.

#include <span>

namespace apprentice {

/// numpy.quantile(sorted, p): position h = (n - 1)*p in the sorted values,
/// linear between its two neighbours. @pre sorted is non-empty and ascending,
/// 0 <= p <= 1.
double Quantile(std::span<const double> sorted, double p);

}  // namespace apprentice
