// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/file.h"

#include <zlib.h>

#include "test_util.h"

namespace apprentice::io {
namespace {

std::string Gzip(const std::string& text) {
  uLongf size = compressBound(static_cast<uLong>(text.size())) + 32;
  std::string out(size, '\0');
  z_stream zs{};
  deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  zs.avail_in = static_cast<uInt>(text.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

TEST(FileTest, ReadsPlainGzipAndConcatenatedMembers) {
  testing::TempDir dir;
  dir.Write("plain.txt", "hello\n");
  EXPECT_EQ(ReadInputFile(dir / "plain.txt"), "hello\n");
  std::string big(3'000'000, 'x');  // Larger than the first output guess (4x input).
  dir.Write("big.gz", Gzip(big));
  EXPECT_EQ(ReadInputFile(dir / "big.gz"), big);
  dir.Write("two.gz", Gzip("first,") + Gzip("second"));  // gzip(1) reads both members.
  EXPECT_EQ(ReadInputFile(dir / "two.gz"), "first,second");
  dir.Write("empty.txt", "");
  EXPECT_EQ(ReadInputFile(dir / "empty.txt"), "");
}

TEST(FileTest, UnreadableAndCorruptInputs) {
  testing::TempDir dir;
  APPRENTICE_EXPECT_THROW_WITH(ReadInputFile(dir / "none.csv"), InputError,
                               "none.csv: cannot read the file: No such file or directory");
  APPRENTICE_EXPECT_THROW_WITH(ReadInputFile(dir.path().string()), InputError, "it is a directory");
  std::string gz = Gzip("a,b\n1,2\n3,4\n");
  dir.Write("cut.gz", gz.substr(0, gz.size() - 6));
  APPRENTICE_EXPECT_THROW_WITH(ReadInputFile(dir / "cut.gz"), InputError, "truncated gzip stream");
  std::string bad = gz;
  bad[12] = static_cast<char>(bad[12] ^ 0x55);
  dir.Write("bad.gz", bad);
  APPRENTICE_EXPECT_THROW_WITH(ReadInputFile(dir / "bad.gz"), InputError, "gzip stream");
}

TEST(FileTest, NulBytesAreRefusedWhereMet) {
  testing::TempDir dir;
  dir.Write("nul.csv", std::string("a,b\n1,\0\n", 8));
  APPRENTICE_EXPECT_THROW_WITH(ReadInputFile(dir / "nul.csv"), InputError,
                               "nul.csv:2:3: NUL byte, expected UTF-8 text");
  // As CheckUtf8Text words it for UTF-16 text without a byte-order mark.
  dir.Write("utf16.csv", std::string("a\0,\0b\0", 6));
  APPRENTICE_EXPECT_THROW_WITH(ReadInputFile(dir / "utf16.csv"), InputError,
                               "utf16.csv:1:2: NUL byte (the file looks like UTF-16 text)");
  // Inside a gzip stream too, past the first output chunk.
  dir.Write("nul.gz", Gzip(std::string(3'000'000, 'x') + std::string(1, '\0')));
  APPRENTICE_EXPECT_THROW_WITH(ReadInputFile(dir / "nul.gz"), InputError,
                               "nul.gz:1:3000001: NUL byte");
}

TEST(FileTest, LinesAndSizesAreLimited) {
  testing::TempDir dir;
  const ReadLimits limits{.max_bytes = 1000, .max_line_bytes = 10};
  dir.Write("ok.csv", "0123456789\r\n0123456789\n");
  EXPECT_EQ(ReadInputFile(dir / "ok.csv", {.max_bytes = 1000, .max_line_bytes = 11}),
            "0123456789\r\n0123456789\n");
  dir.Write("long.csv", "ab\ncd\n0123456789x\n");
  APPRENTICE_EXPECT_THROW_WITH(
      ReadInputFile(dir / "long.csv", limits), InputError,
      "long.csv:3:11: line longer than 10 bytes, the line limit (set APPRENTICE_MAX_LINE_MIB to "
      "raise it)");
  dir.Write("long.gz", Gzip("\n\n" + std::string(5'000'000, 'y')));
  APPRENTICE_EXPECT_THROW_WITH(
      ReadInputFile(dir / "long.gz", {.max_bytes = 1 << 30, .max_line_bytes = 1 << 20}), InputError,
      "long.gz:3:1048577: line longer than 1048576 bytes");
  dir.Write("big.csv", std::string(1001, '\n'));
  APPRENTICE_EXPECT_THROW_WITH(
      ReadInputFile(dir / "big.csv", limits), InputError,
      "big.csv: the file is 1001 bytes, larger than the limit of 1000 bytes (set "
      "APPRENTICE_MAX_INPUT_MIB to raise it)");
  dir.Write("bomb.gz", Gzip(std::string(3'000'000, '\n')));
  APPRENTICE_EXPECT_THROW_WITH(
      ReadInputFile(dir / "bomb.gz", {.max_bytes = 1 << 20, .max_line_bytes = 10}), InputError,
      "bomb.gz: the decompressed content is larger than the limit of 1048576 bytes");
  EXPECT_EQ(ReadInputFile(dir / "big.csv", JsonReadLimits()).size(), 1001U);
}

TEST(FileTest, BinaryFilesAreReadRawWithinTheSizeLimit) {
  testing::TempDir dir;
  const std::string bytes("\x1f\x8b\0\xff\n", 5);  // gzip magic, NUL, invalid UTF-8
  dir.Write("cache.bin", bytes);
  EXPECT_EQ(ReadBinaryFile(dir / "cache.bin"), bytes);
  ::setenv("APPRENTICE_MAX_INPUT_MIB", "1", 1);
  dir.Write("big.bin", std::string((1 << 20) + 1, 'x'));
  APPRENTICE_EXPECT_THROW_WITH(ReadBinaryFile(dir / "big.bin"), InputError,
                               "the file is 1048577 bytes, larger than the limit of 1048576 bytes");
  ::unsetenv("APPRENTICE_MAX_INPUT_MIB");
  APPRENTICE_EXPECT_THROW_WITH(ReadBinaryFile(dir / "none.bin"), InputError, "cannot read");
}

TEST(FileTest, LimitsComeFromTheEnvironment) {
  const ReadLimits defaults = DefaultReadLimits();
  EXPECT_EQ(defaults.max_bytes, uint64_t{1} << 30);
  EXPECT_EQ(defaults.max_line_bytes, uint64_t{4} << 20);
  EXPECT_EQ(JsonReadLimits().max_bytes, uint64_t{256} << 20);
  EXPECT_EQ(JsonReadLimits().max_bytes_env, kMaxJsonEnv);
  ::setenv("APPRENTICE_MAX_LINE_MIB", "16", 1);
  EXPECT_EQ(DefaultReadLimits().max_line_bytes, uint64_t{16} << 20);
  for (const char* bad : {"0", "-1", "1.5", "x", "2000000"}) {
    ::setenv("APPRENTICE_MAX_LINE_MIB", bad, 1);
    APPRENTICE_EXPECT_THROW_WITH(DefaultReadLimits(), InvalidArgument,
                                 "APPRENTICE_MAX_LINE_MIB is");
  }
  ::unsetenv("APPRENTICE_MAX_LINE_MIB");
}

TEST(FileTest, AtomicWriteReplacesWholeFileAndLeavesNoTemporary) {
  testing::TempDir dir;
  const std::string path = dir / "model.json";
  WriteFileAtomically(path, "old contents\n");
  WriteFileAtomically(path, "new\n");
  EXPECT_EQ(ReadInputFile(path), "new\n");
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1u);
  APPRENTICE_EXPECT_THROW_WITH(WriteFileAtomically(dir / "missing/sub/x.json", "x"), IoError,
                               "cannot create a temporary file");
  EXPECT_FALSE(std::filesystem::exists(dir / "missing"));
}

}  // namespace
}  // namespace apprentice::io
