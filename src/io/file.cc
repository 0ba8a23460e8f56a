// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/text.h"

namespace apprentice::io {
namespace {

[[noreturn]] void Unreadable(const std::string& path, const std::string& why) {
  ThrowInputError(Location{.file = path}, fmt::format("cannot read the file: {}", why));
}

std::string ReadPlain(int fd, const std::string& path, size_t size_hint) {
  // One byte more than the file, so that the read which sees the end of the
  // file needs no regrowth (doubling a large buffer costs fresh pages and a copy).
  std::string out;
  out.resize(size_hint + 1);
  size_t used = 0;
  for (;;) {
    if (used == out.size()) out.resize(out.size() < 4096 ? 4096 : out.size() * 2);
    ssize_t n = ::read(fd, out.data() + used, out.size() - used);
    if (n < 0) {
      if (errno == EINTR) continue;
      Unreadable(path, std::strerror(errno));
    }
    if (n == 0) break;
    used += static_cast<size_t>(n);
  }
  out.resize(used);
  return out;
}

// A corrupt or truncated gzip stream is reported where its text stops, so
// the user sees how far the data is intact.
[[noreturn]] void BadGzip(const std::string& path, const std::string& out, size_t used,
                          const std::string& why) {
  TextPosition p = PositionOf(std::string_view(out.data(), used), used);
  ThrowInputError(Location{.file = path, .line = p.line, .column = p.column}, why);
}

std::string Gunzip(const std::string& compressed, const std::string& path) {
  // zlib's inflate with automatic gzip header detection (15 + 32); loops over
  // concatenated gzip members as gzip(1) does.
  // Initial size from the gzip trailer (ISIZE: the last member's length mod
  // 2^32), bounded so a corrupt trailer cannot request absurd memory; the loop
  // below still grows the buffer for multi-member or larger streams.
  size_t guess = compressed.size() * 4 + 4096;
  if (compressed.size() >= 18) {
    const auto* b =
        reinterpret_cast<const unsigned char*>(compressed.data() + compressed.size() - 4);
    const size_t isize = size_t{b[0]} | size_t{b[1]} << 8 | size_t{b[2]} << 16 | size_t{b[3]} << 24;
    if (isize > 0 && isize / 1032 < compressed.size()) guess = isize + 1;
  }
  std::string out;
  out.resize(guess);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) Unreadable(path, "zlib initialisation failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data()));
  size_t in_left = compressed.size();
  size_t used = 0;
  for (;;) {
    if (used == out.size()) out.resize(out.size() * 2);
    const uInt in_chunk = static_cast<uInt>(std::min<size_t>(in_left, 1u << 30));
    zs.avail_in = in_chunk;
    const uInt out_chunk = static_cast<uInt>(std::min<size_t>(out.size() - used, 1u << 30));
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + used);
    zs.avail_out = out_chunk;
    int rc = inflate(&zs, Z_NO_FLUSH);
    in_left -= in_chunk - zs.avail_in;
    used += out_chunk - zs.avail_out;
    if (rc == Z_STREAM_END) {
      if (in_left == 0) break;
      // Another gzip member follows.
      if (inflateReset(&zs) != Z_OK) {
        inflateEnd(&zs);
        BadGzip(path, out, used, "corrupt gzip stream");
      }
      continue;
    }
    if (rc == Z_BUF_ERROR && in_left == 0 && zs.avail_out != 0) {
      inflateEnd(&zs);
      BadGzip(path, out, used,
              "truncated gzip stream: the data ends here, expected more compressed data");
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) {
      std::string why = zs.msg != nullptr ? zs.msg : "inflate failed";
      inflateEnd(&zs);
      BadGzip(path, out, used, "corrupt gzip stream: " + why);
    }
  }
  inflateEnd(&zs);
  out.resize(used);
  return out;
}

}  // namespace

std::string ReadInputFile(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) Unreadable(path, std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    int e = errno;
    ::close(fd);
    Unreadable(path, std::strerror(e));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    Unreadable(path, "it is a directory, expected a file");
  }
  std::string bytes;
  try {
    bytes = ReadPlain(fd, path, static_cast<size_t>(st.st_size > 0 ? st.st_size : 0));
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
      static_cast<unsigned char>(bytes[1]) == 0x8b) {
    return Gunzip(bytes, path);
  }
  return bytes;
}

namespace {

constexpr std::string_view kTemporaryInfix = ".tmp.";
constexpr size_t kTemporarySuffixLength = 6;  // mkstemp's XXXXXX.

// The test hook of WriteFileAtomically (file.h): never taken unless the
// variable is set, so the default path only reads the environment.
void PauseBeforeRenameIfAsked() {
  const char* pause = std::getenv("APPRENTICE_TEST_PAUSE_BEFORE_RENAME");
  if (pause == nullptr || std::string_view(pause) != "1") return;
  for (;;) ::pause();
}

// True for `.<name>.tmp.XXXXXX`, the temporaries WriteFileAtomically makes for `name`.
bool IsTemporaryOf(std::string_view entry, std::string_view name) {
  const size_t prefix = 1 + name.size() + kTemporaryInfix.size();
  if (entry.size() != prefix + kTemporarySuffixLength || entry.front() != '.') return false;
  if (entry.substr(1, name.size()) != name) return false;
  if (entry.substr(1 + name.size(), kTemporaryInfix.size()) != kTemporaryInfix) return false;
  const std::string_view suffix = entry.substr(prefix);
  return std::all_of(suffix.begin(), suffix.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; });
}

