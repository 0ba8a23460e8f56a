// SPDX-License-Identifier: Apache-2.0
#pragma once

// The action-level grammar both whole-trial decoders learn from the labelled
// runs of the training trials (private to src/recognition): the counts of
// seed 001 section 3.2 and the run-length moments of the duration models.
// classifier_hmm.cc and gaussian_hmm_network.cc use it.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/labels.h"
#include "apprentice/io/json.h"
#include "apprentice/models/network.h"
#include "apprentice/recognition/segmentation_methods.h"

namespace apprentice::recognition::internal {

// What the labelled runs of the training trials say: the action-level
// grammar counts and each action's run lengths.
struct RunCounts {
  Eigen::VectorXd first;                        // K: first labelled run of a trial
  Eigen::MatrixXd pairs;                        // K x K: run i directly followed by run j (no gap)
  std::vector<std::vector<int64_t>> durations;  // per action: run lengths in frames
  Eigen::VectorXd frames;                       // K: labelled frames per action
};

// Throws InvalidArgument for a label outside [0, num_actions).
void CheckTrack(const LabelTrack& track, size_t trial, int32_t num_actions);

// Seed 001 section 3.2: transitions "calculated directly from the training data" as
// counts. A run is a maximal stretch of one label; an unlabelled frame ends
// it, and runs on both sides of a gap are not counted as a transition (nobody
// says what happened in between). The first labelled run of a trial counts
// for the initial distribution (a trial whose first labelled frame follows a
// gap still counts it: the unlabelled lead-in of JIGSAWS is not an action).
RunCounts CountRuns(std::span<const LabelTrack> truth, int32_t num_actions);

// The action-level grammar with pseudo-counts (a Dirichlet prior) on every
// allowed entry: initial and every j != i. The diagonal stays 0: a repetition
// of an action is indistinguishable from a longer run here, and the duration
// model accounts for run lengths. There are no end probabilities: a trial may
// stop in any state (recordings are cut off mid-action, and a trial shorter
// than one action's chain must still decode), as in seed 001 section 3.2, which has
// none. A row never left (pseudo-count 0, or one action) repeats the action.
models::NetworkGrammar GrammarFromCounts(const RunCounts& c, double pseudo_count);

io::Json GrammarJson(const models::NetworkGrammar& g);

// Mean and (population) variance of run lengths.
struct DurationMoments {
  double mean = 0.0;
  double variance = 0.0;
  int64_t runs = 0;
};

DurationMoments Moments(std::span<const int64_t> durations);

// One action's chain: n states in a row, each with self-loop p, entered at
// state 0 and left from state n - 1. Its duration is the sum of n geometric
// durations on {1, 2, ...}: a negative binomial shifted by n, with
// mean n / (1 - p) and variance n p / (1 - p)^2.
struct ActionDuration {
  int states = 1;
  double self_loop = 0.0;
};

// The chain of `options.model` matched to the moments (classifier_hmm.cc's
// duration models; the HHMM's fitted primitive chains, hhmm_recognizer.cc).
ActionDuration MatchDuration(const DurationMoments& m, const DurationOptions& options);

void CheckNumActions(int32_t num_actions);

void CheckPseudoCount(double value, const char* what);

}  // namespace apprentice::recognition::internal
