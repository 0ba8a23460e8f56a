// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// How the window filters of the signal module extend a series past its ends
/// (EdgeMode) and treat missing values (NanPolicy).
///
/// The edge modes and their names are those of scipy.ndimage
/// (https://docs.scipy.org/doc/scipy/reference/generated/scipy.ndimage.median_filter.html,
/// "mode" parameter), so results are comparable with scipy. For a series
/// `a b c d` the values read past the ends are:
///
/// | mode | extension | scipy name |
/// |---|---|---|
/// | kReflect | `d c b a | a b c d | d c b a` (half-sample symmetric) | `reflect` (scipy.ndimage
/// default) | | kNearest | `a a a a | a b c d | d d d d` | `nearest` | | kMirror | `d c b | a b c d
/// | c b a` (whole-sample symmetric) | `mirror` | | kConstant | `k k k k | a b c d | k k k k` with
/// k = cval | `constant` | | kWrap | `a b c d | a b c d | a b c d` | `wrap` | | kInterp | no
/// extension: the first and last window/2 outputs evaluate the polynomial fitted to the first /
/// last window | `interp` (scipy.signal.savgol_filter default; Savitzky-Golay only) |
///
/// Windows longer than the series continue the extension periodically, as
/// scipy.ndimage does (reflect has period 2T, mirror 2T - 2, wrap T).
/// kWrap needs the end of a series before its start, so the streaming filters
/// refuse it (InvalidArgument); every other mode streams.

#include <string>
#include <string_view>

namespace apprentice::signal {

/// Extension of a series past its ends; see the file comment.
enum class EdgeMode { kReflect, kNearest, kMirror, kConstant, kWrap, kInterp };

/// Missing values (NaN) in the window filters.
enum class NanPolicy {
  /// Missing stays missing and does not spread: an output frame is NaN in a
  /// channel exactly where the input is NaN; elsewhere the filter uses only the
  /// non-NaN values of its window (median of those values; for the Gaussian and
  /// the moving average, normalised convolution: the weighted sum over those
  /// values divided by the sum of their weights, Knutsson & Westin 1993). A
  /// window without NaN gives exactly the plain filter's value.
  kIgnore,
  /// Any NaN in the window makes the output NaN (a gap grows by the window
  /// radius on each side).
  kPropagate,
};

/// "reflect", "nearest", "mirror", "constant", "wrap", "interp".
std::string_view ToString(EdgeMode mode);
/// "ignore", "propagate".
std::string_view ToString(NanPolicy policy);

/// The mode called `name` (the scipy names above).
/// @throws InvalidArgument naming the expected names.
EdgeMode ParseEdgeMode(std::string_view name);
/// The policy called `name` ("ignore" or "propagate").
/// @throws InvalidArgument naming the expected names.
NanPolicy ParseNanPolicy(std::string_view name);

}  // namespace apprentice::signal
