// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/system.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"
#include "apprentice/pbd/polynomial.h"

namespace apprentice::pbd {

namespace {

namespace fs = std::filesystem;

constexpr std::string_view kOperationModelKind = "pbd-operation-model";
constexpr std::string_view kConfusionKind = "pbd-confusion";
constexpr std::string_view kSettingsKind = "pbd-settings";
constexpr int kSystemFileVersion = 1;

std::vector<std::string> Codes(const ObjectSpec& object) {
  std::vector<std::string> codes;
  for (const auto& op : object.operations) codes.push_back(op.code);
  return codes;
}

bool Selected(const SystemOptions& options, const std::string& object) {
  return options.objects.empty() ||
         std::find(options.objects.begin(), options.objects.end(), object) != options.objects.end();
}

void CheckObjectsExist(const InformationSystem& system, const SystemOptions& options) {
  for (const auto& name : options.objects) (void)system.object(name);
}

// "L1-L3-L2" -> {"L1", "L3", "L2"}: ObjectSpec::ProcessName and the
// "locations" metadata join their parts with '-'.
std::vector<std::string> SplitDashes(const std::string& joined) {
  std::vector<std::string> out;
  size_t begin = 0;
  for (;;) {
    const size_t end = std::min(joined.find('-', begin), joined.size());
    out.push_back(joined.substr(begin, end - begin));
    if (end == joined.size()) break;
    begin = end + 1;
  }
  return out;
}

// What the demonstrator was asked to perform, from recording.json's
// metadata: "process" (the intended process; the folder name lists what was
// performed, regrasps included), "locations" (the intended steps' areas,
// "L1-L3-L2") and "configuration" (demonstrations of one configuration repeat
// the same process at the same locations, section 3.2.4's several demonstrations).
// Without them: the folder's steps.
void ReadIntended(LoadedProcess& p) {
  p.intended = p.entry->name;
  const fs::path info = fs::path(p.entry->recording.folder) / "recording.json";
  std::error_code ec;
  if (!fs::exists(info, ec)) return;
  const RecordingInfo r = ReadRecordingInfo(info.string());
  auto find = [&](const char* key) -> const std::string* {
    auto it = r.metadata.find(key);
    return it != r.metadata.end() && !it->second.empty() ? &it->second : nullptr;
  };
  if (const std::string* process = find("process")) p.intended = *process;
  if (const std::string* locations = find("locations"))
    p.intended_locations = SplitDashes(*locations);
  if (const std::string* configuration = find("configuration")) p.configuration = *configuration;
}

std::vector<ProcessStep> SegmentedSteps(const Segmentation& s, const ObjectSpec& object) {
  std::vector<ProcessStep> out;
  for (const auto& op : s.operations) {
    out.push_back({.operation = object.operations[static_cast<size_t>(op.operation)].code,
                   .location = op.location});
  }
  return out;
}

// The vocabulary size of every variable of the set-up (demo_long's follows
// the configured streams, primitives::MergedVariables).
std::map<std::string, int32_t> VocabularySizes(const InformationSystem& system) {
  std::map<std::string, int32_t> sizes;
  for (const auto& [variable, vocabulary] : system.vocabularies) {
    sizes.emplace(variable, vocabulary.size());
  }
  return sizes;
}

ProcessOutcome OutcomeOf(const LoadedProcess& p, const Segmentation& s,
                         const ProcessClassification* c, const ObjectSpec& object) {
  ProcessOutcome o;
  o.process = p.intended;
  o.truth = p.entry->steps;
  o.intended_locations = p.intended_locations;
  o.segmented = SegmentedSteps(s, object);
  o.located = !p.recording.hand_times.empty();  // no position sensor: no locations
  if (c != nullptr && c->best >= 0) {
    o.classified = ObjectSpec::ProcessName(object.processes[static_cast<size_t>(c->best)]);
    o.classified_locations = c->matches[static_cast<size_t>(c->best)].locations;
  }
  return o;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

io::Json Envelope(std::string_view kind, const Provenance& provenance) {
  return io::ModelEnvelope(kind, kSystemFileVersion, provenance);
}

io::JsonDocument ReadSystemFile(const std::string& path, std::string_view kind) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw IoError(
        fmt::format("{}: does not exist, expected the {} file written by "
                    "`apprentice pbd train` (run it first)",
                    path, kind));
  }
  io::JsonDocument doc = io::ReadJsonFile(path);
  (void)io::ReadModelHeader(doc.root(), kind, kSystemFileVersion);
  return doc;
}

// One recording as the options say: from memory or from its folder.
PrimitiveRecording ReadOne(const InformationSystem& system, const RecordingEntry& entry,
                           const SystemOptions& options) {
  if (options.recordings == nullptr) return system.ReadRecording(entry, options.train.variables);
  auto it = options.recordings->find(entry.folder);
  if (it == options.recordings->end()) {
    throw InvalidArgument(
        fmt::format("recording folder {}: expected it among the recordings in memory, found none",
                    entry.folder));
  }
  return it->second;
}

}  // namespace

