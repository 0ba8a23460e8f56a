// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/recording.h"

#include <algorithm>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::pbd {

const SymbolSequence& PrimitiveRecording::variable(const std::string& name) const {
  if (const auto it = variables.find(name); it != variables.end()) return it->second;
  std::string names;
  for (const auto& [n, s] : variables) names += (names.empty() ? "" : ", ") + n;
  throw InvalidArgument(fmt::format("recording {}: variable {}: expected one of: {}", id,
                                    QuoteFound(name), names.empty() ? "(none)" : names));
}

const std::vector<std::string>& DefaultModelVariables() {
  // Seed 003 section 4, "these were generated using the following primitive
  // variables", in the order the seed lists them.
  static const std::vector<std::string> kNames = {
      "hand_xyz",       "hand_z",          "hand_rotation", "hand_orientation",
      "finger_bending", "finger_pressure", "demo_long",     "demo_short"};
  return kNames;
}

std::vector<std::string> SetUpVariables(const primitives::StreamOptions& streams,
                                        std::span<const std::string> variables) {
  std::vector<std::string> out;
  for (const std::string& v : variables) {
    if (v == primitives::kDemoLong || primitives::HasSensorsFor(v, streams.sensors)) {
      out.push_back(v);
    }
  }
  return out;
}

PrimitiveRecording ToRecording(std::string id, std::string subject,
                               const primitives::PrimitiveStreams& streams,
                               const primitives::SampledHand& hand) {
  const auto steps = static_cast<Eigen::Index>(hand.times.size());
  if (hand.samples.position.rows() != steps || hand.samples.position.cols() != 3) {
    throw InvalidArgument(
        fmt::format("recording {}: expected {} hand positions of 3 coordinates (one per step), "
                    "found {}×{}",
                    id, steps, hand.samples.position.rows(), hand.samples.position.cols()));
  }
  PrimitiveRecording r;
  r.id = std::move(id);
  r.subject = std::move(subject);
  std::optional<double> first, last;
  if (!hand.times.empty()) {
    first = hand.times.front();
    last = hand.times.back();
  }
  for (const auto& stream : streams.streams) {
    SymbolSequence seq;
    seq.symbols.reserve(stream.events.size());
    seq.times.reserve(stream.events.size());
    for (const auto& e : stream.events) {
      seq.symbols.push_back(e.symbol);
      seq.times.push_back(e.time);
    }
    if (!seq.times.empty()) {
      first = std::min(first.value_or(seq.times.front()), seq.times.front());
      last = std::max(last.value_or(seq.times.back()), seq.times.back());
    }
    if (!r.variables.emplace(stream.name, std::move(seq)).second) {
      throw InvalidArgument(fmt::format("recording {}: expected each stream once, found {} twice",
                                        r.id, QuoteFound(stream.name)));
    }
  }
  // Without a position sensor the recording has no hand coordinates, so no
  // location is read from them (segmentation.h: locations "").
  if (hand.sensors.position) r.hand_times = hand.times;
  r.hand_positions.reserve(r.hand_times.size());
  for (Eigen::Index t = 0; hand.sensors.position && t < steps; ++t) {
    r.hand_positions.emplace_back(hand.samples.position(t, 0), hand.samples.position(t, 1),
                                  hand.samples.position(t, 2));
  }
  // The recording spans its first observation to its last (a step or an
  // event, whichever is earlier / later): nothing is known past them.
  r.start_s = first.value_or(0.0);
  r.end_s = last.value_or(0.0);
  return r;
}

}  // namespace apprentice::pbd
