// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The one Levenshtein distance of the library (unit costs for an insertion,
/// a deletion and a substitution): the segmental edit score (eval), the
/// nearest action path of a new action (recognition) and the closest names
/// of an unknown symbol (pbd) all use it.

#include <cstdint>
#include <span>
#include <string_view>

namespace apprentice {

/// Levenshtein distance between two label sequences (two rows of the
/// dynamic-programming table, as MS-TCN eval.py `levenstein`).
int64_t Levenshtein(std::span<const int32_t> a, std::span<const int32_t> b);

/// Levenshtein distance between two byte strings.
int64_t Levenshtein(std::string_view a, std::string_view b);

}  // namespace apprentice
