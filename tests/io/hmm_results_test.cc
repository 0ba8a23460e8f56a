// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/hmm_results.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace apprentice::io {
namespace {

TEST(HmmResultsTest, FitRecordsTheBestTraceAndEveryRestart) {
  HmmFitRecord fit;
  fit.log_likelihoods = {-10.5, -9.25};
  fit.updates = 2;
  fit.converged = true;
  fit.states_without_data = {1, 3};
  fit.emission = "gmm-diag";
  fit.final_log_likelihood = -9.25;
  fit.best_restart = 1;
  train::RestartTrace a;
  a.restart = 0;
  a.seed = 7;
  a.log_likelihoods = {-11.0};
  a.updates = 1;
  a.final_log_likelihood = -11.0;
  train::RestartTrace b = a;
  b.restart = 1;
  b.seed = 18446744073709551615u;
  b.converged = true;
  fit.restarts = {a, b};
  EXPECT_EQ(HmmFitToJson(fit).dump(),
            R"({"format":"apprentice-hmm-fit","version":1,"log_likelihoods":[-10.5,-9.25],)"
            R"("updates":2,"converged":true,"states_without_data":[1,3],"emission":"gmm-diag",)"
            R"("final_log_likelihood":-9.25,"best_restart":1,"restarts":[{"restart":0,"seed":7,)"
            R"("log_likelihoods":[-11.0],"updates":1,"converged":false,"final_log_likelihood":)"
            R"(-11.0},{"restart":1,"seed":18446744073709551615,"log_likelihoods":[-11.0],)"
            R"("updates":1,"converged":true,"final_log_likelihood":-11.0}]})");
  fit.restarts.clear();
  fit.states_without_data.clear();
  const Json empty = HmmFitToJson(fit);
  EXPECT_TRUE(empty["restarts"].is_array());
  EXPECT_TRUE(empty["states_without_data"].is_array());
}

TEST(HmmResultsTest, SelectionNamesTheBestCount) {
  train::SelectionRow one;
  one.states = 1;
  one.log_likelihood = -20;
  one.parameters = 4;
  one.bic = 48.5;
  one.aic = 48;
  one.updates = 3;
  one.converged = true;
  one.restart_log_likelihoods = {-20};
  train::SelectionRow two = one;
  two.states = 2;
  two.bic = 40.25;
  two.best_restart = 1;
  two.restart_log_likelihoods = {-21, -20};
  EXPECT_EQ(HmmSelectionToJson("categorical", "bic", 30, {one, two}, 1).dump(),
            R"({"format":"apprentice-hmm-select","version":1,"emission":"categorical",)"
            R"("criterion":"bic","frames":30,"best_states":2,"rows":[{"states":1,)"
            R"("log_likelihood":-20.0,"parameters":4,"bic":48.5,"aic":48.0,"updates":3,)"
            R"("converged":true,"best_restart":0,"restart_log_likelihoods":[-20.0]},)"
            R"({"states":2,"log_likelihood":-20.0,"parameters":4,"bic":40.25,"aic":48.0,)"
            R"("updates":3,"converged":true,"best_restart":1,"restart_log_likelihoods":)"
            R"([-21.0,-20.0]}]})");
}

TEST(HmmResultsTest, ScoresPerSequenceAndTotal) {
  EXPECT_EQ(HmmScoresToJson({"a", "b"}, {3, 0}, {-1.5, 0.0}, -1.5).dump(),
            R"({"format":"apprentice-hmm-score","version":1,"demonstrations":[{"id":"a",)"
            R"("frames":3,"log_likelihood":-1.5},{"id":"b","frames":0,"log_likelihood":0.0}],)"
            R"("total_log_likelihood":-1.5})");
}

}  // namespace
}  // namespace apprentice::io
