// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/hmm_results.h"

#include <string>
#include <utility>

namespace apprentice::io {

Json HmmFitToJson(const HmmFitRecord& fit) {
  Json j;
  j["format"] = "apprentice-hmm-fit";
  j["version"] = 1;
  j["log_likelihoods"] = fit.log_likelihoods;
  j["updates"] = fit.updates;
  j["converged"] = fit.converged;
  const std::vector<int64_t> empty(fit.states_without_data.begin(), fit.states_without_data.end());
  j["states_without_data"] = empty;
  j["emission"] = fit.emission;
  j["final_log_likelihood"] = fit.final_log_likelihood;
  j["best_restart"] = fit.best_restart;
  Json all = Json::array();
  for (const auto& r : fit.restarts) {
    all.push_back({{"restart", r.restart},
                   {"seed", r.seed},
                   {"log_likelihoods", r.log_likelihoods},
                   {"updates", r.updates},
                   {"converged", r.converged},
                   {"final_log_likelihood", r.final_log_likelihood}});
  }
  j["restarts"] = std::move(all);
  return j;
}

Json HmmSelectionToJson(std::string_view emission, std::string_view criterion, int64_t frames,
                        const std::vector<train::SelectionRow>& rows, size_t best) {
  Json j;
  j["format"] = "apprentice-hmm-select";
  j["version"] = 1;
  j["emission"] = std::string(emission);
  j["criterion"] = std::string(criterion);
  j["frames"] = frames;
  j["best_states"] = rows[best].states;
  Json out = Json::array();
  for (const auto& row : rows) {
    out.push_back({{"states", row.states},
                   {"log_likelihood", row.log_likelihood},
                   {"parameters", row.parameters},
                   {"bic", row.bic},
                   {"aic", row.aic},
                   {"updates", row.updates},
                   {"converged", row.converged},
                   {"best_restart", row.best_restart},
                   {"restart_log_likelihoods", row.restart_log_likelihoods}});
  }
  j["rows"] = std::move(out);
  return j;
}

Json HmmScoresToJson(const std::vector<std::string>& ids, const std::vector<Eigen::Index>& frames,
                     const std::vector<double>& log_likelihoods, double total) {
  Json j;
  j["format"] = "apprentice-hmm-score";
  j["version"] = 1;
  Json demos = Json::array();
  for (size_t k = 0; k < log_likelihoods.size(); ++k) {
    demos.push_back(
        {{"id", ids[k]}, {"frames", frames[k]}, {"log_likelihood", log_likelihoods[k]}});
  }
  j["demonstrations"] = std::move(demos);
  j["total_log_likelihood"] = total;
  return j;
}

}  // namespace apprentice::io
