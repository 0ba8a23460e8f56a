// SPDX-License-Identifier: Apache-2.0
// The path policy (docs/formats.md section 1.3): ids and relative paths,
// dataset init's unusable entries, and the atomic writer's stale temporaries
// (section 8).
#include "apprentice/io/paths.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "test_util.h"

namespace apprentice::io {
namespace {

namespace fs = std::filesystem;

TEST(PathsTest, IdsAreLettersDigitsAndSeparatedParts) {
  for (const char* id :
       {"s1_1", "Knot_Tying_B001", "libras_001", "a-b.c", "bottle/s1_1", "_x", "9"})
    EXPECT_EQ(IdProblem(id), "") << id;
  for (const char* id : {"", "..", "../escape", "/abs", "a/../b", "a//b", "a/", ".hidden", "-opt",
                         "my rec", "a\\b", "caf\xc3\xa9", "x/.y"})
    EXPECT_THAT(IdProblem(id), ::testing::HasSubstr("expected an id")) << id;
  EXPECT_EQ(IdProblem(std::string(kMaxIdLength, 'a')), "");
  EXPECT_THAT(IdProblem(std::string(kMaxIdLength + 1, 'a')),
              ::testing::HasSubstr("at most 128 bytes, found 129 bytes"));
  // A name that is not UTF-8 is shown escaped, never as raw bytes.
  EXPECT_THAT(IdProblem("caf\xe9"), ::testing::HasSubstr("found \"caf\\xE9\""));
}

TEST(PathsTest, RelativePathsStayInsideTheirFolder) {
  for (const char* p : {"s1_1.csv", "sub/s1_1.csv.gz", "./x.csv", "a..b.csv", "my rec.csv"})
    EXPECT_EQ(RelativePathProblem(p), "") << p;
  EXPECT_THAT(RelativePathProblem("/etc/shadow"), ::testing::HasSubstr("found the absolute path"));
  for (const char* p : {"..", "../x.csv", "a/../../x.csv", "a/.."})
    EXPECT_THAT(RelativePathProblem(p), ::testing::HasSubstr("no \"..\"")) << p;
  EXPECT_THAT(RelativePathProblem(""), ::testing::HasSubstr("found \"\""));
  EXPECT_THAT(RelativePathProblem(std::string("x.csv\0.txt", 10)),
              ::testing::HasSubstr("found a NUL byte"));
}

TEST(PathsTest, Utf8AndEscapedNames) {
  EXPECT_TRUE(IsUtf8("caf\xc3\xa9.csv"));
  EXPECT_FALSE(IsUtf8("caf\xe9.csv"));
  EXPECT_FALSE(IsUtf8("\xc0\xaf"));          // Overlong '/'.
  EXPECT_FALSE(IsUtf8("\xed\xa0\x80"));      // A surrogate.
  EXPECT_FALSE(IsUtf8("\xf4\x90\x80\x80"));  // Above U+10FFFF.
  EXPECT_EQ(EscapedName("caf\xe9.csv"), "caf\\xE9.csv");
  EXPECT_EQ(EscapedName("caf\xc3\xa9.csv"), "caf\xc3\xa9.csv");
  EXPECT_EQ(EscapedName("a\\b\n"), "a\\\\b\\x0A");
}

TEST(PathsTest, TheIndexRefusesIdsAndPathsThatLeaveTheFolder) {
  auto error_of = [](const std::string& demo, const std::string& level = "op") {
    const std::string text =
        R"({"format": "apprentice-dataset", "version": 1, "streams": [{"name": "g", "channels": ["a"]}], "levels": {")" +
        level + R"(": ["x"]}, "demonstrations": [)" + demo + "]}";
    try {
      ParseDatasetIndex(text, "dataset.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of(R"({"id": "d1", "streams": {"g": "d1.csv"}, "labels": {"op": "d1.l.csv"}})"),
            "no error");
  EXPECT_THAT(error_of(R"({"id": "../escape", "streams": {"g": "d1.csv"}})"),
              ::testing::StartsWith("dataset.json:/demonstrations/0/id: expected an id"));
  EXPECT_THAT(error_of(R"({"id": "d1", "streams": {"g": "../../etc/shadow"}})"),
              ::testing::StartsWith("dataset.json:/demonstrations/0/streams/g: expected a "
                                    "relative path inside the folder"));
  EXPECT_THAT(error_of(R"({"id": "d1", "streams": {"g": {"file": "/etc/shadow"}}})"),
              ::testing::StartsWith("dataset.json:/demonstrations/0/streams/g/file: expected"));
  EXPECT_THAT(
      error_of(
          R"({"id": "d1", "streams": {"g": "d1.csv"}, "labels": {"op": {"file": "../l.csv"}}})"),
      ::testing::StartsWith("dataset.json:/demonstrations/0/labels/op/file: expected"));
  EXPECT_THAT(error_of(R"({"id": "d1", "streams": {"g": "d1.csv"}})", "a/../b"),
              ::testing::StartsWith("dataset.json:/levels/a~1..~1b: level name: expected an id"));
}

