// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/polynomial.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Householder>

#include "apprentice/core/error.h"

namespace apprentice::pbd {

namespace {

// Below this share of Sigma||y||^2 a residual is rounding noise: an exact fit of 400
// points leaves RSS ~ 1e-30*Sigma||y||^2, a real misfit of 1e-10 (relative RMS) is
// already 1e-20*Sigma||y||^2 (ChooseOrder).
constexpr double kExactFitShare = 1e-20;

}  // namespace

void LegendreValues(double x, std::span<double> out) {
  if (out.empty()) return;
  out[0] = 1;
  if (out.size() == 1) return;
  out[1] = x;
  for (size_t k = 1; k + 1 < out.size(); ++k) {
    const auto kd = static_cast<double>(k);
    out[k + 1] = ((2 * kd + 1) * x * out[k] - kd * out[k - 1]) / (kd + 1);
  }
}

double EvaluateLegendre(const Eigen::Ref<const Eigen::RowVectorXd>& coefficients, double x) {
  // The same forward recurrence as LegendreValues, summed on the fly so that
  // evaluation allocates nothing.
  const Eigen::Index n = coefficients.size();
  if (n == 0) return 0;
  double previous = 1, current = x;
  double sum = coefficients(0);
  if (n > 1) sum += coefficients(1) * x;
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    const auto kd = static_cast<double>(k);
    const double next = ((2 * kd + 1) * x * current - kd * previous) / (kd + 1);
    sum += coefficients(k + 1) * next;
    previous = current;
    current = next;
  }
  return sum;
}

PolynomialFit::PolynomialFit(std::span<const double> times, int max_order) {
  const auto n = static_cast<Eigen::Index>(times.size());
  if (n == 0) throw InvalidArgument("polynomial fit: expected at least one time point, found none");
  for (size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i])) {
      throw InvalidArgument(
          fmt::format("polynomial fit: expected finite times, found {} at index {}", times[i], i));
    }
    if (i > 0 && !(times[i] > times[i - 1])) {
      throw InvalidArgument(fmt::format(
          "polynomial fit: expected strictly increasing times, found {} after {} at index {}",
          times[i], times[i - 1], i));
    }
  }
  if (max_order < 0 || max_order > n - 1) {
    throw InvalidArgument(
        fmt::format("polynomial fit: expected a maximum order in [0, {}] for {} points, found {}",
                    n - 1, n, max_order));
  }
  max_order_ = max_order;
  t_min_ = times.front();
  t_max_ = times.back();
  const Eigen::Index cols = max_order + 1;
  // The design matrix A is built in place of its factors: only the mapped
  // times are kept besides them (a second n x (p + 1) copy would double the
  // memory each fit touches, ~ 125 kB at n = 382, p = 40, past glibc's mmap
  // threshold, where every fit would pay for fresh pages).
  x_.resize(n);
  qr_.resize(n, cols);
  std::vector<double> basis(static_cast<size_t>(cols));
  for (Eigen::Index i = 0; i < n; ++i) {
    x_(i) = MapTime(times[static_cast<size_t>(i)]);
    LegendreValues(x_(i), basis);
    for (Eigen::Index k = 0; k < cols; ++k) qr_(i, k) = basis[static_cast<size_t>(k)];
  }
  tau_.resize(cols);
  Eigen::VectorXd workspace(cols);
  for (Eigen::Index k = 0; k < cols; ++k) {
    const Eigen::Index remaining = n - k;
    double beta = 0;
    qr_.col(k).tail(remaining).makeHouseholderInPlace(tau_(k), beta);
    qr_(k, k) = beta;
    qr_.bottomRightCorner(remaining, cols - k - 1)
        .applyHouseholderOnTheLeft(qr_.col(k).tail(remaining - 1), tau_(k), workspace.data() + k);
  }
}

double PolynomialFit::MapTime(double t) const {
  if (t_max_ == t_min_) return 0;
  // Written so that both ends map exactly: (t_max - t_min - 0)/(t_max - t_min) = 1.
  return ((t - t_min_) - (t_max_ - t)) / (t_max_ - t_min_);
}

void PolynomialFit::CheckCurves(const Eigen::Ref<const Eigen::MatrixXd>& curves) const {
  if (curves.cols() != num_points()) {
    throw InvalidArgument(fmt::format(
        "polynomial fit: expected curves with {} columns (one per time point), found {}",
        num_points(), curves.cols()));
  }
  if (!curves.allFinite()) {
    throw InvalidArgument("polynomial fit: expected finite curve values, found NaN or infinity");
  }
}

