// SPDX-License-Identifier: Apache-2.0
// `apprentice pbd import|export`: a user's labelled recordings into an
// information system and back (pbd/import.h). A folder without dataset.json
// is indexed with io::InitDataset, as `dataset init` does.

#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/import.h"
#include "apprentice/primitives/calibration.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

namespace fs = std::filesystem;

void PrintSummary(const Context& context, const std::string& out, const pbd::ImportSummary& s) {
  if (context.quiet) return;
  fmt::print("wrote {}: {} objects, {} operation demonstrations, {} processes, {} frames\n", out,
             s.objects, s.operation_demonstrations, s.processes, s.frames);
}

}  // namespace

void AddImport(CLI::App& parent, Context& context) {
  struct Options {
    std::string dataset, catalogue, out, thresholds, time_column, label_units = "s";
    double rate = 0;
    pbd::ImportOptions import;
    io::InitOptions init;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = parent.add_subcommand(
      "import", "Write an information system from a dataset of labelled recordings");
  cmd->footer(
      R"(DATASET is a dataset folder (dataset.json, docs/formats.md section 1) or a plain folder of
CSVs with <name>.labels.csv files, indexed as 'dataset init' would (--pattern, --rate,
--time-column, --stream, --label-units; the label files are the operation level). Objects,
operations, processes and areas come from the catalogue (docs/formats.md section 11.17).
A recording's object is its metadata "object" (or --object); it is a process when its
process label or metadata "process" names one or it has several operation segments, else
an operation demonstration; each row of its operation label file is one step; locations
come from the location level or metadata "locations" (docs/pbd.md section 8). Every recording is checked first: problems are
listed as file:line:column or file:/pointer, nothing is written and the exit code is 3.
OUT must not exist or be empty; it appears only once complete.

Examples:
  apprentice pbd import recordings/ --catalogue catalogue.json --out system
  apprentice pbd import exported/ --catalogue exported/catalogue.json --thresholds primitives.json --out system2
  apprentice pbd import trials/ --catalogue c.json --object bottle_big --time-column timestamp --pattern '{subject}_{process}_*.csv' --out system)");
  cmd->add_option("DATASET", o->dataset, "Dataset folder (with or without dataset.json)")
      ->required();
  cmd->add_option("--catalogue", o->catalogue, "Catalogue JSON (objects, operations, workbench)")
      ->required();
  cmd->add_option("--out", o->out, "Information-system folder to create")->required();
  cmd->add_option("--operation-level", o->import.operation_level,
                  "Label level of the operation segments (one row = one step)")
      ->capture_default_str();
  CLI::Option* process_level = cmd->add_option(
      "--process-level", o->import.process_level,
      "Label level naming each recording's process (default: \"process\" when the dataset has "
      "it)");
  cmd->add_option("--location-level", o->import.location_level,
                  "Label level of the areas (used when the dataset has it)")
      ->capture_default_str();
  cmd->add_option("--object", o->import.object,
                  "Object of the recordings without metadata \"object\"");
  cmd->add_option("--thresholds", o->thresholds,
                  "Primitive configuration JSON (thresholds, channel map, step), as pbd generate");
  cmd->add_option("--pattern", o->init.pattern,
                  "Without dataset.json: fields from file names, as dataset init");
  cmd->add_option("--rate", o->rate,
                  "Without dataset.json: sample rate in Hz for CSVs without a time column")
      ->check(CLI::PositiveNumber);
  CLI::Option* time_column = cmd->add_option(
      "--time-column", o->time_column,
      "Without dataset.json: name of the CSVs' column of timestamps in seconds (default: a first "
      "column \"time\")");
  cmd->add_option("--stream", o->init.stream, "Without dataset.json: stream name of the CSVs")
      ->capture_default_str();
  cmd->add_option("--label-units", o->label_units,
                  "Without dataset.json: units of start/end in label files")
      ->check(CLI::IsMember({"s", "frames"}))
      ->capture_default_str();
  cmd->callback([&context, o, process_level, time_column] {
    RefuseInputsAsOutputs({{"--out", o->out, true}}, {o->dataset, o->catalogue, o->thresholds});
    const pbd::Catalogue catalogue =
        pbd::CatalogueFromJson(io::ReadInputFile(o->catalogue), o->catalogue);
    const primitives::PrimitiveConfig config = o->thresholds.empty()
                                                   ? primitives::PrimitiveConfig{}
                                                   : primitives::ReadConfig(o->thresholds);
    pbd::ImportOptions options = o->import;
    options.require_process_level = process_level->count() > 0;
    options.reporter = context.reporter;
    const std::string index_file = (fs::path(o->dataset) / io::kDatasetIndexFile).string();
    io::DatasetIndex index;
    std::error_code ec;
    if (fs::exists(index_file, ec)) {
      if (time_column->count() > 0) {
        throw InvalidArgument(fmt::format(
            "--time-column: {} has a dataset.json, which names its streams' time columns itself",
            o->dataset));
      }
      index = io::ReadDatasetIndex(o->dataset);
      options.index_file = index_file;
    } else {
      io::InitOptions init = o->init;
      init.level = options.operation_level;
      init.label_units = io::ParseLabelUnits(o->label_units);
      if (o->rate > 0) init.rate_hz = o->rate;
      if (time_column->count() > 0) init.time_column = o->time_column;
      init.reporter = context.reporter;
      index = io::InitDataset(o->dataset, init);
    }
    PrintSummary(
        context, o->out,
        pbd::ImportInformationSystem(o->out, o->dataset, index, catalogue, config, options));
  });
}

void AddExport(CLI::App& parent, Context& context) {
  auto root = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = parent.add_subcommand(
      "export", "Write an information system as a plain labelled dataset plus catalogue.json");
  cmd->footer(
      R"(OUT receives <id>.<stream>.csv (the raw streams), <id>.operation.labels.csv and
<id>.location.labels.csv (the truth in frames) per recording, dataset.json (every
recording's metadata) and catalogue.json. 'pbd import OUT --catalogue OUT/catalogue.json
--thresholds ROOT/primitives.json' gives ROOT back (docs/formats.md section 11.18 lists the
files that differ). OUT must not exist or be empty; it appears only once complete.

Examples:
  apprentice pbd export pbd-data --out pbd-dataset)");
  cmd->add_option("ROOT", *root, "Information-system folder")->required();
  cmd->add_option("--out", *out, "Dataset folder to create")->required();
  cmd->callback([&context, root, out] {
    RefuseInputsAsOutputs({{"--out", *out, true}}, TreeFiles(*root));
    PrintSummary(context, *out, pbd::ExportInformationSystem(*root, *out));
  });
}

}  // namespace apprentice::cli
