// SPDX-License-Identifier: Apache-2.0
// Fuzzes the line protocol of `apprentice assist live` (io/assist_frames.h)
// behind the bounded line reader it is read through (pbd/live_input.h): any
// byte stream, in chunks of any size, must give frames, headers and commands
// or throw apprentice::InputError -- never crash, hang, or hold more than the
// line limit; a refused line leaves the parser usable.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/io/assist_frames.h"
#include "apprentice/pbd/live_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The first byte picks the chunk size the source delivers (1..256); a small
  // line limit (4 KiB) reaches the over-long-line path with small inputs.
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
  // Three channels keep frames and headers within reach of short inputs.
  apprentice::io::AssistFrameParser parser({"x", "y", "fz"}, "fuzz");
  double last = -INFINITY;
  try {
    while (auto line = lines.Next()) {
      try {
        const apprentice::io::AssistLine l = parser.Parse(*line, lines.number());
        if (l.kind == apprentice::io::AssistLineKind::kFrame) {
          // The parser's promises: finite values, increasing time.
          if (l.values.size() != 3 || !std::isfinite(l.time) || !(l.time > last)) std::abort();
          for (const double v : l.values) {
            if (!std::isfinite(v)) std::abort();
          }
          last = l.time;
        }
        if (l.kind == apprentice::io::AssistLineKind::kCommand &&
            l.command.text.size() > apprentice::io::kMaxAssistLabelBytes) {
          std::abort();
        }
      } catch (const apprentice::InputError&) {
      }
    }
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
