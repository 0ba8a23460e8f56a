// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The model file of kind "hmm" (docs/formats.md): the envelope of
/// io/model_file.h plus "states", "initial", "transmat", "exit" (optional),
/// "emission" and "state_names" (optional), read into models::HmmParameters
/// with every content error located at its JSON Pointer.

#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/provenance.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"
#include "apprentice/models/any_hmm.h"
#include "apprentice/models/hmm_parameters.h"

namespace apprentice::io {

/// The newest "hmm" model-file version this build writes and reads.
inline constexpr int kHmmModelVersion = 1;

/// The model file's JSON (validates first).
/// @throws InvalidArgument naming the offending entry.
Json HmmModelToJson(const models::HmmParameters& hmm, const Provenance& provenance);

/// A parsed "hmm" model file.
struct HmmModelFile {
  ModelHeader header;
  models::HmmParameters hmm;
};

/// Parses and validates a model file's text.
/// @throws InputError naming file and JSON Pointer (`m.json:/transmat/3: row
///   sums to 0.97, expected 1 (within 1e-09)`).
HmmModelFile ParseHmmModel(std::string_view text, std::string file);
/// Reads `path`.
HmmModelFile ReadHmmModel(const std::string& path);
/// Validates, then writes atomically.
void WriteHmmModel(const std::string& path, const models::HmmParameters& hmm,
                   const Provenance& provenance);
/// Writes an engine model with its state names (empty: none), as above.
void WriteHmmModel(const std::string& path, const models::AnyHmm& hmm,
                   std::vector<std::string> state_names, const Provenance& provenance);

/// The engine model of a read file (models::MakeHmm).
/// @throws InputError naming `path` when the emission refuses the parameters.
models::AnyHmm EngineHmm(const HmmModelFile& file, const std::string& path);

/// What `apprentice model check --json` says of a valid file at `path`: file,
/// kind, version, states, emission, the frame width under its unit
/// ("dimensions": 3), exit_probabilities and provenance.
Json HmmModelDescription(const std::string& path, const HmmModelFile& file,
                         const models::FrameWidth& width);

}  // namespace apprentice::io
