// SPDX-License-Identifier: Apache-2.0
#pragma once

// Where the tests find their data. The paths are compiled into one small
// library (test_paths.cc) instead of every test's command line, so that the
// compiler cache hits for the test sources from any clone path.

#include <string>

namespace apprentice::testing {

/// tests/data of the source tree.
std::string TestDataDir();
/// The root of the source tree.
std::string SourceDir();

}  // namespace apprentice::testing
