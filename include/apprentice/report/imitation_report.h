// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The HTML report of `apprentice imitate report` (report/report.h, docs/report.md
/// section "Imitation report"): a seed 002 imitation model (imitation/imitation.h)
/// shown against a dataset. Per gesture: the BIC curve of the state selection
/// (seed 002 section 3.2, from the rows the model file stores), then per
/// modality the dataset's demonstrations of the gesture (time-normalised as
/// the model prepares them, in the channels' unit), the Viterbi keypoints of
/// its first demonstration observed through the chosen modalities, and the
/// trajectory reproduced from them (imitation::Reproduce, section 3.4: PCA
/// back-projection and the cubic spline, across modalities for an unobserved
/// one) with the GMR covariance envelope of the gesture's HMM over time
/// (imitation::Generate, seed 004 section III-C).
/// Then the ROC of recognition with rejection and the J_tot matrix (seed 002
/// Fig. 11: test gestures x models, squares sized by J_tot). Deterministic:
/// the same model, dataset, options and provenance give the same bytes.

#include <optional>
#include <string>

#include "apprentice/core/dataset.h"
#include "apprentice/core/provenance.h"
#include "apprentice/eval/roc.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/report/report.h"

namespace apprentice::report {

/// The open-set part of an evaluation result file (`apprentice eval ...
/// --open-set K --json EVAL.json`, docs/metrics.md section 3b): its pooled
/// ROC and operating point.
struct OpenSetRoc {
  std::string file;      ///< As read from.
  std::string method;    ///< The result's "method".
  std::string rule;      ///< "overall"/"rejection_threshold_rule".
  int64_t held_out = 0;  ///< K.
  eval::RocCurve roc;    ///< points, known (positives), unknown (negatives), auroc.
  eval::RocPoint operating_point;
  double accuracy = 0;  ///< At the operating point.
};

/// Reads the "overall"/"open_set" member of a classification result file.
/// @throws InputError at the file and JSON pointer for a file that is not a
///   classification result, has no open-set part (a run without --open-set),
///   or whose ROC is malformed (rates outside [0, 1], thresholds not
///   decreasing); IoError when it cannot be read.
OpenSetRoc ReadOpenSetRoc(const std::string& path);

/// Limits of the page, so that a dataset with many demonstrations or a
/// modality with many channels stays readable (docs/report.md lists them).
struct ImitationReportOptions {
  /// Observed modalities for keypoints, recognition and costs (seed 002
  /// section 4 observes the hand path only); 0 = all of the model's.
  imitation::Subset observed = 0;
  /// An eval result whose ROC is drawn (beside the dataset's own, if any).
  std::optional<OpenSetRoc> open_set;
  /// Demonstrations drawn per gesture and modality (the first ones in the
  /// dataset's order), >= 1.
  size_t max_demonstrations = 10;
  /// Channels drawn per modality (its first ones), >= 1.
  size_t max_channels = 8;
  /// Display names of the model file and the dataset in the metadata.
  std::string model_name;
  std::string dataset_name;
};

/// The report as a Report (for callers that add sections).
/// @throws InvalidArgument for options out of range or an observed subset
///   the model does not have; InvalidArgument naming the demonstration that
///   lacks a modality's channel (imitation::Prepare).
Report ImitationReport(const imitation::ImitationModel& model, const Dataset& dataset,
                       const ImitationReportOptions& options, const Provenance& provenance);

/// ImitationReport written atomically to `path`.
void WriteImitationReport(const std::string& path, const imitation::ImitationModel& model,
                          const Dataset& dataset, const ImitationReportOptions& options,
                          const Provenance& provenance);

}  // namespace apprentice::report
