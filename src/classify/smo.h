// SPDX-License-Identifier: Apache-2.0
#pragma once

// Private to the classify module (and its tests): our own SMO solver of the
// binary C-SVC dual with the RBF kernel.
//
// Why written by hand and not libsvm's svm_train: the grid search fits the same
// binary sub-problems (one class pair of one inner fold, one gamma) for every C
// of the grid. libsvm's API can neither start a fit from the alphas of the
// previous C (a warm start of the C path) nor keep its kernel cache across fits
// (its Cache lives and dies inside one svm_train). Here the kernel rows of one
// sub-problem are computed once, as dense products (Eigen), and serve the whole
// C path, and each C starts from the alphas of the previous one scaled by the
// ratio of the Cs (feasible: 0 <= r alpha <= r C and y' r alpha = 0; its
// gradient is r G + (r - 1), no kernel evaluation). The algorithm is libsvm's
// Solver (Fan, Chen & Lin 2005, "Working set selection using second order
// information for training SVM", WSS 3; libsvm 3.24 svm.cpp), with its
// stopping rule (maximal violating pair below eps), tau, shrinking heuristics
// and rho; kernel values in single precision as libsvm's Qfloat.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"

namespace apprentice::classify::smo {

// The RBF kernel rows K(x_i, .) of one binary problem, computed on demand and
// kept in a least-recently-used cache of `cache_mb` megabytes (at least two
// rows: a step needs rows i and j at once).
class KernelRows {
 public:
  KernelRows(FrameMatrix x, double gamma, double cache_mb);
  Eigen::Index size() const { return x_.rows(); }
  // Row i (length size()); valid until the next call that computes a row
  // not in the cache (rows i and j of one step stay valid together).
  const float* Row(Eigen::Index i);
  int64_t rows_computed() const { return computed_; }

 private:
  // Column-major: a row's dot products are D axpys over all frames (vectorised),
  // not one short dot product per frame.
  Eigen::MatrixXd x_;
  Eigen::VectorXd xi_;
  Eigen::VectorXd norms_;
  double gamma_;
  Eigen::Index capacity_;
  // One buffer per slot, allocated when first used (a job that touches few
  // rows never pays for the whole cache; no zero fill).
  std::vector<std::unique_ptr<float[]>> data_;
  std::vector<Eigen::Index> slot_of_row_;  // -1 = not cached
  std::vector<Eigen::Index> row_of_slot_;  // -1 = free
  std::vector<Eigen::Index> prev_, next_;  // LRU list over slots; head_ = most recent
  Eigen::Index head_ = -1, tail_ = -1, used_ = 0;
  int64_t computed_ = 0;
  Eigen::VectorXd scratch_;
  void Touch(Eigen::Index slot);
};

// A solution of min 1/2 a'Qa - e'a, 0 <= a <= C, y'a = 0 with Q_ij = y_i y_j K_ij.
struct Solution {
  Eigen::VectorXd alpha;     // in [0, C]
  Eigen::VectorXd gradient;  // Q alpha - e, for every index
  Eigen::VectorXd g_bar;     // sum over alpha_j = C of C Q_j (libsvm's G_bar)
  double rho = 0.0;          // decision function sum_i alpha_i y_i K(x_i, x) - rho
  double c = 0.0;
  int64_t iterations = 0;
};

// Solves the problem for labels y (+1 / -1, `y.size() == kernel.size()`).
// `start` (may be null): a solution for another C, scaled to this one as the
// start. Stops when the maximal violating pair is below `eps` (libsvm's -e).
Solution Solve(KernelRows& kernel, const std::vector<int8_t>& y, double c, double eps,
               bool shrinking, const Solution* start = nullptr);

// The dual objective 1/2 a'Qa - e'a of `alpha` (a check, O(l^2) kernel values).
double DualObjective(KernelRows& kernel, const std::vector<int8_t>& y,
                     const Eigen::VectorXd& alpha);

}  // namespace apprentice::classify::smo
