// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Shell-style matching of channel names, shared by the feature pipeline's
/// channel selection (features/steps.h) and the imitation module's modalities
/// (imitation/modality.h), which cannot depend on each other.

#include <string_view>

namespace apprentice {

/// Shell-style matching of a whole name: `*` matches any run of characters,
/// `?` one character, everything else itself.
bool MatchGlob(std::string_view pattern, std::string_view name);

}  // namespace apprentice
