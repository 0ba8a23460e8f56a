// SPDX-License-Identifier: Apache-2.0
// Fuzzes the result-file reader of `apprentice results select`
// (eval::SelectPerFold): parse or InputError only; whatever is accepted gives
// pooled scores that are fractions, and the input compared with itself
// chooses the first copy in every fold.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/eval/fold_selection.h"
#include "apprentice/io/json.h"

namespace {

bool Fraction(double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const apprentice::io::JsonDocument doc = apprentice::io::ParseJson(text, "result.json");
    const std::vector<apprentice::io::JsonValue> twice = {doc.root(), doc.root()};
    const apprentice::eval::FoldSelection s = apprentice::eval::SelectPerFold(twice);
    const auto& o = s.overall;
    if (!Fraction(o.frame_accuracy) || !Fraction(o.edit_score) || !Fraction(o.f1_10) ||
        !Fraction(o.f1_25) || !Fraction(o.f1_50) || o.correct_frames > o.labelled_frames) {
      __builtin_trap();
    }
    for (const auto& f : s.folds) {
      if (f.chosen != 0) __builtin_trap();
    }
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
