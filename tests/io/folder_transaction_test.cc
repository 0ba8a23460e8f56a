// SPDX-License-Identifier: Apache-2.0
// Tests of io/folder_transaction: what each step leaves on disk (nothing but
// DIR.partial before Commit, DIR after it), the leftover of a killed run
// removed, a foreign DIR.partial refused, the three ExistingFolder policies,
// and a transaction destroyed without Commit leaving nothing.
#include "apprentice/io/folder_transaction.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "test_util.h"

namespace apprentice::io {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(FolderTransactionTest, NothingIsVisibleBeforeCommit) {
  TempDir tmp;
  const std::string dir = tmp / "out";
  FolderTransaction t = FolderTransaction::Begin(dir + "/");
  EXPECT_EQ(t.target(), dir);
  EXPECT_EQ(t.path(), dir + ".partial");
  EXPECT_TRUE(fs::is_regular_file(fs::path(t.path()) / kPartialMarker));
  WritePlainFile(t.PathOf("a.txt"), "alpha");
  fs::create_directories(t.PathOf("sub"));
  WriteFileAtomically(t.PathOf("sub/b.txt"), "beta");
  EXPECT_FALSE(fs::exists(dir));
  t.Commit();
  EXPECT_FALSE(fs::exists(dir + ".partial"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / kPartialMarker));
  EXPECT_EQ(Slurp(dir + "/a.txt"), "alpha");
  EXPECT_EQ(Slurp(dir + "/sub/b.txt"), "beta");
}

TEST(FolderTransactionTest, WithoutCommitNothingStays) {
  TempDir tmp;
  const std::string dir = tmp / "out";
  {
    FolderTransaction t = FolderTransaction::Begin(dir);
    WritePlainFile(t.PathOf("a.txt"), "alpha");
    FolderTransaction moved(std::move(t));  // the moved-from one must not clean up twice
    EXPECT_TRUE(fs::exists(moved.PathOf("a.txt")));
  }
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_FALSE(fs::exists(dir + ".partial"));
}

TEST(FolderTransactionTest, ALeftoverOfAKilledRunIsRemovedAForeignOneRefused) {
  TempDir tmp;
  // A killed run leaves DIR.partial with its marker and some files.
  tmp.Write("out.partial/.apprentice-partial", "");
  tmp.Write("out.partial/stale.txt", "old");
  FolderTransaction t = FolderTransaction::Begin(tmp / "out");
  EXPECT_FALSE(fs::exists(t.PathOf("stale.txt")));
  t.Commit();
  EXPECT_TRUE(fs::is_directory(tmp / "out"));
  EXPECT_FALSE(fs::exists(tmp / "out/stale.txt"));
  // A DIR.partial without the marker is someone else's: never removed.
  tmp.Write("other.partial/mine.txt", "keep");
  EXPECT_THAT(testing::InvalidArgumentMessage(
                  [&] { FolderTransaction::Begin(tmp / "other", {.writer = "import"}); }),
              ::testing::HasSubstr("is not the leftover of an interrupted import"));
  EXPECT_EQ(Slurp(tmp / "other.partial/mine.txt"), "keep");
}

TEST(FolderTransactionTest, ExistingFolderPolicies) {
  TempDir tmp;
  tmp.Write("out/old.txt", "old");
  // kRefuse: a non-empty folder is refused before anything is written.
  EXPECT_THAT(testing::InvalidArgumentMessage([&] { FolderTransaction::Begin(tmp / "out"); }),
              ::testing::HasSubstr("exists and is not an empty folder"));
  EXPECT_FALSE(fs::exists(tmp / "out.partial"));
  // kMerge: the new files join the old ones, replacing those of the same name.
  {
    FolderTransaction t =
        FolderTransaction::Begin(tmp / "out", {.existing = ExistingFolder::kMerge});
    WritePlainFile(t.PathOf("new.txt"), "new");
    fs::create_directories(t.PathOf("sub"));
    WritePlainFile(t.PathOf("sub/deep.txt"), "deep");
    t.Commit();
  }
  EXPECT_EQ(Slurp(tmp / "out/old.txt"), "old");
  EXPECT_EQ(Slurp(tmp / "out/new.txt"), "new");
  EXPECT_EQ(Slurp(tmp / "out/sub/deep.txt"), "deep");
  EXPECT_FALSE(fs::exists(tmp / "out/.apprentice-partial"));
  EXPECT_FALSE(fs::exists(tmp / "out.partial"));
  // kReplace: the old folder goes as a whole.
  {
    FolderTransaction t =
        FolderTransaction::Begin(tmp / "out", {.existing = ExistingFolder::kReplace});
    WritePlainFile(t.PathOf("only.txt"), "only");
    t.Commit();
  }
  EXPECT_FALSE(fs::exists(tmp / "out/old.txt"));
  EXPECT_EQ(Slurp(tmp / "out/only.txt"), "only");
  EXPECT_FALSE(fs::exists(tmp / "out.replaced"));
  // An empty existing folder is fine under kRefuse.
  fs::create_directories(tmp / "empty");
  FolderTransaction t = FolderTransaction::Begin(tmp / "empty");
  WritePlainFile(t.PathOf("x.txt"), "x");
  t.Commit();
  EXPECT_EQ(Slurp(tmp / "empty/x.txt"), "x");
}

TEST(FolderTransactionTest, AFolderThatAppearsMeanwhileIsNotReplaced) {
  TempDir tmp;
  FolderTransaction t = FolderTransaction::Begin(tmp / "out", {.content = "dataset"});
  WritePlainFile(t.PathOf("a.txt"), "a");
  tmp.Write("out/theirs.txt", "theirs");
  EXPECT_THAT(testing::MessageOf<IoError>([&] { t.Commit(); }),
              ::testing::HasSubstr("appeared while the dataset was written"));
  EXPECT_EQ(Slurp(tmp / "out/theirs.txt"), "theirs");
  EXPECT_FALSE(fs::exists(tmp / "out/a.txt"));
}

TEST(FolderTransactionTest, AnEmptyPathIsRefused) {
  EXPECT_THAT(testing::InvalidArgumentMessage([] { FolderTransaction::Begin(""); }),
              ::testing::HasSubstr("expected an output folder"));
}

}  // namespace
}  // namespace apprentice::io
