// SPDX-License-Identifier: Apache-2.0
// Fuzzes the catalogue reader (`pbd import --catalogue`, a file a user writes
// by hand): each input either parses or is refused with an apprentice::Error;
// what parses must write back to JSON that parses to the same bytes again.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/catalogue.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const apprentice::pbd::Catalogue c = apprentice::pbd::CatalogueFromJson(text, "c.json");
    const std::string once = apprentice::io::DumpJson(apprentice::pbd::ToJson(c));
    const std::string twice = apprentice::io::DumpJson(
        apprentice::pbd::ToJson(apprentice::pbd::CatalogueFromJson(once, "again.json")));
    if (once != twice) __builtin_trap();
  } catch (const apprentice::Error&) {
  }
  return 0;
}
