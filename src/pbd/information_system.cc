// SPDX-License-Identifier: Apache-2.0
// Reading an information system (docs/formats.md section 11): OpenInformationSystem
// checks the whole tree and reports every problem before it throws.
#include "apprentice/pbd/information_system.h"

#include <algorithm>
#include <filesystem>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/json.h"
#include "apprentice/io/paths.h"
#include "information_system_files.h"

namespace apprentice::pbd {

namespace fs = std::filesystem;

using namespace internal;

namespace {

// The sorted names of the non-hidden entries of `dir` that are folders
// (folders == true) or not; a folder that cannot be listed is a problem.
std::vector<std::string> ListFolder(const std::string& dir, bool folders, Problems& problems) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name.front() == '.') continue;
    std::error_code type_ec;
    if (it->is_directory(type_ec) == folders) names.push_back(name);
  }
  if (ec) problems.Add(dir, fmt::format("cannot list the folder: {}", ec.message()));
  std::sort(names.begin(), names.end());
  return names;
}

bool IsFolder(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

// The checks OpenInformationSystem makes on a recording folder: the files
// the recogniser reads exist (the set-up's primitive files), recording.json
// parses, and the variant it names (metadata "variant") is one of `object`'s.
std::optional<RecordingEntry> ScanRecording(const std::string& dir, const ObjectSpec& object,
                                            const primitives::StreamOptions& streams,
                                            Problems& problems) {
  bool ok = true;
  for (const auto& v : RecordingVariables(streams)) {
    const std::string path = PathIn(dir, v + ".csv");
    if (!IsRegularFile(path)) {
      problems.Add(
          path, fmt::format("does not exist, expected the primitive file of variable \"{}\"", v));
      ok = false;
    }
  }
  const std::string hand = PathIn(dir, kHandFile);
  if (streams.sensors.position && !IsRegularFile(hand)) {
    problems.Add(hand, "does not exist, expected the hand coordinates (time,x,y,z per step)");
    ok = false;
  }
  const std::string info_path = PathIn(dir, kRecordingFile);
  RecordingInfo info;
  if (!IsRegularFile(info_path)) {
    problems.Add(info_path, "does not exist, expected the recording's id, subject and time span");
    ok = false;
  } else if (!problems.Try([&] {
               info = ReadRecordingInfo(info_path);
               // The id names the recording in outputs (and in file names of
               // the tools that export it): the shared id rule, io/paths.h.
               if (std::string p = io::IdProblem(info.id); !p.empty())
                 ThrowInputError(Location{.file = info_path, .json_pointer = "/id"}, p);
               if (auto v = info.metadata.find("variant"); v != info.metadata.end()) {
                 try {
                   (void)object.LengthFor(v->second);
                 } catch (const InvalidArgument& e) {
                   ThrowInputError(Location{.file = info_path, .json_pointer = "/metadata/variant"},
                                   e.what());
                 }
               }
             })) {
    ok = false;
  }
  if (!ok) return std::nullopt;
  return RecordingEntry{
      .folder = dir, .id = std::move(info.id), .subject = std::move(info.subject)};
}

void CheckCalibrationFile(const std::string& path, const ObjectSpec& object,
                          const OperationSpec& op) {
  const std::string text = io::ReadInputFile(path, io::JsonReadLimits());
  const io::JsonDocument doc = io::ParseJson(text, path);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (an operation's calibration)");
  root.CheckKeys({"format", "version", "operation", "calibration", "object_length_m"});
  io::CheckFormatHeader(root, kCalibrationFormat, kCalibrationVersion, "calibration");
  const std::string code = root.At("operation").String();
  if (code != op.code) {
    root.At("operation")
        .Fail(fmt::format("expected \"{}\" (the operation's folder), found {}", op.code,
                          QuoteFound(code)));
  }
  const Eigen::VectorXd c = root.At("calibration").Vector(3);
  // The two files come from one writer, which prints shortest round-trip
  // numbers, so an exact comparison holds unless someone edited one of them.
  if (c(0) != op.calibration.x() || c(1) != op.calibration.y() || c(2) != op.calibration.z()) {
    root.At("calibration")
        .Fail(fmt::format("expected the calibration of operation \"{}\" in object.json [{}, {}, "
                          "{}], found [{}, {}, {}]; edit both files together",
                          op.code, op.calibration.x(), op.calibration.y(), op.calibration.z(), c(0),
                          c(1), c(2)));
  }
  const double length = root.At("object_length_m").Positive();
  if (length != object.length_m) {
    root.At("object_length_m")
        .Fail(fmt::format("expected object.json's length_m {}, found {}; edit both files together",
                          object.length_m, length));
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// The whole tree

const OperationEntry& ObjectEntry::operation(std::string_view code) const {
  for (const auto& op : operations) {
    if (op.code == code) return op;
  }
  std::vector<std::string> codes;
  for (const auto& op : operations) codes.push_back(op.code);
  throw InvalidArgument(fmt::format("object \"{}\" has no operation {}, expected one of {}",
                                    spec.name, QuoteFound(code), JoinQuoted(codes)));
}

const ObjectEntry& InformationSystem::object(std::string_view name) const {
  for (const auto& o : objects) {
    if (o.spec.name == name) return o;
  }
  std::vector<std::string> names;
  for (const auto& o : objects) names.push_back(o.spec.name);
  throw InvalidArgument(
      fmt::format("the information system {} has no object {}, expected one of {}", root,
                  QuoteFound(name), JoinQuoted(names)));
}

Catalogue InformationSystem::catalogue() const {
  Catalogue c;
  c.workbench = workbench;
  for (const auto& o : objects) c.objects.push_back(o.spec);
  return c;
}

PrimitiveRecording InformationSystem::ReadRecording(const RecordingEntry& entry,
                                                    std::span<const std::string> variables) const {
  return ReadRecordingWith(entry.folder, variables, vocabularies, config.streams);
}

InformationSystem OpenInformationSystem(const std::string& root, Reporter* reporter) {
  if (!IsFolder(root)) {
    ThrowInputError(Location{.file = root},
                    "no such folder, expected an information system (a folder with "
                    "information-system.json, written by `apprentice pbd generate`)");
  }
  const std::string index_path = PathIn(root, kInformationSystemFile);
  if (!IsRegularFile(index_path)) {
    ThrowInputError(Location{.file = index_path},
                    "does not exist, expected the index of an information system (written by "
                    "`apprentice pbd generate`)");
  }
  InformationSystem system;
  system.root = root;
  std::vector<std::string> object_names;
  {
    const io::JsonDocument doc = io::ReadJsonFile(index_path);
    const io::JsonValue j = doc.root();
    if (!j.is_object()) j.Fail("expected a JSON object (an information system index)");
    j.CheckKeys({"format", "version", "objects", "generator"});
    io::CheckFormatHeader(j, kInformationSystemFormat, kInformationSystemVersion,
                          "information system");
    const io::JsonValue objects = j.At("objects");
    const size_t n = objects.ArraySize();
    for (size_t i = 0; i < n; ++i) {
      std::string name = objects.At(i).Name();
      if (!IsFileName(name)) {
        objects.At(i).Fail(
            fmt::format("expected an object folder name (letters, digits, '_', '-'), found {}",
                        QuoteFound(name)));
      }
      if (std::find(object_names.begin(), object_names.end(), name) != object_names.end()) {
        objects.At(i).Fail(
            fmt::format("object \"{}\" appears twice, expected unique objects", name));
      }
      object_names.push_back(std::move(name));
    }
    if (auto g = j.Find("generator")) {
      if (!g->is_object()) g->Fail("expected an object (the generator's settings)");
      system.generator = g->raw();
    }
  }

  Problems problems;
  const std::string workbench_path = PathIn(root, kWorkbenchFile);
  bool have_workbench = false;
  if (!IsRegularFile(workbench_path)) {
    problems.Add(workbench_path, "does not exist, expected the workbench (its location areas)");
  } else {
    have_workbench = problems.Try([&] {
      system.workbench = WorkbenchFromJson(io::ReadInputFile(workbench_path, io::JsonReadLimits()),
                                           workbench_path);
    });
  }
  const std::string primitives_path = PathIn(root, kPrimitivesFile);
  if (!IsRegularFile(primitives_path)) {
    problems.Add(primitives_path,
                 "does not exist, expected the primitive configuration the recordings were "
                 "extracted with");
  } else {
    problems.Try([&] { system.config = primitives::ReadConfig(primitives_path); });
  }
  for (const auto& v : RecordingVariables(system.config.streams)) {
    system.vocabularies.emplace(v, PrimitiveFileVocabulary(v, system.config.streams));
  }

  for (const auto& name : ListFolder(root, true, problems)) {
    if (std::find(object_names.begin(), object_names.end(), name) == object_names.end()) {
      problems.Add(PathIn(root, name),
                   fmt::format("folder \"{}\" is not an object of {}, expected one of {}", name,
                               kInformationSystemFile, JoinQuoted(object_names)));
    }
  }

  std::map<std::string, std::string> id_folders;  // id -> first folder, for uniqueness
  auto note_id = [&](const RecordingEntry& e) {
    auto [it, inserted] = id_folders.emplace(e.id, e.folder);
    if (!inserted) {
      problems.Add(PathIn(e.folder, kRecordingFile),
                   fmt::format("demonstration id \"{}\" is also the id of {}, expected unique ids",
                               e.id, it->second));
    }
  };

  for (const auto& name : object_names) {
    const std::string folder = PathIn(root, name);
    if (!IsFolder(folder)) {
      problems.Add(folder, fmt::format("does not exist, expected the folder of object \"{}\" ({} "
                                       "lists it)",
                                       name, kInformationSystemFile));
      continue;
    }
    const std::string spec_path = PathIn(folder, kObjectFile);
    ObjectEntry entry;
    if (!IsRegularFile(spec_path)) {
      problems.Add(spec_path,
                   fmt::format("does not exist, expected the specification of object \"{}\" (its "
                               "operations and processes)",
                               name));
      continue;
    }
    if (!problems.Try([&] {
          entry.spec =
              ObjectFromJson(io::ReadInputFile(spec_path, io::JsonReadLimits()), spec_path);
        }))
      continue;
    if (entry.spec.name != name) {
      problems.Add(spec_path, fmt::format("names object {}, expected \"{}\" (its folder's name)",
                                          QuoteFound(entry.spec.name), name));
      continue;
    }
    entry.folder = folder;
    entry.configuration_folder = PathIn(folder, "configuration");

    std::vector<std::string> codes;
    for (const auto& op : entry.spec.operations) codes.push_back(op.code);
    for (const auto& sub : ListFolder(folder, true, problems)) {
      if (sub == "configuration" || sub == "processes") continue;
      if (std::find(codes.begin(), codes.end(), sub) == codes.end()) {
        problems.Add(PathIn(folder, sub),
                     fmt::format("folder \"{}\" is not an operation of {}, expected one of {} (or "
                                 "\"configuration\", \"processes\")",
                                 sub, kObjectFile, JoinQuoted(codes)));
      }
    }

    for (const auto& op : entry.spec.operations) {
      OperationEntry oe;
      oe.code = op.code;
      oe.folder = PathIn(folder, op.code);
      oe.models_folder = PathIn(oe.folder, "models");
      if (!IsFolder(oe.folder)) {
        problems.Add(oe.folder, fmt::format("does not exist, expected the folder of operation "
                                            "\"{}\" ({} lists it)",
                                            op.code, kObjectFile));
        continue;
      }
      const std::string calibration = PathIn(oe.folder, kCalibrationFile);
      if (!IsRegularFile(calibration)) {
        problems.Add(calibration, fmt::format("does not exist, expected the offline calibration "
                                              "of operation \"{}\"",
                                              op.code));
      } else {
        problems.Try([&] { CheckCalibrationFile(calibration, entry.spec, op); });
      }
      const std::string demos = PathIn(oe.folder, "demonstrations");
      if (!IsFolder(demos)) {
        problems.Add(demos,
                     "does not exist, expected the folder of the operation's "
                     "demonstrations (it may be empty)");
      } else {
        for (const auto& d : ListFolder(demos, true, problems)) {
          if (auto r =
                  ScanRecording(PathIn(demos, d), entry.spec, system.config.streams, problems)) {
            note_id(*r);
            oe.demonstrations.push_back(std::move(*r));
          }
        }
      }
      entry.operations.push_back(std::move(oe));
    }

    const std::string processes = PathIn(folder, "processes");
    if (!IsFolder(processes)) {
      problems.Add(processes,
                   "does not exist, expected the folder of the object's processes (it "
                   "may be empty)");
    } else {
      for (const auto& p : ListFolder(processes, true, problems)) {
        const std::string dir = PathIn(processes, p);
        ProcessEntry pe;
        pe.folder_name = p;
        try {
          pe.steps = ParseProcessFolderName(p);
        } catch (const InvalidArgument& e) {
          problems.Add(dir, e.what());
          continue;
        }
        bool ok = true;
        std::vector<std::string> step_codes;
        for (size_t k = 0; k < pe.steps.size(); ++k) {
          const ProcessStep& s = pe.steps[k];
          step_codes.push_back(s.operation);
          if (std::find(codes.begin(), codes.end(), s.operation) == codes.end()) {
            problems.Add(dir, fmt::format("step {} names operation \"{}\", expected one of the "
                                          "object's codes {}",
                                          k + 1, s.operation, JoinQuoted(codes)));
            ok = false;
          }
          if (!s.location.empty() && have_workbench) {
            const auto& areas = system.workbench.areas;
            if (std::none_of(areas.begin(), areas.end(),
                             [&](const LocationArea& a) { return a.name == s.location; })) {
              std::vector<std::string> names;
              for (const auto& a : areas) names.push_back(a.name);
              problems.Add(dir, fmt::format("step {} names area \"{}\", expected one of the "
                                            "workbench's areas {}",
                                            k + 1, s.location, JoinQuoted(names)));
              ok = false;
            }
          }
        }
        pe.name = ObjectSpec::ProcessName(step_codes);
        const auto& listed = entry.spec.processes;
        if (auto it = std::find(listed.begin(), listed.end(), step_codes); it != listed.end()) {
          pe.process = static_cast<int32_t>(it - listed.begin());
        }
        auto r = ScanRecording(dir, entry.spec, system.config.streams, problems);
        if (!ok || !r) continue;
        note_id(*r);
        pe.recording = std::move(*r);
        entry.processes.push_back(std::move(pe));
      }
    }
    system.objects.push_back(std::move(entry));
  }
  problems.ThrowIfAny();
  // One warning per absent sensor group, for every command that opens the
  // tree (issue 21 item 2: nothing is left out silently).
  primitives::ReportAbsentSensors(system.config.streams, reporter);
  return system;
}
}  // namespace apprentice::pbd
