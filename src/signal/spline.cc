// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/spline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <Eigen/LU>

#include "apprentice/core/error.h"

namespace apprentice::signal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Solves the tridiagonal system (dl: sub-diagonal, d: diagonal, du:
// super-diagonal) for every column of b in place, by Gaussian elimination
// with partial pivoting -- LAPACK dgtsv, the routine behind scipy's
// solve_banded for this band. Eigen has no banded solver, and a sparse LU
// would cost more than the O(n) of this loop. Plain Thomas elimination is not
// enough: the not-a-knot rows are not diagonally dominant (|x_2 - x_0| >
// |x_2 - x_1|), so row interchanges keep it stable. An interchange fills
// one entry of a second super-diagonal, kept in dl.
void SolveTridiagonal(std::vector<double>& dl, std::vector<double>& d, std::vector<double>& du,
                      FrameMatrix& b) {
  const size_t n = d.size();
  for (size_t i = 0; i + 1 < n; ++i) {
    if (std::abs(d[i]) >= std::abs(dl[i])) {
      if (d[i] == 0) break;  // Singular: reported below.
      const double fact = dl[i] / d[i];
      d[i + 1] -= fact * du[i];
      b.row(static_cast<Eigen::Index>(i + 1)) -= fact * b.row(static_cast<Eigen::Index>(i));
      dl[i] = 0;
    } else {
      const double fact = d[i] / dl[i];
      d[i] = dl[i];
      const double temp = d[i + 1];
      d[i + 1] = du[i] - fact * temp;
      if (i + 2 < n) {
        dl[i] = du[i + 1];
        du[i + 1] = -fact * dl[i];
      }
      du[i] = temp;
      // (b_i, b_{i+1}) <- (b_{i+1}, b_i - fact b_{i+1}).
      const auto r = static_cast<Eigen::Index>(i);
      b.row(r).swap(b.row(r + 1));
      b.row(r + 1) = b.row(r) * -fact + b.row(r + 1);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (!(std::isfinite(d[i]) && d[i] != 0)) {
      throw InvalidArgument(fmt::format(
          "CubicSpline: the spline system is singular at knot {} (knot spacings too disparate "
          "for double precision)",
          i));
    }
  }
  const auto last = static_cast<Eigen::Index>(n - 1);
  b.row(last) /= d[n - 1];
  if (n > 1) b.row(last - 1) = (b.row(last - 1) - du[n - 2] * b.row(last)) / d[n - 2];
  for (Eigen::Index i = last - 2; i >= 0; --i) {
    const auto k = static_cast<size_t>(i);
    b.row(i) = (b.row(i) - du[k] * b.row(i + 1) - dl[k] * b.row(i + 2)) / d[k];
  }
}

}  // namespace

std::string_view ToString(SplineBoundary boundary) {
  switch (boundary) {
    case SplineBoundary::kNotAKnot:
      return "not-a-knot";
    case SplineBoundary::kNatural:
      return "natural";
    case SplineBoundary::kClamped:
      return "clamped";
  }
  return "?";
}

SplineBoundary ParseSplineBoundary(std::string_view name) {
  for (auto b : {SplineBoundary::kNotAKnot, SplineBoundary::kNatural, SplineBoundary::kClamped}) {
    if (name == ToString(b)) return b;
  }
  throw InvalidArgument(fmt::format(
      "spline boundary: expected \"not-a-knot\", \"natural\" or \"clamped\", found \"{}\"", name));
}

CubicSpline::CubicSpline(std::vector<double> knots, const Eigen::Ref<const FrameMatrix>& values,
                         SplineBoundary boundary)
    : knots_(std::move(knots)), values_(values), boundary_(boundary) {
  const auto n = static_cast<Eigen::Index>(knots_.size());
  if (n < 2)
    throw InvalidArgument(fmt::format("CubicSpline: expected at least 2 knots, found {}", n));
  if (values_.rows() != n) {
    throw InvalidArgument(fmt::format(
        "CubicSpline: expected {} rows of values (one per knot), found {}", n, values_.rows()));
  }
  if (values_.cols() < 1) {
    throw InvalidArgument("CubicSpline: expected at least 1 channel, found 0");
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = knots_[static_cast<size_t>(i)];
    if (!std::isfinite(x)) {
      throw InvalidArgument(
          fmt::format("CubicSpline knot {}: expected a finite value, found {}", i, x));
    }
    if (i == 0) continue;
    const double previous = knots_[static_cast<size_t>(i - 1)];
    if (!(x > previous)) {
      throw InvalidArgument(
          fmt::format("CubicSpline knot {}: expected a value greater than knot {}'s {} (strictly "
                      "increasing), found {}",
                      i, i - 1, previous, x));
    }
    if (!std::isfinite(x - previous)) {
      throw InvalidArgument(fmt::format(
          "CubicSpline knot {}: expected a spacing from knot {} within the range of a double, "
          "found {} - {} (overflows)",
          i, i - 1, x, previous));
    }
  }
  const Eigen::Index channels = values_.cols();
  // One row-major pass for the non-finite channels.
  finite_.assign(static_cast<size_t>(channels), true);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index c = 0; c < channels; ++c) {
      if (!std::isfinite(values_(i, c))) finite_[static_cast<size_t>(c)] = false;
    }
  }
  // The solve reads a copy whose non-finite channels are zero (so that they
  // cannot disturb the others; their slopes are NaN afterwards), and the
  // values themselves when all are finite: no copy of a long series.
  FrameMatrix cleaned;
  if (std::find(finite_.begin(), finite_.end(), false) != finite_.end()) {
    cleaned = values_;
    for (Eigen::Index c = 0; c < channels; ++c) {
      if (!finite_[static_cast<size_t>(c)]) cleaned.col(c).setZero();
    }
  }
  const FrameMatrix& y = cleaned.size() > 0 ? cleaned : values_;
  const auto& x = knots_;
  std::vector<double> dx(static_cast<size_t>(n - 1));
  for (size_t k = 0; k + 1 < static_cast<size_t>(n); ++k) dx[k] = x[k + 1] - x[k];
  // m_i = (y_{i+1} - y_i) / dx_i, the chord slopes.
  auto chord = [&](Eigen::Index i) -> Eigen::RowVectorXd {
    return (y.row(i + 1) - y.row(i)) / dx[static_cast<size_t>(i)];
  };

  if (n == 2 && boundary == SplineBoundary::kNotAKnot) {
    // scipy: with two knots not-a-knot is the straight line (bc (1, slope)).
    slopes_.resize(2, channels);
    slopes_.row(0) = chord(0);
    slopes_.row(1) = slopes_.row(0);
  } else if (n == 3 && boundary == SplineBoundary::kNotAKnot) {
    // scipy: both not-a-knot rows coincide for three knots, so the spline is
    // the parabola through the three points (its 3 x 3 system, verbatim).
    Eigen::Matrix3d a;
    a << 1, 1, 0, dx[1], 2 * (dx[0] + dx[1]), dx[0], 0, 1, 1;
    const Eigen::RowVectorXd m0 = chord(0), m1 = chord(1);
    Eigen::MatrixXd rhs(3, channels);
    rhs.row(0) = 2 * m0;
    rhs.row(1) = 3 * (dx[1] * m0 + dx[0] * m1);
    rhs.row(2) = 2 * m1;
    slopes_ = a.partialPivLu().solve(rhs);
  } else {
    // Row i, 0 < i < n - 1: continuity of the second derivative at x_i,
    //   dx_i s_{i-1} + 2 (dx_{i-1} + dx_i) s_i + dx_{i-1} s_{i+1}
    //     = 3 (dx_i m_{i-1} + dx_{i-1} m_i),
    // and one boundary row at each end (scipy's _cubic.py).
    std::vector<double> dl(static_cast<size_t>(n - 1)), d(static_cast<size_t>(n)),
        du(static_cast<size_t>(n - 1));
    slopes_.resize(n, channels);
    Eigen::RowVectorXd previous = chord(0), next(channels);
    for (Eigen::Index i = 1; i + 1 < n; ++i) {
      const auto k = static_cast<size_t>(i);
      dl[k - 1] = dx[k];
      d[k] = 2 * (dx[k - 1] + dx[k]);
      du[k] = dx[k - 1];
      next = (y.row(i + 1) - y.row(i)) / dx[k];
      slopes_.row(i) = 3 * (dx[k] * previous + dx[k - 1] * next);
      previous.swap(next);
    }
    const auto e = static_cast<size_t>(n - 1);  // The last row.
    switch (boundary) {
      case SplineBoundary::kNotAKnot: {
        const double d0 = x[2] - x[0];
        d[0] = dx[1];
        du[0] = d0;
        slopes_.row(0) = ((dx[0] + 2 * d0) * dx[1] * chord(0) + dx[0] * dx[0] * chord(1)) / d0;
        const double d1 = x[e] - x[e - 2];
        d[e] = dx[e - 2];
        dl[e - 1] = d1;
        slopes_.row(n - 1) = (dx[e - 1] * dx[e - 1] * chord(n - 3) +
                              (2 * d1 + dx[e - 1]) * dx[e - 2] * chord(n - 2)) /
                             d1;
        break;
      }
      case SplineBoundary::kNatural:
        // Zero second derivative: 2 s_0 + s_1 = 3 m_0, s_{n-2} + 2 s_{n-1} = 3 m_{n-2}.
        d[0] = 2 * dx[0];
        du[0] = dx[0];
        slopes_.row(0) = 3 * (y.row(1) - y.row(0));
        d[e] = 2 * dx[e - 1];
        dl[e - 1] = dx[e - 1];
        slopes_.row(n - 1) = 3 * (y.row(n - 1) - y.row(n - 2));
        break;
      case SplineBoundary::kClamped:
        d[0] = 1;
        du[0] = 0;
        slopes_.row(0).setZero();
        d[e] = 1;
        dl[e - 1] = 0;
        slopes_.row(n - 1).setZero();
        break;
    }
    SolveTridiagonal(dl, d, du, slopes_);
  }
  for (Eigen::Index c = 0; c < channels; ++c) {
    if (!finite_[static_cast<size_t>(c)]) slopes_.col(c).setConstant(kNaN);
  }
}