SystemOptions ForSetUp(const InformationSystem& system, SystemOptions options) {
  options.train.variables = SetUpVariables(system.config.streams, options.train.variables);
  options.train.vocabulary_sizes = VocabularySizes(system);
  return options;
}

bool SubjectFilter::Accepts(const std::string& subject) const {
  if (!include.empty() && std::find(include.begin(), include.end(), subject) == include.end()) {
    return false;
  }
  return std::find(exclude.begin(), exclude.end(), subject) == exclude.end();
}

std::vector<std::vector<PrimitiveRecording>> LoadDemonstrations(const InformationSystem& system,
                                                                const ObjectEntry& object,
                                                                const SubjectFilter& filter,
                                                                const SystemOptions& options) {
  std::vector<std::pair<size_t, const RecordingEntry*>> jobs;
  for (size_t op = 0; op < object.operations.size(); ++op) {
    for (const auto& d : object.operations[op].demonstrations) {
      if (filter.Accepts(d.subject)) jobs.emplace_back(op, &d);
    }
  }
  std::vector<PrimitiveRecording> read(jobs.size());
  ParallelFor(static_cast<int64_t>(jobs.size()), options.threads, [&](int64_t i) {
    read[static_cast<size_t>(i)] = ReadOne(system, *jobs[static_cast<size_t>(i)].second, options);
  });
  std::vector<std::vector<PrimitiveRecording>> out(object.operations.size());
  for (size_t i = 0; i < jobs.size(); ++i) out[jobs[i].first].push_back(std::move(read[i]));
  return out;
}

std::vector<LoadedProcess> LoadProcesses(const InformationSystem& system, const ObjectEntry& object,
                                         const SubjectFilter& filter,
                                         const SystemOptions& options) {
  std::vector<const ProcessEntry*> entries;
  for (const auto& p : object.processes) {
    if (filter.Accepts(p.recording.subject)) entries.push_back(&p);
  }
  std::vector<LoadedProcess> out(entries.size());
  ParallelFor(static_cast<int64_t>(entries.size()), options.threads, [&](int64_t i) {
    auto& p = out[static_cast<size_t>(i)];
    p.entry = entries[static_cast<size_t>(i)];
    p.recording = ReadOne(system, p.entry->recording, options);
    ReadIntended(p);
  });
  return out;
}

double SegmentationPerformance(const ObjectModel& model, const ObjectSpec& object,
                               const Workbench& workbench,
                               const std::vector<LoadedProcess>& processes,
                               const SystemOptions& options) {
  std::vector<ProcessOutcome> outcomes(processes.size());
  ParallelFor(static_cast<int64_t>(processes.size()), options.threads, [&](int64_t i) {
    const LoadedProcess& p = processes[static_cast<size_t>(i)];
    const Segmentation s = SegmentProcess(model, p.recording, object, workbench, options.segment);
    outcomes[static_cast<size_t>(i)] = OutcomeOf(p, s, nullptr, object);
  });
  // Called with at least one process (TrainObject skips the search without).
  return ComputeMetrics(outcomes).performance.value_or(0.0);
}

ObjectSystem TrainObject(const ObjectSpec& object,
                         const std::vector<std::vector<PrimitiveRecording>>& demonstrations,
                         const std::vector<LoadedProcess>& processes, const Workbench& workbench,
                         const SystemOptions& options) {
  // Fig. 5: the models of every operation, orders 1-3 of every variable.
  ObjectModel model = ObjectModel::Train(object.name, Codes(object), demonstrations, options.train);
  // Fig. 6, second file: the variables' weights (and orders) maximising P
  // over the recorded processes (section 3.2.2, section 4.2).
  OptimiseResult optimisation;
  if (options.optimise_settings && !processes.empty()) {
    OptimiseOptions o = options.optimise;
    if (o.reporter == nullptr) o.reporter = options.reporter;
    optimisation = OptimiseSettings(
        model,
        [&](const ObjectModel& m) {
          return SegmentationPerformance(m, object, workbench, processes, options);
        },
        o);
    model = model.WithSettings(optimisation.settings);
  } else {
    optimisation.settings = model.settings();
    optimisation.performance =
        processes.empty() ? 0
                          : SegmentationPerformance(model, object, workbench, processes, options);
    optimisation.trace.push_back(
        {.iteration = 0, .performance = optimisation.performance, .accepted = true});
  }
  // Fig. 6, first file: the leave-one-out confusion matrix with the final
  // settings (Fig. 14 shows it with the optimised orders and weights).
  ConfusionMatrix confusion = LeaveOneOutConfusion(model, demonstrations);
  return {.model = std::move(model),
          .confusion = std::move(confusion),
          .optimisation = std::move(optimisation)};
}

