// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The dataset directory format (docs/formats.md): `dataset.json` indexes
/// one CSV per recorded stream and segment label files per level.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/reporter.h"
#include "apprentice/io/json.h"
#include "apprentice/io/labels_csv.h"

namespace apprentice::io {

inline constexpr std::string_view kDatasetFormat = "apprentice-dataset";
inline constexpr int kDatasetVersion = 1;
inline constexpr std::string_view kDatasetIndexFile = "dataset.json";

/// Where one stream of one demonstration is stored.
struct StreamFile {
  std::string file;               ///< Relative to the dataset folder.
  std::optional<double> rate_hz;  ///< Overrides the stream definition's rate.
};

/// Where one label level of one demonstration is stored.
struct LabelFile {
  std::string file;  ///< Relative to the dataset folder.
  LabelUnits units = LabelUnits::kSeconds;
};

/// One demonstration's entry in the index (no data loaded).
struct DemonstrationEntry {
  std::string id;
  std::string subject;
  std::optional<int32_t> trial;
  std::map<std::string, std::string> metadata;
  std::vector<std::pair<std::string, StreamFile>> streams;  ///< In definition order.
  std::map<std::string, LabelFile> labels;                  ///< level -> file.
};

/// The parsed `dataset.json`.
struct DatasetIndex {
  std::string name;
  std::vector<StreamDefinition> streams;
  std::map<std::string, LabelVocabulary> levels;
  std::vector<DemonstrationEntry> demonstrations;
  /// Stream name -> the name of its CSVs' time column, for the streams whose
  /// definition sets "time_column" (absent: an optional first column `time`).
  std::map<std::string, std::string> time_columns;
};

/// Parses and validates index text (format, version, definitions, unique
/// ids, every demonstration naming exactly the defined streams, levels known).
/// @throws InputError with the file and JSON Pointer of the bad value.
DatasetIndex ParseDatasetIndex(std::string_view text, std::string file);
/// Reads `dir/dataset.json`.
DatasetIndex ReadDatasetIndex(const std::string& dir);
/// The index as JSON (the inverse of ParseDatasetIndex).
Json DatasetIndexToJson(const DatasetIndex& index);

/// Options of LoadDataset.
struct LoadOptions {
  Reporter* reporter = nullptr;  ///< Progress "loading", one unit per demonstration.
};

/// Loads and validates a whole dataset folder: the index, every stream CSV
/// (header = declared channels, rate or time column) and every label file.
/// Demonstrations load in parallel; problems from every file are collected.
/// @throws InputError with one diagnostic per bad file, in index order.
Dataset LoadDataset(const std::string& dir, const LoadOptions& options = {});
/// LoadDataset of an index already in memory, its paths relative to `dir`
/// (`pbd import` of a folder without dataset.json indexes it with InitDataset).
Dataset LoadIndexedDataset(const std::string& dir, DatasetIndex index,
                           const LoadOptions& options = {});

/// Options of InitDataset.
struct InitOptions {
  /// Pattern matched against each CSV's name (or its path relative to the
  /// folder when the pattern contains '/'): `{subject}` and `{trial}` (an
  /// integer) fill those fields, any other `{name}` a metadata field, `*`
  /// matches anything; the rest is literal. Empty = no fields.
  std::string pattern;
  std::optional<double> rate_hz;  ///< For CSVs without a `time` column.
  /// The column of timestamps (any position, required in every CSV); unset:
  /// an optional first column `time`. Recorded as the stream's "time_column".
  std::optional<std::string> time_column;
  std::string stream = "signal";  ///< The stream name of every CSV.
  std::string level = "label";    ///< The label level of `<name>.labels.csv` files.
  LabelUnits label_units = LabelUnits::kSeconds;
  Reporter* reporter = nullptr;
};

/// Builds the index for the CSVs under `dir`, recursively and in sorted path
/// order: one demonstration per CSV (`.csv` or `.csv.gz`, not
/// `*.labels.csv`), labels from `<name>.labels.csv` where present, the
/// vocabulary from all label files (sorted). Every file is validated first.
/// @throws InputError naming every bad file (nothing is written).
DatasetIndex InitDataset(const std::string& dir, const InitOptions& options = {});

/// Writes `index` to `dir/dataset.json` atomically.
void WriteDatasetIndex(const std::string& dir, const DatasetIndex& index);

/// Writes `dataset` as a dataset folder `dir` (created if missing): one CSV
/// per stream (`<id>.<stream>.csv`), label files in frames
/// (`<id>.<level>.labels.csv`), and `dataset.json` last, each atomically.
void SaveDataset(const Dataset& dataset, const std::string& dir);

/// Options of SaveDatasetFolder.
struct SaveFolderOptions {
  bool overwrite = false;  ///< Replace an existing non-empty folder.
};

/// Writes `dataset` (SaveDataset) through a FolderTransaction
/// (io/folder_transaction.h): into `dir.partial/`, renamed to `dir` when
/// complete, so that `dir` is either the whole dataset or absent (an old `dir`
/// is replaced only with `overwrite`). A leftover `dir.partial` of an
/// interrupted run is removed first.
/// @throws InvalidArgument when `dir` exists, is not an empty folder and
///   `overwrite` is false, or when `dir.partial` exists and is not such a
///   leftover. @throws IoError when writing fails (nothing is left behind).
void SaveDatasetFolder(const Dataset& dataset, const std::string& dir,
                       const SaveFolderOptions& options = {});

}  // namespace apprentice::io

namespace apprentice::io {

/// The summary as JSON: `{"format": "apprentice-dataset-summary", "version": 1, ...}`.
Json DatasetSummaryToJson(const DatasetSummary& summary);

}  // namespace apprentice::io
