// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The dashboard's files, embedded in the binary at build time so that the
/// server needs no files and no network at run time. src/serve/CMakeLists.txt
/// embeds every file that dashboard/assets.txt lists (one "URL-PATH FILE"
/// per line, FILE relative to the repository's root; docs/serve.md section 6).

#include <span>
#include <string_view>

namespace apprentice::serve {

struct Asset {
  std::string_view path;     ///< URL path, "/index.html"
  std::string_view content;  ///< the file's bytes
  std::string_view mime;     ///< Content-Type, from the file's extension
};

/// Every embedded file, in assets.txt order.
std::span<const Asset> Assets();
/// The asset served at `path`, or nullptr.
const Asset* FindAsset(std::string_view path);

}  // namespace apprentice::serve
