// SPDX-License-Identifier: Apache-2.0
#pragma once
// Random chains for the kernel tests (hmm_test.cc, fixed_kernels_test.cc).

#include <optional>
#include <random>

#include "apprentice/models/hmm.h"

namespace apprentice::models {

// A random chain with about `density` of its transitions non-zero (the
// diagonal always, so every row has a successor), zero initial entries and,
// optionally, exits.
inline StateChain RandomSparseChain(std::mt19937_64& rng, Eigen::Index n, double density,
                                    bool with_exit, TransitionKernel kernel) {
  std::uniform_real_distribution<double> u(0.05, 1.0);
  std::bernoulli_distribution keep(density);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n + 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) a(i, j) = (i == j || keep(rng)) ? u(rng) : 0.0;
    if (with_exit) a(i, n) = keep(rng) ? u(rng) : 0.0;
    a.row(i) /= a.row(i).sum();
  }
  Eigen::VectorXd pi(n);
  for (Eigen::Index i = 0; i < n; ++i) pi(i) = (i == 0 || keep(rng)) ? u(rng) : 0.0;
  std::optional<Eigen::VectorXd> exit;
  if (with_exit) exit = a.col(n);
  return StateChain(pi / pi.sum(), a.leftCols(n), exit, kernel);
}

}  // namespace apprentice::models
