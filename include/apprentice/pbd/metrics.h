// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The process metrics of seed 003 section 4.2 (Fig. 17) and the performance P that
/// the weight search maximises. Every metric is a fraction in [0, 1] of
/// processes (wrong_op: of segmented operations; the "5" metrics: of groups of
/// five); P lies in [-1/3, 1]. A metric without cases (no process, nothing
/// segmented, no group of five) is undefined: std::nullopt, `null` in JSON,
/// never a 0 that reads like a measured failure.
///
/// Definitions (section 4.2, with our reading where the seed is informal; the
/// operation and location comparisons are over multisets, so a process with
/// two grasps needs two detected grasps):
/// - op_perfect: the segmented operation codes equal the truth's, in order;
/// - op_100: every truth operation is among the segmented ones (multiset
///   inclusion; order and extra detections ignored);
/// - op_50: |truth  and  segmented| >= 1/2*|truth| (multiset intersection);
/// - wrong_op: Sigma (|segmented| - |truth  and  segmented|) / Sigma |segmented| over
///   every process (undefined when nothing was segmented);
/// - loc_perfect: the segmented location sequence equals the truth's;
/// - loc_100: the truth locations are a sub-multiset of the segmented ones;
/// - proc_classification: seed 003 Algorithm 2's process equals the intended one;
/// - proc_perfect: it does, and its locations equal the truth's in order;
/// - proc_classification5 / proc_perfect5: the same over the outcomes of
///   classifying groups of five demonstrations of one process;
/// - performance P = (3*op_perfect + 2*op_100 + op_50 - 2*wrong_op) / 6, defined
///   whenever there is a process; with nothing segmented no detection is wrong,
///   so the wrong_op term is 0 there (the optimiser's objective is unchanged).

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apprentice/pbd/catalogue.h"

namespace apprentice::pbd {

/// One process demonstration (or, for the five-demonstration metrics, one
/// group of demonstrations of the same process).
struct ProcessOutcome {
  std::string process;                 ///< Intended process name, e.g. "G-PW-P" (for grouping).
  std::vector<ProcessStep> truth;      ///< Performed operations + locations, in order.
  std::vector<ProcessStep> segmented;  ///< seed 003 Algorithm 1 output, in time order.
  std::string classified;              ///< seed 003 Algorithm 2's process name, "" = rejected.
  std::vector<std::string> classified_locations;  ///< Locations of the best match.
  /// The locations of the intended process's steps, for proc_perfect(5);
  /// empty = the truth's locations. They differ when the demonstration
  /// holds a regrasp or a superfluous operation (section 3.2.4): the truth then has
  /// steps that no process of the object has, while seed 003 Algorithm 2 answers with
  /// the process's own steps.
  std::vector<std::string> intended_locations;
  /// false when the recording has no hand positions (a set-up without the
  /// position sensor, primitives::Sensors): its locations are unknown, so it
  /// is no case of loc_perfect, loc_100, proc_perfect or proc_perfect5.
  bool located = true;
};

/// section 4.2's metrics, fractions in [0, 1] (performance in [-1/3, 1]);
/// std::nullopt where the metric has no cases: the op_, loc_ and proc_
/// metrics and P without processes, wrong_op without segmented operations,
/// the "5" metrics without groups; the location metrics (loc_perfect,
/// loc_100, proc_perfect, proc_perfect5) without located outcomes
/// (ProcessOutcome::located). The counts say why.
struct ProcessMetrics {
  std::optional<double> op_perfect;
  std::optional<double> op_100;
  std::optional<double> op_50;
  std::optional<double> wrong_op;
  std::optional<double> loc_perfect;
  std::optional<double> loc_100;
  std::optional<double> proc_classification;
  std::optional<double> proc_perfect;
  std::optional<double> proc_classification5;
  std::optional<double> proc_perfect5;
  std::optional<double> performance;
  int64_t processes = 0;  ///< Single demonstrations counted.
  int64_t groups = 0;     ///< Groups of five counted (for the "5" metrics).
  int64_t segmented = 0;  ///< Operations segmented over every process (wrong_op's cases).

  friend bool operator==(const ProcessMetrics&, const ProcessMetrics&) = default;
};

/// P = (3*op_perfect + 2*op_100 + op_50 - 2*wrong_op) / 6 (section 4.2).
double Performance(double op_perfect, double op_100, double op_50, double wrong_op);

/// Every metric: the op_, loc_ and proc_ metrics from `single`, the "5"
/// metrics from `groups_of_five`; each is std::nullopt when it has no cases
/// (see ProcessMetrics).
/// @throws InvalidArgument for an outcome without truth steps.
ProcessMetrics ComputeMetrics(std::span<const ProcessOutcome> single,
                              std::span<const ProcessOutcome> groups_of_five = {});

/// ComputeMetrics of every process name (ProcessOutcome::process) separately,
/// by name; a name present in only one input has the other's metrics undefined.
std::map<std::string, ProcessMetrics> ComputeMetricsByProcess(
    std::span<const ProcessOutcome> single, std::span<const ProcessOutcome> groups_of_five = {});

/// {"processes", "groups", "segmented", "op_perfect", ..., "performance"}; an
/// undefined metric is `null`.
nlohmann::ordered_json ToJson(const ProcessMetrics& metrics);

}  // namespace apprentice::pbd
