// SPDX-License-Identifier: Apache-2.0
#pragma once

// EM helpers of the emission tests: a fixed number of Baum-Welch updates with
// the whole likelihood trace, and the check that EM never lowers it.

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <utility>
#include <vector>

#include "apprentice/models/hmm.h"
#include "apprentice/train/baum_welch.h"

namespace apprentice::models::testing {

template <class E>
struct EmRun {
  Hmm<E> model;
  std::vector<double> log_likelihoods;
};

/// `iterations` Baum-Welch updates (never stopping early) and the
/// log-likelihood before each update and after the last.
template <class E>
EmRun<E> RunEm(const Hmm<E>& start, const std::vector<typename E::Sequence>& sequences,
               int iterations, const EmissionTrainingOptions& options = {}) {
  train::BaumWelchResult<E> fit =
      train::BaumWelch(start, std::span<const typename E::Sequence>(sequences),
                       {.max_iterations = iterations, .tolerance = -1.0, .emission = options});
  std::vector<double> lls = std::move(fit.log_likelihoods);
  if (static_cast<int>(lls.size()) == iterations) {
    lls.push_back(train::Expectation(fit.model, std::span<const typename E::Sequence>(sequences))
                      .log_likelihood);
  }
  return {std::move(fit.model), std::move(lls)};
}

/// EM never lowers the likelihood (up to rounding, 1e-9 relative).
inline void ExpectMonotone(const std::vector<double>& ll) {
  for (size_t k = 1; k < ll.size(); ++k) {
    EXPECT_GE(ll[k], ll[k - 1] - 1e-9 * std::abs(ll[k - 1])) << "iteration " << k;
  }
}

}  // namespace apprentice::models::testing
