// SPDX-License-Identifier: Apache-2.0
// Fuzzes the "hhmm" model loader: parse or InputError only; what parses must
// write back to a file that parses to the same bytes again, and its engine
// model must build (the reader's checks are the engine's).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/hhmm_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const apprentice::io::HhmmModelFile m = apprentice::io::ParseHhmmModel(text, "model.json");
    const std::string again =
        apprentice::io::DumpJson(apprentice::io::HhmmModelToJson(m.hhmm, m.header.provenance));
    const apprentice::io::HhmmModelFile round = apprentice::io::ParseHhmmModel(again, "model.json");
    if (apprentice::io::DumpJson(
            apprentice::io::HhmmModelToJson(round.hhmm, round.header.provenance)) != again)
      __builtin_trap();
    (void)apprentice::io::EngineHhmm(m, "model.json");
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
