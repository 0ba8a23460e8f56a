// SPDX-License-Identifier: Apache-2.0
// Fuzzes the "primitive-tree" model loader: parse or InputError only; what
// parses must write back to a file that parses to the same bytes again (the
// cross-references are PrimitiveTree::Restore's checks, located by the reader).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/primitive_tree_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = apprentice::io;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const io::PrimitiveTreeModelFile m = io::ParsePrimitiveTreeModel(text, "tree.json");
    const std::string again =
        io::DumpJson(io::PrimitiveTreeModelToJson(m.model, m.header.provenance));
    const io::PrimitiveTreeModelFile round = io::ParsePrimitiveTreeModel(again, "tree.json");
    if (io::DumpJson(io::PrimitiveTreeModelToJson(round.model, round.header.provenance)) != again)
      __builtin_trap();
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
