// SPDX-License-Identifier: Apache-2.0
// Tests of core/edit_distance: Levenshtein against a naive recursion (the
// definition) on random short sequences, symmetry, and closed forms.
#include "apprentice/core/edit_distance.h"

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace apprentice {
namespace {

template <class Sequence>
int64_t Naive(const Sequence& a, size_t i, const Sequence& b, size_t j) {
  if (i == 0) return static_cast<int64_t>(j);
  if (j == 0) return static_cast<int64_t>(i);
  if (a[i - 1] == b[j - 1]) return Naive(a, i - 1, b, j - 1);
  return 1 + std::min({Naive(a, i - 1, b, j), Naive(a, i, b, j - 1), Naive(a, i - 1, b, j - 1)});
}

TEST(EditDistance, LabelsEqualTheNaiveRecursion) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<int32_t> a(rng() % 7), b(rng() % 7);
    for (auto& x : a) x = static_cast<int32_t>(rng() % 3);
    for (auto& x : b) x = static_cast<int32_t>(rng() % 3);
    EXPECT_EQ(Levenshtein(a, b), Naive(a, a.size(), b, b.size()));
    EXPECT_EQ(Levenshtein(a, b), Levenshtein(b, a));
  }
}

TEST(EditDistance, StringsEqualTheNaiveRecursion) {
  std::mt19937 rng(6);
  for (int trial = 0; trial < 200; ++trial) {
    std::string a(rng() % 7, 'a'), b(rng() % 7, 'a');
    for (auto& c : a) c = static_cast<char>('a' + rng() % 3);
    for (auto& c : b) c = static_cast<char>('a' + rng() % 3);
    EXPECT_EQ(Levenshtein(a, b), Naive(a, a.size(), b, b.size()));
  }
}

TEST(EditDistance, ClosedForms) {
  EXPECT_EQ(Levenshtein(std::string_view("kitten"), std::string_view("sitting")), 3);
  EXPECT_EQ(Levenshtein(std::string_view(""), std::string_view("abc")), 3);
  EXPECT_EQ(Levenshtein(std::string_view("abc"), std::string_view("abc")), 0);
  const std::vector<int32_t> x = {1, 2, 3, 4};
  EXPECT_EQ(Levenshtein(x, std::vector<int32_t>{}), 4);
}

}  // namespace
}  // namespace apprentice
