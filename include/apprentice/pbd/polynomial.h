// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Least-squares polynomial regression of several curves sampled on one time
/// axis (seed 003 section 3.2.3, seed 003 Algorithm 1 lines 27-30: the probability timelines
/// are "fitted with a polynomial regression, which smooths the curve and
/// removes the outliers", with one "optimal polynomial regression order").
///
/// The basis is Legendre's on [-1, 1], onto which [t_min, t_max] is mapped
/// linearly: the monomial design matrix of order 40 on 400 points is
/// numerically singular (condition number >> 1e16), the Legendre one is well
/// conditioned. The design matrix A (n x (p_max + 1), A(i, k) = P_k(x_i)) is
/// factorised once, A = QR by Householder reflections; an order-p fit uses
/// the leading p + 1 columns, whose QR factors are the leading blocks of the
/// same Q and R, so one factorisation serves every order <= p_max and every
/// curve.
///
/// Terminology: *order* p is the polynomial degree (p + 1 coefficients);
/// *curves* are the rows of a matrix whose columns are the time points, the
/// layout of pbd::Timelines.
///
/// @code
///   PolynomialFit fit(times, 10);
///   const PolynomialFitResult r = fit.Fit(curves);  // order chosen by GCV
///   double y = EvaluateLegendre(r.coefficients.row(0), fit.MapTime(2.5));
/// @endcode

#include <span>

#include <Eigen/Core>

namespace apprentice::pbd {

/// The result of fitting every curve with one order.
struct PolynomialFitResult {
  int order = 0;  ///< The order used.
  /// GCV(p) = n*RSS(p)/(n - p - 1)^2, RSS summed over the curves, for p = 0 ...
  /// PolynomialFit::max_gcv_order() (empty when only fixed orders were asked).
  Eigen::VectorXd gcv;
  Eigen::MatrixXd coefficients;  ///< curves x (order + 1), Legendre coefficients.
  Eigen::MatrixXd fitted;        ///< curves x n, the fit at the sample times.
};

/// One Householder QR of the Legendre design matrix of a time axis, reused
/// for every order <= max_order and every curve. Immutable after construction
/// (safe to share between threads); deterministic.
class PolynomialFit {
 public:
  /// @throws InvalidArgument for no times, a non-finite or not strictly
  ///   increasing time, or max_order outside [0, n - 1].
  PolynomialFit(std::span<const double> times, int max_order);

  Eigen::Index num_points() const { return x_.size(); }
  int max_order() const { return max_order_; }
  /// The largest order GCV is defined for: min(max_order, n - 2), or -1 when
  /// n = 1 (GCV's denominator n - p - 1 must be positive).
  int max_gcv_order() const { return max_order_ < num_points() - 1 ? max_order_ : max_order_ - 1; }
  double t_min() const { return t_min_; }
  double t_max() const { return t_max_; }

  /// x = ((t - t_min) - (t_max - t)) / (t_max - t_min) (0 when t_min = t_max):
  /// t_min -> -1 and t_max -> 1 exactly.
  double MapTime(double t) const;

  /// GCV(p) for p = 0 ... max_gcv_order() (see PolynomialFitResult::gcv).
  /// @throws InvalidArgument unless `curves` has num_points() columns of
  ///   finite values.
  Eigen::VectorXd Gcv(const Eigen::Ref<const Eigen::MatrixXd>& curves) const;

  /// The order minimising GCV, the lower one on ties; 0 when n = 1. Exactly
  /// fitted data would otherwise compare rounding noise (RSS ~ 1e-30): the
  /// RSS sum is floored at 1e-20 x Sigma||y||^2, below which fits count as exact,
  /// so the lowest exact order wins through its larger denominator.
  int ChooseOrder(const Eigen::Ref<const Eigen::MatrixXd>& curves) const;

  /// Fits every curve with `order` (<= max_order()), or with ChooseOrder's
  /// order when `order` < 0. One projection Q^Ty per curve serves the GCV
  /// scan, the coefficients and the fitted values.
  /// @throws InvalidArgument for an order > max_order() or bad curves.
  PolynomialFitResult Fit(const Eigen::Ref<const Eigen::MatrixXd>& curves, int order = -1) const;

 private:
  // Q^T*y^T for every curve: (n x curves), written into `z`.
  void Project(const Eigen::Ref<const Eigen::MatrixXd>& curves, Eigen::MatrixXd& z) const;
  // GCV from the projections (entries beyond p carry the residual).
  Eigen::VectorXd GcvFromProjection(const Eigen::MatrixXd& z) const;
  void CheckCurves(const Eigen::Ref<const Eigen::MatrixXd>& curves) const;

  int max_order_ = 0;
  double t_min_ = 0;
  double t_max_ = 0;
  Eigen::VectorXd x_;    // the mapped times
  Eigen::MatrixXd qr_;   // Householder vectors below the diagonal, R on and above
  Eigen::VectorXd tau_;  // Householder coefficients
};

/// P_0(x) ... P_{out.size()-1}(x) by the three-term recurrence
/// (k + 1)P_{k+1} = (2k + 1)x*P_k - k*P_{k-1} (stable for |x| <= 1).
void LegendreValues(double x, std::span<double> out);

/// Sigma_k c_k*P_k(x), as numpy.polynomial.legendre.legval(x, c).
double EvaluateLegendre(const Eigen::Ref<const Eigen::RowVectorXd>& coefficients, double x);

}  // namespace apprentice::pbd
