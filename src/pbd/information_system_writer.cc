// SPDX-License-Identifier: Apache-2.0
// Writing an information system (docs/formats.md section 11.13) through one
// io::FolderTransaction: nothing is visible under ROOT before Commit.
#include <algorithm>
#include <exception>
#include <filesystem>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/file.h"
#include "apprentice/io/labels_csv.h"
#include "apprentice/pbd/information_system.h"
#include "information_system_files.h"

namespace apprentice::pbd {

namespace fs = std::filesystem;

using namespace internal;

// The truth on the primary stream's frames for dataset.json: a segment covers
// the frames whose time is in [start, end) (docs/formats.md section 3); overlaps are
// cut at the previous end and segments covering no frame are dropped. Frames,
// not seconds, so that no tolerance rule of the label reader can reject what
// the generator's times give.
std::vector<Segment> internal::TruthFrames(const TimeSeries& primary,
                                           std::span<const TruthSegment> truth) {
  std::vector<Segment> segments;
  int64_t previous_end = 0;
  for (size_t k = 0; k < truth.size(); ++k) {
    const TruthSegment& t = truth[k];
    const int64_t begin = std::max(primary.FrameAtOrAfter(t.start_s), previous_end);
    const int64_t end = primary.FrameAtOrAfter(t.end_s);
    if (end <= begin) continue;
    segments.push_back(Segment{.start = begin, .end = end, .label = static_cast<int32_t>(k)});
    previous_end = end;
  }
  return segments;
}

namespace {

// Recordings extracted in parallel before their files are written in order:
// enough to keep every thread busy, few enough that the files held in memory
// stay small (a 40 s recording is about 1 MB of text).
constexpr size_t kBatchSize = 32;

// The truth in frames (TruthFrames), labelled with operation ids.
std::string TruthLabels(const TimeSeries& primary, std::span<const TruthSegment> truth,
                        const LabelVocabulary& vocabulary) {
  std::vector<Segment> segments = TruthFrames(primary, truth);
  if (segments.empty()) return "";
  for (auto& s : segments) s.label = vocabulary.Id(truth[static_cast<size_t>(s.label)].operation);
  return io::FormatLabelCsv(Segments(std::move(segments)), vocabulary);
}

std::vector<StreamDefinition> StreamDefinitions(const Demonstration& raw) {
  std::vector<StreamDefinition> defs;
  for (const auto& [name, series] : raw.streams) {
    defs.push_back(StreamDefinition{.name = name, .channels = series.channels()});
  }
  return defs;
}

std::string DescribeStreams(const std::vector<StreamDefinition>& defs) {
  std::string out;
  for (const auto& d : defs) {
    std::string channels;
    for (const auto& c : d.channels) channels += (channels.empty() ? "" : ",") + c.name;
    out += fmt::format("{}{}({})", out.empty() ? "" : " ", d.name, channels);
  }
  return out;
}

std::string CalibrationJson(const ObjectSpec& object, const OperationSpec& op) {
  io::Json j;
  j["format"] = kCalibrationFormat;
  j["version"] = kCalibrationVersion;
  j["operation"] = op.code;
  j["calibration"] = io::VectorToJson(op.calibration, "calibration");
  j["object_length_m"] = io::FiniteNumber(object.length_m, "object_length_m");
  return io::DumpJson(j);
}

}  // namespace

// ---------------------------------------------------------------------------
// Writer

InformationSystemWriter InformationSystemWriter::Create(const std::string& root,
                                                        const Catalogue& catalogue,
                                                        const primitives::PrimitiveConfig& config,
                                                        io::Json generator) {
  Validate(catalogue);
  if (catalogue.objects.empty()) {
    throw InvalidArgument("information system: expected a catalogue with at least one object");
  }
  (void)primitives::ConfigToJson(config);  // validates
  if (!generator.is_null() && !generator.is_object()) {
    throw InvalidArgument(fmt::format(
        "information system: expected the generator settings as a JSON object, found {}",
        QuoteFound(generator.dump())));
  }
  if (root.empty()) throw InvalidArgument("information system: expected a folder, found \"\"");
  InformationSystemWriter w;
  w.folder_.emplace(
      io::FolderTransaction::Begin(root, {.writer = "writer", .content = "information system"}));
  w.root_ = w.folder_->target();
  w.catalogue_ = catalogue;
  w.config_ = config;
  w.config_.streams.stream_files.clear();
  w.generator_ = std::move(generator);

  io::WritePlainFile(PathIn(w.folder_->path(), kWorkbenchFile),
                     io::DumpJson(ToJson(catalogue.workbench)));
  io::WritePlainFile(PathIn(w.folder_->path(), kPrimitivesFile),
                     io::DumpJson(primitives::ConfigToJson(w.config_)));
  for (const auto& object : catalogue.objects) {
    const std::string folder = PathIn(w.folder_->path(), object.name);
    MakeFolder(PathIn(folder, "configuration"));
    MakeFolder(PathIn(folder, "processes"));
    io::WritePlainFile(PathIn(folder, kObjectFile), io::DumpJson(ToJson(object)));
    for (const auto& op : object.operations) {
      const std::string op_folder = PathIn(folder, op.code);
      MakeFolder(PathIn(op_folder, "models"));
      MakeFolder(PathIn(op_folder, "demonstrations"));
      io::WritePlainFile(PathIn(op_folder, kCalibrationFile), CalibrationJson(object, op));
      w.operation_vocabulary_.Add(op.code);
    }
  }
  return w;
}

InformationSystemWriter::InformationSystemWriter(InformationSystemWriter&& other) noexcept =
    default;

InformationSystemWriter::~InformationSystemWriter() = default;

void InformationSystemWriter::Add(const std::string& object_name,
                                  std::span<const WriterRecording> recordings) {
  APPRENTICE_DEMAND(folder_.has_value());
  const ObjectSpec& object = catalogue_.object(object_name);
  const Workbench& workbench = catalogue_.workbench;

  // 1. Check everything before writing anything.
  struct Planned {
    std::string folder;  // relative to ROOT
    std::vector<TruthSegment> truth;
    std::map<std::string, std::string> metadata;
  };
  std::vector<Planned> plan;
  std::vector<StreamDefinition> streams = streams_;
  std::set<std::string> batch_ids;
  std::set<std::string> batch_folders;
  for (size_t k = 0; k < recordings.size(); ++k) {
    const WriterRecording& r = recordings[k];
    if (r.raw == nullptr) {
      throw InvalidArgument(fmt::format("recording {}: expected a demonstration, found none", k));
    }
    const Demonstration& d = *r.raw;
    if (!IsFileName(d.id)) {
      throw InvalidArgument(fmt::format(
          "recording {}: demonstration id {}: expected a plain folder name (letters, digits, '_', "
          "'-', '.', not starting with '.' or '-')",
          k, QuoteFound(d.id)));
    }
    if (ids_.contains(d.id) || !batch_ids.insert(d.id).second) {
      throw InvalidArgument(fmt::format(
          "demonstration id \"{}\" is already in the information system, expected unique ids",
          d.id));
    }
    CheckStreamNames(d);
    const auto defs = StreamDefinitions(d);
    if (streams.empty()) {
      streams = defs;
    } else if (defs != streams) {
      throw InvalidArgument(fmt::format(
          "demonstration \"{}\": streams {}, expected the streams of the first recording {} (one "
          "dataset.json indexes them all)",
          d.id, DescribeStreams(defs), DescribeStreams(streams)));
    }
    Planned p;
    p.metadata = d.metadata;
    p.metadata["object"] = object.name;
    if (!r.operation.empty()) {
      if (!r.steps.empty() || !r.suffix.empty()) {
        throw InvalidArgument(fmt::format(
            "demonstration \"{}\": expected an operation code or process steps, found both", d.id));
      }
      (void)object.OperationIndex(r.operation);
      p.folder = fmt::format("{}/{}/demonstrations/{}", object.name, r.operation, d.id);
      p.metadata["operation"] = r.operation;
      p.metadata.erase("process");
      p.truth = r.truth;
      if (p.truth.empty()) {
        const TimeSeries& primary = d.primary_stream();
        p.truth.push_back(TruthSegment{.operation = r.operation,
                                       .start_s = primary.start_time(),
                                       .end_s = primary.end_time()});
      }
    } else {
      if (r.steps.empty()) {
        throw InvalidArgument(fmt::format(
            "demonstration \"{}\": expected an operation code or process steps, found neither",
            d.id));
      }
      std::vector<std::string> codes;
      std::string locations;
      for (const auto& s : r.steps) {
        (void)object.OperationIndex(s.operation);
        if (!s.location.empty()) (void)workbench.area(s.location);
        codes.push_back(s.operation);
        locations += (codes.size() == 1 ? "" : "-") + s.location;
      }
      p.folder = fmt::format("{}/processes/{}", object.name, ProcessFolderName(r.steps, r.suffix));
      // The recording's own "process" and "locations" win: the demonstrator
      // records the intended process there, while the folder name lists what
      // was performed (regrasps and superfluous operations included).
      p.metadata.emplace("process", ObjectSpec::ProcessName(codes));
      p.metadata.emplace("locations", locations);
      p.metadata.erase("operation");
      p.truth = r.truth;
    }
    CheckTruth(p.truth);
    for (const auto& t : p.truth) {
      (void)object.OperationIndex(t.operation);
      if (!t.location.empty()) (void)workbench.area(t.location);
    }
    if (folders_.contains(p.folder) || !batch_folders.insert(p.folder).second) {
      throw InvalidArgument(fmt::format(
          "demonstration \"{}\": folder {} is already used, expected a new folder (another "
          "suffix)",
          d.id, p.folder));
    }
    plan.push_back(std::move(p));
  }

  // 2. Extract in parallel, write in order; undo this call's folders on failure.
  std::vector<std::string> written;
  std::vector<io::DemonstrationEntry> new_entries;
  try {
    for (size_t begin = 0; begin < recordings.size(); begin += kBatchSize) {
      const size_t end = std::min(begin + kBatchSize, recordings.size());
      const auto n = static_cast<int64_t>(end - begin);
      std::vector<std::vector<FileContent>> files(static_cast<size_t>(n));
      // Each recording's files depend on it alone, so the thread count cannot
      // change a byte; ParallelFor rethrows the first recording's error first.
      ParallelFor(n, 0, [&](int64_t i) {
        const size_t k = begin + static_cast<size_t>(i);
        files[static_cast<size_t>(i)] =
            RecordingFolderFiles(*recordings[k].raw, plan[k].truth, plan[k].metadata, config_);
        const std::string labels =
            TruthLabels(recordings[k].raw->primary_stream(), plan[k].truth, operation_vocabulary_);
        if (!labels.empty())
          files[static_cast<size_t>(i)].push_back({std::string(kLabelsFile), labels});
      });
      for (size_t i = 0; i < files.size(); ++i) {
        const size_t k = begin + i;
        const Demonstration& d = *recordings[k].raw;
        const std::string dir = PathIn(folder_->path(), plan[k].folder);
        MakeFolder(dir);
        written.push_back(dir);
        io::DemonstrationEntry entry;
        entry.id = d.id;
        entry.subject = d.subject;
        entry.trial = d.trial;
        entry.metadata = plan[k].metadata;
        for (const auto& f : files[i]) {
          io::WritePlainFile(PathIn(dir, f.name), f.text);
          if (f.name == kLabelsFile) {
            entry.labels[std::string(kOperationLevel)] = io::LabelFile{
                .file = plan[k].folder + "/" + f.name, .units = io::LabelUnits::kFrames};
          }
        }
        for (const auto& [name, series] : d.streams) {
          io::StreamFile sf{.file = plan[k].folder + "/" + name + ".csv"};
          // A series FormatTimeSeriesCsv writes without a time column needs
          // its rate in the index (docs/formats.md section 1.2).
          if (!io::CsvHasTimeColumn(series)) sf.rate_hz = series.rate_hz();
          entry.streams.emplace_back(name, std::move(sf));
        }
        new_entries.push_back(std::move(entry));
      }
    }
  } catch (...) {
    for (const auto& dir : written) {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
    throw;
  }
  streams_ = std::move(streams);
  for (size_t k = 0; k < plan.size(); ++k) {
    ids_.insert(new_entries[k].id);
    folders_.insert(plan[k].folder);
    entries_.push_back(std::move(new_entries[k]));
  }
}

void InformationSystemWriter::AddOperationDemonstration(const std::string& object,
                                                        const std::string& operation,
                                                        const Demonstration& raw,
                                                        const std::vector<TruthSegment>& truth) {
  const WriterRecording r{.raw = &raw, .truth = truth, .operation = operation};
  Add(object, std::span<const WriterRecording>(&r, 1));
}

void InformationSystemWriter::AddProcess(const std::string& object,
                                         std::span<const ProcessStep> steps,
                                         std::string_view suffix, const Demonstration& raw,
                                         const std::vector<TruthSegment>& truth) {
  const WriterRecording r{.raw = &raw,
                          .truth = truth,
                          .steps = std::vector<ProcessStep>(steps.begin(), steps.end()),
                          .suffix = std::string(suffix)};
  Add(object, std::span<const WriterRecording>(&r, 1));
}

void InformationSystemWriter::Commit() {
  APPRENTICE_DEMAND(folder_.has_value());
  if (!entries_.empty()) {
    io::DatasetIndex index;
    index.name = fs::path(root_).filename().string();
    index.streams = streams_;
    index.levels[std::string(kOperationLevel)] = operation_vocabulary_;
    index.demonstrations = entries_;
    io::WritePlainFile(PathIn(folder_->path(), io::kDatasetIndexFile),
                       io::DumpJson(io::DatasetIndexToJson(index)));
  }
  io::Json j;
  j["format"] = kInformationSystemFormat;
  j["version"] = kInformationSystemVersion;
  io::Json objects = io::Json::array();
  for (const auto& o : catalogue_.objects) objects.push_back(o.name);
  j["objects"] = std::move(objects);
  if (!generator_.is_null()) j["generator"] = generator_;
  io::WritePlainFile(PathIn(folder_->path(), kInformationSystemFile), io::DumpJson(j));

  folder_->Commit();
  folder_.reset();
}

}  // namespace apprentice::pbd
