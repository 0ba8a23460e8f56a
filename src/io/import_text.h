// SPDX-License-Identifier: Apache-2.0
#pragma once

// Text helpers the dataset importers share (private to src/io):
// import_jigsaws.cc, import_ts.cc and import_libras.cc. The general pieces
// (the line cursor, blanks, the number parser) are io/text.h's.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "apprentice/core/error.h"

namespace apprentice::io::import {

// One line of a text, without its line end ("\n" or "\r\n").
struct Line {
  std::string_view text;
  int64_t number = 0;
};

// The lines of `content` from byte `pos` (io::TextLines).
std::vector<Line> SplitLines(std::string_view content, size_t pos);

// One blank-separated token and its byte offset in the line.
struct Token {
  std::string_view text;
  size_t offset = 0;
};

std::vector<Token> SplitBlanks(std::string_view line);

std::string Lower(std::string_view s);

// A finite number written as from_chars reads it (no leading '+', no blanks,
// no underflow).
std::optional<double> FiniteNumber(std::string_view text);

// A non-negative integer of decimal digits only (at most 15 of them).
std::optional<int64_t> Digits(std::string_view text);

std::string Join(const std::vector<std::string>& names, std::string_view separator);

// Collects the problems of many files (style.md: readers that check many
// files report every problem before throwing).
struct Problems {
  std::vector<Diagnostic> diagnostics;
  void Add(const InputError& e) {
    diagnostics.insert(diagnostics.end(), e.diagnostics().begin(), e.diagnostics().end());
  }
  void Add(Location where, std::string message) {
    diagnostics.push_back({std::move(where), std::move(message)});
  }
  void ThrowIfAny() const {
    if (!diagnostics.empty()) throw InputError(diagnostics);
  }
};

}  // namespace apprentice::io::import
