// SPDX-License-Identifier: Apache-2.0
#pragma once

// Helpers several CLI commands share: choosing a dataset's stream and keeping
// an output folder out of the input.

#include <filesystem>
#include <string>

#include "apprentice/core/dataset.h"

namespace apprentice::cli {

/// The stream to use: `requested`, or the primary (first) stream.
/// @throws InvalidArgument naming the streams there are.
const StreamDefinition& FindStream(const Dataset& dataset, const std::string& requested);

/// True when `inner` is `outer` or lies below it (after resolving both).
bool IsInside(const std::filesystem::path& inner, const std::filesystem::path& outer);

}  // namespace apprentice::cli
