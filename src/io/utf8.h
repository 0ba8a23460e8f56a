// SPDX-License-Identifier: Apache-2.0
#pragma once

// Private to the io module: the one UTF-8 decoder step of its readers
// (text.cc's CheckUtf8Text) and of the path policy's escaped names (paths.cc).

#include <cstddef>
#include <string_view>

namespace apprentice::io {

/// Length of the valid UTF-8 sequence at s[i], or 0 if invalid (RFC 3629:
/// no overlongs, no surrogates, nothing above U+10FFFF).
size_t Utf8SequenceLength(std::string_view s, size_t i);

}  // namespace apprentice::io
