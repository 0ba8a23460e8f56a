// SPDX-License-Identifier: Apache-2.0
// `apprentice dataset init|check`.

#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"
#include "context.h"

namespace apprentice::cli {
namespace {

std::string Seconds(double s) { return fmt::format("{:.2f}", s); }

void PrintSummary(const DatasetSummary& s) {
  fmt::print("dataset {}: {} demonstrations, {} subjects, {} frames, {} s",
             s.name.empty() ? "(unnamed)" : s.name, s.demonstrations, s.subjects, s.frames,
             Seconds(s.duration_s));
  fmt::print("{}\n",
             s.missing_values > 0 ? fmt::format(", {} missing values", s.missing_values) : "");
  for (const auto& def : s.streams) {
    std::string names;
    for (const auto& c : def.channels) names += (names.empty() ? "" : ", ") + c.name;
    fmt::print("stream {}: {} channels ({}){}\n", def.name, def.channels.size(), names,
               def.rate_hz ? fmt::format(", {} Hz", *def.rate_hz) : ", timestamped");
  }
  for (const auto& level : s.levels) {
    fmt::print("\nlevel {}:\n", level.level);
    std::vector<std::vector<std::string>> rows;
    for (const auto& l : level.labels) {
      rows.push_back({l.label, fmt::format("{}", l.segments), fmt::format("{}", l.frames),
                      Seconds(l.seconds)});
    }
    rows.push_back({"(unlabelled)", "", fmt::format("{}", level.unlabelled_frames), ""});
    fmt::print("{}", FormatTable({"label", "segments", "frames", "seconds"}, rows));
  }
}

}  // namespace

void AddDatasetCommands(CLI::App& app, Context& context) {
  CLI::App* dataset = app.add_subcommand("dataset", "Index, validate and summarise datasets");

  // dataset init
  auto init = std::make_shared<io::InitOptions>();
  auto init_dir = std::make_shared<std::string>();
  auto force = std::make_shared<bool>(false);
  auto label_units = std::make_shared<std::string>("s");
  auto rate = std::make_shared<double>(0.0);
  CLI::App* init_cmd = dataset->add_subcommand(
      "init", "Write DIR/dataset.json for the CSV recordings under DIR (recursively)");
  init_cmd->footer(
      R"(One demonstration per CSV (.csv or .csv.gz); labels from <name>.labels.csv where present.
Every file is validated first: if any is invalid, every bad file is named, nothing is
written and the exit code is 3.

Examples:
  apprentice dataset init recordings/ --pattern '{subject}_{trial}.csv'
  apprentice dataset init glove/ --rate 30 --stream glove --level operation
  apprentice dataset init demos/ --pattern '{object}/{subject}-*.csv' --label-units frames)");
  init_cmd->add_option("DIR", *init_dir, "Folder of CSV recordings")->required();
  init_cmd->add_option(
      "--pattern", init->pattern,
      "Fields from file names: {subject}, {trial} (integer), {any_other} (metadata), * (anything)");
  init_cmd->add_option("--rate", *rate, "Sample rate in Hz for CSVs without a time column")
      ->check(CLI::PositiveNumber);
  init_cmd->add_option("--stream", init->stream, "Stream name of the recordings")
      ->capture_default_str();
  init_cmd->add_option("--level", init->level, "Label level of the .labels.csv files")
      ->capture_default_str();
  init_cmd->add_option("--label-units", *label_units, "Units of start/end in label files")
      ->check(CLI::IsMember({"s", "frames"}))
      ->capture_default_str();
  init_cmd->add_flag("--force", *force, "Overwrite an existing dataset.json");
  init_cmd->callback([&context, init, init_dir, force, label_units, rate] {
    const std::string target = (std::filesystem::path(*init_dir) / io::kDatasetIndexFile).string();
    std::error_code ec;
    if (!*force && std::filesystem::exists(target, ec)) {
      throw InvalidArgument(fmt::format("{} exists already; pass --force to overwrite it", target));
    }
    init->label_units = io::ParseLabelUnits(*label_units);
    if (*rate > 0) init->rate_hz = *rate;
    init->reporter = context.reporter;
    io::DatasetIndex index = io::InitDataset(*init_dir, *init);
    io::WriteDatasetIndex(*init_dir, index);
    if (!context.quiet) {
      size_t labelled = 0;
      for (const auto& d : index.demonstrations) labelled += d.labels.empty() ? 0 : 1;
      fmt::print("wrote {}: {} demonstrations ({} labelled), {} channels\n", target,
                 index.demonstrations.size(), labelled, index.streams.front().channels.size());
    }
  });

  // dataset check
  auto check_dir = std::make_shared<std::string>();
  auto check_json = std::make_shared<std::string>();
  CLI::App* check_cmd = dataset->add_subcommand("check", "Validate a dataset and print a summary");
  check_cmd->footer(
      R"(Reads dataset.json and every stream and label file it names; prints the number of
demonstrations, subjects, frames, the duration and per-label counts and durations.
Invalid files: every problem is printed as file:line:column and the exit code is 3.

Examples:
  apprentice dataset check examples/workbench
  apprentice dataset check data/ --json summary.json
  apprentice dataset check data/ --json - | jq .levels)");
  check_cmd->add_option("DIR", *check_dir, "Dataset folder (with dataset.json)")->required();
  check_cmd->add_option("--json", *check_json,
                        "Also write the summary as JSON to FILE ('-' = stdout only)");
  check_cmd->callback([&context, check_dir, check_json] {
    Dataset d = io::LoadDataset(*check_dir, {.reporter = context.reporter});
    DatasetSummary summary = Summarize(d);
    if (*check_json != "-") PrintSummary(summary);
    if (!check_json->empty()) WriteJsonOutput(*check_json, io::DatasetSummaryToJson(summary));
  });
}

}  // namespace apprentice::cli
