// SPDX-License-Identifier: Apache-2.0
#pragma once
// What the HMM commands share ('hmm fit|select|score|decode', 'imitate
// fit|recognize|cost'): the --topology and --states MIN..MAX values (defined in
// hmm_commands.cc) and AsModelInput.

#include <cstdint>
#include <string>
#include <utility>

#include "apprentice/core/error.h"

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

/// Runs `f`, turning the library's InvalidArgument (data the model cannot
/// explain, a stream the model needs missing from a dataset) into invalid
/// input of the file at `path` (exit 3).
template <class F>
auto AsModelInput(const std::string& path, F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    ThrowInputError(Location{.file = path}, e.what());
  }
}

}  // namespace apprentice::cli
