// SPDX-License-Identifier: Apache-2.0
#pragma once
// A two-modality dataset for the imitation tests: a planar hand path
// ("hand" stream, 15 Hz, hand_x/y/z in m) and a linear map of it ("joints"
// stream, 100 Hz, joint_1..3 in deg), for gestures "circle", "line" and
// "wave" drawn by a few subjects at different speeds with a little noise.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>

#include "apprentice/core/dataset.h"

namespace apprentice::testing {

// Uniform noise in [-1, 1) from std::mt19937_64, whose output the standard
// fixes (the distributions it does not), so the data are the same everywhere.
class Noise {
 public:
  explicit Noise(uint64_t seed) : engine_(seed) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-52 - 1.0; }

 private:
  std::mt19937_64 engine_;
};

// The hand position of `gesture` at phase s in [0, 1], in m.
inline Eigen::Vector3d HandAt(const std::string& gesture, double s) {
  const double pi = std::numbers::pi;
  if (gesture == "circle") return {0.1 * std::cos(2 * pi * s), 0.1 * std::sin(2 * pi * s), 0.0};
  if (gesture == "line") return {0.2 * s, 0.1 * s, 0.0};
  return {0.05 * std::sin(6 * pi * s), 0.02 * s, 0.0};  // "wave"
}

// The "joint angles" (deg): an exactly known linear map of the hand path.
inline Eigen::Matrix3d HandToJoints() {
  Eigen::Matrix3d m;
  m << 300, 50, 10, -40, 250, 20, 30, 60, 200;
  return m;
}

inline Demonstration SyntheticDemo(const std::string& gesture, int subject, int trial,
                                   uint64_t seed) {
  Noise noise(seed);
  // Speed differs per subject and trial: the duration in seconds.
  const double duration = 2.0 + 0.3 * subject + 0.1 * trial;
  const auto frames = [&](double rate) { return static_cast<Eigen::Index>(duration * rate) + 1; };
  // Non-uniform timing: phase s(u) = u + a u (1 - u), a per demonstration.
  const double a = 0.3 * noise.Uniform();
  const auto phase = [&](double u) { return u + a * u * (1 - u); };
  const Eigen::Index th = frames(15.0), tj = frames(100.0);
  FrameMatrix hand(th, 3), joints(tj, 3);
  for (Eigen::Index t = 0; t < th; ++t) {
    const Eigen::Vector3d p = HandAt(gesture, phase(static_cast<double>(t) / (th - 1)));
    for (int c = 0; c < 3; ++c) hand(t, c) = 1.0 + p(c) + 0.002 * noise.Uniform();
  }
  for (Eigen::Index t = 0; t < tj; ++t) {
    const Eigen::Vector3d p = HandAt(gesture, phase(static_cast<double>(t) / (tj - 1)));
    const Eigen::Vector3d q = HandToJoints() * p;
    for (int c = 0; c < 3; ++c) joints(t, c) = 20.0 + q(c) + 0.3 * noise.Uniform();
  }
  Demonstration d;
  d.id = fmt::format("{}_s{}_t{}", gesture, subject, trial);
  d.subject = fmt::format("s{}", subject);
  d.trial = trial;
  d.metadata["class"] = gesture;
  d.streams.emplace_back(
      "hand",
      TimeSeries::WithRate(hand, {{"hand_x", "m"}, {"hand_y", "m"}, {"hand_z", "m"}}, 15.0));
  d.streams.emplace_back(
      "joints", TimeSeries::WithRate(
                    joints, {{"joint_1", "deg"}, {"joint_2", "deg"}, {"joint_3", "deg"}}, 100.0));
  return d;
}

inline std::vector<StreamDefinition> SyntheticStreams() {
  return {{"hand", {{"hand_x", "m"}, {"hand_y", "m"}, {"hand_z", "m"}}, 15.0},
          {"joints", {{"joint_1", "deg"}, {"joint_2", "deg"}, {"joint_3", "deg"}}, 100.0}};
}

// `subjects` x `trials` demonstrations of each gesture.
inline Dataset SyntheticDataset(const std::vector<std::string>& gestures, int subjects, int trials,
                                uint64_t seed = 1) {
  std::vector<Demonstration> demos;
  for (const auto& g : gestures) {
    for (int s = 0; s < subjects; ++s) {
      for (int t = 0; t < trials; ++t) demos.push_back(SyntheticDemo(g, s, t, seed++));
    }
  }
  return Dataset("synthetic-imitation", SyntheticStreams(), {}, std::move(demos));
}

}  // namespace apprentice::testing
