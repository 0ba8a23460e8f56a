// SPDX-License-Identifier: Apache-2.0
// Fuzzes the importers' text parsers (.ts, Libras, JIGSAWS kinematics in both
// formats, transcriptions, meta files): any input must either parse or throw
// apprentice::InputError -- never crash, hang or leak.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/io/importers.h"

namespace {

template <typename F>
void Try(F&& f) {
  try {
    f();
  } catch (const apprentice::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = apprentice::io;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Try([&] { (void)io::ParseTs(text, "fuzz.ts"); });
  Try([&] { (void)io::ParseLibras(text, "fuzz.data"); });
  Try([&] { (void)io::ParseJigsawsTranscription(text, "fuzz.txt", 50); });
  Try([&] { (void)io::ParseJigsawsMeta(text, "meta.txt"); });
  Try([&] {
    (void)io::ParseJigsawsKinematics(text, "fuzz.txt", io::JigsawsKinematicsFormat::kWhitespace);
  });
  Try([&] {
    (void)io::ParseJigsawsKinematics(text, "fuzz.csv", io::JigsawsKinematicsFormat::kCsv);
  });
  return 0;
}
