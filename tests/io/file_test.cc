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
