// SPDX-License-Identifier: Apache-2.0
#include "paths.h"

#include <algorithm>
#include <iterator>
#include <system_error>

namespace apprentice::cli {

namespace fs = std::filesystem;

bool IsInside(const fs::path& inner, const fs::path& outer) {
  std::error_code ec;
  const auto a = fs::weakly_canonical(inner, ec);
  const auto b = fs::weakly_canonical(outer, ec);
  auto [end_b, end_a] = std::mismatch(b.begin(), b.end(), a.begin(), a.end());
  if (end_b == b.end()) return true;
  // A trailing "" element (path ends in '/') of the outer path does not count.
  return std::next(end_b) == b.end() && end_b->empty();
}

}  // namespace apprentice::cli
