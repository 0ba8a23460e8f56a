// SPDX-License-Identifier: Apache-2.0
// Fuzzes the readers of the configuration files a user writes by hand: the
// pipeline specification, the fitted pipeline object and the primitive
// (thresholds) configuration. Each input either parses or is refused with an
// apprentice::Error; what parses must write back to JSON that parses to the
// same bytes again.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/features/pipeline.h"
#include "apprentice/io/json.h"
#include "apprentice/primitives/calibration.h"

namespace {

void PipelineSpec(std::string_view text) {
  const apprentice::io::JsonDocument doc = apprentice::io::ParseJson(text, "pipeline.json");
  (void)apprentice::features::Pipeline::FromSpec(doc.root());
}

void FittedPipeline(std::string_view text) {
  const apprentice::io::JsonDocument doc = apprentice::io::ParseJson(text, "fitted.json");
  const apprentice::features::Pipeline p = apprentice::features::PipelineFromJson(doc.root());
  const std::string once = apprentice::io::DumpJson(apprentice::features::PipelineToJson(p));
  const apprentice::io::JsonDocument again = apprentice::io::ParseJson(once, "again.json");
  const std::string twice = apprentice::io::DumpJson(
      apprentice::features::PipelineToJson(apprentice::features::PipelineFromJson(again.root())));
  if (once != twice) __builtin_trap();
}

void PrimitiveConfig(std::string_view text) {
  const auto config = apprentice::primitives::ParseConfig(text, "config.json");
  const std::string once = apprentice::io::DumpJson(apprentice::primitives::ConfigToJson(config));
  const std::string twice = apprentice::io::DumpJson(apprentice::primitives::ConfigToJson(
      apprentice::primitives::ParseConfig(once, "again.json")));
  if (once != twice) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  // The first byte picks the reader, the rest is the file.
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 3) {
      case 0:
        PipelineSpec(text);
        break;
      case 1:
        FittedPipeline(text);
        break;
      default:
        PrimitiveConfig(text);
        break;
    }
  } catch (const apprentice::Error&) {
  }
  return 0;
}
