// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A demonstration as the recogniser sees it (seed 003 section 3.2.1): for every
/// primitive variable the sequence of primitives with the time each was
/// observed, plus the hand coordinates at every step (the process folder's
/// coordinates file, used for the operations' locations).

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/labels.h"
#include "apprentice/primitives/streams.h"

namespace apprentice::pbd {

/// One primitive variable's changes: symbol ids (in the variable's fixed
/// vocabulary, primitives::VariableVocabulary) and their start times.
struct SymbolSequence {
  std::vector<int32_t> symbols;
  std::vector<double> times;  ///< Seconds, non-decreasing, same length as symbols.

  size_t size() const { return symbols.size(); }
};

/// One operation of a recording's ground truth (what the demonstrator
/// performed, or what a process folder's name says, with times when known).
struct TruthSegment {
  std::string operation;  ///< Operation code ("G").
  std::string location;   ///< Workbench area ("L2"), "" if none.
  double start_s = 0;     ///< Start of the operation (its approach included).
  double end_s = 0;

  friend bool operator==(const TruthSegment&, const TruthSegment&) = default;
};

/// A demonstration (of one operation or of a whole process) as primitives.
struct PrimitiveRecording {
  std::string id;
  std::string subject;
  /// Variable name -> its sequence. Every variable a model uses must be here.
  std::map<std::string, SymbolSequence> variables;
  /// Hand (wrist tracker) position at every 0.15 s step, world frame, metres;
  /// both empty for a set-up without the position sensor (no locations).
  std::vector<double> hand_times;
  std::vector<Eigen::Vector3d> hand_positions;
  double start_s = 0;  ///< First step's time.
  double end_s = 0;    ///< Time of the end of the recording.
  /// The object's variant (ObjectVariant::name) recorded, from recording.json's
  /// metadata "variant"; "" when none is named (the object's default length).
  std::string variant;

  /// @throws InvalidArgument naming the variables present if `name` is absent.
  const SymbolSequence& variable(const std::string& name) const;
};

/// The variables seed 003 section 4 builds models from: hand_xyz, hand_z,
/// hand_rotation, hand_orientation, finger_bending, finger_pressure,
/// demo_long, demo_short.
const std::vector<std::string>& DefaultModelVariables();
/// `variables` (default DefaultModelVariables()) without those whose sensors
/// `streams.sensors` lacks (primitives::HasSensorsFor; demo_long is kept, it
/// merges primitives::MergedVariables). train, segment, classify, evaluate
/// and live of one information system all model this list.
std::vector<std::string> SetUpVariables(const primitives::StreamOptions& streams,
                                        std::span<const std::string> variables);

/// The recording of extracted streams (events -> sequences, one variable per
/// stream, named as the stream) and of the sampled hand (positions at every
/// step; none when hand.sensors has no position). start_s / end_s are the
/// first / last observation, step or event.
/// @throws InvalidArgument for a hand whose positions are not one 3-vector
///   per step, or a stream name given twice.
PrimitiveRecording ToRecording(std::string id, std::string subject,
                               const primitives::PrimitiveStreams& streams,
                               const primitives::SampledHand& hand);

}  // namespace apprentice::pbd
