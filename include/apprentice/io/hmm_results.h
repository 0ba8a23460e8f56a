// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The JSON results of `apprentice hmm fit|select|score --json`
/// (docs/cli.md): "apprentice-hmm-fit", "apprentice-hmm-select" and
/// "apprentice-hmm-score", each version 1.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/io/json.h"
#include "apprentice/models/any_hmm.h"
#include "apprentice/train/restarts.h"
#include "apprentice/train/selection.h"

namespace apprentice::io {

/// What "apprentice-hmm-fit" holds of a training run: the best restart's
/// trace, and every restart's.
struct HmmFitRecord {
  std::vector<double> log_likelihoods;  ///< The best restart's, per update.
  int updates = 0;
  bool converged = false;
  std::vector<Eigen::Index> states_without_data;
  std::string emission;  ///< The kind's file name ("gmm-diag").
  double final_log_likelihood = 0.0;
  int best_restart = 0;
  std::vector<train::RestartTrace> restarts;
};

Json HmmFitToJson(const HmmFitRecord& fit);

/// The record of a train::FitWithRestarts result.
template <class E>
HmmFitRecord HmmFitRecordOf(const train::RestartResult<E>& r) {
  return {r.best.log_likelihoods,
          r.best.updates,
          r.best.converged,
          r.best.states_without_data,
          models::EmissionKindName(models::EmissionKindIndexOf<E>()),
          r.log_likelihood,
          r.best_restart,
          r.restarts};
}

/// "apprentice-hmm-select": the kind, the criterion ("bic" or "aic"), the
/// frames scored, and one row per state count with `best` marked by its count.
Json HmmSelectionToJson(std::string_view emission, std::string_view criterion, int64_t frames,
                        const std::vector<train::SelectionRow>& rows, size_t best);

/// "apprentice-hmm-score": per sequence its id, frames and log-likelihood, and the total.
Json HmmScoresToJson(const std::vector<std::string>& ids, const std::vector<Eigen::Index>& frames,
                     const std::vector<double>& log_likelihoods, double total);

}  // namespace apprentice::io
