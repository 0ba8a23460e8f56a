// SPDX-License-Identifier: Apache-2.0
// Fuzzes the line protocol of `apprentice assist live` (io/assist_frames.h)
// behind the bounded line reader it is read through (pbd/live_input.h): any
// byte stream, in chunks of any size, must give frames, headers and commands
// or throw apprentice::InputError -- never crash, hang, or hold more than the
// line limit; a refused line leaves the parser usable.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/io/assist_frames.h"
#include "apprentice/pbd/live_input.h"
#include "chunked_lines.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  apprentice::pbd::LiveLineReader lines = apprentice::fuzz::ChunkedLines(data, size);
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
