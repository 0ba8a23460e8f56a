// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/hmm_file.h"

#include <utility>

#include "apprentice/core/error.h"
#include "apprentice/io/archive.h"
#include "apprentice/io/file.h"
#include "apprentice/models/hmm_description.h"

namespace apprentice::io {

// The members are those of models/hmm_description.h, through the archive.
Json HmmModelToJson(const models::HmmParameters& hmm, const Provenance& provenance) {
  models::Validate(hmm);
  Json j = ModelEnvelope("hmm", kHmmModelVersion, provenance);
  models::HmmParameters copy = hmm;  // Describe takes mutable references.
  JsonWriter writer(&j);
  Describe(writer, copy);
  return j;
}

HmmModelFile ParseHmmModel(std::string_view text, std::string file) {
  JsonDocument doc = ParseJson(text, std::move(file));
  JsonValue root = doc.root();
  HmmModelFile out;
  out.header = ReadModelHeader(root, "hmm", kHmmModelVersion);
  // Unknown members are refused before any is read (typos first).
  out.hmm = ReadDescribed<models::HmmParameters>(root, ModelEnvelopeMembers());
  // Everything the reader accepts must also pass Validate (what parses can
  // be written back); the checks above are located, this is the backstop.
  try {
    models::Validate(out.hmm);
  } catch (const InvalidArgument& error) {
    root.At("emission").Fail(error.what());
  }
  return out;
}

HmmModelFile ReadHmmModel(const std::string& path) {
  return ParseHmmModel(ReadInputFile(path, JsonReadLimits()), path);
}

void WriteHmmModel(const std::string& path, const models::HmmParameters& hmm,
                   const Provenance& provenance) {
  WriteJsonFile(path, HmmModelToJson(hmm, provenance));
}

models::AnyHmm EngineHmm(const HmmModelFile& file, const std::string& path) {
  try {
    return models::MakeHmm(file.hmm);
  } catch (const InvalidArgument& error) {
    ThrowInputError(Location{.file = path}, error.what());
  }
}

void WriteHmmModel(const std::string& path, const models::AnyHmm& hmm,
                   std::vector<std::string> state_names, const Provenance& provenance) {
  WriteHmmModel(path, models::ToParameters(hmm, std::move(state_names)), provenance);
}

Json HmmModelDescription(const std::string& path, const HmmModelFile& file,
                         const models::FrameWidth& width) {
  Json j;
  j["file"] = path;
  j["kind"] = file.header.kind;
  j["version"] = file.header.version;
  j["states"] = file.hmm.num_states();
  j["emission"] = models::EmissionTypeName(file.hmm.emission);
  j[width.unit] = width.count;
  j["exit_probabilities"] = file.hmm.exit.has_value();
  j["provenance"] = ProvenanceToJson(file.header.provenance);
  return j;
}

}  // namespace apprentice::io
