// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The envelope shared by every model file:
/// `{"format": "apprentice-model", "version": N, "kind": K, "provenance": {...}, ...}`.
/// Each model kind adds its own members after these and validates them with
/// JsonValue, so content errors name the file and the JSON Pointer.

#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/provenance.h"
#include "apprentice/io/json.h"

namespace apprentice::io {

inline constexpr std::string_view kModelFormat = "apprentice-model";

/// What every model file states about itself.
struct ModelHeader {
  std::string kind;
  int version = 0;
  Provenance provenance;
};

/// A JSON object holding format, version, kind and provenance; the caller
/// appends the kind's members.
Json ModelEnvelope(std::string_view kind, int version, const Provenance& provenance);

/// Validates the envelope of `root`: the format name, the kind (must equal
/// `expected_kind`), a version in [1, newest_version] (newer files are
/// rejected with a message asking to upgrade) and the provenance object.
/// @throws InputError with the file and JSON Pointer.
ModelHeader ReadModelHeader(const JsonValue& root, std::string_view expected_kind,
                            int newest_version);

/// The envelope's members, which a kind's reader allows beside its own
/// (ReadDescribed's `also_allowed`).
inline const std::vector<std::string>& ModelEnvelopeMembers() {
  static const std::vector<std::string> members = {"format", "version", "kind", "provenance"};
  return members;
}

/// The kind named by a model file without validating the rest (for front-ends
/// that dispatch on it). @throws InputError unless it is a model file.
std::string PeekModelKind(const JsonValue& root);

/// Provenance as JSON and back.
Json ProvenanceToJson(const Provenance& provenance);
Provenance ProvenanceFromJson(const JsonValue& value);

/// Writes `json` to `path` atomically (pretty-printed, trailing newline).
void WriteJsonFile(const std::string& path, const Json& json);

}  // namespace apprentice::io
