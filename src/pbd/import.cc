// SPDX-License-Identifier: Apache-2.0
// A labelled dataset into an information system and back (docs/formats.md
// section 11.18). The import decides only what each recording is (object,
// operation demonstration or process, steps, locations, folder suffix);
// InformationSystemWriter writes the tree exactly as `pbd generate` does.
#include "apprentice/pbd/import.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/json.h"
#include "apprentice/io/labels_csv.h"
#include "apprentice/pbd/information_system.h"
#include "information_system_files.h"

namespace apprentice::pbd {

namespace fs = std::filesystem;

using namespace internal;

namespace {

constexpr std::string_view kLocationLevel = "location";

std::vector<std::string> SplitAt(const std::string& text, char separator) {
  std::vector<std::string> parts;
  size_t begin = 0;
  for (size_t k = 0; k <= text.size(); ++k) {
    if (k == text.size() || text[k] == separator) {
      parts.push_back(text.substr(begin, k - begin));
      begin = k + 1;
    }
  }
  return parts;
}

// The names `name` gives to `items`, for messages.
template <class T, class Name>
std::vector<std::string> NamesOf(const std::vector<T>& items, Name name) {
  std::vector<std::string> names;
  for (const auto& item : items) names.push_back(name(item));
  return names;
}

std::vector<std::string> ObjectNames(const Catalogue& catalogue) {
  return NamesOf(catalogue.objects, [](const ObjectSpec& o) { return o.name; });
}

std::vector<std::string> OperationCodes(const ObjectSpec& object) {
  return NamesOf(object.operations, [](const OperationSpec& op) { return op.code; });
}

std::vector<std::string> AreaNames(const Workbench& workbench) {
  return NamesOf(workbench.areas, [](const LocationArea& a) { return a.name; });
}

std::vector<std::string> ProcessNames(const ObjectSpec& object) {
  return NamesOf(object.processes, ObjectSpec::ProcessName);
}

bool HasArea(const Workbench& workbench, std::string_view name) {
  for (const auto& a : workbench.areas) {
    if (a.name == name) return true;
  }
  return false;
}

// The folder suffix of a process (docs/formats.md section 11.18): its id, less
// the "<object>-proc-" that `pbd generate` puts before subject and index (the
// object is the folder's parent already), in the characters a suffix allows.
std::string SuffixOf(const std::string& id, const std::string& object) {
  std::string s = id;
  const std::string prefix = object + "-proc-";
  if (s.size() > prefix.size() && s.rfind(prefix, 0) == 0) s = s.substr(prefix.size());
  for (char& c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_';
    if (!ok) c = '_';
  }
  return s;
}

// Checks one dataset and plans its recordings, collecting every problem.
class Planner {
 public:
  Planner(const std::string& dir, const io::DatasetIndex& index, const Catalogue& catalogue,
          const ImportOptions& options)
      : dir_(dir), index_(index), catalogue_(catalogue), options_(options) {}

  struct Planned {
    size_t demonstration = 0;
    const ObjectSpec* object = nullptr;
    WriterRecording recording;  // raw is set once the copies are final
  };

  std::vector<Planned> Plan(std::vector<Demonstration>& demos) {
    CheckLevels();
    std::vector<Planned> plan;
    std::set<std::string> ids;
    std::map<std::string, std::set<std::string>> suffixes;  // per object
    for (size_t i = 0; i < demos.size(); ++i) {
      std::optional<Planned> p = PlanOne(i, demos[i], ids);
      if (!p) continue;
      if (!p->recording.steps.empty()) {
        std::set<std::string>& used = suffixes[p->object->name];
        const std::string base = p->recording.suffix;
        for (int k = 2; !used.insert(p->recording.suffix).second; ++k) {
          p->recording.suffix = fmt::format("{}-{}", base, k);
        }
      }
      plan.push_back(std::move(*p));
    }
    if (!problems_.empty()) throw InputError(std::move(problems_));
    return plan;
  }

