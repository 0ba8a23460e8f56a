// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The model file of kind "hhmm" (docs/hhmm.md section 4, schema
/// docs/schemas/model-hhmm.schema.json): the envelope of io/model_file.h plus
/// the members of models/hhmm_description.h, read into models::HhmmParameters
/// with every content error located at its JSON Pointer, as the "hmm" file.

#include <string>
#include <string_view>

#include "apprentice/core/provenance.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"
#include "apprentice/models/any_hhmm.h"

namespace apprentice::io {

/// The newest "hhmm" model-file version this build writes and reads.
inline constexpr int kHhmmModelVersion = 1;

/// The model file's JSON (validates first).
/// @throws InvalidArgument naming the offending entry.
Json HhmmModelToJson(const models::HhmmParameters& hhmm, const Provenance& provenance);

/// A parsed "hhmm" model file.
struct HhmmModelFile {
  ModelHeader header;
  models::HhmmParameters hhmm;
};

/// Parses and validates a model file's text.
/// @throws InputError naming file and JSON Pointer (`m.json:/activities/1:
///   slot 2 names primitive 9, expected 0 to 4`).
HhmmModelFile ParseHhmmModel(std::string_view text, std::string file);
/// Reads `path`.
HhmmModelFile ReadHhmmModel(const std::string& path);
/// Validates, then writes atomically.
void WriteHhmmModel(const std::string& path, const models::HhmmParameters& hhmm,
                    const Provenance& provenance);

/// The engine model of a read file (models::MakeHhmm).
/// @throws InputError naming `path` when the engine refuses the parameters.
models::AnyHhmm EngineHhmm(const HhmmModelFile& file, const std::string& path);

/// What `apprentice model check --json` says of a valid file at `path`: file,
/// kind, version, both levels' names, counts (primitives, activities,
/// production and product states), the emission and its frame width, the
/// shared and free primitives, each activity's primitives, and provenance.
Json HhmmModelDescription(const std::string& path, const HhmmModelFile& file);

}  // namespace apprentice::io
