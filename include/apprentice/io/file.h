// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Whole-file reading (plain or gzip, transparently) and atomic writing.

#include <string>
#include <string_view>

namespace apprentice::io {

/// The bytes of `path`; gzip-compressed files (recognised by their magic
/// bytes, whatever the extension) are decompressed through zlib.
/// @throws InputError naming the file when it cannot be opened or read, or
///   when its gzip stream is corrupt or truncated.
std::string ReadInputFile(const std::string& path);

/// Writes `content` to `path` atomically: a temporary file in the same
/// folder, fsync, rename over `path`, fsync of the folder. A crash leaves
/// either the old file or the new one, never a truncated one.
/// @throws IoError when any step fails (the temporary file is removed).
void WriteFileAtomically(const std::string& path, std::string_view content);

/// Writes `content` to `path` plainly (no temporary file, no fsync): for the
/// files of a FolderTransaction, which becomes visible only by its final
/// rename after one syncfs, so per-file atomic writes would buy nothing and
/// cost two fsyncs per file.
/// @throws IoError when the file cannot be created or written (a partly
///   written file is removed).
void WritePlainFile(const std::string& path, std::string_view content);

}  // namespace apprentice::io
