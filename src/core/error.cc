// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/error.h"

#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

namespace apprentice {

std::string Location::ToString() const {
  std::string out = file.empty() ? std::string("<input>") : file;
  if (!json_pointer.empty()) {
    out += ':';
    out += json_pointer;
  } else if (line > 0) {
    out += fmt::format(":{}", line);
    if (column > 0) out += fmt::format(":{}", column);
  }
  return out;
}

std::string Diagnostic::ToString() const { return where.ToString() + ": " + message; }

namespace {
std::string Summarise(const std::vector<Diagnostic>& diagnostics) {
  if (diagnostics.empty()) return "invalid input";
  std::string out = diagnostics.front().ToString();
  if (diagnostics.size() > 1) out += fmt::format(" (and {} more)", diagnostics.size() - 1);
  return out;
}
}  // namespace

InputError::InputError(Diagnostic diagnostic)
    : InputError(std::vector<Diagnostic>{std::move(diagnostic)}) {}

InputError::InputError(std::vector<Diagnostic> diagnostics)
    : Error(Summarise(diagnostics)), diagnostics_(std::move(diagnostics)) {
  APPRENTICE_DEMAND(!diagnostics_.empty());
}

void ThrowInputError(Location where, std::string message) {
  throw InputError(Diagnostic{std::move(where), std::move(message)});
}

std::string QuoteFound(std::string_view found) {
  constexpr size_t kMaxCharacters = 40;
  std::string out = "\"";
  size_t characters = 0;
  for (size_t i = 0; i < found.size(); ++i) {
    const auto c = static_cast<unsigned char>(found[i]);
    const bool starts_character = (c & 0xC0) != 0x80;
    if (starts_character && characters++ == kMaxCharacters) {
      out += "...";
      break;
    }
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out += static_cast<char>(c);
    }
  }
  out += '"';
  return out;
}

namespace internal {
void AbortOnFailedDemand(const char* condition, const char* file, int line) {
  // The one place the library writes to stderr: an internal invariant broke
  // and the process is about to abort; there is no caller left to tell.
  std::fprintf(stderr, "apprentice: internal invariant failed: %s (%s:%d)\n", condition, file,
               line);
  std::abort();
}
}  // namespace internal

}  // namespace apprentice
