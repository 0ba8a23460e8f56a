// SPDX-License-Identifier: Apache-2.0
#pragma once

// What the importer tests share (import_jigsaws_test.cc, import_ts_test.cc,
// import_libras_test.cc): the fixture folders, the message of an InputError,
// and a seeded generator for the property tests.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "apprentice/core/error.h"
#include "test_paths.h"
#include "test_util.h"

namespace apprentice::io::import_test {

namespace fs = std::filesystem;
using testing::MessageOf;
using testing::TempDir;

// tests/data/import (make_fixtures.py) and the real archives, when present.
inline const std::string kImport = apprentice::testing::TestDataDir() + "/import";
inline const std::string kShared = apprentice::testing::SourceDir() + "/../shared/data";

inline std::string InputErrorOf(const std::function<void()>& f) { return MessageOf<InputError>(f); }

// SplitMix64 (Steele, Lea & Flood 2014): a seeded generator whose output is the
// same with every standard library.
inline uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace apprentice::io::import_test
