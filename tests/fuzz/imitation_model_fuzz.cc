// SPDX-License-Identifier: Apache-2.0
// Fuzzes the "imitation" model loader: parse or InputError only; what parses
// must write back to a file that parses to the same bytes again (the reader's
// checks are Validate's, imitation::FindProblem).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/imitation_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const apprentice::io::ImitationModelFile m =
        apprentice::io::ParseImitationModel(text, "model.json");
    const std::string again = apprentice::io::DumpJson(
        apprentice::io::ImitationModelToJson(m.model, m.header.provenance));
    const apprentice::io::ImitationModelFile round =
        apprentice::io::ParseImitationModel(again, "model.json");
    if (apprentice::io::DumpJson(
            apprentice::io::ImitationModelToJson(round.model, round.header.provenance)) != again)
      __builtin_trap();
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
