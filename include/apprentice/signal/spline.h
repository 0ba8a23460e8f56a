// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Cubic spline interpolation of every channel at once, as
/// scipy.interpolate.CubicSpline: the keypoint interpolation of seed 002
/// section 3.4 and Interpolation::kCubic of resample.h.
///
/// The spline is stored in Hermite form: the values y_i and the first
/// derivatives s_i at the knots. On [x_i, x_{i+1}], with h = x_{i+1} - x_i,
/// m = (y_{i+1} - y_i)/h and d = u - x_i, it is
///   p(u) = y_i + s_i d + c2 d^2 + c3 d^3,
///   c2 = (3m - 2 s_i - s_{i+1})/h,  c3 = (s_i + s_{i+1} - 2m)/h^2,
/// scipy's PPoly coefficients. The s_i solve one tridiagonal system of n rows
/// (the C^2 conditions at the inner knots plus one boundary row at each end),
/// O(n) time and memory.
///
/// Extrapolation: as scipy's default (extrapolate=True), a point before x_0
/// or after x_{n-1} is evaluated on the first or last polynomial piece.
/// Callers that must not invent data (ResampleToRate) never ask for one.
///
/// Missing values: a channel with any non-finite knot value (NaN or +-inf)
/// is NaN at every point, knots included: its polynomial pieces all depend on
/// every knot through the global solve, so no part of it would be trusted.
/// The other channels are unaffected.

#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"

namespace apprentice::signal {

/// The end conditions of a CubicSpline (scipy's bc_type names).
enum class SplineBoundary {
  /// The third derivative is continuous at x_1 and x_{n-2} (scipy's default):
  /// a cubic polynomial is reproduced exactly. n = 2 gives the straight line
  /// and n = 3 the parabola through the three points, as scipy.
  kNotAKnot,
  /// Zero second derivative at both ends: a straight line is reproduced
  /// exactly.
  kNatural,
  /// Zero first derivative at both ends.
  kClamped,
};

/// "not-a-knot", "natural", "clamped".
std::string_view ToString(SplineBoundary boundary);
/// The boundary called `name`. @throws InvalidArgument naming the expected names.
SplineBoundary ParseSplineBoundary(std::string_view name);

/// A C^2 piecewise cubic through (x_i, y_i), i = 0 ... n - 1, every channel
/// (column of y) at once. Immutable.
class CubicSpline {
 public:
  /// @param knots  x, strictly increasing and finite, n >= 2 of them.
  /// @param values y, n x D (D >= 1): row i is the value at knots[i].
  /// @throws InvalidArgument for fewer than 2 knots, non-finite or not
  ///   strictly increasing knots (naming the index), knot spacings that
  ///   overflow, or a row count that differs from the knot count.
  CubicSpline(std::vector<double> knots, const Eigen::Ref<const FrameMatrix>& values,
              SplineBoundary boundary = SplineBoundary::kNotAKnot);

  Eigen::Index num_knots() const { return static_cast<Eigen::Index>(knots_.size()); }
  Eigen::Index num_channels() const { return values_.cols(); }
  SplineBoundary boundary() const { return boundary_; }
  const std::vector<double>& knots() const { return knots_; }
  /// y, n x D.
  const FrameMatrix& values() const { return values_; }
  /// The first derivatives s_i at the knots, n x D.
  const FrameMatrix& slopes() const { return slopes_; }

  /// The values (derivative = 0) or first derivatives (derivative = 1) at
  /// `points` (any order, extrapolated outside [x_0, x_{n-1}]): one row per
  /// point, D columns. A point equal to a knot gives that knot's value (or
  /// slope) exactly. O(log n) per point.
  /// @throws InvalidArgument for a derivative other than 0 or 1 or a
  ///   non-finite point.
  FrameMatrix Evaluate(std::span<const double> points, int derivative = 0) const;

  /// Value (derivative = 0) or first derivative (1) of every channel on
  /// piece `piece` (0 ... n - 2) at u = x_piece + offset, into out[0 ... D-1]:
  /// the fast path for callers that already know the piece (no search, and
  /// no rounding of x_piece + offset). offset 0 gives y_piece exactly.
  /// @throws InvalidArgument for a piece outside [0, n - 1) or a derivative
  ///   other than 0 or 1.
  void EvaluatePiece(Eigen::Index piece, double offset, int derivative, double* out) const;

  /// The piece that holds u: the last i <= n - 2 with x_i <= u (0 before x_0).
  Eigen::Index Piece(double u) const;

 private:
  std::vector<double> knots_;
  FrameMatrix values_;
  FrameMatrix slopes_;
  std::vector<bool> finite_;  // Per channel: every knot value finite.
  SplineBoundary boundary_;
};

}  // namespace apprentice::signal
