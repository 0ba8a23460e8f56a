// SPDX-License-Identifier: Apache-2.0
// Tests of signal/spline: CubicSpline against scipy.interpolate.CubicSpline
// (tests/reference/make_spline_fixtures.py, fixtures in
// tests/data/reference/spline/) for every boundary condition, values and
// first derivatives, and the exactness properties of each boundary.

#include "apprentice/signal/spline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "signal_test_util.h"
#include "test_util.h"

namespace apprentice::signal {
namespace {

using testing::kNaN;
using testing::Matches;

FrameMatrix Fixture(const std::string& name) {
  return apprentice::testing::ReadReferenceFixture("spline", name);
}

std::vector<double> Column(const FrameMatrix& m, Eigen::Index c) {
  std::vector<double> v(static_cast<size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) v[static_cast<size_t>(i)] = m(i, c);
  return v;
}

TEST(CubicSpline, MatchesScipyForEveryBoundaryValuesAndDerivatives) {
  for (const char* name :
       {"uniform4", "n2", "n3", "n4", "n5", "irregular50", "disparate20", "many200"}) {
    const FrameMatrix knots = Fixture(fmt::format("spline_{}_knots.csv", name));
    ASSERT_GT(knots.rows(), 1) << name;
    for (auto bc :
         {SplineBoundary::kNotAKnot, SplineBoundary::kNatural, SplineBoundary::kClamped}) {
      SCOPED_TRACE(fmt::format("{} {}", name, ToString(bc)));
      const FrameMatrix expected = Fixture(fmt::format("spline_{}_{}.csv", name, ToString(bc)));
      const CubicSpline spline(Column(knots, 0), knots.rightCols(3), bc);
      const std::vector<double> u = Column(expected, 0);
      EXPECT_TRUE(Matches(spline.Evaluate(u), expected.middleCols(1, 3), 1e-12));
      EXPECT_TRUE(Matches(spline.Evaluate(u, 1), expected.middleCols(4, 3), 1e-12));
    }
  }
}

TEST(CubicSpline, GivesTheKnotValuesExactly) {
  const FrameMatrix knots = Fixture("spline_irregular50_knots.csv");
  const std::vector<double> x = Column(knots, 0);
  for (auto bc : {SplineBoundary::kNotAKnot, SplineBoundary::kNatural, SplineBoundary::kClamped}) {
    const CubicSpline spline(x, knots.rightCols(3), bc);
    EXPECT_TRUE(Matches(spline.Evaluate(x), knots.rightCols(3), 0.0)) << ToString(bc);
    // The piece form at offset 0 is exact too.
    std::vector<double> row(3);
    spline.EvaluatePiece(7, 0.0, 0, row.data());
    for (Eigen::Index c = 0; c < 3; ++c) EXPECT_EQ(row[static_cast<size_t>(c)], knots(7, 1 + c));
  }
}

TEST(CubicSpline, NotAKnotReproducesACubicExactly) {
  // p(x) = 2 - x + 0.5 x^2 - 0.25 x^3 on irregular knots, n = 4 and 30.
  auto p = [](double x) { return 2 - x + 0.5 * x * x - 0.25 * x * x * x; };
  auto dp = [](double x) { return -1 + x - 0.75 * x * x; };
  for (int n : {4, 30}) {
    std::vector<double> x;
    for (int i = 0; i < n; ++i) x.push_back(-1.0 + 3.0 * std::pow(i / (n - 1.0), 1.3));
    FrameMatrix y(n, 1);
    for (int i = 0; i < n; ++i) y(i, 0) = p(x[static_cast<size_t>(i)]);
    const CubicSpline spline(x, y);
    std::vector<double> u;
    for (int j = 0; j <= 200; ++j) u.push_back(-1.5 + 4.0 * j / 200.0);  // Some extrapolated.
    const FrameMatrix v = spline.Evaluate(u), d = spline.Evaluate(u, 1);
    for (size_t j = 0; j < u.size(); ++j) {
      EXPECT_NEAR(v(static_cast<Eigen::Index>(j), 0), p(u[j]), 1e-12) << n << " " << u[j];
      EXPECT_NEAR(d(static_cast<Eigen::Index>(j), 0), dp(u[j]), 1e-11) << n << " " << u[j];
    }
  }
}

TEST(CubicSpline, NaturalReproducesAStraightLineAndNotAKnotAParabolaOnThreeKnots) {
  std::vector<double> x = {0.0, 0.2, 0.9, 1.0, 2.5};
  FrameMatrix line(5, 2);
  for (Eigen::Index i = 0; i < 5; ++i) {
    line(i, 0) = 3 * x[static_cast<size_t>(i)] - 1;
    line(i, 1) = -0.5 * x[static_cast<size_t>(i)];
  }
  const CubicSpline natural(x, line, SplineBoundary::kNatural);
  const std::vector<double> u = {-0.3, 0.1, 0.55, 0.95, 1.7, 2.9};
  const FrameMatrix v = natural.Evaluate(u), d = natural.Evaluate(u, 1);
  for (size_t j = 0; j < u.size(); ++j) {
    const auto r = static_cast<Eigen::Index>(j);
    EXPECT_NEAR(v(r, 0), 3 * u[j] - 1, 1e-13);
    EXPECT_NEAR(v(r, 1), -0.5 * u[j], 1e-13);
    EXPECT_NEAR(d(r, 0), 3.0, 1e-12);
    EXPECT_NEAR(d(r, 1), -0.5, 1e-12);
  }
  // Three knots, not-a-knot: the parabola through them (scipy's special case).
  const std::vector<double> x3 = {0.0, 0.3, 1.7};
  FrameMatrix y3(3, 1);
  for (Eigen::Index i = 0; i < 3; ++i) {
    const double t = x3[static_cast<size_t>(i)];
    y3(i, 0) = 1 + 2 * t - 3 * t * t;
  }
  const FrameMatrix p = CubicSpline(x3, y3).Evaluate(u);
  for (size_t j = 0; j < u.size(); ++j) {
    EXPECT_NEAR(p(static_cast<Eigen::Index>(j), 0), 1 + 2 * u[j] - 3 * u[j] * u[j], 1e-12);
  }
}

TEST(CubicSpline, ANonFiniteKnotValueMakesItsChannelNaNOnly) {
  const std::vector<double> x = {0, 1, 2, 3, 4};
  FrameMatrix y(5, 3);
  y << 0, 1, 0, 1, 2, 0, 2, kNaN, 0, 3, 4, std::numeric_limits<double>::infinity(), 4, 5, 0;
  const CubicSpline spline(x, y);
  const FrameMatrix v = spline.Evaluate(std::vector<double>{0.0, 1.5, 4.0});
  for (Eigen::Index r = 0; r < 3; ++r) {
    EXPECT_TRUE(std::isnan(v(r, 1))) << r;
    EXPECT_TRUE(std::isnan(v(r, 2))) << r;
  }
  // Channel 0 is x itself: unaffected by the others.
  EXPECT_DOUBLE_EQ(v(1, 0), 1.5);
  EXPECT_EQ(v(2, 0), 4.0);
}

TEST(CubicSpline, RejectsInvalidInput) {
  FrameMatrix two(2, 1);
  two << 1, 2;
  APPRENTICE_EXPECT_THROW_WITH(CubicSpline({0.0}, two.topRows(1)), InvalidArgument,
                               "expected at least 2 knots, found 1");
  APPRENTICE_EXPECT_THROW_WITH(CubicSpline({0.0, 1.0, 2.0}, two), InvalidArgument,
                               "expected 3 rows of values (one per knot), found 2");
  APPRENTICE_EXPECT_THROW_WITH(CubicSpline({1.0, 1.0}, two), InvalidArgument,
                               "knot 1: expected a value greater than knot 0's 1");
  APPRENTICE_EXPECT_THROW_WITH(CubicSpline({0.0, kNaN}, two), InvalidArgument,
                               "knot 1: expected a finite value, found nan");
  APPRENTICE_EXPECT_THROW_WITH(CubicSpline({-1.7e308, 1.7e308}, two), InvalidArgument,
                               "(overflows)");
  const CubicSpline s({0.0, 1.0}, two);
  APPRENTICE_EXPECT_THROW_WITH(s.Evaluate(std::vector<double>{0.5}, 2), InvalidArgument,
                               "expected derivative 0 (values) or 1 (slopes), found 2");
  APPRENTICE_EXPECT_THROW_WITH(s.Evaluate(std::vector<double>{kNaN}), InvalidArgument,
                               "point 0: expected a finite value, found nan");
  double out = 0;
  APPRENTICE_EXPECT_THROW_WITH(s.EvaluatePiece(1, 0.0, 0, &out), InvalidArgument,
                               "expected a piece in [0, 1), found 1");
  APPRENTICE_EXPECT_THROW_WITH(s.EvaluatePiece(0, 0.0, 3, &out), InvalidArgument,
                               "expected derivative 0 (values) or 1 (slopes), found 3");
  APPRENTICE_EXPECT_THROW_WITH(ParseSplineBoundary("periodic"), InvalidArgument,
                               "expected \"not-a-knot\", \"natural\" or \"clamped\", found "
                               "\"periodic\"");
  for (auto b : {SplineBoundary::kNotAKnot, SplineBoundary::kNatural, SplineBoundary::kClamped}) {
    EXPECT_EQ(ParseSplineBoundary(ToString(b)), b);
  }
}

}  // namespace
}  // namespace apprentice::signal
