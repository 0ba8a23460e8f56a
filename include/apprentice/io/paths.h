// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The path policy of every reader (docs/formats.md section 1.3): an id that
/// becomes a file name and a path that an input names are checked lexically,
/// so that nothing a dataset, an information system, a model or a
/// configuration names leads outside its folder. Symbolic links inside the
/// folder are followed (a recording may live on another drive).

#include <cstddef>
#include <string>
#include <string_view>

#include "apprentice/io/json.h"

namespace apprentice::io {

/// The longest id accepted, in bytes: room for the suffixes the writers add
/// (`.states.labels.csv`, `.demo_long.events.csv`) within a file name.
inline constexpr size_t kMaxIdLength = 128;

/// "" when `id` is a valid id, otherwise why not ("expected ..., found ...").
/// An id is one or more components separated by '/' (dataset init names a
/// recording in a sub-folder `bottle/s1_1`); each component is ASCII letters,
/// digits, '_', '-' and '.', and starts with a letter, a digit or '_' (so no
/// "..", no hidden file, no option-like name); at most kMaxIdLength bytes.
std::string IdProblem(std::string_view id);

/// "" when `path` is a path that stays inside the folder it is relative to,
/// otherwise why not: it must be non-empty, relative (no leading '/'), with
/// no ".." component and no NUL byte.
std::string RelativePathProblem(std::string_view path);

/// The string at `v` (JsonValue::Name) checked by IdProblem.
/// @throws InputError at v's JSON Pointer.
std::string IdAt(const JsonValue& v);

/// The string at `v` (JsonValue::Name) checked by RelativePathProblem.
/// @throws InputError at v's JSON Pointer.
std::string RelativePathAt(const JsonValue& v);

/// True when `text` is valid UTF-8 (no overlong forms, no surrogates).
bool IsUtf8(std::string_view text);

/// `name` as a message shows it: every byte that is not part of a valid UTF-8
/// character, and every control byte, is written `\xHH` (`caf\xE9.csv`), a
/// backslash is doubled; the result is always UTF-8.
std::string EscapedName(std::string_view name);

}  // namespace apprentice::io
