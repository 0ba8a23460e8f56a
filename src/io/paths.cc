// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/paths.h"

#include <algorithm>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "utf8.h"

namespace apprentice::io {
namespace {

bool IsIdCharacter(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

bool IsIdStart(char c) { return IsIdCharacter(c) && c != '-' && c != '.'; }

// A found value for a message: QuoteFound, or for bytes that are not UTF-8
// their escaped form (QuoteFound would double its backslashes).
std::string Quote(std::string_view found) {
  return IsUtf8(found) ? QuoteFound(found) : "\"" + EscapedName(found) + "\"";
}

}  // namespace

std::string IdProblem(std::string_view id) {
  constexpr std::string_view kExpected =
      "expected an id of letters, digits, '_', '-' and '.' (parts separated by '/', each "
      "starting with a letter, a digit or '_')";
  if (id.empty()) return fmt::format("{}, found \"\"", kExpected);
  if (id.size() > kMaxIdLength) {
    return fmt::format("expected an id of at most {} bytes, found {} bytes ({})", kMaxIdLength,
                       id.size(), Quote(id));
  }
  size_t start = 0;
  for (;;) {
    const size_t end = std::min(id.find('/', start), id.size());
    const std::string_view part = id.substr(start, end - start);
    bool ok = !part.empty() && IsIdStart(part.front());
    for (char c : part) ok = ok && IsIdCharacter(c);
    if (!ok) return fmt::format("{}, found {}", kExpected, Quote(id));
    if (end == id.size()) return "";
    start = end + 1;
  }
}

std::string RelativePathProblem(std::string_view path) {
  constexpr std::string_view kExpected =
      "expected a relative path inside the folder (no leading '/', no \"..\")";
  if (path.empty()) return fmt::format("{}, found \"\"", kExpected);
  if (path.find('\0') != std::string_view::npos)
    return fmt::format("{}, found a NUL byte in {}", kExpected, QuoteFound(path));
  if (path.front() == '/')
    return fmt::format("{}, found the absolute path {}", kExpected, Quote(path));
  size_t start = 0;
  for (;;) {
    const size_t end = std::min(path.find('/', start), path.size());
    if (path.substr(start, end - start) == "..") {
      return fmt::format("{}, found {}", kExpected, Quote(path));
    }
    if (end == path.size()) return "";
    start = end + 1;
  }
}

std::string IdAt(const JsonValue& v) {
  std::string id = v.Name();
  if (std::string p = IdProblem(id); !p.empty()) v.Fail(p);
  return id;
}

std::string RelativePathAt(const JsonValue& v) {
  std::string path = v.Name();
  if (std::string p = RelativePathProblem(path); !p.empty()) v.Fail(p);
  return path;
}

bool IsUtf8(std::string_view text) {
  for (size_t i = 0; i < text.size();) {
    const size_t n = Utf8SequenceLength(text, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::string EscapedName(std::string_view name) {
  std::string out;
  out.reserve(name.size());
  for (size_t i = 0; i < name.size();) {
    const auto c = static_cast<unsigned char>(name[i]);
    const size_t n = Utf8SequenceLength(name, i);
    if (c == '\\') {
      out += "\\\\";
    } else if (n == 0 || c < 0x20 || c == 0x7F) {
      out += fmt::format("\\x{:02X}", c);
    } else {
      out.append(name.substr(i, n));
      i += n;
      continue;
    }
    ++i;
  }
  return out;
}

}  // namespace apprentice::io
