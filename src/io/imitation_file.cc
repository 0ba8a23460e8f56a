// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/imitation_file.h"

#include <utility>

#include "apprentice/core/error.h"
#include "apprentice/imitation/imitation_description.h"
#include "apprentice/io/archive.h"
#include "apprentice/io/file.h"

namespace apprentice::io {

// The members are those of imitation/imitation_description.h, through the archive.
Json ImitationModelToJson(const imitation::ImitationModel& model, const Provenance& provenance) {
  imitation::Validate(model);
  Json j = ModelEnvelope("imitation", kImitationModelVersion, provenance);
  imitation::ImitationModel copy = model;  // Describe takes mutable references.
  JsonWriter writer(&j);
  Describe(writer, copy);
  return j;
}

ImitationModelFile ParseImitationModel(std::string_view text, std::string file) {
  JsonDocument doc = ParseJson(text, std::move(file));
  JsonValue root = doc.root();
  ImitationModelFile out;
  out.header = ReadModelHeader(root, "imitation", kImitationModelVersion);
  // Unknown members are refused before any is read (typos first); the
  // cross-member checks (imitation::FindProblem) run at the end of the list.
  out.model = ReadDescribed<imitation::ImitationModel>(root, ModelEnvelopeMembers());
  return out;
}

ImitationModelFile ReadImitationModel(const std::string& path) {
  return ParseImitationModel(ReadInputFile(path, JsonReadLimits()), path);
}

void WriteImitationModel(const std::string& path, const imitation::ImitationModel& model,
                         const Provenance& provenance) {
  WriteJsonFile(path, ImitationModelToJson(model, provenance));
}

Json ImitationModelDescription(const std::string& path, const ImitationModelFile& file) {
  const imitation::ImitationModel& m = file.model;
  Json j;
  j["file"] = path;
  j["kind"] = file.header.kind;
  j["version"] = file.header.version;
  j["label_key"] = m.label_key;
  j["frames"] = m.frames;
  j["rejection_rule"] = std::string(imitation::ToString(m.rule));
  Json modalities = Json::array();
  for (const auto& mod : m.modalities) {
    modalities.push_back({{"name", mod.name}, {"stream", mod.stream}, {"channels", mod.channels}});
  }
  j["modalities"] = std::move(modalities);
  Json gestures = Json::array();
  for (const auto& g : m.gestures) {
    Json components = Json::object();
    for (size_t k = 0; k < g.pca.size(); ++k) {
      components[m.modalities[k].name] = g.pca[k].num_components();
    }
    gestures.push_back({{"name", g.name},
                        {"states", g.hmm.num_states()},
                        {"demonstrations", g.demonstrations},
                        {"components", std::move(components)}});
  }
  j["gestures"] = std::move(gestures);
  j["provenance"] = ProvenanceToJson(file.header.provenance);
  return j;
}

}  // namespace apprentice::io
