// SPDX-License-Identifier: Apache-2.0
#include "context.h"

namespace apprentice::cli {

void AddPrimitivesCommands(CLI::App& /*app*/, Context& /*context*/) {}

}  // namespace apprentice::cli
