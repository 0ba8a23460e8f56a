// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/edit_distance.h"

#include <algorithm>
#include <vector>

namespace apprentice {
namespace {

template <class Sequence>
int64_t Distance(const Sequence& a, const Sequence& b) {
  std::vector<int64_t> previous(b.size() + 1), current(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) previous[j] = static_cast<int64_t>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = static_cast<int64_t>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      current[j] = a[i - 1] == b[j - 1]
                       ? previous[j - 1]
                       : 1 + std::min({previous[j], current[j - 1], previous[j - 1]});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

}  // namespace

int64_t Levenshtein(std::span<const int32_t> a, std::span<const int32_t> b) {
  return Distance(a, b);
}

int64_t Levenshtein(std::string_view a, std::string_view b) { return Distance(a, b); }

}  // namespace apprentice
