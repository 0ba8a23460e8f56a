// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/hhmm_file.h"

#include <utility>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/io/archive.h"
#include "apprentice/io/file.h"
#include "apprentice/models/hhmm_description.h"

namespace apprentice::io {

// The members are those of models/hhmm_description.h, through the archive.
Json HhmmModelToJson(const models::HhmmParameters& hhmm, const Provenance& provenance) {
  models::Validate(hhmm);
  Json j = ModelEnvelope("hhmm", kHhmmModelVersion, provenance);
  models::HhmmParameters copy = hhmm;  // Describe takes mutable references.
  JsonWriter writer(&j);
  Describe(writer, copy);
  return j;
}

HhmmModelFile ParseHhmmModel(std::string_view text, std::string file) {
  JsonDocument doc = ParseJson(text, std::move(file));
  JsonValue root = doc.root();
  HhmmModelFile out;
  out.header = ReadModelHeader(root, "hhmm", kHhmmModelVersion);
  // Unknown members are refused before any is read (typos first).
  out.hhmm = ReadDescribed<models::HhmmParameters>(root, ModelEnvelopeMembers());
  // The located checks above cover the shapes, probabilities and
  // cross-references; the engine's own checks are the backstop (what parses
  // can be written back).
  try {
    models::Validate(out.hhmm);
  } catch (const InvalidArgument& error) {
    root.Fail(error.what());
  }
  return out;
}

HhmmModelFile ReadHhmmModel(const std::string& path) {
  return ParseHhmmModel(ReadInputFile(path, JsonReadLimits()), path);
}

void WriteHhmmModel(const std::string& path, const models::HhmmParameters& hhmm,
                    const Provenance& provenance) {
  WriteJsonFile(path, HhmmModelToJson(hhmm, provenance));
}

models::AnyHhmm EngineHhmm(const HhmmModelFile& file, const std::string& path) {
  try {
    return models::MakeHhmm(file.hhmm);
  } catch (const InvalidArgument& error) {
    ThrowInputError(Location{.file = path}, error.what());
  }
}

Json HhmmModelDescription(const std::string& path, const HhmmModelFile& file) {
  const models::HhmmParameters& h = file.hhmm;
  const models::FrameWidth width = models::FrameWidthOf(models::MakeEmission(h.emission));
  Json j;
  j["file"] = path;
  j["kind"] = file.header.kind;
  j["version"] = file.header.version;
  j["primitive_level"] = h.primitive_level;
  j["activity_level"] = h.activity_level;
  j["primitives"] = h.primitives.size();
  j["activities"] = h.activities.size();
  j["production_states"] = h.num_production_states();
  Eigen::Index product = 0;
  Json shared = Json::array();
  Json free = Json::array();
  Json slots = Json::object();
  for (const auto& a : h.activities) {
    Json names = Json::array();
    for (int p : a.slots) {
      names.push_back(h.primitives[static_cast<size_t>(p)].name);
      product += h.primitives[static_cast<size_t>(p)].num_states();
    }
    // An activity of one slot named as its primitive is a free primitive
    // (models::HhmmStructure::is_free_primitive; seed 000 section 5).
    if (a.slots.size() == 1 && h.primitives[static_cast<size_t>(a.slots[0])].name == a.name) {
      free.push_back(a.name);
    }
    slots[a.name] = std::move(names);
  }
  for (const auto& p : h.primitives) {
    if (p.shared) shared.push_back(p.name);
  }
  j["product_states"] = product;
  j["emission"] = models::EmissionTypeName(h.emission);
  j[width.unit] = width.count;
  j["shared_primitives"] = std::move(shared);
  j["free_primitives"] = std::move(free);
  j["activity_primitives"] = std::move(slots);
  j["top_end_probabilities"] = h.top.end.has_value();
  j["provenance"] = ProvenanceToJson(file.header.provenance);
  return j;
}

}  // namespace apprentice::io