namespace {

// Algorithms 1 and 2 on one recording: its segmentation and that
// segmentation's classification.
std::pair<Segmentation, ProcessClassification> SegmentAndClassify(
    const ObjectSystem& system, const ObjectSpec& object, const Workbench& workbench,
    const PrimitiveRecording& recording, const SystemOptions& options) {
  Segmentation segmentation =
      SegmentProcess(system.model, recording, object, workbench, options.segment);
  std::vector<int32_t> ops;
  std::vector<std::string> locations;
  for (const auto& s : segmentation.operations) {
    ops.push_back(s.operation);
    locations.push_back(s.location);
  }
  ProcessClassification classification =
      ClassifyProcess(ops, locations, object, system.confusion.counts, options.classify);
  return {std::move(segmentation), std::move(classification)};
}

}  // namespace

ProcessResult RunProcess(const ObjectSystem& system, const ObjectSpec& object,
                         const Workbench& workbench, const LoadedProcess& process,
                         const SystemOptions& options) {
  ProcessResult r;
  std::tie(r.segmentation, r.classification) =
      SegmentAndClassify(system, object, workbench, process.recording, options);
  r.outcome = OutcomeOf(process, r.segmentation, &r.classification, object);
  return r;
}

RecognisedProcess RecognizeProcess(const ObjectSystem& system, const ObjectSpec& object,
                                   const Workbench& workbench,
                                   const std::vector<PrimitiveRecording>& recordings,
                                   const SystemOptions& options) {
  if (recordings.empty()) throw InvalidArgument("expected at least one recording, found none");
  RecognisedProcess r;
  for (const auto& recording : recordings) {
    auto [segmentation, classification] =
        SegmentAndClassify(system, object, workbench, recording, options);
    r.segmentations.push_back(std::move(segmentation));
    r.classifications.push_back(std::move(classification));
  }
  const bool one = recordings.size() == 1;
  r.classification = one ? r.classifications.front()
                         : ClassifyProcessDemonstrations(r.classifications, options.classify);
  r.plan =
      one ? MakeActionPlan(object, r.segmentations.front(), r.classification, recordings.front())
          : MakeActionPlan(object, r.classification);
  return r;
}

// ---------------------------------------------------------------------------
// Saving and loading

void SaveObjectSystem(const InformationSystem& system, const ObjectEntry& object,
                      const ObjectSystem& trained, const Provenance& provenance) {
  (void)system;  // the object entry holds every path
  const io::Json all = trained.model.ToJson();
  // Seed 003 section 3.2.1: each operation's folder holds its models.
  for (const auto& op : object.operations) {
    io::Json file = Envelope(kOperationModelKind, provenance);
    file["object"] = object.spec.name;
    file["operation"] = op.code;
    file["variables"] = all.at("variables");
    file["models"] = all.at("models").at(op.code);
    fs::create_directories(op.models_folder);
    io::WriteJsonFile((fs::path(op.models_folder) / "markov.json").string(), file);
  }
  fs::create_directories(object.configuration_folder);
  io::Json confusion = Envelope(kConfusionKind, provenance);
  confusion["object"] = object.spec.name;
  confusion["confusion"] = trained.confusion.ToJson();
  io::WriteJsonFile((fs::path(object.configuration_folder) / "confusion.json").string(), confusion);
  io::Json settings = Envelope(kSettingsKind, provenance);
  settings["object"] = object.spec.name;
  settings["operations"] = all.at("operations");
  settings["optimisation"] = ToJson(trained.optimisation);
  io::WriteJsonFile((fs::path(object.configuration_folder) / "settings.json").string(), settings);
}

