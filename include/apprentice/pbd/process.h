// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Process classification, seed 003 section 3.2.4 seed 003 Algorithm 2, with the averaging
/// over several demonstrations of the same process.
///
/// For every process of n operations and every order-preserving choice of n
/// positions in the padded segmentation (positions -1 ... m may stand for "no
/// operation" before the first / after the last segmented one; consecutive
/// chosen positions at most `max_skip + 1` apart, i.e. at most two skipped
/// segmented operations between them), the similarity is the mean of
/// conf[proc[i]][segm[idx[i]]] / max(conf[proc[i]]) over the chosen positions
/// (0 for padding) and a 0 for every segmented operation left out (lines
/// 16-18). The best process wins; below `threshold` the answer is "none".
///
/// Enumeration details (docs/pbd.md section 4.4): with max_padding = P
/// the padding slots are virtual positions -P ... -1 and m ... m + P - 1, so at
/// most P at either end, and the max_skip rule applies between every two
/// consecutive chosen slots, padding included (a padding slot at -1 followed
/// by segmented position j skips j operations). Unmatched operations before
/// the first or after the last chosen position are free (they only count as
/// 0s). Choices are visited depth first in lexicographic order of the
/// virtual positions and the first best one is kept (line 20's strict >);
/// the first best process wins ties. Exact: every admissible choice is
/// scored, at most (m + 2P)*(max_skip + 1)^(n - 1) of them.
///
/// @code
///   // section 3.2.4's example: GT-P-PW-P against G-PW-P.
///   ProcessClassification c = ClassifyProcess(segmented, locations, bottle, confusion);
///   if (c.best >= 0) name = ObjectSpec::ProcessName(bottle.processes[c.best]);
/// @endcode
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/object_model.h"

namespace apprentice::pbd {

struct ClassifyOptions {
  double threshold = 0.3;  ///< Line 24: 30 %.
  int max_skip =
      2;  ///< section 3.2.4: "a maximum of two positions between consecutive operations".
  int max_padding =
      1;  ///< "no operation" slots allowed at either end (section 3.2.4's X - GT - P).
};

/// A process's best match.
struct ProcessMatch {
  int32_t process = -1;   ///< Index into ObjectSpec::processes.
  double similarity = 0;  ///< The averaged similarity, [0, 1].
  /// Chosen segmentation position per process step (-1 / m = padding before
  /// / after). Empty when no choice exists (e.g. more steps than the padded
  /// segmentation has slots; similarity 0) and in an average over
  /// demonstrations, whose positions refer to different segmentations.
  std::vector<int32_t> positions;
  /// Per process step the matched operation's location ("" for padding or
  /// when unknown); line 26.
  std::vector<std::string> locations;
};

struct ProcessClassification {
  std::vector<ProcessMatch> matches;  ///< One per process of the object, in its order.
  int32_t best = -1;                  ///< Index of the winner; -1 when below threshold.
  double confidence = 0;              ///< The winner's similarity (also when rejected).
};

/// seed 003 Algorithm 2 for one segmentation (operation indices into the object's
/// operations, with their locations; `locations` may be empty = unknown).
/// `confusion` is row = true operation, column = recognised (counts or
/// rates: rows are divided by their maximum; a row of zeros gives 0s).
/// `best` is -1 when the best similarity is below the threshold or the
/// object has no process; `confidence` is the best similarity either way.
/// @throws InvalidArgument for a confusion matrix that is not ops x ops with
///   finite entries >= 0, a segmented index outside the operations, a
///   locations list of another size, a process with an unknown code or no
///   operation, or bad options (non-finite threshold, negative max_skip or
///   max_padding).
ProcessClassification ClassifyProcess(std::span<const int32_t> segmented,
                                      std::span<const std::string> locations,
                                      const ObjectSpec& object, const Eigen::MatrixXd& confusion,
                                      const ClassifyOptions& options = {});

/// section 3.2.4, last paragraphs: several demonstrations of one process; each
/// process's similarity is averaged over them, the best average wins (below
/// threshold: none); each step's location is the one most of the
/// demonstrations' best matches give (ties: the location voted first in
/// demonstration order; padding and unlocated steps do not vote; "" when
/// none votes). Positions are left empty.
/// @throws InvalidArgument for no classification, classifications of
///   different numbers of processes, or bad options.
ProcessClassification ClassifyProcessDemonstrations(std::span<const ProcessClassification> each,
                                                    const ClassifyOptions& options = {});

}  // namespace apprentice::pbd