Eigen::Index CubicSpline::Piece(double u) const {
  const auto it = std::upper_bound(knots_.begin(), knots_.end(), u);
  const auto i = static_cast<Eigen::Index>(it - knots_.begin()) - 1;
  return std::clamp<Eigen::Index>(i, 0, num_knots() - 2);
}

void CubicSpline::EvaluatePiece(Eigen::Index piece, double offset, int derivative,
                                double* out) const {
  if (piece < 0 || piece + 1 >= num_knots()) {
    throw InvalidArgument(
        fmt::format("CubicSpline::EvaluatePiece: expected a piece in [0, {}), found {}",
                    num_knots() - 1, piece));
  }
  if (derivative != 0 && derivative != 1) {
    throw InvalidArgument(fmt::format(
        "CubicSpline::EvaluatePiece: expected derivative 0 (values) or 1 (slopes), found {}",
        derivative));
  }
  const auto k = static_cast<size_t>(piece);
  const double h = knots_[k + 1] - knots_[k];
  const double t = offset;
  for (Eigen::Index c = 0; c < values_.cols(); ++c) {
    if (!finite_[static_cast<size_t>(c)]) {
      out[c] = kNaN;
      continue;
    }
    const double y0 = values_(piece, c), y1 = values_(piece + 1, c);
    const double s0 = slopes_(piece, c), s1 = slopes_(piece + 1, c);
    const double m = (y1 - y0) / h;
    const double c2 = (3 * m - 2 * s0 - s1) / h;
    const double c3 = (s0 + s1 - 2 * m) / (h * h);
    out[c] = derivative == 0 ? y0 + t * (s0 + t * (c2 + t * c3)) : s0 + t * (2 * c2 + 3 * c3 * t);
  }
}

