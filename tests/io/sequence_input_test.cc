// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/sequence_input.h"
#include "test_util.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "test_paths.h"

namespace apprentice::io {
namespace {

namespace fs = std::filesystem;

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;

// A fresh folder under the test's temporary directory.
fs::path Folder(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("apprentice_sequence_input_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void Write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(SequenceInputTest, ReadsOneCsvFile) {
  const fs::path dir = Folder("one");
  Write(dir / "walk.csv", "time,a,b\n0,1,2\n0.1,3,4\n0.2,5,nan\n");
  const SequenceInput in = LoadSequenceInput((dir / "walk.csv").string(), "");
  EXPECT_FALSE(in.folder);
  EXPECT_FALSE(in.dataset.has_value());
  ASSERT_EQ(in.views.size(), 1u);
  EXPECT_EQ(in.ids, std::vector<std::string>{"walk"});
  EXPECT_EQ(in.files, std::vector<std::string>{(dir / "walk.csv").string()});
  EXPECT_EQ(in.columns, 2);
  EXPECT_EQ(in.frames, 3);
  EXPECT_EQ(in.views[0](2, 0), 5.0);
  EXPECT_TRUE(std::isnan(in.views[0](2, 1)));
  EXPECT_EQ(in.described, "the columns of " + (dir / "walk.csv").string());
}

TEST(SequenceInputTest, ReadsACsvFolderInNameOrderWithoutLabelFiles) {
  const fs::path dir = Folder("folder");
  Write(dir / "b.csv", "x\n1\n2\n");
  Write(dir / "a.csv", "x\n3\n");
  Write(dir / "a.labels.csv", "start,end,label\n0,1,s\n");
  Write(dir / "notes.txt", "not data\n");
  const SequenceInput in = LoadSequenceInput(dir.string(), "");
  EXPECT_TRUE(in.folder);
  EXPECT_EQ(in.ids, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(in.frames, 3);
  EXPECT_EQ(in.views[0](0, 0), 3.0);
  EXPECT_EQ(in.described, "the columns of the CSV files in " + dir.string());
}

TEST(SequenceInputTest, ReadsADatasetStream) {
  const std::string dir = apprentice::testing::SourceDir() + "/examples/workbench";
  const SequenceInput in = LoadSequenceInput(dir, "");
  ASSERT_TRUE(in.dataset.has_value());
  EXPECT_EQ(in.views.size(), in.dataset->size());
  EXPECT_EQ(in.columns, 17);
  EXPECT_EQ(in.ids.front(), "s1_1");
  EXPECT_EQ(in.files.front(), (fs::path(dir) / "s1_1.csv").string());
  EXPECT_EQ(in.described, "the channels of stream glove");
  EXPECT_EQ(LoadSequenceInput(dir, "glove").frames, in.frames);
  EXPECT_EQ(InvalidArgumentMessage([&] { LoadSequenceInput(dir, "imu"); }),
            "--stream imu: no such stream, expected one of: glove");
}

TEST(SequenceInputTest, RefusesBadInputNamingTheFile) {
  const fs::path dir = Folder("bad");
  EXPECT_EQ(MessageOf<InputError>([&] { LoadSequenceInput(dir.string(), ""); }),
            dir.string() +
                ": no CSV files (*.csv, *.csv.gz) and no dataset.json, expected one of "
                "them");
  Write(dir / "a.csv", "x,y\n1,2\n");
  Write(dir / "b.csv", "x\n1\n");
  EXPECT_EQ(MessageOf<InputError>([&] { LoadSequenceInput(dir.string(), ""); }),
            (dir / "b.csv").string() + ":1:1: 1 value columns, expected 2 (as in " +
                (dir / "a.csv").string() + ")");
  EXPECT_EQ(InvalidArgumentMessage([&] { LoadSequenceInput((dir / "a.csv").string(), "glove"); }),
            "--stream glove: " + (dir / "a.csv").string() +
                " is not a dataset folder, expected --stream only with a dataset.json");
}

TEST(SequenceInputTest, SymbolsAreWholeNumbersOrMissing) {
  const fs::path dir = Folder("symbols");
  Write(dir / "s.csv", "time,c0,c1\n0,0,2\n1,3,nan\n");
  const SequenceInput in = LoadSequenceInput((dir / "s.csv").string(), "");
  const std::vector<models::SymbolMatrix> m = SymbolMatrices(in);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0](0, 1), 2);
  EXPECT_EQ(m[0](1, 0), 3);
  EXPECT_EQ(m[0](1, 1), -1);
  EXPECT_EQ(MessageOf<InputError>([&] { SymbolSequences(in); }),
            (dir / "s.csv").string() + ":1: 2 value columns, expected 1 (one symbol per frame)");

  Write(dir / "t.csv", "x\n1\nnan\n2.5\n");
  const SequenceInput bad = LoadSequenceInput((dir / "t.csv").string(), "");
  EXPECT_EQ(MessageOf<InputError>([&] { SymbolSequences(bad); }),
            (dir / "t.csv").string() +
                ":4: value 2.5 in value column 1, expected a symbol: a whole number >= 0 (empty "
                "or nan = missing)");
  Write(dir / "u.csv", "x\n1\nnan\n");
  const std::vector<std::vector<int32_t>> s =
      SymbolSequences(LoadSequenceInput((dir / "u.csv").string(), ""));
  EXPECT_EQ(s, (std::vector<std::vector<int32_t>>{{1, -1}}));
}

}  // namespace
}  // namespace apprentice::io
