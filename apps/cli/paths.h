// SPDX-License-Identifier: Apache-2.0
#pragma once

// Helpers several CLI commands share: choosing a dataset's stream and keeping
// an output folder out of the input.

#include <filesystem>
#include <string>

#include "apprentice/core/dataset.h"
#include "apprentice/io/sequence_input.h"

namespace apprentice::cli {

using io::FindStream;

/// True when `inner` is `outer` or lies below it (after resolving both).
bool IsInside(const std::filesystem::path& inner, const std::filesystem::path& outer);

}  // namespace apprentice::cli
