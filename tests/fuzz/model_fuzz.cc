// SPDX-License-Identifier: Apache-2.0
// Fuzzes the model loader: parse or InputError only; what parses must write
// back to a file that parses to the same parameters.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/hmm_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    apprentice::io::HmmModelFile m = apprentice::io::ParseHmmModel(text, "model.json");
    std::string again =
        apprentice::io::DumpJson(apprentice::io::HmmModelToJson(m.hmm, m.header.provenance));
    apprentice::io::HmmModelFile round = apprentice::io::ParseHmmModel(again, "model.json");
    if (round.hmm.transitions != m.hmm.transitions || round.hmm.initial != m.hmm.initial)
      __builtin_trap();
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
