// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The built-in demonstrator: realistic data-glove + wrist-tracker
/// recordings of a person performing the operations and processes of seed
/// 003 Table 2 (see docs/demonstrator.md for every number). Deterministic
/// from a seed; every parameter lives in DemonstratorConfig (config.h).

#include <cstdint>
#include <string>
#include <vector>

#include "apprentice/core/demonstration.h"
#include "apprentice/demonstrator/config.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/recording.h"

namespace apprentice::demonstrator {

/// One generated recording.
/// `demonstration` has two streams with timestamps at `config.rate_hz`:
///   "glove":   bend_thumb ... bend_little (degrees, 0 = straight),
///              press_thumb ... press_little (newtons),
///              quat_w, quat_x, quat_y, quat_z (hand -> world, the glove's IMU);
///   "tracker": pos_x, pos_y, pos_z (wrist, metres, workbench frame, z up).
/// A dropped frame is a row of NaN in that device's stream.
/// metadata: "object", "subject", and "operation" (single operation) or
/// "process" (the intended process, "G-PW-P"), "locations" (the intended
/// steps' areas, "L1-L3-L2"), "performed" and "performed_locations" (what
/// `truth` lists, disturbances included), "generator", "seed".
/// `truth` tiles the recording's active part: the first segment starts after
/// the initial rest, each next one where the previous ended (its pause and
/// approach included), the last ends where the final rest begins.
struct GeneratedRecording {
  std::string object;
  bool is_process = false;
  Demonstration demonstration;
  std::vector<pbd::TruthSegment> truth;  ///< One per performed operation, in order.
};

struct GenerateOptions {
  int subjects = 4;               ///< <= the config's subject profiles.
  int demos_per_operation = 40;   ///< Spread evenly over the subjects.
  int processes_per_object = 40;  ///< Spread over the object's processes and the subjects.
  /// Seed 003 section 3.2.4 classifies a process from several demonstrations of it
  /// (proc_classification5 uses five): processes come in *configurations*,
  /// one subject performing one process at the same locations this many
  /// times in a row (each repetition with its own motion, noise and
  /// disturbances). Configuration c performs process c mod P (P = the
  /// object's processes) by subject (c + floor(c / P)) mod subjects. >= 1.
  int process_repetitions = 5;
  uint64_t seed = 1;
  std::vector<std::string> objects;  ///< Empty = every object of the catalogue.
};

/// Every single-operation demonstration of `object`, ordered by operation,
/// then subject, then trial. Ids: `<object>-<OP>-s<subject>-<trial 3 digits>`.
/// Each starts and ends with a rest and begins in the state its operation
/// usually follows (docs/demonstrator.md); no disturbances.
/// @throws InvalidArgument as Generate.
std::vector<GeneratedRecording> GenerateOperationDemonstrations(const DemonstratorConfig& config,
                                                                const pbd::Catalogue& catalogue,
                                                                const pbd::ObjectSpec& object,
                                                                const GenerateOptions& options);

/// The processes of `object` (Table 2's and each single operation), cycled
/// in order over `processes_per_object`, subjects cycled, locations drawn
/// from the workbench areas. Ids: `<object>-proc-s<subject>-<index 3 digits>`.
/// A process may contain a regrasp or a superfluous operation (section 3.2.4) with
/// the config's probabilities; `truth` then lists what was really performed
/// while the metadata "process" keeps the intended process ("performed" and
/// "performed_locations" list what `truth` lists). @throws InvalidArgument as
/// Generate.
std::vector<GeneratedRecording> GenerateProcesses(const DemonstratorConfig& config,
                                                  const pbd::Catalogue& catalogue,
                                                  const pbd::ObjectSpec& object,
                                                  const GenerateOptions& options);

/// Every object of `options.objects` (empty = the whole catalogue, in its
/// order): the object's operation demonstrations, then its processes. Each
/// recording equals the one the per-object functions give (its random stream
/// comes from (seed, object, kind, index) only), whichever objects are asked
/// for and however many threads run.
/// @throws InvalidArgument for an unknown object, an object without a profile
///   in the config or with an operation the demonstrator cannot perform, an
///   invalid config, or options out of range (subjects outside
///   [1, config.subjects.size()], negative counts).
std::vector<GeneratedRecording> Generate(const DemonstratorConfig& config,
                                         const pbd::Catalogue& catalogue,
                                         const GenerateOptions& options);

}  // namespace apprentice::demonstrator
