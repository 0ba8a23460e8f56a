// SPDX-License-Identifier: Apache-2.0
// Tests of the Legendre least-squares fits of seed 003 Algorithm 1 lines
// 27-30: basis values, exact recovery, hand-computed fits and GCV values, a
// long-double normal-equation reference, the GCV order choice, and errors.

#include "apprentice/pbd/polynomial.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"

namespace apprentice::pbd {
namespace {

std::vector<double> Range(int n, double start = 0, double step = 1) {
  std::vector<double> t(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) t[static_cast<size_t>(i)] = start + step * i;
  return t;
}

TEST(Legendre, ValuesMatchClosedForms) {
  // P2 = (3x^2 - 1)/2, P3 = (5x^3 - 3x)/2, P4 = (35x^4 - 30x^2 + 3)/8 at x = 0.5.
  std::vector<double> p(5);
  LegendreValues(0.5, p);
  EXPECT_DOUBLE_EQ(p[0], 1);
  EXPECT_DOUBLE_EQ(p[1], 0.5);
  EXPECT_DOUBLE_EQ(p[2], -0.125);
  EXPECT_DOUBLE_EQ(p[3], -0.4375);
  EXPECT_DOUBLE_EQ(p[4], (35 * 0.0625 - 30 * 0.25 + 3) / 8);
  // P_k(1) = 1 and P_k(-1) = (-1)^k for every k.
  std::vector<double> q(31);
  LegendreValues(1, q);
  for (double v : q) EXPECT_DOUBLE_EQ(v, 1);
  LegendreValues(-1, q);
  for (size_t k = 0; k < q.size(); ++k) EXPECT_DOUBLE_EQ(q[k], k % 2 == 0 ? 1 : -1);
}

TEST(Legendre, EvaluateIsLegval) {
  // numpy.polynomial.legendre.legval(0.5, [1, 2, 3]) = 1 + 2*0.5 + 3*(-0.125) = 1.625.
  Eigen::RowVectorXd c(3);
  c << 1, 2, 3;
  EXPECT_DOUBLE_EQ(EvaluateLegendre(c, 0.5), 1.625);
  EXPECT_DOUBLE_EQ(EvaluateLegendre(Eigen::RowVectorXd(), 0.5), 0);
  // Against the basis values for a longer series.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::RowVectorXd d(12);
  for (auto& v : d) v = u(rng);
  std::vector<double> p(12);
  for (double x : {-0.9, -0.2, 0.35, 1.0}) {
    LegendreValues(x, p);
    double expected = 0;
    for (int k = 0; k < 12; ++k) expected += d(k) * p[static_cast<size_t>(k)];
    EXPECT_NEAR(EvaluateLegendre(d, x), expected, 1e-14);
  }
}

TEST(PolynomialFit, MapsTheEndsExactly) {
  const std::vector<double> t = {0.3, 0.45, 1.2, 7.7};
  const PolynomialFit fit(t, 2);
  EXPECT_EQ(fit.MapTime(0.3), -1);
  EXPECT_EQ(fit.MapTime(7.7), 1);
  EXPECT_DOUBLE_EQ(fit.MapTime(4.0), 0);
  EXPECT_EQ(fit.num_points(), 4);
  EXPECT_EQ(fit.max_gcv_order(), 2);
  EXPECT_EQ(PolynomialFit(t, 3).max_gcv_order(), 2);  // n - 2
}

TEST(PolynomialFit, LineMatchesHandComputation) {
  // t = 0 ... 3 maps to x = -1, -1/3, 1/3, 1; y = 0, 1, 1, 3. By hand: x_bar = 0,
  // Sigmax^2 = 20/9, Sigmaxy = 3, so slope c1 = 27/20 = 1.35 and c0 = y_bar = 1.25.
  // Residuals 0.1, 0.2, -0.7, 0.4: RSS = 0.70, GCV(1) = 4*0.7/(4 - 2)^2 = 0.7;
  // RSS(0) = Sigma(y - 1.25)^2 = 4.75, GCV(0) = 4*4.75/9.
  const PolynomialFit fit(Range(4), 1);
  Eigen::MatrixXd y(1, 4);
  y << 0, 1, 1, 3;
  const PolynomialFitResult r = fit.Fit(y, 1);
  EXPECT_EQ(r.order, 1);
  EXPECT_NEAR(r.coefficients(0, 0), 1.25, 1e-14);
  EXPECT_NEAR(r.coefficients(0, 1), 1.35, 1e-14);
  EXPECT_NEAR(r.fitted(0, 0), -0.1, 1e-14);
  EXPECT_NEAR(r.fitted(0, 3), 2.6, 1e-14);
  EXPECT_EQ(r.gcv.size(), 0);  // a fixed order computes no GCV
  const Eigen::VectorXd gcv = fit.Gcv(y);
  ASSERT_EQ(gcv.size(), 2);
  EXPECT_NEAR(gcv(0), 4 * 4.75 / 9, 1e-13);
  EXPECT_NEAR(gcv(1), 0.7, 1e-13);
  EXPECT_EQ(fit.ChooseOrder(y), 1);
  const PolynomialFitResult chosen = fit.Fit(y);
  EXPECT_EQ(chosen.order, 1);
  EXPECT_EQ(chosen.gcv, gcv);
}

TEST(PolynomialFit, RecoversACubicExactly) {
  // y = 1 + 2x - x^2 + 0.5x^3 on x  in  [-1, 1]; with x^2 = (2P2 + P0)/3 and
  // x^3 = (2P3 + 3P1)/5 its Legendre coefficients are 2/3, 2.3, -2/3, 0.2.
  const int n = 25;
  const std::vector<double> t = Range(n, 10, 0.5);  // [10, 22] -> [-1, 1]
  const PolynomialFit fit(t, 6);
  Eigen::MatrixXd y(1, n);
  for (int i = 0; i < n; ++i) {
    const double x = fit.MapTime(t[static_cast<size_t>(i)]);
    y(0, i) = 1 + 2 * x - x * x + 0.5 * x * x * x;
  }
  const PolynomialFitResult r = fit.Fit(y, 6);
  const double expected[] = {2.0 / 3, 2.3, -2.0 / 3, 0.2, 0, 0, 0};
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(r.coefficients(0, k), expected[k], 1e-13) << k;
  EXPECT_LT((r.fitted - y).cwiseAbs().maxCoeff(), 1e-13);
  // GCV picks exactly 3: orders 0-2 leave a residual, 4-6 only noise.
  EXPECT_EQ(fit.ChooseOrder(y), 3);
}

TEST(PolynomialFit, GcvChoosesTwoForANoiselessQuadratic) {
  const int n = 60;
  const PolynomialFit fit(Range(n, 0, 0.15), 20);
  Eigen::MatrixXd y(3, n);
  for (int i = 0; i < n; ++i) {
    const double x = fit.MapTime(0.15 * i);
    y(0, i) = 0.2 + 0.5 * x * x;
    y(1, i) = 0.7 - 0.1 * x;
    y(2, i) = 0.3 * x * x - 0.05;
  }
  EXPECT_EQ(fit.ChooseOrder(y), 2);
  // Every curve alone: the lowest order that fits it exactly.
  EXPECT_EQ(fit.ChooseOrder(y.row(0)), 2);
  EXPECT_EQ(fit.ChooseOrder(y.row(1)), 1);
  // Constant and zero curves: order 0 (all GCV equal -> the lowest order).
  EXPECT_EQ(fit.ChooseOrder(Eigen::MatrixXd::Constant(2, n, 0.4)), 0);
  EXPECT_EQ(fit.ChooseOrder(Eigen::MatrixXd::Zero(2, n)), 0);
}

TEST(PolynomialFit, GcvStopsAtTheNoiseOfANoisyQuadratic) {
  // A quadratic plus N(0, 0.01^2) noise on 200 points: orders 0 and 1 leave
  // the quadratic's residual (RSS ~ 200*var(x^2)*0.3^2 >> 200*1e-4), so GCV
  // can only choose an order >= 2; high orders pay through the denominator.
  const int n = 200;
  const PolynomialFit fit(Range(n), 30);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0, 0.01);
  Eigen::MatrixXd y(1, n);
  for (int i = 0; i < n; ++i) {
    const double x = fit.MapTime(i);
    y(0, i) = 0.3 * x * x + noise(rng);
  }
  const Eigen::VectorXd gcv = fit.Gcv(y);
  const int order = fit.ChooseOrder(y);
  EXPECT_GE(order, 2);
  EXPECT_LE(order, 8);
  for (int p = 0; p < gcv.size(); ++p) EXPECT_GE(gcv(p), gcv(order)) << p;
  EXPECT_GT(gcv(1), 10 * gcv(2));
}

// Reference: the normal equations A^TA*c = A^Ty in long double with Gaussian
// elimination, A built in long double from the same Legendre recurrence.
std::vector<long double> NormalEquationFit(const std::vector<double>& t,
                                           const std::vector<double>& y, int order) {
  const size_t n = t.size(), m = static_cast<size_t>(order) + 1;
  const long double lo = t.front(), hi = t.back();
  std::vector<std::vector<long double>> a(n, std::vector<long double>(m));
  for (size_t i = 0; i < n; ++i) {
    const long double x = (2 * static_cast<long double>(t[i]) - lo - hi) / (hi - lo);
    a[i][0] = 1;
    if (m > 1) a[i][1] = x;
    for (size_t k = 1; k + 1 < m; ++k) {
      a[i][k + 1] = ((2 * k + 1) * x * a[i][k] - k * a[i][k - 1]) / (k + 1);
    }
  }
  std::vector<std::vector<long double>> g(m, std::vector<long double>(m + 1, 0));
  for (size_t r = 0; r < m; ++r) {
    for (size_t c = 0; c < m; ++c) {
      for (size_t i = 0; i < n; ++i) g[r][c] += a[i][r] * a[i][c];
    }
    for (size_t i = 0; i < n; ++i) g[r][m] += a[i][r] * y[i];
  }
  for (size_t col = 0; col < m; ++col) {
    size_t pivot = col;
    for (size_t r = col + 1; r < m; ++r) {
      if (std::fabs(g[r][col]) > std::fabs(g[pivot][col])) pivot = r;
    }
    std::swap(g[col], g[pivot]);
    for (size_t r = 0; r < m; ++r) {
      if (r == col) continue;
      const long double f = g[r][col] / g[col][col];
      for (size_t c = col; c <= m; ++c) g[r][c] -= f * g[col][c];
    }
  }
  std::vector<long double> c(m);
  for (size_t r = 0; r < m; ++r) c[r] = g[r][m] / g[r][r];
  return c;
}

TEST(PolynomialFit, MatchesLongDoubleNormalEquations) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 5; ++trial) {
    // Irregular times (as a merged axis is) and random values.
    std::vector<double> t = {0};
    for (int i = 1; i < 15; ++i) t.push_back(t.back() + 0.05 + u(rng));
    std::vector<double> y(t.size());
    for (auto& v : y) v = u(rng);
    const PolynomialFit fit(t, 6);
    const Eigen::MatrixXd curve =
        Eigen::Map<const Eigen::RowVectorXd>(y.data(), static_cast<Eigen::Index>(y.size()));
    for (int order = 0; order <= 6; ++order) {
      const std::vector<long double> expected = NormalEquationFit(t, y, order);
      const PolynomialFitResult r = fit.Fit(curve, order);
      long double rss = 0;
      for (size_t i = 0; i < t.size(); ++i) {
        const double x = fit.MapTime(t[i]);
        const double e = y[i] - EvaluateLegendre(r.coefficients.row(0), x);
        rss += static_cast<long double>(e) * e;
        EXPECT_NEAR(r.fitted(0, static_cast<Eigen::Index>(i)), y[i] - e, 1e-12);
      }
      for (int k = 0; k <= order; ++k) {
        EXPECT_NEAR(r.coefficients(0, k), static_cast<double>(expected[static_cast<size_t>(k)]),
                    1e-10)
            << "trial " << trial << " order " << order << " k " << k;
      }
      const double n = static_cast<double>(t.size());
      EXPECT_NEAR(fit.Gcv(curve)(order),
                  n * static_cast<double>(rss) / ((n - order - 1) * (n - order - 1)), 1e-12);
    }
  }
}

