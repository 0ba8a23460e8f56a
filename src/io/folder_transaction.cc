// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/folder_transaction.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"

namespace apprentice::io {
namespace fs = std::filesystem;

namespace {

std::string WithoutTrailingSlashes(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  return path;
}

bool Exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(path, ec));
}

// syncfs: every file of the new tree reaches the disk before the rename that
// makes the tree visible (a rename may otherwise land first); fsync: the
// rename itself. Best effort: a failure leaves durability to the kernel, not
// correctness.
void SyncFolder(const std::string& dir, bool whole_file_system) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)(whole_file_system ? ::syncfs(fd) : ::fsync(fd));
  ::close(fd);
}

std::string ParentOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

// The test hook of Commit (folder_transaction.h): never taken unless the
// variable is set, so the default path only reads the environment.
void PauseIfAsked() {
  const char* pause = std::getenv("APPRENTICE_TEST_PAUSE_BEFORE_COMMIT");
  if (pause == nullptr || std::string_view(pause) != "1") return;
  for (;;) ::pause();
}

// Renames every file under `from` to the same relative path under `to`
// (ExistingFolder::kMerge): each file is replaced atomically.
void MoveFilesInto(const std::string& from, const std::string& to) {
  std::error_code ec;
  std::vector<fs::path> files;
  for (fs::recursive_directory_iterator it(from, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (!it->is_directory(type_ec)) files.push_back(it->path());
  }
  if (ec) throw IoError(fmt::format("{}: cannot list the folder: {}", from, ec.message()));
  for (const fs::path& file : files) {
    const fs::path target = fs::path(to) / fs::relative(file, from);
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      throw IoError(
          fmt::format("cannot create folder {}: {}", target.parent_path().string(), ec.message()));
    }
    fs::rename(file, target, ec);
    if (ec) {
      throw IoError(fmt::format("{}: cannot rename {} to it: {}", target.string(), file.string(),
                                ec.message()));
    }
  }
  SyncFolder(to, false);
}

}  // namespace

bool IsEmptyFolderOrAbsent(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return true;
  return fs::is_directory(path, ec) && fs::is_empty(path, ec);
}

FolderTransaction FolderTransaction::Begin(const std::string& dir,
                                           const FolderTransactionOptions& options) {
  if (dir.empty()) throw InvalidArgument("expected an output folder, found \"\"");
  FolderTransaction t;
  t.root_ = WithoutTrailingSlashes(dir);
  t.partial_ = t.root_ + ".partial";
  t.options_ = options;
  if (options.existing == ExistingFolder::kRefuse && !IsEmptyFolderOrAbsent(t.root_)) {
    throw InvalidArgument(fmt::format(
        "{}: exists and is not an empty folder, expected a new or empty folder", t.root_));
  }
  std::error_code ec;
  if (options.existing == ExistingFolder::kMerge && Exists(t.root_) &&
      !fs::is_directory(t.root_, ec)) {
    throw IoError(fmt::format("cannot create folder {}: it exists and is not a folder", t.root_));
  }
  if (Exists(t.partial_)) {
    if (!fs::is_regular_file(fs::path(t.partial_) / kPartialMarker, ec)) {
      throw InvalidArgument(fmt::format(
          "{}: exists and is not the leftover of an interrupted {} (it has no {} file), "
          "expected no such path; move it away",
          t.partial_, options.writer, kPartialMarker));
    }
    fs::remove_all(t.partial_, ec);
    if (ec) {
      throw IoError(
          fmt::format("{}: cannot remove the leftover folder: {}", t.partial_, ec.message()));
    }
  }
  fs::create_directories(t.partial_, ec);
  if (ec) throw IoError(fmt::format("{}: cannot create the folder: {}", t.partial_, ec.message()));
  t.active_ = true;  // from here the destructor removes the partial tree
  WritePlainFile(t.PathOf(kPartialMarker), "");
  return t;
}

FolderTransaction::FolderTransaction(FolderTransaction&& other) noexcept
    : root_(std::move(other.root_)),
      partial_(std::move(other.partial_)),
      options_(other.options_),
      active_(other.active_) {
  other.active_ = false;
}

FolderTransaction::~FolderTransaction() {
  if (!active_) return;
  std::error_code ec;
  fs::remove_all(partial_, ec);  // best effort: a destructor cannot report
}

std::string FolderTransaction::PathOf(std::string_view name) const {
  return (fs::path(partial_) / fs::path(std::string(name))).string();
}

void FolderTransaction::Commit() {
  APPRENTICE_DEMAND(active_);
  PauseIfAsked();
  // Data first, then the rename: after a crash DIR is either absent or
  // complete (a rename may reach the disk before the data it names).
  SyncFolder(partial_, true);
  std::error_code ec;
  const bool occupied = !IsEmptyFolderOrAbsent(root_);
  if (occupied && options_.existing == ExistingFolder::kRefuse) {
    throw IoError(fmt::format(
        "{}: appeared while the {} was written and is not empty; the new {} is not moved there",
        root_, options_.content, options_.content));
  }
  fs::remove(PathOf(kPartialMarker), ec);
  if (occupied && options_.existing == ExistingFolder::kMerge) {
    MoveFilesInto(partial_, root_);
    fs::remove_all(partial_, ec);
  } else if (occupied && options_.existing == ExistingFolder::kReplace) {
    // Move the old folder aside first so that DIR is never a mix of both.
    const std::string old = root_ + ".replaced";
    fs::remove_all(old, ec);
    fs::rename(root_, old, ec);
    if (ec) throw IoError(fmt::format("{}: cannot move it to {}: {}", root_, old, ec.message()));
    fs::rename(partial_, root_, ec);
    if (ec) {
      std::error_code ignored;
      fs::rename(old, root_, ignored);
      throw IoError(fmt::format("{}: cannot rename {} to it: {}", root_, partial_, ec.message()));
    }
    fs::remove_all(old, ec);
  } else {
    // rename(2) replaces an empty folder.
    fs::rename(partial_, root_, ec);
    if (ec) {
      throw IoError(fmt::format("{}: cannot rename {} to it: {}", root_, partial_, ec.message()));
    }
  }
  active_ = false;
  SyncFolder(ParentOf(root_), false);
}

}  // namespace apprentice::io
