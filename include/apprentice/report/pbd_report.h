// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The HTML report of `apprentice pbd evaluate` (report/report.h): the section 4
/// metrics beside the seed's published figures, per object, the confusion
/// matrices as heat maps, the seed 003 Algorithm 1 probability timelines of one
/// segmented process (as the seed's Fig. 16), and the optimised weights and
/// orders with their search trace (Fig. 15). Deterministic: the same
/// evaluations and provenance give the same bytes.

#include <string>
#include <vector>

#include "apprentice/core/provenance.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/system.h"
#include "apprentice/report/report.h"

namespace apprentice::report {

/// The report as a Report (for callers that add sections).
Report EvaluationReport(const pbd::InformationSystem& system,
                        const std::vector<pbd::Evaluation>& evaluations,
                        const Provenance& provenance);

/// EvaluationReport written atomically to `path`.
void WriteEvaluationReport(const std::string& path, const pbd::InformationSystem& system,
                           const std::vector<pbd::Evaluation>& evaluations,
                           const Provenance& provenance);

}  // namespace apprentice::report