 private:
  // Where a problem of demonstration i's index entry is reported.
  Location At(size_t i, const std::string& tail) const {
    if (!options_.index_file.empty()) {
      Location where{.file = options_.index_file};
      where.json_pointer = fmt::format("/demonstrations/{}{}", i, tail);
      return where;
    }
    const auto& streams = index_.demonstrations[i].streams;
    return Location{.file = streams.empty() ? dir_ : PathIn(dir_, streams.front().second.file)};
  }
  Location IndexRoot() const {
    return Location{.file = options_.index_file.empty() ? dir_ : options_.index_file};
  }
  void Add(Location where, std::string message) {
    problems_.push_back(Diagnostic{std::move(where), std::move(message)});
  }

  void CheckLevels() {
    std::vector<std::string> levels;
    for (const auto& [name, v] : index_.levels) levels.push_back(name);
    if (!index_.levels.contains(options_.operation_level)) {
      Add(IndexRoot(),
          fmt::format("no label level \"{}\", expected the operation labels (the dataset's levels: "
                      "{})",
                      options_.operation_level, JoinQuoted(levels)));
    }
    if (!options_.object.empty()) {
      const std::vector<std::string> objects = ObjectNames(catalogue_);
      if (std::find(objects.begin(), objects.end(), options_.object) == objects.end()) {
        Add(IndexRoot(), fmt::format("--object {} is not in the catalogue, expected one of {}",
                                     QuoteFound(options_.object), JoinQuoted(objects)));
      }
    }
    if (options_.require_process_level && !index_.levels.contains(options_.process_level)) {
      Add(IndexRoot(),
          fmt::format("no label level \"{}\", expected the process labels (the dataset's levels: "
                      "{})",
                      options_.process_level, JoinQuoted(levels)));
    }
    if (!problems_.empty()) throw InputError(std::move(problems_));
  }

  const ObjectSpec* ObjectOf(size_t i, const Demonstration& d) {
    const std::string* named = d.FindMetadata("object");
    if (named == nullptr && options_.object.empty()) {
      Add(At(i, "/metadata"),
          fmt::format("no metadata \"object\", expected the recording's object (one of {}) or "
                      "--object for a one-object dataset",
                      JoinQuoted(ObjectNames(catalogue_))));
      return nullptr;
    }
    if (named != nullptr && !options_.object.empty() && *named != options_.object) {
      Add(At(i, "/metadata/object"),
          fmt::format("metadata \"object\" is \"{}\", expected \"{}\" (--object)", *named,
                      options_.object));
      return nullptr;
    }
    const std::string& name = named != nullptr ? *named : options_.object;
    for (const auto& o : catalogue_.objects) {
      if (o.name == name) return &o;
    }
    Add(named != nullptr ? At(i, "/metadata/object") : IndexRoot(),
        fmt::format("object {} is not in the catalogue, expected one of {}", QuoteFound(name),
                    JoinQuoted(ObjectNames(catalogue_))));
    return nullptr;
  }

  // The rows of the operation label file: one step each (a track would merge
  // a grasp and its regrasp).
  std::optional<Segments> OperationSegments(size_t i, const Demonstration& d,
                                            const ObjectSpec& object) {
    const auto& labels = index_.demonstrations[i].labels;
    const auto lf = labels.find(options_.operation_level);
    if (lf == labels.end()) {
      Add(At(i, "/labels"),
          fmt::format("no label file of level \"{}\", expected the recording's operation segments",
                      options_.operation_level));
      return std::nullopt;
    }
    const std::string path = PathIn(dir_, lf->second.file);
    const std::vector<io::RawSegment> raw =
        io::ParseLabelCsv(io::ReadInputFile(path), path, lf->second.units);
    LabelVocabulary vocabulary = index_.levels.at(options_.operation_level);
    Segments segments =
        io::ResolveSegments(raw, path, lf->second.units, d.primary_stream(), vocabulary, false);
    if (segments.empty()) {
      Add(Location{.file = path},
          "no operation segment (every frame is unlabelled), expected at least one");
      return std::nullopt;
    }
    bool ok = true;
    for (size_t k = 0; k < segments.size(); ++k) {
      const std::string& code = vocabulary.Name(segments[k].label);
      const std::vector<std::string> codes = OperationCodes(object);
      if (std::find(codes.begin(), codes.end(), code) != codes.end()) continue;
      const io::RawSegment& row = raw[k];
      Add(Location{.file = path, .line = row.line, .column = row.label_column},
          fmt::format("expected one of the operations of object \"{}\" ({}), found {}", object.name,
                      JoinQuoted(OperationCodes(object)), QuoteFound(code)));
      ok = false;
    }
    if (!ok) return std::nullopt;
    return segments;
  }