FrameMatrix CubicSpline::Evaluate(std::span<const double> points, int derivative) const {
  if (derivative != 0 && derivative != 1) {
    throw InvalidArgument(
        fmt::format("CubicSpline::Evaluate: expected derivative 0 (values) or 1 (slopes), found {}",
                    derivative));
  }
  const Eigen::Index channels = values_.cols();
  FrameMatrix out(static_cast<Eigen::Index>(points.size()), channels);
  for (Eigen::Index j = 0; j < out.rows(); ++j) {
    const double u = points[static_cast<size_t>(j)];
    if (!std::isfinite(u)) {
      throw InvalidArgument(
          fmt::format("CubicSpline::Evaluate point {}: expected a finite value, found {}", j, u));
    }
    const Eigen::Index piece = Piece(u);
    // On a knot, its own value or slope, exactly (the end knot is not the
    // start of a piece, so it is matched here too).
    const auto k = static_cast<size_t>(piece);
    const Eigen::Index knot = u == knots_[k] ? piece : u == knots_[k + 1] ? piece + 1 : -1;
    if (knot < 0) {
      EvaluatePiece(piece, u - knots_[k], derivative, out.row(j).data());
      continue;
    }
    out.row(j) = derivative == 0 ? values_.row(knot) : slopes_.row(knot);
    for (Eigen::Index c = 0; c < channels; ++c) {
      if (!finite_[static_cast<size_t>(c)]) out(j, c) = kNaN;
    }
  }
  return out;
}

}  // namespace apprentice::signal
