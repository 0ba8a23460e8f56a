// SPDX-License-Identifier: Apache-2.0
// Fuzzes the line reader and frame parser of `apprentice pbd live`
// (pbd/live_input.h): any byte stream, delivered in chunks of any size, must
// give lines and frames or throw apprentice::InputError -- never crash, hang,
// or buffer more than the line limit.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/pbd/live_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The first byte picks the chunk size the source delivers (1..256) so that
  // lines split across reads are exercised; a small line limit (4 KiB) lets
  // the fuzzer reach the over-long-line path with small inputs.
  if (size == 0) return 0;
  const size_t chunk = size_t{data[0]} + 1;
  const char* text = reinterpret_cast<const char*>(data + 1);
  size_t left = size - 1;
  apprentice::pbd::LiveLineReader lines(
      [&](char* out, size_t capacity) {
        const size_t n = std::min({chunk, capacity, left});
        std::memcpy(out, text, n);
        text += n;
        left -= n;
        return n;
      },
      "fuzz", 4096);
  try {
    while (auto line = lines.Next()) {
      try {
        const apprentice::primitives::RawFrame frame =
            apprentice::pbd::ParseLiveFrame(*line, "fuzz", lines.number());
        (void)frame;
      } catch (const apprentice::InputError&) {
      }
    }
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
