// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Automatic process segmentation, seed 003 section 3.2.3 seed 003 Algorithm 1, and the
/// location of each segmented operation (section 3.3 calibration vectors).
///
/// Compare (lines 8-25): for every variable and every symbol of the
/// recording, the starting and the transition probability under every
/// operation's model of the order the settings choose; per variable and
/// time the probabilities are normalised over the operations (shares in
/// [0, 1] summing to 1 -- our reading, so that the 30 % threshold of line 34
/// means the same for every object; docs/algorithms.md), interpolated onto
/// the merged time axis t (the sorted union of every variable's times,
/// linearly, held constant outside a variable's first and last symbol) and
/// summed with the normalised weights.
/// Segment (lines 26-39): one polynomial order for the whole recording
/// (line 27), chosen by generalised cross-validation summed over all curves
/// (Legendre basis on the recording's time span, one QR shared by all
/// curves); the maxima of each operation's fitted initial curve; at every
/// maximum the mean of every operation's fitted transition curve over the
/// next `window` points of t; the operation is kept when its own mean is
/// the largest and exceeds `threshold`.
///
/// Details the seed leaves open (docs/pbd.md sections 4.2 and 7):
/// - symbols of one variable sharing a time (demo_long's simultaneous
///   changes) are averaged into one point before interpolation;
/// - variables without symbols, or with weight 0, contribute nothing and the
///   other weights are renormalised, so Sigma_op initial(op, t) = 1 at every t;
///   the axis t is the union over every modelled variable with symbols
///   (weight 0 included), so it does not change during the weight search;
/// - a maximum is a run of equal values higher than its neighbours (counted
///   once, at its first point); the first and last points count when higher
///   than their one neighbour; a constant curve has none;
/// - the window of a maximum at index i is points i + 1 ... i + window
///   (clipped at the end of t); a maximum at the last point has an empty
///   window and is dropped;
/// - accepted: own mean >= every other operation's mean (ties accepted, line
///   34's >=) and own mean > threshold (line 34's >).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/object_model.h"
#include "apprentice/pbd/polynomial.h"
#include "apprentice/pbd/recording.h"