TEST(PolynomialFit, ResidualIsOrthogonalToTheBasis) {
  // Property of every least-squares fit: A^T(y - y_hat) = 0 for the used columns.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  const int n = 80;
  const std::vector<double> t = Range(n, 2, 0.1);
  const PolynomialFit fit(t, 12);
  Eigen::MatrixXd y(4, n);
  for (auto& v : y.reshaped()) v = u(rng);
  const PolynomialFitResult r = fit.Fit(y, 9);
  std::vector<double> p(10);
  for (int c = 0; c < 4; ++c) {
    Eigen::VectorXd dot = Eigen::VectorXd::Zero(10);
    for (int i = 0; i < n; ++i) {
      LegendreValues(fit.MapTime(t[static_cast<size_t>(i)]), p);
      for (int k = 0; k < 10; ++k) dot(k) += p[static_cast<size_t>(k)] * (y(c, i) - r.fitted(c, i));
    }
    EXPECT_LT(dot.cwiseAbs().maxCoeff(), 1e-12) << c;
  }
}

TEST(PolynomialFit, DependsOnTimeOnlyThroughTheMapping) {
  // Property: an affine change of the time axis (seconds -> ms, offset) maps
  // onto the same x, so the fits are equal.
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> t = {0};
  for (int i = 1; i < 40; ++i) t.push_back(t.back() + 0.1 + u(rng));
  std::vector<double> t2;
  for (double v : t) t2.push_back(1000 * v + 17);
  Eigen::MatrixXd y(2, 40);
  for (auto& v : y.reshaped()) v = u(rng);
  const PolynomialFitResult a = PolynomialFit(t, 8).Fit(y);
  const PolynomialFitResult b = PolynomialFit(t2, 8).Fit(y);
  EXPECT_EQ(a.order, b.order);
  EXPECT_LT((a.fitted - b.fitted).cwiseAbs().maxCoeff(), 1e-11);
}