ObjectSystem LoadObjectSystem(const InformationSystem& system, const ObjectEntry& object) {
  const std::string settings_path =
      (fs::path(object.configuration_folder) / "settings.json").string();
  const io::JsonDocument settings_doc = ReadSystemFile(settings_path, kSettingsKind);
  OptimiseResult optimisation = OptimiseResultFromJson(settings_doc.root().At("optimisation"));
  // Reassemble the ObjectModel JSON from the per-operation files.
  io::Json all;
  all["object"] = object.spec.name;
  all["operations"] = io::Json::array();
  for (const auto& op : object.operations) all["operations"].push_back(op.code);
  all["models"] = io::Json::object();
  std::optional<io::Json> variables;
  const std::map<std::string, int32_t> sizes = VocabularySizes(system);
  for (const auto& op : object.operations) {
    const std::string path = (fs::path(op.models_folder) / "markov.json").string();
    const io::JsonDocument doc = ReadSystemFile(path, kOperationModelKind);
    const io::Json& raw = doc.root().raw();
    if (!raw.contains("models") || !raw.contains("variables")) {
      ThrowInputError(Location{.file = path, .json_pointer = ""},
                      "expected members \"variables\" and \"models\"");
    }
    // Here rather than in FromJson below, which reads the models reassembled
    // under "<OP>/models/markov.json": the error names this file.
    CheckVocabularySizes(doc.root().At("models"), sizes);
    if (variables && *variables != raw.at("variables")) {
      ThrowInputError(Location{.file = path, .json_pointer = "/variables"},
                      "expected the same variables as the object's other operation models");
    }
    variables = raw.at("variables");
    all["models"][op.code] = raw.at("models");
  }
  all["variables"] = variables ? *variables : io::Json::array();
  io::Json settings_json = io::Json::array();
  for (const auto& s : optimisation.settings) {
    settings_json.push_back({{"variable", s.variable}, {"order", s.order}, {"weight", s.weight}});
  }
  all["settings"] = settings_json;
  ObjectModel model = ObjectModel::FromJson(
      all, (fs::path(object.folder) / "<OP>/models/markov.json").string(), sizes);
  const std::string confusion_path =
      (fs::path(object.configuration_folder) / "confusion.json").string();
  const io::JsonDocument confusion_doc = ReadSystemFile(confusion_path, kConfusionKind);
  ConfusionMatrix confusion = ConfusionMatrix::FromJson(confusion_doc.root().At("confusion"));
  if (confusion.operations != model.operations()) {
    ThrowInputError(Location{.file = confusion_path, .json_pointer = "/operations"},
                    "expected the operations of the object's models");
  }
  return {.model = std::move(model),
          .confusion = std::move(confusion),
          .optimisation = std::move(optimisation)};
}

std::string DescribeSystemFile(const std::string& path) {
  const io::JsonDocument doc = io::ReadJsonFile(path);
  const std::string kind = io::PeekModelKind(doc.root());
  if (kind == kOperationModelKind) {
    const io::ModelHeader h = io::ReadModelHeader(doc.root(), kind, kSystemFileVersion);
    doc.root().CheckKeys(
        {"format", "version", "kind", "provenance", "object", "operation", "variables", "models"});
    // Validate the models through ObjectModel's reader: a one-operation object.
    const std::string op = doc.root().At("operation").Name();
    io::Json one;
    one["object"] = doc.root().At("object").Name();
    one["operations"] = io::Json::array({op});
    one["variables"] = doc.root().At("variables").raw();
    one["settings"] = io::Json::array();
    for (const auto& v : doc.root().At("variables").Strings()) {
      one["settings"].push_back({{"variable", v}, {"order", 1}, {"weight", 1.0}});
    }
    one["models"] = io::Json::object();
    one["models"][op] = doc.root().At("models").raw();
    // demo_long's vocabulary follows the information system's primitives.json
    // (MergedVariables), which a lone file does not name: its size is checked
    // when the system loads the models (LoadObjectSystem), the fixed
    // vocabularies of the other variables here.
    std::map<std::string, int32_t> sizes;
    const io::Json& models = one["models"][op];
    const std::string demo_long(primitives::kDemoLong);
    if (models.is_object() && models.contains(demo_long) && models[demo_long].is_array() &&
        !models[demo_long].empty() && models[demo_long][0].is_object()) {
      const io::Json& first = models[demo_long][0];
      const auto it = first.find("vocabulary_size");
      if (it != first.end() && it->is_number_integer()) {
        const int64_t v = it->get<int64_t>();
        if (v >= 1 && v <= MarkovModel::kMaxVocabularySize)
          sizes[demo_long] = static_cast<int32_t>(v);
      }
    }
    const ObjectModel m = ObjectModel::FromJson(one, path, sizes);
    return fmt::format(
        "valid {} file (version {}): object {}, operation {}, {} variables × "
        "orders 1-3, {} demonstrations",
        kind, h.version, m.object(), op, m.variables().size(), m.markov(0, 0, 1).num_sequences());
  }
  if (kind == kConfusionKind) {
    const io::ModelHeader h = io::ReadModelHeader(doc.root(), kind, kSystemFileVersion);
    doc.root().CheckKeys({"format", "version", "kind", "provenance", "object", "confusion"});
    const ConfusionMatrix c = ConfusionMatrix::FromJson(doc.root().At("confusion"));
    return fmt::format("valid {} file (version {}): object {}, {} operations, accuracy {:.1f} %",
                       kind, h.version, doc.root().At("object").Name(), c.operations.size(),
                       100 * c.Accuracy());
  }
  if (kind == kSettingsKind) {
    const io::ModelHeader h = io::ReadModelHeader(doc.root(), kind, kSystemFileVersion);
    doc.root().CheckKeys(
        {"format", "version", "kind", "provenance", "object", "operations", "optimisation"});
    const OptimiseResult r = OptimiseResultFromJson(doc.root().At("optimisation"));
    return fmt::format(
        "valid {} file (version {}): object {}, {} variables, P = {:.3f} after {} "
        "evaluations",
        kind, h.version, doc.root().At("object").Name(), r.settings.size(), r.performance,
        r.trace.size());
  }
  ThrowInputError(Location{.file = path, .json_pointer = "/kind"},
                  fmt::format("kind {}, expected one of {}, {}, {}", QuoteFound(kind),
                              kOperationModelKind, kConfusionKind, kSettingsKind));
}