void PolynomialFit::Project(const Eigen::Ref<const Eigen::MatrixXd>& curves,
                            Eigen::MatrixXd& z) const {
  const Eigen::Index n = num_points();
  const Eigen::Index cols = max_order_ + 1;
  z = curves.transpose();
  Eigen::VectorXd workspace(z.cols());
  // Q^T = H_{p}...H_0 applied in factorisation order.
  for (Eigen::Index k = 0; k < cols; ++k) {
    const Eigen::Index remaining = n - k;
    z.bottomRows(remaining).applyHouseholderOnTheLeft(qr_.col(k).tail(remaining - 1), tau_(k),
                                                      workspace.data());
  }
}

Eigen::VectorXd PolynomialFit::GcvFromProjection(const Eigen::MatrixXd& z) const {
  const Eigen::Index n = num_points();
  const int top = max_gcv_order();
  Eigen::VectorXd gcv(top + 1);
  if (top < 0) return gcv;
  // RSS(p) = Sigma_{i > p} z_i^2 (summed over curves): Q is orthogonal and the
  // order-p fit reproduces z_0 ... z_p, so no cancellation-prone ||y||^2 - ||y_hat||^2.
  double rss = 0;
  for (Eigen::Index i = n - 1; i > top; --i) rss += z.row(i).squaredNorm();
  for (int p = top; p >= 0; --p) {
    const double dof = static_cast<double>(n - p - 1);
    gcv(p) = static_cast<double>(n) * rss / (dof * dof);
    rss += z.row(p).squaredNorm();
  }
  return gcv;
}

Eigen::VectorXd PolynomialFit::Gcv(const Eigen::Ref<const Eigen::MatrixXd>& curves) const {
  CheckCurves(curves);
  Eigen::MatrixXd z;
  Project(curves, z);
  return GcvFromProjection(z);
}

namespace {

// seed 003 Algorithm 1 line 27's "optimal order": the GCV minimum, ties to the lower
// order, with RSS floored at the exact-fit level (see kExactFitShare).
int ArgminGcv(const Eigen::VectorXd& gcv, Eigen::Index n, double total_square) {
  if (gcv.size() == 0) return 0;
  const double floor = kExactFitShare * total_square;
  int best = 0;
  double best_value = 0;
  for (int p = 0; p < static_cast<int>(gcv.size()); ++p) {
    const double dof = static_cast<double>(n - p - 1);
    const double floored = std::max(gcv(p), static_cast<double>(n) * floor / (dof * dof));
    if (p == 0 || floored < best_value) {
      best = p;
      best_value = floored;
    }
  }
  return best;
}

}  // namespace

int PolynomialFit::ChooseOrder(const Eigen::Ref<const Eigen::MatrixXd>& curves) const {
  const Eigen::VectorXd gcv = Gcv(curves);
  return ArgminGcv(gcv, num_points(), curves.squaredNorm());
}

PolynomialFitResult PolynomialFit::Fit(const Eigen::Ref<const Eigen::MatrixXd>& curves,
                                       int order) const {
  CheckCurves(curves);
  if (order > max_order_) {
    throw InvalidArgument(
        fmt::format("polynomial fit: expected an order <= {} (the maximum order), found {}",
                    max_order_, order));
  }
  Eigen::MatrixXd z;
  Project(curves, z);
  PolynomialFitResult result;
  if (order < 0) {
    result.gcv = GcvFromProjection(z);
    order = ArgminGcv(result.gcv, num_points(), curves.squaredNorm());
  }
  result.order = order;
  const Eigen::Index num_curves = curves.rows();
  const Eigen::Index terms = order + 1;
  // R_p*c = z_p by back substitution (R's leading block serves every order).
  result.coefficients.resize(num_curves, terms);
  for (Eigen::Index c = 0; c < num_curves; ++c) {
    for (Eigen::Index k = terms - 1; k >= 0; --k) {
      double s = z(k, c);
      for (Eigen::Index j = k + 1; j < terms; ++j) s -= qr_(k, j) * result.coefficients(c, j);
      result.coefficients(c, k) = s / qr_(k, k);
    }
  }
  // y_hat(c, i) = Sigma_k c_k*P_k(x_i), the basis recomputed per point: fixed
  // summation order, no matrix product (see the QR comment on threads).
  const Eigen::Index n = num_points();
  result.fitted.resize(num_curves, n);
  std::vector<double> basis(static_cast<size_t>(terms));
  for (Eigen::Index i = 0; i < n; ++i) {
    LegendreValues(x_(i), basis);
    for (Eigen::Index c = 0; c < num_curves; ++c) {
      double s = 0;
      for (Eigen::Index k = 0; k < terms; ++k) {
        s += result.coefficients(c, k) * basis[static_cast<size_t>(k)];
      }
      result.fitted(c, i) = s;
    }
  }
  return result;
}

}  // namespace apprentice::pbd
