// SPDX-License-Identifier: Apache-2.0
// `apprentice primitives extract|calibrate`: the Table 1 discretisers of seed
// 003 section 3.3 over a dataset, and their calibration.

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/text.h"
#include "apprentice/primitives/calibration.h"
#include "apprentice/primitives/streams.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

namespace fs = std::filesystem;
using primitives::PrimitiveConfig;

PrimitiveConfig LoadConfig(const std::string& path) {
  return path.empty() ? PrimitiveConfig{} : primitives::ReadConfig(path);
}

// The step is checked against every recording before anything is sampled
// (issue 15): exit 3 at the configuration's "/streams/step_s".
void CheckStepOf(const PrimitiveConfig& config, const std::string& config_path,
                 const std::string& dataset, const std::vector<const Demonstration*>& demos) {
  for (const Demonstration* demo : demos) {
    try {
      primitives::CheckStep(config.streams, *demo);
    } catch (const InvalidArgument& e) {
      if (config_path.empty()) {
        ThrowInputError(Location{.file = (fs::path(dataset) / io::kDatasetIndexFile).string()},
                        fmt::format("{} (the default step; set \"streams\": {{\"step_s\": 0}} "
                                    "in a --thresholds file)",
                                    e.what()));
      }
      ThrowInputError(Location{.file = config_path, .json_pointer = "/streams/step_s"}, e.what());
    }
  }
}

// Stream name -> file of every demonstration, for located data errors.
std::map<std::string, std::map<std::string, std::string>> StreamFiles(const std::string& dir) {
  std::map<std::string, std::map<std::string, std::string>> out;
  const io::DatasetIndex index = io::ReadDatasetIndex(dir);
  for (const auto& d : index.demonstrations) {
    for (const auto& [stream, file] : d.streams) {
      out[d.id][stream] = (fs::path(dir) / file.file).string();
    }
  }
  return out;
}

// demo_long as `time,frame,label` rows (its simultaneous changes do not fit a
// per-frame label file).
std::string FormatEvents(const primitives::PrimitiveStream& s) {
  std::string out = "time,frame,label\n";
  for (const auto& e : s.events) {
    out += fmt::format("{},{},{}\n", e.time, e.frame, io::CsvField(s.vocabulary.Name(e.symbol)));
  }
  return out;
}

// --sensors of extract and calibrate: the set-up's sensor groups, over
// those of --thresholds.
void AddSensorsOption(CLI::App* cmd, std::vector<std::string>& sensors) {
  cmd->add_option("--sensors", sensors,
                  "Sensor groups present: glove, orientation, position (default: those of "
                  "--thresholds, else all three)")
      ->delimiter(',');
}

void ApplySensors(const std::vector<std::string>& sensors, PrimitiveConfig& config,
                  Reporter* reporter) {
  if (!sensors.empty()) {
    config.streams.sensors = primitives::ParseSensors(sensors);
    primitives::Validate(config.streams);
  }
  primitives::ReportAbsentSensors(config.streams, reporter);
}

