// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The results of `apprentice assist simulate` (assist/experiment.h): the
/// JSON document "apprentice-assist-simulation" version 1
/// (docs/schemas/assist-simulation.schema.json) and the HTML report (the
/// paths, the predicted motion with its envelope on one trial, the effort
/// per trial with and without assistance, the force around the provoked
/// wrong prediction, the primitive tree and graph). Deterministic: the same
/// result and provenance give the same bytes.

#include <string>

#include "apprentice/assist/experiment.h"
#include "apprentice/core/provenance.h"
#include "apprentice/io/json.h"
#include "apprentice/report/report.h"

namespace apprentice::report {

/// The JSON document (effort in N s, forces in N, errors in m).
io::Json AssistSimulationToJson(const assist::ExperimentResult& result);

/// The HTML report as a Report.
Report AssistSimulationReport(const assist::ExperimentResult& result, const Provenance& provenance);

/// AssistSimulationReport written atomically to `path`.
void WriteAssistSimulationReport(const std::string& path, const assist::ExperimentResult& result,
                                 const Provenance& provenance);

}  // namespace apprentice::report