namespace apprentice::pbd {

/// The probability timelines of seed 003 Algorithm 1 (Compare's result).
struct Timelines {
  std::vector<double> times;   ///< t, the merged time axis (strictly increasing).
  Eigen::MatrixXd initial;     ///< num_operations x t.size(): init_prob[op](t).
  Eigen::MatrixXd transition;  ///< num_operations x t.size(): trans_prob[op](t).
};

/// seed 003 Algorithm 1 lines 8-25. Allocation per variable, none per symbol.
/// @throws InvalidArgument if the recording lacks a modelled variable, has
///   no symbol in any modelled variable with a non-zero weight, or holds a
///   symbol outside a model's vocabulary or a time that is non-finite or
///   decreasing.
Timelines ComputeTimelines(const ObjectModel& model, const PrimitiveRecording& recording);

struct SegmentOptions {
  int window = 4;          ///< Line 34: "the next four timesteps".
  double threshold = 0.3;  ///< Line 34: 30 %.
  int max_order = 40;      ///< Largest polynomial order tried (also <= (t.size() - 1) / 2).
  /// Fixed polynomial order instead of the GCV choice (0 = choose).
  int order = 0;
  /// Where the location of an operation is read (see AssignLocations).
  enum class LocationRule { kStart, kDwell } location_rule = LocationRule::kDwell;
};

/// One segmented operation.
struct SegmentedOperation {
  int32_t operation = 0;  ///< Index into ObjectModel::operations().
  double start_s = 0;     ///< t[i] of the accepted maximum.
  double end_s = 0;       ///< Next operation's start, or the recording's end.
  double score = 0;       ///< Its mean fitted transition probability over the window.
  std::string location;   ///< Area name, "" when none (filled by AssignLocations).
};

struct Segmentation {
  int order = 0;                               ///< The polynomial order used.
  Eigen::MatrixXd initial_fit;                 ///< As Timelines::initial, fitted.
  Eigen::MatrixXd transition_fit;              ///< As Timelines::transition, fitted.
  std::vector<SegmentedOperation> operations;  ///< Sorted by start time.
};

/// seed 003 Algorithm 1 lines 26-39 (without locations). Deterministic. `end_s` is
/// the last operation's end (the recording's end).
/// @throws InvalidArgument for inconsistent timelines (sizes, non-finite
///   values, times not strictly increasing), bad options (window < 1,
///   non-finite threshold, negative orders) or end_s before the last time.
Segmentation Segment(const Timelines& timelines, double end_s, const SegmentOptions& options = {});

/// Line 31's maxima of one curve, as indices in increasing order (the rule
/// in the file comment). `maxima` is cleared first; its capacity is reused,
/// so a caller looping over curves allocates once.
void FindCurveMaxima(const Eigen::Ref<const Eigen::RowVectorXd>& curve,
                     std::vector<Eigen::Index>& maxima);

/// The polynomial fit Segment uses for the axis `times`: maximum order
/// min(options.max_order, (n - 1)/2), or min(options.order, (n - 1)/2) for
/// a fixed order.
PolynomialFit MakeSegmentFit(std::span<const double> times, const SegmentOptions& options = {});

/// Segment with a prepared fit (MakeSegmentFit of the same times): the QR
/// depends only on the time axis, which stays the same while a weight
/// search segments one recording with many settings. The GCV scan covers
/// the orders of `fit` (fit.max_order() takes the place of
/// options.max_order). @throws InvalidArgument, as Segment, and
/// when `fit` was made for another axis (size or first/last time differ).
Segmentation Segment(const Timelines& timelines, const PolynomialFit& fit, double end_s,
                     const SegmentOptions& options = {});

/// The object length the actuation point of `recording` uses:
/// object.LengthFor(recording.variant). Segmentation and action plans both
/// take it from here, so one recording's variant means one length.
/// @throws InvalidArgument naming the recording and the object's variants
///   when the recording names a variant the object does not have.
double ActuationLength(const ObjectSpec& object, const PrimitiveRecording& recording);

/// The actuation point of `operation` with the hand at its position at
/// `time_s` (section 3.3: wrist + calibration x object length): the hand position
/// of the latest step at or before `time_s` (the first step when earlier).
/// nullopt when the recording has no hand steps.
/// @throws InvalidArgument when hand_times and hand_positions differ in size.
std::optional<Eigen::Vector3d> ActuationPointAt(const PrimitiveRecording& recording, double time_s,
                                                const OperationSpec& operation, double length_m);

/// Lines 35-36 with section 3.3's calibration: the actuation point is the hand
/// position plus the operation's calibration vector x the object's length;
/// its location is the workbench area containing it. kStart reads it at the
/// operation's start (the seed's rule, which section 4.2 notes is wrong when the
/// hand moves during the operation); kDwell (default) takes, over the
/// operation's segment, the area where the actuation point spends the most
/// steps while the hand is slower than 5 cm/s (speed = distance to the
/// previous step / time; the first step uses the next one). kDwell falls
/// back to every step of the segment when no slow step lies in an area, and
/// to kStart when the segment holds no step; ties go to the area reached
/// first. Locations stay "" without hand steps.
/// @throws InvalidArgument for an operation index outside the model, a code
///   unknown to `object`, or hand_times and hand_positions of different sizes.
void AssignLocations(Segmentation& segmentation, const PrimitiveRecording& recording,
                     const ObjectModel& model, const ObjectSpec& object, const Workbench& workbench,
                     SegmentOptions::LocationRule rule = SegmentOptions::LocationRule::kDwell);

/// ComputeTimelines + Segment + AssignLocations; the end of the last
/// operation is max(recording.end_s, last time of t).
Segmentation SegmentProcess(const ObjectModel& model, const PrimitiveRecording& recording,
                            const ObjectSpec& object, const Workbench& workbench,
                            const SegmentOptions& options = {});

}  // namespace apprentice::pbd
