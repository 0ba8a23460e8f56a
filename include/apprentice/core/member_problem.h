// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// What a validation of a described type (io/archive.h) reports: the member
/// to blame, the element (row) of it when one is, and the expected-versus-found
/// message. The maths modules return it from their checks; io's JSON reader
/// places it at the member's JSON Pointer, and Validate words it as an
/// InvalidArgument. In core, so that a describing header needs nothing of io.

#include <cstddef>
#include <optional>
#include <string>

namespace apprentice {

struct MemberProblem {
  std::string member;
  std::optional<std::ptrdiff_t> index;
  std::string message;
};

}  // namespace apprentice
