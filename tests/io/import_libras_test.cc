// SPDX-License-Identifier: Apache-2.0
// Tests of io/import_libras.cc.
#include "apprentice/io/importers.h"

#include <omp.h>

#include <bit>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "import_test_util.h"

namespace apprentice::io {
namespace {

using namespace import_test;

// --- Libras -----------------------------------------------------------------

TEST(ImportersTest, ImportsLibras) {
  Dataset d = ImportLibras(kImport + "/libras/movement_libras_tiny.data");
  EXPECT_EQ(d.name(), "libras");
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].id, "libras_001");
  EXPECT_EQ(d[2].metadata.at("class"), "15");
  EXPECT_EQ(d[2].metadata.at("class_name"), "tremble");
  EXPECT_EQ(d[1].metadata.at("class_name"), "circle");
  const TimeSeries& t = d[1].stream("trajectory");
  ASSERT_EQ(t.num_frames(), 45);
  // make_fixtures.py row 1: x_k = 1 + k/45, y_k = 1 - k/45 (5 decimals).
  EXPECT_DOUBLE_EQ(t.frames()(44, 0), 1.97778);
  EXPECT_DOUBLE_EQ(t.frames()(44, 1), 0.02222);
  EXPECT_EQ(LibrasClassNames().size(), 15u);
}

TEST(ImportersTest, LibrasErrorsAreLocated) {
  std::string row;
  for (int k = 0; k < 90; ++k) row += "0.5,";
  auto parse = [](const std::string& text) {
    return InputErrorOf([&] { ParseLibras(text, "l.data"); });
  };
  EXPECT_THAT(parse(row + "16\r\n"),
              ::testing::HasSubstr("l.data:1:361: expected the class as an integer 1–15, found "
                                   "\"16\""));
  EXPECT_THAT(parse(row + "1\n" + row + "0\n"), ::testing::HasSubstr("l.data:2:361:"));
  EXPECT_THAT(parse(row.substr(4) + "1\n"),
              ::testing::HasSubstr("l.data:1:358: expected 91 fields (x1,y1,…,x45,y45,class), "
                                   "found 90"));
  EXPECT_THAT(parse("x," + row.substr(4) + "1\n"),
              ::testing::HasSubstr("l.data:1:1: expected x1 as a finite number, found \"x\""));
  EXPECT_THAT(parse("0.5,inf," + row.substr(8) + "1\n"),
              ::testing::HasSubstr("l.data:1:5: expected y1 as a finite number"));
  EXPECT_THAT(parse("\n"), ::testing::HasSubstr("expected rows of 91 fields, found none"));
}

}  // namespace
}  // namespace apprentice::io
