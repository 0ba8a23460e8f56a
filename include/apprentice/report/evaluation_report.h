// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The self-contained HTML report of an evaluation result (`apprentice eval
/// --report`, eval/evaluation_result.h): per-fold and overall tables,
/// confusion-matrix heat map, predicted-versus-true timeline of one trial.
/// Written atomically (temporary file + rename).

#include <string>

#include "apprentice/eval/evaluation_result.h"

namespace apprentice::report {

/// Writes the HTML report atomically. The timeline shows `timeline_trial`
/// (an id of result.trials; empty = the first held-out trial with labelled
/// frames). Sections: overall metrics (pooled, and mean +/- std over folds),
/// per fold, per class, confusion matrix (row-normalised heat map, counts in
/// the row labels and in a table), timeline of one trial, timings,
/// configuration, provenance. No date or clock: same result -> same bytes.
/// @throws InvalidArgument if `timeline_trial` is not a trial id, or as ToJson.
void WriteReport(const std::string& path, const eval::SegmentationResult& result,
                 const std::string& timeline_trial = "");
void WriteReport(const std::string& path, const eval::ClassificationResult& result);

/// The HTML that WriteReport writes.
std::string ReportHtml(const eval::SegmentationResult& result,
                       const std::string& timeline_trial = "");
std::string ReportHtml(const eval::ClassificationResult& result);

}  // namespace apprentice::report
