// SPDX-License-Identifier: Apache-2.0
// Fuzzes the CSV recording reader and the label-file reader: any input must
// either parse or throw apprentice::InputError -- never crash, hang or leak.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/labels_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    apprentice::TimeSeries ts =
        apprentice::io::ParseTimeSeriesCsv(text, "fuzz.csv", {.rate_hz = 30.0});
    (void)ts;
  } catch (const apprentice::InputError&) {
  }
  try {
    apprentice::TimeSeries ts = apprentice::io::ParseTimeSeriesCsv(text, "fuzz.csv");
    (void)ts;
  } catch (const apprentice::InputError&) {
  }
  try {
    auto raw = apprentice::io::ParseLabelCsv(text, "fuzz.labels.csv",
                                             apprentice::io::LabelUnits::kSeconds);
    apprentice::FrameMatrix frames(20, 1);
    frames.setZero();
    auto stream = apprentice::TimeSeries::WithRate(frames, {{"a", ""}}, 10.0);
    apprentice::LabelVocabulary vocab;
    auto segments = apprentice::io::ResolveSegments(
        raw, "fuzz.labels.csv", apprentice::io::LabelUnits::kSeconds, stream, vocab, true);
    (void)segments.ToTrack(stream.num_frames());
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
