// SPDX-License-Identifier: Apache-2.0
#pragma once

// The fuzz input as a stream of lines for the live line protocols' targets:
// the first byte picks the chunk size the source delivers (1..256) so that
// lines split across reads are exercised; a small line limit (4 KiB) lets the
// fuzzer reach the over-long-line path with small inputs.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "apprentice/pbd/live_input.h"

namespace apprentice::fuzz {

// `data` must outlive the reader; size >= 1.
inline pbd::LiveLineReader ChunkedLines(const uint8_t* data, size_t size) {
  const size_t chunk = size_t{data[0]} + 1;
  return pbd::LiveLineReader(
      [chunk, text = reinterpret_cast<const char*>(data + 1), left = size - 1](
          char* out, size_t capacity) mutable {
        const size_t n = std::min({chunk, capacity, left});
        std::memcpy(out, text, n);
        text += n;
        left -= n;
        return n;
      },
      "fuzz", 4096);
}

}  // namespace apprentice::fuzz
