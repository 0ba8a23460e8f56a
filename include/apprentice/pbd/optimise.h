// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The iterative optimisation of the variables' orders and weights, seed 003
/// section 3.2.2 ("the weight of the model of one variable is modified in one
/// direction ... If the performance improves, the weight is modified in the
/// same direction in the next iteration. If not, the opposite direction is
/// evaluated") and section 3.2.1 ("the order of each variable's model is tuned
/// experimentally to maximize the system performance").
///
/// A coordinate search over the settings, generic over the performance
/// function (pbd's callers segment every recorded process of the object and
/// return ComputeMetrics(...).performance, section 4.2). One sweep visits every
/// variable in the model's order:
/// 1. if `tune_orders`, each of its other orders 1-3 is tried (the weight
///    unchanged), keeping the best;
/// 2. its weight is moved by +step while P improves, at most `max_moves`
///    times; if the first +step does not improve, -step likewise (a weight
///    that would fall below 0 becomes 0; a move that would make every weight
///    0 is not tried).
/// A candidate is accepted only when it improves P strictly (ties keep the
/// current settings), so P never decreases and the search terminates. Sweeps
/// repeat `sweeps` times or until one changes nothing. Deterministic: the
/// same start and the same function give the same trace.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apprentice/core/reporter.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/object_model.h"

namespace apprentice::pbd {

struct OptimiseOptions {
  double step = 0.25;       ///< Weight change per move (> 0, finite).
  int max_moves = 8;        ///< Moves per direction per variable and sweep (>= 1).
  int sweeps = 2;           ///< Passes over the variables (>= 1).
  bool tune_orders = true;  ///< Try orders 1-3 of each variable before its weight.
  /// Receives one Log line per accepted move and Progress per variable
  /// (nullptr = silent).
  Reporter* reporter = nullptr;
};

/// One evaluation of the performance function.
struct OptimiseTraceEntry {
  int iteration = 0;     ///< 0 = the start settings, then 1, 2, ... in evaluation order.
  std::string variable;  ///< The variable changed ("" for iteration 0).
  int order = 0;         ///< Its order in the candidate (0 for iteration 0).
  double weight = 0;     ///< Its weight in the candidate (0 for iteration 0).
  double performance = 0;
  bool accepted = false;  ///< The candidate became the current settings (true for 0).

  friend bool operator==(const OptimiseTraceEntry&, const OptimiseTraceEntry&) = default;
};

struct OptimiseResult {
  std::vector<VariableSetting> settings;  ///< The best settings found.
  double performance = 0;                 ///< Their performance.
  std::vector<OptimiseTraceEntry> trace;  ///< Every evaluation, in order.

  friend bool operator==(const OptimiseResult&, const OptimiseResult&) = default;
};

/// The search described in the file comment, from `start`'s settings.
/// `performance` is called with start.WithSettings(candidate) for every
/// candidate (start's models are shared, not copied).
/// @throws InvalidArgument for invalid options or a non-finite performance.
OptimiseResult OptimiseSettings(const ObjectModel& start,
                                const std::function<double(const ObjectModel&)>& performance,
                                const OptimiseOptions& options = {});

/// {"performance", "settings": [{"variable", "order", "weight"}...], "trace":
/// [{"iteration", "variable", "order", "weight", "performance", "accepted"}...]}.
nlohmann::ordered_json ToJson(const OptimiseResult& result);
/// @throws InputError at `file` + JSON pointer.
OptimiseResult OptimiseResultFromJson(const nlohmann::json& json, const std::string& file);
OptimiseResult OptimiseResultFromJson(const io::JsonValue& json);

}  // namespace apprentice::pbd