void AddExtract(CLI::App& parent, Context& context) {
  struct Options {
    std::string dataset, thresholds, out;
    std::vector<std::string> sensors;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = parent.add_subcommand(
      "extract", "Discretise every demonstration into primitive-variable streams");
  cmd->footer(
      R"(Writes a NEW dataset OUT: the input's streams and labels, plus one label level per
primitive variable (hand_xyz, hand_z, hand_rotation, hand_orientation, finger_bending,
finger_pressure, hand_gesture, hand_contact, hand_rpy, demo_short; label files in frames,
one row per change), OUT/<id>.demo_long.events.csv (time,frame,label: the changes of all
merged variables in time order) and OUT/primitives.json (the configuration used). OUT must
not exist or must be an empty folder, and must not be the input or lie inside it; the
input is never modified. Channels, thresholds and the 0.15 s step come from --thresholds
(a file from 'primitives calibrate', or written by hand; missing members keep their
defaults). --sensors (or streams.sensors of --thresholds) names the sensor groups the
recordings have: glove (bend + pressure), orientation (quaternion), position (tracker);
the variables of an absent group are not written, with one warning per group
(docs/algorithms.md, "Sensor groups").

Examples:
  apprentice primitives extract recordings/ --out recordings-primitives/
  apprentice primitives extract glove-only/ --sensors glove,orientation --out prim/
  apprentice primitives extract recordings/ --thresholds cal.json --out prim/)");
  cmd->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  cmd->add_option("--thresholds", o->thresholds,
                  "Primitive configuration JSON (thresholds, channel map, step)");
  cmd->add_option("--out", o->out, "New dataset folder to write")->required();
  AddSensorsOption(cmd, o->sensors);
  cmd->callback([&context, o] {
    if (IsInside(o->out, o->dataset)) {
      throw InvalidArgument(fmt::format(
          "--out {}: is the dataset folder {} or inside it, expected a new folder elsewhere "
          "(extract never writes into its input)",
          o->out, o->dataset));
    }
    std::vector<std::string> inputs = InputFiles(o->dataset);
    if (!o->thresholds.empty()) inputs.push_back(o->thresholds);
    RefuseInputsAsOutputs({{"--out", o->out}}, inputs);
    std::error_code ec;
    if (fs::exists(o->out, ec) && !(fs::is_directory(o->out, ec) && fs::is_empty(o->out, ec))) {
      throw InvalidArgument(fmt::format(
          "--out {}: exists and is not an empty folder, expected a new or empty folder", o->out));
    }
    PrimitiveConfig config = LoadConfig(o->thresholds);
    ApplySensors(o->sensors, config, context.reporter);
    const std::vector<std::string> extracted_names = primitives::ExtractedVariables(config.streams);
    const Dataset in = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const auto files = StreamFiles(o->dataset);
    std::vector<const Demonstration*> all;
    for (const auto& demo : in.demonstrations()) all.push_back(&demo);
    CheckStepOf(config, o->thresholds, o->dataset, all);

    std::map<std::string, LabelVocabulary> vocabularies = in.vocabularies();
    for (const std::string& v : primitives::VariableNames()) {
      if (vocabularies.count(v) != 0) {
        ThrowInputError(
            Location{.file = (fs::path(o->dataset) / io::kDatasetIndexFile).string(),
                     .json_pointer = io::JoinPointer("/levels", v)},
            fmt::format("level {} is a primitive variable, expected the input not to have it", v));
      }
      if (primitives::HasSensorsFor(v, config.streams.sensors)) {
        vocabularies.emplace(v, primitives::VariableVocabulary(v));
      }
    }
    std::vector<Demonstration> demos;
    std::vector<primitives::PrimitiveStreams> extracted;
    for (size_t k = 0; k < in.size(); ++k) {
      Demonstration d = in[k];
      config.streams.stream_files.clear();
      if (files.count(d.id) != 0) config.streams.stream_files = files.at(d.id);
      primitives::PrimitiveStreams p =
          primitives::ExtractPrimitives(d, config.thresholds, config.streams);
      for (const auto& s : p.streams) {
        if (s.name != primitives::kDemoLong) d.labels[s.name] = s.track;
      }
      demos.push_back(std::move(d));
      extracted.push_back(std::move(p));
      ProgressTo(context.reporter, "extracting", static_cast<int64_t>(k + 1),
                 static_cast<int64_t>(in.size()));
    }
    const Dataset out(in.name(), in.streams(), std::move(vocabularies), std::move(demos));

    io::FolderTransaction folder = io::FolderTransaction::Begin(o->out);
    for (size_t k = 0; k < out.size(); ++k) {
      io::WriteFileAtomically(folder.PathOf(out[k].id + ".demo_long.events.csv"),
                              FormatEvents(extracted[k].stream(primitives::kDemoLong)));
    }
    config.streams.stream_files.clear();
    primitives::WriteConfig(folder.PathOf("primitives.json"), config);
    io::SaveDataset(out, folder.path());  // dataset.json last
    folder.Commit();

    if (!context.quiet) {
      std::vector<std::string> shown;
      for (std::string_view v : {"hand_xyz", "hand_z", "hand_rotation", "hand_orientation",
                                 "finger_bending", "finger_pressure", "demo_short", "demo_long"}) {
        if (v == primitives::kDemoLong || primitives::HasSensorsFor(v, config.streams.sensors)) {
          shown.emplace_back(v);
        }
      }
      std::vector<std::string> header = {"demonstration", "frames", "steps"};
      header.insert(header.end(), shown.begin(), shown.end());
      std::vector<std::vector<std::string>> rows;
      for (size_t k = 0; k < out.size(); ++k) {
        std::vector<std::string> row = {out[k].id,
                                        fmt::format("{}", out[k].primary_stream().num_frames()),
                                        fmt::format("{}", extracted[k].steps)};
        for (const auto& v : shown) {
          row.push_back(fmt::format("{}", extracted[k].stream(v).events.size()));
        }
        rows.push_back(std::move(row));
      }
      fmt::print(
          "wrote {}: {} demonstrations, {} primitive levels + demo_long events (changes "
          "per stream below), step {} s\n",
          o->out, out.size(), extracted_names.size(), config.streams.step_s);
      fmt::print("{}", FormatTable(header, rows));
    }
  });
}

void AddCalibrate(CLI::App& parent, Context& context) {
  struct Options {
    std::string dataset, thresholds, output;
    std::vector<std::string> demos, sensors;
    primitives::CalibrationOptions calibration;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = parent.add_subcommand(
      "calibrate", "Calibrate the primitive thresholds from calibration recordings");
  cmd->footer(
      R"(Each calibration recording starts with --rest-seconds of a still, open hand touching
nothing, then closes and opens the hand fully a few times. From the rest phase: the
pressure contact level (noise x margin), the motion threshold phi_m (so that still-hand
noise stays below the 1-, 2- and 3-step levels phi_m, 1.5 phi_m, 1.75 phi_m), the rotation
and gesture thresholds; from the whole recording: each finger's bending range (5th-95th
percentile, open below 1/3 of it, closed above 2/3) and the strong-contact level (the
median pressure above the contact level, at least twice it, when the recordings hold 20
such samples). A dead channel (constant) or a quantised one (at most 4 distinct values;
for pressure only if they span more than 0.1 N) is not calibrated: it keeps its
thresholds and a warning names it. The channel map, step and
other members come from --thresholds (or the defaults) and are written unchanged; the
thresholds of a sensor group absent from the set-up (--sensors) are not calibrated.

Examples:
  apprentice primitives calibrate recordings/ --demos cal1 cal2 -o cal.json
  apprentice primitives calibrate cal/ --thresholds mapping.json --rest-seconds 3 -o cal.json)");
  cmd->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  cmd->add_option("--demos", o->demos, "Calibration recordings (default: every demonstration)");
  cmd->add_option("--thresholds", o->thresholds,
                  "Starting configuration JSON (channel map, step, thresholds kept)");
  cmd->add_option("--rest-seconds", o->calibration.rest_s, "Length of the rest phase, seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--margin", o->calibration.margin, "Noise-to-threshold factor (>= 1)")
      ->capture_default_str();
  cmd->add_option("-o,--output", o->output, "Configuration file to write")->required();
  AddSensorsOption(cmd, o->sensors);
  cmd->callback([&context, o] {
    std::vector<std::string> inputs = InputFiles(o->dataset);
    if (!o->thresholds.empty()) inputs.push_back(o->thresholds);
    RefuseInputsAsOutputs({{"-o", o->output}}, inputs);
    PrimitiveConfig config = LoadConfig(o->thresholds);
    ApplySensors(o->sensors, config, context.reporter);
    const Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const auto files = StreamFiles(o->dataset);
    std::vector<const Demonstration*> recordings;
    if (o->demos.empty()) {
      for (const auto& demo : d.demonstrations()) recordings.push_back(&demo);
    }
    for (const auto& id : o->demos) {
      const auto i = d.Find(id);
      if (!i) {
        std::string ids;
        for (const auto& demo : d.demonstrations()) ids += (ids.empty() ? "" : ", ") + demo.id;
        throw InvalidArgument(
            fmt::format("--demos {}: no such demonstration, expected one of: {}", id, ids));
      }
      recordings.push_back(&d[*i]);
    }
    CheckStepOf(config, o->thresholds, o->dataset, recordings);
    // Sample each recording with its own files first, so that bad data is
    // reported at file:line:column.
    for (const auto* r : recordings) {
      primitives::StreamOptions located = config.streams;
      if (files.count(r->id)) located.stream_files = files.at(r->id);
      primitives::SampleHand(*r, located);
    }
    o->calibration.reporter = context.reporter;
    const primitives::CalibrationResult result =
        primitives::CalibrateChannels(recordings, config, o->calibration);
    const PrimitiveConfig& calibrated = result.config;
    primitives::WriteConfig(o->output, calibrated);
    for (const auto& finding : result.findings) {
      LogTo(context.reporter, LogLevel::kWarning, primitives::Describe(finding, calibrated));
    }
    if (!context.quiet) {
      const primitives::Thresholds& t = calibrated.thresholds;
      std::vector<std::vector<std::string>> rows;
      for (size_t i = 0; i < primitives::kNumFingers; ++i) {
        rows.push_back({std::string(primitives::FingerNames()[i]),
                        fmt::format("{:.4g}", t.bending.open_max[i]),
                        fmt::format("{:.4g}", t.bending.closed_min[i]),
                        fmt::format("{:.4g}", t.pressure.contact_min[i]),
                        fmt::format("{:.4g}", t.pressure.strong_min[i])});
      }
      fmt::print("wrote {}: calibrated from {} recording{}", o->output, recordings.size(),
                 recordings.size() == 1 ? "" : "s");
      if (!result.findings.empty()) {
        fmt::print(", {} dead or quantised channel{} kept (see the warnings)",
                   result.findings.size(), result.findings.size() == 1 ? "" : "s");
      }
      fmt::print("\n");
      fmt::print("{}", FormatTable({"finger", "open_max (deg)", "closed_min (deg)",
                                    "contact_min (N)", "strong_min (N)"},
                                   rows));
      fmt::print(
          "motion threshold {:.4g} m per step, rotation threshold {:.4g} rad (fast {:.4g}), "
          "gesture threshold {:.4g} deg\n",
          t.motion.threshold, t.rotation.threshold, t.rotation.fast_threshold, t.gesture.threshold);
    }
  });
}

}  // namespace

void AddPrimitivesCommands(CLI::App& app, Context& context) {
  CLI::App* p = app.add_subcommand(
      "primitives", "Discretise glove and tracker data into primitive streams (seed 003)");
  p->footer(R"(Examples:
  apprentice primitives calibrate recordings/ --demos cal -o cal.json
  apprentice primitives extract recordings/ --thresholds cal.json --out recordings-primitives/
Run 'apprentice primitives COMMAND --help' for a command's options and examples.)");
  AddExtract(*p, context);
  AddCalibrate(*p, context);
}

}  // namespace apprentice::cli