std::map<std::string, ObjectSystem> TrainInformationSystem(const InformationSystem& system,
                                                           const SystemOptions& requested,
                                                           const Provenance& provenance) {
  const SystemOptions options = ForSetUp(system, requested);
  CheckObjectsExist(system, options);
  std::vector<const ObjectEntry*> objects;
  for (const auto& o : system.objects) {
    if (Selected(options, o.spec.name)) objects.push_back(&o);
  }
  std::map<std::string, ObjectSystem> out;
  // Objects one after another, each parallel inside (the weight search
  // segments its processes in parallel): the same thread use for any number
  // of objects, and progress in object order.
  for (size_t k = 0; k < objects.size(); ++k) {
    const ObjectEntry& o = *objects[k];
    ProgressTo(options.reporter, "training", static_cast<int64_t>(k),
               static_cast<int64_t>(objects.size()));
    const auto demos = LoadDemonstrations(system, o, {}, options);
    const auto processes = LoadProcesses(system, o, {}, options);
    SystemOptions quiet = options;
    quiet.reporter = nullptr;
    ObjectSystem trained = TrainObject(o.spec, demos, processes, system.workbench, quiet);
    SaveObjectSystem(system, o, trained, provenance);
    LogTo(options.reporter, LogLevel::kInfo,
          fmt::format(
              "{}: {} operations, {} demonstrations, {} processes; leave-one-out "
              "accuracy {:.1f} %, P = {:.3f}",
              o.spec.name, o.spec.operations.size(),
              [&] {
                size_t n = 0;
                for (const auto& d : demos) n += d.size();
                return n;
              }(),
              processes.size(), 100 * trained.confusion.Accuracy(),
              trained.optimisation.performance));
    out.emplace(o.spec.name, std::move(trained));
  }
  ProgressTo(options.reporter, "training", static_cast<int64_t>(objects.size()),
             static_cast<int64_t>(objects.size()));
  return out;
}

// ---------------------------------------------------------------------------
// Evaluation

namespace {

// section 3.2.4's multi-demonstration classification: the demonstrations of one
// configuration (one subject repeating one process at the same locations;
// without configuration metadata: the same folder steps), in folder order,
// in groups of five; an incomplete last group is left out.
std::vector<ProcessOutcome> GroupsOfFive(const std::vector<LoadedProcess>& processes,
                                         const std::vector<ProcessResult>& results,
                                         const ObjectSpec& object, const ClassifyOptions& options) {
  std::map<std::string, std::vector<size_t>> by_truth;  // ordered: deterministic
  for (size_t i = 0; i < processes.size(); ++i) {
    const ProcessEntry& e = *processes[i].entry;
    std::string key = processes[i].intended + "|" + e.recording.subject + "|";
    if (!processes[i].configuration.empty()) {
      key += processes[i].configuration;
    } else {
      for (const auto& s : e.steps) key += s.operation + "@" + s.location + "-";
    }
    by_truth[key].push_back(i);
  }
  std::vector<ProcessOutcome> out;
  for (const auto& [key, members] : by_truth) {
    for (size_t g = 0; g + 5 <= members.size(); g += 5) {
      std::vector<ProcessClassification> each;
      for (size_t k = g; k < g + 5; ++k) each.push_back(results[members[k]].classification);
      const ProcessClassification c = ClassifyProcessDemonstrations(each, options);
      ProcessOutcome o = results[members[g]].outcome;
      o.segmented.clear();
      o.classified.clear();
      o.classified_locations.clear();
      if (c.best >= 0) {
        o.classified = ObjectSpec::ProcessName(object.processes[static_cast<size_t>(c.best)]);
        o.classified_locations = c.matches[static_cast<size_t>(c.best)].locations;
      }
      out.push_back(std::move(o));
    }
  }
  return out;
}

// The process whose timelines the report draws: the first with three or more
// operations that was segmented perfectly, else the first with three or more.
size_t ExampleIndex(const std::vector<ProcessResult>& results) {
  std::optional<size_t> fallback;
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& o = results[i].outcome;
    if (o.truth.size() < 3) continue;
    if (!fallback) fallback = i;
    bool perfect = o.truth.size() == o.segmented.size();
    for (size_t k = 0; perfect && k < o.truth.size(); ++k) {
      perfect = o.truth[k].operation == o.segmented[k].operation;
    }
    if (perfect) return i;
  }
  return fallback.value_or(0);
}

