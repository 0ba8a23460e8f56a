// SPDX-License-Identifier: Apache-2.0
// Fuzzes the dataset index parser (dataset.json): parse or InputError only.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    apprentice::io::DatasetIndex index = apprentice::io::ParseDatasetIndex(text, "dataset.json");
    // What parses must write back and parse to the same index.
    std::string again = apprentice::io::DumpJson(apprentice::io::DatasetIndexToJson(index));
    apprentice::io::DatasetIndex round = apprentice::io::ParseDatasetIndex(again, "dataset.json");
    if (round.demonstrations.size() != index.demonstrations.size()) __builtin_trap();
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
