// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/glob.h"

#include <cstddef>

namespace apprentice {

bool MatchGlob(std::string_view pattern, std::string_view name) {
  // Iterative wildcard matching with one backtrack point (the last '*'):
  // linear in practice, no recursion.
  size_t p = 0, n = 0, star = std::string_view::npos, resume = 0;
  while (n < name.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == name[n])) {
      ++p;
      ++n;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

}  // namespace apprentice