// Removes the temporaries of `name` in `dir` that a killed writer left. A
// live writer holds an exclusive flock on its temporary from creation until
// after its rename, so a temporary that can be locked belongs to no one; it
// is removed only if the name still refers to the file that was locked.
// Never blocks: the lock is tried, a non-regular entry (a FIFO) is not opened
// for reading data, and O_NOFOLLOW leaves symbolic links alone. Best effort:
// a temporary that cannot be removed stays, as before.
void RemoveStaleTemporaries(const std::string& dir, std::string_view name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string entry = it->path().filename().string();
    if (!IsTemporaryOf(entry, name)) continue;
    const std::string path = it->path().string();
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat locked {};
    struct stat now {};
    if (::fstat(fd, &locked) == 0 && S_ISREG(locked.st_mode) &&
        ::flock(fd, LOCK_EX | LOCK_NB) == 0 && ::lstat(path.c_str(), &now) == 0 &&
        now.st_dev == locked.st_dev && now.st_ino == locked.st_ino) {
      ::unlink(path.c_str());
    }
    ::close(fd);
  }
}

// A new temporary for `path`, locked (RemoveStaleTemporaries). If another
// writer's clean-up removed it between mkstemp and flock, a fresh one is made.
int CreateLockedTemporary(const std::string& path, const std::string& dir, std::string& tmpl) {
  const std::string name = std::filesystem::path(path).filename().string();
  for (int attempt = 0;; ++attempt) {
    tmpl = (std::filesystem::path(dir) / ("." + name + std::string(kTemporaryInfix) + "XXXXXX"))
               .string();
    const int fd = ::mkstemp(tmpl.data());
    if (fd < 0) {
      throw IoError(fmt::format("{}: cannot create a temporary file in {}: {}", path, dir,
                                std::strerror(errno)));
    }
    struct stat st {};
    if (::flock(fd, LOCK_EX) != 0) {
      // A file system without locks: the clean-up cannot lock either, so it
      // removes nothing there and this temporary is safe unlocked.
      if (errno == ENOLCK || errno == EOPNOTSUPP || errno == EINVAL) return fd;
    } else if (::fstat(fd, &st) == 0 && st.st_nlink > 0) {
      return fd;
    }
    const int e = errno;
    ::close(fd);
    if (attempt == 8) {
      throw IoError(fmt::format("{}: cannot lock a temporary file in {}: {}", path, dir,
                                e != 0 ? std::strerror(e) : "removed by another writer"));
    }
  }
}

}  // namespace

void WriteFileAtomically(const std::string& path, std::string_view content) {
  namespace fs = std::filesystem;
  fs::path target(path);
  std::string dir = target.parent_path().string();
  if (dir.empty()) dir = ".";
  RemoveStaleTemporaries(dir, target.filename().string());
  std::string tmpl;
  const int fd = CreateLockedTemporary(path, dir, tmpl);
  auto fail = [&](const char* step) {
    int e = errno;
    ::unlink(tmpl.c_str());
    ::close(fd);
    throw IoError(fmt::format("{}: {} failed: {}", path, step, std::strerror(e)));
  };
  size_t done = 0;
  while (done < content.size()) {
    ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write");
    }
    done += static_cast<size_t>(n);
  }
  // mkstemp creates 0600; model and report files are ordinary user files.
  if (::fchmod(fd, 0644) != 0) fail("chmod");
  if (::fsync(fd) != 0) fail("fsync");
  PauseBeforeRenameIfAsked();
  // The temporary stays open (and locked) until after the rename, so that no
  // other writer's clean-up takes it for a stale one.
  if (::rename(tmpl.c_str(), path.c_str()) != 0) fail("rename");
  // The data is on disk (fsync above): a close error can lose nothing now.
  ::close(fd);
  int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);  // Best effort: some filesystems refuse fsync on folders.
    ::close(dfd);
  }
}

void WritePlainFile(const std::string& path, std::string_view content) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    throw IoError(fmt::format("{}: cannot create the file: {}", path, std::strerror(errno)));
  }
  const bool written =
      std::fwrite(content.data(), 1, content.size(), f) == content.size() && std::fflush(f) == 0;
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    const int err = written ? errno : write_errno;
    std::remove(path.c_str());
    throw IoError(fmt::format("{}: cannot write the file: {}", path, std::strerror(err)));
  }
}

}  // namespace apprentice::io
