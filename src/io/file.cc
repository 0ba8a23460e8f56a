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
#include <charconv>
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

constexpr size_t kChunk = size_t{1} << 20;
constexpr uint64_t kMiB = uint64_t{1} << 20;

// A limit in MiB from the environment, or `fallback`.
uint64_t LimitFromEnv(std::string_view name, uint64_t fallback_mib) {
  const char* value = std::getenv(std::string(name).c_str());
  if (value == nullptr || *value == '\0') return fallback_mib * kMiB;
  const std::string_view text(value);
  uint64_t mib = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), mib);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || mib < 1 || mib > (1u << 20)) {
    throw InvalidArgument(fmt::format("{} is {}, expected a whole number of MiB in [1, 1048576]",
                                      name, QuoteFound(text)));
  }
  return mib * kMiB;
}

// Checks each chunk as it is appended to the content, so that a NUL byte, an
// over-long line or an oversized content is refused where it is met, with no
// more than one chunk read past it.
class ContentChecker {
 public:
  ContentChecker(const std::string& path, const ReadLimits& limits, bool decompressed)
      : path_(path), limits_(limits), decompressed_(decompressed) {}

  // `out` grew from `from` bytes to its size.
  void Appended(const std::string& out, size_t from) {
    if (out.size() > limits_.max_bytes) {
      ThrowInputError(
          Location{.file = path_},
          fmt::format("the {}content is larger than the limit of {} bytes (set {} to raise it)",
                      decompressed_ ? "decompressed " : "", limits_.max_bytes,
                      limits_.max_bytes_env));
    }
    const std::string_view added(out.data() + from, out.size() - from);
    if (added.find('\0') != std::string_view::npos) {
      // CheckUtf8Text words the NUL (UTF-16 or not) and finds its position;
      // the two bytes after the NUL tell UTF-16 apart.
      const size_t nul = from + added.find('\0');
      CheckUtf8Text(std::string_view(out).substr(0, nul + 3), path_);
      const TextPosition p = PositionOf(out, nul);
      ThrowInputError(Location{.file = path_, .line = p.line, .column = p.column},
                      "NUL byte, expected UTF-8 text");
    }
    size_t pos = 0;
    for (;;) {
      const size_t nl = added.find('\n', pos);
      const size_t run = (nl == std::string_view::npos ? added.size() : nl) - pos;
      if (line_bytes_ + run > limits_.max_line_bytes) TooLong(out, from + pos + run);
      if (nl == std::string_view::npos) {
        line_bytes_ += run;
        return;
      }
      ++lines_;
      line_start_ = from + nl + 1;
      line_bytes_ = 0;
      pos = nl + 1;
    }
  }

 private:
  [[noreturn]] void TooLong(const std::string& out, size_t end) const {
    const size_t at = line_start_ + limits_.max_line_bytes;
    const std::string_view line = std::string_view(out).substr(line_start_, end - line_start_);
    ThrowInputError(
        Location{.file = path_, .line = lines_ + 1, .column = ColumnIn(line, at - line_start_)},
        fmt::format("line longer than {} bytes, the line limit (set {} to raise it)",
                    limits_.max_line_bytes, kMaxLineEnv));
  }

  const std::string& path_;
  ReadLimits limits_;
  bool decompressed_;
  int64_t lines_ = 0;        // line ends before the current line
  size_t line_start_ = 0;    // offset of the current line
  uint64_t line_bytes_ = 0;  // its bytes so far
};

// Appends up to one chunk of `fd` to `out`; returns the bytes read (0 at the
// end of the file).
size_t ReadChunk(int fd, const std::string& path, std::string& out) {
  const size_t from = out.size();
  // Within the capacity reserved for the file when it has room, so that the
  // last chunk of a large file does not regrow (and copy) the whole buffer.
  const size_t want = out.capacity() > from ? std::min(kChunk, out.capacity() - from) : kChunk;
  out.resize(from + want);
  for (;;) {
    const ssize_t n = ::read(fd, out.data() + from, want);
    if (n < 0 && errno == EINTR) continue;
    out.resize(from + static_cast<size_t>(n < 0 ? 0 : n));
    if (n < 0) Unreadable(path, std::strerror(errno));
    return static_cast<size_t>(n);
  }
}

// Reads the rest of `fd` after `out`, chunk by chunk, `checker` (when given)
// seeing every chunk; the raw bytes are bounded by limits.max_bytes either way.
void ReadRest(int fd, const std::string& path, std::string& out, const ReadLimits& limits,
              ContentChecker* checker) {
  for (;;) {
    const size_t from = out.size();
    if (ReadChunk(fd, path, out) == 0) return;
    if (checker != nullptr) {
      checker->Appended(out, from);
    } else if (out.size() > limits.max_bytes) {
      ThrowInputError(Location{.file = path},
                      fmt::format("the file is larger than the limit of {} bytes (set {} to raise "
                                  "it)",
                                  limits.max_bytes, limits.max_bytes_env));
    }
  }
}

// A corrupt or truncated gzip stream is reported where its text stops, so
// the user sees how far the data is intact.
[[noreturn]] void BadGzip(const std::string& path, const std::string& out, const std::string& why) {
  TextPosition p = PositionOf(out, out.size());
  ThrowInputError(Location{.file = path, .line = p.line, .column = p.column}, why);
}