  // The process the recording names, if any: its process label (one over the
  // recording) and metadata "process" must agree. "" = none; nullopt = an error.
  std::optional<std::string> ProcessOf(size_t i, Demonstration& d, const ObjectSpec& object) {
    std::string process;
    Location where;
    const auto& labels = index_.demonstrations[i].labels;
    if (const auto lf = labels.find(options_.process_level); lf != labels.end()) {
      const LabelVocabulary& vocabulary = index_.levels.at(options_.process_level);
      std::set<int32_t> seen;
      for (const int32_t id : d.FindLabels(options_.process_level)->labels()) {
        if (id != kUnlabelled) seen.insert(id);
      }
      where = Location{.file = PathIn(dir_, lf->second.file)};
      if (seen.size() > 1) {
        std::vector<std::string> names;
        for (const int32_t id : seen) names.push_back(vocabulary.Name(id));
        Add(where,
            fmt::format("labels {}, expected one process over the recording", JoinQuoted(names)));
        return std::nullopt;
      }
      if (!seen.empty()) process = vocabulary.Name(*seen.begin());
    }
    if (const std::string* named = d.FindMetadata("process"); named != nullptr) {
      if (!process.empty() && *named != process) {
        Add(At(i, "/metadata/process"),
            fmt::format("metadata \"process\" is \"{}\", expected \"{}\" (its process label)",
                        *named, process));
        return std::nullopt;
      }
      process = *named;
      where = At(i, "/metadata/process");
    }
    if (process.empty()) return process;
    const std::vector<std::string> codes = SplitAt(process, '-');
    for (const auto& p : object.processes) {
      if (p == codes) {
        d.metadata.emplace("process", process);  // carried into recording.json
        return process;
      }
    }
    Add(where, fmt::format("process {} is not one of object \"{}\"'s processes, expected one of {}",
                           QuoteFound(process), object.name, JoinQuoted(ProcessNames(object))));
    return std::nullopt;
  }

  // The location of every step: the location label at its first frame, else
  // metadata "locations" when it has one entry per step, else "".
  std::optional<std::vector<std::string>> LocationsOf(size_t i, const Demonstration& d,
                                                      const Segments& segments) {
    std::vector<std::string> locations(segments.size());
    const auto& labels = index_.demonstrations[i].labels;
    const Workbench& bench = catalogue_.workbench;
    const std::string expected =
        fmt::format("an area of the workbench ({})", JoinQuoted(AreaNames(bench)));
    if (const auto lf = labels.find(options_.location_level); lf != labels.end()) {
      const LabelVocabulary& vocabulary = index_.levels.at(options_.location_level);
      const LabelTrack& track = *d.FindLabels(options_.location_level);
      for (size_t k = 0; k < segments.size(); ++k) {
        const int32_t id = track[segments[k].start];
        if (id == kUnlabelled) continue;
        locations[k] = vocabulary.Name(id);
        if (!HasArea(bench, locations[k])) {
          Add(Location{.file = PathIn(dir_, lf->second.file)},
              fmt::format("frame {} (step {}): expected {}, found {}", segments[k].start, k + 1,
                          expected, QuoteFound(locations[k])));
          return std::nullopt;
        }
      }
      return locations;
    }
    const std::string* listed = d.FindMetadata("locations");
    if (listed == nullptr) return locations;
    const std::vector<std::string> parts = SplitAt(*listed, '-');
    if (parts.size() != segments.size()) return locations;  // intended, not performed
    for (size_t k = 0; k < parts.size(); ++k) {
      if (!parts[k].empty() && !HasArea(bench, parts[k])) {
        Add(At(i, "/metadata/locations"), fmt::format("entry {}: expected {} or \"\", found {}",
                                                      k + 1, expected, QuoteFound(parts[k])));
        return std::nullopt;
      }
    }
    return parts;
  }

