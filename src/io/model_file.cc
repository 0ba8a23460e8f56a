// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/model_file.h"

#include <fmt/format.h>

#include "apprentice/io/file.h"

namespace apprentice::io {

Json ProvenanceToJson(const Provenance& p) {
  Json j;
  j["apprentice_version"] = p.apprentice_version;
  j["git_commit"] = p.git_commit;
  j["command_line"] = p.command_line;
  j["seed"] = p.seed ? Json(*p.seed) : Json(nullptr);
  j["threads"] = p.threads;
  // Only distributed runs write it: one-process files stay as they were.
  if (p.processes != 1) j["processes"] = p.processes;
  j["cpu"] = p.cpu;
  j["build_flags"] = p.build_flags;
  return j;
}

Provenance ProvenanceFromJson(const JsonValue& v) {
  v.CheckKeys({"apprentice_version", "git_commit", "command_line", "seed", "threads", "processes",
               "cpu", "build_flags"});
  Provenance p;
  p.apprentice_version = v.At("apprentice_version").String();
  p.git_commit = v.At("git_commit").String();
  p.command_line = v.At("command_line").String();
  if (auto s = v.Find("seed")) {
    if (!s->raw().is_number_unsigned() &&
        !(s->raw().is_number_integer() && s->raw().get<int64_t>() >= 0)) {
      s->Fail("expected a non-negative integer seed or null");
    }
    p.seed = s->raw().get<uint64_t>();
  }
  p.threads = static_cast<int32_t>(v.At("threads").Int(1, 1 << 20));
  if (auto n = v.Find("processes")) p.processes = static_cast<int32_t>(n->Int(1, 1 << 20));
  p.cpu = v.At("cpu").String();
  p.build_flags = v.At("build_flags").String();
  return p;
}

Json ModelEnvelope(std::string_view kind, int version, const Provenance& provenance) {
  Json j;
  j["format"] = kModelFormat;
  j["version"] = version;
  j["kind"] = kind;
  j["provenance"] = ProvenanceToJson(provenance);
  return j;
}

std::string PeekModelKind(const JsonValue& root) {
  if (!root.is_object()) root.Fail("expected a JSON object (an apprentice model file)");
  if (std::string f = root.At("format").String(); f != kModelFormat) {
    root.At("format").Fail(fmt::format("format \"{}\", expected \"{}\"", f, kModelFormat));
  }
  return root.At("kind").Name();
}

ModelHeader ReadModelHeader(const JsonValue& root, std::string_view expected_kind,
                            int newest_version) {
  ModelHeader h;
  h.kind = PeekModelKind(root);
  if (h.kind != expected_kind) {
    root.At("kind").Fail(fmt::format("model kind \"{}\", expected \"{}\"", h.kind, expected_kind));
  }
  const int64_t version = CheckVersion(root, fmt::format("\"{}\" model", h.kind), newest_version);
  h.version = static_cast<int>(version);
  h.provenance = ProvenanceFromJson(root.At("provenance"));
  return h;
}

void WriteJsonFile(const std::string& path, const Json& json) {
  WriteFileAtomically(path, DumpJson(json));
}

}  // namespace apprentice::io
