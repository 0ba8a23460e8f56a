// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The apprentice error family. Invalid user input (a bad file, a bad option
/// value) throws a subclass of apprentice::Error whose message names what was
/// expected and what was found; broken internal invariants abort through
/// APPRENTICE_DEMAND. Library code never returns `bool` for failure and never
/// prints.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace apprentice {

/// Base of every exception apprentice throws on purpose. Catch this to handle
/// all of them; the CLI maps it to exit code 1 (runtime failure).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// A caller passed an invalid argument or option value (wrong size, unknown
/// name, out-of-range parameter). The CLI maps it to exit code 2 (usage).
class InvalidArgument : public Error {
 public:
  explicit InvalidArgument(const std::string& message) : Error(message) {}
};

/// Writing a file failed (permissions, full disk, missing folder). The CLI
/// maps it to exit code 1. An input that cannot be read is invalid input
/// (InputError, exit code 3), since the user named a bad file.
class IoError : public Error {
 public:
  explicit IoError(const std::string& message) : Error(message) {}
};

/// Where in an input a problem is: a file with a 1-based line and column, or a
/// JSON Pointer into a JSON document. Unknown parts are 0 / empty.
struct Location {
  std::string file;
  int64_t line = 0;          ///< 1-based; 0 = the whole file.
  int64_t column = 0;        ///< 1-based character column; 0 = unknown.
  std::string json_pointer;  ///< RFC 6901 pointer, e.g. "/transmat/3"; empty = none.

  /// "file:line:col", "file:line", "file:/pointer" or "file".
  std::string ToString() const;
};

/// One problem found in an input: where, and a message of the form
/// "expected X, found Y".
struct Diagnostic {
  Location where;
  std::string message;

  /// "where: message".
  std::string ToString() const;
};

/// The input data is invalid: malformed CSV or JSON, inconsistent dataset,
/// out-of-range model parameter. Carries one or more diagnostics (a validation
/// pass may collect several files' problems before throwing). The CLI maps it
/// to exit code 3. what() is the first diagnostic, followed by "(and N more)".
class InputError : public Error {
 public:
  explicit InputError(Diagnostic diagnostic);
  explicit InputError(std::vector<Diagnostic> diagnostics);

  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

/// Throws InputError at `where` with `message`.
[[noreturn]] void ThrowInputError(Location where, std::string message);

/// Quotes a found value for a message: `"1.2.3"`, shortened past 40 characters
/// and with control bytes escaped, so that messages stay one readable line.
std::string QuoteFound(std::string_view found);

namespace internal {
[[noreturn]] void AbortOnFailedDemand(const char* condition, const char* file, int line);
}  // namespace internal

}  // namespace apprentice

/// Internal invariant: aborts with the condition text when false, in every
/// build type. Never use it for user input (throw an apprentice::Error there).
#define APPRENTICE_DEMAND(condition)                                                               \
  do {                                                                                             \
    if (!(condition)) ::apprentice::internal::AbortOnFailedDemand(#condition, __FILE__, __LINE__); \
  } while (0)
