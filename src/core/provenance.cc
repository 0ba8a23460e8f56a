// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/provenance.h"

#include <fstream>

#include "apprentice/version.h"

namespace apprentice {

std::string CpuModelName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      auto colon = line.find(':');
      if (colon != std::string::npos) {
        auto start = line.find_first_not_of(" \t", colon + 1);
        if (start != std::string::npos) return line.substr(start);
      }
    }
  }
  return "unknown";
}

Provenance CurrentProvenance(std::string command_line, std::optional<uint64_t> seed,
                             int32_t threads, int32_t processes) {
  Provenance p;
  p.apprentice_version = APPRENTICE_VERSION;
  p.git_commit = APPRENTICE_GIT_COMMIT;
  p.command_line = std::move(command_line);
  p.seed = seed;
  p.threads = threads;
  p.processes = processes;
  p.cpu = CpuModelName();
  p.build_flags = APPRENTICE_BUILD_FLAGS;
  return p;
}

}  // namespace apprentice