  std::optional<Planned> PlanOne(size_t i, Demonstration& d, std::set<std::string>& ids) {
    if (!IsFileName(d.id)) {
      Add(At(i, "/id"),
          fmt::format("expected an id that is a plain folder name (letters, digits, '_', '-', "
                      "'.', not starting with '.' or '-'), found {}",
                      QuoteFound(d.id)));
      return std::nullopt;
    }
    if (!ids.insert(d.id).second) {
      Add(At(i, "/id"),
          fmt::format("id \"{}\" is used by another recording, expected unique ids", d.id));
      return std::nullopt;
    }
    const ObjectSpec* object = ObjectOf(i, d);
    if (object == nullptr) return std::nullopt;
    std::optional<Segments> segments;
    try {
      segments = OperationSegments(i, d, *object);
    } catch (const InputError& e) {
      problems_.insert(problems_.end(), e.diagnostics().begin(), e.diagnostics().end());
    }
    if (!segments) return std::nullopt;
    const std::optional<std::string> process = ProcessOf(i, d, *object);
    if (!process) return std::nullopt;
    const std::optional<std::vector<std::string>> locations = LocationsOf(i, d, *segments);
    if (!locations) return std::nullopt;

    const TimeSeries& primary = d.primary_stream();
    Planned p{.demonstration = i, .object = object};
    for (size_t k = 0; k < segments->size(); ++k) {
      const Segment& s = (*segments)[k];
      const std::string& code = index_.levels.at(options_.operation_level).Name(s.label);
      p.recording.truth.push_back(TruthSegment{.operation = code,
                                               .location = (*locations)[k],
                                               .start_s = primary.Time(s.start),
                                               .end_s = primary.Time(s.end)});
    }
    // A process: named, or several segments (then named by its steps).
    if (!process->empty() || segments->size() > 1) {
      for (const auto& t : p.recording.truth) {
        p.recording.steps.push_back(ProcessStep{.operation = t.operation, .location = t.location});
      }
      p.recording.suffix = SuffixOf(d.id, object->name);
      return p;
    }
    p.recording.operation = p.recording.truth.front().operation;
    if (const std::string* op = d.FindMetadata("operation");
        op != nullptr && *op != p.recording.operation) {
      Add(At(i, "/metadata/operation"),
          fmt::format("metadata \"operation\" is \"{}\", expected \"{}\" (its operation label)",
                      *op, p.recording.operation));
      return std::nullopt;
    }
    return p;
  }