TEST(PathsTest, SaveDatasetRefusesNamesThatWouldLeaveTheFolder) {
  testing::TempDir dir;
  Dataset in = LoadDataset(apprentice::testing::SourceDir() + "/examples/workbench");
  std::vector<Demonstration> demos(in.demonstrations().begin(), in.demonstrations().end());
  demos[0].id = "../escape";
  const Dataset bad(in.name(), in.streams(), in.vocabularies(), std::move(demos));
  APPRENTICE_EXPECT_THROW_WITH(SaveDataset(bad, dir / "out"), InvalidArgument,
                               "SaveDataset: demonstration id: expected an id");
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
  EXPECT_FALSE(fs::exists(dir.path() / "escape.glove.csv"));
}

TEST(PathsTest, InitNamesLinksFifosAndNamesItCannotUse) {
  testing::TempDir dir;
  dir.Write("a.csv", "time,x\n0,1\n");
  dir.Write("notes/README", "not read\n");
  fs::create_symlink("loop.csv", dir.path() / "loop.csv");
  fs::create_symlink("nowhere.csv", dir.path() / "b.labels.csv");
  ASSERT_EQ(::mkfifo((dir / "c.csv").c_str(), 0600), 0);
  dir.Write("caf\xe9.csv", "time,x\n0,1\n");
  fs::create_symlink("nowhere", dir.path() / "notes/dangling");  // Not a CSV name: not read.
  try {
    InitDataset(dir.path().string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    ASSERT_EQ(e.diagnostics().size(), 4u) << e.what();
    EXPECT_EQ(e.diagnostics()[0].where.file, dir / "b.labels.csv");
    EXPECT_THAT(e.diagnostics()[0].message,
                ::testing::HasSubstr("a dangling symbolic link to \"nowhere.csv\""));
    EXPECT_EQ(e.diagnostics()[1].where.file, dir / "c.csv");
    EXPECT_THAT(e.diagnostics()[1].message, ::testing::HasSubstr("a FIFO (named pipe)"));
    EXPECT_EQ(e.diagnostics()[2].where.file, dir / "caf\\xE9.csv");
    EXPECT_THAT(e.diagnostics()[2].message, ::testing::HasSubstr("the file name is not UTF-8"));
    EXPECT_EQ(e.diagnostics()[3].where.file, dir / "loop.csv");
    EXPECT_THAT(e.diagnostics()[3].message, ::testing::HasSubstr("that loops"));
  }
  APPRENTICE_EXPECT_THROW_WITH(InitDataset(dir.path().string(), {.stream = "../s"}),
                               InvalidArgument, "--stream: expected an id");
}

// Temporaries as a killed writer leaves them (docs/formats.md section 8).
TEST(PathsTest, AtomicWriteRemovesStaleTemporariesButNotLiveOnes) {
  testing::TempDir dir;
  // A stale one, another pattern, another target's, and a live writer's.
  for (const char* name : {".m.json.tmp.Stale1", ".m.json.tmp.toolong", ".other.json.tmp.Stale2",
                           ".m.json.tmp.Live01"})
    dir.Write(name, "half written");
  // A live writer holds an flock on its temporary (another open file
  // description conflicts even within one process).
  const int live = ::open((dir / ".m.json.tmp.Live01").c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(live, 0);
  ASSERT_EQ(::flock(live, LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(::mkfifo((dir / ".m.json.tmp.Fifo01").c_str(), 0600), 0);  // Never blocks the writer.
  WriteFileAtomically(dir / "m.json", "new\n");
  ::close(live);
  EXPECT_EQ(ReadInputFile(dir / "m.json"), "new\n");
  EXPECT_FALSE(fs::exists(dir.path() / ".m.json.tmp.Stale1"));
  EXPECT_TRUE(fs::exists(dir.path() / ".m.json.tmp.Live01"));
  EXPECT_TRUE(fs::exists(dir.path() / ".m.json.tmp.toolong"));
  EXPECT_TRUE(fs::exists(dir.path() / ".other.json.tmp.Stale2"));
  EXPECT_TRUE(fs::exists(dir.path() / ".m.json.tmp.Fifo01"));
  // Its writer gone (the lock released), the next write removes it too.
  WriteFileAtomically(dir / "m.json", "newer\n");
  EXPECT_FALSE(fs::exists(dir.path() / ".m.json.tmp.Live01"));
  EXPECT_EQ(ReadInputFile(dir / "m.json"), "newer\n");
}

}  // namespace
}  // namespace apprentice::io
