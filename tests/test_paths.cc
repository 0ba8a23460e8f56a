// SPDX-License-Identifier: Apache-2.0
#include "test_paths.h"

namespace apprentice::testing {

std::string TestDataDir() { return APPRENTICE_TEST_DATA; }
std::string SourceDir() { return APPRENTICE_SOURCE_DIR; }

}  // namespace apprentice::testing