TEST(PolynomialFit, IsDeterministic) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> t = {0};
  for (int i = 1; i < 300; ++i) t.push_back(t.back() + 0.01 + u(rng));
  Eigen::MatrixXd y(10, 300);
  for (auto& v : y.reshaped()) v = u(rng);
  const PolynomialFitResult a = PolynomialFit(t, 40).Fit(y);
  const PolynomialFitResult b = PolynomialFit(t, 40).Fit(y);
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.gcv, b.gcv);
  EXPECT_EQ(a.coefficients, b.coefficients);
  EXPECT_EQ(a.fitted, b.fitted);
}

TEST(PolynomialFit, HandlesASinglePoint) {
  const std::vector<double> t = {4.5};
  const PolynomialFit fit(t, 0);
  EXPECT_EQ(fit.max_gcv_order(), -1);
  EXPECT_EQ(fit.MapTime(4.5), 0);
  Eigen::MatrixXd y(1, 1);
  y << 0.25;
  EXPECT_EQ(fit.Gcv(y).size(), 0);
  EXPECT_EQ(fit.ChooseOrder(y), 0);
  const PolynomialFitResult r = fit.Fit(y);
  EXPECT_EQ(r.order, 0);
  EXPECT_DOUBLE_EQ(r.fitted(0, 0), 0.25);
  EXPECT_DOUBLE_EQ(r.coefficients(0, 0), 0.25);
}

