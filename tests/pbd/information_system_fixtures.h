// SPDX-License-Identifier: Apache-2.0
#pragma once

// Fixtures of the information-system tests (recording_files_test.cc,
// information_system_test.cc, information_system_writer_test.cc): synthetic
// demonstrations, a tiny catalogue and a written tree.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/primitives/streams.h"
#include "test_util.h"

namespace apprentice::pbd::fixtures {

namespace fs = std::filesystem;
using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;
using apprentice::testing::TempDir;

// ---------------------------------------------------------------------------
// Fixtures

// 3 s of a synthetic demonstration at 50 Hz in the demonstrator's channel
// layout: the hand rises and moves along x, the fingers close from 1.0 s to
// 1.6 s and touch from 1.2 s, the wrist turns about z. Tracker frame 40 is
// dropped (NaN), as the demonstrator drops frames. `shift` varies the motion.
inline Demonstration Synthetic(const std::string& id, const std::string& subject,
                               double shift = 0) {
  constexpr int kFrames = 150;
  constexpr double kRate = 50;
  FrameMatrix glove(kFrames, 14);
  FrameMatrix tracker(kFrames, 3);
  std::vector<double> times(kFrames);
  for (int k = 0; k < kFrames; ++k) {
    const double t = k / kRate;
    times[static_cast<size_t>(k)] = t;
    const double closing = std::clamp((t - 1.0) / 0.6, 0.0, 1.0);
    for (int f = 0; f < 5; ++f) {
      glove(k, f) = 10 + 5 * f + 70 * closing;                           // bend, degrees
      glove(k, 5 + f) = t < 1.2 ? 0.0 : (f == 0 ? 7.0 : 2.0 + 0.1 * f);  // pressure, N
    }
    const double angle = 0.8 * std::sin(M_PI * t / 3.0 + shift);
    glove(k, 10) = std::cos(angle / 2);
    glove(k, 11) = 0;
    glove(k, 12) = 0;
    glove(k, 13) = std::sin(angle / 2);
    tracker(k, 0) = 0.2 + 0.1 * t;
    tracker(k, 1) = 0.3 + 0.01 * shift;
    tracker(k, 2) = 0.1 + 0.15 * std::sin(M_PI * t / 3.0);
  }
  tracker.row(40).setConstant(std::nan(""));
  std::vector<Channel> glove_channels;
  for (const auto* f : {"thumb", "index", "middle", "ring", "little"}) {
    glove_channels.push_back({std::string("bend_") + f, "deg"});
  }
  for (const auto* f : {"thumb", "index", "middle", "ring", "little"}) {
    glove_channels.push_back({std::string("press_") + f, "N"});
  }
  for (const auto* q : {"quat_w", "quat_x", "quat_y", "quat_z"}) glove_channels.push_back({q, ""});
  Demonstration d;
  d.id = id;
  d.subject = subject;
  d.trial = 3;
  d.metadata = {{"note", "synthetic"}};
  d.streams.emplace_back("glove", TimeSeries::WithTimestamps(glove, glove_channels, times));
  d.streams.emplace_back(
      "tracker",
      TimeSeries::WithTimestamps(tracker, {{"pos_x", "m"}, {"pos_y", "m"}, {"pos_z", "m"}}, times));
  return d;
}

inline Catalogue Tiny() {
  Catalogue c;
  c.workbench.areas = {{"L1", Eigen::Vector2d(0.2, 0.3), 0.1},
                       {"L2", Eigen::Vector2d(0.5, 0.3), 0.1}};
  ObjectSpec o;
  o.name = "bottle";
  o.length_m = 0.25;
  o.operations = {{"G", "grasp", Eigen::Vector3d(0.1, 0.2, -0.3)},
                  {"P", "place", Eigen::Vector3d(0.0, 0.0, -0.4)}};
  o.processes = {{"G", "P"}};
  c.objects = {o};
  return c;
}

inline std::vector<TruthSegment> ProcessTruth() {
  return {{"G", "L1", 0.0, 1.3}, {"P", "L2", 1.3, 3.0}};
}

inline const std::vector<ProcessStep>& ProcessSteps() {
  static const std::vector<ProcessStep> steps = {{"G", "L1"}, {"P", "L2"}};
  return steps;
}

// A committed tree: two demonstrations of G (subjects s2, s1), one of P, one
// process G@L1-P@L2~s1-000.
inline void BuildTree(const std::string& root) {
  auto w = InformationSystemWriter::Create(root, Tiny(), {}, {{"seed", 7}});
  const Demonstration g1 = Synthetic("bottle-G-s2-001", "s2");
  const Demonstration g0 = Synthetic("bottle-G-s1-000", "s1", 0.3);
  const Demonstration p0 = Synthetic("bottle-P-s1-000", "s1", 0.6);
  const Demonstration proc = Synthetic("bottle-proc-s1-000", "s1", 0.9);
  w.AddOperationDemonstration("bottle", "G", g1);
  w.AddOperationDemonstration("bottle", "G", g0, {{"G", "L1", 0.2, 2.5}});
  w.AddOperationDemonstration("bottle", "P", p0);
  w.AddProcess("bottle", ProcessSteps(), "s1-000", proc, ProcessTruth());
  w.Commit();
}

inline PrimitiveRecording Expected(const Demonstration& d) {
  const primitives::PrimitiveConfig config;
  return ToRecording(d.id, d.subject,
                     primitives::ExtractPrimitives(d, config.thresholds, config.streams),
                     primitives::SampleHand(d, config.streams));
}

inline void ExpectSameRecording(const PrimitiveRecording& a, const PrimitiveRecording& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.subject, b.subject);
  EXPECT_EQ(a.start_s, b.start_s);
  EXPECT_EQ(a.end_s, b.end_s);
  ASSERT_EQ(a.variables.size(), b.variables.size());
  for (const auto& [name, seq] : a.variables) {
    ASSERT_TRUE(b.variables.contains(name)) << name;
    EXPECT_EQ(seq.symbols, b.variables.at(name).symbols) << name;
    EXPECT_EQ(seq.times, b.variables.at(name).times) << name;  // bit-exact
  }
  EXPECT_EQ(a.hand_times, b.hand_times);
  EXPECT_EQ(a.hand_positions, b.hand_positions);
}

// Every diagnostic of the InputError `f` throws, rendered.
template <class F>
inline std::vector<std::string> Diagnostics(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    std::vector<std::string> out;
    for (const auto& d : e.diagnostics()) out.push_back(d.ToString());
    return out;
  }
  ADD_FAILURE() << "expected an InputError";
  return {};
}

inline std::string ReadText(const std::string& path) { return io::ReadInputFile(path); }

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Every regular file below `root` (relative path -> bytes).
inline std::map<std::string, std::string> TreeContents(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = ReadText(e.path());
  }
  return out;
}

// ---------------------------------------------------------------------------
// Primitive files

}  // namespace apprentice::pbd::fixtures