void EvaluateProcesses(ObjectEvaluation& out, const ObjectSystem& trained, const ObjectSpec& object,
                       const Workbench& workbench, const std::vector<LoadedProcess>& processes,
                       const SystemOptions& options, std::vector<ProcessResult>& results) {
  results.assign(processes.size(), {});
  ParallelFor(static_cast<int64_t>(processes.size()), options.threads, [&](int64_t i) {
    results[static_cast<size_t>(i)] =
        RunProcess(trained, object, workbench, processes[static_cast<size_t>(i)], options);
  });
  for (const auto& r : results) out.outcomes.push_back(r.outcome);
}

void SetExample(ObjectEvaluation& out, const std::vector<LoadedProcess>& processes,
                const std::vector<ProcessResult>& results) {
  if (results.empty()) return;
  const size_t i = ExampleIndex(results);
  out.example = results[i];
  out.example_id = processes[i].entry->folder_name;
  for (const auto& s : processes[i].entry->steps) {
    out.example_truth.push_back(s.operation + "@" + s.location);
  }
}

ProcessMetrics Pool(const std::vector<ObjectEvaluation>& objects,
                    const std::vector<std::vector<ProcessOutcome>>& groups) {
  std::vector<ProcessOutcome> single, five;
  for (size_t k = 0; k < objects.size(); ++k) {
    single.insert(single.end(), objects[k].outcomes.begin(), objects[k].outcomes.end());
    five.insert(five.end(), groups[k].begin(), groups[k].end());
  }
  return ComputeMetrics(single, five);
}

bool HasCases(const ConfusionMatrix& c) { return c.counts.sum() > 0; }

