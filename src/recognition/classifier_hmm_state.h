// SPDX-License-Identifier: Apache-2.0
#pragma once

// The inside of a fitted ClassifierHmm (private to src/recognition):
// classifier_hmm.cc builds it, svm_hmm_recognizer.cc's streaming decoder
// runs models/online_viterbi.h over its flat chain.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/network.h"
#include "apprentice/recognition/segmentation_methods.h"

#include "action_grammar.h"

namespace apprentice::recognition {

struct ClassifierHmm::State {
  int32_t num_actions = 0;
  ClassifierHmmOptions options;
  models::NetworkGrammar grammar;
  std::vector<internal::DurationMoments> moments;
  std::vector<internal::ActionDuration> durations;
  std::vector<int32_t> state_action;  // flat state -> action
  std::optional<models::NetworkTopology> topology;
  Eigen::MatrixXd confusion;  // K x K (kConfusion)
  Eigen::VectorXd priors;     // K (kScaledLikelihood)
  std::optional<models::ClassifierPosteriorEmission> confusion_emission;
  std::optional<models::ScaledPosteriorEmission> scaled_emission;
};

namespace internal {

// The T x (flat states) log-likelihoods of one trial's classifier outputs
// (the emission per action, times the emission weight, copied to each of the
// action's duration states): what Decode's Viterbi and forward-backward and
// the streaming decoder read. @throws InvalidArgument on a bad output.
models::LogLikelihoodMatrix StateLogLikelihoods(const ClassifierHmm::State& s,
                                                const FrameClassifierOutput& output);

}  // namespace internal
}  // namespace apprentice::recognition
