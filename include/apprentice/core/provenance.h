// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Where a result came from: recorded in every model and report file so a
/// figure can be traced to the build, the command and the machine.

#include <cstdint>
#include <optional>
#include <string>

namespace apprentice {

struct Provenance {
  std::string apprentice_version;  ///< APPRENTICE_VERSION of the writing build.
  std::string git_commit;          ///< APPRENTICE_GIT_COMMIT of the writing build.
  std::string command_line;        ///< As the user typed it; empty for library calls.
  std::optional<uint64_t> seed;    ///< The explicit seed, when randomness was involved.
  int32_t threads = 1;             ///< Threads the computation used (per process).
  /// Processes of a distributed run (`mpirun -np N`, docs/distributed.md);
  /// written to files only when > 1, so one-process files are unchanged.
  int32_t processes = 1;
  std::string cpu;          ///< CPU model name (results are bit-exact per build and CPU).
  std::string build_flags;  ///< Compiler, build type, code-changing flags.

  friend bool operator==(const Provenance&, const Provenance&) = default;
};

/// Provenance of this build on this machine for a computation run with the
/// given command line, seed, thread count and process count.
Provenance CurrentProvenance(std::string command_line, std::optional<uint64_t> seed,
                             int32_t threads, int32_t processes = 1);

/// The CPU's model name from /proc/cpuinfo ("unknown" where unavailable).
std::string CpuModelName();

}  // namespace apprentice