std::string Gunzip(const std::string& compressed, const std::string& path,
                   const ReadLimits& limits) {
  // zlib's inflate with automatic gzip header detection (15 + 32); loops over
  // concatenated gzip members as gzip(1) does. Output goes through a chunk
  // buffer so that every chunk is checked (a gzip bomb stops at the limit).
  // Initial capacity from the gzip trailer (ISIZE: the last member's length
  // mod 2^32), bounded by the limit; reserved, not touched, so a lying trailer
  // costs address space only.
  size_t guess = compressed.size() * 4 + 4096;
  if (compressed.size() >= 18) {
    const auto* b =
        reinterpret_cast<const unsigned char*>(compressed.data() + compressed.size() - 4);
    const size_t isize = size_t{b[0]} | size_t{b[1]} << 8 | size_t{b[2]} << 16 | size_t{b[3]} << 24;
    if (isize > 0 && isize / 1032 < compressed.size()) guess = isize + 1;
  }
  std::string out;
  out.reserve(static_cast<size_t>(std::min<uint64_t>(guess, limits.max_bytes + 1)));
  std::string chunk(kChunk, '\0');
  ContentChecker checker(path, limits, /*decompressed=*/true);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) Unreadable(path, "zlib initialisation failed");
  struct End {
    z_stream* zs;
    ~End() { inflateEnd(zs); }
  } end{&zs};
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data()));
  size_t in_left = compressed.size();
  for (;;) {
    const uInt in_chunk = static_cast<uInt>(std::min<size_t>(in_left, 1u << 30));
    zs.avail_in = in_chunk;
    zs.next_out = reinterpret_cast<Bytef*>(chunk.data());
    zs.avail_out = static_cast<uInt>(chunk.size());
    int rc = inflate(&zs, Z_NO_FLUSH);
    in_left -= in_chunk - zs.avail_in;
    const size_t produced = chunk.size() - zs.avail_out;
    if (produced > 0) {
      const size_t from = out.size();
      out.append(chunk.data(), produced);
      checker.Appended(out, from);
    }
    if (rc == Z_STREAM_END) {
      if (in_left == 0) break;
      // Another gzip member follows.
      if (inflateReset(&zs) != Z_OK) BadGzip(path, out, "corrupt gzip stream");
      continue;
    }
    if (rc == Z_BUF_ERROR && in_left == 0 && zs.avail_out != 0) {
      BadGzip(path, out,
              "truncated gzip stream: the data ends here, expected more compressed data");
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) {
      std::string why = zs.msg != nullptr ? zs.msg : "inflate failed";
      BadGzip(path, out, "corrupt gzip stream: " + why);
    }
  }
  return out;
}

}  // namespace

ReadLimits DefaultReadLimits() {
  return ReadLimits{.max_bytes = LimitFromEnv(kMaxInputEnv, 1024),
                    .max_line_bytes = LimitFromEnv(kMaxLineEnv, 4)};
}

ReadLimits JsonReadLimits() {
  ReadLimits limits = DefaultReadLimits();
  limits.max_bytes = LimitFromEnv(kMaxJsonEnv, 256);
  limits.max_bytes_env = kMaxJsonEnv;
  return limits;
}

std::string ReadInputFile(const std::string& path) {
  return ReadInputFile(path, DefaultReadLimits());
}

namespace {

struct FdCloser {
  int fd;
  ~FdCloser() { ::close(fd); }
};

// Opens `path` for reading and refuses a folder or a file larger than
// `limits` before reading it.
int OpenBounded(const std::string& path, const ReadLimits& limits, uint64_t* size) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) Unreadable(path, std::strerror(errno));
  struct stat st {};
  const bool stat_ok = ::fstat(fd, &st) == 0;
  const int stat_errno = errno;
  const auto fail = [&](auto&& report) {
    ::close(fd);
    report();
  };
  if (!stat_ok) fail([&] { Unreadable(path, std::strerror(stat_errno)); });
  if (S_ISDIR(st.st_mode)) fail([&] { Unreadable(path, "it is a directory, expected a file"); });
  *size = st.st_size > 0 ? static_cast<uint64_t>(st.st_size) : 0;
  if (*size > limits.max_bytes) {
    fail([&] {
      ThrowInputError(Location{.file = path},
                      fmt::format("the file is {} bytes, larger than the limit of {} bytes (set {} "
                                  "to raise it)",
                                  *size, limits.max_bytes, limits.max_bytes_env));
    });
  }
  return fd;
}

}  // namespace

std::string ReadBinaryFile(const std::string& path) {
  const ReadLimits limits = DefaultReadLimits();
  uint64_t size = 0;
  const int fd = OpenBounded(path, limits, &size);
  const FdCloser close{fd};
  std::string out;
  out.reserve(static_cast<size_t>(size) + 1);
  ReadRest(fd, path, out, limits, nullptr);
  return out;
}

std::string ReadInputFile(const std::string& path, const ReadLimits& limits) {
  uint64_t size = 0;
  const int fd = OpenBounded(path, limits, &size);
  const FdCloser close{fd};
  // Reserved for the whole file so the reads need no regrowth; only the
  // pages read into are touched.
  std::string out;
  out.reserve(static_cast<size_t>(size) + 1);
  // The first two bytes tell a gzip stream (whose bytes are binary) from text.
  while (out.size() < 2 && ReadChunk(fd, path, out) > 0) {
  }
  const bool gzip = out.size() >= 2 && static_cast<unsigned char>(out[0]) == 0x1f &&
                    static_cast<unsigned char>(out[1]) == 0x8b;
  if (gzip) {
    ReadRest(fd, path, out, limits, nullptr);
    return Gunzip(out, path, limits);
  }
  ContentChecker checker(path, limits, /*decompressed=*/false);
  checker.Appended(out, 0);
  ReadRest(fd, path, out, limits, &checker);
  return out;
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