// Over the objects with recognised demonstrations (held-out subjects can
// leave an object none); NaN when objects exist but none has any.
double MeanAccuracy(const std::vector<ObjectEvaluation>& objects) {
  if (objects.empty()) return 0;
  double sum = 0;
  int64_t n = 0;
  for (const auto& o : objects) {
    if (!HasCases(o.operations)) continue;
    sum += o.operations.Accuracy();
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

// Whether a process needs one of `codes`: among its performed steps or its
// intended process (ObjectSpec::ProcessName of its codes).
bool NeedsAny(const LoadedProcess& p, const std::set<std::string>& codes) {
  for (const auto& step : p.entry->steps) {
    if (codes.contains(step.operation)) return true;
  }
  for (const auto& code : SplitDashes(p.intended)) {
    if (codes.contains(code)) return true;
  }
  return false;
}

// The object as a fold without `left_out` sees it: its other operations in
// order, and only the processes that need none of them (the others cannot
// be candidates of section 3.2.4's classification).
ObjectSpec WithoutOperations(const ObjectSpec& object, const std::set<std::string>& left_out) {
  ObjectSpec out = object;
  std::erase_if(out.operations,
                [&](const OperationSpec& op) { return left_out.contains(op.code); });
  std::erase_if(out.processes, [&](const std::vector<std::string>& process) {
    return std::any_of(process.begin(), process.end(),
                       [&](const std::string& code) { return left_out.contains(code); });
  });
  return out;
}

std::vector<std::string> Subjects(const ObjectEntry& object) {
  std::set<std::string> s;
  for (const auto& op : object.operations) {
    for (const auto& d : op.demonstrations) s.insert(d.subject);
  }
  for (const auto& p : object.processes) s.insert(p.recording.subject);
  return {s.begin(), s.end()};
}

}  // namespace

Evaluation EvaluateSeedProtocol(const InformationSystem& system, const SystemOptions& requested) {
  const SystemOptions options = ForSetUp(system, requested);
  CheckObjectsExist(system, options);
  Evaluation ev;
  ev.protocol = "seed";
  std::vector<std::vector<ProcessOutcome>> groups;
  int64_t done = 0;
  for (const auto& o : system.objects) {
    if (!Selected(options, o.spec.name)) continue;
    ProgressTo(options.reporter, "evaluating (seed protocol)", done++,
               static_cast<int64_t>(options.objects.empty() ? system.objects.size()
                                                            : options.objects.size()));
    const auto start = std::chrono::steady_clock::now();
    const ObjectSystem trained = LoadObjectSystem(system, o);
    const auto processes = LoadProcesses(system, o, {}, options);
    ObjectEvaluation out;
    out.object = o.spec.name;
    out.operations = trained.confusion;  // section 4.1: leave-one-out over all demonstrations
    out.optimisation = trained.optimisation;
    std::vector<ProcessResult> results;
    EvaluateProcesses(out, trained, o.spec, system.workbench, processes, options, results);
    groups.push_back(GroupsOfFive(processes, results, o.spec, options.classify));
    out.metrics = ComputeMetrics(out.outcomes, groups.back());
    SetExample(out, processes, results);
    out.seconds = Seconds(start);
    ev.objects.push_back(std::move(out));
  }
  ev.overall = Pool(ev.objects, groups);
  ev.operation_accuracy = MeanAccuracy(ev.objects);
  return ev;
}

Evaluation EvaluateHeldOutSubjects(const InformationSystem& system,
                                   const SystemOptions& requested) {
  const SystemOptions options = ForSetUp(system, requested);
  CheckObjectsExist(system, options);
  Evaluation ev;
  ev.protocol = "subjects";
  std::vector<std::vector<ProcessOutcome>> groups;
  int64_t done = 0;
  const int64_t total = static_cast<int64_t>(options.objects.empty() ? system.objects.size()
                                                                     : options.objects.size());
  for (const auto& o : system.objects) {
    if (!Selected(options, o.spec.name)) continue;
    ProgressTo(options.reporter, "evaluating (held-out subjects)", done++, total);
    const auto start = std::chrono::steady_clock::now();
    ObjectEvaluation out;
    out.object = o.spec.name;
    out.operations.operations = Codes(o.spec);
    const auto n = static_cast<Eigen::Index>(o.spec.operations.size());
    out.operations.counts = Eigen::MatrixXd::Zero(n, n);
    std::vector<ProcessOutcome> object_groups;
    bool first_evaluated = true;
    for (const std::string& held_out : Subjects(o)) {
      if (!options.subjects.Accepts(held_out)) continue;
      SubjectFilter train_filter = options.subjects;
      train_filter.exclude.push_back(held_out);
      // Threshold tuning (pbd/tuning.h) sees only the fold's training subjects.
      SystemOptions fold_options = options;
      std::shared_ptr<const RecordingsByFolder> fold_recordings;
      if (options.fold_recordings) {
        fold_recordings = options.fold_recordings(held_out);
        fold_options.recordings = fold_recordings.get();
      }
      const SubjectFilter test_filter{.include = {held_out}};
      auto all_train_demos = LoadDemonstrations(system, o, train_filter, fold_options);
      const auto test_demos = LoadDemonstrations(system, o, test_filter, fold_options);
      const auto all_test_processes = LoadProcesses(system, o, test_filter, fold_options);
      // An operation only the held-out subject demonstrated has no model in
      // this fold: the fold is the object without it (see system.h).
      FoldEvaluation fold{.subject = held_out};
      std::set<std::string> missing;
      std::vector<size_t> kept;  // the fold's operation k is the object's kept[k]
      std::vector<std::vector<PrimitiveRecording>> train_demos;
      for (size_t op = 0; op < all_train_demos.size(); ++op) {
        if (all_train_demos[op].empty()) {
          missing.insert(o.spec.operations[op].code);
        } else {
          kept.push_back(op);
          train_demos.push_back(std::move(all_train_demos[op]));
        }
      }
      std::vector<LoadedProcess> test_processes;
      for (const auto& p : all_test_processes) {
        if (kept.empty() || NeedsAny(p, missing)) {
          ++fold.left_out_processes;
        } else {
          test_processes.push_back(p);
        }
      }
      for (size_t op = 0; op < o.spec.operations.size(); ++op) {
        const std::string& code = o.spec.operations[op].code;
        if (!missing.contains(code)) continue;
        fold.left_out.push_back({.operation = code,
                                 .demonstrations = static_cast<int64_t>(test_demos[op].size()),
                                 .processes = std::count_if(
                                     all_test_processes.begin(), all_test_processes.end(),
                                     [&](const LoadedProcess& p) { return NeedsAny(p, {code}); })});
      }
      if (kept.empty()) {
        fold.evaluated = false;
        out.folds.push_back(std::move(fold));
        continue;
      }
      const ObjectSpec spec = missing.empty() ? o.spec : WithoutOperations(o.spec, missing);
      std::vector<LoadedProcess> train_processes =
          LoadProcesses(system, o, train_filter, fold_options);
      std::erase_if(train_processes, [&](const LoadedProcess& p) { return NeedsAny(p, missing); });
      SystemOptions quiet = fold_options;
      quiet.reporter = nullptr;
      const ObjectSystem trained =
          TrainObject(spec, train_demos, train_processes, system.workbench, quiet);
      if (first_evaluated) out.optimisation = trained.optimisation;
      // Single operations of the held-out subject, recognised by models that
      // never saw them.
      for (size_t k = 0; k < kept.size(); ++k) {
        for (const auto& d : test_demos[kept[k]]) {
          const OperationScores s = RecogniseOperation(trained.model, d);
          out.operations.counts(static_cast<Eigen::Index>(kept[k]),
                                static_cast<Eigen::Index>(kept[static_cast<size_t>(s.best)])) += 1;
          ++fold.demonstrations;
          if (static_cast<size_t>(s.best) == k) ++fold.correct;
        }
      }
      std::vector<ProcessResult> results;
      EvaluateProcesses(out, trained, spec, system.workbench, test_processes, fold_options,
                        results);
      fold.processes = static_cast<int64_t>(test_processes.size());
      const auto g = GroupsOfFive(test_processes, results, spec, fold_options.classify);
      object_groups.insert(object_groups.end(), g.begin(), g.end());
      // The example's operation indices must be the object's: only from a
      // fold that kept every operation.
      if (first_evaluated && missing.empty()) SetExample(out, test_processes, results);
      first_evaluated = false;
      out.folds.push_back(std::move(fold));
    }
    out.metrics = ComputeMetrics(out.outcomes, object_groups);
    groups.push_back(std::move(object_groups));
    out.seconds = Seconds(start);
    ev.objects.push_back(std::move(out));
  }
  ev.overall = Pool(ev.objects, groups);
  ev.operation_accuracy = MeanAccuracy(ev.objects);
  return ev;
}

const std::map<std::string, double>& PublishedFigures() {
  // Seed 003 section 4.1 (Fig. 14) and section 4.2 (Fig. 17, text): the averages the paper
  // states; section 4.2's figures exclude the screwdriver.
  static const std::map<std::string, double> kFigures = {
      {"operation_accuracy", 0.764},
      {"op_perfect", 0.40},
      {"op_100", 0.70},
      {"op_50", 0.95},
      {"loc_perfect", 0.35},
      {"proc_classification", 0.70},
      {"proc_perfect", 0.50},
      {"proc_classification5", 0.90},
      {"proc_perfect5", 0.75},
  };
  return kFigures;
}

ProcessMetrics PooledMetrics(const Evaluation& evaluation, std::string_view excluded) {
  std::vector<ProcessOutcome> single;
  double c5 = 0, p5 = 0;
  int64_t groups = 0, located5 = 0;
  for (const auto& o : evaluation.objects) {
    if (o.object == excluded) continue;
    single.insert(single.end(), o.outcomes.begin(), o.outcomes.end());
    if (o.metrics.groups == 0) continue;  // its "5" metrics are undefined
    c5 += *o.metrics.proc_classification5 * static_cast<double>(o.metrics.groups);
    groups += o.metrics.groups;
    if (!o.metrics.proc_perfect5) continue;  // no located group (no position sensor)
    p5 += *o.metrics.proc_perfect5 * static_cast<double>(o.metrics.groups);
    located5 += o.metrics.groups;
  }
  ProcessMetrics m = ComputeMetrics(single);
  m.groups = groups;
  if (groups > 0) {
    m.proc_classification5 = c5 / static_cast<double>(groups);
  }
  if (located5 > 0) m.proc_perfect5 = p5 / static_cast<double>(located5);
  return m;
}

namespace {

// Held-out subjects: what every fold evaluated and left out.
io::Json FoldsToJson(const std::vector<FoldEvaluation>& folds) {
  io::Json out = io::Json::array();
  for (const auto& f : folds) {
    io::Json left_out = io::Json::array();
    for (const auto& l : f.left_out) {
      left_out.push_back({{"operation", l.operation},
                          {"demonstrations", l.demonstrations},
                          {"processes", l.processes}});
    }
    out.push_back({{"subject", f.subject},
                   {"evaluated", f.evaluated},
                   {"demonstrations", f.demonstrations},
                   {"processes", f.processes},
                   {"left_out_processes", f.left_out_processes},
                   {"left_out", std::move(left_out)}});
  }
  return out;
}

}  // namespace

nlohmann::ordered_json EvaluationToJson(const std::vector<Evaluation>& evaluations,
                                        const Provenance& provenance) {
  io::Json out;
  out["format"] = "apprentice-pbd-evaluation";
  out["version"] = 1;
  out["provenance"] = io::ProvenanceToJson(provenance);
  io::Json published = io::Json::object();
  for (const auto& [k, v] : PublishedFigures()) published[k] = v;
  out["published"] = published;
  out["protocols"] = io::Json::array();
  for (const auto& ev : evaluations) {
    io::Json p;
    p["protocol"] = ev.protocol;
    p["operation_accuracy"] = std::isnan(ev.operation_accuracy)
                                  ? io::Json(nullptr)
                                  : io::FiniteNumber(ev.operation_accuracy, "operation accuracy");
    p["overall"] = ToJson(ev.overall);
    // section 4.2 reports its averages without the screwdriver.
    p["overall_without_screwdriver"] = ToJson(PooledMetrics(ev, "screwdriver"));
    p["objects"] = io::Json::array();
    for (const auto& o : ev.objects) {
      io::Json j;
      j["object"] = o.object;
      j["operation_accuracy"] = HasCases(o.operations)
                                    ? io::FiniteNumber(o.operations.Accuracy(), "accuracy")
                                    : io::Json(nullptr);
      j["metrics"] = ToJson(o.metrics);
      j["confusion"] = o.operations.ToJson();
      j["settings"] = ToJson(o.optimisation).at("settings");
      if (ev.protocol == "subjects") j["folds"] = FoldsToJson(o.folds);
      p["objects"].push_back(j);
    }
    out["protocols"].push_back(p);
  }
  return out;
}

}  // namespace apprentice::pbd
