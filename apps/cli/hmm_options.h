// SPDX-License-Identifier: Apache-2.0
#pragma once
// Option values the HMM-training commands share ('hmm fit|select', 'imitate
// fit'): --topology and --states MIN..MAX (defined in hmm_commands.cc).

#include <cstdint>
#include <string>
#include <utility>

namespace apprentice::cli {

/// --topology: "ergodic", "left-right" or "left-right:MAXJUMP".
struct TopologyOption {
  bool ergodic = true;
  int max_jump = 1;
};

/// @throws InvalidArgument (a usage error) naming the option and the forms.
TopologyOption ParseTopology(const std::string& text);

/// --states for a selection: "MIN..MAX" or "N".
/// @throws InvalidArgument unless 1 <= MIN <= MAX <= 100000.
std::pair<int64_t, int64_t> ParseStateRange(const std::string& text);

}  // namespace apprentice::cli