  const std::string& dir_;
  const io::DatasetIndex& index_;
  const Catalogue& catalogue_;
  const ImportOptions& options_;
  std::vector<Diagnostic> problems_;
};

}  // namespace

ImportSummary ImportInformationSystem(const std::string& root, const std::string& dir,
                                      const io::DatasetIndex& index, const Catalogue& catalogue,
                                      const primitives::PrimitiveConfig& config,
                                      const ImportOptions& options) {
  Validate(catalogue);
  Planner planner(dir, index, catalogue, options);
  const Dataset dataset = io::LoadIndexedDataset(dir, index, {.reporter = options.reporter});
  // Copies: a process label becomes metadata "process".
  std::vector<Demonstration> demos = dataset.demonstrations();
  std::vector<Planner::Planned> plan = planner.Plan(demos);

  Catalogue written{.workbench = catalogue.workbench, .objects = {}};
  std::map<std::string, std::vector<WriterRecording>> batches;
  ImportSummary summary;
  for (auto& p : plan) {
    p.recording.raw = &demos[p.demonstration];
    batches[p.object->name].push_back(std::move(p.recording));
  }
  for (const auto& o : catalogue.objects) {
    if (batches.contains(o.name)) written.objects.push_back(o);
  }
  if (written.objects.empty()) {
    ThrowInputError(Location{.file = options.index_file.empty() ? dir : options.index_file},
                    "no recordings, expected at least one to import");
  }
  io::Json generator;
  generator["name"] = "apprentice pbd import";
  generator["dataset"] = index.name;
  auto writer = InformationSystemWriter::Create(root, written, config, std::move(generator));
  for (const auto& o : written.objects) {
    const std::vector<WriterRecording>& batch = batches.at(o.name);
    writer.Add(o.name, batch);
    ++summary.objects;
    for (const auto& r : batch) {
      ++(r.steps.empty() ? summary.operation_demonstrations : summary.processes);
      summary.frames += r.raw->primary_stream().num_frames();
    }
  }
  writer.Commit();
  return summary;
}

// ---------------------------------------------------------------------------
// Export

ImportSummary ExportInformationSystem(const std::string& root, const std::string& dir) {
  const InformationSystem system = OpenInformationSystem(root);
  const std::string index_path = PathIn(root, io::kDatasetIndexFile);
  if (!IsRegularFile(index_path)) {
    ThrowInputError(Location{.file = index_path},
                    "does not exist: the information system has no recordings, expected at least "
                    "one to export");
  }
  const io::DatasetIndex index = io::ReadDatasetIndex(root);
  const Dataset dataset = io::LoadDataset(root);
  const Catalogue catalogue = system.catalogue();

  io::DatasetIndex out;
  out.name = index.name;
  out.streams = index.streams;
  out.time_columns = index.time_columns;
  out.levels = index.levels;
  const std::vector<std::string> areas = AreaNames(catalogue.workbench);
  const LabelVocabulary locations(areas);
  if (!areas.empty()) out.levels[std::string(kLocationLevel)] = locations;

  auto folder = io::FolderTransaction::Begin(dir, {.writer = "export", .content = "dataset"});
  ImportSummary summary;
  summary.objects = static_cast<int64_t>(system.objects.size());
  for (size_t i = 0; i < index.demonstrations.size(); ++i) {
    const io::DemonstrationEntry& e = index.demonstrations[i];
    const Demonstration& d = dataset[i];
    io::DemonstrationEntry x;
    x.id = e.id;
    x.subject = e.subject;
    x.trial = e.trial;
    x.metadata = e.metadata;
    for (const auto& [name, sf] : e.streams) {
      const std::string file = fmt::format("{}.{}.csv", e.id, name);
      io::WritePlainFile(folder.PathOf(file), io::ReadInputFile(PathIn(root, sf.file)));
      x.streams.emplace_back(name, io::StreamFile{.file = file, .rate_hz = sf.rate_hz});
    }
    const auto lf = e.labels.find(std::string(kOperationLevel));
    if (lf == e.labels.end()) {
      Location where{.file = index_path};
      where.json_pointer = fmt::format("/demonstrations/{}/labels", i);
      ThrowInputError(where, fmt::format("recording \"{}\" has no operation labels (no truth "
                                         "segment covers a frame), expected them to export it",
                                         e.id));
    }
    const std::string labels = fmt::format("{}.{}.labels.csv", e.id, kOperationLevel);
    io::WritePlainFile(folder.PathOf(labels), io::ReadInputFile(PathIn(root, lf->second.file)));
    x.labels[std::string(kOperationLevel)] =
        io::LabelFile{.file = labels, .units = lf->second.units};

    // The locations on the frames the operation labels cover.
    const std::string recording = fs::path(PathIn(root, lf->second.file)).parent_path().string();
    const std::vector<TruthSegment> truth = ReadTruthFile(PathIn(recording, kTruthFile));
    std::vector<Segment> located;
    const std::vector<Segment> frames = TruthFrames(d.primary_stream(), truth);
    for (const Segment& s : frames) {
      const std::string& area = truth[static_cast<size_t>(s.label)].location;
      if (area.empty()) continue;
      located.push_back(Segment{.start = s.start, .end = s.end, .label = locations.Id(area)});
    }
    if (!located.empty()) {
      const std::string file = fmt::format("{}.{}.labels.csv", e.id, kLocationLevel);
      io::WritePlainFile(folder.PathOf(file),
                         io::FormatLabelCsv(Segments(std::move(located)), locations));
      x.labels[std::string(kLocationLevel)] =
          io::LabelFile{.file = file, .units = io::LabelUnits::kFrames};
    }
    ++(e.metadata.contains("process") ? summary.processes : summary.operation_demonstrations);
    summary.frames += d.primary_stream().num_frames();
    out.demonstrations.push_back(std::move(x));
  }
  io::WritePlainFile(folder.PathOf(std::string(io::kDatasetIndexFile)),
                     io::DumpJson(io::DatasetIndexToJson(out)));
  io::WritePlainFile(folder.PathOf("catalogue.json"), io::DumpJson(ToJson(catalogue)));
  folder.Commit();
  return summary;
}

}  // namespace apprentice::pbd