TEST(PolynomialFit, RejectsBadArguments) {
  const std::vector<double> empty;
  APPRENTICE_EXPECT_THROW_WITH(PolynomialFit(empty, 0), InvalidArgument,
                               "expected at least one time point");
  const std::vector<double> repeated = {0, 1, 1, 2};
  APPRENTICE_EXPECT_THROW_WITH(PolynomialFit(repeated, 1), InvalidArgument,
                               "expected strictly increasing times, found 1 after 1 at index 2");
  const std::vector<double> nan = {0, std::nan(""), 2};
  APPRENTICE_EXPECT_THROW_WITH(PolynomialFit(nan, 1), InvalidArgument, "expected finite times");
  const std::vector<double> t = {0, 1, 2};
  APPRENTICE_EXPECT_THROW_WITH(PolynomialFit(t, 3), InvalidArgument,
                               "expected a maximum order in [0, 2] for 3 points, found 3");
  APPRENTICE_EXPECT_THROW_WITH(PolynomialFit(t, -1), InvalidArgument, "found -1");
  const PolynomialFit fit(t, 1);
  APPRENTICE_EXPECT_THROW_WITH(fit.Fit(Eigen::MatrixXd::Zero(1, 4)), InvalidArgument,
                               "expected curves with 3 columns (one per time point), found 4");
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(1, 3);
  bad(0, 1) = std::numeric_limits<double>::infinity();
  APPRENTICE_EXPECT_THROW_WITH(fit.Gcv(bad), InvalidArgument, "expected finite curve values");
  APPRENTICE_EXPECT_THROW_WITH(fit.Fit(Eigen::MatrixXd::Zero(1, 3), 2), InvalidArgument,
                               "expected an order <= 1 (the maximum order), found 2");
}

}  // namespace
}  // namespace apprentice::pbd
