// SPDX-License-Identifier: Apache-2.0
// Fuzzes the readers of the pbd information system (seed 003 section 3.2.1): the
// primitive files (`<variable>.csv`), hand.csv, truth.json, recording.json,
// process folder names, object.json and workbench.json. Each input either
// parses or is refused with an apprentice::Error; what parses must write
// back to text that parses to the same value (and, for JSON, the same bytes).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/information_system.h"

namespace {

namespace pbd = apprentice::pbd;

// A failed round trip is a bug, not an input error: crash so the fuzzer
// keeps the input.
template <class F>
void MustNotThrow(F&& f) {
  try {
    f();
  } catch (const apprentice::Error&) {
    __builtin_trap();
  }
}

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i] || std::signbit(a[i]) != std::signbit(b[i])) return false;
  }
  return true;
}

void PrimitiveFile(uint8_t selector, std::string_view text) {
  static const std::vector<apprentice::LabelVocabulary> vocabularies = [] {
    std::vector<apprentice::LabelVocabulary> v;
    for (const auto& name : pbd::RecordingVariables()) {
      v.push_back(pbd::PrimitiveFileVocabulary(name, {}));
    }
    return v;
  }();
  const auto& vocabulary = vocabularies[selector % vocabularies.size()];
  const pbd::SymbolSequence s = pbd::ParsePrimitiveFile(text, "f.csv", vocabulary);
  MustNotThrow([&] {
    const pbd::SymbolSequence again =
        pbd::ParsePrimitiveFile(pbd::FormatPrimitiveFile(s, vocabulary), "again.csv", vocabulary);
    if (again.symbols != s.symbols || !SameBits(again.times, s.times)) __builtin_trap();
  });
}

void HandFile(std::string_view text) {
  const pbd::HandTrack h = pbd::ParseHandFile(text, "hand.csv");
  MustNotThrow([&] {
    const pbd::HandTrack again =
        pbd::ParseHandFile(pbd::FormatHandFile(h.times, h.positions), "again.csv");
    if (!SameBits(again.times, h.times) || again.positions != h.positions) __builtin_trap();
  });
}

void TruthFile(std::string_view text) {
  const auto truth = pbd::ParseTruthFile(text, "truth.json");
  MustNotThrow([&] {
    const std::string once = pbd::FormatTruthFile(truth);
    if (pbd::ParseTruthFile(once, "again.json") != truth) __builtin_trap();
    if (pbd::FormatTruthFile(pbd::ParseTruthFile(once, "again.json")) != once) __builtin_trap();
  });
}

void RecordingFile(std::string_view text) {
  const pbd::RecordingInfo info = pbd::ParseRecordingInfo(text, "recording.json");
  MustNotThrow([&] {
    const std::string once = pbd::FormatRecordingInfo(info);
    if (pbd::ParseRecordingInfo(once, "again.json") != info) __builtin_trap();
  });
}

void FolderName(std::string_view text) {
  const auto steps = pbd::ParseProcessFolderName(text);
  MustNotThrow([&] {
    // The suffix is not part of the steps: with or without one, the steps
    // read back unchanged.
    if (pbd::ParseProcessFolderName(pbd::ProcessFolderName(steps, "")) != steps) __builtin_trap();
    if (pbd::ParseProcessFolderName(pbd::ProcessFolderName(steps, "s1-0_0")) != steps)
      __builtin_trap();
  });
}

void ObjectJson(std::string_view text) {
  const pbd::ObjectSpec object = pbd::ObjectFromJson(text, "object.json");
  MustNotThrow([&] {
    const std::string once = apprentice::io::DumpJson(pbd::ToJson(object));
    const std::string twice =
        apprentice::io::DumpJson(pbd::ToJson(pbd::ObjectFromJson(once, "again.json")));
    if (once != twice) __builtin_trap();
  });
}

void WorkbenchJson(std::string_view text) {
  const pbd::Workbench workbench = pbd::WorkbenchFromJson(text, "workbench.json");
  MustNotThrow([&] {
    const std::string once = apprentice::io::DumpJson(pbd::ToJson(workbench));
    const std::string twice =
        apprentice::io::DumpJson(pbd::ToJson(pbd::WorkbenchFromJson(once, "again.json")));
    if (once != twice) __builtin_trap();
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  // The first byte picks the reader, the second the primitive variable (for
  // primitive files), the rest is the file.
  const std::string_view text(reinterpret_cast<const char*>(data) + 2, size - 2);
  try {
    switch (data[0] % 7) {
      case 0:
        PrimitiveFile(data[1], text);
        break;
      case 1:
        HandFile(text);
        break;
      case 2:
        FolderName(text);
        break;
      case 3:
        ObjectJson(text);
        break;
      case 4:
        WorkbenchJson(text);
        break;
      case 5:
        TruthFile(text);
        break;
      default:
        RecordingFile(text);
        break;
    }
  } catch (const apprentice::Error&) {
  }
  return 0;
}
