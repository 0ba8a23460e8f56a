// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The one way the library and the CLI write an output folder: everything goes
/// into a sibling `DIR.partial/` (marked by an empty `.apprentice-partial`
/// file), which is flushed and renamed to `DIR` only when complete. A killed
/// run leaves no `DIR`, only a marked `DIR.partial/` that the next run removes
/// (docs/formats.md section 8.1).

#include <string>
#include <string_view>

namespace apprentice::io {

/// Name of the marker file inside a `DIR.partial/` folder.
inline constexpr std::string_view kPartialMarker = ".apprentice-partial";

/// What FolderTransaction::Begin does with an existing non-empty `DIR`.
enum class ExistingFolder {
  kRefuse,   ///< InvalidArgument (a new or empty folder is expected).
  kReplace,  ///< The old folder is moved aside at Commit and deleted.
  kMerge,    ///< The new files are renamed into it one by one at Commit.
};

/// Options of FolderTransaction::Begin.
struct FolderTransactionOptions {
  ExistingFolder existing = ExistingFolder::kRefuse;
  /// Names the writer in the message for a foreign `DIR.partial` ("an
  /// interrupted import").
  std::string_view writer = "run";
  /// Names the content in the message for a `DIR` that appears meanwhile
  /// ("the dataset was written").
  std::string_view content = "dataset";
};

/// A folder written all at once: Begin, write files under path(), Commit.
/// Destroyed without Commit, it removes `DIR.partial/` (best effort).
class FolderTransaction {
 public:
  /// Checks `dir` and prepares `DIR.partial/` with its marker. A `DIR.partial`
  /// that has the marker (the leftover of a killed run) is removed first.
  /// Trailing slashes of `dir` are ignored.
  /// @throws InvalidArgument for an empty `dir`, for an existing `dir` that
  ///   is not an empty folder under ExistingFolder::kRefuse, or for a
  ///   `DIR.partial` without the marker (never removed).
  /// @throws IoError when the folder cannot be prepared.
  static FolderTransaction Begin(const std::string& dir,
                                 const FolderTransactionOptions& options = {});

  FolderTransaction(FolderTransaction&& other) noexcept;
  FolderTransaction& operator=(FolderTransaction&&) = delete;
  FolderTransaction(const FolderTransaction&) = delete;
  FolderTransaction& operator=(const FolderTransaction&) = delete;
  ~FolderTransaction();

  /// The folder to write into (`DIR.partial`).
  const std::string& path() const { return partial_; }
  /// The final folder (`DIR`).
  const std::string& target() const { return root_; }
  /// `name` (a relative path) inside path().
  std::string PathOf(std::string_view name) const;

  /// Flushes every file (syncfs), removes the marker and renames `DIR.partial`
  /// to `DIR` (or moves the files into `DIR`, ExistingFolder::kMerge), then
  /// fsyncs the parent folder. Test hook: with the environment variable
  /// APPRENTICE_TEST_PAUSE_BEFORE_COMMIT set to 1 the process stops here
  /// (after every file is written, before the rename) until it is killed, so
  /// that the CLI tests can SIGKILL a writer mid-write without timing.
  /// @throws IoError when `DIR` appeared meanwhile and is not empty (under
  ///   kRefuse) or a rename fails; `DIR.partial` is then removed.
  void Commit();

 private:
  FolderTransaction() = default;
  std::string root_;
  std::string partial_;
  FolderTransactionOptions options_;
  bool active_ = false;
};

/// True when `path` does not exist or is an empty folder.
bool IsEmptyFolderOrAbsent(const std::string& path);

}  // namespace apprentice::io
