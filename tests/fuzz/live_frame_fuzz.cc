// SPDX-License-Identifier: Apache-2.0
// Fuzzes the line reader and frame parser of `apprentice pbd live`
// (pbd/live_input.h): any byte stream, delivered in chunks of any size, must
// give lines and frames or throw apprentice::InputError -- never crash, hang,
// or buffer more than the line limit.

#include <cstddef>
#include <cstdint>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/pbd/live_input.h"
#include "chunked_lines.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  apprentice::pbd::LiveLineReader lines = apprentice::fuzz::ChunkedLines(data, size);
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
