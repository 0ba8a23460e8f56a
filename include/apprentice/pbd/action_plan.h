// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The action plan of a recognised process (seed 003 section 3.2.4: "an action plan
/// to perform the demonstrated manipulation is produced, specifying the
/// sequence of operations that have to be executed and in which
/// locations"; section 5: "an action plan that later could be interpreted by a
/// robot"). Written as JSON (docs/schemas/action-plan.schema.json):
///
/// @code{.json}
/// {"format": "apprentice-action-plan", "version": 1, "object": "bottle_big",
///  "process": "G-PW-P", "confidence": 0.575,
///  "operations": [{"operation": "G", "name": "grasp", "location": "L1",
///                  "start_s": 1.2, "end_s": 4.05, "score": 0.61,
///                  "detected": "GT", "actuation_point": [0.31, 0.22, 0.04]}, ...]}
/// @endcode
///
/// When a process is recognised the steps are the process's operations
/// (seed 003 Algorithm 2 corrects a misrecognised GT to the process's G, and fills
/// a missed operation), each with the times, score and location of the
/// segmented operation it was matched with; a step matched with padding has
/// null times, score, detected code, location and actuation point. When the
/// classification is rejected (`process` null) the steps are the segmented
/// operations as seed 003 Algorithm 1 found them.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/io/json.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/process.h"
#include "apprentice/pbd/recording.h"
#include "apprentice/pbd/segmentation.h"

namespace apprentice::pbd {

inline constexpr std::string_view kActionPlanFormat = "apprentice-action-plan";
inline constexpr int kActionPlanVersion = 1;

/// One operation for the robot.
struct ActionStep {
  std::string operation;  ///< Operation code ("G").
  std::string name;       ///< Its readable name ("grasp").
  /// The workbench area it is performed in; nullopt when unknown.
  std::optional<std::string> location;
  /// When it was demonstrated, seconds from the recording's clock; nullopt
  /// (with end_s) when no segmented operation was matched to the step.
  std::optional<double> start_s;
  std::optional<double> end_s;
  /// seed 003 Algorithm 1's score of the matched segmented operation: its mean fitted
  /// transition share over the window (in [0, 1] up to the polynomial's
  /// overshoot, which is not clipped).
  std::optional<double> score;
  /// The code seed 003 Algorithm 1 recognised for the step (may differ from
  /// `operation` after seed 003 Algorithm 2's correction).
  std::optional<std::string> detected;
  /// section 3.3: where the object's actuation frame was at the step's start, world
  /// frame, metres (wrist + calibration x object length of `operation`).
  std::optional<Eigen::Vector3d> actuation_point;

  friend bool operator==(const ActionStep&, const ActionStep&) = default;
};

struct ActionPlan {
  std::string object;
  /// The recognised process's name ("G-PW-P"); nullopt when rejected.
  std::optional<std::string> process;
  /// seed 003 Algorithm 2's similarity of the best process, [0, 1] (also when rejected).
  double confidence = 0;
  std::vector<ActionStep> operations;

  friend bool operator==(const ActionPlan&, const ActionPlan&) = default;
};

/// The plan of one demonstration: its segmentation (operation indices into
/// `object.operations`, i.e. a model trained with the object's operations in
/// order), the classification of that segmentation, and the recording for
/// the actuation points.
/// @throws InvalidArgument for indices outside the object, a best process
///   outside it, or match positions beyond the segmentation.
ActionPlan MakeActionPlan(const ObjectSpec& object, const Segmentation& segmentation,
                          const ProcessClassification& classification,
                          const PrimitiveRecording& recording);

/// The plan of several demonstrations (ClassifyProcessDemonstrations): the
/// winning process's steps with the voted locations and no times; no steps
/// when rejected. @throws InvalidArgument for a best process outside `object`.
ActionPlan MakeActionPlan(const ObjectSpec& object, const ProcessClassification& averaged);

/// The JSON form (keys in the order of the file comment; every optional
/// member written, as null when absent).
/// @throws InvalidArgument for a non-finite number.
io::Json ToJson(const ActionPlan& plan);

/// Strict reading: unknown or missing members, wrong types, a newer
/// version, empty codes, start_s without end_s or end_s < start_s, a
/// confidence outside [0, 1], or steps that do not spell the named process
/// throw InputError at `file` and the JSON pointer.
ActionPlan ActionPlanFromJson(std::string_view text, const std::string& file);

/// Writes ToJson(plan) to `path` atomically. @throws IoError.
void WriteActionPlan(const std::string& path, const ActionPlan& plan);
/// @throws InputError naming the file.
ActionPlan ReadActionPlan(const std::string& path);

}  // namespace apprentice::pbd
