// SPDX-License-Identifier: Apache-2.0
#pragma once

// Shared test helpers: expect an apprentice error with a message, temp folders.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/core/time_series.h"
#include "test_paths.h"

namespace apprentice::testing {

/// Runs `statement`, expecting an exception of type E whose what() contains `text`.
#define APPRENTICE_EXPECT_THROW_WITH(statement, E, text)                  \
  do {                                                                    \
    try {                                                                 \
      statement;                                                          \
      ADD_FAILURE() << "expected " #E " containing \"" << (text) << "\""; \
    } catch (const E& e) {                                                \
      EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr(text));     \
    }                                                                     \
  } while (0)

/// The message of the exception of type E that `f` throws; a test failure
/// (and "") when it throws nothing or something else.
template <typename E, typename F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected another exception type, got: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected an exception, nothing was thrown";
  return "";
}

/// MessageOf<InvalidArgument>.
template <typename F>
std::string InvalidArgumentMessage(F&& f) {
  return MessageOf<InvalidArgument>(std::forward<F>(f));
}

/// A fresh folder under the test temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("apprentice_test_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  void Write(const std::string& name, const std::string& content) const {
    std::filesystem::create_directories((path_ / name).parent_path());
    std::ofstream(path_ / name, std::ios::binary) << content;
  }

 private:
  std::filesystem::path path_;
};

/// A reference fixture tests/data/reference/<area>/<name> written by a script
/// of tests/reference/: a header row, then one row of numbers per frame
/// ("nan" = NaN). A missing file or a ragged table is a test failure.
inline FrameMatrix ReadReferenceFixture(const std::string& area, const std::string& name) {
  const std::string path = apprentice::testing::TestDataDir() + "/reference/" + area + "/" + name;
  std::ifstream in(path);
  if (!in) {
    ADD_FAILURE() << "cannot open fixture " << path;
    return FrameMatrix();
  }
  std::string line;
  std::getline(in, line);  // header
  const auto columns = static_cast<Eigen::Index>(std::count(line.begin(), line.end(), ',') + 1);
  std::vector<double> values;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) values.push_back(std::strtod(field.c_str(), nullptr));
  }
  const auto rows = static_cast<Eigen::Index>(values.size()) / columns;
  EXPECT_EQ(rows * columns, static_cast<Eigen::Index>(values.size())) << path;
  FrameMatrix m(rows, columns);
  for (Eigen::Index i = 0; i < rows * columns; ++i) m.data()[i] = values[static_cast<size_t>(i)];
  return m;
}

}  // namespace apprentice::testing
