// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Whole-file reading (plain or gzip, transparently) and atomic writing.

#include <cstdint>
#include <string>
#include <string_view>

namespace apprentice::io {

/// The environment variables that raise the reader limits (docs/formats.md,
/// "Reader limits"), each a whole number of MiB.
inline constexpr std::string_view kMaxInputEnv = "APPRENTICE_MAX_INPUT_MIB";
inline constexpr std::string_view kMaxLineEnv = "APPRENTICE_MAX_LINE_MIB";
inline constexpr std::string_view kMaxJsonEnv = "APPRENTICE_MAX_JSON_MIB";

/// What ReadInputFile accepts. A hostile file (a 2 GB sparse file, a gzip
/// bomb, one endless line) is refused after at most these many bytes, so a
/// reader's memory stays bounded.
struct ReadLimits {
  /// Largest content in bytes, after gzip decompression; a plain file larger
  /// than this is refused before it is read.
  uint64_t max_bytes = 0;
  /// Longest line in bytes, its line end not counted.
  uint64_t max_line_bytes = 0;
  /// The variable that raises max_bytes, for the message.
  std::string_view max_bytes_env = kMaxInputEnv;
};

/// The limits of every data file: APPRENTICE_MAX_INPUT_MIB (default 1024,
/// i.e. 1 GiB) and APPRENTICE_MAX_LINE_MIB (default 4).
/// @throws InvalidArgument when a variable is set to anything but a whole
///   number of MiB from 1 to 2^20.
ReadLimits DefaultReadLimits();

/// The limits of a JSON document: max_bytes from APPRENTICE_MAX_JSON_MIB
/// (default 256), lines as DefaultReadLimits.
ReadLimits JsonReadLimits();

/// The bytes of `path`, read in chunks of 1 MiB; gzip-compressed files
/// (recognised by their magic bytes, whatever the extension) are
/// decompressed through zlib, chunk by chunk.
/// @throws InputError naming the file when it cannot be opened or read, when
///   its gzip stream is corrupt or truncated, or when the content passes a
///   limit: larger than limits.max_bytes (before reading a plain file), a NUL
///   byte (at its line:column, as CheckUtf8Text words it), a line longer than
///   limits.max_line_bytes (at the line and the column where it passes).
std::string ReadInputFile(const std::string& path, const ReadLimits& limits);
/// ReadInputFile with DefaultReadLimits().
std::string ReadInputFile(const std::string& path);

/// The raw bytes of a binary file (a cache, never decompressed nor checked as
/// text), at most DefaultReadLimits().max_bytes of them.
/// @throws InputError naming the file when it cannot be read or is larger.
std::string ReadBinaryFile(const std::string& path);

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
