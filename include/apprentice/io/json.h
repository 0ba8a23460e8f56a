// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Validating access to JSON documents. Syntax errors name file:line:column;
/// content errors name the file and the RFC 6901 JSON Pointer of the value
/// (`model.json:/transmat/3: row sums to 0.97, expected 1`).

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace apprentice::io {

/// JSON with keys kept in insertion order, so written files read naturally
/// (format, version, kind first) and byte-for-byte reproducibly.
using Json = nlohmann::ordered_json;

/// A read-only cursor into a parsed document that knows its file and JSON
/// Pointer, so every accessor can fail with a located, expected-versus-found
/// message. Cheap to copy; valid while its JsonDocument lives.
class JsonValue {
 public:
  JsonValue(const Json* value, std::shared_ptr<const std::string> file, std::string pointer)
      : value_(value), file_(std::move(file)), pointer_(std::move(pointer)) {}

  const Json& raw() const { return *value_; }
  const std::string& file() const { return *file_; }
  /// "" for the root, else "/a/0/b".
  const std::string& pointer() const { return pointer_; }

  /// Throws InputError at this value's pointer.
  [[noreturn]] void Fail(std::string message) const;

  bool is_null() const { return value_->is_null(); }
  bool is_object() const { return value_->is_object(); }
  bool is_array() const { return value_->is_array(); }
  bool is_string() const { return value_->is_string(); }

  /// Member `key` of an object. @throws InputError if not an object or absent.
  JsonValue At(std::string_view key) const;
  /// Member `key`, or nullopt when absent (or null). @throws if not an object.
  std::optional<JsonValue> Find(std::string_view key) const;
  /// Element i of an array.
  JsonValue At(size_t i) const;
  /// Number of elements. @throws unless an array (of exactly `expected` when given).
  size_t ArraySize(std::optional<size_t> expected = std::nullopt) const;
  /// Member names of an object, in document order.
  std::vector<std::string> Keys() const;
  /// @throws InputError naming the first member not in `allowed` (catches typos).
  void CheckKeys(std::initializer_list<std::string_view> allowed) const;

  std::string String() const;
  /// A non-empty string.
  std::string Name() const;
  bool Bool() const;
  /// An integer in [min, max].
  int64_t Int(int64_t min = INT64_MIN, int64_t max = INT64_MAX) const;
  /// A finite number.
  double Number() const;
  /// A finite number > 0.
  double Positive() const;

  /// Array of `n` finite numbers (any length when n is nullopt).
  Eigen::VectorXd Vector(std::optional<Eigen::Index> n = std::nullopt) const;
  /// Array of `rows` arrays of `cols` finite numbers.
  Eigen::MatrixXd Matrix(Eigen::Index rows, Eigen::Index cols) const;
  /// Entries > 0.
  Eigen::MatrixXd PositiveMatrix(Eigen::Index rows, Eigen::Index cols) const;
  /// Entries in [0, 1] summing to 1 within `tolerance`.
  Eigen::VectorXd ProbabilityVector(Eigen::Index n, double tolerance = 1e-9) const;
  /// Every row a probability vector.
  Eigen::MatrixXd StochasticMatrix(Eigen::Index rows, Eigen::Index cols,
                                   double tolerance = 1e-9) const;
  /// Array of strings.
  std::vector<std::string> Strings() const;

 private:
  std::string TypeName() const;
  const Json* value_;
  std::shared_ptr<const std::string> file_;
  std::string pointer_;
};

/// A parsed JSON document that owns its tree.
class JsonDocument {
 public:
  JsonDocument(Json root, std::string file)
      : root_(std::make_unique<Json>(std::move(root))),
        file_(std::make_shared<const std::string>(std::move(file))) {}
  JsonValue root() const { return JsonValue(root_.get(), file_, ""); }
  const std::string& file() const { return *file_; }

 private:
  std::unique_ptr<Json> root_;
  std::shared_ptr<const std::string> file_;
};

/// The deepest nesting of arrays and objects a JSON reader accepts
/// (docs/formats.md, "Reader limits"): far above any file apprentice writes,
/// and low enough that a hostile `[[[...` is refused at once.
inline constexpr size_t kMaxJsonDepth = 512;

/// Parses JSON text (UTF-8, a BOM is skipped), in memory linear in its size.
/// @throws InputError at file:line:column for syntax errors and for the
///   bracket that nests deeper than kMaxJsonDepth, at the object's pointer
///   for a duplicated key, and naming the file for a text longer than
///   JsonReadLimits().max_bytes (io/file.h).
JsonDocument ParseJson(std::string_view text, std::string file);

/// Reads and parses `path`, refusing a file larger than
/// JsonReadLimits().max_bytes before reading it.
JsonDocument ReadJsonFile(const std::string& path);

/// Appends `token` to a JSON Pointer with RFC 6901 escaping.
std::string JoinPointer(const std::string& pointer, std::string_view token);

/// Pretty-printed JSON text with a trailing newline (2-space indent).
std::string DumpJson(const Json& json);

/// A double as written into files: rejects non-finite values (which JSON
/// cannot represent) instead of writing `null`.
/// @throws InvalidArgument naming `what`.
Json FiniteNumber(double value, std::string_view what);

/// An Eigen vector / matrix (rows as arrays) as JSON arrays.
Json VectorToJson(const Eigen::Ref<const Eigen::VectorXd>& v, std::string_view what);
Json MatrixToJson(const Eigen::Ref<const Eigen::MatrixXd>& m, std::string_view what);

/// The one version check of the versioned JSON files (docs/formats.md section 7: a
/// reader accepts every version up to the newest it knows): `root`'s
/// "version" (an integer >= 1) must be at most `newest`; returns it. `what`
/// names the format in the message ("dataset format", "\"hmm\" model").
/// @throws InputError at /version: "WHAT version V is newer than this build of
///   apprentice reads (up to NEWEST); upgrade apprentice".
int64_t CheckVersion(const JsonValue& root, std::string_view what, int64_t newest);

/// The format / version header check: `root`'s "format" must be the string
/// `format` (InputError at /format: expected "FORMAT", found RAW), then
/// CheckVersion(root, WHAT + " format", newest).
int64_t CheckFormatHeader(const JsonValue& root, std::string_view format, int64_t newest,
                          std::string_view what);

/// The header check of a configuration file that has exactly one version:
/// `root`'s "format" must be the string `format` (InputError at /format:
/// expected "FORMAT", found RAW) and its "version" the integer `version`
/// (InputError at /version: this build reads version V, found RAW).
void CheckExactFormatHeader(const JsonValue& root, std::string_view format, int64_t version);

}  // namespace apprentice::io
