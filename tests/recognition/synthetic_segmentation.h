// SPDX-License-Identifier: Apache-2.0
#pragma once

// The tiny synthetic segmentation dataset of the recognition tests
// (evaluation_test.cc, svm_hmm_recognizer_test.cc): 3 subjects x 2 trials, 3
// gestures in a fixed cycle, 2 channels whose means separate the gestures
// under noise.

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/demonstrator/random.h"
#include "apprentice/recognition/evaluation.h"

namespace apprentice::recognition {
namespace {

// --- the synthetic dataset ---------------------------------------------------------

constexpr int kSubjects = 3;
constexpr int kTrials = 2;

// `shift` moves every frame of the trial by (shift, -shift): a subject who
// works elsewhere in the workspace.
Demonstration MakeTrial(int subject, int trial, uint64_t seed, double noise, double shift = 0) {
  demonstrator::Rng rng(seed);
  // Gesture means (0, 0), (3, 0), (0, 3): 3 apart, each pair separable at noise sigma ~ 1.
  const double means[3][2] = {{0, 0}, {3, 0}, {0, 3}};
  std::vector<int32_t> labels(5, kUnlabelled);  // An unlabelled start, as JIGSAWS trials have.
  for (int run = 0; run < 6; ++run) {
    const int g = (run + subject) % 3;
    const int length = 25 + rng.UniformInt(0, 15);
    labels.insert(labels.end(), static_cast<size_t>(length), g);
  }
  const auto t_count = static_cast<Eigen::Index>(labels.size());
  FrameMatrix x(t_count, 2);
  for (Eigen::Index t = 0; t < t_count; ++t) {
    const int g = std::max(labels[static_cast<size_t>(t)], 0);
    x(t, 0) = rng.Normal(means[g][0], noise) + shift;
    x(t, 1) = rng.Normal(means[g][1], noise) - shift;
  }
  Demonstration d;
  d.id = fmt::format("S{}_{}", subject + 1, trial + 1);
  d.subject = fmt::format("S{}", subject + 1);
  d.trial = trial + 1;
  d.streams.emplace_back(
      "kinematics",
      TimeSeries::WithRate(std::move(x), {{"slave_left_pos_x", "m"}, {"slave_left_pos_y", "m"}},
                           30.0));
  d.labels["gesture"] = LabelTrack(std::move(labels));
  return d;
}

Dataset MakeDataset(double noise = 1.0, bool with_unlabelled_trial = false,
                    double subject_shift = 0) {
  std::vector<Demonstration> demos;
  for (int s = 0; s < kSubjects; ++s) {
    for (int t = 0; t < kTrials; ++t) {
      demos.push_back(MakeTrial(s, t, 100 + 10 * s + t, noise, subject_shift * s));
    }
  }
  if (with_unlabelled_trial) {
    Demonstration d = MakeTrial(0, 2, 7, noise);
    d.id = "S1_unlabelled";
    d.labels["gesture"] = LabelTrack(d.primary_stream().num_frames());
    demos.push_back(std::move(d));
  }
  StreamDefinition stream{.name = "kinematics",
                          .channels = {{"slave_left_pos_x", "m"}, {"slave_left_pos_y", "m"}},
                          .rate_hz = 30.0};
  return Dataset("synthetic", {stream}, {{"gesture", LabelVocabulary({"G1", "G2", "G3"})}},
                 std::move(demos));
}

// Small and fast: no smoothing (so the per-frame SVM errs and over-segments),
// a 2 x 1 grid, every 2nd frame.
[[maybe_unused]] SegmentationEvalOptions TinyOptions(const std::string& method) {
  SegmentationEvalOptions o;
  o.method = method;
  o.features = {.set = "all", .scaling = "z-score", .median_window = 0, .gaussian_sigma = 0};
  o.subsample = 2;
  o.grid.c_values = {1.0, 10.0};
  o.grid.gamma_factors = {1.0};
  o.threads = 1;
  return o;
}

}  // namespace
}  // namespace apprentice::recognition
