// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Choosing the bending and pressure thresholds of an information system from
/// its own data (`apprentice pbd train --tune-thresholds`, issue 21 item 4;
/// docs/pbd.md, "Thresholds chosen from data"). Seed 003 section 3.3 defines
/// them empirically; here every point of a grid of candidate thresholds
/// re-extracts the primitives of every recording from its raw streams in
/// memory (pbd/information_system.h: each recording folder keeps them) and is
/// scored by cross-validation over the training subjects: leave-one-subject-out
/// (one subject: leave-one-demonstration-out), the criterion is section 4.2's
/// performance P over the held-out processes, single-operation recognition
/// accuracy the tie-break (the criterion when there are no processes). One
/// choice for all objects: thresholds are a property of the sensor.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apprentice/core/demonstration.h"
#include "apprentice/core/provenance.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/system.h"
#include "apprentice/primitives/calibration.h"

namespace apprentice::pbd {

inline constexpr std::string_view kTuningGridFormat = "apprentice-pbd-tuning-grid";
inline constexpr std::string_view kTuningFormat = "apprentice-pbd-threshold-tuning";
inline constexpr int kTuningVersion = 1;
/// The tuning trace (and journal of the rewrite) at the information system's root.
inline constexpr std::string_view kTuningFile = "threshold-tuning.json";
/// Candidates per tuned member a grid file may list (docs/pbd.md).
inline constexpr size_t kMaxTuningCandidates = 16;

/// The four tuned members, in the order of ThresholdGrid::members.
enum class TunedMember { kOpenMax, kClosedMin, kContactMin, kStrongMin };

/// Candidate values of the tuned thresholds. Each member's candidates are
/// sorted ascending (by the sum over the fingers, then finger by finger) and
/// distinct.
struct ThresholdGrid {
  /// open_max, closed_min (bending, degrees), contact_min, strong_min
  /// (pressure, newtons): per member its candidate per-finger values.
  std::array<std::vector<primitives::FingerValues>, 4> members;
  /// kCoordinate: the bending group (open_max x closed_min, pressure at the
  /// base), then the pressure group (contact_min x strong_min, bending at the
  /// first group's choice): |open|*|closed| + |contact|*|strong| - 1 points.
  /// kJoint: every combination, the product of the four sizes.
  enum class Search { kCoordinate, kJoint } search = Search::kCoordinate;
};

/// The default grid around `base`: open_max x {2/3, 1, 4/3}, closed_min x
/// {3/4, 1, 4/3}, contact_min x {1/2, 1, 2}, strong_min x {1/2, 1, 2}
/// (3 x 3 per group, coordinate search: 17 points).
ThresholdGrid DefaultThresholdGrid(const primitives::Thresholds& base);

/// A grid file: `{"format": "apprentice-pbd-tuning-grid", "version": 1,
/// "search": "coordinate"|"joint", "bending": {"open_max": [c...],
/// "closed_min": [c...]}, "pressure": {"contact_min": [c...], "strong_min":
/// [c...]}}`, every member optional (absent: DefaultThresholdGrid's), each
/// candidate c a number (every finger) or five numbers (thumb to little),
/// finite, bending >= 0, pressure > 0, 1 to kMaxTuningCandidates per member.
/// @throws InputError at file:line:column or file + JSON pointer.
ThresholdGrid ParseThresholdGrid(std::string_view text, const std::string& file,
                                 const primitives::Thresholds& base);
ThresholdGrid ReadThresholdGrid(const std::string& path, const primitives::Thresholds& base);

/// The raw demonstrations of an information system's recordings, by
/// recording folder (RecordingEntry::folder), read through dataset.json
/// (io::LoadDataset).
using RawRecordings = std::map<std::string, Demonstration>;
/// @throws InputError for a bad dataset.json or stream file, or a recording
///   folder dataset.json does not index (naming it).
RawRecordings LoadRawRecordings(const InformationSystem& system, Reporter* reporter = nullptr);

/// The recogniser's view of the recordings of `raw` whose subject passes
/// `subjects`, extracted with `config` exactly as the recording folders are
/// written (WriteRecordingFolder), in parallel.
RecordingsByFolder ExtractRecordings(const RawRecordings& raw,
                                     const primitives::PrimitiveConfig& config,
                                     const SubjectFilter& subjects, int threads);

/// One held-out fold of one grid point.
struct TuningFold {
  /// The held-out subject; leave-one-demonstration-out: the object.
  std::string held_out;
  std::optional<double> performance;  ///< P over its processes (none: null).
  std::optional<double> accuracy;     ///< Over its demonstrations (none: null).
  int64_t processes = 0;
  int64_t demonstrations = 0;
};

/// One grid point and its criterion.
struct TuningPoint {
  primitives::BendingThresholds bending;
  primitives::PressureThresholds pressure;
  /// Its index into each member's candidates (ThresholdGrid::members); SIZE_MAX
  /// where the point keeps the base's value and that value is not a candidate.
  std::array<size_t, 4> candidate{};
  int32_t stage = 0;  ///< Coordinate search: 0 bending, 1 pressure; joint: 0.
  bool valid = true;  ///< false: open_max >= closed_min or contact_min >= strong_min.
  std::optional<double> performance;  ///< P over every held-out process.
  std::optional<double> accuracy;     ///< Over every held-out demonstration.
  std::vector<TuningFold> folds;
};

struct TuningResult {
  primitives::PrimitiveConfig base;    ///< The configuration the grid is around.
  primitives::PrimitiveConfig chosen;  ///< base with the chosen thresholds.
  ThresholdGrid grid;
  std::string protocol;               ///< "subjects" or "demonstrations".
  std::vector<std::string> subjects;  ///< The training subjects.
  std::vector<TuningPoint> points;    ///< In evaluation order.
  size_t chosen_point = 0;            ///< Index into points.
  double seconds = 0;
};

/// Chooses the thresholds (see the file comment) over the selected objects
/// (options.objects) of `system`, from the recordings of the subjects that
/// `subjects` accepts; no other recording is extracted or read. A point wins
/// with a higher P, at equal P (within 1e-12) a higher accuracy; at a tie the
/// base point wins, then the smaller thresholds (the earlier candidates).
/// Points run in parallel (ParallelFor over options.threads); the result does
/// not depend on the thread count. Progress "tuning thresholds" per point.
/// @throws InvalidArgument when no subject or no demonstration is left, or
///   no grid point is valid.
TuningResult TuneThresholds(const InformationSystem& system, const RawRecordings& raw,
                            const primitives::PrimitiveConfig& base, const ThresholdGrid& grid,
                            const SubjectFilter& subjects, const SystemOptions& options);

/// The trace as JSON: {"format": "apprentice-pbd-threshold-tuning", "version",
/// "provenance", "status", "protocol", "subjects", "criterion", "search",
/// "base", "grid", "points": [...], "chosen": index, "thresholds"}.
nlohmann::ordered_json TuningToJson(const TuningResult& result, std::string_view status,
                                    const Provenance& provenance);

/// A one-line row per point for the CLI's table: bending, pressure, P, accuracy.
std::vector<std::vector<std::string>> TuningTable(const TuningResult& result);

/// The configuration an interrupted rewrite started from (threshold-tuning.json
/// with status "rewriting"), if any.
/// @throws InputError for a malformed threshold-tuning.json.
std::optional<primitives::PrimitiveConfig> PendingRewriteBase(const std::string& root);

/// @throws InputError naming threshold-tuning.json when a rewrite was
///   interrupted (rerun `apprentice pbd train ROOT --tune-thresholds`).
void CheckNoPendingRewrite(const std::string& root);

/// `pbd train --tune-thresholds` before training: tunes around primitives.json
/// (or, after an interrupted rewrite, around the configuration that rewrite
/// started from, so that a rerun repeats the same choice), then makes the
/// choice the information system's configuration: (1) threshold-tuning.json
/// with status "rewriting" (the trace and the base), (2) every recording's
/// primitive files, hand.csv and recording.json re-extracted from its raw
/// streams, each file atomically and only when it changes, (3) primitives.json,
/// (4) threshold-tuning.json with status "done". A crash leaves every file
/// whole; before (3) the journal makes plain `pbd train`/`evaluate` refuse
/// (CheckNoPendingRewrite) until a rerun completes it. Returns the result and
/// the number of files rewritten.
struct RewriteSummary {
  TuningResult tuning;
  int64_t files_rewritten = 0;
  int64_t recordings = 0;
};
/// `grid_path`: a grid file (ReadThresholdGrid around the base), "" = the default grid.
RewriteSummary TuneAndRewrite(const InformationSystem& system, const std::string& grid_path,
                              const SystemOptions& options, const Provenance& provenance);

/// EvaluateHeldOutSubjects with thresholds tuned inside every fold on that
/// fold's training subjects only (TuneThresholds in memory; nothing is
/// written), the fold then trained and evaluated on recordings extracted with
/// its choice. The grid (`grid_path`, "" = DefaultThresholdGrid) is around
/// primitives.json. `tunings` receives each fold's result by held-out subject.
Evaluation EvaluateHeldOutSubjectsTuned(const InformationSystem& system,
                                        const std::string& grid_path, const SystemOptions& options,
                                        std::map<std::string, TuningResult>* tunings = nullptr);

}  // namespace apprentice::pbd
