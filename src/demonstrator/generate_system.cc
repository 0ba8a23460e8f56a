// SPDX-License-Identifier: Apache-2.0
#include "apprentice/demonstrator/generate_system.h"

#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/pbd/information_system.h"

namespace apprentice::demonstrator {

namespace {

io::Json GeneratorJson(const DemonstratorConfig& config, const GenerateOptions& options) {
  io::Json g;
  g["name"] = "apprentice built-in demonstrator";
  g["subjects"] = options.subjects;
  g["demos_per_operation"] = options.demos_per_operation;
  g["processes_per_object"] = options.processes_per_object;
  g["process_repetitions"] = options.process_repetitions;
  g["seed"] = options.seed;
  g["objects"] = options.objects;
  g["config"] = ConfigToJson(config);
  return g;
}

// The folder-name suffix of a process: its id without "<object>-proc-"
// ("s2-007"), which keeps subject and index and is unique per object.
std::string Suffix(const GeneratedRecording& r) {
  const std::string prefix = r.object + "-proc-";
  const std::string& id = r.demonstration.id;
  return id.rfind(prefix, 0) == 0 ? id.substr(prefix.size()) : id;
}

}  // namespace

GeneratedSummary GenerateInformationSystem(const std::string& root,
                                           const DemonstratorConfig& config,
                                           const pbd::Catalogue& catalogue,
                                           const GenerateOptions& options,
                                           const primitives::PrimitiveConfig& primitives,
                                           Reporter* reporter) {
  Validate(config);
  std::vector<const pbd::ObjectSpec*> objects;
  if (options.objects.empty()) {
    for (const auto& o : catalogue.objects) objects.push_back(&o);
  } else {
    for (const auto& name : options.objects) objects.push_back(&catalogue.object(name));
  }
  pbd::Catalogue written = catalogue;
  written.objects.clear();
  for (const auto* o : objects) written.objects.push_back(*o);
  auto writer = pbd::InformationSystemWriter::Create(root, written, primitives,
                                                     GeneratorJson(config, options));
  GeneratedSummary summary;
  for (size_t k = 0; k < objects.size(); ++k) {
    const pbd::ObjectSpec& object = *objects[k];
    ProgressTo(reporter, "generating", static_cast<int64_t>(k),
               static_cast<int64_t>(objects.size()));
    GenerateOptions one = options;
    one.objects = {object.name};
    std::vector<GeneratedRecording> recordings = Generate(config, catalogue, one);
    // A set-up without some sensor (primitives.json streams.sensors): the
    // recordings lose its channels, as if it had never been worn.
    if (!primitives.streams.sensors.all()) {
      for (auto& r : recordings) {
        r.demonstration = primitives::WithoutAbsentSensors(r.demonstration, primitives.streams);
      }
    }
    std::vector<pbd::WriterRecording> batch;
    batch.reserve(recordings.size());
    for (const auto& r : recordings) {
      pbd::WriterRecording w;
      w.raw = &r.demonstration;
      w.truth = r.truth;
      if (r.is_process) {
        for (const auto& s : r.truth)
          w.steps.push_back({.operation = s.operation, .location = s.location});
        w.suffix = Suffix(r);
        ++summary.processes;
      } else {
        const std::string* op = r.demonstration.FindMetadata("operation");
        if (op == nullptr) {
          throw InvalidArgument(
              fmt::format("demonstration {}: expected metadata \"operation\"", r.demonstration.id));
        }
        w.operation = *op;
        ++summary.operation_demonstrations;
      }
      summary.frames += r.demonstration.primary_stream().num_frames();
      batch.push_back(std::move(w));
    }
    writer.Add(object.name, batch);
    ++summary.objects;
  }
  ProgressTo(reporter, "generating", static_cast<int64_t>(objects.size()),
             static_cast<int64_t>(objects.size()));
  writer.Commit();
  return summary;
}

}  // namespace apprentice::demonstrator
