// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The model file of kind "imitation" (docs/formats.md section 6.4, schema
/// docs/schemas/model-imitation.schema.json): the envelope of io/model_file.h
/// plus the members of imitation/imitation_description.h, read into an
/// imitation::ImitationModel with every content error located at its JSON
/// Pointer, as the "hmm" file.

#include <string>
#include <string_view>

#include "apprentice/core/provenance.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"

namespace apprentice::io {

/// The newest "imitation" model-file version this build writes and reads.
inline constexpr int kImitationModelVersion = 1;

/// The model file's JSON (validates first).
/// @throws InvalidArgument naming the offending entry.
Json ImitationModelToJson(const imitation::ImitationModel& model, const Provenance& provenance);

/// A parsed "imitation" model file.
struct ImitationModelFile {
  ModelHeader header;
  imitation::ImitationModel model;
};

/// Parses and validates a model file's text.
/// @throws InputError naming file and JSON Pointer (`m.json:/gestures/1/hmm/transmat/0: ...`).
ImitationModelFile ParseImitationModel(std::string_view text, std::string file);
/// Reads `path`.
ImitationModelFile ReadImitationModel(const std::string& path);
/// Validates, then writes atomically.
void WriteImitationModel(const std::string& path, const imitation::ImitationModel& model,
                         const Provenance& provenance);

/// What `apprentice model check --json` says of a valid file at `path`: file,
/// kind, version, label_key, frames, the modalities (name, stream, channels),
/// per gesture its states and PCA components per modality, and provenance.
Json ImitationModelDescription(const std::string& path, const ImitationModelFile& file);

}  // namespace apprentice::io
